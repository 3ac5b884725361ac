//! Paper scheme verification: decompose, re-derive the code books, extract the symbols
//! of every primitive; an edge is valid when they agree. Odd vertices take their
//! edge's validity; an even vertex is invalid when any incident coarse edge is.
//!
//! Precision-aware mode: every vertex may be off its exact position by
//! `tolerance_factor * u * |p|` (u the unit round-off of the mesh's effective
//! storage precision). Each primitive then gives an interval, each interval a
//! set of candidate symbols, and the edge is valid when the sets intersect for
//! some dither bin the gr interval reaches. Fail closed: where the tolerance
//! reaches every symbol (an interval of M cells or more, or more than
//! [`MAX_BINS`] dither bins), or phi cannot be measured in three-primitive
//! mode, the edge is undecidable, never valid.

use crate::codebook::{lattices, R_MAX};
use crate::error::Result;
use crate::keys::{DerivedKeys, KeySet};
use crate::mesh::Mesh;
use crate::params::{Params, Primitives};
use crate::primitives::{bin_of, frame, measure};
use crate::progress::Tracker;
use crate::quantizer::{symbols_of, ClassRange, SymbolSet};
use crate::report::{EdgeState, Report};
use crate::seal::ladder_position;
use crate::subdivision::{decompose_partial_threads, Decomposition};
use crate::topology::Topology;
use crate::wavelet::v3;

/// Beyond this many dither bins in a gr interval the edge cannot be judged:
/// undecidable (only reachable on degenerate coarse triangles).
const MAX_BINS: usize = 64;

/// Verify with the paper's code book (parameters already checked).
pub(super) fn verify(
    mesh: &Mesh,
    keys: &KeySet,
    params: &Params,
    tracker: &mut Tracker,
) -> Result<Report> {
    verify_over(mesh, keys, params, None, tracker)
}

/// [`verify`] with three primitives of a mesh that a two-primitive reading
/// `two` judged: an edge `two` found valid that only the third primitive
/// rejects is undecidable, not invalid (the seal may have had two primitives:
/// on a mesh whose edges all share one symbol and one phi cell, a
/// two-primitive seal agrees with phi on every edge but one, which then read
/// tampered).
pub(super) fn verify_confirming(
    mesh: &Mesh,
    keys: &KeySet,
    params: &Params,
    two: &Report,
) -> Result<Report> {
    let mut valid_odd = vec![false; mesh.vertex_count()];
    for (e, s) in two.edges.iter().zip(&two.edge_state) {
        valid_odd[e.odd as usize] = *s == EdgeState::Valid;
    }
    verify_over(mesh, keys, params, Some(&valid_odd), &mut Tracker::none())
}

fn verify_over(
    mesh: &Mesh,
    keys: &KeySet,
    params: &Params,
    valid_odd: Option<&[bool]>,
    tracker: &mut Tracker,
) -> Result<Report> {
    tracker.phase(0.0, 0.15)?;
    let threads = crate::parallel::thread_count(params.threads);
    let topo = Topology::build_threads(mesh.vertex_count(), mesh.triangles(), threads)?;
    tracker.phase(0.15, 0.4)?;
    // Where the 1-to-4 structure is broken the damage is located, the rest judged.
    let dec = decompose_partial_threads(mesh.positions(), mesh.triangles(), &topo, threads);
    tracker.phase(0.4, 1.0)?;
    let precision = mesh.effective_precision();
    let pos = mesh.positions();
    let factor = if params.precision_aware {
        params.tolerance_factor * precision.unit_roundoff()
    } else {
        0.0
    };
    let delta = |v: u32| factor * v3(pos[v as usize]).length();
    let derived = keys.derive(params);
    let levels = params.step_levels;
    let at: Vec<Params> = (0..levels).map(|k| params.level(k)).collect();
    // The ladder level is recomputed from M1; near a level boundary (where
    // rounding could tip it) the neighbour is tried too and the level with
    // fewer invalid edges, then more valid ones, kept ([`EdgeResults::rank`]).
    let check = |d: &Decomposition, k: u32| {
        let mut r = edge_validity(pos, d, &at[k as usize], &derived, &delta);
        if let Some(valid) = valid_odd {
            for (s, e) in r.state.iter_mut().zip(&d.edges) {
                if *s == EdgeState::Invalid && valid[e.odd as usize] {
                    *s = EdgeState::Undecidable;
                }
            }
        }
        r
    };
    let level_of = |d: &Decomposition| -> Result<(u32, EdgeResults)> {
        let x = ladder_position(pos, d, params);
        let k = (x.floor() as u32).min(levels - 1);
        let frac = x - x.floor();
        let mut best = (k, check(d, k));
        let neighbour = if frac < LEVEL_SLACK && k > 0 {
            Some(k - 1)
        } else if frac > 1.0 - LEVEL_SLACK && k + 1 < levels {
            Some(k + 1)
        } else {
            None
        };
        if let Some(n) = neighbour {
            let r = check(d, n);
            if r.rank() < best.1.rank() {
                best = (n, r);
            }
        }
        tracker.at(0.5)?;
        Ok(best)
    };

    let (dec, (level, result)) =
        super::tie_rule(dec, mesh, &topo, level_of, |r: &(u32, EdgeResults)| {
            r.1.valid_count()
        })?;
    Ok(build_report(
        mesh,
        dec,
        result,
        precision,
        &at[level as usize],
        level,
    ))
}

/// Fraction of a ladder level within which the neighbouring level is tried.
const LEVEL_SLACK: f64 = 0.02;

struct EdgeResults {
    state: Vec<EdgeState>,
    needing_tolerance: usize,
    without_phi: usize,
}

impl EdgeResults {
    fn valid_count(&self) -> usize {
        super::valid_count(&self.state)
    }

    /// Lower is the better reading of a ladder level: fewer invalid edges,
    /// then more valid ones. The seal's own level has no invalid edge on an
    /// unchanged copy, though its edges may be undecidable under the
    /// tolerance; a wrong level's symbols agree only by chance, and with few
    /// symbols a few do: ranked by valid edges alone, a level with 2 chance
    /// agreements beat the seal's level with every edge undecidable, and an
    /// unchanged seal read tampered.
    fn rank(&self) -> (usize, std::cmp::Reverse<usize>) {
        let invalid = self
            .state
            .iter()
            .filter(|s| **s == EdgeState::Invalid)
            .count();
        (invalid, std::cmp::Reverse(self.valid_count()))
    }
}

fn edge_validity(
    pos: &[[f64; 3]],
    dec: &Decomposition,
    params: &Params,
    derived: &DerivedKeys,
    delta: &(impl Fn(u32) -> f64 + Sync),
) -> EdgeResults {
    let want_phi = params.primitives == Primitives::Three;
    let tolerant = params.precision_aware;
    // The seal never leaves r below alpha_r * r_floor (it moves r toward a code
    // word at or above the floor), so an r that cannot reach that is invalid:
    // this keeps unsealed flat regions (c = 0) from passing on the tolerance.
    let r_min = params.alpha_r * params.r_floor * (1.0 - 1e-9);
    // Per edge: (state, valid only thanks to the tolerance, phi skipped).
    let judge = |edge: &crate::subdivision::CoarseEdge| -> (EdgeState, bool, bool) {
        let f = frame(pos, edge, params, want_phi, delta);
        let c = v3(pos[edge.odd as usize]) - f.mid;
        let ms = measure(c, delta(edge.odd), &f, params);
        let no_phi = want_phi && ms.phi.is_none();
        let (b_lo, b_hi) = (bin_of(f.gr_lo, params), bin_of(f.gr_hi, params));
        // Whether an interval met more than one cell or bin (else the tolerant
        // decision is the strict one and needs no second look).
        let mut widened = b_hi > b_lo;
        // An interval that reaches every symbol decides nothing.
        let mut covers_all = false;
        let ok = if ms.r_hi < r_min || ms.r_lo > R_MAX {
            false
        } else if b_hi - b_lo >= MAX_BINS {
            covers_all = true;
            false
        } else {
            (b_lo..=b_hi).any(|b| {
                let lat = lattices(b, derived, params);
                let t = &lat.theta;
                let rt = t.classes_in(ms.theta_lo, ms.theta_hi);
                let rr = lat.r.classes_in(ms.r_lo, ms.r_hi);
                covers_all |= rt == ClassRange::All || rr == ClassRange::All;
                let st = symbols_of(rt, t, &derived.theta.symbol_of_class);
                let sr = symbols_of(rr, &lat.r, &derived.r.symbol_of_class);
                let mut set = st.intersect(&sr);
                widened |= st.len() > 1 || sr.len() > 1;
                if let Some((_, lo, hi)) = ms.phi {
                    let rp = lat.phi.classes_in(lo, hi);
                    covers_all |= rp == ClassRange::All;
                    let sp = symbols_of(rp, &lat.phi, &derived.phi.symbol_of_class);
                    widened |= sp.len() > 1;
                    set = set.intersect(&sp);
                }
                !set.is_empty()
            })
        };
        let strict = !tolerant || !widened || strictly_valid(pos, edge, params, want_phi, derived);
        let needing = ok && !strict;
        // Fail closed: accepted only when decided. A tolerant acceptance that
        // the strict reading does not share, an interval over every symbol, or
        // a skipped phi (three primitives) leaves the edge undecidable.
        let state = if ok && strict && !covers_all && !no_phi {
            EdgeState::Valid
        } else if ok || covers_all {
            EdgeState::Undecidable
        } else {
            EdgeState::Invalid
        };
        (state, needing, no_phi)
    };
    let threads = crate::parallel::thread_count(params.threads);
    let judged = crate::parallel::map(&dec.edges, threads, judge);
    let state = judged.iter().map(|j| j.0).collect();
    let needing_tolerance = judged.iter().filter(|j| j.1).count();
    let without_phi = judged.iter().filter(|j| j.2).count();
    EdgeResults {
        state,
        needing_tolerance,
        without_phi,
    }
}

fn strictly_valid(
    pos: &[[f64; 3]],
    edge: &crate::subdivision::CoarseEdge,
    params: &Params,
    want_phi: bool,
    keys: &DerivedKeys,
) -> bool {
    let f = frame(pos, edge, params, want_phi, &|_| 0.0);
    let ms = measure(v3(pos[edge.odd as usize]) - f.mid, 0.0, &f, params);
    let lat = lattices(bin_of(f.gr, params), keys, params);
    let one = |l: &crate::quantizer::Lattice, x: f64, table: &[u32]| {
        let j = l.nearest(x);
        symbols_of(ClassRange::Span(j, j), l, table)
    };
    let mut set: SymbolSet = one(&lat.theta, ms.theta, &keys.theta.symbol_of_class);
    set = set.intersect(&one(&lat.r, ms.r, &keys.r.symbol_of_class));
    if let Some((v, _, _)) = ms.phi {
        set = set.intersect(&one(&lat.phi, v, &keys.phi.symbol_of_class));
    }
    !set.is_empty()
}

fn build_report(
    mesh: &Mesh,
    dec: Decomposition,
    result: EdgeResults,
    precision: crate::params::Precision,
    params: &Params,
    step_level: u32,
) -> Report {
    let EdgeResults {
        state: edge_state,
        needing_tolerance: edges_needing_tolerance,
        without_phi: edges_without_phi,
    } = result;
    let mut vertex_state = super::vertex_states(mesh.vertex_count(), &dec.edges, &edge_state);
    // Vertices the subdivision structure cannot explain: connectivity tampering.
    for d in &dec.damage {
        for &v in &d.vertices {
            vertex_state[v as usize] = EdgeState::Invalid;
        }
    }
    let mut verdict = super::verdict_of(&edge_state);
    if !dec.damage.is_empty() {
        verdict = crate::report::Verdict::Tampered;
    }
    let regions = super::regions_with_damage(mesh, &vertex_state, &dec);
    let undecidable_edges = edge_state
        .iter()
        .filter(|&&s| s == EdgeState::Undecidable)
        .count();
    let invalid = edge_state
        .iter()
        .filter(|&&s| s == EdgeState::Invalid)
        .count();
    // Most edges invalid, all over the mesh: another key or other settings.
    let likely_wrong_key = invalid * 2 > edge_state.len() && regions.len() * 20 > invalid.max(1);
    let mut reasons = Vec::new();
    if !dec.damage.is_empty() {
        reasons.push(format!(
            "the subdivision connectivity is broken in {} region(s) ({} vertices)",
            dec.damage.len(),
            dec.damage.iter().map(|d| d.vertices.len()).sum::<usize>()
        ));
    }
    if likely_wrong_key {
        reasons.push("not sealed with this key, or sealed with other settings".to_string());
    } else if verdict == crate::report::Verdict::Indeterminate {
        reasons.push(format!(
            "{undecidable_edges} coarse edge(s) are undecidable: the tolerance of this copy's \
             coordinates reaches more than one symbol"
        ));
    }
    let reason = (!reasons.is_empty()).then(|| reasons.join("; "));
    Report {
        authentic: verdict == crate::report::Verdict::Authentic,
        verdict,
        reason,
        scheme: params.scheme,
        primitives: params.primitives,
        step_level,
        steps: crate::report::Steps::of(params),
        precision,
        vertex_valid: vertex_state
            .iter()
            .map(|&s| s == EdgeState::Valid)
            .collect(),
        edge_valid: edge_state.iter().map(|&s| s == EdgeState::Valid).collect(),
        vertex_state,
        edge_state,
        edges: dec.edges,
        undecidable_edges,
        symmetric_edges: 0,
        identity: None,
        sealed: None,
        payload: None,
        payload_damaged: false,
        structure_changes: Vec::new(),
        provenance: Vec::new(),
        likely_wrong_key,
        settings_mismatch: None,
        edges_needing_tolerance,
        edges_without_phi,
        regions,
    }
}
