//! Blind verification. Each coarse edge is valid, invalid or undecidable (its
//! tolerance cannot decide); an odd vertex takes its edge's state, an even
//! vertex is invalid if any incident coarse edge is (else undecidable if any
//! is). The mesh is authentic only when every edge is decided valid (and, for
//! the keyed scheme, the seal's identity and recorded structure match):
//! verification fails closed.

mod keyed;
mod paper;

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
