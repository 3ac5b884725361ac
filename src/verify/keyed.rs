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
    cell_size, edge_scale, flat_readings, scale_steps, step_window, two_steps, Judgement,
    KeyedBook, Spread, DECIDE_SHARE, LEVELS, MAX_READINGS, SCALE_BASE,
};
use crate::error::Result;
use crate::frame::{
    component_scales, edge_frames, orientations, orientations_threads, EdgeFrame, FEATURES,
};
use crate::identity::{decode, decode_beside, Layout, Recovered, Tally, STRONG_CELLS_VERSION};
use crate::keys::KeySet;
use crate::mesh::Mesh;
use crate::params::{Params, Precision, VertexError};
use crate::progress::Tracker;
use crate::report::{EdgeState, Report, SealedMode, StructureChange, Verdict};
use crate::subdivision::{
    decompose_partial_doubting, decompose_partial_threads, CoarseEdge, Decomposition,
};
use crate::topology::Topology;
use crate::wavelet::v3;

/// One way the verifier may read an edge: a frame (its coefficient's box),
/// a descriptor key and a scale step. Its slot is `book.slot_hash(desc_key)`,
/// computed where it is read.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    desc_key: u64,
    /// Index of the frame in its [`EdgeFrames::list`].
    frame: u32,
    /// Half octaves added to the mesh's level for this edge's conditioning.
    kappa_steps: u32,
    /// A flat frame.
    flat: bool,
    /// The exact reading (primary frame, exact scale step and descriptor key):
    /// what the seal used when nothing moved. Only it votes, so that the other
    /// readings' random values (identical across congruent edges) cannot
    /// outvote the code word.
    central: bool,
    /// Its frame reads two scale steps under its base window
    /// ([`Frame::reads_two_steps`]): a v4 seal's edge is valid there only in
    /// a strong cell.
    strong: bool,
    /// Its scale step is read only because connectivity damage widened the
    /// component's window beyond its base window ([`Frame::base_steps`]): a
    /// valid cell there makes the edge undecidable, never valid.
    widened: bool,
}

/// The candidates of every edge (CSR), for one orientation per component.
struct Candidates<'a> {
    frames: &'a EdgeFrames,
    start: Vec<u32>,
    list: Vec<Candidate>,
    /// Too many combinations: undecidable.
    overflow: Vec<bool>,
}

impl Candidates<'_> {
    fn of(&self, i: usize) -> &[Candidate] {
        &self.list[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// The coefficient and its box's half-widths of a candidate.
    #[inline]
    fn coefficient(&self, k: &Candidate) -> ([f64; 3], [f64; 3]) {
        let f = self.frames.frame(k.frame);
        (f.u, f.err)
    }
}

/// What the verifier reads of one candidate frame of an edge ([`EdgeFrame`]):
/// the coefficient's box, the conditioning, the descriptor, and its
/// component's scale (interquartile mean coarse edge) over L (see [`edge_scale`]) and window.
#[derive(Clone, Copy, Debug)]
struct Frame {
    u: [f64; 3],
    err: [f64; 3],
    kappa: f64,
    /// [`EdgeFrame::kappa_growth`].
    growth: f64,
    scale: f64,
    window: f64,
    /// Its component's base window ([`component_scales`]): where it reads
    /// two scale steps, a v4 seal's edge is valid only in a strong cell.
    base_window: f64,
    features: [f64; FEATURES],
    feature_err: [f64; FEATURES],
    feature_cond: [f64; FEATURES],
    feature_count: u8,
    flat: bool,
    /// [`EdgeFrame::n_cond`].
    n_cond: f64,
    primary: bool,
}

impl Frame {
    /// The step window of its component's base window at `level` (the
    /// window an undamaged copy of the seal reads).
    fn base_step_window(&self, level: u32) -> f64 {
        step_window(self.base_window, self.kappa, self.growth, self.scale, level)
    }

    /// Whether this frame's scale step `q` (at `level`) is read two ways
    /// under its component's base window ([`two_steps`]): the seal of a v4
    /// header put such an edge in a strong cell, so only a strong valid cell
    /// is valid (a forger who moves q onto a public step boundary reads two
    /// code books at half the density each).
    fn reads_two_steps(&self, q: f64, level: u32) -> bool {
        two_steps(q, self.base_step_window(level))
    }

    /// The scale steps this frame's `q` (at `level`) takes under its
    /// component's base window: the steps an undamaged copy of the seal may
    /// read. Damage widens the window (an edit of k lengths moves the scale
    /// by more), and each step it adds would be one more code book to try: a
    /// forger who damages the connectivity somewhere and aims q at a step
    /// boundary would try up to five at the widest window. Only these steps
    /// may make an edge valid.
    fn base_steps(&self, q: f64, level: u32) -> std::ops::RangeInclusive<u32> {
        scale_steps(q, self.base_step_window(level))
    }

    fn of(f: &EdgeFrame, (lambda, window, base_window): (f64, f64, f64)) -> Frame {
        Frame {
            u: f.u,
            err: f.err,
            kappa: f.kappa,
            growth: f.kappa_growth(),
            scale: lambda / f.l,
            window,
            base_window,
            features: f.features,
            feature_err: f.feature_err,
            feature_cond: f.feature_cond,
            feature_count: f.feature_count as u8,
            flat: f.flat,
            n_cond: f.n_cond,
            primary: f.primary,
        }
    }
}

/// The candidate frames of every edge (CSR).
struct EdgeFrames {
    /// Edge i's frames are those of (global) index start[i]..start[i + 1].
    start: Vec<u32>,
    /// The frames, in the blocks of consecutive edges that computed them
    /// (one block on one thread); block b's first frame has global index
    /// `base[b]`. Joining the blocks into one list copied every frame on the
    /// calling thread: 85 ms of a 2-thread verify of the bench's 1.1M-vertex
    /// mesh (200 MB), about what the second thread saved on the frames.
    blocks: Vec<Vec<Frame>>,
    base: Vec<u32>,
    /// Edges with two candidate frames.
    symmetric: usize,
}

impl EdgeFrames {
    /// An empty list to append edges to, with room for `m` of them.
    fn with_capacity(m: usize) -> EdgeFrames {
        let mut start = Vec::with_capacity(m + 1);
        start.push(0);
        EdgeFrames {
            start,
            blocks: vec![Vec::with_capacity(m + m / 4)],
            base: vec![0],
            symmetric: 0,
        }
    }

    /// Append one edge's frames (to the last block).
    fn push_edge(&mut self, frames: impl Iterator<Item = Frame>) {
        let last = self.blocks.last_mut().expect("one block at least");
        last.extend(frames);
        let base = *self.base.last().expect("one block at least");
        self.start.push(base + last.len() as u32);
    }

    /// The block holding frame `k` (the last block starting at or before it:
    /// an empty block shares its base with the next).
    #[inline]
    fn block_of(&self, k: u32) -> usize {
        if self.blocks.len() == 1 {
            return 0;
        }
        self.base.partition_point(|&b| b <= k) - 1
    }

    /// Frame `k` (a global index, as [`Candidate::frame`]).
    #[inline]
    fn frame(&self, k: u32) -> &Frame {
        let b = self.block_of(k);
        &self.blocks[b][(k - self.base[b]) as usize]
    }

    fn of(&self, i: usize) -> &[Frame] {
        let (a, z) = (self.start[i], self.start[i + 1]);
        if a == z {
            return &[];
        }
        let b = self.block_of(a);
        let o = self.base[b];
        &self.blocks[b][(a - o) as usize..(z - o) as usize]
    }

    /// The frames of `edges` (in that order) as a list of their own.
    fn subset(&self, edges: &[usize]) -> EdgeFrames {
        let mut sub = EdgeFrames::with_capacity(edges.len());
        for &i in edges {
            sub.push_edge(self.of(i).iter().copied());
        }
        sub
    }

    /// The lists of consecutive ranges of edges, in order, as one (their
    /// frames stay where they are; each list has a block, so the join has
    /// at least one).
    fn join(parts: Vec<EdgeFrames>) -> EdgeFrames {
        let edges: usize = parts.iter().map(|p| p.start.len() - 1).sum();
        let mut all = EdgeFrames {
            start: Vec::with_capacity(edges + 1),
            blocks: Vec::with_capacity(parts.len()),
            base: Vec::with_capacity(parts.len()),
            symmetric: 0,
        };
        all.start.push(0);
        let mut total = 0u32;
        for p in parts {
            all.start.extend(p.start[1..].iter().map(|s| s + total));
            for (block, b) in p.blocks.into_iter().zip(p.base) {
                all.base.push(total + b);
                all.blocks.push(block);
            }
            total = *all.start.last().expect("a start");
            all.symmetric += p.symmetric;
        }
        all
    }
}

/// Every frame of every edge, on positions `pos` (their error bounds `delta`)
/// with orientation `sigma` and component scales `scale`.
fn edge_frame_lists(
    pos: &[[f64; 3]],
    edges: &[CoarseEdge],
    sigma: &(dyn Fn(&CoarseEdge) -> f64 + Sync),
    scale: &(dyn Fn(&CoarseEdge) -> (f64, f64, f64) + Sync),
    params: &Params,
    delta: &(impl Fn(u32) -> f64 + Sync),
    tracker: &mut Tracker,
) -> Result<EdgeFrames> {
    let threads = crate::parallel::thread_count(params.threads);
    #[cfg(test)]
    if crate::codebook::reference_path() {
        return reference::edge_frame_lists(pos, edges, sigma, scale, params, delta, tracker);
    }
    // Ranges append to one list (one thread) or each to its own.
    let fill = |acc: &mut EdgeFrames, r: std::ops::Range<usize>| {
        let mut frames = Vec::with_capacity(4);
        for e in &edges[r] {
            frames.clear();
            edge_frames(pos, e, sigma(e), delta, &mut frames);
            let scale = scale(e);
            acc.symmetric += crate::frame::read_twice(&frames) as usize;
            acc.push_edge(frames.iter().map(|f| Frame::of(f, scale)));
        }
    };
    let mut parts = crate::parallel::fold_ranges_tracked(
        edges.len(),
        threads,
        tracker,
        EdgeFrames::with_capacity,
        fill,
    )?;
    if parts.len() == 1 {
        return Ok(parts.pop().expect("one part"));
    }
    Ok(EdgeFrames::join(parts))
}

/// The candidates of every `stride`-th edge at `level` (a CSR over those
/// edges alone, in order: with `stride` > 1 only [`votes`] and
/// [`anonymous_hits`] read it, which need no edge index): each frame, each
/// scale step its q may take, each descriptor key its features may quantise
/// to (the descriptor grid is `descriptor_cells` cells of the edge's own
/// size, so it is as fine as the tolerance allows).
fn candidates<'a>(
    frames: &'a EdgeFrames,
    book: &KeyedBook,
    params: &Params,
    level: u32,
    stride: usize,
    central_only: bool,
) -> Candidates<'a> {
    let n = frames.start.len() - 1;
    #[cfg(test)]
    if crate::codebook::reference_path() {
        return reference::candidates_in(frames, book, params, level, stride, central_only, 0..n);
    }
    let threads = crate::parallel::thread_count(params.threads);
    let mut parts = crate::parallel::map_ranges(n, threads, |r| {
        candidates_in(frames, book, params, level, stride, central_only, r)
    });
    if parts.len() == 1 {
        return parts.pop().expect("one part");
    }
    // Join the ranges' CSRs in order.
    let mut all = Candidates {
        frames,
        start: Vec::with_capacity(n / stride.max(1) + 2),
        list: Vec::with_capacity(parts.iter().map(|p| p.list.len()).sum()),
        overflow: Vec::with_capacity(n / stride.max(1) + 1),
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

/// [`candidates`] of the sampled edges in `range` (a CSR of its own).
/// `central_only`: just the seal's exact reading of each edge (all that
/// [`votes`] counts).
// One pass, its inputs are the pass's own.
#[allow(clippy::too_many_arguments)]
fn candidates_in<'a>(
    frames: &'a EdgeFrames,
    book: &KeyedBook,
    params: &Params,
    level: u32,
    stride: usize,
    central_only: bool,
    range: std::ops::Range<usize>,
) -> Candidates<'a> {
    let stride = stride.max(1);
    // The sampled edges: the multiples of the stride.
    let first = range.start.div_ceil(stride) * stride;
    let sampled = (first..range.end).step_by(stride);
    candidates_of(frames, book, params, level, central_only, sampled)
}

/// [`candidates_in`] of the edges `edges` (a CSR over them alone, in order).
fn candidates_of<'a>(
    frames: &'a EdgeFrames,
    book: &KeyedBook,
    params: &Params,
    level: u32,
    central_only: bool,
    edges: impl ExactSizeIterator<Item = usize>,
) -> Candidates<'a> {
    let m = edges.len();
    let mut start = Vec::with_capacity(m + 1);
    let mut list = Vec::with_capacity(if central_only {
        m + 1
    } else {
        2 * m + m / 4 + 1
    });
    let mut overflow = vec![false; m];
    let mut descs: Vec<(u64, bool)> = Vec::with_capacity(4);
    start.push(0u32);
    for (o, i) in edges.enumerate() {
        let before = list.len();
        let first_frame = frames.start[i];
        for (fi, f) in frames.of(i).iter().enumerate() {
            let frame = first_frame + fi as u32;
            // Only the readings made at this level; the seal's is marked.
            let reads = flat_readings(f.n_cond, f.scale, f.window, level);
            if !reads.reads(f.flat) {
                continue;
            }
            let seals = f.primary && f.flat == reads.seal_flat;
            let q = edge_scale(f.kappa, f.growth, f.scale, level);
            let j0 = *scale_steps(q, 0.0).start();
            let strong = f.reads_two_steps(q, level);
            let nf = f.feature_count as usize;
            let exact = || {
                book.exact_desc_key(
                    &f.features[..nf],
                    &f.feature_cond[..nf],
                    f.scale,
                    level,
                    params.descriptor_cells,
                )
            };
            if central_only {
                if let Some(k) = seals.then(exact).flatten() {
                    list.push(Candidate {
                        desc_key: k,
                        frame,
                        kappa_steps: j0,
                        flat: f.flat,
                        central: true,
                        strong,
                        widened: false,
                    });
                }
                continue;
            }
            // The descriptor keys do not depend on the coefficient's step;
            // the exact frame's exact reading is marked.
            descs.clear();
            if !book.desc_keys_marked(
                &f.features[..nf],
                &f.feature_err[..nf],
                &f.feature_cond[..nf],
                f.scale,
                level,
                params.descriptor_cells,
                f.window,
                MAX_READINGS,
                seals,
                Spread::Own,
                &mut |k, exact| descs.push((k, exact)),
            ) {
                overflow[o] = true;
                continue;
            }
            let base = f.base_steps(q, level);
            for j in scale_steps(q, step_window(f.window, f.kappa, f.growth, f.scale, level)) {
                for &(k, exact) in &descs {
                    list.push(Candidate {
                        desc_key: k,
                        frame,
                        kappa_steps: j,
                        flat: f.flat,
                        central: exact && j == j0,
                        strong,
                        widened: !base.contains(&j),
                    });
                }
            }
        }
        overflow[o] |= list.len() - before > MAX_READINGS;
        start.push(list.len() as u32);
    }
    Candidates {
        frames,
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

/// Up to this many edges scout every level; the best [`SCOUT_KEEP`] are
/// scored again on [`LEVEL_SAMPLE`] edges.
const SCOUT_SAMPLE: usize = 1024;
const SCOUT_KEEP: usize = 4;

/// The (slot, value) vote of candidate `k` of `c`: where its box sits in one
/// usable cell.
#[inline]
fn vote(c: &Candidates, book: &KeyedBook, level: u32, k: &Candidate) -> Option<(u64, u32)> {
    let eb = book.edge_book(k.desc_key, level + k.kappa_steps, k.flat);
    let (u, err) = c.coefficient(k);
    eb.value_of_box(u, err)
        .map(|v| (book.slot_hash(k.desc_key), v))
}

/// The votes of every central candidate (the wrong candidates of an edge
/// would add random values; only the seal's exact reading votes), edges
/// with too many readings left out.
fn votes(cands: &[&Candidates], book: &KeyedBook, level: u32, threads: usize) -> Vec<(u64, u32)> {
    let mut out = Vec::new();
    for c in cands {
        let in_range = |r: std::ops::Range<usize>| -> Vec<(u64, u32)> {
            r.filter(|&i| !c.overflow[i])
                .flat_map(|i| c.of(i).iter().filter(|k| k.central))
                .filter_map(|k| vote(c, book, level, k))
                .collect()
        };
        for part in crate::parallel::map_ranges(c.start.len() - 1, threads, in_range) {
            out.extend(part);
        }
    }
    out
}

/// Per candidate of a central-only set ([`candidates`] with `central_only`),
/// its [`vote`], which the judge reads again (one keyed edge book per edge
/// instead of two), and, where the candidate reads two scale steps
/// ([`Candidate::strong`]), whether that one cell is strong (true elsewhere).
type CentralValues = Vec<Option<(u64, u32, bool)>>;

fn central_values(c: &Candidates, book: &KeyedBook, level: u32, threads: usize) -> CentralValues {
    let in_range = |r: std::ops::Range<usize>| -> CentralValues {
        c.list[r]
            .iter()
            .map(|k| {
                let eb = book.edge_book(k.desc_key, level + k.kappa_steps, k.flat);
                let (u, err) = c.coefficient(k);
                let v = eb.value_of_box(u, err)?;
                let strong = !k.strong || eb.strong(eb.cell(u));
                Some((book.slot_hash(k.desc_key), v, strong))
            })
            .collect()
    };
    crate::parallel::map_ranges(c.list.len(), threads, in_range).concat()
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
        self.at_slot(book, k, || book.slot_hash(k.desc_key))
    }

    /// [`Expect::of`] where the candidate's slot is known.
    fn at_slot(
        &self,
        book: &KeyedBook,
        k: &Candidate,
        slot: impl FnOnce() -> u64,
    ) -> Option<Option<u32>> {
        match self {
            Expect::Anonymous => Some(Some(book.anonymous_value(k.desc_key))),
            Expect::Header(rec) => rec.expected(slot(), book),
        }
    }

    /// Whether the seal put its edges that read two scale steps in strong
    /// cells ([`STRONG_CELLS_VERSION`] on): then only those are valid there.
    /// Anonymous seals carry no version: every one this library writes uses
    /// strong cells, so they are judged by the strong rule too (an anonymous
    /// seal written before that, by a tree of header version 4 or older,
    /// loses its two-step edges in weak cells: tampered there, never
    /// authentic by accident).
    fn strong_rule(&self) -> bool {
        match self {
            Expect::Header(rec) => {
                rec.header.version >= STRONG_CELLS_VERSION || strong_rule_forced()
            }
            Expect::Anonymous => true,
        }
    }

    /// Whether candidate `k` must sit in a strong cell to be valid.
    fn needs_strong(&self, k: &Candidate) -> bool {
        k.strong && self.strong_rule()
    }
}

/// Edges (of a sample) with a candidate in one cell carrying its anonymous
/// value, and strong where the candidate reads two scale steps: what the
/// judge accepts of an anonymous seal ([`Expect::strong_rule`]). (Without the
/// strong check, a level where the 30 congruent edges of a regular
/// icosahedron all read one weak cell carrying their value by chance, about
/// one key in a hundred, outranked the sealed level, and the judge, which
/// asks for a strong cell there, found every edge invalid.)
fn anonymous_hits(cands: &[&Candidates], book: &KeyedBook, level: u32) -> usize {
    let mut hits = 0;
    for c in cands {
        for i in 0..c.start.len() - 1 {
            if c.overflow[i] {
                continue;
            }
            hits += c.of(i).iter().any(|k| {
                let eb = book.edge_book(k.desc_key, level + k.kappa_steps, k.flat);
                let (u, err) = c.coefficient(k);
                eb.value_of_box(u, err) == Some(eb.carried(book.anonymous_value(k.desc_key)))
                    && (!k.strong || eb.strong(eb.cell(u)))
            }) as usize;
        }
    }
    hits
}

/// Tests judge an older seal by the strong-cell rule too, to show that the
/// rule matters (on the calling thread: run them with one thread).
fn strong_rule_forced() -> bool {
    #[cfg(test)]
    if FORCE_STRONG_RULE.with(std::cell::Cell::get) {
        return true;
    }
    false
}

#[cfg(test)]
thread_local! {
    static FORCE_STRONG_RULE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Every edge judged at `level`: valid where a central reading (`central`
/// holds the seal's exact readings of every edge, [`candidates`] with
/// `central_only`) is, else by all its readings ([`judge_edge`]), which are
/// enumerated for those edges alone. An intact copy reads the seal's own
/// reading at almost every edge, so the enumeration, most of the work of
/// judging, is spent where something moved. One valid reading makes an edge
/// valid whatever the others, so the states are those of judging every
/// reading, except where the readings overflow [`MAX_READINGS`]: such an edge
/// is still valid under its central reading (a forger's single chance of
/// 1 / M^2, no more than any other edge's), undecidable otherwise.
/// `values`: [`central_values`] of `central`, where already computed (else
/// computed here).
fn judge(
    central: &Candidates,
    values: Option<&CentralValues>,
    book: &KeyedBook,
    params: &Params,
    level: u32,
    expect: &Expect,
    threads: usize,
) -> Judged {
    let n = central.start.len() - 1;
    let reference = crate::codebook::reference_path();
    let own;
    let values = match values {
        Some(v) => v,
        None => {
            own = central_values(central, book, level, threads);
            &own
        }
    };
    let mask = ((1u64 << book.bits) - 1) as u32;
    // A central reading whose box sits in one usable cell of the value
    // expected (and within the sealed range, as `EdgeBook::judge` asks); a
    // box over several cells is left to the full enumeration.
    let valid_centrally = |i: usize| {
        let first = central.start[i] as usize;
        !reference
            && central.of(i).iter().enumerate().any(|(j, k)| {
                values[first + j].is_some_and(|(slot, v, strong)| {
                    let (u, err) = central.coefficient(k);
                    expect.at_slot(book, k, || slot).flatten().map(|e| e & mask) == Some(v)
                        && (strong || !expect.needs_strong(k))
                        && !crate::codebook::beyond_range(u, err)
                })
            })
    };
    let judge_range = |r: std::ops::Range<usize>| -> Vec<EdgeState> {
        let first = r.start;
        let mut state = Vec::with_capacity(r.len());
        let mut rest = Vec::new();
        for i in r {
            if valid_centrally(i) {
                state.push(EdgeState::Valid);
            } else {
                state.push(EdgeState::Undecidable);
                rest.push(i);
            }
        }
        let all = candidates_of(
            central.frames,
            book,
            params,
            level,
            false,
            rest.iter().copied(),
        );
        for (o, &i) in rest.iter().enumerate() {
            state[i - first] = judge_edge(&all, book, level, expect, o);
        }
        state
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
    // Any valid candidate makes the edge valid, so the order does not change
    // the state: the seal's own reading first (most edges stop there).
    let list = cands.of(i);
    let reference = crate::codebook::reference_path();
    let central = list.iter().filter(|k| k.central || reference);
    for k in central.chain(list.iter().filter(|k| !k.central && !reference)) {
        let Some(expected) = expect.of(book, k) else {
            seen_undecidable = true;
            continue;
        };
        let (u, err) = cands.coefficient(k);
        match book
            .edge_book(k.desc_key, level + k.kappa_steps, k.flat)
            .judge(u, err, expected, expect.needs_strong(k))
        {
            // A genuine edge whose scale damage moved across a step may sit
            // there, but so may a forger's second (or fifth) try.
            Judgement::Valid if k.widened => seen_undecidable = true,
            Judgement::Valid => return EdgeState::Valid,
            Judgement::Undecidable => seen_undecidable = true,
            Judgement::Invalid => {}
        }
    }
    // Where the copy is stored coarser than the level stands for, a reading
    // the seal used may be missing from the candidates: no invalid reading
    // then proves a change.
    let unguarded = list
        .iter()
        .any(|k| beyond_the_level(cands.frames.frame(k.frame), level));
    if seen_undecidable || list.is_empty() || unguarded {
        EdgeState::Undecidable
    } else {
        EdgeState::Invalid
    }
}

/// Whether this copy's own vertex error (read from the frame's feature boxes:
/// each is the feature's conditioning times the relative vertex error)
/// exceeds the relative vertex error that `level` stands for. The seal
/// guarantees its readings (descriptor grid cells, sub-steps, scale steps)
/// only up to that error, which covers every copy stored at the precision it
/// was sealed for within its translation budget; a copy stored with fewer
/// digits, or moved beyond the budget, may read another step, and an edge
/// there is undecidable rather than invalid (a 6-digit copy of an f32 seal
/// read one edge of bunny_remesh_70k at the neighbouring scale step).
fn beyond_the_level(f: &Frame, level: u32) -> bool {
    let level_error = DECIDE_SHARE * cell_size(level) / SCALE_BASE * f.scale;
    (0..f.feature_count as usize).any(|j| f.feature_err[j] > f.feature_cond[j] * level_error)
}

/// Another seal of this key among some edges (provenance): the cell level
/// whose votes decode to a header naming that level and an identity not yet
/// `seen`, and which of the edges are valid under it (one orientation).
/// `known` holds the recovered seal's header chunks (see [`decode_beside`]).
fn other_seal(
    frames: &EdgeFrames,
    book: &KeyedBook,
    params: &Params,
    edges: &[usize],
    seen: &dyn Fn(u64) -> bool,
    known: &[u32],
) -> Option<(u64, Vec<bool>)> {
    let sub = frames.subset(edges);
    // A smaller sample and fewer tries than the main search: this runs on
    // every tampered mesh, and a real seal's level stands out clearly.
    let stride = (edges.len() / (LEVEL_SAMPLE / 4)).max(1);
    let mut scored: Vec<(u32, u32)> = (0..LEVELS)
        .map(|k| {
            let c = candidates(&sub, book, params, k, stride, true);
            (level_score(&votes(&[&c], book, k, 1), book.bits), k)
        })
        .filter(|s| s.0 > 0)
        .collect();
    scored.sort_unstable_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    for &(_, k) in scored.iter().take(3) {
        let c = candidates(&sub, book, params, k, 1, false);
        let found = decode_beside(&votes(&[&c], book, k, 1), book, Some(known))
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
    let (precision, err) = mesh.stored_error(params.tolerance_factor);
    let pos = mesh.positions();
    // Each vertex's error bound, once (the frames read it about 15 times per edge).
    let deltas: Vec<f64> = pos.iter().map(|&p| err.at(v3(p).length())).collect();
    let delta = |v: u32| deltas[v as usize];
    let book = KeyedBook::new(keys, params);

    let mut judge =
        |d: &Decomposition| judge_decomposition(pos, d, &book, params, &delta, &mut *tracker);
    let base = judge(&dec)?;
    let (mut dec, mut best) =
        tie_by_component(dec, mesh, &topo, base, &mut judge, &book, params, err)?;
    if best.recovered.is_none() && !best.anonymous {
        // No seal reads. A hole in a regular region can leave a rim that a
        // wrong labeling takes for a coarse boundary, the only labeling that
        // explains every face, and a large remeshed patch there a wrong
        // labeling that explains the most: the other labelings of bordered
        // and damaged components are judged too. Kept only where a seal reads
        // (its damage, the rim, is then located and the verdict stays
        // tampered); a wrong key still finds none.
        let doubted =
            decompose_partial_doubting(mesh.positions(), mesh.triangles(), &topo, threads);
        if doubted.alternatives.len() > dec.alternatives.len() {
            let base = judge(&doubted)?;
            let (d, b) =
                tie_by_component(doubted, mesh, &topo, base, &mut judge, &book, params, err)?;
            if b.recovered.is_some() || b.anonymous {
                (dec, best) = (d, b);
            }
        }
    }
    let structure = best.recovered.as_ref().map_or_else(Vec::new, |rec| {
        super::structure::changes(mesh, &dec, &best.state, &rec.header, &book, &delta)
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
    err: VertexError,
) -> Result<(Decomposition, Outcome)> {
    if dec.alternatives.is_empty() {
        return Ok((dec, base));
    }
    let (pos, tris) = (mesh.positions(), mesh.triangles());
    let local = |dec: &Decomposition, state: &[EdgeState], choice: &mut [usize], level, expect| {
        local_choice(
            dec, pos, tris, state, choice, book, params, err, level, expect,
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
    err: VertexError,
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
        let delta = |v: u32| err.at(v3(sub_pos[v as usize]).length());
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

/// Edges of `dec` valid at `level` against `expect` under their exact (the
/// seal's) readings alone (each component in its better orientation where
/// the orientation is not decided).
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
    let scales = component_scales(pos, dec, &tri_comp, signs.len());
    let scale = |e: &CoarseEdge| {
        let c = tri_comp[e.tris[0] as usize] as usize;
        (scales.lambda[c], scales.window[c], scales.base_window[c])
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
        // The seal's exact readings alone: they tell the sealed labeling
        // (almost every edge valid) from the others (almost none), and
        // the judge's enumeration of every other reading, most of its work,
        // is spent where the labeling is wrong. The labeling chosen is then
        // judged in full.
        let cands = candidates(&frames, book, params, level, 1, true);
        let n = cands.start.len() - 1;
        per_sign.push(
            (0..n)
                .map(|i| judge_edge(&cands, book, level, expect, i))
                .collect::<Vec<_>>(),
        );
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

fn judge_decomposition(
    pos: &[[f64; 3]],
    dec: &Decomposition,
    book: &KeyedBook,
    params: &Params,
    delta: &(impl Fn(u32) -> f64 + Sync),
    tracker: &mut Tracker,
) -> Result<Outcome> {
    let threads = crate::parallel::thread_count(params.threads);
    let (tri_comp, signs) = orientations_threads(pos, dec, delta, threads);
    tracker.phase(0.17, 0.4)?;
    let sign_of = |e: &CoarseEdge| signs[tri_comp[e.tris[0] as usize] as usize];
    let scales = component_scales(pos, dec, &tri_comp, signs.len());
    let scale = |e: &CoarseEdge| {
        let c = tri_comp[e.tris[0] as usize] as usize;
        (scales.lambda[c], scales.window[c], scales.base_window[c])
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
    // The sampled edges' frames, copied once: the level search reads them at
    // every level (a few thousand edges stay in cache; `candidates` of the
    // whole set with the stride reads the same edges in the same order).
    let sample_sets: Vec<EdgeFrames> = if stride > 1 {
        let sampled: Vec<usize> = (0..n).step_by(stride).collect();
        frame_sets.iter().map(|f| f.subset(&sampled)).collect()
    } else {
        Vec::new()
    };
    let compute = |level: u32, stride: usize, central_only: bool| -> Vec<Candidates> {
        if crate::codebook::reference_path() {
            return frame_sets
                .iter()
                .map(|f| candidates(f, book, params, level, stride, central_only))
                .collect();
        }
        if stride > 1 {
            sample_sets
                .iter()
                .map(|f| candidates(f, book, params, level, 1, central_only))
                .collect()
        } else {
            frame_sets
                .iter()
                .map(|f| candidates(f, book, params, level, 1, central_only))
                .collect()
        }
    };
    // The same readings are asked for again (the anonymous search ranks the
    // levels the header search scored, and recounts levels it tried): kept on
    // a mesh small enough not to be sampled, where this search is most of the
    // work (an anonymous 642-vertex seal read each set up to three times). On
    // sampled meshes they are recomputed: keeping them would cost memory on a
    // path (no header) that large meshes seldom take.
    type Memo<'a> = std::collections::HashMap<(u32, bool), std::rc::Rc<Vec<Candidates<'a>>>>;
    let memo: std::cell::RefCell<Memo> = Default::default();
    let at = |level: u32, at_stride: usize, central_only: bool| {
        if stride > 1 {
            return std::rc::Rc::new(compute(level, at_stride, central_only));
        }
        let key = (level, central_only);
        if let Some(c) = memo.borrow().get(&key) {
            return c.clone();
        }
        let c = std::rc::Rc::new(compute(level, at_stride, central_only));
        memo.borrow_mut().insert(key, c.clone());
        c
    };

    // The level: among those under which a keyed sample of cell values agrees
    // best, the first whose votes decode to a header with a valid MAC that
    // names that level (symmetric meshes agree at every level: congruent edges
    // share code books, so agreement alone cannot tell).
    let threads = crate::parallel::thread_count(params.threads);
    tracker.phase(0.4, 0.6)?;
    let score_at = |k: u32, c: &[Candidates]| {
        let refs: Vec<&Candidates> = c.iter().collect();
        level_score(&votes(&refs, book, k, threads), book.bits)
    };
    let by_score = |a: &(u32, u32), b: &(u32, u32)| b.0.cmp(&a.0).then(a.1.cmp(&b.1));
    // A scout first, on a mesh with more than a scout's sample: every level
    // on SCOUT_SAMPLE edges, then the best SCOUT_KEEP on the whole sample,
    // the rest in the scout's order. The sealed level's agreement is about
    // ten times any other's at 1024 edges (the shared meshes: 250-263
    // against at most 23), so the scout keeps it and the whole sample only
    // orders what it kept: about a third of the work (40 x 1024 + 4 x 4096
    // readings instead of 40 x 4096) from 8K edges, more between 2K and 8K,
    // where every edge was read at every level.
    let scout_stride = (n / SCOUT_SAMPLE).max(1);
    // The reference path (test builds) scores every level on the whole
    // sample, as before the scout: the reports must not differ.
    let scouted = scout_stride > stride && !crate::codebook::reference_path();
    let scout: Vec<u32> = if scouted {
        let sampled: Vec<usize> = (0..n).step_by(scout_stride).collect();
        let sets: Vec<EdgeFrames> = frame_sets.iter().map(|f| f.subset(&sampled)).collect();
        let mut s: Vec<(u32, u32)> = Vec::with_capacity(LEVELS as usize);
        for k in 0..LEVELS {
            let c: Vec<Candidates> = sets
                .iter()
                .map(|f| candidates(f, book, params, k, 1, true))
                .collect();
            s.push((score_at(k, &c), k));
            tracker.at((k + 1) as f32 / LEVELS as f32 * 0.5)?;
        }
        s.sort_unstable_by(by_score);
        s.iter().filter(|x| x.0 > 0).map(|x| x.1).collect()
    } else {
        (0..LEVELS).collect()
    };
    let (rescored, rest) = if scouted {
        scout.split_at(scout.len().min(SCOUT_KEEP))
    } else {
        (&scout[..], &[][..])
    };
    let base = if scouted { 0.5 } else { 0.0 };
    let mut scored: Vec<(u32, u32)> = Vec::with_capacity(rescored.len());
    for (t, &k) in rescored.iter().enumerate() {
        let score = score_at(k, &at(k, stride, true));
        if score > 0 {
            scored.push((score, k));
        }
        tracker.at(base + (1.0 - base) * (t + 1) as f32 / rescored.len() as f32)?;
    }
    scored.sort_unstable_by(by_score);
    // The levels in the order they are tried: the rescored ones, then the
    // rest in the scout's order.
    let order: Vec<u32> = scored
        .iter()
        .map(|s| s.1)
        .chain(rest.iter().copied())
        .collect();
    let mut level = order.first().copied().unwrap_or(0);
    let mut found = None;
    let mut decidable_share = 0.0;
    // The best share over the levels tried: a wrong key's best-agreeing level
    // is a random one, often too fine to read.
    let mut best_share: f64 = 0.0;
    let mut sets_owned = std::rc::Rc::new(Vec::new());
    let mut values_owned: Vec<CentralValues> = Vec::new();
    tracker.phase(0.6, 0.9)?;
    for (t, &k) in order.iter().take(LEVEL_TRIES).enumerate() {
        // Most headers decode at the first try; the others share what is left.
        tracker.at(1.0 - 0.5f32.powi(t as i32))?;
        // The central readings alone: only they vote, and the judge
        // enumerates the others where it needs them.
        let c = at(k, 1, true);
        let values: Vec<CentralValues> = c
            .iter()
            .map(|set| central_values(set, book, k, threads))
            .collect();
        let all_votes: Vec<(u64, u32)> = values
            .iter()
            .flatten()
            .flatten()
            .map(|&(slot, v, _)| (slot, v))
            .collect();
        let share = all_votes.len() as f64 / (c.len() * n).max(1) as f64;
        best_share = best_share.max(share);
        if k == level {
            decidable_share = share;
        }
        if let Some(rec) = decode(&all_votes, book).filter(|r| r.header.level == k) {
            level = k;
            found = Some(rec);
            sets_owned = c;
            values_owned = values;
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
            anonymous_hits(&refs, book, k)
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
        sets_owned = at(level, 1, true);
    }
    let expect = match &found {
        Some(rec) => Expect::Header(rec),
        None => Expect::Anonymous,
    };
    tracker.phase(0.9, 1.0)?;
    // The edge states under one orientation's set (0: plus, 1: minus).
    let judge_set = |s: usize| {
        sets_owned.get(s).map(|set| {
            let values = values_owned.get(s);
            judge(set, values, book, params, level, &expect, threads).state
        })
    };
    let mut state = judge_set(0).expect("the plus orientation's set");
    if let Some(other) = judge_set(1) {
        // Per undecided component, the orientation with more valid edges.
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
            other_seal(
                &plus,
                book,
                params,
                edges,
                seen,
                &rec.chunks[..rec.layout.header_chunks()],
            )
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

/// The verifier's former passes, kept as the reference of the fast ones
/// (`tests::fast_path_matches_reference_path`): per-edge Vecs of frames, and
/// candidates over every edge of the range with the stride's edges filled in.
#[cfg(test)]
mod reference {
    use super::*;

    pub(super) fn edge_frame_lists(
        pos: &[[f64; 3]],
        edges: &[CoarseEdge],
        sigma: &(dyn Fn(&CoarseEdge) -> f64 + Sync),
        scale: &(dyn Fn(&CoarseEdge) -> (f64, f64, f64) + Sync),
        params: &Params,
        delta: &(impl Fn(u32) -> f64 + Sync),
        tracker: &mut Tracker,
    ) -> Result<EdgeFrames> {
        let per_edge = |e: &CoarseEdge| -> (bool, Vec<Frame>) {
            let mut frames = Vec::with_capacity(2);
            edge_frames(pos, e, sigma(e), delta, &mut frames);
            let scale = scale(e);
            (
                crate::frame::read_twice(&frames),
                frames.iter().map(|f| Frame::of(f, scale)).collect(),
            )
        };
        let threads = crate::parallel::thread_count(params.threads);
        let all = crate::parallel::map_tracked(edges, threads, per_edge, tracker)?;
        let mut out = EdgeFrames::with_capacity(all.len());
        for (twice, f) in all {
            out.symmetric += twice as usize;
            out.push_edge(f.into_iter());
        }
        Ok(out)
    }

    /// Every edge of `range` gets an entry; only every `stride`-th has candidates.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn candidates_in<'a>(
        frames: &'a EdgeFrames,
        book: &KeyedBook,
        params: &Params,
        level: u32,
        stride: usize,
        central_only: bool,
        range: std::ops::Range<usize>,
    ) -> Candidates<'a> {
        let n = range.len();
        let mut start = vec![0u32];
        let mut list = Vec::new();
        let mut overflow = vec![false; n];
        let mut keys = Vec::with_capacity(4);
        for (o, i) in range.enumerate() {
            if stride <= 1 || i % stride == 0 {
                let before = list.len();
                let a = frames.start[i];
                for (fi, f) in frames.of(i).iter().enumerate() {
                    let frame = a + fi as u32;
                    let reads = flat_readings(f.n_cond, f.scale, f.window, level);
                    if !reads.reads(f.flat) {
                        continue;
                    }
                    let seals = f.primary && f.flat == reads.seal_flat;
                    let q = edge_scale(f.kappa, f.growth, f.scale, level);
                    let j0 = *scale_steps(q, 0.0).start();
                    let strong = f.reads_two_steps(q, level);
                    let nf = f.feature_count as usize;
                    keys.clear();
                    let exact = || {
                        book.exact_desc_key(
                            &f.features[..nf],
                            &f.feature_cond[..nf],
                            f.scale,
                            level,
                            params.descriptor_cells,
                        )
                    };
                    if central_only {
                        if let Some(k) = seals.then(exact).flatten() {
                            list.push(Candidate {
                                desc_key: k,
                                frame,
                                kappa_steps: j0,
                                flat: f.flat,
                                central: true,
                                strong,
                                widened: false,
                            });
                        }
                        continue;
                    }
                    if !book.desc_keys(
                        &f.features[..nf],
                        &f.feature_err[..nf],
                        &f.feature_cond[..nf],
                        f.scale,
                        level,
                        params.descriptor_cells,
                        f.window,
                        MAX_READINGS,
                        &mut keys,
                    ) {
                        overflow[o] = true;
                        continue;
                    }
                    let exact = seals.then(exact).flatten();
                    let base = f.base_steps(q, level);
                    for j in
                        scale_steps(q, step_window(f.window, f.kappa, f.growth, f.scale, level))
                    {
                        for &k in &keys {
                            list.push(Candidate {
                                desc_key: k,
                                frame,
                                kappa_steps: j,
                                flat: f.flat,
                                central: exact == Some(k) && j == j0,
                                strong,
                                widened: !base.contains(&j),
                            });
                        }
                    }
                }
                overflow[o] |= list.len() - before > MAX_READINGS;
            }
            start.push(list.len() as u32);
        }
        Candidates {
            frames,
            start,
            list,
            overflow,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::codebook::set_reference_path;
    use crate::{seal_with, shapes, verify, KeySet, Mesh, Params, Precision, SealOptions};

    /// A shared mesh (`../shared/meshes`, or `$MESHSEAL_MESHES`), None when absent.
    fn shared(name: &str) -> Option<Mesh> {
        let dir = std::env::var_os("MESHSEAL_MESHES")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|| {
                std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes")
            });
        let text = std::fs::read_to_string(dir.join(name)).ok()?;
        let mut tok = text
            .lines()
            .map(|l| l.split('#').next().unwrap_or(""))
            .flat_map(|l| l.split_whitespace())
            .skip(1);
        let mut next = || tok.next().expect("token");
        let nv: usize = next().parse().ok()?;
        let nf: usize = next().parse().ok()?;
        next();
        let pos = (0..nv)
            .map(|_| [0; 3].map(|_| next().parse::<f64>().expect("coordinate")))
            .collect();
        let tris = (0..nf)
            .map(|_| {
                assert_eq!(next(), "3");
                [0; 3].map(|_| next().parse::<u32>().expect("index"))
            })
            .collect();
        Some(Mesh::new(pos, tris, Precision::F64).expect("mesh"))
    }

    /// A seal of header version 4 puts every edge that a copy may read at two
    /// scale steps in a strong cell, so it verifies under the rule that asks
    /// for one there; a version 3 seal (no strong cells) still verifies, by
    /// the rule it was sealed under; and the rule matters: the version 3
    /// seal judged by the strong-cell rule loses edges (those it put in the
    /// other half of the cells).
    #[test]
    fn two_step_edges_sit_in_strong_cells_from_version_four() {
        let keys = KeySet::from_secret([3; 32]);
        let params = Params {
            threads: 1,
            ..Params::calibrated()
        };
        let mesh = shapes::icosphere(5, 0.05, 11);
        let opts = SealOptions {
            payload: Vec::new(),
            identity: Some(0x0005_7e09),
        };
        let seal_as = |v3: bool| {
            let mut m = mesh.clone();
            crate::seal::set_seal_version_3(v3);
            let sealed = seal_with(&mut m, &keys, &params, &opts);
            crate::seal::set_seal_version_3(false);
            sealed.expect("seal");
            m
        };
        let judged = |m: &Mesh, forced: bool| {
            super::FORCE_STRONG_RULE.with(|c| c.set(forced));
            let r = verify(m, &keys, &params).expect("verify");
            super::FORCE_STRONG_RULE.with(|c| c.set(false));
            let invalid = r
                .edge_state
                .iter()
                .filter(|s| **s != crate::EdgeState::Valid)
                .count();
            (r.authentic, invalid, r.edge_state.len())
        };
        let v4 = seal_as(false);
        let v3 = seal_as(true);
        assert_ne!(v4.positions(), v3.positions(), "the versions seal alike");
        let (ok4, bad4, n) = judged(&v4, false);
        assert!(ok4, "the v4 seal is not authentic ({bad4} of {n} edges)");
        let (ok3, bad3, _) = judged(&v3, false);
        assert!(ok3, "the v3 seal is not authentic ({bad3} of {n} edges)");
        let (forced3, lost, _) = judged(&v3, true);
        eprintln!("v3 seal under the strong rule: {lost} of {n} edges not valid");
        assert!(!forced3 && lost > 0, "no v3 edge needed a strong cell");
    }

    /// `mesh` with every `every`-th vertex moved by about `amp` of its size.
    fn moved(mesh: &Mesh, every: usize, amp: f64) -> Mesh {
        let d = mesh.diagonal() * amp;
        let mut pos = mesh.positions().to_vec();
        for (i, p) in pos.iter_mut().enumerate().step_by(every) {
            let s = ((i * 2654435761) % 1000) as f64 / 1000.0 - 0.5;
            p[0] += d * s;
            p[1] -= d * s * 0.5;
        }
        Mesh::new(pos, mesh.triangles().to_vec(), mesh.precision()).unwrap()
    }

    /// `mesh` without its face `f` (a hole: connectivity damage).
    fn holed(mesh: &Mesh, f: usize) -> Mesh {
        let mut tris = mesh.triangles().to_vec();
        tris.remove(f % tris.len());
        Mesh::new(mesh.positions().to_vec(), tris, mesh.precision()).unwrap()
    }

    /// The fast quantisation and verifier passes give the reference path's
    /// results bit for bit: sealed positions and statistics, and whole
    /// reports (verdicts, edge and vertex states, regions, recovered header
    /// and payload) of sealed, moved, holed, wrongly keyed and unsealed
    /// copies; generated meshes (closed, ambiguous torus, open patch, two
    /// components) and the small shared meshes when present.
    #[test]
    fn fast_path_matches_reference_path() {
        let t0 = std::time::Instant::now();
        let keys = KeySet::from_secret([7; 32]);
        let wrong = KeySet::from_secret([8; 32]);
        let ico = shapes::icosphere(4, 0.05, 11);
        let tetra = shapes::tetrasphere(3, 0.04, 5);
        let mut meshes: Vec<(String, Mesh)> = vec![
            ("icosphere".into(), ico.clone()),
            ("torus".into(), shapes::torus(10, 7, 2, 0.0, 1, false)),
            ("patch".into(), shapes::patch(6, 3, 0.02, 4)),
            ("union".into(), shapes::union(&ico, &tetra, [3.0, 0.0, 0.0])),
        ];
        for name in [
            "wtt_torus_192.off",
            "wtt_cut_ico_645.off",
            "wtt_bunny_16386.off",
            "elephant_holes_butterfly_22k.off",
        ] {
            match shared(name) {
                Some(m) => meshes.push((name.into(), m)),
                None => eprintln!("skipping {name}: shared meshes not found"),
            }
        }
        let both = |f: &dyn Fn() -> String| {
            set_reference_path(true);
            let slow = f();
            set_reference_path(false);
            (f(), slow)
        };
        let mut compared = 0;
        for (name, mesh) in &meshes {
            // Both budgets on the small meshes, the calibrated one on the others.
            let runs = if mesh.vertex_count() > 5000 { 1 } else { 2 };
            for (budget, payload) in [(2.0, Vec::new()), (0.0, b"payload".to_vec())]
                .into_iter()
                .take(runs)
            {
                let params = Params {
                    translation_budget: budget,
                    ..Params::calibrated()
                };
                let opts = SealOptions {
                    payload,
                    identity: Some(0x005e_ed1d),
                };
                let sealed = || {
                    let mut m = mesh.clone();
                    seal_with(&mut m, &keys, &params, &opts).map(|st| (m, st))
                };
                let (fast, slow) = both(&|| format!("{:?}", sealed()));
                assert!(fast == slow, "{name}, budget {budget}: seals differ");
                let Ok((sealed, _)) = sealed() else { continue };
                let copies = [
                    ("sealed", sealed.clone(), &keys),
                    ("moved", moved(&sealed, 97, 1e-4), &keys),
                    ("holed", holed(&sealed, 31), &keys),
                    ("wrong key", sealed.clone(), &wrong),
                    ("unsealed", mesh.clone(), &keys),
                ];
                for (what, m, k) in &copies {
                    let (fast, slow) = both(&|| format!("{:?}", verify(m, k, &params)));
                    assert!(
                        fast == slow,
                        "{name}, budget {budget}, {what}: reports differ"
                    );
                    compared += 1;
                }
            }
        }
        eprintln!(
            "{compared} reports identical on {} meshes in {:.1} s",
            meshes.len(),
            t0.elapsed().as_secs_f64()
        );
    }
}
