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
use crate::params::{Params, Primitives, Scheme};
use crate::progress::Tracker;
use crate::report::{EdgeState, Region, Report, SettingsMismatch, Verdict};
use crate::subdivision::CoarseEdge;

/// Verify `mesh` against `keys`. The keyed scheme reads the mode the mesh was
/// sealed with (precision, translation budget, cell level) from the mesh
/// itself. The settings that the mesh does not record travel with the seal
/// too: when the given ones fail (keyed: no seal header found; paper: most
/// edges invalid), or ask for the paper's two primitives, the verifier tries
/// the others (the keyed scheme with the calibrated defaults, the paper
/// preset with two and three primitives) and names what it finds in
/// [`Report::settings_mismatch`] and [`Report::reason`]. A mismatch never
/// makes the check weaker: a keyed seal is judged by the keyed scheme, a
/// three-primitive paper seal with three, and a paper seal is never authentic
/// under keyed settings.
pub fn verify(mesh: &Mesh, keys: &KeySet, params: &Params) -> Result<Report> {
    verify_tracked(mesh, keys, params, &mut Tracker::none())
}

/// [`verify`], reporting progress to `progress` (the fraction done, see
/// [`crate::progress`]): at most 100 calls on the calling thread, fractions
/// never decreasing, the last one exactly 1.0 on success. Returning `false`
/// cancels: the call returns [`crate::Error::Cancelled`] (no report: a
/// cancelled verification says nothing about the mesh).
pub fn verify_with_progress(
    mesh: &Mesh,
    keys: &KeySet,
    params: &Params,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<Report> {
    verify_tracked(mesh, keys, params, &mut Tracker::new(progress))
}

fn verify_tracked(
    mesh: &Mesh,
    keys: &KeySet,
    params: &Params,
    tracker: &mut Tracker,
) -> Result<Report> {
    params.validate()?;
    let report = match params.scheme {
        Scheme::Paper => paper::verify(mesh, keys, params, tracker)?,
        Scheme::Keyed => keyed::verify(mesh, keys, params, tracker)?,
    };
    // The search for the seal's settings (rare) reports no progress.
    let out = settings_of_the_seal(mesh, keys, params, report)?;
    tracker.finish();
    Ok(out)
}

/// The given settings fail in a way that other settings could explain.
fn failing(r: &Report) -> bool {
    match r.scheme {
        Scheme::Keyed => r.identity.is_none() && r.verdict != Verdict::Authentic,
        Scheme::Paper => 2 * r.invalid_edge_count() > r.coarse_edge_count(),
    }
}

/// Most coarse edges decided valid: these settings are the seal's.
fn carries(r: &Report) -> bool {
    r.coarse_edge_count() > 0 && 2 * valid_count(&r.edge_state) > r.coarse_edge_count()
}

/// A keyed report that found a seal: its header (a keyed MAC), or an
/// anonymous seal's values on most edges.
fn keyed_seal_found(r: &Report) -> bool {
    r.identity.is_some() || (!r.likely_wrong_key && carries(r))
}

fn named(mut r: Report, m: SettingsMismatch) -> Report {
    r.settings_mismatch = Some(m);
    r.reason = Some(match r.reason.take() {
        Some(why) => format!("{}; {why}", m.describe()),
        None => m.describe().to_string(),
    });
    r
}

/// [`verify`]'s search for the settings the mesh was sealed with.
fn settings_of_the_seal(mesh: &Mesh, keys: &KeySet, params: &Params, r: Report) -> Result<Report> {
    let keyed_defaults = Params {
        threads: params.threads,
        ..Params::calibrated()
    };
    let paper_with = |primitives| Params {
        primitives,
        threads: params.threads,
        ..Params::paper()
    };
    match params.scheme {
        Scheme::Keyed if failing(&r) => {
            if (params.symbols, params.descriptor_cells)
                != (keyed_defaults.symbols, keyed_defaults.descriptor_cells)
            {
                let alt = keyed::verify(mesh, keys, &keyed_defaults, &mut Tracker::none())?;
                if keyed_seal_found(&alt) {
                    return Ok(named(alt, SettingsMismatch::SealedKeyedDefaults));
                }
            }
            for primitives in [Primitives::Three, Primitives::Two] {
                if carries(&paper::verify(
                    mesh,
                    keys,
                    &paper_with(primitives),
                    &mut Tracker::none(),
                )?) {
                    // Judged as given (fail closed): the paper's code book is
                    // forgeable, so the keyed verifier never accepts it.
                    return Ok(named(r, SettingsMismatch::SealedPaper(primitives)));
                }
            }
            Ok(r)
        }
        Scheme::Paper => {
            if failing(&r) {
                let alt = keyed::verify(mesh, keys, &keyed_defaults, &mut Tracker::none())?;
                if keyed_seal_found(&alt) {
                    return Ok(named(alt, SettingsMismatch::SealedKeyed));
                }
            }
            match params.primitives {
                // Not authentic with three: was it sealed with two?
                Primitives::Three if !r.authentic => {
                    let two = Params {
                        primitives: Primitives::Two,
                        ..params.clone()
                    };
                    let alt = paper::verify(mesh, keys, &two, &mut Tracker::none())?;
                    let (v2, v3) = (valid_count(&alt.edge_state), valid_count(&r.edge_state));
                    if carries(&alt) && 2 * v3 < v2 {
                        return Ok(named(r, SettingsMismatch::SealedTwoPrimitives));
                    }
                    Ok(r)
                }
                // Two primitives pass on a three-primitive seal too: check the third.
                Primitives::Two => {
                    let three = Params {
                        primitives: Primitives::Three,
                        ..params.clone()
                    };
                    let alt = paper::verify_confirming(mesh, keys, &three, &r)?;
                    if carries(&alt) && phi_beyond_chance(&alt, &r, params.symbols) {
                        return Ok(named(alt, SettingsMismatch::SealedThreePrimitives));
                    }
                    Ok(r)
                }
                Primitives::Three => Ok(r),
            }
        }
        Scheme::Keyed => Ok(r),
    }
}

/// Whether the three-primitive reading `three` of a mesh that the two-primitive
/// reading `two` judged confirms `two`'s valid edges far beyond chance. A
/// two-primitive seal's phi agrees with its edge's symbol one time in M, so
/// with few symbols most edges may agree by chance: at M = 2 a 30-edge
/// two-primitive seal was judged with three and read tampered. A seal made
/// with three primitives confirms nearly all of them.
fn phi_beyond_chance(three: &Report, two: &Report, symbols: u32) -> bool {
    let trials = valid_count(&two.edge_state) as f64;
    let confirmed = valid_count(&three.edge_state) as f64;
    let p = 1.0 / symbols.max(1) as f64;
    let chance = p * trials;
    let sigma = (trials * p * (1.0 - p)).sqrt();
    confirmed >= chance + 0.5 * (trials - chance) && confirmed >= chance + 5.0 * sigma
}

/// Whole-mesh passes of the paper scheme's tie rule.
pub(crate) const PAPER_TIE_PASSES: usize = 16;

/// The tie rule with the key: for each component with several valid
/// labelings (a regular torus), the labeling under which the most coarse edges
/// are valid, one component at a time (they are independent). `judge` judges
/// a whole decomposition (an error, e.g. a cancellation, stops the rule);
/// `valid` counts its valid edges. Returns the chosen decomposition and its
/// judgement. The paper scheme's rule (the keyed scheme judges components on
/// their own edges): each try is a pass over the whole mesh, so at most
/// [`PAPER_TIE_PASSES`] are made, the largest components first; the others
/// keep their first labeling (a mesh of many small ambiguous components
/// would otherwise cost one pass per labeling of each).
pub(crate) fn tie_rule<R>(
    dec: crate::subdivision::Decomposition,
    mesh: &Mesh,
    topo: &crate::topology::Topology,
    mut judge: impl FnMut(&crate::subdivision::Decomposition) -> Result<R>,
    valid: impl Fn(&R) -> usize,
) -> Result<(crate::subdivision::Decomposition, R)> {
    let mut best = judge(&dec)?;
    if dec.alternatives.is_empty() {
        return Ok((dec, best));
    }
    let (pos, tris) = (mesh.positions(), mesh.triangles());
    let mut choice = vec![0usize; dec.alternatives.len()];
    let mut order: Vec<usize> = (0..choice.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(dec.alternatives[i].faces.len()));
    let mut passes = 0;
    for i in order {
        let mut pick = 0;
        for o in 1..dec.alternatives[i].options.len() {
            if passes == PAPER_TIE_PASSES {
                break;
            }
            passes += 1;
            choice[i] = o;
            let Ok(d) = dec.with_choice(pos, tris, topo, &choice) else {
                continue;
            };
            let r = judge(&d)?;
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
    let best = judge(&dec)?;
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
