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
    pub fn build(vertex_count: usize, tris: &[[u32; 3]]) -> Result<Topology> {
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
    pub fn face_components(&self) -> (Vec<u32>, usize) {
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
}
