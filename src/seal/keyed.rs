//! Keyed scheme embedding.
//!
//! 1. Round the input to the target precision; decompose; orient each component.
//! 2. The cell level: the finest at which every edge's tolerance box, for a copy
//!    stored at the target precision anywhere within the translation budget,
//!    stays within [`DECIDE_SHARE`] of a cell; each edge's cells scale with its
//!    own conditioning at that level ([`edge_scale`]).
//! 3. A fresh identity; the code word (header + payload) ([`crate::identity`]).
//! 4. Per edge: the nearest point, at least [`SEAL_MARGIN`] cells inside a
//!    cell whose keyed value is the edge's chunk (and which holds no frame
//!    plane), becomes the coefficient; the odd vertex is rounded and decoded
//!    again; on failure a neighbouring grid point, then the next cell.
//! 5. The placed mesh read at the budget: where an edge's reading includes
//!    another edge's key and their coefficients differ (twins,
//!    [`super::twins`]), or it reads more than the verifier tries, its coarse
//!    vertices are moved and the moved mesh is sealed again from step 1; so
//!    are those of a few edges that found no decidable cell at the level.

use super::{displacement, grid_neighbours, round3, stored_input};
use super::{repair, sensitivity, twins};
use crate::codebook::{
    cell_size, edge_scale, flat_readings, scale_steps, scale_steps_in, step_window, EdgeBook,
    KeyedBook, Spread, DECIDE_SHARE, LEVELS, MAX_READINGS, MAX_SEARCH_RADIUS, SEAL_REACH,
};
use crate::error::{Error, Result};
use crate::frame::{
    component_scales, edge_frames, orientations_threads, BoxModel, EdgeFrame, FEATURES,
};
use crate::identity::{component_parts, encode, parts_digest, vertex_components};
use crate::identity::{Layout, SealHeader, HEADER_VERSION, STRONG_CELLS_VERSION};
use crate::keys::KeySet;
use crate::mesh::Mesh;
use crate::params::{Params, Primitives, Scheme};
use crate::progress::Tracker;
use crate::report::{SealStats, Steps};
use crate::subdivision::{decompose_parts_threads, CoarseEdge};
use crate::topology::Topology;
use crate::wavelet::v3;
use glam::DVec3;

/// The seal aims this many cells inside its cell.
const SEAL_MARGIN: f64 = 0.4;
/// After rounding, the coefficient must still be this many cells inside.
const ROUNDED_MARGIN: f64 = 0.35;
/// The verifier's box at the budget may use this share of a cell
/// ([`DECIDE_SHARE`], part of the code book: the rounded margin times 0.85).
const LIMIT: f64 = DECIDE_SHARE;
/// What the seal reads of one edge before placing it, in one of its frames.
#[derive(Clone)]
struct EdgeRead {
    /// The exact frame it is placed in.
    frame: EdgeFrame,
    /// The same frame under the budget's vertex errors: its box model.
    budget: BoxModel,
    /// Its component's scale (interquartile mean coarse edge) over L, and how fast its kappa
    /// grows with |u| (see [`edge_scale`]).
    scale: f64,
    growth: f64,
    /// Its component's scale window ([`component_scales`]).
    window: f64,
    /// It has two candidate frames.
    symmetric: bool,
    /// The features' error bounds at the budget (see [`EdgeReads::budget_frames`]).
    budget_feature_err: [f64; FEATURES],
}

/// The seal's readings of one edge on its triangle: its full frame (or its
/// flat one above [`crate::frame::FLAT_CONDITION`]) and, in the flat band,
/// the flat one too (boxed: a few edges in a hundred); the level says which
/// it is placed in ([`flat_readings`]).
struct EdgeReads {
    main: EdgeRead,
    flat: Option<Box<EdgeRead>>,
    n_cond: f64,
    /// Its frames at the budget's vertex errors are those of `main` and
    /// `flat`, in that order (its two coarse triangles' areas are told
    /// apart at the budget).
    simple_at_budget: bool,
}

impl EdgeReads {
    /// Where [`EdgeReads::simple_at_budget`] holds, the frames that
    /// `edge_frames` gives under the budget's vertex errors with the odd
    /// vertex at `odd`, as the budget reading takes them, bit for bit: a
    /// frame's features, their conditioning, its length, its normal's
    /// conditioning and its kind do not depend on the odd vertex (nor, but
    /// for the features' error bounds, on the vertex errors), and kappa is
    /// that of the coefficient there. Saves the budget reading's frames
    /// (about half of its second a pass on the bench's 1.1M-vertex mesh).
    fn budget_frames<'a>(
        &self,
        odd: DVec3,
        out: &'a mut [EdgeFrame; 2],
    ) -> Option<&'a [EdgeFrame]> {
        if !self.simple_at_budget {
            return None;
        }
        let reads = std::iter::once(&self.main).chain(self.flat.as_deref());
        let mut n = 0;
        for (slot, r) in out.iter_mut().zip(reads) {
            let mut f = r.frame;
            f.feature_err = r.budget_feature_err;
            f.u = f.coords(odd);
            f.kappa = f.kappa_at(f.u);
            *slot = f;
            n += 1;
        }
        Some(&out[..n])
    }

    /// The reading the seal places in at `level`.
    fn at(&self, level: u32) -> &EdgeRead {
        match &self.flat {
            Some(f) if flat_readings(self.n_cond, self.main.scale, 0.0, level).seal_flat => f,
            _ => &self.main,
        }
    }
}

/// One complete placement at a level.
struct Placed {
    level: u32,
    out: Vec<[f64; 3]>,
    resealed: usize,
    symmetric: usize,
    /// A sample of the sealed coefficients' distances to their cells' faces.
    margins: Vec<sensitivity::Margins>,
    anonymous: bool,
    header: SealHeader,
    /// Edges carrying the header, and the payload.
    header_edges: usize,
    payload_edges: usize,
}

/// Hard edges (a poor chance of a decidable cell at every level) for which
/// every allowed level's placement is tried, at least (else one in 1024).
const MIN_HARD_EDGES: usize = 8;

/// Identities drawn before a seal with hard edges placed on trial refuses.
const IDENTITY_DRAWS: usize = 3;

/// Levels above the finest fitting one tried before the seal gives up.
const LEVEL_RETRIES: u32 = 4;

/// Fewest edges with distinct descriptors that must carry each header chunk.
const MIN_CARRIERS: usize = 3;

/// Per chunk of `layout`, the number of distinct descriptor keys carrying it.
fn carriers_per_chunk(
    descs: impl Iterator<Item = u64>,
    book: &KeyedBook,
    layout: &Layout,
) -> Vec<usize> {
    let mut pairs: Vec<(usize, u64)> = descs
        .filter_map(|d| layout.chunk_of(book.slot_hash(d)).map(|c| (c, d)))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    let mut n = vec![0usize; layout.chunks()];
    for (c, _) in pairs {
        n[c] += 1;
    }
    n
}

/// How far (in cells) the seal may move a coefficient while the level still
/// guarantees its box at the budget.
const REACH: f64 = SEAL_REACH;

/// The largest summed chance, per level, that an edge placed beyond the
/// reach rule finds no valid cell whose box fits (the seal then tries the
/// next level).
const MISS_BUDGET: f64 = 1e-3;

/// Half octaves by which edges beyond the reach rule may coarsen the level
/// that the others need.
const MAX_COARSENING: u32 = 2;

/// The chance that an edge with cells of `cell` finds no valid cell (of
/// `density`) whose box at the budget fits within the seal's search: the
/// points whose box fits include the ball of radius rho = (LIMIT cell -
/// base) / growth about the origin (growth: how fast the box's half-width
/// grows with |u|); the search covers the ball of MAX_SEARCH_RADIUS cells
/// about u. The largest ball inside both counts, less the cells on a frame
/// plane (never used). Flat frames (two coordinates, a wider search) keep the
/// reach rule: 1.
fn miss_chance(r: &EdgeRead, cell: f64, density: f64) -> f64 {
    if r.frame.flat {
        return 1.0;
    }
    let b = &r.budget;
    let growth = (0..3)
        .map(|k| b.err_axis[k] + b.err_length)
        .fold(0.0f64, f64::max);
    let rho = ((LIMIT * cell - b.err_base) / growth).min(crate::codebook::U_CAP);
    let u = r.frame.u;
    let norm = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    let search = MAX_SEARCH_RADIUS as f64 * cell;
    let t = rho.min(search).min(0.5 * (rho + search - norm)) / cell;
    if t.is_nan() || t <= 1.0 {
        return 1.0;
    }
    let usable = 4.0 / 3.0 * std::f64::consts::PI * t.powi(3) - 3.0 * std::f64::consts::PI * t * t;
    (-usable.max(0.0) * density).exp()
}

/// Every descriptor key the verifier may read of one edge in the frames
/// `frames` (every frame a copy within the budget may take, with the
/// budget's error bounds), handed to `on_key`; false where it would find
/// more readings than it tries ([`MAX_READINGS`]) and so call the edge
/// undecidable.
fn budget_readings(
    frames: &[EdgeFrame],
    book: &KeyedBook,
    params: &Params,
    level: u32,
    lambda: f64,
    window: f64,
    on_key: &mut dyn FnMut(u64),
) -> bool {
    let copies = copies_spread(params);
    let mut total = 0;
    for f in frames {
        let n = f.feature_count;
        let scale = lambda / f.l;
        if !flat_readings(f.n_cond, scale, window, level).reads(f.flat) {
            continue;
        }
        let mut keys = 0usize;
        if !book.desc_keys_marked(
            &f.features[..n],
            &f.feature_err[..n],
            &f.feature_cond[..n],
            scale,
            level,
            params.descriptor_cells,
            window,
            MAX_READINGS,
            false,
            copies,
            &mut |k, _| {
                keys += 1;
                on_key(k)
            },
        ) {
            return false;
        }
        let steps = copy_steps(f.kappa, f.kappa_growth(), scale, window, level, copies);
        total += steps.count() * keys;
    }
    total <= MAX_READINGS
}

/// A copy's rounding over the tolerance: how much further its boxes reach.
fn copies_spread(params: &Params) -> Spread {
    let p = params.target_precision;
    Spread::Copies(p.unit_roundoff() / p.tolerance(params.tolerance_factor))
}

/// The scale steps that copies within the budget may read of an edge with
/// conditioning `kappa` growing at `growth`, scale over length `scale`
/// and component window `window`, at `level`: a copy's steps are read about
/// its own rounded q (within the window's rounding part, at most the
/// window, of this one's).
fn copy_steps(
    kappa: f64,
    growth: f64,
    scale: f64,
    window: f64,
    level: u32,
    copies: Spread,
) -> std::ops::RangeInclusive<u32> {
    let q = edge_scale(kappa, growth, scale, level);
    let w = step_window(window, kappa, growth, scale, level);
    let (lo, hi) = copies.bounds(q, w, w);
    scale_steps_in(lo, hi)
}

/// How much wider than its component's window the seal takes an edge's
/// scale window when it asks whether a copy may read two steps
/// ([`needs_strong`]): the verifier reads about its own q, which a local
/// edit elsewhere (or damage, up to about [`crate::frame::EDIT_RANKS`]
/// changed lengths) moves by up to one window; past that margin an
/// untouched edge near a step could need a strong cell it was not given.
const STRONG_MARGIN: f64 = 2.0;

/// Whether a copy of the edge read `r` with its coefficient at `u` may be
/// read at two scale steps at `level` (the verifier's
/// [`crate::codebook::two_steps`] under its base window, for every copy
/// within the budget and a margin, [`STRONG_MARGIN`]): a v4 seal puts such
/// an edge in a strong cell.
fn needs_strong(r: &EdgeRead, level: u32, u: [f64; 3], copies: Spread) -> bool {
    let kappa = r.frame.kappa_at(u);
    let window = STRONG_MARGIN * r.window;
    copy_steps(kappa, r.growth, r.scale, window, level, copies).count() > 1
}

/// Whether `cell` of `eb` may hold edge read `r` with its coefficient at
/// `u` under a code word whose two-step edges go in strong cells.
fn strong_enough(
    r: &EdgeRead,
    eb: &EdgeBook,
    cell: [i64; 3],
    level: u32,
    u: [f64; 3],
    copies: Spread,
) -> bool {
    eb.strong(cell) || !needs_strong(r, level, u, copies)
}

/// The header version this library's seals write. Tests also seal version
/// 3 (no strong cells), to check that older seals are still judged as they
/// were sealed.
fn sealed_version() -> u32 {
    #[cfg(test)]
    if SEAL_VERSION_3.with(std::cell::Cell::get) {
        return 3;
    }
    HEADER_VERSION as u32
}

#[cfg(test)]
thread_local! {
    static SEAL_VERSION_3: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Seal as header version 3 on this thread (tests).
#[cfg(test)]
pub(crate) fn set_seal_version_3(on: bool) {
    SEAL_VERSION_3.with(|c| c.set(on));
}

/// Cells tried per edge before giving up.
const MAX_CELL_TRIES: usize = 6;

/// Seal with the keyed code book (parameters already checked). Where some
/// edges read each other's code book ([`twins`]), their coarse vertices are
/// moved apart and the moved mesh is sealed instead, up to [`twins::ROUNDS`]
/// times.
pub(super) fn seal(
    mesh: &mut Mesh,
    keys: &KeySet,
    params: &Params,
    payload: &[u8],
    identity: Option<u64>,
    tracker: &mut Tracker,
) -> Result<SealStats> {
    let target = params.target_precision;
    let stored = stored_input(mesh, target)?;
    let mut pos = stored.clone();
    // The connectivity every pass decomposes (passes move vertices only).
    let topo = Topology::build_threads(
        stored.len(),
        mesh.triangles(),
        crate::parallel::thread_count(params.threads),
    )?;
    // One identity for every pass of this seal: a pass that moved a few
    // edges is sealed again with the same code word, so that only the
    // moved edges' placements change (a fresh draw per pass would re-roll
    // every edge's cell, and with it the few that find none).
    let mut id = Identity {
        id: match identity {
            Some(id) => id,
            None => fresh_identity()?,
        },
        fixed: identity.is_some(),
    };
    let jitter_key = {
        let w = keys.stream_words(TWIN_STREAM, 2);
        (w[0], w[1])
    };
    let mut separated = 0;
    // Rounds are counted per kind: a round that moved over-read edges (found
    // while a level was tried, before the placement's twins are known) does
    // not use up one of the twins' rounds. Over-read rounds are counted per
    // phase (before the first twins' move, and after each): every twins'
    // move leaves a few new over-read edges of its own.
    let (mut twin_rounds, mut over_rounds) = (0, 0);
    // The RMS displacement of the last complete seal a pass made (over the
    // diagonal), and the squared moves of the positions it sealed: an extra
    // twins' round is kept only where it leaves the projected distortion
    // within its budget ([`twins::EXTRA_RMS`]).
    let mut last_seal: Option<(f64, f64)> = None;
    let diagonal = mesh.diagonal();
    let mut restarted = false;
    // The complete seal a pass made before it moved twins, at the finest
    // level seen: moving twins can make thin triangles thinner and coarsen
    // the level (a coarser seal: more distortion, a weaker sensitivity),
    // and then the earlier seal, with more twins, is kept instead.
    let mut earlier = FinestSeal::default();
    // What the last twins' round changed (each moved vertex's position
    // before it, and those of the repairs since), and the twins it moved:
    // where the mesh it leaves seals at no level the guard allows (its moves
    // thinned a sliver further), that round alone is undone.
    let mut last_round = LastRound::default();
    // Progress: the first pass (the only one of most seals) reports up to
    // half way, each further pass a quarter of what is left, so that a seal
    // of many rounds keeps reporting and can be cancelled throughout.
    let left = |r: u32| 0.5 * LATER_SHARE.powi(r as i32 - 1);
    let window = |round: u32| match round {
        0 => (0.0, 0.5),
        r => (1.0 - left(r), 1.0 - left(r + 1)),
    };
    // What the last pass read and placed, which the next reuses where no
    // vertex it depends on moved.
    let mut cache = PassCache::default();
    for round in 0.. {
        let (lo, hi) = window(round);
        tracker.window(lo, hi);
        let separate = Separate {
            key: jitter_key,
            round,
            twins: twins::more_rounds(twin_rounds, last_seal.is_some()),
            twin_round: twin_rounds,
            reach: twins::reach_growth(twin_rounds),
            over_read: over_rounds < twins::OVER_READ_ROUNDS,
            // A complete seal is in hand: a coarser one would not be kept.
            coarsest: earlier.level().map_or(LEVELS, |level| level + 1),
        };
        let pass = seal_positions(
            mesh, &topo, &pos, keys, params, payload, &mut id, separate, &mut cache, tracker,
        );
        // Moved twins may leave a mesh near the limits of its storage grid
        // (a thin triangle made thinner) that no level can seal: the
        // unmoved mesh is sealed then, as it would have been without them.
        let pass = match pass {
            // Before that, the last twins' round alone is undone, and the
            // rounds end.
            Err(Error::SealFailed(_)) if earlier.level().is_some() && last_round.edges > 0 => {
                let undone = last_round.undo(&mut pos);
                cache.note_vertices(pos.len(), &undone);
                separated -= last_round.edges;
                last_round = LastRound::default();
                (twin_rounds, over_rounds) = (twins::NO_ROUNDS, 0);
                continue;
            }
            Err(Error::SealFailed(_)) if earlier.level().is_some() => {
                let (stats, out) = *earlier.0.expect("a complete seal in hand");
                mesh.set_positions(out, target)?;
                return Ok(stats);
            }
            // Moves that left no complete seal behind (a twins' move in
            // the pass of an over-read repair, or repairs alone): the rounds
            // start again, once, from the unmoved mesh with no twins' moves,
            // as it would have been sealed without them.
            Err(Error::SealFailed(_)) if separated > 0 && !restarted => {
                restarted = true;
                separated = 0;
                last_round = LastRound::default();
                (twin_rounds, over_rounds) = (twins::NO_ROUNDS, 0);
                let _ = cache.note_moves(&pos, &stored);
                pos = stored.clone();
                continue;
            }
            other => other,
        };
        match pass? {
            Sealing::Done(mut stats, out) => {
                stats.twin_edges_separated = separated;
                // A complete seal that kept twins after the first rounds,
                // none of whose passes left a complete seal to project an
                // extra round from (each came with a repair): one more pass
                // from it may move them, within the budget; it is kept
                // should that pass not.
                let bits = crate::codebook::value_bits(params.symbols);
                if twin_rounds >= twins::ROUNDS
                    && last_seal.is_none()
                    && twins::more_rounds(twin_rounds, true)
                    && twins::worth_moving(
                        twin_rounds,
                        stats.twin_edges_left,
                        stats.edges_sealed,
                        bits,
                    )
                    && stats.rms_displacement <= twins::EXTRA_RMS
                {
                    last_seal = Some((stats.rms_displacement, twins::squared_moves(&stored, &pos)));
                    earlier.offer(Box::new((stats, out)));
                    continue;
                }
                let (stats, out) = *earlier.finest_with(Box::new((stats, out)));
                mesh.set_positions(out, target)?;
                return Ok(stats);
            }
            Sealing::Moved(moved, edges, twin_moves, sealed) => {
                if let Some(e) = &sealed {
                    last_seal = Some((e.0.rms_displacement, twins::squared_moves(&stored, &pos)));
                }
                // An extra twins' round whose moves would take the seal's
                // distortion beyond its budget is not made: the seal is
                // the last complete one (or, where this pass made none, the
                // next pass's, without twins' moves).
                if twin_moves
                    && !twins::within_budget(twin_rounds, last_seal, &stored, &moved, diagonal)
                {
                    twin_rounds = twins::NO_ROUNDS;
                    if let Some(mut e) = sealed {
                        e.0.twin_edges_separated = separated;
                        let (stats, out) = *earlier.finest_with(e);
                        mesh.set_positions(out, target)?;
                        return Ok(stats);
                    }
                    continue;
                }
                if let Some(mut e) = sealed {
                    // Its twins were moved apart `separated` times so far.
                    e.0.twin_edges_separated = separated;
                    earlier.offer(e);
                }
                separated += edges;
                if twin_moves {
                    twin_rounds += 1;
                    over_rounds = 0;
                    last_round = LastRound {
                        edges,
                        ..LastRound::default()
                    };
                } else {
                    over_rounds += 1;
                }
                let changed = cache.note_moves(&pos, &moved);
                last_round.record(&pos, &changed);
                pos = moved;
            }
        }
    }
    unreachable!("the last round seals")
}

/// A complete seal and the positions it sealed.
type CompleteSeal = Box<(SealStats, Vec<[f64; 3]>)>;

/// The vertices the passes since the last twins' round started moved, each
/// with its position before (in the order moved), and the edges that round
/// moved apart (0: no round to undo).
#[derive(Default)]
struct LastRound {
    before: Vec<(u32, [f64; 3])>,
    edges: usize,
}

impl LastRound {
    /// Notes the positions in `pos` of the vertices `changed` that a pass
    /// then moved.
    fn record(&mut self, pos: &[[f64; 3]], changed: &[u32]) {
        if self.edges > 0 {
            self.before
                .extend(changed.iter().map(|&v| (v, pos[v as usize])));
        }
    }

    /// Puts back into `pos` every position the round and the passes since
    /// changed; returns the vertices it put back.
    fn undo(&self, pos: &mut [[f64; 3]]) -> Vec<u32> {
        // Latest first, so that a vertex moved twice gets its first position.
        for &(v, p) in self.before.iter().rev() {
            pos[v as usize] = p;
        }
        self.before.iter().map(|&(v, _)| v).collect()
    }
}

/// The complete seal of the finest level a seal's passes have made so far
/// (a finer level: less distortion, a better sensitivity). Of two at the
/// same level the later is kept: it has fewer twins.
#[derive(Default)]
struct FinestSeal(Option<CompleteSeal>);

impl FinestSeal {
    fn level(&self) -> Option<u32> {
        self.0.as_ref().map(|e| e.0.step_level)
    }

    /// Keeps `seal` unless the one in hand is finer.
    fn offer(&mut self, seal: CompleteSeal) {
        if self
            .level()
            .map_or(true, |level| seal.0.step_level <= level)
        {
            self.0 = Some(seal);
        }
    }

    /// The seal to end with: `last`, unless the one in hand is finer.
    fn finest_with(self, last: CompleteSeal) -> CompleteSeal {
        match self.0 {
            Some(e) if e.0.step_level < last.0.step_level => e,
            _ => last,
        }
    }
}

/// The values a placement's edges carry: the header and payload chunks of
/// the identity's code word, or the anonymous values.
#[derive(Clone, PartialEq)]
struct CodeWord {
    values: Vec<u32>,
    layout: Layout,
    anonymous: bool,
    id: u64,
    /// Its edges that a copy may read at two scale steps go in strong cells
    /// (a header of [`STRONG_CELLS_VERSION`] on; the verifier asks for one
    /// there).
    strong: bool,
}

impl CodeWord {
    /// The value of the edge with descriptor key `desc`.
    fn value(&self, book: &KeyedBook, desc: u64) -> u32 {
        if self.anonymous {
            book.anonymous_value(desc)
        } else {
            let slot = book.slot_hash(desc);
            self.layout.value(&self.values, self.id, slot, book)
        }
    }
}

/// What each further pass of a seal leaves of the progress still to report
/// (the first reports up to half way): how many passes a seal takes is not
/// known ahead, so each takes a quarter of what is left.
const LATER_SHARE: f32 = 0.75;

/// A seal's identity, and whether the caller fixed it (else a pass with
/// hard edges may draw another, which the later passes keep).
struct Identity {
    id: u64,
    fixed: bool,
}

fn fresh_identity() -> Result<u64> {
    let mut b = [0u8; 8];
    crate::keys::os_random(&mut b)?;
    Ok(u64::from_le_bytes(b))
}

/// Key stream of the twins' keyed directions (see [`crate::keys`]).
const TWIN_STREAM: u64 = 17;

/// Which moves a sealing pass may make instead of sealing.
#[derive(Clone, Copy)]
struct Separate {
    /// Key of the moves' keyed directions, and the round (a new draw each).
    key: (u64, u64),
    round: u32,
    /// Twins of the placement may be moved apart.
    twins: bool,
    /// How far they move, over the first rounds' reach, and which twins'
    /// round this is.
    reach: f64,
    twin_round: u32,
    /// Edges over-read at the budget may be moved off their grid lines.
    over_read: bool,
    /// Levels from this one on are not tried.
    coarsest: u32,
}

/// What one sealing pass ends with.
enum Sealing {
    /// The sealed positions, and their figures.
    Done(SealStats, Vec<[f64; 3]>),
    /// The stored positions with some coarse vertices moved, the number of
    /// edges moved and whether they were twins (else over-read edges): to
    /// be sealed again. Twins are moved after a complete placement, which
    /// comes along (the seal keeps it where the moved mesh seals coarser),
    /// or with the repair of a placement's over-read edges (no complete
    /// placement then).
    Moved(Vec<[f64; 3]>, usize, bool, Option<CompleteSeal>),
}

/// What one pass read of every edge and the last full placement it made,
/// for the next pass. A pass moves a few coarse vertices (twins apart, or
/// over-read edges off their grid lines) and seals the whole mesh again:
/// the bench's 1.1M-vertex mesh took six passes of 3-4 s each, most of it
/// reading frames and placing edges that nothing had moved. The next pass
/// reuses an edge's reads where none of the five vertices they are read
/// from moved (with its component's new scale: a move shifts every
/// component scale a little), and its placement where its key and code word
/// are the same and the verifier still reads the scale step it was placed
/// at. Every check on the placed mesh (budget readings, twins) is made
/// afresh.
#[derive(Default)]
struct PassCache {
    /// The vertices moved since the reads were made (the caller notes the
    /// moves between passes: [`PassCache::note_moves`]), and the
    /// fingerprint of the decomposition and orientations they were made on
    /// ([`layout_fingerprint`]).
    moved: Vec<bool>,
    layout: Option<u64>,
    reads: Vec<EdgeReads>,
    placement: Option<CachedPlacement>,
}

/// A full placement of a pass, at `level` under a code word: per edge, what
/// the placement gave (position, whether it needed more than one try, the
/// scale step) and whether it was placed in its flat frame.
struct CachedPlacement {
    level: u32,
    word: CodeWord,
    keyed: Vec<(u64, u32)>,
    placed: Vec<Option<(Placement, bool)>>,
}

/// Where a placement put an edge's odd vertex, whether it needed more than
/// one try, and the scale step it was placed at.
type Placement = ([f64; 3], bool, u32);

impl PassCache {
    /// The next pass seals `next` instead of `pos`; returns the vertices
    /// that differ (bit for bit).
    fn note_moves(&mut self, pos: &[[f64; 3]], next: &[[f64; 3]]) -> Vec<u32> {
        let changed: Vec<u32> = (0..pos.len().min(next.len()))
            .filter(|&v| (0..3).any(|k| pos[v][k].to_bits() != next[v][k].to_bits()))
            .map(|v| v as u32)
            .collect();
        if pos.len() != next.len() {
            self.layout = None;
        } else {
            self.note_vertices(pos.len(), &changed);
        }
        changed
    }

    /// The next pass seals a mesh of `n` vertices in which `moved` moved.
    fn note_vertices(&mut self, n: usize, moved: &[u32]) {
        if self.moved.len() != n {
            self.layout = None;
            return;
        }
        for &v in moved {
            self.moved[v as usize] = true;
        }
    }
}

/// Edges read again per slice where a pass reuses the last one's reads.
const DIRTY_SLICE: usize = 1 << 16;

/// A fingerprint of a pass's coarse edges and orientations: passes move
/// vertices only, and decompose into the same edges unless an ambiguous
/// component's labeling follows the moved geometry. (A multiply-rotate mix of
/// every field; it tells apart two decompositions of one mesh, which is all
/// it is asked.)
fn layout_fingerprint(edges: &[CoarseEdge], tri_comp: &[u32], signs: &[i8]) -> u64 {
    let mix = |h: u64, w: u64| (h ^ w).wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(29);
    let mut h = mix(edges.len() as u64, tri_comp.len() as u64);
    for e in edges {
        let words = [e.a, e.b, e.odd, e.tris[0], e.tris[1], e.opp[0], e.opp[1]];
        h = words.iter().fold(h, |h, &w| mix(h, w as u64));
    }
    h = tri_comp.iter().fold(h, |h, &c| mix(h, c as u64));
    signs.iter().fold(h, |h, &s| mix(h, s as u8 as u64))
}

/// Whether edge `e`'s frames read a vertex for which `moved` holds.
fn reads_moved(e: &CoarseEdge, moved: &impl Fn(u32) -> bool) -> bool {
    moved(e.a)
        || moved(e.b)
        || moved(e.odd)
        || e.opp
            .iter()
            .any(|&o| o != crate::topology::NONE && moved(o))
}

/// Seal the stored positions `pos` of `mesh`'s triangles; as `separate`
/// allows, move the twins apart instead where there are any, and the edges
/// the placed mesh over-reads at the budget where they would coarsen the
/// seal.
#[allow(clippy::too_many_arguments)]
fn seal_positions(
    mesh: &Mesh,
    topo: &Topology,
    pos: &[[f64; 3]],
    keys: &KeySet,
    params: &Params,
    payload: &[u8],
    identity: &mut Identity,
    separate: Separate,
    cache: &mut PassCache,
    tracker: &mut Tracker,
) -> Result<Sealing> {
    let target = params.target_precision;
    let input = mesh.positions();
    let tris = mesh.triangles();
    tracker.phase(0.0, 0.02)?;
    let threads = crate::parallel::thread_count(params.threads);
    tracker.phase(0.02, 0.05)?;
    let dec = decompose_parts_threads(pos, tris, topo, threads)?;
    tracker.phase(0.05, 0.06)?;
    let book = KeyedBook::new(keys, params);
    let diagonal = mesh.diagonal();

    let (tri_comp, signs) = orientations_threads(pos, &dec, &|_| 0.0, threads);
    let sigma = |e: &CoarseEdge| {
        if signs[tri_comp[e.tris[0] as usize] as usize] < 0 {
            -1.0
        } else {
            1.0
        }
    };

    // The scales, and the verifier's scale windows of an unchanged copy (its
    // coarse lengths are the seal's: no even vertex moves within one pass).
    let scales = component_scales(pos, &dec, &tri_comp, signs.len());
    let (lambda, windows) = (&scales.lambda, &scales.window);
    // Half octaves of an edge's cells above level `k` with its coefficient at
    // `u` (exact: one value). They follow u, so the seal checks them again
    // where it places the coefficient.
    let steps_at = |r: &EdgeRead, k: u32, u: [f64; 3]| {
        *scale_steps(edge_scale(r.frame.kappa_at(u), r.growth, r.scale, k), 0.0).start()
    };
    // The level: every edge decidable anywhere within the budget.
    let far = params.translation_budget * diagonal;
    let err = target.error_model(params.tolerance_factor);
    let copies = copies_spread(params);
    let budget_delta_on = |p: &[[f64; 3]], v: u32| err.at(v3(p[v as usize]).length() + far);
    let threads = crate::parallel::thread_count(params.threads);
    // Each edge's exact frames on its triangle (the one it is placed in
    // depends on the level) and their boxes at the budget.
    // (On positions `p`: the pass's own, or a repair's trial moves.)
    let read_on = |p: &[[f64; 3]], e: &CoarseEdge| -> EdgeReads {
        let mut frames = Vec::with_capacity(2);
        edge_frames(p, e, sigma(e), &|_| 0.0, &mut frames);
        let mut at_budget = Vec::with_capacity(2);
        edge_frames(p, e, sigma(e), &|v| budget_delta_on(p, v), &mut at_budget);
        let symmetric = crate::frame::read_twice(&frames);
        let c = tri_comp[e.tris[0] as usize] as usize;
        let (lambda, window) = (lambda[c], windows[c]);
        let make = |f: &EdgeFrame| {
            // The budget frame of the same triangle and kind (worst box when unsure).
            let budget = at_budget
                .iter()
                .filter(|b| b.flat == f.flat && b.axes[0].dot(f.axes[0]) > 0.5)
                .max_by(|a, b| a.err_base.total_cmp(&b.err_base))
                .unwrap_or(f);
            EdgeRead {
                frame: *f,
                budget: budget.box_model(),
                scale: lambda / f.l,
                growth: f.kappa_growth(),
                window,
                symmetric,
                budget_feature_err: budget.feature_err,
            }
        };
        let seals = || frames.iter().filter(|f| f.primary);
        let full = seals().find(|f| !f.flat);
        let flat = seals().find(|f| f.flat);
        let main = full.or(flat).expect("every edge has a frame");
        // The budget's frames are all on the main triangle (flat or not, as
        // the exact ones: the kinds depend on no vertex error), in the order
        // main, flat.
        let kinds = [Some(main.flat), full.and(flat).map(|f| f.flat)];
        let simple_at_budget = at_budget.len() == kinds.iter().flatten().count()
            && at_budget
                .iter()
                .zip(kinds.iter().flatten())
                .all(|(b, &k)| b.primary && b.flat == k);
        EdgeReads {
            main: make(main),
            flat: full.and(flat).map(|f| Box::new(make(f))),
            n_cond: main.n_cond,
            simple_at_budget,
        }
    };
    tracker.phase(0.06, 0.12)?;
    let read = |e: &CoarseEdge| read_on(pos, e);
    // The last pass's reads, where it decomposed the same connectivity into
    // the same orientations: those of edges on vertices that moved are read
    // again, the others take their component's new scale.
    let layout = layout_fingerprint(&dec.edges, &tri_comp, &signs);
    let same = cache.layout == Some(layout) && cache.reads.len() == dec.edges.len();
    let clean: Option<Vec<bool>> = same.then(|| {
        let moved = |v: u32| cache.moved[v as usize];
        dec.edges.iter().map(|e| !reads_moved(e, &moved)).collect()
    });
    let mut previous_placement = cache.placement.take().filter(|_| same);
    match &clean {
        Some(clean) => {
            // Read again in slices, each stored as it is done: the bench's
            // 1.1M-vertex mesh reads three quarters of its edges again after
            // its first twins' move, and a list of them all beside the
            // cache held 300 MB more at the seal's peak.
            let dirty: Vec<usize> = (0..clean.len()).filter(|&i| !clean[i]).collect();
            let slices = dirty.chunks(DIRTY_SLICE);
            let count = slices.len().max(1) as f32;
            for (k, slice) in slices.enumerate() {
                let fresh = crate::parallel::map(slice, threads, |&i| read(&dec.edges[i]));
                for (&i, r) in slice.iter().zip(fresh) {
                    cache.reads[i] = r;
                }
                tracker.at((k + 1) as f32 / count)?;
            }
            let kept = cache.reads.iter_mut().zip(&dec.edges).zip(clean);
            for ((r, e), _) in kept.filter(|x| *x.1) {
                let c = tri_comp[e.tris[0] as usize] as usize;
                r.main.scale = lambda[c] / r.main.frame.l;
                r.main.window = windows[c];
                if let Some(f) = r.flat.as_mut() {
                    f.scale = lambda[c] / f.frame.l;
                    f.window = windows[c];
                }
            }
        }
        None => {
            cache.reads = Vec::new();
            cache.reads = crate::parallel::map_tracked(&dec.edges, threads, read, tracker)?;
            cache.layout = Some(layout);
        }
    }
    cache.moved = vec![false; pos.len()];
    let PassCache {
        reads: edges,
        placement: new_placement,
        ..
    } = cache;
    let edges: &[EdgeReads] = edges;
    // The level: the finest at which every edge stays decidable anywhere within
    // the budget even after the seal moved its coefficient (up to REACH cells
    // further out).
    let fits_read = |r: &EdgeRead, k: u32| {
        let cell = cell_size(k + steps_at(r, k, r.frame.u));
        let u = r.frame.u;
        let norm = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt().max(1e-300);
        let grow = (norm + REACH * cell) / norm;
        let far = [u[0] * grow, u[1] * grow, u[2] * grow];
        let limit = LIMIT * cell;
        r.budget.err_at(far).iter().all(|&x| x <= limit)
            && r.budget
                .err_at([REACH * cell; 3])
                .iter()
                .all(|&x| x <= limit)
    };
    // Some edges fit no level, or only a much coarser one, under that rule:
    // the frame of a thin triangle, whose box grows with |u| faster than the
    // reach allows, or a vertex far out whose error eats the cell. The rule
    // is a worst case (the coefficient moved the whole reach outward); the
    // seal's search checks the box of every point it places, so such an
    // edge can still be placed wherever a valid cell has a box that fits.
    // The level is the finest at which every edge fits the rule except some
    // whose chance of finding no such cell ([`miss_chance`]) adds up to at
    // most MISS_BUDGET; they are counted (`SealStats::edges_reach_limited`).
    // The verifier judges them like any other edge (same cells, same valid
    // density): the relaxation is the seal's search only.
    let density = f64::powi(2.0, -(book.bits as i32));
    let fits_at = |r: &EdgeReads, k: u32| fits_read(r.at(k), k);
    let miss_at = |r: &EdgeReads, k: u32| -> f64 {
        let r = r.at(k);
        if fits_read(r, k) {
            0.0
        } else {
            miss_chance(r, cell_size(k + steps_at(r, k, r.frame.u)), density)
        }
    };
    // Both passes below run on the seal's threads and give the serial
    // result whatever their number: each range reports in edge order, and
    // the totals are taken in that order.
    let level_misses = |k: u32| -> Option<usize> {
        // Each range's miss chances; a range whose own sum passes twice the
        // budget settles it (the sum over every edge, in any order, passes
        // the budget then).
        let parts = crate::parallel::map_ranges(edges.len(), threads, |range| {
            let (mut chances, mut sum) = (Vec::new(), 0.0);
            for r in &edges[range] {
                let p = miss_at(r, k);
                if p > 0.0 {
                    chances.push(p);
                    sum += p;
                    if sum > 2.0 * MISS_BUDGET {
                        return None;
                    }
                }
            }
            Some(chances)
        });
        let mut sum = 0.0;
        let mut count = 0;
        for part in parts {
            for p in part? {
                sum += p;
                count += 1;
                if sum > MISS_BUDGET {
                    return None;
                }
            }
        }
        Some(count)
    };
    // The edges that miss the rule at level `k`, counted up to just past `cap`.
    let failing_at = |k: u32, cap: usize| -> usize {
        crate::parallel::map_ranges(edges.len(), threads, |range| {
            let mut n = 0;
            for r in &edges[range] {
                if !fits_at(r, k) {
                    n += 1;
                    if n > cap {
                        break;
                    }
                }
            }
            n
        })
        .into_iter()
        .sum()
    };
    // The level all but 1/1024 of the edges need under the rule (a robust
    // statistic: one vertex moves a few edges); the others may not coarsen it
    // by more than MAX_COARSENING half octaves (a seal coarsened for a few
    // edges is no useful seal: refused instead).
    let outliers = edges.len() / 1024;
    let bulk = (0..LEVELS)
        .find(|&k| failing_at(k, outliers) <= outliers)
        .unwrap_or(LEVELS - 1);
    let levels = 0..(bulk + MAX_COARSENING + 1).min(LEVELS);
    // The edges that no level can place with confidence; where there are
    // none, the many that still miss the rule at the coarsest level allowed
    // (their small chances add up past the budget). Counted only where no
    // level is within the budget.
    let hard_edges = || {
        let hopeless = edges
            .iter()
            .filter(|r| levels.clone().all(|k| miss_at(r, k) > MISS_BUDGET))
            .count();
        if hopeless > 0 {
            return hopeless;
        }
        let last = levels.end - 1;
        edges.iter().filter(|r| miss_at(r, last) > 0.0).count()
    };
    let too_coarse = |hopeless: usize| {
        let worst = edges
            .iter()
            .map(|r| {
                r.at(levels.end - 1)
                    .budget
                    .err
                    .into_iter()
                    .fold(0.0f64, f64::max)
            })
            .fold(0.0f64, f64::max);
        Error::SealFailed(format!(
            "the storage grid of {} at this placement is too coarse for any useful seal ({} of \
                 {} coarse edges ({:.2}%) cannot carry a decidable code word at any cell size \
                 within {MAX_COARSENING} half octaves of what the other edges need: \
                 their triangles' normals are too uncertain at the budget; a coefficient's \
                 tolerance is up to {worst:.1e} of its edge length): seal at f64 or with more \
                 digits, lower the translation budget, or move the mesh near the origin first",
            target.name(),
            hopeless,
            edges.len(),
            100.0 * hopeless as f64 / edges.len().max(1) as f64,
        ))
    };
    // The finest level whose edges' chances of finding no decidable cell add
    // up to at most the budget; where none does (a few edges with a poor
    // chance at every level: `hard`), each allowed level is tried in turn,
    // and the seal is refused only where no placement is found at any. Only
    // a few such edges (as many as the bulk rule leaves out) are worth the
    // placements; more refuse at once.
    // Where the bulk's level is finer than the first within the budget, it
    // is tried first, on trial (its few edges beyond the rule placed first,
    // so that an attempt that fails fails at once): the chances are an
    // estimate, and a placement found there is a finer seal (a lower RMS and
    // a finer sensitivity).
    let within_budget = levels.clone().find(|&k| level_misses(k).is_some());
    let on_trial_below = within_budget.unwrap_or(LEVELS);
    let (level, last_level, hard) = match within_budget {
        Some(k) => (bulk.min(k), (k + LEVEL_RETRIES).min(LEVELS), None),
        None => match hard_edges() {
            n if n > outliers.max(MIN_HARD_EDGES) => return Err(too_coarse(n)),
            n => (bulk.min(levels.end - 1), levels.end, Some(n)),
        },
    };

    // How far a twin's coarse vertices move at `level`: JITTER_STEPS finest
    // descriptor steps over the best feature's conditioning, times L, at
    // most MAX_CELLS of the edge's own cells (the distortion of the seal's
    // own move is a fraction of one). Where no feature has a grid step (a
    // sliver's: every feature left out of its key), no move changes its key
    // and a twin is not moved (None); an edge moved to be placed (`repair`)
    // moves MAX_CELLS cells, since the move changes its frame, its scale
    // and its cells all the same (a 204K-vertex subdivided fandisk was
    // refused for 2-4 such edges of 153216 at every level before).
    let reach = |i: usize, level: u32, growth: f64, repair: bool| -> Option<(usize, f64)> {
        let r = edges[i].at(level);
        let f = &r.frame;
        let cond = &f.feature_cond[..f.feature_count];
        let most = twins::MAX_CELLS * cell_size(level + steps_at(r, level, f.u));
        let steps = KeyedBook::best_conditioning(cond).and_then(|best| {
            let step =
                KeyedBook::finest_feature_step(cond, r.scale, level, params.descriptor_cells)?;
            Some(twins::JITTER_STEPS * step / best)
        });
        let reach = match steps {
            Some(steps) => steps.min(most),
            None if repair => most,
            None => return None,
        } * growth
            * f.l;
        (reach > 0.0 && reach.is_finite()).then_some((i, reach))
    };
    let moves_of = |edges: &[usize], level: u32, growth: f64, repair: bool| -> Vec<(usize, f64)> {
        edges
            .iter()
            .filter_map(|&i| reach(i, level, growth, repair))
            .collect()
    };
    let moved = |moves: &[(usize, f64)]| {
        let mut moved = pos.to_vec();
        twins::separate(
            &mut moved,
            &dec.edges,
            moves,
            separate.key,
            separate.round,
            target,
        );
        moved
    };
    // Edges that the placed mesh finds over-read at the budget (their
    // features near grid lines): moved off them like twins where rounds are
    // left, instead of coarsening the whole seal. And the twins of the
    // placement found.
    let over_read_edges = std::cell::RefCell::new(Vec::new());
    let twin_edges = std::cell::RefCell::new(Vec::new());
    // Edges that found no decidable cell at a level: where they are a few,
    // moved like over-read edges in the same rounds (their frames, steps and
    // code books change with the move) instead of coarsening or refusing the
    // whole seal.
    let unplaced_edges = std::cell::RefCell::new(Vec::new());

    let mut id = identity.id;
    let last_failure = std::cell::RefCell::new(None);
    // A placement that failed: its first error, and every edge it left unplaced.
    let fail_placing = |unplaced: Vec<usize>, e: Error| {
        *last_failure.borrow_mut() = Some((unplaced.len(), e));
        *unplaced_edges.borrow_mut() = unplaced;
    };
    // Progress follows the first full placement (a retry at a coarser level is rare).
    let tracked = std::cell::Cell::new(false);
    // An edge's descriptor key and half octaves of its cells above the level.
    let key_of = |r: &EdgeRead, level: u32| -> Option<(u64, u32)> {
        let f = &r.frame;
        let n = f.feature_count;
        let desc = book.exact_desc_key(
            &f.features[..n],
            &f.feature_cond[..n],
            r.scale,
            level,
            params.descriptor_cells,
        )?;
        Some((desc, steps_at(r, level, f.u)))
    };
    // The placed u must read the scale step its code book was drawn at. Where
    // the nearest valid cells all cross to the next step (a coefficient whose
    // scale sits just at a step), the neighbouring steps' code books are tried.
    // The position, whether it needed more than the first try, and the step.
    // With `strong` (a v4 code word), a cell must also be strong where a
    // copy may read two scale steps ([`needs_strong`]).
    let place_read =
        |r: &EdgeRead, (desc, steps): (u64, u32), level: u32, value: u32, strong: bool| {
            let tries = [
                Some(steps),
                Some(steps + 1),
                Some(steps + 2),
                steps.checked_sub(1),
            ];
            for j in tries.into_iter().flatten() {
                let eb = book.edge_book(desc, level + j, r.frame.flat);
                // The box fits, and the verifier reads the same scale step there.
                let fits = |u: [f64; 3], cell: [i64; 3]| {
                    let limit = LIMIT * eb.cell;
                    r.budget.err_at(u).iter().all(|&x| x <= limit)
                        && steps_at(r, level, u) == j
                        && (!strong || strong_enough(r, &eb, cell, level, u, copies))
                };
                if let Some((p, retried)) = place_edge(&r.frame, &eb, value, target, &fits) {
                    return Some((p, retried || j != steps, j));
                }
            }
            None
        };
    // What the verifier reads of edge `e` at the budget on positions `p`
    // (its placed odd vertex among them; the error bounds of `stored`'s);
    // false where it reads too much.
    let readings_on = |p: &[[f64; 3]],
                       stored: &[[f64; 3]],
                       e: &CoarseEdge,
                       level: u32,
                       on_key: &mut dyn FnMut(u64)| {
        let mut frames = Vec::with_capacity(4);
        edge_frames(p, e, sigma(e), &|v| budget_delta_on(stored, v), &mut frames);
        let c = tri_comp[e.tris[0] as usize] as usize;
        budget_readings(&frames, &book, params, level, lambda[c], windows[c], on_key)
    };
    // The code word of the last placement tried (its values, layout, whether
    // anonymous, identity), for a repair's trials.
    let code_word: std::cell::RefCell<Option<CodeWord>> = std::cell::RefCell::new(None);
    let incidence = std::cell::OnceCell::new();
    // Where the last placement left the few edges `failing` (over-read, or
    // without a cell): their moves, each the first of its draws under which
    // every edge reading a moved vertex still keys, places and reads within
    // bound ([`repair`]), and how many edges moved; None where none can.
    let repair = |failing: &[usize], level: u32| -> Option<(Vec<[f64; 3]>, usize)> {
        let word = code_word.borrow();
        let word = word.as_ref()?;
        let value = |desc: u64| word.value(&book, desc);
        let inc = incidence.get_or_init(|| repair::Incidence::new(pos.len(), &dec.edges));
        // Every edge in `affected` keys, places and reads within bound on `work`.
        let holds = |work: &mut Vec<[f64; 3]>, affected: &[u32]| -> bool {
            let mut placed = Vec::with_capacity(affected.len());
            for &j in affected {
                let e = &dec.edges[j as usize];
                let reads = read_on(work, e);
                let r = reads.at(level);
                let Some(keys) = key_of(r, level) else {
                    return false;
                };
                let Some((p, _, _)) = place_read(r, keys, level, value(keys.0), word.strong) else {
                    return false;
                };
                placed.push((e.odd, p));
            }
            let undo = repair::swap_in(work, &placed);
            let ok = affected
                .iter()
                .all(|&j| readings_on(work, work, &dec.edges[j as usize], level, &mut |_| {}));
            repair::swap_in(work, &undo);
            ok
        };
        let moves = moves_of(failing, level, 1.0, true);
        if moves.is_empty() {
            return None;
        }
        let mut work = pos.to_vec();
        for &(i, reach) in &moves {
            let draw = |work: &[[f64; 3]], t: u32| {
                let salt = repair::salt(separate.round, t);
                repair::edge_move(work, &dec.edges, inc, i, reach, separate.key, salt, target)
            };
            let mut kept = None;
            for t in 0..repair::TRIES {
                let shift = draw(&work, t);
                let undo = repair::swap_in(&mut work, &shift);
                let mut affected: Vec<u32> = shift
                    .iter()
                    .flat_map(|&(v, _)| inc.of(v))
                    .copied()
                    .collect();
                affected.sort_unstable();
                affected.dedup();
                if holds(&mut work, &affected) {
                    kept = Some(t);
                    break;
                }
                repair::swap_in(&mut work, &undo);
            }
            if kept.is_none() {
                let first = draw(&work, 0);
                repair::swap_in(&mut work, &first);
            }
        }
        Some((work, moves.len()))
    };
    tracker.phase(0.13, 1.0)?;
    let mut seal_at = |level: u32, id: u64| -> Result<Option<Placed>> {
        // Descriptor keys on a grid of `descriptor_cells` cells of each edge's
        // descriptor scale (which the coefficient does not change).
        // Each edge's descriptor key and half octaves of its cells above the
        // level (on the seal's threads; the first failure in edge order).
        let key_range = |range: std::ops::Range<usize>| -> Result<Vec<(u64, u32)>> {
            let mut keyed = Vec::with_capacity(range.len());
            for (r, e) in edges[range.clone()].iter().zip(&dec.edges[range]) {
                // No key where no feature has a finite error bound (triangles so
                // thin that a move of a probe's size turns every angle) or a
                // feature is NaN: the verifier can never decide such an edge,
                // so no seal of this mesh could verify as authentic.
                let (desc, steps) = key_of(r.at(level), level).ok_or_else(|| {
                    Error::SealFailed(format!(
                        "coarse edge {}-{} (odd vertex {}) cannot carry a code word: its \
                         triangles are too degenerate for any of its descriptor's angles to \
                         be read back",
                        e.a, e.b, e.odd
                    ))
                })?;
                keyed.push((desc, steps));
            }
            Ok(keyed)
        };
        let mut keyed: Vec<(u64, u32)> = Vec::with_capacity(edges.len());
        for part in crate::parallel::map_ranges(edges.len(), threads, key_range) {
            keyed.extend(part?);
        }

        let header = SealHeader {
            id,
            precision: target,
            budget_diagonals: params.translation_budget.ceil() as u32,
            level,
            components: dec.components.min(0xffff) as u32,
            coarse_edges: dec.edges.len() as u32,
            parts: {
                let (comp, _) = vertex_components(pos.len(), tris);
                let odd: Vec<u32> = dec.edges.iter().map(|e| e.odd).collect();
                let parts = component_parts(&comp, &odd, &dec.coarse_triangles, pos, &|_| 0.0);
                let exact: Vec<(u32, u32)> = parts.iter().map(|p| (p.edges, p.lo)).collect();
                parts_digest(&exact, &book)
            },
            payload_len: payload.len() as u32,
            version: sealed_version(),
        };
        let layout = Layout::new(header.payload_len, book.bits);
        // The header needs enough independent carriers per chunk; a mesh too small
        // or too symmetric (congruent edges share descriptors) gets an anonymous seal.
        let carried = carriers_per_chunk(keyed.iter().map(|x| x.0), &book, &layout);
        let anonymous = carried.iter().any(|&n| n < MIN_CARRIERS);
        if anonymous && !payload.is_empty() {
            return Err(Error::SealFailed(format!(
                "a {}-byte payload needs at least {MIN_CARRIERS} distinct carriers for each of its {} \
                 chunks; this mesh ({} coarse edges) has too few (too small or too symmetric)",
                payload.len(),
                layout.chunks(),
                dec.edges.len()
            )));
        }
        let word = CodeWord {
            values: encode(&header, payload, &book),
            layout,
            anonymous,
            id: header.id,
            // Anonymous seals too: the verifier, with no version to read,
            // judges every anonymous seal by the strong rule.
            strong: header.version >= STRONG_CELLS_VERSION,
        };
        *code_word.borrow_mut() = Some(word.clone());
        let expected = |desc: u64| word.value(&book, desc);

        // The last pass's placement of an edge whose reads it made on the
        // same vertices, at this level and under this code word: kept where
        // the edge keys as it did and the verifier still reads the scale
        // step it was placed at (the one check of the search that its
        // component's scale changes). A search now may find another cell
        // (a nearer one that the old scale put at another step): this one
        // is as valid, and every later check is made on it.
        // (Taken by the first placement: a later one is at another level.)
        let last = previous_placement.take();
        let previous = last
            .as_ref()
            .filter(|c| c.level == level && c.word == word)
            .zip(clean.as_ref());
        let reused = |i: usize, r: &EdgeRead, keys: (u64, u32)| {
            let (c, clean) = previous?;
            if !clean[i] || c.keyed[i] != keys {
                return None;
            }
            // (The scale also says which frame an edge in the flat band is placed in.)
            let ((p, retried, j), flat) = c.placed[i]?;
            if flat != r.frame.flat {
                return None;
            }
            let u = r.frame.coords(DVec3::from_array(p));
            let strong_ok = || {
                let eb = book.edge_book(keys.0, level + j, r.frame.flat);
                strong_enough(r, &eb, eb.cell(u), level, u, copies)
            };
            (steps_at(r, level, u) == j && (!word.strong || strong_ok())).then_some((p, retried, j))
        };
        let place = |i: &usize| -> Result<([f64; 3], bool, u32)> {
            let (e, r, keys) = (&dec.edges[*i], edges[*i].at(level), keyed[*i]);
            if let Some(placed) = reused(*i, r, keys) {
                return Ok(placed);
            }
            if let Some(placed) = place_read(r, keys, level, expected(keys.0), word.strong) {
                return Ok(placed);
            }
            Err(Error::SealFailed(format!(
                "no placement of odd vertex {} (coarse edge {}-{}) decodes after rounding to {}",
                e.odd,
                e.a,
                e.b,
                target.name()
            )))
        };
        // Where the level is taken on trial (for a few hard edges, `hard`, or
        // below the level within the miss budget), the edges that miss the
        // reach rule are placed first: an attempt that
        // cannot place one of them then fails before every other edge is
        // placed (a full placement of a million-vertex mesh takes seconds, and
        // up to IDENTITY_DRAWS times the allowed levels are tried). Placing is
        // a function of the edge alone, so the full pass below places them
        // again the same way.
        if hard.is_some() || level < on_trial_below {
            let risky: Vec<usize> = (0..dec.edges.len())
                .filter(|&i| !fits_at(&edges[i], level))
                .collect();
            let results = crate::parallel::map(&risky, threads, place);
            let unplaced: Vec<usize> = (0..risky.len())
                .filter(|&k| results[k].is_err())
                .map(|k| risky[k])
                .collect();
            if let Some(e) = results.into_iter().find_map(|p| p.err()) {
                fail_placing(unplaced, e);
                return Ok(None);
            }
        }
        let order: Vec<usize> = (0..dec.edges.len()).collect();
        let placed = if !tracked.replace(true) {
            crate::parallel::map_tracked(&order, threads, place, tracker)?
        } else {
            crate::parallel::map(&order, threads, place)
        };
        drop(last);
        // As the next pass's cache keeps them (with the frame kind), and the
        // first failure in edge order.
        let mut failed = None;
        let placed: Vec<Option<(Placement, bool)>> = (placed.into_iter().zip(edges))
            .map(|(p, r)| match p {
                Ok(x) => Some((x, r.at(level).frame.flat)),
                Err(e) => {
                    failed = failed.take().or(Some(e));
                    None
                }
            })
            .collect();
        // (Moved into the cache where this placement ends: not copied.)
        let stash = |keyed: Vec<(u64, u32)>, placed: Vec<Option<(Placement, bool)>>| {
            Some(CachedPlacement {
                level,
                word: word.clone(),
                keyed,
                placed,
            })
        };
        if let Some(e) = failed {
            let unplaced: Vec<usize> = (0..placed.len()).filter(|&i| placed[i].is_none()).collect();
            *new_placement = stash(keyed, placed);
            fail_placing(unplaced, e);
            return Ok(None);
        }
        let mut out = pos.to_vec();
        let (mut resealed, mut symmetric) = (0, 0);
        let stride = sensitivity::stride(dec.edges.len());
        let mut margins = Vec::with_capacity(dec.edges.len() / stride + 1);
        for (i, ((e, r), p)) in dec.edges.iter().zip(edges).zip(&placed).enumerate() {
            let ((p, retried, j), _) = p.expect("every edge placed");
            out[e.odd as usize] = p;
            resealed += retried as usize;
            symmetric += r.at(level).symmetric as usize;
            if i % stride == 0 {
                margins.push(cell_margins(
                    &r.at(level).frame,
                    &book,
                    keyed[i].0,
                    level + j,
                    p,
                ));
            }
        }
        // The verifier tries every frame, descriptor key and scale step a
        // copy's boxes reach, up to a bound, and calls an edge that reaches
        // more undecidable. A copy within the budget reaches at most what the
        // placed mesh reaches at the budget's error: where that is more (every
        // feature of an edge near a grid line: 8 of 3.4M edges of a
        // 4.5M-vertex mesh at budget 0), this level cannot give a decidable
        // seal, and the next is tried.
        // The same reading finds the twins: edges whose reading includes
        // another edge's exact key (the descriptors are the unmoved mesh's:
        // only odd vertices moved in this pass).
        let exact: Vec<Option<u64>> = keyed.iter().map(|k| Some(k.0)).collect();
        let readings = |i: usize, on_key: &mut dyn FnMut(u64)| {
            let e = &dec.edges[i];
            let mut buf = [edges[i].main.frame; 2];
            let odd = DVec3::from_array(out[e.odd as usize]);
            match edges[i].budget_frames(odd, &mut buf) {
                Some(frames) if !crate::codebook::reference_path() => {
                    let c = tri_comp[e.tris[0] as usize] as usize;
                    budget_readings(frames, &book, params, level, lambda[c], windows[c], on_key)
                }
                _ => readings_on(&out, pos, e, level, on_key),
            }
        };
        // A pair matters where a copy of one's coefficient into the other
        // moves it by a cell or more (in the frames the seal placed them in).
        let sealed_u = |i: usize| {
            let f = &edges[i].at(level).frame;
            f.coords(DVec3::from_array(out[dec.edges[i].odd as usize]))
        };
        let differ = |i: usize, j: usize| {
            let (a, b) = (sealed_u(i), sealed_u(j));
            let cell = cell_size(level + keyed[i].1);
            (0..3).any(|k| (a[k] - b[k]).abs() >= cell)
        };
        let (twins, over) = twins::find(&exact, threads, &readings, &differ);
        *twin_edges.borrow_mut() = twins;
        if let Some(&i) = over.first() {
            let e = &dec.edges[i];
            *last_failure.borrow_mut() = Some((
                0,
                Error::SealFailed(format!(
                    "coarse edge {}-{} (odd vertex {}) reads more descriptor keys at the \
                 translation budget than the verifier tries, at every level tried: seal at f64 \
                 or with more digits, or lower the translation budget",
                    e.a, e.b, e.odd
                )),
            ));
            *over_read_edges.borrow_mut() = over;
            *new_placement = stash(keyed, placed);
            return Ok(None);
        }
        let count_if = |f: &dyn Fn(u64) -> bool| {
            (!anonymous) as usize * keyed.iter().filter(|k| f(book.slot_hash(k.0))).count()
        };
        let (header_edges, payload_edges) = (
            count_if(&|s| layout.is_header(s)),
            count_if(&|s| layout.is_payload(s)),
        );
        *new_placement = stash(keyed, placed);
        Ok(Some(Placed {
            level,
            out,
            resealed,
            symmetric,
            margins,
            anonymous,
            header,
            header_edges,
            payload_edges,
        }))
    };
    // The finest level that fits every edge; should one edge still find no
    // placement there (its valid cells all read another scale step), the next
    // levels are tried. Where hard edges are placed on trial, whether they
    // find a cell also depends on the values they carry, so a seal with a
    // fresh identity (the caller fixed none) draws another and tries again
    // before refusing.
    let draws = if hard.is_none() || identity.fixed {
        1
    } else {
        IDENTITY_DRAWS
    };
    let mut attempt = None;
    'draws: for draw in 0..draws {
        if draw > 0 {
            id = fresh_identity()?;
        }
        for k in level..last_level.min(separate.coarsest) {
            let r = seal_at(k, id)?;
            // The later passes keep the identity this one sealed or moved with.
            identity.id = id;
            if let Some(a) = r {
                attempt = Some(a);
                break 'draws;
            }
            let over = std::mem::take(&mut *over_read_edges.borrow_mut());
            let unplaced = std::mem::take(&mut *unplaced_edges.borrow_mut());
            // Over-read edges first, then a few unplaced ones (as many as the
            // bulk rule leaves out: more say that the level is too fine).
            let few = unplaced.len() <= outliers.max(MIN_HARD_EDGES);
            // A placement that found over-read edges was complete otherwise,
            // and found its twins too: where twins' rounds are left, they
            // move in the same pass as the repair instead of one pass later
            // (each pass seals the whole mesh again: the bench's 1.1M-vertex
            // mesh took 13 passes of 4-6 s each, with over-read rounds of a
            // few edges between its three twins' moves).
            let twins_now = match separate.twins
                && !over.is_empty()
                && twins::worth_moving(
                    separate.twin_round,
                    twin_edges.borrow().len(),
                    dec.edges.len(),
                    book.bits,
                ) {
                true => moves_of(&twin_edges.borrow(), k, separate.reach, false),
                false => Vec::new(),
            };
            // (A placement with over-read edges left none unplaced, so
            // twins move only with the repair of the over-read list.)
            let lists = [Some(&over), few.then_some(&unplaced)];
            for list in lists.into_iter().flatten().filter(|_| separate.over_read) {
                if let Some((mut moved, n)) = repair(list, k) {
                    if twins_now.is_empty() {
                        return Ok(Sealing::Moved(moved, n, false, None));
                    }
                    twins::separate(
                        &mut moved,
                        &dec.edges,
                        &twins_now,
                        separate.key,
                        separate.round,
                        target,
                    );
                    return Ok(Sealing::Moved(moved, n + twins_now.len(), true, None));
                }
            }
        }
    }
    let twin_edges = twin_edges.into_inner();
    let worth = twins::worth_moving(
        separate.twin_round,
        twin_edges.len(),
        dec.edges.len(),
        book.bits,
    );
    let twin_moves = match (separate.twins && worth, &attempt) {
        (true, Some(placed)) => moves_of(&twin_edges, placed.level, separate.reach, false),
        _ => Vec::new(),
    };
    let Some(Placed {
        level,
        out,
        resealed,
        symmetric,
        margins,
        anonymous,
        header,
        header_edges,
        payload_edges,
    }) = attempt
    else {
        if let Some(n) = hard {
            return Err(too_coarse(n));
        }
        return Err(match last_failure.into_inner() {
            // Placements that found no decidable cell: the storage grid is
            // too coarse for these edges at the budget, and the refusal says
            // how many (at the last level tried) and what to do.
            Some((n, Error::SealFailed(first))) if n > 0 => Error::SealFailed(format!(
                "the storage grid of {} at this placement is too coarse for any useful seal \
                 ({n} of {} coarse edges ({:.2}%) find no cell that stays decidable within the \
                 translation budget at the last level tried; the first: {first}): seal at f64 \
                 or with more digits, lower the translation budget, or move the mesh near the \
                 origin first",
                target.name(),
                dec.edges.len(),
                100.0 * n as f64 / dec.edges.len().max(1) as f64,
            )),
            Some((_, e)) => e,
            None => Error::SealFailed("no placement decodes after rounding".into()),
        });
    };
    let (max, rms, mean) = displacement(input, &out, diagonal);
    let sensitivity = if diagonal > 0.0 {
        sensitivity::estimate(&margins, (-(book.bits as f64)).exp2()) / diagonal
    } else {
        0.0
    };
    let stats = SealStats {
        scheme: Scheme::Keyed,
        identity: if anonymous { 0 } else { header.id },
        anonymous,
        translation_budget: params.translation_budget,
        cell_size: cell_size(level),
        sensitivity,
        payload_len: payload.len(),
        header_edges,
        payload_edges,
        symmetric_edges: symmetric,
        edges_sealed: dec.edges.len(),
        edges_resealed: resealed,
        edges_reach_limited: failing_at(level, usize::MAX),
        edges_with_phi: 0,
        max_displacement: max,
        rms_displacement: rms,
        mean_displacement: mean,
        diagonal,
        precision: target,
        primitives: Primitives::Three,
        step_level: level,
        steps: Steps {
            theta_deg: 0.0,
            r: cell_size(level),
            phi_deg: 0.0,
        },
        tie_broken_components: dec.tie_broken_components,
        twin_edges_separated: 0,
        twin_edges_left: twin_edges.len(),
    };
    if !twin_moves.is_empty() {
        let n = twin_moves.len();
        return Ok(Sealing::Moved(
            moved(&twin_moves),
            n,
            true,
            Some(Box::new((stats, out))),
        ));
    }
    Ok(Sealing::Done(stats, out))
}

/// The distances (absolute) from the stored odd-vertex position `p` to the
/// faces of its cell under the code book of `desc` at `level`.
fn cell_margins(
    f: &EdgeFrame,
    book: &KeyedBook,
    desc: u64,
    level: u32,
    p: [f64; 3],
) -> sensitivity::Margins {
    let eb = book.edge_book(desc, level, f.flat);
    let u = f.coords(DVec3::from_array(p));
    let mut m = sensitivity::Margins {
        lo: [0.0; 3],
        hi: [0.0; 3],
        axes: if f.flat { 2 } else { 3 },
    };
    for k in 0..m.axes {
        let (a, b) = eb.bounds(eb.index(u[k], k), k);
        m.lo[k] = (u[k] - a).max(0.0) * f.l;
        m.hi[k] = (b - u[k]).max(0.0) * f.l;
    }
    m
}

/// Whether a stored odd-vertex position decodes to `cell` with the rounded margin.
fn decodes(f: &EdgeFrame, eb: &EdgeBook, p: [f64; 3], cell: [i64; 3]) -> bool {
    let u = f.coords(DVec3::from_array(p));
    // A flat frame's third coordinate is a constant, read exactly.
    let axes = if f.flat { 2 } else { 3 };
    cell[2] == eb.index(u[2], 2)
        && (0..axes).all(|k| {
            let (a, b) = eb.bounds(cell[k], k);
            let m = ROUNDED_MARGIN * eb.cell;
            u[k] >= a + m && u[k] <= b - m
        })
}

/// Whether a stored odd-vertex position decodes to `cell` as stored and as
/// a text copy may hold it: a text precision's digits written as that many
/// fixed decimals (OpenMesh's OBJ writer: fewer significant digits below 0.1,
/// see [`Precision::error_floor`]) and read back into float32 or float64.
fn decodes_stored(
    f: &EdgeFrame,
    eb: &EdgeBook,
    p: [f64; 3],
    cell: [i64; 3],
    target: crate::params::Precision,
) -> bool {
    if !decodes(f, eb, p, cell) {
        return false;
    }
    let crate::params::Precision::Digits(n) = target else {
        return true;
    };
    let fixed = fixed_decimals(p, n);
    decodes(f, eb, fixed, cell) && decodes(f, eb, fixed.map(|x| x as f32 as f64), cell)
}

/// `p` printed with `n` fixed decimals. Not inlined: where the target is
/// binary there is no `n`, and an inlined `powi` was computed ahead of the
/// check on the enum's unset payload (valgrind: a jump on an uninitialised
/// value, result unused).
#[inline(never)]
fn fixed_decimals(p: [f64; 3], n: u8) -> [f64; 3] {
    p.map(|x| crate::stored::fixed_decimal(x, n as i32))
}

/// The new odd-vertex position, and whether it needed more than the first try.
fn place_edge(
    f: &EdgeFrame,
    eb: &EdgeBook,
    expected: u32,
    target: crate::params::Precision,
    fits: &dyn Fn([f64; 3], [i64; 3]) -> bool,
) -> Option<([f64; 3], bool)> {
    let mut skip: Vec<[i64; 3]> = Vec::new();
    for attempt in 0..MAX_CELL_TRIES {
        let (u, cell) = eb.nearest_valid(f.u, expected, SEAL_MARGIN, &skip, f.flat, fits)?;
        let p = round3(f.position(u).to_array(), target);
        if decodes_stored(f, eb, p, cell, target) {
            return Some((p, attempt > 0));
        }
        if let Some(q) =
            grid_neighbours(p, target).find(|&q| decodes_stored(f, eb, q, cell, target))
        {
            return Some((q, true));
        }
        skip.push(cell);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::{LastRound, PassCache};

    #[test]
    fn undoing_the_last_twins_round_restores_every_position_it_and_later_repairs_moved() {
        let p0 = vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        // No round to undo: nothing is recorded.
        let mut none = LastRound::default();
        none.record(&p0, &[0, 1, 2]);
        assert!(none.before.is_empty());
        // The twins' round moves vertices 0 and 1, a repair then moves 1
        // again and 2.
        let mut round = LastRound {
            edges: 1,
            ..LastRound::default()
        };
        let mut p1 = p0.clone();
        p1[0] = [0.5, 0.0, 0.0];
        p1[1] = [1.5, 0.0, 0.0];
        let mut cache = PassCache::default();
        round.record(&p0, &cache.note_moves(&p0, &p1));
        let mut p2 = p1.clone();
        p2[1] = [1.7, 0.0, 0.0];
        p2[2] = [2.5, 0.0, 0.0];
        round.record(&p1, &cache.note_moves(&p1, &p2));
        let mut pos = p2.clone();
        let mut put_back = round.undo(&mut pos);
        assert_eq!(pos, p0);
        put_back.sort_unstable();
        put_back.dedup();
        assert_eq!(put_back, vec![0, 1, 2]);
        // A sign of zero is a move too (positions compare bit for bit).
        let zero = [[0.0; 3]];
        assert_eq!(cache.note_moves(&zero, &[[-0.0, 0.0, 0.0]]), vec![0]);
        assert!(cache.note_moves(&zero, &zero).is_empty());
    }
}
