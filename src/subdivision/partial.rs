//! Partial decomposition: the 1-to-4 structure where it holds, damage regions
//! where it does not (issue 13).
//!
//! # Face states and transport
//! A face has four possible states: central, or a corner with its even vertex
//! at corner 0, 1 or 2 (the roles of the strict decomposition). Across every
//! fine edge the state of one face fixes the state of the other, and the map
//! is a bijection of the four states (central -> corner at the far vertex; the
//! corner whose odd-odd edge it is -> central; a corner whose even vertex is an
//! end of the edge -> the corner with that same even vertex). A labeling is
//! consistent exactly where these transports agree.
//!
//! # Method
//! 1. *Local masks.* A state is allowed at a face when the vertices it makes odd
//!    can be odd (valence 6 inside, 3 faces on a border), the face is not
//!    central on a border, its odd-odd edge is not on a border, and, at each
//!    interior vertex, transporting the state once around the vertex's fan
//!    brings it back to itself (the fan's holonomy fixes it). On an untouched
//!    mesh the true state of every face passes; the true state of a face
//!    fails only where one of its vertices had its fan changed, so the masks
//!    cut the face graph right around the change.
//! 2. *Blocks and clusters.* A face whose central state and its neighbours'
//!    transported corner states are allowed heads a *valid* 1-to-4 block
//!    (three distinct coarse vertices). A valid block is *core* when the
//!    blocks across its three coarse edges are valid too (or the edge is on a
//!    border). Union-find joins core blocks across coarse edges: each
//!    cluster is one consistent labeling, grown only through places where
//!    nothing is suspicious, so it cannot leak through a changed patch into
//!    a wrong labeling of the untouched mesh. A cluster's labeling is its
//!    core blocks plus up to two layers of valid blocks next to them (to
//!    reach up to the damage); a face claimed by two of its blocks stays
//!    unexplained.
//!
//!    Per component the cluster with the best score is taken: faces it
//!    explains plus 64 per *anchor*, an interior vertex of valence other
//!    than 6 whose whole fan is corners of its core blocks (a wrong labeling
//!    of intact mesh leaves every irregular vertex unexplained, and a vertex
//!    anchors one cluster at most); ties go to the energy rule of the strict
//!    tie rule. When the component is mostly explained, clusters scoring at
//!    least half the best are kept as alternatives for the key-based choice,
//!    as for ambiguous intact components. Everything is computed on sets,
//!    so nothing depends on vertex or face order.
//! 3. *Peeling.* A 1-to-4 block (central face plus its three corners, all
//!    labeled consistently, three distinct coarse vertices) is complete or not.
//!    An odd vertex is explained when its coarse edge has both coarse triangles
//!    complete (six faces), or it is a border vertex with three faces in one
//!    complete block (a true coarse boundary), its ends are even, and its edge
//!    has non-zero length. An even vertex is explained when all its faces are
//!    in complete blocks and all its neighbours are explained odd vertices.
//!    Border loops that cannot be coarse boundaries (odd length, or no
//!    alternate vertex with three faces each: a hole cut into the mesh) leave
//!    all their vertices unexplained.
//! 4. *Regions.* Unexplained vertices, joined along fine edges, with the faces
//!    outside complete blocks, are the [`Damage`] regions.
//!
//! Strict components (a valid labeling over the whole component) never reach
//! this module: their result is the strict one.

use super::{
    corner_of, labeling_energy, Alternative, CoarseEdge, Decomposition, CENTER, CORNER, UNSET,
};
use crate::topology::{Topology, NONE};

/// One connected region where the subdivision structure could not be recovered.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Damage {
    /// Faces in no complete 1-to-4 block, sorted.
    pub faces: Vec<u32>,
    /// Vertices no consistent labeling explains (odd vertices without a fully
    /// explained coarse edge, even vertices with an unexplained face or
    /// neighbour, vertices without faces), sorted.
    pub vertices: Vec<u32>,
    pub reason: DamageReason,
}

/// Why a [`Damage`] region could not be explained (first that applies).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum DamageReason {
    /// Faces are missing: the region holds a border loop that cannot be a
    /// coarse boundary (a hole, a deleted face), vertices without faces, or
    /// at least a quarter of its vertices are on a border (a hole whose rim
    /// happens to alternate like a coarse boundary).
    FacesMissing,
    /// More than [`IRREGULAR_PATCH_VERTICES`] unexplained vertices: a patch
    /// whose connectivity is not 1-to-4 (remeshed, or stitched in from
    /// elsewhere).
    IrregularPatch,
    /// A local change of connectivity (a flipped edge, a split or collapse):
    /// the default.
    ConnectivityChanged,
    /// Connectivity is fine but a coarse edge has zero length (its two even
    /// vertices coincide), so it cannot be judged.
    DegenerateEdge,
}

/// Regions with more unexplained vertices than this are
/// [`DamageReason::IrregularPatch`] (a flipped edge or a deleted face leaves
/// at most 15 on every test mesh).
pub const IRREGULAR_PATCH_VERTICES: usize = 24;

/// Weight of one anchor (an irregular vertex a cluster explains as even) in
/// faces, when clusters are compared: a wrong labeling loses about 20 faces
/// around each irregular vertex, the true one loses the damage.
const ANCHOR_WEIGHT: usize = 64;

/// How many layers of valid non-core blocks a cluster's labeling extends by.
const EXTENSION_LAYERS: usize = 2;

/// Rounds of erosion of the clusters that join two labelings.
const ERODE_ROUNDS: usize = 4;

/// State s of a face: 0 central, 1 + m corner with its even vertex at corner m;
/// its role is s + 1.
///
/// The transport across edge k of f (from corner k to k+1) into its neighbour
/// g: the state of g for each state of f, and the index of the shared edge in g.
#[inline]
fn transport(tris: &[[u32; 3]], f: usize, k: usize, g: usize) -> ([u8; 4], usize) {
    let t = tris[f];
    let h = tris[g];
    let v = t[(k + 1) % 3];
    let eg = if h[0] == v {
        0
    } else if h[1] == v {
        1
    } else {
        2
    };
    let mut p = [0u8; 4];
    p[0] = 1 + ((eg + 2) % 3) as u8;
    p[1 + (k + 2) % 3] = 0;
    p[1 + k] = 1 + ((eg + 1) % 3) as u8;
    p[1 + (k + 1) % 3] = 1 + eg as u8;
    (p, eg)
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = p;
    }
    x
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb) as usize] = ra.min(rb);
    }
}

/// Labels the components the strict decomposition cannot (buffers reused
/// across components, grown on first use).
#[derive(Default)]
pub(super) struct Labeler {
    /// Per face: allowed states (bit s).
    allowed: Vec<u8>,
    /// Per face: index in its component.
    local: Vec<u32>,
    /// Per vertex: fan already walked.
    done: Vec<bool>,
    /// Per vertex: 0 once considered as an anchor.
    stamp: Vec<u32>,
    /// Per vertex: on a border.
    border: Vec<bool>,
    fan: Vec<(u32, [u8; 4])>,
    /// Keep the alternatives of a component however little of it is
    /// explained (the verifier's second look, when no seal reads).
    pub(super) doubt: bool,
}

impl Labeler {
    /// The roles of one component's faces (in the order of `faces`), `UNSET`
    /// where unexplained; pushes an [`Alternative`] when several clusters
    /// explain nearly as much.
    pub(super) fn label(
        &mut self,
        faces: &[u32],
        tris: &[[u32; 3]],
        topo: &Topology,
        can_be_odd: &[bool],
        positions: &[[f64; 3]],
        alternatives: &mut Vec<Alternative>,
    ) -> Vec<u8> {
        if self.allowed.len() < tris.len() {
            self.allowed.resize(tris.len(), 0);
            self.local.resize(tris.len(), 0);
        }
        if self.done.len() < positions.len() {
            self.done.resize(positions.len(), false);
            self.stamp.resize(positions.len(), NONE);
            self.border = border_loops(positions.len(), tris, topo).0;
        }
        self.masks(faces, tris, topo, can_be_odd);
        let n = faces.len();
        for (i, &f) in faces.iter().enumerate() {
            self.local[f as usize] = i as u32;
        }

        // 1-to-4 blocks: a face whose central state and its three neighbours'
        // transported corner states are allowed, with three distinct coarse
        // vertices. `valid[i]`: face i heads a block.
        let mut valid = vec![false; n];
        let mut coarse = vec![[0u32; 3]; n];
        for (i, &f) in faces.iter().enumerate() {
            let f = f as usize;
            if self.allowed[f] & 1 == 0 {
                continue;
            }
            let mut across = [0u32; 3];
            let mut ok = true;
            for k in 0..3 {
                let g = topo.adj[f][k] as usize;
                let (tp, eg) = transport(tris, f, k, g);
                ok &= self.allowed[g] >> tp[0] & 1 == 1;
                across[k] = tris[g][(eg + 2) % 3];
            }
            valid[i] =
                ok && across[0] != across[1] && across[1] != across[2] && across[2] != across[0];
            coarse[i] = across;
        }
        // The blocks across the coarse edges of block i: through each corner's
        // two edges at its even vertex. BORDER for a coarse boundary, MISSING
        // when no block can be there.
        const BORDER: u32 = NONE;
        const MISSING: u32 = NONE - 1;
        let local = &self.local;
        let around_of = |i: usize| -> [u32; 6] {
            let f = faces[i] as usize;
            let mut out = [MISSING; 6];
            for k in 0..3 {
                let g = topo.adj[f][k] as usize;
                let (tp, _) = transport(tris, f, k, g);
                let m = (tp[0] - 1) as usize;
                for (x, e) in [m, (m + 2) % 3].into_iter().enumerate() {
                    let h = topo.adj[g][e];
                    out[2 * k + x] = if h == NONE {
                        BORDER
                    } else {
                        let (tp2, _) = transport(tris, g, e, h as usize);
                        let m2 = (tp2[1 + m] - 1) as usize;
                        let c = topo.adj[h as usize][(m2 + 1) % 3];
                        if c == NONE || !valid[local[c as usize] as usize] {
                            MISSING
                        } else {
                            local[c as usize]
                        }
                    };
                }
            }
            out
        };
        // Read by every pass below (joining, erosion, extension): once.
        let arounds: Vec<[u32; 6]> = (0..n)
            .map(|i| if valid[i] { around_of(i) } else { [MISSING; 6] })
            .collect();
        let around = |i: usize| arounds[i];
        // The blocks a face can be in: its own (as centre), or a neighbour's
        // (as a corner).
        let blocks_of = |i: usize| -> [u32; 4] {
            let f = faces[i] as usize;
            let mut b = [NONE; 4];
            if valid[i] {
                b[0] = i as u32;
            }
            for k in 0..3 {
                let g = topo.adj[f][k];
                if g != NONE && valid[local[g as usize] as usize] {
                    b[1 + k] = local[g as usize];
                }
            }
            b
        };
        // Core blocks: valid, and every block across their coarse edges valid
        // too. Clusters of core blocks joined across coarse edges: each is one
        // consistent labeling, away from anything suspicious.
        let mut core = vec![false; n];
        let mut parent: Vec<u32> = (0..n as u32).collect();
        for i in 0..n {
            if valid[i] {
                core[i] = around(i).iter().all(|&j| j != MISSING);
            }
        }
        let join = |core: &[bool], parent: &mut Vec<u32>| {
            parent.clear();
            parent.extend(0..n as u32);
            for i in 0..n {
                if core[i] {
                    for j in around(i) {
                        if j != BORDER && core[j as usize] {
                            union(parent, i as u32, j);
                        }
                    }
                }
            }
        };
        join(&core, &mut parent);
        // A cluster holding two blocks of one face joins two labelings. The
        // wrong labelings of a mesh with irregular vertices always join so
        // (around such a vertex one turns into another), but the sealed one
        // joins them only through a bridge of consistent blocks, e.g. across
        // a stitched-in patch with irregular vertices of its own, and then
        // nothing of it is explained. Such clusters are eroded, a core block
        // staying core only where every block across its coarse edges is
        // core too, and joined again, up to ERODE_ROUNDS times; a cluster of
        // one labeling is left as it is.
        // The cluster of each core block face i can be in (NONE elsewhere).
        let roots_of = |i: usize, core: &[bool], parent: &mut [u32]| -> [u32; 4] {
            let b = blocks_of(i);
            let mut roots = [NONE; 4];
            for x in 0..4 {
                if b[x] != NONE && core[b[x] as usize] {
                    roots[x] = find(parent, b[x]);
                }
            }
            roots
        };
        for _ in 0..ERODE_ROUNDS {
            let mut mixed = vec![false; n];
            for i in 0..n {
                let roots = roots_of(i, &core, &mut parent);
                for x in 0..4 {
                    if roots[x] != NONE && roots[x + 1..].contains(&roots[x]) {
                        mixed[roots[x] as usize] = true;
                    }
                }
            }
            if !mixed.contains(&true) {
                break;
            }
            let was = core.clone();
            for i in 0..n {
                if was[i] && mixed[find(&mut parent, i as u32) as usize] {
                    core[i] = around(i).iter().all(|&j| j == BORDER || was[j as usize]);
                }
            }
            join(&core, &mut parent);
        }
        // The role face i has in block b (b one of its blocks).
        let role_in = |i: usize, b: u32| -> u8 {
            if b as usize == i {
                return CENTER;
            }
            let f = faces[i] as usize;
            let k = (0..3)
                .find(|&k| topo.adj[f][k] == faces[b as usize])
                .unwrap();
            // f's odd-odd edge is edge k: its even vertex is at corner k + 2.
            CORNER + ((k + 2) % 3) as u8
        };
        // Members of each cluster: faces in exactly one of its core blocks
        // (counting sort by root, so each cluster's members are in face order).
        let mut member: Vec<(u32, u32, u8)> = Vec::new(); // (root, face index, role)
        for i in 0..n {
            let b = blocks_of(i);
            let roots = roots_of(i, &core, &mut parent);
            for x in 0..4 {
                let r = roots[x];
                if r != NONE && roots.iter().filter(|&&y| y == r).count() == 1 {
                    member.push((r, i as u32, role_in(i, b[x])));
                }
            }
        }
        let mut start = vec![0u32; n + 1];
        for &(r, _, _) in &member {
            start[r as usize + 1] += 1;
        }
        for r in 0..n {
            start[r + 1] += start[r];
        }
        let mut sorted = vec![(0u32, 0u8); member.len()];
        {
            let mut fill = start.clone();
            for &(r, i, role) in &member {
                sorted[fill[r as usize] as usize] = (i, role);
                fill[r as usize] += 1;
            }
        }
        // Anchors of each cluster: interior vertices that cannot be odd
        // (valence other than 6) whose whole fan is corners of its core
        // blocks. A wrong labeling of an intact region leaves every irregular
        // vertex unexplained, and a vertex anchors at most one cluster, so
        // anchors tell the true labeling from a wrong one that happens to
        // explain more faces (e.g. one that takes a hole's rim for a coarse
        // boundary).
        let mut anchors = vec![0usize; n];
        for &f in faces {
            for &v in &tris[f as usize] {
                let vu = v as usize;
                if can_be_odd[vu] || self.border[vu] || self.stamp[vu] == 0 {
                    continue;
                }
                self.stamp[vu] = 0; // counted once
                let mut root = NONE;
                let ok = topo.faces_of(v).iter().all(|&g| {
                    let c = corner_of(&tris[g as usize], v);
                    let cc = topo.adj[g as usize][(c + 1) % 3];
                    if cc == NONE || !core[local[cc as usize] as usize] {
                        return false;
                    }
                    let r = find(&mut parent, local[cc as usize]);
                    let same = root == NONE || root == r;
                    root = r;
                    same
                });
                if ok {
                    anchors[root as usize] += 1;
                }
            }
        }
        let score = |r: usize| (start[r + 1] - start[r]) as usize + ANCHOR_WEIGHT * anchors[r];
        let best = (0..n).map(score).max().unwrap_or(0);
        if best == 0 {
            return vec![UNSET; n];
        }
        // The energy of one cluster's labeling (over its own faces).
        let energy = |r: usize| {
            let m = &sorted[start[r] as usize..start[r + 1] as usize];
            let fs: Vec<u32> = m.iter().map(|&(i, _)| faces[i as usize]).collect();
            let rs: Vec<u8> = m.iter().map(|&(_, role)| role).collect();
            labeling_energy(&fs, &rs, tris, positions)
        };
        // The labeling of cluster r: its core blocks, plus the valid blocks
        // reached from them through up to EXTENSION_LAYERS valid non-core
        // blocks (so the labeling reaches up to the damage; other clusters'
        // core blocks stop it); a face in two of these blocks is a conflict
        // and stays unset.
        let mut roles_of = |r: u32| {
            let mut taken = vec![false; n];
            let mut queue: Vec<u32> = Vec::new();
            for i in 0..n {
                if core[i] && find(&mut parent, i as u32) == r {
                    taken[i] = true;
                    queue.push(i as u32);
                }
            }
            // Two layers: enough to reach past a block cut off between the
            // damage and a border, not enough to run into a stitched-in part.
            for _ in 0..EXTENSION_LAYERS {
                let mut next = Vec::new();
                for &i in &queue {
                    for j in around(i as usize) {
                        if j != BORDER && j != MISSING && !core[j as usize] && !taken[j as usize] {
                            taken[j as usize] = true;
                            next.push(j);
                        }
                    }
                }
                queue = next;
            }
            let mut roles = vec![UNSET; n];
            for i in 0..n {
                let b = blocks_of(i);
                let mut mine = b.iter().filter(|&&x| x != NONE && taken[x as usize]);
                if let (Some(&x), None) = (mine.next(), mine.next()) {
                    roles[i] = role_in(i, x);
                }
            }
            roles
        };
        let mut tied: Vec<(f64, usize)> = (0..n)
            .filter(|&r| score(r) == best)
            .map(|r| (0.0, r))
            .collect();
        if tied.len() > 1 {
            for t in tied.iter_mut() {
                t.0 = energy(t.1);
            }
            tied.sort_by(|x, y| x.0.total_cmp(&y.0));
        }
        let chosen = tied[0].1;
        // Alternatives (other labelings of an ambiguous component) only where
        // the component is mostly explained, or when doubting: clusters
        // scoring at least half the best.
        if 2 * best >= n || self.doubt {
            let mut alts: Vec<(f64, usize)> = (0..n)
                .filter(|&r| r != chosen && 2 * score(r) >= best)
                .map(|r| (energy(r), r))
                .collect();
            if !alts.is_empty() {
                alts.sort_by(|x, y| x.0.total_cmp(&y.0));
                let options = std::iter::once(chosen)
                    .chain(alts.iter().map(|a| a.1))
                    .map(|r| roles_of(r as u32))
                    .collect();
                alternatives.push(Alternative {
                    faces: faces.to_vec(),
                    options,
                });
            }
        }
        roles_of(chosen as u32)
    }

    /// Allowed states of every face of the component.
    fn masks(&mut self, faces: &[u32], tris: &[[u32; 3]], topo: &Topology, can_be_odd: &[bool]) {
        for &f in faces {
            let t = tris[f as usize];
            let a = topo.adj[f as usize];
            let ok = [
                can_be_odd[t[0] as usize],
                can_be_odd[t[1] as usize],
                can_be_odd[t[2] as usize],
            ];
            let mut m = 0u8;
            if ok.iter().all(|&x| x) && a.iter().all(|&g| g != NONE) {
                m |= 1;
            }
            for c in 0..3 {
                if ok[(c + 1) % 3] && ok[(c + 2) % 3] && a[(c + 1) % 3] != NONE {
                    m |= 1 << (1 + c);
                }
            }
            self.allowed[f as usize] = m;
        }
        // Holonomy of every interior vertex's fan.
        for &f in faces {
            for c0 in 0..3 {
                let v = tris[f as usize][c0];
                if self.done[v as usize] {
                    continue;
                }
                self.done[v as usize] = true;
                let valence = topo.faces_of(v).len();
                self.fan.clear();
                let mut p = [0u8, 1, 2, 3];
                let (mut g, mut c) = (f as usize, c0);
                let mut closed = false;
                for _ in 0..valence {
                    self.fan.push((g as u32, p));
                    let n = topo.adj[g][c];
                    if n == NONE {
                        break;
                    }
                    let (tp, eg) = transport(tris, g, c, n as usize);
                    p = [
                        tp[p[0] as usize],
                        tp[p[1] as usize],
                        tp[p[2] as usize],
                        tp[p[3] as usize],
                    ];
                    c = (eg + 1) % 3;
                    g = n as usize;
                    if g == f as usize {
                        closed = true;
                        break;
                    }
                }
                if !closed {
                    continue; // a border vertex: no loop around it
                }
                let fixed: Vec<usize> = (0..4).filter(|&s| p[s] as usize == s).collect();
                for &(h, ph) in &self.fan {
                    let mut m = 0u8;
                    for &s in &fixed {
                        m |= 1 << ph[s];
                    }
                    self.allowed[h as usize] &= m;
                }
            }
        }
    }
}

/// Per vertex: on a border; on a border loop that cannot be a coarse
/// boundary (odd length, or no alternate vertices with three faces each: a
/// hole cut into the mesh, a deleted face).
fn border_loops(nv: usize, tris: &[[u32; 3]], topo: &Topology) -> (Vec<bool>, Vec<bool>) {
    let adj = &topo.adj;
    let mut on_border = vec![false; nv];
    let mut next_of = vec![NONE; nv];
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            if adj[f][k] == NONE {
                on_border[t[k] as usize] = true;
                on_border[t[(k + 1) % 3] as usize] = true;
                next_of[t[k] as usize] = t[(k + 1) % 3];
            }
        }
    }
    let mut hole = vec![false; nv];
    let mut seen = vec![false; nv];
    let mut lp: Vec<u32> = Vec::new();
    for v in 0..nv {
        if next_of[v] == NONE || seen[v] {
            continue;
        }
        lp.clear();
        let mut u = v as u32;
        while u != NONE && !seen[u as usize] {
            seen[u as usize] = true;
            lp.push(u);
            u = next_of[u as usize];
        }
        let three = |i: usize| topo.faces_of(lp[i]).len() == 3;
        let coarse = lp.len() % 2 == 0 && (0..2).any(|p| (p..lp.len()).step_by(2).all(three));
        if !coarse {
            for &u in &lp {
                hole[u as usize] = true;
            }
        }
    }
    (on_border, hole)
}

const V_EVEN: u8 = 1;
const V_ODD: u8 = 2;

/// The decomposition from roles that may be partial or inconsistent: complete
/// blocks, explained vertices, damage regions.
pub(super) fn build(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
    role: Vec<u8>,
    components: usize,
    alternatives: Vec<Alternative>,
) -> Decomposition {
    let nv = positions.len();
    let nf = tris.len();
    let adj = &topo.adj;

    // Complete blocks, by central face (in face order, as the strict output).
    let mut in_block = vec![false; nf];
    let mut coarse_triangles: Vec<[u32; 3]> = Vec::with_capacity(nf / 4);
    let mut centers: Vec<u32> = Vec::with_capacity(nf / 4);
    for f in 0..nf {
        if role[f] != CENTER {
            continue;
        }
        let mut across = [0u32; 3];
        let mut ok = true;
        for k in 0..3 {
            let g = adj[f][k];
            if g == NONE {
                ok = false;
                break;
            }
            let (tp, eg) = transport(tris, f, k, g as usize);
            if role[g as usize] != tp[0] + 1 {
                ok = false;
                break;
            }
            across[k] = tris[g as usize][(eg + 2) % 3];
        }
        let (a, b, c) = (across[2], across[0], across[1]);
        if !ok || a == b || b == c || c == a {
            continue;
        }
        in_block[f] = true;
        for &g in &adj[f] {
            in_block[g as usize] = true;
        }
        centers.push(f as u32);
        coarse_triangles.push([a, b, c]);
    }

    // Vertex labels from the complete blocks (both bits: a conflict).
    let mut vlabel = vec![0u8; nv];
    for f in 0..nf {
        if !in_block[f] {
            continue;
        }
        let t = tris[f];
        if role[f] == CENTER {
            for &v in &t {
                vlabel[v as usize] |= V_ODD;
            }
        } else {
            let m = (role[f] - CORNER) as usize;
            vlabel[t[m] as usize] |= V_EVEN;
            vlabel[t[(m + 1) % 3] as usize] |= V_ODD;
            vlabel[t[(m + 2) % 3] as usize] |= V_ODD;
        }
    }

    // Candidate coarse edges, one per odd vertex of a complete block.
    let mut slot = vec![NONE; nv];
    let mut cand: Vec<(CoarseEdge, bool)> = Vec::with_capacity(nf / 2);
    for (ti, (&f, &[a, b, c])) in centers.iter().zip(&coarse_triangles).enumerate() {
        let ti = ti as u32;
        let t = tris[f as usize];
        for (o, (p, q, opp)) in [(t[0], (a, b, c)), (t[1], (b, c, a)), (t[2], (c, a, b))] {
            let s = slot[o as usize];
            if s == NONE {
                slot[o as usize] = cand.len() as u32;
                cand.push((
                    CoarseEdge {
                        a: p,
                        b: q,
                        odd: o,
                        tris: [ti, NONE],
                        opp: [opp, NONE],
                    },
                    false,
                ));
            } else {
                let (e, bad) = &mut cand[s as usize];
                if e.tris[1] == NONE && e.a == q && e.b == p {
                    e.tris[1] = ti;
                    e.opp[1] = opp;
                } else {
                    *bad = true;
                }
            }
        }
    }

    let (on_border, hole) = border_loops(nv, tris, topo);

    // Explained odd vertices.
    let mut odd_ok = vec![false; nv];
    let mut degenerate = vec![false; nv];
    for (e, bad) in &cand {
        let o = e.odd as usize;
        if *bad
            || hole[o]
            || vlabel[o] != V_ODD
            || vlabel[e.a as usize] != V_EVEN
            || vlabel[e.b as usize] != V_EVEN
        {
            continue;
        }
        let n = topo.faces_of(e.odd).len();
        let fits = if on_border[o] {
            n == 3 && e.tris[1] == NONE
        } else {
            n == 6 && e.tris[1] != NONE
        };
        if !fits {
            continue;
        }
        if positions[e.a as usize] == positions[e.b as usize] {
            degenerate[o] = true;
            continue;
        }
        odd_ok[o] = true;
    }
    // Explained vertices: explained odd ones, and even ones whose faces are all
    // in complete blocks and whose neighbours are all explained odd vertices.
    let mut explained = odd_ok.clone();
    for v in 0..nv {
        if vlabel[v] != V_EVEN || hole[v] {
            continue;
        }
        let faces = topo.faces_of(v as u32);
        explained[v] = !faces.is_empty()
            && faces.iter().all(|&f| {
                in_block[f as usize]
                    && tris[f as usize]
                        .iter()
                        .all(|&w| w as usize == v || odd_ok[w as usize])
            });
    }

    let is_even: Vec<bool> = vlabel.iter().map(|&l| l == V_EVEN).collect();
    let edges: Vec<CoarseEdge> = (0..nv)
        .filter(|&v| odd_ok[v])
        .map(|v| cand[slot[v] as usize].0)
        .collect();

    // Damage regions: unexplained vertices joined along fine edges.
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    for t in tris {
        for k in 0..3 {
            let (u, w) = (t[k], t[(k + 1) % 3]);
            if !explained[u as usize] && !explained[w as usize] {
                union(&mut parent, u, w);
            }
        }
    }
    let mut region_of = vec![NONE; nv];
    let mut damage: Vec<Damage> = Vec::new();
    let mut flags: Vec<(bool, bool, usize)> = Vec::new(); // (faces missing, degenerate, border vertices)
    for v in 0..nv {
        if explained[v] {
            continue;
        }
        let r = find(&mut parent, v as u32) as usize;
        if region_of[r] == NONE {
            region_of[r] = damage.len() as u32;
            damage.push(Damage {
                faces: Vec::new(),
                vertices: Vec::new(),
                reason: DamageReason::ConnectivityChanged,
            });
            flags.push((false, false, 0));
        }
        let i = region_of[r] as usize;
        damage[i].vertices.push(v as u32);
        flags[i].0 |= hole[v] || topo.faces_of(v as u32).is_empty();
        flags[i].1 |= degenerate[v];
        flags[i].2 += on_border[v] as usize;
    }
    for f in 0..nf {
        if !in_block[f] {
            // Every vertex of such a face is unexplained.
            let r = find(&mut parent, tris[f][0]) as usize;
            damage[region_of[r] as usize].faces.push(f as u32);
        }
    }
    for (d, &(missing, degenerate, border)) in damage.iter_mut().zip(&flags) {
        d.reason = if missing || 4 * border >= d.vertices.len() {
            DamageReason::FacesMissing
        } else if d.vertices.len() > IRREGULAR_PATCH_VERTICES {
            DamageReason::IrregularPatch
        } else if d.faces.is_empty() && degenerate {
            DamageReason::DegenerateEdge
        } else {
            DamageReason::ConnectivityChanged
        };
    }

    Decomposition {
        is_even,
        edges,
        coarse_triangles,
        components,
        tie_broken_components: alternatives.len(),
        damage,
        partial: true,
        roles: role,
        alternatives,
    }
}
