//! Verification with the keyed code book.
//!
//! 1. Decompose; orient each component from geometry ([`crate::frame`]).
//! 2. Per edge, the candidate frames and descriptor keys, each with the box
//!    that holds the exact coefficient under the precision tolerance
//!    ([`Precision::tolerance`] times |p| per vertex, from the stored precision).
//! 3. The cell level: on a keyed sample of edges, the level under which the
//!    cell values agree best per slot (an unsealed level looks random).
//! 4. The header: plurality per slot, checked by its keyed MAC; then the payload.
//! 5. Each edge: valid when every cell of its box carries its slot's chunk,
//!    invalid when none does, undecidable otherwise (or when the box is too
//!    large, or the edge has too many candidates). Any candidate valid: valid.

use crate::codebook::{
    edge_scale, scale_steps, scale_window, Judgement, KeyedBook, LEVELS, MAX_COMBOS,
};
use crate::error::Result;
use crate::frame::{component_scales, edge_frames, orientations, EdgeFrame};
use crate::identity::{decode, Layout, Recovered, Tally};
use crate::keys::KeySet;
use crate::mesh::Mesh;
use crate::params::{Params, Precision};
use crate::progress::Tracker;
use crate::report::{EdgeState, Report, SealedMode, StructureChange, Verdict};
use crate::subdivision::{decompose_partial_threads, CoarseEdge, Decomposition};
use crate::topology::Topology;
use crate::wavelet::v3;

/// One way the verifier may read an edge.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    u: [f64; 3],
    err: [f64; 3],
    desc_key: u64,
    slot: u64,
    /// Half octaves added to the mesh's level for this edge's conditioning.
    kappa_steps: u32,
    /// A flat frame.
    flat: bool,
    /// The exact reading (primary frame, exact scale step and descriptor key):
    /// what the seal used when nothing moved. Only it votes, so that the other
    /// readings' random values (identical across congruent edges) cannot
    /// outvote the code word.
    central: bool,
}

/// The candidates of every edge (CSR), for one orientation per component.
struct Candidates {
    start: Vec<u32>,
    list: Vec<Candidate>,
    /// Too many combinations: undecidable.
    overflow: Vec<bool>,
}

impl Candidates {
    fn of(&self, i: usize) -> &[Candidate] {
        &self.list[self.start[i] as usize..self.start[i + 1] as usize]
    }
}

/// The candidate frames of every edge (CSR), each with its component's median
/// coarse edge over L (see [`edge_scale`]) and window.
struct EdgeFrames {
    start: Vec<u32>,
    list: Vec<(EdgeFrame, f64, f64)>,
    /// Edges with two candidate frames.
    symmetric: usize,
}

fn edge_frame_lists(
    pos: &[[f64; 3]],
    edges: &[CoarseEdge],
    sigma: &(dyn Fn(&CoarseEdge) -> f64 + Sync),
    scale: &(dyn Fn(&CoarseEdge) -> (f64, f64) + Sync),
    params: &Params,
    delta: &(impl Fn(u32) -> f64 + Sync),
    tracker: &mut Tracker,
) -> Result<EdgeFrames> {
    let per_edge = |e: &CoarseEdge| -> Vec<(EdgeFrame, f64, f64)> {
        let mut frames = Vec::with_capacity(2);
        edge_frames(pos, e, sigma(e), delta, &mut frames);
        let (lambda, window) = scale(e);
        frames
            .into_iter()
            .map(|f| {
                let scale = lambda / f.l;
                (f, scale, window)
            })
            .collect()
    };
    let threads = crate::parallel::thread_count(params.threads);
    let all = crate::parallel::map_tracked(edges, threads, per_edge, tracker)?;
    let mut start = Vec::with_capacity(edges.len() + 1);
    let mut list = Vec::with_capacity(edges.len());
    let mut symmetric = 0;
    start.push(0u32);
    for f in all {
        symmetric += (f.len() > 1) as usize;
        list.extend(f);
        start.push(list.len() as u32);
    }
    Ok(EdgeFrames {
        start,
        list,
        symmetric,
    })
}

/// The candidates of every `stride`-th edge at `level` (the others get none):
/// each frame, each scale step its q may take, each descriptor key its
/// features may quantise to (the descriptor grid is `descriptor_cells` cells
/// of the edge's own size, so it is as fine as the tolerance allows).
fn candidates(
    frames: &EdgeFrames,
    book: &KeyedBook,
    params: &Params,
    level: u32,
    stride: usize,
    central_only: bool,
) -> Candidates {
    let n = frames.start.len() - 1;
    let threads = crate::parallel::thread_count(params.threads);
    let mut parts = crate::parallel::map_ranges(n, threads, |r| {
        candidates_in(frames, book, params, level, stride, central_only, r)
    });
    if parts.len() == 1 {
        return parts.pop().expect("one part");
    }
    // Join the ranges' CSRs in order.
    let mut all = Candidates {
        start: Vec::with_capacity(n + 1),
        list: Vec::with_capacity(parts.iter().map(|p| p.list.len()).sum()),
        overflow: Vec::with_capacity(n),
    };
    all.start.push(0);
    for p in parts {
        let base = all.list.len() as u32;
        all.start.extend(p.start[1..].iter().map(|s| s + base));
        all.list.extend(p.list);
        all.overflow.extend(p.overflow);
    }
    all
}

/// [`candidates`] of the edges in `range` (a CSR of its own). `central_only`:
/// just the seal's exact reading of each edge (all that [`votes`] counts).
// One pass, its inputs are the pass's own.
#[allow(clippy::too_many_arguments)]
fn candidates_in(
    frames: &EdgeFrames,
    book: &KeyedBook,
    params: &Params,
    level: u32,
    stride: usize,
    central_only: bool,
    range: std::ops::Range<usize>,
) -> Candidates {
    let n = range.len();
    let mut start = Vec::with_capacity(n + 1);
    let mut list = Vec::with_capacity(n / stride.max(1) + 1);
    let mut overflow = vec![false; n];
    let mut keys = Vec::with_capacity(4);
    let mut descs: Vec<(u64, bool)> = Vec::with_capacity(4);
    start.push(0u32);
    for (o, i) in range.enumerate() {
        if stride <= 1 || i % stride == 0 {
            let before = list.len();
            for (f, scale, window) in
                &frames.list[frames.start[i] as usize..frames.start[i + 1] as usize]
            {
                let q = edge_scale(f.kappa, f.kappa_growth(), *scale, level);
                let j0 = *scale_steps(q, 0.0).start();
                let nf = f.feature_count;
                // The descriptor keys do not depend on the coefficient's step.
                descs.clear();
                keys.clear();
                let exact = || {
                    book.exact_desc_key(
                        &f.features[..nf],
                        &f.feature_cond[..nf],
                        *scale,
                        level,
                        params.descriptor_cells,
                    )
                };
                if central_only {
                    if let Some(k) = f.primary.then(exact).flatten() {
                        list.push(Candidate {
                            u: f.u,
                            err: f.err,
                            desc_key: k,
                            slot: book.slot_hash(k),
                            kappa_steps: j0,
                            flat: f.flat,
                            central: true,
                        });
                    }
                    continue;
                }
                if !book.desc_keys(
                    &f.features[..nf],
                    &f.feature_err[..nf],
                    &f.feature_cond[..nf],
                    *scale,
                    level,
                    params.descriptor_cells,
                    *window,
                    MAX_COMBOS,
                    &mut keys,
                ) {
                    overflow[o] = true;
                    continue;
                }
                // The exact reading's key, when this is the exact frame.
                let exact = f.primary.then(exact).flatten();
                descs.extend(keys.iter().map(|&k| (k, exact == Some(k))));
                for j in scale_steps(q, *window) {
                    for &(k, exact) in &descs {
                        list.push(Candidate {
                            u: f.u,
                            err: f.err,
                            desc_key: k,
                            slot: book.slot_hash(k),
                            kappa_steps: j,
                            flat: f.flat,
                            central: exact && j == j0,
                        });
                    }
                }
            }
            overflow[o] |= list.len() - before > 2 * MAX_COMBOS;
        }
        start.push(list.len() as u32);
    }
    Candidates {
        start,
        list,
        overflow,
    }
}

/// Levels (best agreement first) whose votes are decoded before giving up.
const LEVEL_TRIES: usize = 8;

/// Levels (most central anonymous hits first) counted again with every reading.
const ANONYMOUS_RECOUNT: usize = 3;

/// Up to this many edges decide the level.
const LEVEL_SAMPLE: usize = 4096;

/// (slot, value) votes of every candidate whose box sits in one cell (the
/// wrong candidates of an edge add random values, which a plurality ignores).
fn votes(
    cands: &[&Candidates],
    book: &KeyedBook,
    level: u32,
    sample: usize,
    threads: usize,
) -> Vec<(u64, u32)> {
    let mut out = Vec::new();
    for c in cands {
        let n = c.start.len() - 1;
        let stride = (n / sample.max(1)).max(1) as u64;
        let in_range = |r: std::ops::Range<usize>| {
            let mut out = Vec::new();
            for i in r {
                if c.overflow[i] {
                    continue;
                }
                // Every stride-th edge: congruent edges share descriptor keys, so a
                // sample keyed by them could hold all of them or none.
                if stride > 1 && i as u64 % stride != 0 {
                    continue;
                }
                for k in c.of(i) {
                    if !k.central {
                        continue;
                    }
                    let eb = book.edge_book(k.desc_key, level + k.kappa_steps, k.flat);
                    if let Some(v) = eb.value_of_box(book, k.u, k.err) {
                        out.push((k.slot, v));
                    }
                }
            }
            out
        };
        for part in crate::parallel::map_ranges(n, threads, in_range) {
            out.extend(part);
        }
    }
    out
}

/// How well the votes of a level agree: the better of "every edge carries the
/// header" and "a quarter does".
fn level_score(v: &[(u64, u32)], bits: u32) -> u32 {
    let plain = Tally::new(v, &Layout::new(0, bits)).agreement();
    let probe = Layout::new(1, bits);
    let header: Vec<(u64, u32)> = v.iter().copied().filter(|x| probe.is_header(x.0)).collect();
    plain.max(Tally::new(&header, &probe).agreement())
}

struct Judged {
    state: Vec<EdgeState>,
}

/// What each edge is judged against.
enum Expect<'a> {
    /// The recovered code word.
    Header(&'a Recovered),
    /// An anonymous seal: a keyed value per descriptor.
    Anonymous,
}

impl Expect<'_> {
    /// None: this candidate's chunk is not established (undecidable).
    fn of(&self, book: &KeyedBook, k: &Candidate) -> Option<Option<u32>> {
        match self {
            Expect::Anonymous => Some(Some(book.anonymous_value(k.desc_key))),
            Expect::Header(rec) => rec.expected(k.slot, book),
        }
    }
}

/// Edges (of a sample) with a candidate in one cell carrying its anonymous value.
fn anonymous_hits(cands: &[&Candidates], book: &KeyedBook, level: u32, sample: usize) -> usize {
    let mut hits = 0;
    for c in cands {
        let n = c.start.len() - 1;
        let stride = (n / sample.max(1)).max(1) as u64;
        for i in 0..n {
            let list = c.of(i);
            if c.overflow[i]
                || list.is_empty()
                || (stride > 1 && (list[0].slot >> 40) % stride != 0)
            {
                continue;
            }
            hits += list.iter().any(|k| {
                let eb = book.edge_book(k.desc_key, level + k.kappa_steps, k.flat);
                eb.value_of_box(book, k.u, k.err)
                    == Some(eb.carried(book.anonymous_value(k.desc_key)))
            }) as usize;
        }
    }
    hits
}

fn judge(
    cands: &Candidates,
    book: &KeyedBook,
    level: u32,
    expect: &Expect,
    threads: usize,
) -> Judged {
    let n = cands.start.len() - 1;
    let judge_range = |r: std::ops::Range<usize>| -> Vec<EdgeState> {
        r.map(|i| judge_edge(cands, book, level, expect, i))
            .collect()
    };
    let state = crate::parallel::map_ranges(n, threads, judge_range).concat();
    Judged { state }
}

fn judge_edge(
    cands: &Candidates,
    book: &KeyedBook,
    level: u32,
    expect: &Expect,
    i: usize,
) -> EdgeState {
    if cands.overflow[i] {
        return EdgeState::Undecidable;
    }
    let mut seen_undecidable = false;
    for k in cands.of(i) {
        let Some(expected) = expect.of(book, k) else {
            seen_undecidable = true;
            continue;
        };
        match book
            .edge_book(k.desc_key, level + k.kappa_steps, k.flat)
            .judge(book, k.u, k.err, expected)
        {
            Judgement::Valid => return EdgeState::Valid,
            Judgement::Undecidable => seen_undecidable = true,
            Judgement::Invalid => {}
        }
    }
    if seen_undecidable || cands.of(i).is_empty() {
        EdgeState::Undecidable
    } else {
        EdgeState::Invalid
    }
}

/// Another seal of this key among some edges (provenance): the cell level
/// whose votes decode to a header naming that level and an identity not yet
/// `seen`, and which of the edges are valid under it (one orientation).
fn other_seal(
    frames: &EdgeFrames,
    book: &KeyedBook,
    params: &Params,
    edges: &[usize],
    seen: &dyn Fn(u64) -> bool,
) -> Option<(u64, Vec<bool>)> {
    let mut sub = EdgeFrames {
        start: vec![0],
        list: Vec::new(),
        symmetric: 0,
    };
    for &i in edges {
        let (a, b) = (frames.start[i] as usize, frames.start[i + 1] as usize);
        sub.list.extend_from_slice(&frames.list[a..b]);
        sub.start.push(sub.list.len() as u32);
    }
    // A smaller sample and fewer tries than the main search: this runs on
    // every tampered mesh, and a real seal's level stands out clearly.
    let stride = (edges.len() / (LEVEL_SAMPLE / 4)).max(1);
    let mut scored: Vec<(u32, u32)> = (0..LEVELS)
        .map(|k| {
            let c = candidates(&sub, book, params, k, stride, true);
            (
                level_score(&votes(&[&c], book, k, usize::MAX, 1), book.bits),
                k,
            )
        })
        .filter(|s| s.0 > 0)
        .collect();
    scored.sort_unstable_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    for &(_, k) in scored.iter().take(3) {
        let c = candidates(&sub, book, params, k, 1, false);
        let found = decode(&votes(&[&c], book, k, usize::MAX, 1), book)
            .filter(|r| r.header.level == k && !seen(r.header.id));
        if let Some(rec) = found {
            let e = Expect::Header(&rec);
            let ok = (0..edges.len())
                .map(|j| judge_edge(&c, book, k, &e, j) == EdgeState::Valid)
                .collect();
            return Some((rec.header.id, ok));
        }
    }
    None
}

pub(super) fn verify(
    mesh: &Mesh,
    keys: &KeySet,
    params: &Params,
    tracker: &mut Tracker,
) -> Result<Report> {
    tracker.phase(0.0, 0.06)?;
    let threads = crate::parallel::thread_count(params.threads);
    let topo = Topology::build_threads(mesh.vertex_count(), mesh.triangles(), threads)?;
    tracker.phase(0.06, 0.16)?;
    // Where the 1-to-4 structure is broken the damage is located, the rest judged.
    let dec = decompose_partial_threads(mesh.positions(), mesh.triangles(), &topo, threads);
    tracker.phase(0.16, 0.17)?;
    let precision = mesh.effective_precision();
    let pos = mesh.positions();
    let factor = precision.tolerance(params.tolerance_factor);
    let delta = |v: u32| factor * v3(pos[v as usize]).length();
    let book = KeyedBook::new(keys, params);

    let mut judge =
        |d: &Decomposition| judge_decomposition(pos, d, &book, params, &delta, &mut *tracker);
    let base = judge(&dec)?;
    let (dec, best) = tie_by_component(dec, mesh, &topo, base, &mut judge, &book, params, factor)?;
    let structure = best.recovered.as_ref().map_or_else(Vec::new, |rec| {
        super::structure::changes(mesh, &dec, &best.state, &rec.header, &book)
    });
    Ok(report(mesh, dec, best, structure, precision, params))
}

/// Passes over the whole mesh that judge a large ambiguous component's other
/// labelings when no code word reads under the first ones.
const WHOLE_MESH_TRIES: usize = 8;

/// The tie rule of ambiguous components (several valid labelings, e.g. a
/// regular torus), each judged on its own edges at the level and against the
/// code word the whole mesh was read with: per component, the labeling with
/// the most valid edges (the first on a tie). K ambiguous components cost one
/// pass over each and one more over the mesh, not K over the mesh.
#[allow(clippy::too_many_arguments)]
fn tie_by_component(
    dec: Decomposition,
    mesh: &Mesh,
    topo: &Topology,
    base: Outcome,
    judge: &mut dyn FnMut(&Decomposition) -> Result<Outcome>,
    book: &KeyedBook,
    params: &Params,
    factor: f64,
) -> Result<(Decomposition, Outcome)> {
    if dec.alternatives.is_empty() {
        return Ok((dec, base));
    }
    let (pos, tris) = (mesh.positions(), mesh.triangles());
    let local = |dec: &Decomposition, state: &[EdgeState], choice: &mut [usize], level, expect| {
        local_choice(
            dec, pos, tris, state, choice, book, params, factor, level, expect,
        )
    };
    let mut choice = vec![0usize; dec.alternatives.len()];
    let (mut base, mut dec) = (base, dec);
    if base.recovered.is_none() && !base.anonymous {
        // No code word under the first labelings: sealing (or noise, or a
        // shuffle) can reorder a component's near-equal labelings, so the first
        // may not be the sealed one. An anonymous seal's values need no
        // header: each component is judged against them at the level where
        // most edges carry them, then the whole mesh again.
        let mut tried = choice.clone();
        local(
            &dec,
            &base.state,
            &mut tried,
            base.level,
            &Expect::Anonymous,
        );
        if tried.iter().any(|&c| c != 0) {
            let d = dec.with_choice(pos, tris, topo, &tried)?;
            let r = judge(&d)?;
            if r.recovered.is_some() || r.anonymous {
                (base, dec, choice) = (r, d, tried);
            }
        }
    }
    if base.recovered.is_none() && !base.anonymous {
        // Still none: the largest components' labelings are judged with the
        // whole mesh (a few passes, whatever the number of components).
        let mut best_dec = None;
        // Only components large enough to hide the code word (a tenth of the
        // faces), and at most WHOLE_MESH_TRIES passes in all.
        let mut order: Vec<usize> = (0..choice.len())
            .filter(|&i| dec.alternatives[i].faces.len() * 10 >= tris.len())
            .collect();
        order.sort_by_key(|&i| std::cmp::Reverse(dec.alternatives[i].faces.len()));
        let mut passes = 0;
        for &i in &order {
            let mut pick = choice[i];
            for o in 1..dec.alternatives[i].options.len() {
                if passes == WHOLE_MESH_TRIES {
                    break;
                }
                passes += 1;
                choice[i] = o;
                let Ok(d) = dec.with_choice(pos, tris, topo, &choice) else {
                    continue;
                };
                let r = judge(&d)?;
                if super::valid_count(&r.state) > super::valid_count(&base.state) {
                    base = r;
                    best_dec = Some(d);
                    pick = o;
                }
            }
            choice[i] = pick;
        }
        // `base` judges `best_dec`: the edge states below index its edges.
        if let Some(d) = best_dec {
            dec = d;
        }
    }
    let expect = match (&base.recovered, base.anonymous) {
        (Some(rec), _) => Expect::Header(rec),
        (None, true) => Expect::Anonymous,
        (None, false) => return Ok((dec, base)),
    };
    let before = choice.clone();
    local(&dec, &base.state, &mut choice, base.level, &expect);
    if choice == before {
        return Ok((dec, base));
    }
    let chosen = dec.with_choice(pos, tris, topo, &choice)?;
    let out = judge(&chosen)?;
    if super::valid_count(&out.state) < super::valid_count(&base.state) {
        return Ok((dec, base));
    }
    Ok((chosen, out))
}

/// Per ambiguous component that has an edge not valid in `state` (edges of
/// `dec`), the labeling with the most valid edges of its own at `level`
/// against `expect`; ties keep `choice`. A component already all valid keeps
/// its labeling (no other can do better).
#[allow(clippy::too_many_arguments)]
fn local_choice(
    dec: &Decomposition,
    pos: &[[f64; 3]],
    tris: &[[u32; 3]],
    state: &[EdgeState],
    choice: &mut [usize],
    book: &KeyedBook,
    params: &Params,
    factor: f64,
    level: u32,
    expect: &Expect,
) {
    let mut comp_of_vertex = vec![u32::MAX; pos.len()];
    for (i, a) in dec.alternatives.iter().enumerate() {
        for &f in &a.faces {
            for v in tris[f as usize] {
                comp_of_vertex[v as usize] = i as u32;
            }
        }
    }
    let mut settled = vec![true; dec.alternatives.len()];
    for (e, st) in dec.edges.iter().zip(state) {
        let c = comp_of_vertex[e.odd as usize];
        if *st != EdgeState::Valid && c != u32::MAX {
            settled[c as usize] = false;
        }
    }
    for (i, c) in choice.iter_mut().enumerate() {
        if settled[i] {
            continue;
        }
        let Some((sub_pos, _, options)) = dec.component_options(pos, tris, i) else {
            continue;
        };
        let delta = |v: u32| factor * v3(sub_pos[v as usize]).length();
        let mut best: Option<(usize, usize)> = None;
        for (o, d) in options.iter().enumerate() {
            let Some(d) = d else { continue };
            let valid = valid_edges_at(&sub_pos, d, book, params, &delta, level, expect);
            if best.map_or(true, |b| valid > b.0 || (valid == b.0 && o == *c)) {
                best = Some((valid, o));
            }
        }
        *c = best.map_or(*c, |b| b.1);
    }
}

/// Valid edges of `dec` judged at `level` against `expect` (each component in
/// its better orientation where the orientation is not decided).
fn valid_edges_at(
    pos: &[[f64; 3]],
    dec: &Decomposition,
    book: &KeyedBook,
    params: &Params,
    delta: &(impl Fn(u32) -> f64 + Sync),
    level: u32,
    expect: &Expect,
) -> usize {
    let (tri_comp, signs) = orientations(pos, dec, delta);
    let (lambda, _) = component_scales(pos, dec, &tri_comp, signs.len());
    let window = median_windows(pos, dec, &tri_comp, &lambda);
    let scale = |e: &CoarseEdge| {
        let c = tri_comp[e.tris[0] as usize] as usize;
        (lambda[c], window[c])
    };
    let sign_of = |e: &CoarseEdge| signs[tri_comp[e.tris[0] as usize] as usize];
    let mut per_sign = Vec::with_capacity(2);
    for s in [1.0, -1.0] {
        if s < 0.0 && !signs.contains(&0) {
            break;
        }
        let sigma = |e: &CoarseEdge| match sign_of(e) {
            0 => s,
            x => x as f64,
        };
        // One small component: no progress of its own (the caller's pass is).
        let Ok(frames) = edge_frame_lists(
            pos,
            &dec.edges,
            &sigma,
            &scale,
            params,
            delta,
            &mut Tracker::none(),
        ) else {
            return 0;
        };
        let cands = candidates(&frames, book, params, level, 1, false);
        per_sign.push(judge(&cands, book, level, expect, 1).state);
    }
    // Per component, the orientation with more valid edges.
    let mut score = vec![[0usize; 2]; signs.len()];
    for (s, state) in per_sign.iter().enumerate() {
        for (e, st) in dec.edges.iter().zip(state) {
            score[tri_comp[e.tris[0] as usize] as usize][s] += (*st == EdgeState::Valid) as usize;
        }
    }
    score.iter().map(|s| s[0].max(s[1])).sum()
}

struct Outcome {
    state: Vec<EdgeState>,
    level: u32,
    recovered: Option<Recovered>,
    /// Judged as an anonymous seal.
    anonymous: bool,
    symmetric: usize,
    /// No header at the best level although most boxes were decidable.
    wrong_key: bool,
    /// Share of edges whose box fits one cell at the best level.
    decidable_share: f64,
    /// The identities seen (see [`crate::Report::provenance`]).
    provenance: Vec<crate::report::Provenance>,
}

/// Per component, the relative window within which the sealed median coarse
/// edge length lies: the measured median's neighbours [`MEDIAN_RANKS`] ranks
/// away (a local edit changes the lengths of a few coarse edges, so it moves
/// the median by a few ranks), plus one rank per damaged vertex (connectivity
/// damage takes coarse edges out or puts foreign ones in), at least
/// [`scale_window`]'s floor (rounding). Read from the lengths themselves, so a
/// regular mesh (lengths nearly equal) gets a narrow window and few readings.
fn median_windows(
    pos: &[[f64; 3]],
    dec: &Decomposition,
    tri_comp: &[u32],
    lambda: &[f64],
) -> Vec<f64> {
    let damaged: usize = dec.damage.iter().map(|d| d.vertices.len()).sum();
    let k = MEDIAN_RANKS + damaged;
    let floor = scale_window(usize::MAX);
    // As wide as the old count-based window at most, unless damage widens it.
    let cap = if damaged > 0 { 0.5 } else { scale_window(1) };
    let mut out = vec![floor; lambda.len()];
    let mut lens: Vec<Vec<f64>> = vec![Vec::new(); lambda.len()];
    for e in &dec.edges {
        let l = (v3(pos[e.a as usize]) - v3(pos[e.b as usize])).length();
        lens[tri_comp[e.tris[0] as usize] as usize].push(l);
    }
    for (c, mut l) in lens.into_iter().enumerate() {
        if l.is_empty() || lambda[c] <= 0.0 {
            continue;
        }
        l.sort_unstable_by(f64::total_cmp);
        let m = l.len() / 2;
        let (lo, hi) = (l[m.saturating_sub(k)], l[(m + k).min(l.len() - 1)]);
        out[c] = (hi / lambda[c] - 1.0)
            .max(1.0 - lo / lambda[c])
            .clamp(floor, cap);
    }
    out
}

/// Ranks by which a local edit may move a component's median coarse edge.
const MEDIAN_RANKS: usize = 30;

fn judge_decomposition(
    pos: &[[f64; 3]],
    dec: &Decomposition,
    book: &KeyedBook,
    params: &Params,
    delta: &(impl Fn(u32) -> f64 + Sync),
    tracker: &mut Tracker,
) -> Result<Outcome> {
    let (tri_comp, signs) = orientations(pos, dec, delta);
    tracker.phase(0.17, 0.4)?;
    let sign_of = |e: &CoarseEdge| signs[tri_comp[e.tris[0] as usize] as usize];
    let (lambda, _) = component_scales(pos, dec, &tri_comp, signs.len());
    let window = median_windows(pos, dec, &tri_comp, &lambda);
    let scale = |e: &CoarseEdge| {
        let c = tri_comp[e.tris[0] as usize] as usize;
        (lambda[c], window[c])
    };
    let plus = edge_frame_lists(
        pos,
        &dec.edges,
        &|e| if sign_of(e) < 0 { -1.0 } else { 1.0 },
        &scale,
        params,
        delta,
        tracker,
    )?;
    // Components whose orientation is not decided: the other sign too.
    let ambiguous = signs.contains(&0);
    let minus = if ambiguous {
        Some(edge_frame_lists(
            pos,
            &dec.edges,
            &|e| if sign_of(e) > 0 { 1.0 } else { -1.0 },
            &scale,
            params,
            delta,
            tracker,
        )?)
    } else {
        None
    };
    let frame_sets: Vec<&EdgeFrames> = std::iter::once(&plus).chain(minus.as_ref()).collect();
    let n = dec.edges.len();
    let stride = (n / LEVEL_SAMPLE).max(1);
    let at = |level: u32, stride: usize, central_only: bool| -> Vec<Candidates> {
        frame_sets
            .iter()
            .map(|f| candidates(f, book, params, level, stride, central_only))
            .collect()
    };

    // The level: among those under which a keyed sample of cell values agrees
    // best, the first whose votes decode to a header with a valid MAC that
    // names that level (symmetric meshes agree at every level: congruent edges
    // share code books, so agreement alone cannot tell).
    let threads = crate::parallel::thread_count(params.threads);
    tracker.phase(0.4, 0.6)?;
    let mut scored: Vec<(u32, u32)> = Vec::with_capacity(LEVELS as usize);
    for k in 0..LEVELS {
        let c = at(k, stride, true);
        let refs: Vec<&Candidates> = c.iter().collect();
        let score = level_score(&votes(&refs, book, k, usize::MAX, threads), book.bits);
        if score > 0 {
            scored.push((score, k));
        }
        tracker.at((k + 1) as f32 / LEVELS as f32)?;
    }
    scored.sort_unstable_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut level = scored.first().map_or(0, |s| s.1);
    let mut found = None;
    let mut decidable_share = 0.0;
    // The best share over the levels tried: a wrong key's best-agreeing level
    // is a random one, often too fine to read.
    let mut best_share: f64 = 0.0;
    let mut sets_owned: Vec<Candidates> = Vec::new();
    tracker.phase(0.6, 0.9)?;
    for (t, &(_, k)) in scored.iter().take(LEVEL_TRIES).enumerate() {
        // Most headers decode at the first try; the others share what is left.
        tracker.at(1.0 - 0.5f32.powi(t as i32))?;
        let c = at(k, 1, false);
        let refs: Vec<&Candidates> = c.iter().collect();
        let all_votes = votes(&refs, book, k, usize::MAX, threads);
        let share = all_votes.len() as f64 / (refs.len() * n).max(1) as f64;
        best_share = best_share.max(share);
        if k == level {
            decidable_share = share;
        }
        if let Some(rec) = decode(&all_votes, book).filter(|r| r.header.level == k) {
            level = k;
            found = Some(rec);
            sets_owned = c;
            break;
        }
    }
    let anonymous = found.is_none();
    if anonymous {
        // No header at any level: an anonymous seal (small or symmetric mesh)?
        // The central readings rank the levels; the best few are counted
        // again with every reading, as the judge reads them (central readings
        // alone missed the anonymous seal of a 645-vertex mesh with a hole:
        // tests/connectivity_damage.rs).
        let hits_at = |k: u32, central_only: bool| {
            let c = at(k, stride, central_only);
            let refs: Vec<&Candidates> = c.iter().collect();
            anonymous_hits(&refs, book, k, usize::MAX)
        };
        let mut ranked: Vec<(usize, u32)> = (0..LEVELS).map(|k| (hits_at(k, true), k)).collect();
        ranked.sort_unstable_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        let (hits, k) = ranked
            .iter()
            .take(ANONYMOUS_RECOUNT)
            .map(|&(_, k)| (hits_at(k, false), k))
            .max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)))
            .unwrap_or((0, 0));
        let sampled = (n / (n / LEVEL_SAMPLE).max(1)).max(1);
        if hits * 4 < sampled {
            // Nothing to judge against: every edge undecidable when the boxes
            // are too large to read, otherwise this key never sealed this mesh.
            // Boxes readable at another level tried, with no header there
            // either: still undecidable (a copy moved beyond its budget reads
            // like this too), but named as a likely wrong key or settings.
            let wrong_key = decidable_share >= 0.5 || best_share >= 0.5;
            let s = if decidable_share >= 0.5 {
                EdgeState::Invalid
            } else {
                EdgeState::Undecidable
            };
            return Ok(Outcome {
                state: vec![s; n],
                // Where an anonymous seal's values are most often found (the
                // tie rule judges components there).
                level: k,
                recovered: None,
                anonymous: false,
                symmetric: plus.symmetric,
                wrong_key,
                decidable_share,
                provenance: Vec::new(),
            });
        }
        level = k;
        sets_owned = at(level, 1, false);
    }
    let expect = match &found {
        Some(rec) => Expect::Header(rec),
        None => Expect::Anonymous,
    };
    tracker.phase(0.9, 1.0)?;
    let mut state = judge(&sets_owned[0], book, level, &expect, threads).state;
    if let Some(minus) = sets_owned.get(1) {
        // Per undecided component, the orientation with more valid edges.
        let other = judge(minus, book, level, &expect, threads).state;
        let k = signs.len();
        let mut score = vec![(0i64, 0i64); k];
        for (i, e) in dec.edges.iter().enumerate() {
            let c = tri_comp[e.tris[0] as usize] as usize;
            score[c].0 += (state[i] == EdgeState::Valid) as i64;
            score[c].1 += (other[i] == EdgeState::Valid) as i64;
        }
        for (i, e) in dec.edges.iter().enumerate() {
            let c = tri_comp[e.tris[0] as usize] as usize;
            if signs[c] == 0 && score[c].1 > score[c].0 {
                state[i] = other[i];
            }
        }
    }
    let provenance = found.as_ref().map_or_else(Vec::new, |rec| {
        let other = |edges: &[usize], seen: &dyn Fn(u64) -> bool| {
            other_seal(&plus, book, params, edges, seen)
        };
        super::provenance::trace(&state, rec, &other)
    });
    Ok(Outcome {
        state,
        level,
        recovered: found,
        anonymous,
        symmetric: plus.symmetric,
        wrong_key: false,
        decidable_share,
        provenance,
    })
}

fn report(
    mesh: &Mesh,
    dec: Decomposition,
    out: Outcome,
    structure_changes: Vec<StructureChange>,
    precision: Precision,
    params: &Params,
) -> Report {
    let mut sealed = None;
    let mut identity = None;
    let mut payload = None;
    let mut payload_damaged = false;
    let mut reasons: Vec<String> = Vec::new();
    if let Some(rec) = &out.recovered {
        let h = &rec.header;
        identity = Some(h.id);
        sealed = Some(SealedMode {
            precision: h.precision,
            translation_budget: h.budget_diagonals,
            level: h.level,
            components: h.components,
            coarse_edges: h.coarse_edges,
        });
        if h.level != out.level {
            reasons.push(format!(
                "the seal records cell level {} but its cells read at level {}",
                h.level, out.level
            ));
        }
        if h.payload_len > 0 {
            payload = rec.payload.clone();
            payload_damaged = payload.is_none();
        }
        if !structure_changes.is_empty() {
            reasons.push(format!(
                "{}: the seal recorded {} component(s) and {} coarse edges, the mesh has {} and {}",
                super::structure::describe(&structure_changes),
                h.components,
                h.coarse_edges,
                dec.components,
                dec.edges.len()
            ));
        }
        if payload_damaged {
            reasons.push("the payload could not be recovered intact".into());
        }
    }
    let edge_state = out.state;
    let mut vertex_state = super::vertex_states(mesh.vertex_count(), &dec.edges, &edge_state);
    // Vertices the subdivision structure cannot explain: connectivity tampering.
    for d in &dec.damage {
        for &v in &d.vertices {
            vertex_state[v as usize] = EdgeState::Invalid;
        }
    }
    if !dec.damage.is_empty() {
        reasons.push(format!(
            "the subdivision connectivity is broken in {} region(s) ({} vertices)",
            dec.damage.len(),
            dec.damage.iter().map(|d| d.vertices.len()).sum::<usize>()
        ));
    }
    let mut verdict = super::verdict_of(&edge_state);
    if !dec.damage.is_empty() {
        verdict = Verdict::Tampered;
    }
    let undecidable_edges = edge_state
        .iter()
        .filter(|&&s| s == EdgeState::Undecidable)
        .count();
    if out.wrong_key {
        reasons.push("not sealed with this key, or sealed with other settings".into());
    }
    if verdict == Verdict::Indeterminate {
        let sealed_for = sealed.map(|s| s.precision);
        reasons.push(indeterminate_reason(
            undecidable_edges,
            precision,
            sealed_for,
        ));
    }
    if out.anonymous {
        reasons.push(
            "anonymous seal (the mesh is too small or too symmetric to carry an identity): no \
             identity, payload or structure record to compare"
                .into(),
        );
    }
    if verdict == Verdict::Authentic
        && (!structure_changes.is_empty()
            || payload_damaged
            || (out.recovered.is_none() && !out.anonymous))
    {
        verdict = Verdict::Tampered;
    }
    let regions = super::regions_with_damage(mesh, &vertex_state, &dec);
    let _ = out.decidable_share;
    Report {
        authentic: verdict == Verdict::Authentic,
        verdict,
        reason: (!reasons.is_empty()).then(|| reasons.join("; ")),
        scheme: params.scheme,
        primitives: params.primitives,
        precision,
        vertex_valid: vertex_state
            .iter()
            .map(|&s| s == EdgeState::Valid)
            .collect(),
        edge_valid: edge_state.iter().map(|&s| s == EdgeState::Valid).collect(),
        edges: dec.edges,
        edge_state,
        vertex_state,
        undecidable_edges,
        symmetric_edges: out.symmetric,
        step_level: out.level,
        steps: crate::report::Steps {
            theta_deg: 0.0,
            r: crate::codebook::cell_size(out.level),
            phi_deg: 0.0,
        },
        edges_needing_tolerance: 0,
        edges_without_phi: 0,
        regions,
        identity,
        sealed,
        payload,
        payload_damaged,
        structure_changes,
        provenance: out.provenance,
        likely_wrong_key: out.wrong_key,
        settings_mismatch: None,
    }
}

fn indeterminate_reason(n: usize, stored: Precision, sealed_for: Option<Precision>) -> String {
    let mut s = format!(
        "{n} coarse edge(s) are undecidable: this copy's coordinates (stored as {}) are too coarse \
         at this position to carry the seal",
        stored.name()
    );
    // Digits a text copy needs to keep a seal made for `p`.
    let needs = |p: Precision| match p {
        Precision::F32 => "9 digits or binary (float)".to_string(),
        Precision::F64 => "17 digits or binary (double)".to_string(),
        Precision::Digits(n) => format!("{n} digits or binary"),
    };
    let finer = |p: Precision| p.unit_roundoff() < stored.unit_roundoff();
    match (stored, sealed_for) {
        (Precision::Digits(d), Some(p)) if finer(p) => s.push_str(&format!(
            "; the mesh looks rounded to {d} significant digits but was sealed for {}: re-save it \
             with {}, or seal for digits:{d}",
            p.name(),
            needs(p)
        )),
        // The header did not decode: say what a seal finer than the copy needs.
        (Precision::Digits(d), None) => s.push_str(&format!(
            "; the mesh looks rounded to {d} significant digits: if it was sealed for a finer \
             precision, re-save it with as many digits as it was sealed for (9 digits or binary \
             for the default f32, 17 for f64), or seal for digits:{d}"
        )),
        _ => s.push_str(
            " (it may have been moved beyond the seal's translation budget, or stored at a lower \
             precision than it was sealed for)",
        ),
    }
    s
}
