//! Blind verification. Each coarse edge is valid, invalid or undecidable (its
//! tolerance cannot decide); an odd vertex takes its edge's state, an even
//! vertex is invalid if any incident coarse edge is (else undecidable if any
//! is). The mesh is authentic only when every edge is decided valid (and, for
//! the keyed scheme, the seal's identity and recorded structure match):
//! verification fails closed.

mod keyed;
mod paper;
mod provenance;
mod structure;

use crate::error::Result;
use crate::keys::KeySet;
use crate::mesh::Mesh;
use crate::params::{Params, Scheme};
use crate::report::{EdgeState, Region, Report, Verdict};
use crate::subdivision::CoarseEdge;

/// Verify `mesh` against `keys`. The keyed scheme reads the mode the mesh was
/// sealed with from the mesh itself; `params` must name the same scheme and M.
pub fn verify(mesh: &Mesh, keys: &KeySet, params: &Params) -> Result<Report> {
    params.validate()?;
    match params.scheme {
        Scheme::Paper => paper::verify(mesh, keys, params),
        Scheme::Keyed => keyed::verify(mesh, keys, params),
    }
}

/// The tie rule with the key: for each component with several valid
/// labelings (a regular torus), the labeling under which the most coarse edges
/// are valid, one component at a time (they are independent). `judge` judges
/// a whole decomposition; `valid` counts its valid edges. Returns the chosen
/// decomposition and its judgement.
pub(crate) fn tie_rule<R>(
    dec: crate::subdivision::Decomposition,
    mesh: &Mesh,
    topo: &crate::topology::Topology,
    judge: impl Fn(&crate::subdivision::Decomposition) -> R,
    valid: impl Fn(&R) -> usize,
) -> Result<(crate::subdivision::Decomposition, R)> {
    let mut best = judge(&dec);
    if dec.alternatives.is_empty() {
        return Ok((dec, best));
    }
    let (pos, tris) = (mesh.positions(), mesh.triangles());
    let mut choice = vec![0usize; dec.alternatives.len()];
    for i in 0..choice.len() {
        let mut pick = 0;
        for o in 1..dec.alternatives[i].options.len() {
            choice[i] = o;
            let Ok(d) = dec.with_choice(pos, tris, topo, &choice) else {
                continue;
            };
            let r = judge(&d);
            if valid(&r) > valid(&best) {
                best = r;
                pick = o;
            }
        }
        choice[i] = pick;
    }
    if choice.iter().all(|&c| c == 0) {
        return Ok((dec, best));
    }
    let dec = dec.with_choice(pos, tris, topo, &choice)?;
    let best = judge(&dec);
    Ok((dec, best))
}

/// Vertex states from edge states (the paper's dilation rule, three-valued).
pub(crate) fn vertex_states(n: usize, edges: &[CoarseEdge], state: &[EdgeState]) -> Vec<EdgeState> {
    let mut out = vec![EdgeState::Valid; n];
    for (e, &s) in edges.iter().zip(state) {
        if s == EdgeState::Valid {
            continue;
        }
        out[e.odd as usize] = s;
        for v in [e.a, e.b] {
            let cur = &mut out[v as usize];
            if *cur != EdgeState::Invalid {
                *cur = s;
            }
        }
    }
    out
}

/// How many edges are decided valid.
pub(crate) fn valid_count(state: &[EdgeState]) -> usize {
    state.iter().filter(|&&s| s == EdgeState::Valid).count()
}

/// The verdict of edge states: any invalid edge is tampering, else any
/// undecidable one makes the mesh indeterminate.
pub(crate) fn verdict_of(state: &[EdgeState]) -> Verdict {
    if state.contains(&EdgeState::Invalid) {
        Verdict::Tampered
    } else if state.contains(&EdgeState::Undecidable) {
        Verdict::Indeterminate
    } else {
        Verdict::Authentic
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = p;
    }
    x
}

/// [`regions`], each with the reason of the first damage region (broken
/// subdivision connectivity) it holds a vertex of.
pub(crate) fn regions_with_damage(
    mesh: &Mesh,
    state: &[EdgeState],
    dec: &crate::subdivision::Decomposition,
) -> Vec<Region> {
    let mut out = regions(mesh, state);
    if dec.damage.is_empty() {
        return out;
    }
    let mut reason_of = vec![None; state.len()];
    for d in &dec.damage {
        for &v in &d.vertices {
            reason_of[v as usize].get_or_insert(d.reason);
        }
    }
    for r in &mut out {
        r.damage = r.vertices.iter().find_map(|&v| reason_of[v as usize]);
    }
    out
}

/// Connected components of not-valid vertices along fine-mesh edges, ordered
/// by their lowest vertex.
pub(crate) fn regions(mesh: &Mesh, state: &[EdgeState]) -> Vec<Region> {
    let bad = |v: u32| state[v as usize] != EdgeState::Valid;
    if !(0..state.len() as u32).any(bad) {
        return Vec::new();
    }
    let mut parent: Vec<u32> = (0..state.len() as u32).collect();
    for t in mesh.triangles() {
        for k in 0..3 {
            let (u, v) = (t[k], t[(k + 1) % 3]);
            if bad(u) && bad(v) {
                let (ru, rv) = (find(&mut parent, u), find(&mut parent, v));
                if ru != rv {
                    parent[ru.max(rv) as usize] = ru.min(rv);
                }
            }
        }
    }
    let mut index_of_root = vec![u32::MAX; state.len()];
    let mut out: Vec<Region> = Vec::new();
    let pos = mesh.positions();
    for v in 0..state.len() as u32 {
        if !bad(v) {
            continue;
        }
        let root = find(&mut parent, v);
        if index_of_root[root as usize] == u32::MAX {
            index_of_root[root as usize] = out.len() as u32;
            out.push(Region {
                vertices: Vec::new(),
                bbox_min: [f64::INFINITY; 3],
                bbox_max: [f64::NEG_INFINITY; 3],
                undecidable: true,
                damage: None,
            });
        }
        let r = &mut out[index_of_root[root as usize] as usize];
        r.vertices.push(v);
        r.undecidable &= state[v as usize] == EdgeState::Undecidable;
        let p = pos[v as usize];
        for k in 0..3 {
            r.bbox_min[k] = r.bbox_min[k].min(p[k]);
            r.bbox_max[k] = r.bbox_max[k].max(p[k]);
        }
    }
    out
}
