//! Recovery of one level of 1-to-4 subdivision connectivity from the faces alone.
//!
//! In a 1-to-4 split of a coarse triangle (A, B, C) with edge midpoints ab, bc,
//! ca, the four fine faces are three *corner* faces (A, ab, ca), (ab, B, bc),
//! (ca, bc, C), each with one even vertex, and one *central* face (ab, bc, ca).
//! Knowing the role of one face fixes the role of every face of its component:
//! a central face's three neighbours are corners whose even vertex is the one
//! off the shared edge; a corner's neighbour across its odd-odd edge is central,
//! and its neighbours across the two edges at its even vertex are corners with
//! the same even vertex. So a component has at most four labelings (the seed face
//! is central, or a corner with its even vertex at one of its three corners); we
//! propagate each and keep those that are consistent. The set of valid labelings
//! does not depend on the seed, the vertex order, the face order or the rotation
//! of face indices, and neither does the result.
//!
//! # Tie rule
//! Where more than one labeling is valid (e.g. every vertex of valence 6, as on a
//! regular torus: four labelings, and no geometric signal reliably separates
//! them), the keyless [`decompose`] takes the labeling with the smallest wavelet
//! energy `sum |c_i|^2 / sum |e_i|^2`, summed in a canonical order (so the choice
//! is invariant to vertex and face order and to similarity transforms), and the
//! other labelings are kept as alternatives. Sealing uses that choice.
//! Verification (which has the key) tries every alternative of an ambiguous
//! component and keeps the one under which the most coarse edges are valid: on
//! a sealed mesh that is the sealed labeling (all edges valid, against about
//! 1/M for any other), so the choice is the same before and after sealing, and
//! after any similarity transform or reordering.
//!
//! # Partial decomposition
//! [`decompose`], [`decompose_with`] and [`decompose_parts`] are strict: a
//! mesh that is not semi-regular everywhere is an [`Error::NotSemiRegular`]
//! (sealing needs that). [`decompose_partial`] never fails on a manifold,
//! consistently oriented mesh: components with a valid labeling are
//! decomposed exactly as above, and where the structure breaks the faces and
//! vertices no labeling explains are returned as [`Damage`] regions (see
//! [`partial`]).

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::topology::{Topology, NONE};

mod labels;
pub mod partial;
pub use partial::{Damage, DamageReason};

/// One coarse edge e_i = (a, b) of M1 and its odd vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CoarseEdge {
    /// Even end points (fine-mesh vertex indices); a -> b follows the winding of `tris[0]`.
    pub a: u32,
    pub b: u32,
    /// The odd vertex inserted on this edge.
    pub odd: u32,
    /// Incident coarse triangles (index into `coarse_triangles`), `NONE` on a boundary.
    pub tris: [u32; 2],
    /// The coarse vertex opposite the edge in each incident coarse triangle.
    pub opp: [u32; 2],
}

impl CoarseEdge {
    pub fn is_boundary(&self) -> bool {
        self.tris[1] == NONE
    }
}

/// The decomposition M0 -> (M1, odd vertices).
#[derive(Clone, Debug, PartialEq)]
pub struct Decomposition {
    /// Per fine vertex: kept in M1 (even) or inserted (odd). In a partial
    /// decomposition a damaged vertex is `true` when a complete 1-to-4 block
    /// makes it even (and `false` otherwise); only explained vertices are
    /// certainly one or the other, see [`Decomposition::damage`].
    pub is_even: Vec<bool>,
    /// Coarse edges, sorted by their odd vertex index.
    pub edges: Vec<CoarseEdge>,
    /// Coarse triangles in fine-mesh vertex indices, with the fine mesh's winding.
    pub coarse_triangles: Vec<[u32; 3]>,
    /// Connected components of the fine mesh.
    pub components: usize,
    /// Components with more than one valid labeling (chosen by the tie rule).
    pub tie_broken_components: usize,
    /// Regions where the 1-to-4 structure could not be recovered (only from
    /// [`decompose_partial`]; always empty from the strict functions). Their
    /// vertices have no entry in `edges`, or are even vertices with an
    /// unexplained incident coarse edge.
    pub damage: Vec<Damage>,
    /// Made by [`decompose_partial`] (alternatives are rebuilt the same way).
    pub(crate) partial: bool,
    /// Face roles of the chosen labeling (internal).
    pub(crate) roles: Vec<u8>,
    /// The valid labelings of each ambiguous component, lowest energy first.
    pub(crate) alternatives: Vec<Alternative>,
}

/// All valid labelings of one ambiguous component.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Alternative {
    pub faces: Vec<u32>,
    pub options: Vec<Vec<u8>>,
}

impl Decomposition {
    /// Number of valid labelings of each ambiguous component.
    pub fn alternative_counts(&self) -> Vec<usize> {
        self.alternatives.iter().map(|a| a.options.len()).collect()
    }

    /// The decomposition with labeling `choice[i]` (an index below
    /// `alternative_counts()[i]`) for ambiguous component i; all zeros gives
    /// `self` back. The key-based choice of verification goes through this.
    pub fn alternative(
        &self,
        positions: &[[f64; 3]],
        tris: &[[u32; 3]],
        topo: &Topology,
        choice: &[usize],
    ) -> Result<Decomposition> {
        self.with_choice(positions, tris, topo, choice)
    }

    /// The decomposition with option `choice[i]` for ambiguous component i.
    pub(crate) fn with_choice(
        &self,
        positions: &[[f64; 3]],
        tris: &[[u32; 3]],
        topo: &Topology,
        choice: &[usize],
    ) -> Result<Decomposition> {
        let mut role = self.roles.clone();
        for (alt, &c) in self.alternatives.iter().zip(choice) {
            for (i, &f) in alt.faces.iter().enumerate() {
                role[f as usize] = alt.options[c][i];
            }
        }
        if self.partial {
            let mut d = build_partial(
                positions,
                tris,
                topo,
                role,
                self.components,
                self.alternatives.clone(),
            );
            d.partial = true;
            return Ok(d);
        }
        build_output(
            positions,
            tris,
            topo,
            role,
            self.components,
            self.alternatives.clone(),
        )
    }

    /// Ambiguous component `i` alone (its faces in `alternatives[i]` order,
    /// its vertices renumbered) decomposed under each of its options: the
    /// tie rule judges each option on the component's own edges, so K
    /// ambiguous components cost one pass over each, not K over the mesh.
    /// Returns the component's positions, triangles, and one decomposition
    /// per option (None where an option does not build).
    #[allow(clippy::type_complexity)]
    pub(crate) fn component_options(
        &self,
        positions: &[[f64; 3]],
        tris: &[[u32; 3]],
        i: usize,
    ) -> Option<(Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<Option<Decomposition>>)> {
        let alt = self.alternatives.get(i)?;
        let mut index = std::collections::HashMap::with_capacity(alt.faces.len());
        let mut sub_pos = Vec::new();
        let sub_tris: Vec<[u32; 3]> = alt
            .faces
            .iter()
            .map(|&f| {
                tris[f as usize].map(|v| {
                    *index.entry(v).or_insert_with(|| {
                        sub_pos.push(positions[v as usize]);
                        (sub_pos.len() - 1) as u32
                    })
                })
            })
            .collect();
        let topo = Topology::build(sub_pos.len(), &sub_tris).ok()?;
        let whole = Alternative {
            faces: (0..sub_tris.len() as u32).collect(),
            options: alt.options.clone(),
        };
        let base = Decomposition {
            is_even: Vec::new(),
            edges: Vec::new(),
            coarse_triangles: Vec::new(),
            components: 1,
            tie_broken_components: 1,
            damage: Vec::new(),
            partial: self.partial,
            roles: alt.options[0].clone(),
            alternatives: vec![whole],
        };
        let options = (0..alt.options.len())
            .map(|o| base.with_choice(&sub_pos, &sub_tris, &topo, &[o]).ok())
            .collect();
        Some((sub_pos, sub_tris, options))
    }

    pub fn even_count(&self) -> usize {
        self.is_even.iter().filter(|&&e| e).count()
    }

    /// Per fine vertex: in some damage region.
    pub fn damaged_vertices(&self) -> Vec<bool> {
        let mut out = vec![false; self.is_even.len()];
        for d in &self.damage {
            for &v in &d.vertices {
                out[v as usize] = true;
            }
        }
        out
    }
}

const UNSET: u8 = 0;
const CENTER: u8 = 1;
/// Corner face whose even vertex is at corner k has role CORNER + k.
const CORNER: u8 = 2;

const L_UNSET: u8 = 0;
const L_EVEN: u8 = 1;
const L_ODD: u8 = 2;

/// Recover the decomposition of a mesh (validates topology first).
pub fn decompose(mesh: &Mesh) -> Result<Decomposition> {
    let topo = Topology::build(mesh.vertex_count(), mesh.triangles())?;
    decompose_with(mesh, &topo)
}

/// Same, with a topology already built for this mesh.
pub fn decompose_with(mesh: &Mesh, topo: &Topology) -> Result<Decomposition> {
    decompose_parts(mesh.positions(), mesh.triangles(), topo)
}

/// Same, from raw positions and triangles (already validated) and their topology.
pub fn decompose_parts(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
) -> Result<Decomposition> {
    decompose_parts_threads(positions, tris, topo, 1)
}

/// [`decompose_parts`] on up to `threads` threads (the calling thread
/// included): the same result for every thread count.
pub fn decompose_parts_threads(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
    threads: usize,
) -> Result<Decomposition> {
    let (role, ncomp, alternatives) = roles(positions, tris, topo, Mode::Strict, threads)?;
    build_output(positions, tris, topo, role, ncomp, alternatives)
}

/// Partial decomposition: never an error for a mesh that [`Topology::build`]
/// accepts (manifold, consistently oriented).
///
/// Where the 1-to-4 structure holds the result is the strict one: an intact
/// mesh gives exactly what [`decompose_parts`] gives, with `damage` empty.
/// Where it breaks (a flipped edge, deleted or added faces, a remeshed patch,
/// a hole, a part from another mesh) the faces and vertices that no
/// consistent labeling explains are returned in [`Decomposition::damage`],
/// one [`Damage`] per connected region with its [`DamageReason`], and the rest
/// is decomposed as before: same coarse edges, same even/odd labels. See
/// [`partial`] for the method.
///
/// Guarantees: every vertex is either explained (even, or odd with exactly one
/// entry in `edges`) or in exactly one damage region; every edge in `edges`
/// has both its coarse triangles complete (or is on a true coarse boundary);
/// the result as a set does not depend on vertex order, face order or index
/// rotation; time is linear in the mesh size.
pub fn decompose_partial(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
) -> Decomposition {
    decompose_partial_threads(positions, tris, topo, 1)
}

/// [`decompose_partial`] on up to `threads` threads (the calling thread
/// included): the same result for every thread count.
pub fn decompose_partial_threads(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
    threads: usize,
) -> Decomposition {
    partial_in_mode(positions, tris, topo, Mode::Partial, threads)
}

/// [`decompose_partial_threads`], doubting borders and damage: a component
/// with a border is labeled by the partial labeler even where a labeling
/// explains all of it, and a damaged component keeps the labelings that
/// explain at least half as much as the best as alternatives, however
/// little of it the best explains. A hole cut into a regular region (every
/// vertex of valence 6: a torus) can leave a rim that another labeling
/// takes for a coarse boundary, and that labeling is then the only one
/// that explains every face; a large remeshed patch there can leave a wrong
/// labeling explaining the most. The sealed one is among the alternatives.
/// For the verifier, when no seal reads under [`decompose_partial`]: the
/// alternatives are judged with the key.
pub(crate) fn decompose_partial_doubting(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
    threads: usize,
) -> Decomposition {
    partial_in_mode(positions, tris, topo, Mode::Doubt, threads)
}

fn partial_in_mode(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
    mode: Mode,
    threads: usize,
) -> Decomposition {
    let (role, ncomp, alternatives) = match roles(positions, tris, topo, mode, threads) {
        Ok(r) => r,
        Err(_) => unreachable!("the partial labeling never fails"),
    };
    let mut dec = build_partial(positions, tris, topo, role, ncomp, alternatives);
    dec.partial = true;
    dec
}

/// How [`roles`] labels.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Mode {
    /// An error where a component has no valid labeling.
    Strict,
    /// The partial labeler where a component has no valid labeling.
    Partial,
    /// The partial labeler also on every component with a border, its
    /// alternatives kept however little the best labeling explains.
    Doubt,
}

/// The role of every face: the single valid labeling of each component, the
/// tie rule's choice where there are several, and (when `partial`) the
/// partial labeler's where there is none; strict: the error of the first
/// component without a valid labeling, as the reference propagation gives it.
fn roles(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
    mode: Mode,
    threads: usize,
) -> Result<(Vec<u8>, usize, Vec<Alternative>)> {
    let can_be_odd = can_be_odd(positions.len(), tris, topo);
    let lab = labels::labels(tris, topo, &can_be_odd, threads);
    let ncomp = lab.valid.len();
    if mode == Mode::Strict {
        if let Some(c) = lab.valid.iter().position(|&m| m == 0) {
            return Err(reference_error(positions.len(), tris, topo, c));
        }
    }
    let labels::Labels {
        comp,
        perm,
        valid,
        chosen,
        mut role,
    } = lab;
    let mut alternatives = Vec::new();
    let doubt = mode == Mode::Doubt;
    if chosen.contains(&labels::LISTED) || doubt {
        let comps = Components::new(&comp, ncomp);
        // Components relabeled as damaged: those with a border, when doubting.
        let doubted: Vec<bool> = (0..ncomp)
            .map(|c| {
                doubt
                    && comps
                        .of(c)
                        .iter()
                        .any(|&f| topo.adj[f as usize].contains(&NONE))
            })
            .collect();
        let mut labeler = partial::Labeler::default();
        labeler.doubt = doubt;
        for c in (0..ncomp).filter(|&c| chosen[c] == labels::LISTED || doubted[c]) {
            let faces = comps.of(c);
            let roles = if valid[c] != 0 && !doubted[c] {
                let options: Vec<Vec<u8>> = (0..4u8)
                    .filter(|&s| valid[c] >> s & 1 == 1)
                    .map(|s| {
                        faces
                            .iter()
                            .map(|&f| labels::state(perm[f as usize], s) + 1)
                            .collect()
                    })
                    .collect();
                choose(options, faces, tris, positions, &mut alternatives)
            } else {
                labeler.label(faces, tris, topo, &can_be_odd, positions, &mut alternatives)
            };
            for (i, &f) in faces.iter().enumerate() {
                role[f as usize] = roles[i];
            }
        }
    }
    Ok((role, ncomp, alternatives))
}

/// The strict decomposition's error for component `c`, which has no valid
/// labeling: the reference propagation's message.
fn reference_error(nv: usize, tris: &[[u32; 3]], topo: &Topology, c: usize) -> Error {
    let (mut prep, comps) = Prep::new(nv, tris, topo);
    match prep.labelings(c, comps.of(c), tris, topo) {
        Err(e) => e,
        Ok(_) => unreachable!("component {c} has no valid labeling"),
    }
}

/// A vertex can be odd only with valence 6 inside or 4 (three faces) on a border.
fn can_be_odd(nv: usize, tris: &[[u32; 3]], topo: &Topology) -> Vec<bool> {
    let on_border = on_border(nv, tris, topo);
    (0..nv)
        .map(|v| {
            let n = topo.faces_of(v as u32).len();
            if on_border[v] {
                n == 3
            } else {
                n == 6
            }
        })
        .collect()
}

/// The reference propagation (one pass per hypothesis): the strict error
/// messages come from it, and tests compare the one-pass labeling with it.
struct Prep {
    /// A vertex can be odd only with valence 6 inside or 4 (three faces) on a border.
    can_be_odd: Vec<bool>,
    role: Vec<u8>,
    label: Vec<u8>,
    scratch: Scratch,
}

impl Prep {
    fn new(nv: usize, tris: &[[u32; 3]], topo: &Topology) -> (Prep, Components) {
        let (comp, ncomp) = topo.face_components();
        let prep = Prep {
            can_be_odd: can_be_odd(nv, tris, topo),
            role: vec![UNSET; tris.len()],
            label: vec![L_UNSET; nv],
            scratch: Scratch::default(),
        };
        (prep, Components::new(&comp, ncomp))
    }

    /// The valid labelings of one component (roles in the order of `faces`),
    /// or the strict decomposition's error.
    fn labelings(
        &mut self,
        c: usize,
        faces: &[u32],
        tris: &[[u32; 3]],
        topo: &Topology,
    ) -> Result<Vec<Vec<u8>>> {
        precheck(c, faces, tris, &self.can_be_odd)?;
        let seed = faces[0];
        let mut valid: Vec<Vec<u8>> = Vec::new();
        let mut best_failure: (usize, String) = (0, String::new());
        // Propagate each hypothesis in face order (cache-friendly). Which
        // hypotheses are valid does not depend on the order; only the reason a
        // failing one gives does.
        for hyp in [CENTER, CORNER, CORNER + 1, CORNER + 2] {
            let run = propagate_ordered(
                faces,
                hyp,
                tris,
                topo,
                &self.can_be_odd,
                &mut self.role,
                &mut self.label,
                &mut self.scratch,
            );
            match run {
                Ok(()) => valid.push(faces.iter().map(|&f| self.role[f as usize]).collect()),
                Err((reached, why)) => {
                    if reached >= best_failure.0 {
                        best_failure = (reached, why);
                    }
                }
            }
            // Reset what this hypothesis touched.
            for &f in &self.scratch.faces {
                self.role[f as usize] = UNSET;
            }
            for &v in &self.scratch.verts {
                self.label[v as usize] = L_UNSET;
            }
        }
        if valid.is_empty() {
            return Err(Error::NotSemiRegular(format!(
                "component {c} ({} faces, containing face {seed}): no consistent 1-to-4 labeling: {}",
                faces.len(),
                best_failure.1
            )));
        }
        Ok(valid)
    }
}

/// Faces of each component, in face order (CSR).
struct Components {
    start: Vec<usize>,
    faces: Vec<u32>,
}

impl Components {
    /// From the component of each face (counting sort).
    fn new(comp: &[u32], ncomp: usize) -> Components {
        let mut start = vec![0usize; ncomp + 1];
        for &c in comp {
            start[c as usize + 1] += 1;
        }
        for c in 0..ncomp {
            start[c + 1] += start[c];
        }
        let mut faces = vec![0u32; comp.len()];
        let mut fill = start.clone();
        for (f, &c) in comp.iter().enumerate() {
            faces[fill[c as usize]] = f as u32;
            fill[c as usize] += 1;
        }
        Components { start, faces }
    }

    fn of(&self, c: usize) -> &[u32] {
        &self.faces[self.start[c]..self.start[c + 1]]
    }
}

/// Vertices on a border edge.
fn on_border(nv: usize, tris: &[[u32; 3]], topo: &Topology) -> Vec<bool> {
    let mut on_border = vec![false; nv];
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            if topo.adj[f][k] == NONE {
                on_border[t[k] as usize] = true;
                on_border[t[(k + 1) % 3] as usize] = true;
            }
        }
    }
    on_border
}

/// The tie rule: one valid labeling is taken; several are ordered by energy,
/// the lowest taken and all kept as an alternative.
fn choose(
    mut valid: Vec<Vec<u8>>,
    faces: &[u32],
    tris: &[[u32; 3]],
    positions: &[[f64; 3]],
    alternatives: &mut Vec<Alternative>,
) -> Vec<u8> {
    if valid.len() == 1 {
        return valid.pop().unwrap();
    }
    let mut scored: Vec<(f64, Vec<u8>)> = valid
        .into_iter()
        .map(|roles| (labeling_energy(faces, &roles, tris, positions), roles))
        .collect();
    scored.sort_by(|x, y| x.0.total_cmp(&y.0));
    let options: Vec<Vec<u8>> = scored.into_iter().map(|(_, r)| r).collect();
    let first = options[0].clone();
    alternatives.push(Alternative {
        faces: faces.to_vec(),
        options,
    });
    first
}

#[derive(Default)]
struct Scratch {
    faces: Vec<u32>,
    verts: Vec<u32>,
    queue: Vec<u32>,
}

fn precheck(c: usize, faces: &[u32], tris: &[[u32; 3]], can_be_odd: &[bool]) -> Result<()> {
    if faces.len() % 4 != 0 {
        return Err(Error::NotSemiRegular(format!(
            "component {c} has {} faces, not a multiple of 4",
            faces.len()
        )));
    }
    for &f in faces {
        let t = tris[f as usize];
        for k in 0..3 {
            let (u, v) = (t[k], t[(k + 1) % 3]);
            if !can_be_odd[u as usize] && !can_be_odd[v as usize] {
                return Err(Error::NotSemiRegular(format!(
                    "irregular vertices {} and {} are adjacent (an odd vertex has valence 6, or 4 on a border, \
                     and even vertices are never adjacent)",
                    u.min(v),
                    u.max(v)
                )));
            }
        }
    }
    Ok(())
}

fn corner_of(t: &[u32; 3], v: u32) -> usize {
    if t[0] == v {
        0
    } else if t[1] == v {
        1
    } else {
        2
    }
}

/// Propagate one hypothesis (the role of the component's first face) over the
/// component. The faces are swept in increasing index and each labelled face is
/// expanded when the sweep reaches it; a face labelled behind the sweep is
/// expanded at once (from a stack). Every labelled face is expanded exactly
/// once, and every constraint between neighbours is checked, so whether a
/// hypothesis is valid does not depend on the order; only the first conflict
/// found does. On failure: (faces reached, reason).
#[allow(clippy::too_many_arguments)]
fn propagate_ordered(
    faces: &[u32],
    hyp: u8,
    tris: &[[u32; 3]],
    topo: &Topology,
    can_be_odd: &[bool],
    role: &mut [u8],
    label: &mut [u8],
    s: &mut Scratch,
) -> std::result::Result<(), (usize, String)> {
    s.faces.clear();
    s.verts.clear();
    s.queue.clear();
    let seed = faces[0];
    role[seed as usize] = hyp;
    s.faces.push(seed);

    macro_rules! fail {
        ($($t:tt)*) => { return Err((s.faces.len(), format!($($t)*))) };
    }
    macro_rules! set_label {
        ($v:expr, $l:expr) => {{
            let v = $v;
            let cur = label[v as usize];
            if cur == L_UNSET {
                if $l == L_ODD && !can_be_odd[v as usize] {
                    fail!("vertex {v} would be odd but its valence is not 6 (4 on a border)");
                }
                label[v as usize] = $l;
                s.verts.push(v);
            } else if cur != $l {
                fail!("vertex {v} would be both even and odd");
            }
        }};
    }
    // `cursor`: the face the sweep is at; faces at or behind it go on the stack.
    macro_rules! assign {
        ($g:expr, $r:expr, $cursor:expr) => {{
            let g = $g;
            let r = $r;
            let cur = role[g as usize];
            if cur == UNSET {
                role[g as usize] = r;
                s.faces.push(g);
                if g <= $cursor {
                    s.queue.push(g);
                }
            } else if cur != r {
                fail!(
                    "face {g} would be both {} and {}",
                    role_name(cur),
                    role_name(r)
                );
            }
        }};
    }

    for &cursor in faces {
        if role[cursor as usize] == UNSET {
            continue;
        }
        let mut next = Some(cursor);
        while let Some(f) = next {
            let t = tris[f as usize];
            let a = topo.adj[f as usize];
            let r = role[f as usize];
            if r == CENTER {
                for k in 0..3 {
                    set_label!(t[k], L_ODD);
                    let g = a[k];
                    if g == NONE {
                        fail!("face {f} would be central but touches the border");
                    }
                    let h = tris[g as usize];
                    let far = (0..3)
                        .find(|&i| h[i] != t[k] && h[i] != t[(k + 1) % 3])
                        .unwrap();
                    assign!(g, CORNER + far as u8, cursor);
                }
            } else {
                let k = (r - CORNER) as usize;
                let even = t[k];
                set_label!(even, L_EVEN);
                set_label!(t[(k + 1) % 3], L_ODD);
                set_label!(t[(k + 2) % 3], L_ODD);
                let g = a[(k + 1) % 3];
                if g == NONE {
                    fail!("face {f} would be a corner face whose odd-odd edge is on the border");
                }
                assign!(g, CENTER, cursor);
                for e in [k, (k + 2) % 3] {
                    let g = a[e];
                    if g != NONE {
                        let c = corner_of(&tris[g as usize], even);
                        assign!(g, CORNER + c as u8, cursor);
                    }
                }
            }
            next = s.queue.pop();
        }
    }
    Ok(())
}

fn role_name(r: u8) -> &'static str {
    if r == CENTER {
        "central"
    } else {
        "a corner with another even vertex"
    }
}

/// sum |c|^2 / sum |e|^2 over the coarse edges of one labeling (each odd vertex
/// once, from the corner faces that hold it at corner k+1).
fn labeling_energy(faces: &[u32], roles: &[u8], tris: &[[u32; 3]], pos: &[[f64; 3]]) -> f64 {
    // Each odd vertex o = t[k+1] of corner face (even a = t[k]) lies on edge (a, b)
    // where b is the even vertex of the corner face across edge (t[k], t[k+1]),
    // i.e. the other end. Collect (a, o) pairs and join them per o.
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(faces.len());
    for (i, &f) in faces.iter().enumerate() {
        let r = roles[i];
        if r >= CORNER {
            let k = (r - CORNER) as usize;
            let t = tris[f as usize];
            pairs.push((t[(k + 1) % 3], t[k]));
            pairs.push((t[(k + 2) % 3], t[k]));
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    // Per-edge terms, summed in sorted order so the float result does not
    // depend on face or vertex order.
    let mut terms: Vec<(f64, f64)> = Vec::with_capacity(pairs.len() / 2);
    let mut i = 0;
    while i + 1 < pairs.len() {
        if pairs[i].0 == pairs[i + 1].0 {
            let o = pos[pairs[i].0 as usize];
            let a = pos[pairs[i].1 as usize];
            let b = pos[pairs[i + 1].1 as usize];
            let mut c2 = 0.0;
            let mut e2 = 0.0;
            for k in 0..3 {
                let m = 0.5 * (a[k] + b[k]);
                c2 += (o[k] - m) * (o[k] - m);
                e2 += (b[k] - a[k]) * (b[k] - a[k]);
            }
            terms.push((c2, e2));
            i += 2;
        } else {
            i += 1;
        }
    }
    terms.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    let num: f64 = terms.iter().map(|t| t.0).sum();
    let den: f64 = terms.iter().map(|t| t.1).sum();
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

fn build_output(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
    role: Vec<u8>,
    components: usize,
    alternatives: Vec<Alternative>,
) -> Result<Decomposition> {
    build_or_return(positions, tris, topo, role, components, alternatives).map_err(|e| e.0)
}

/// The strict output where the roles allow it (every face labelled and the
/// strict checks pass: then exactly what the strict functions give), else the
/// partial one.
fn build_partial(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
    role: Vec<u8>,
    components: usize,
    alternatives: Vec<Alternative>,
) -> Decomposition {
    if role.contains(&UNSET) {
        return partial::build(positions, tris, topo, role, components, alternatives);
    }
    match build_or_return(positions, tris, topo, role, components, alternatives) {
        Ok(d) => d,
        Err((_, role, alternatives)) => {
            partial::build(positions, tris, topo, role, components, alternatives)
        }
    }
}

/// [`build_output`], giving the roles and alternatives back with the error
/// (so the partial decomposition can take over without copying them first).
fn build_or_return(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
    role: Vec<u8>,
    components: usize,
    alternatives: Vec<Alternative>,
) -> std::result::Result<Decomposition, (Error, Vec<u8>, Vec<Alternative>)> {
    match strict_parts(positions, tris, topo, &role) {
        Ok((is_even, edges, coarse_triangles)) => Ok(Decomposition {
            is_even,
            edges,
            coarse_triangles,
            components,
            tie_broken_components: alternatives.len(),
            damage: Vec::new(),
            partial: false,
            roles: role,
            alternatives,
        }),
        Err(e) => Err((e, role, alternatives)),
    }
}

type Parts = (Vec<bool>, Vec<CoarseEdge>, Vec<[u32; 3]>);

fn strict_parts(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    topo: &Topology,
    role: &[u8],
) -> Result<Parts> {
    let nv = positions.len();
    let mut is_even = vec![false; nv];
    for (f, &r) in role.iter().enumerate() {
        if r >= CORNER {
            is_even[tris[f][(r - CORNER) as usize] as usize] = true;
        }
    }
    let mut edge_of_odd = vec![NONE; nv];
    let mut n_odd = 0u32;
    for v in 0..nv {
        if !is_even[v] {
            edge_of_odd[v] = n_odd;
            n_odd += 1;
        }
    }
    let mut edges = vec![
        CoarseEdge {
            a: NONE,
            b: NONE,
            odd: 0,
            tris: [NONE; 2],
            opp: [NONE; 2]
        };
        n_odd as usize
    ];
    for v in 0..nv {
        if !is_even[v] {
            edges[edge_of_odd[v] as usize].odd = v as u32;
        }
    }
    let mut coarse_triangles = Vec::with_capacity(tris.len() / 4);
    for (f, &r) in role.iter().enumerate() {
        if r != CENTER {
            continue;
        }
        let t = tris[f];
        // Even vertex across each edge (t[k], t[k+1]) of the central face.
        let mut across = [0u32; 3];
        for k in 0..3 {
            let g = topo.adj[f][k] as usize;
            let gr = role[g];
            across[k] = tris[g][(gr - CORNER) as usize];
        }
        // (A, B, C) = (across edge 2, across edge 0, across edge 1); o_AB = t[0], o_BC = t[1], o_CA = t[2].
        let (a, b, c) = (across[2], across[0], across[1]);
        if a == b || b == c || c == a {
            return Err(Error::NotSemiRegular(format!(
                "the coarse triangle of central face {f} repeats vertex {}",
                if a == b || a == c { a } else { b }
            )));
        }
        let ti = coarse_triangles.len() as u32;
        coarse_triangles.push([a, b, c]);
        for (o, (p, q, opp)) in [(t[0], (a, b, c)), (t[1], (b, c, a)), (t[2], (c, a, b))] {
            let e = &mut edges[edge_of_odd[o as usize] as usize];
            if e.tris[0] == NONE {
                e.a = p;
                e.b = q;
                e.tris[0] = ti;
                e.opp[0] = opp;
            } else if e.tris[1] == NONE && e.a == q && e.b == p {
                e.tris[1] = ti;
                e.opp[1] = opp;
            } else {
                return Err(Error::NotSemiRegular(format!(
                    "odd vertex {o} does not lie between exactly two even vertices that are opposite in its ring"
                )));
            }
        }
    }
    for e in &edges {
        if e.tris[0] == NONE {
            return Err(Error::NotSemiRegular(format!(
                "odd vertex {} belongs to no coarse triangle",
                e.odd
            )));
        }
        let border = topo.faces_of(e.odd).len() == 3;
        if border != e.is_boundary() {
            return Err(Error::NotSemiRegular(format!(
                "odd vertex {} is {} the border but its coarse edge is not",
                e.odd,
                if border { "on" } else { "off" }
            )));
        }
        let (pa, pb) = (positions[e.a as usize], positions[e.b as usize]);
        if pa == pb {
            return Err(Error::ZeroLengthCoarseEdge {
                a: e.a.min(e.b),
                b: e.a.max(e.b),
            });
        }
    }
    Ok((is_even, edges, coarse_triangles))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    /// The roles of the reference propagation (one pass per hypothesis, as
    /// before the one-pass labeling), strict or partial.
    fn reference_roles(
        positions: &[[f64; 3]],
        tris: &[[u32; 3]],
        topo: &Topology,
        partial: bool,
    ) -> Result<(Vec<u8>, usize, Vec<Alternative>)> {
        let (mut prep, comps) = Prep::new(positions.len(), tris, topo);
        let ncomp = comps.start.len() - 1;
        let mut alternatives = Vec::new();
        let mut labeler = partial::Labeler::default();
        for c in 0..ncomp {
            let faces = comps.of(c);
            let chosen = match prep.labelings(c, faces, tris, topo) {
                Ok(valid) => choose(valid, faces, tris, positions, &mut alternatives),
                Err(e) if !partial => return Err(e),
                Err(_) => labeler.label(
                    faces,
                    tris,
                    topo,
                    &prep.can_be_odd,
                    positions,
                    &mut alternatives,
                ),
            };
            for (i, &f) in faces.iter().enumerate() {
                prep.role[f as usize] = chosen[i];
            }
        }
        Ok((prep.role, ncomp, alternatives))
    }

    /// A flipped interior edge of face f (its edge k): the two faces on it
    /// take the other diagonal.
    fn flip(tris: &mut [[u32; 3]], topo: &Topology, f: usize, k: usize) {
        let g = topo.adj[f][k] as usize;
        let t = tris[f];
        let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        let h = tris[g];
        let d = *h.iter().find(|&&x| x != a && x != b).unwrap();
        tris[f] = [c, a, d];
        tris[g] = [d, b, c];
    }

    /// The one-pass labeling gives the reference propagation's roles, tie
    /// alternatives and strict errors, on intact, ambiguous, multi-component
    /// and damaged meshes.
    #[test]
    fn one_pass_labeling_matches_the_reference() {
        let a = shapes::icosphere(3, 0.05, 1);
        let b = shapes::torus(8, 6, 2, 0.05, 2, false);
        let meshes = [
            shapes::icosphere(3, 0.05, 1),
            shapes::tetrasphere(3, 0.04, 3),
            shapes::patch(4, 2, 0.1, 3),
            shapes::torus(6, 5, 2, 0.1, 4, true),
            shapes::torus(8, 6, 2, 0.05, 2, false),
            shapes::union(&a, &shapes::union(&b, &a, [3.0, 0.0, 0.0]), [0.0, 3.0, 0.0]),
        ];
        let mut checked = 0;
        for m in &meshes {
            let pos = m.positions();
            for flips in 0..4usize {
                let mut tris = m.triangles().to_vec();
                let topo0 = Topology::build(pos.len(), &tris).unwrap();
                for i in 0..flips {
                    let f = (i * 7919 + 13) % tris.len();
                    flip(&mut tris, &topo0, f, i % 3);
                }
                let Ok(topo) = Topology::build(pos.len(), &tris) else {
                    continue;
                };
                for partial in [false, true] {
                    let reference = reference_roles(pos, &tris, &topo, partial);
                    for threads in [1, 2, 3] {
                        let mode = if partial { Mode::Partial } else { Mode::Strict };
                        let fast = roles(pos, &tris, &topo, mode, threads);
                        assert_eq!(
                            fast, reference,
                            "flips {flips}, partial {partial}, {threads} threads"
                        );
                    }
                    checked += 1;
                }
                // Doubting: the same for every thread count, and the partial
                // roles where there is no border (only alternatives added).
                let doubted = roles(pos, &tris, &topo, Mode::Doubt, 1).unwrap();
                for threads in [2, 3] {
                    let again = roles(pos, &tris, &topo, Mode::Doubt, threads).unwrap();
                    assert_eq!(doubted, again, "flips {flips}, doubting, {threads} threads");
                }
                if !topo.adj.iter().any(|a| a.contains(&NONE)) {
                    let partial = roles(pos, &tris, &topo, Mode::Partial, 1).unwrap();
                    assert_eq!(
                        (&doubted.0, doubted.1),
                        (&partial.0, partial.1),
                        "flips {flips}, doubting without a border"
                    );
                }
            }
        }
        assert!(checked >= 40, "{checked}");
    }
}
