//! Edge and vertex adjacency of a triangle mesh, built with counting sorts (no
//! hash maps), and the manifold / orientation checks that need it.

use crate::error::{Error, Result};

/// Marks "no face" (a boundary) in adjacency arrays.
pub const NONE: u32 = u32::MAX;

/// Face adjacency of a manifold, consistently oriented triangle mesh.
pub struct Topology {
    /// Vertex -> incident faces, CSR: faces of v are `vf[vf_start[v]..vf_start[v+1]]`.
    pub vf_start: Vec<u32>,
    pub vf: Vec<u32>,
    /// `adj[f][k]`: the face across edge k of f (from corner k to corner k+1), or NONE.
    pub adj: Vec<[u32; 3]>,
}

impl Topology {
    /// Build adjacency; refuses duplicate faces, edges shared by more than two
    /// faces, inconsistent orientation and non-manifold vertices.
    ///
    /// Fast path for valid meshes: per vertex, the next and previous vertex of
    /// each incident face are stored beside the face list, so pairing an edge
    /// and walking a vertex fan read only that short contiguous list. Anything
    /// irregular (a repeated directed edge, two faces sharing two edges, a
    /// degenerate face) sends the whole construction to the reference path,
    /// which reports the same error as before.
    pub fn build(vertex_count: usize, tris: &[[u32; 3]]) -> Result<Topology> {
        match Self::build_fast(vertex_count, tris) {
            Some(topo) => {
                debug_assert!(topo.adj == Self::build_checked(vertex_count, tris).unwrap().adj);
                Ok(topo)
            }
            None => Self::build_checked(vertex_count, tris),
        }
    }

    /// The fast path; `None` when the mesh is not a valid manifold, consistently
    /// oriented mesh (or might not be), or when a vertex fan is broken.
    fn build_fast(vertex_count: usize, tris: &[[u32; 3]]) -> Option<Topology> {
        // Face and corner share one u32 (f << 2 | k) below.
        if tris.len() >= (1usize << 30) {
            return None;
        }
        let mut vf_start = vec![0u32; vertex_count + 1];
        for t in tris {
            if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
                return None;
            }
            for &v in t {
                // Out-of-range indices go to the reference path (which panics as before).
                *vf_start.get_mut(v as usize + 1)? += 1;
            }
        }
        for v in 0..vertex_count {
            vf_start[v + 1] += vf_start[v];
        }
        // One record per incidence (v at corner k of face f), in v's list in face
        // order (the order of `vf`): the next and previous vertex of v in f, and f, k.
        #[derive(Clone, Copy)]
        struct Inc {
            next: u32,
            prev: u32,
            fk: u32,
        }
        let total = tris.len() * 3;
        let mut inc = vec![
            Inc {
                next: 0,
                prev: 0,
                fk: 0
            };
            total
        ];
        {
            let mut fill = vf_start[..vertex_count].to_vec();
            for (f, t) in tris.iter().enumerate() {
                for k in 0..3 {
                    let v = t[k] as usize;
                    let i = fill[v] as usize;
                    fill[v] += 1;
                    inc[i] = Inc {
                        next: t[(k + 1) % 3],
                        prev: t[(k + 2) % 3],
                        fk: (f as u32) << 2 | k as u32,
                    };
                }
            }
        }
        let vf: Vec<u32> = inc.iter().map(|r| r.fk >> 2).collect();
        // Per vertex v, from its list alone:
        // * every directed edge v -> next occurs once (no repeated `next`);
        // * edge v -> next of f (edge k of f) pairs with the face holding
        //   next -> v, the entry whose `prev` is that next vertex;
        // * the fan walk of `check_vertex_fans`: across the edge leaving v the
        //   entry whose prev is this next, across the edge entering v the entry
        //   whose next is this prev.
        let mut adj = vec![[NONE; 3]; tris.len()];
        for v in 0..vertex_count {
            let list = &inc[vf_start[v] as usize..vf_start[v + 1] as usize];
            let n = list.len();
            if n == 0 {
                continue;
            }
            for i in 0..n {
                let x = list[i].next;
                if list[..i].iter().any(|r| r.next == x) {
                    return None;
                }
                let fk = list[i].fk;
                adj[(fk >> 2) as usize][(fk & 3) as usize] =
                    match list.iter().position(|r| r.prev == x) {
                        Some(j) => list[j].fk >> 2,
                        None => NONE,
                    };
            }
            let mut count = 1usize;
            let mut i = 0usize;
            let mut closed = false;
            while let Some(j) = list.iter().position(|r| r.prev == list[i].next) {
                if j == 0 {
                    closed = true;
                    break;
                }
                count += 1;
                i = j;
                if count > n {
                    break;
                }
            }
            if !closed {
                let mut i = 0usize;
                while let Some(j) = list.iter().position(|r| r.next == list[i].prev) {
                    if j == 0 {
                        break;
                    }
                    count += 1;
                    i = j;
                    if count > n {
                        break;
                    }
                }
            }
            if count != n {
                return None;
            }
        }
        drop(inc);
        // Two faces sharing two edges share all three vertices (a duplicate face).
        for a in &adj {
            if (a[0] != NONE && (a[0] == a[1] || a[0] == a[2])) || (a[1] != NONE && a[1] == a[2]) {
                return None;
            }
        }
        Some(Topology { vf_start, vf, adj })
    }

    /// The reference construction: pairs edges by scanning each vertex's faces
    /// and names the first problem met. [`Topology::build`] falls back to it
    /// whenever its fast path sees anything irregular, so errors are the same.
    fn build_checked(vertex_count: usize, tris: &[[u32; 3]]) -> Result<Topology> {
        let mut vf_start = vec![0u32; vertex_count + 1];
        for t in tris {
            for &v in t {
                vf_start[v as usize + 1] += 1;
            }
        }
        for v in 0..vertex_count {
            vf_start[v + 1] += vf_start[v];
        }
        let mut fill = vf_start.clone();
        let mut vf = vec![0u32; tris.len() * 3];
        for (f, t) in tris.iter().enumerate() {
            for &v in t {
                vf[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        drop(fill);

        let mut adj = vec![[NONE; 3]; tris.len()];
        for (f, t) in tris.iter().enumerate() {
            for k in 0..3 {
                if adj[f][k] != NONE {
                    continue;
                }
                let (u, v) = (t[k], t[(k + 1) % 3]);
                let w = t[(k + 2) % 3];
                let mut found = NONE;
                let mut found_k = 0;
                let (s, e) = (
                    vf_start[v as usize] as usize,
                    vf_start[v as usize + 1] as usize,
                );
                for &g in &vf[s..e] {
                    if g as usize == f {
                        continue;
                    }
                    let h = &tris[g as usize];
                    let Some(i) = h.iter().position(|&x| x == u) else {
                        continue;
                    };
                    if h.contains(&w) {
                        return Err(Error::DuplicateFace {
                            first: f.min(g as usize),
                            second: f.max(g as usize),
                        });
                    }
                    // g contains both u and v: it must traverse v -> u.
                    if h[(i + 1) % 3] == v {
                        return Err(Error::InconsistentOrientation {
                            a: u.min(v),
                            b: u.max(v),
                        });
                    }
                    if found != NONE {
                        return Err(Error::NonManifoldEdge {
                            a: u.min(v),
                            b: u.max(v),
                        });
                    }
                    found = g;
                    found_k = (i + 2) % 3; // edge v -> u starts at corner of v
                }
                if found != NONE {
                    debug_assert_eq!(tris[found as usize][found_k], v);
                    if adj[found as usize][found_k] != NONE {
                        return Err(Error::NonManifoldEdge {
                            a: u.min(v),
                            b: u.max(v),
                        });
                    }
                    adj[f][k] = found;
                    adj[found as usize][found_k] = f as u32;
                }
            }
        }
        let topo = Topology { vf_start, vf, adj };
        topo.check_vertex_fans(tris)?;
        Ok(topo)
    }

    /// Faces incident to vertex v.
    #[inline]
    pub fn faces_of(&self, v: u32) -> &[u32] {
        &self.vf[self.vf_start[v as usize] as usize..self.vf_start[v as usize + 1] as usize]
    }

    /// Every vertex's faces must form one fan (walk around it and count).
    fn check_vertex_fans(&self, tris: &[[u32; 3]]) -> Result<()> {
        let n = self.vf_start.len() - 1;
        for v in 0..n as u32 {
            let faces = self.faces_of(v);
            let Some(&f0) = faces.first() else { continue };
            let corner = |f: u32| tris[f as usize].iter().position(|&x| x == v).unwrap();
            // Walk forward across the edge leaving v, then backward if we hit a border.
            let mut count = 1usize;
            let mut f = f0;
            let mut closed = false;
            loop {
                let g = self.adj[f as usize][corner(f)];
                if g == NONE {
                    break;
                }
                if g == f0 {
                    closed = true;
                    break;
                }
                count += 1;
                f = g;
                if count > faces.len() {
                    break;
                }
            }
            if !closed {
                let mut f = f0;
                loop {
                    let g = self.adj[f as usize][(corner(f) + 2) % 3];
                    if g == NONE || g == f0 {
                        break;
                    }
                    count += 1;
                    f = g;
                    if count > faces.len() {
                        break;
                    }
                }
            }
            if count != faces.len() {
                return Err(Error::NonManifoldVertex { vertex: v });
            }
        }
        Ok(())
    }

    /// Connected components of faces (through shared edges): component id per face
    /// and the number of components, numbered in order of their lowest face.
    ///
    /// Union-find over the faces in index order (neighbours are mostly close in
    /// index, so this streams through `adj`), then a numbering pass in face
    /// order: the same ids as a flood fill started at each lowest unvisited face.
    pub fn face_components(&self) -> (Vec<u32>, usize) {
        let nf = self.adj.len();
        if nf >= 1 << 31 {
            return self.face_components_dfs();
        }
        // parent[f] <= f always (the root of a set is its lowest face).
        let mut parent: Vec<u32> = (0..nf as u32).collect();
        fn root(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                let p = parent[x as usize];
                parent[x as usize] = parent[p as usize];
                x = p;
            }
            x
        }
        for f in 0..nf {
            for &g in &self.adj[f] {
                if g != NONE && (g as usize) < f {
                    let (rf, rg) = (root(&mut parent, f as u32), root(&mut parent, g));
                    if rf != rg {
                        let (lo, hi) = (rf.min(rg), rf.max(rg));
                        parent[hi as usize] = lo;
                    }
                }
            }
        }
        // Roots are the lowest faces of their sets and come first in face order,
        // so one pass numbers them in order and labels every face (top bit marks
        // an entry that already holds its label).
        let mut count = 0u32;
        for f in 0..nf {
            let p = parent[f] as usize;
            if p == f {
                parent[f] = count | (1 << 31);
                count += 1;
            } else {
                // p < f, so parent[p] is already a label.
                let mut q = p;
                while parent[q] & (1 << 31) == 0 {
                    q = parent[q] as usize;
                }
                parent[f] = parent[q];
            }
        }
        for c in parent.iter_mut() {
            *c &= !(1 << 31);
        }
        (parent, count as usize)
    }

    /// Flood-fill version of [`Topology::face_components`] (for face counts
    /// whose indices need the top bit).
    fn face_components_dfs(&self) -> (Vec<u32>, usize) {
        let nf = self.adj.len();
        let mut comp = vec![NONE; nf];
        let mut count = 0u32;
        let mut stack = Vec::new();
        for start in 0..nf {
            if comp[start] != NONE {
                continue;
            }
            comp[start] = count;
            stack.push(start as u32);
            while let Some(f) = stack.pop() {
                for &g in &self.adj[f as usize] {
                    if g != NONE && comp[g as usize] == NONE {
                        comp[g as usize] = count;
                        stack.push(g);
                    }
                }
            }
            count += 1;
        }
        (comp, count as usize)
    }
}

/// Counts that describe a mesh's shape (for `meshseal info` and reports).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShapeInfo {
    pub components: usize,
    pub boundary_loops: usize,
    pub boundary_edges: usize,
    /// Sum of the genera of the components (orientable surfaces).
    pub genus: usize,
    pub euler_characteristic: i64,
}

/// Components, boundary loops and genus from a topology.
pub fn shape_info(vertex_count: usize, tris: &[[u32; 3]], topo: &Topology) -> ShapeInfo {
    let (comp, ncomp) = topo.face_components();
    let mut v_comp = vec![NONE; vertex_count];
    let mut per = vec![(0i64, 0i64, 0i64, 0i64); ncomp]; // V, E, F, boundary loops
    for (f, t) in tris.iter().enumerate() {
        let c = comp[f] as usize;
        per[c].2 += 1;
        for k in 0..3 {
            let v = t[k] as usize;
            if v_comp[v] == NONE {
                v_comp[v] = c as u32;
                per[c].0 += 1;
            }
            let g = topo.adj[f][k];
            // Count each interior edge once (from its lower face) and each boundary edge once.
            if g == NONE || (g as usize) > f {
                per[c].1 += 1;
            }
        }
    }
    // Boundary loops: follow boundary half-edges (u -> v) from v to its next boundary half-edge.
    let mut next_of = vec![NONE; vertex_count];
    let mut boundary_edges = 0;
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            if topo.adj[f][k] == NONE {
                next_of[t[k] as usize] = t[(k + 1) % 3];
                boundary_edges += 1;
            }
        }
    }
    let mut seen = vec![false; vertex_count];
    for v in 0..vertex_count {
        if next_of[v] == NONE || seen[v] {
            continue;
        }
        let c = v_comp[v] as usize;
        per[c].3 += 1;
        let mut u = v;
        while !seen[u] {
            seen[u] = true;
            u = next_of[u] as usize;
            if u == NONE as usize {
                break;
            }
        }
    }
    let mut genus = 0;
    let mut euler = 0;
    let mut loops = 0;
    for &(v, e, f, b) in &per {
        let chi = v - e + f;
        euler += chi;
        loops += b as usize;
        let g2 = 2 - chi - b;
        if g2 > 0 {
            genus += (g2 / 2) as usize;
        }
    }
    ShapeInfo {
        components: ncomp,
        boundary_loops: loops,
        boundary_edges,
        genus,
        euler_characteristic: euler,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TET: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];

    #[test]
    fn closed_tetrahedron() {
        let t = Topology::build(4, &TET).unwrap();
        assert!(t.adj.iter().flatten().all(|&g| g != NONE));
        let info = shape_info(4, &TET, &t);
        assert_eq!(
            info,
            ShapeInfo {
                components: 1,
                boundary_loops: 0,
                boundary_edges: 0,
                genus: 0,
                euler_characteristic: 2
            }
        );
    }

    #[test]
    fn refusals() {
        let mut flipped = TET;
        flipped[1] = [0, 3, 1];
        assert!(matches!(
            Topology::build(4, &flipped),
            Err(Error::InconsistentOrientation { .. })
        ));
        let fin = [[0, 1, 2], [0, 1, 3], [1, 0, 4]];
        assert!(matches!(
            Topology::build(5, &fin),
            Err(Error::InconsistentOrientation { .. }) | Err(Error::NonManifoldEdge { .. })
        ));
        let fin = [[0, 1, 2], [1, 0, 3], [1, 0, 4]];
        assert!(matches!(
            Topology::build(5, &fin),
            Err(Error::NonManifoldEdge { a: 0, b: 1 })
        ));
        let dup = [[0, 1, 2], [1, 2, 0]];
        assert!(matches!(
            Topology::build(3, &dup),
            Err(Error::DuplicateFace { .. })
        ));
        // Two triangles touching at vertex 0 only: a bowtie.
        let bow = [[0, 1, 2], [0, 3, 4]];
        assert_eq!(
            Topology::build(5, &bow).err(),
            Some(Error::NonManifoldVertex { vertex: 0 })
        );
    }

    #[test]
    fn open_strip_info() {
        let tris = [[0, 1, 2], [2, 1, 3]];
        let t = Topology::build(4, &tris).unwrap();
        let i = shape_info(4, &tris, &t);
        assert_eq!(
            (i.components, i.boundary_loops, i.boundary_edges, i.genus),
            (1, 1, 4, 0)
        );
    }

    /// The fast path builds exactly what the reference path builds.
    #[test]
    fn fast_path_matches_reference() {
        use crate::shapes;
        let meshes = [
            shapes::icosphere(3, 0.05, 1),
            shapes::patch(4, 2, 0.1, 3),
            shapes::torus(6, 5, 2, 0.1, 4, true),
        ];
        for m in &meshes {
            let n = m.vertex_count();
            let rotated: Vec<[u32; 3]> = m
                .triangles()
                .iter()
                .rev()
                .map(|t| [t[1], t[2], t[0]])
                .collect();
            for tris in [m.triangles().to_vec(), rotated] {
                let fast = Topology::build_fast(n, &tris).expect("valid mesh");
                let reference = Topology::build_checked(n, &tris).unwrap();
                assert_eq!(fast.vf_start, reference.vf_start);
                assert_eq!(fast.vf, reference.vf);
                assert_eq!(fast.adj, reference.adj);
                assert_eq!(fast.face_components(), fast.face_components_dfs());
            }
        }
        // Several components, numbered by lowest face, faces interleaved.
        let (a, b) = (shapes::icosphere(1, 0.05, 1), shapes::patch(2, 1, 0.1, 2));
        let u = shapes::union(&a, &shapes::union(&b, &a, [3.0, 0.0, 0.0]), [0.0, 3.0, 0.0]);
        let mut tris = u.triangles().to_vec();
        let n = tris.len();
        for i in 0..n / 2 {
            tris.swap(i, n - 1 - i * 2 % n);
        }
        let t = Topology::build(u.vertex_count(), &tris).unwrap();
        assert_eq!(t.face_components(), t.face_components_dfs());
        assert_eq!(t.face_components().1, 3);
        // Refusals all leave the fast path.
        for bad in [
            &[[0, 2, 1], [0, 3, 1], [1, 2, 3], [2, 0, 3]][..],
            &[[0, 1, 2], [1, 0, 3], [1, 0, 4]][..],
            &[[0, 1, 2], [1, 2, 0]][..],
            &[[0, 1, 2], [2, 1, 0]][..],
            &[[0, 1, 2], [0, 3, 4]][..],
        ] {
            assert!(Topology::build_fast(5, bad).is_none());
        }
    }
}
