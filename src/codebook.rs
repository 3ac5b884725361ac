//! The per-edge code books, derived from the key in one place for both seal
//! and verify.
//!
//! # Keyed code book (the default, [`crate::Scheme::Keyed`])
//! An edge's coefficient, in its canonical frame ([`crate::frame`]) and in
//! units of its normalisation length, is a point u in R^3. Space is cut into
//! cubic cells of side `cell_size(level)` whose lattice is shifted by a keyed
//! dither per edge and level. The cells are grouped in blocks of 2^bits cells
//! (`bits = log2(M^2)`; 16 x 8 x 8 at M = 32, 32 x 32 x 1 on a flat frame),
//! and every cell has a keyed `bits`-bit value, its place in its block under
//! the block's own keyed permutation ([`crate::cellperm`]):
//!
//! ```text
//! key(block) = SipHash(k_cell; desc_key, level, block_x, block_y, block_z)
//! value(cell) = P_key(block)(place of the cell in its block)
//! ```
//!
//! The edge is valid when the value of the cell that holds u equals the
//! code-word chunk its slot must carry ([`crate::identity`]): a keyed
//! pseudo-random valid set of density 1/M^2 over the joint cells, exactly one
//! valid cell per block, with no period and no symmetry an attacker could use
//! (each block's permutation is keyed on its own; a move within the block
//! always leaves the valid set, a move to another block lands in it with
//! probability 1/M^2). The structure is what makes the seal fast: the valid
//! cell of a block is one inverse permutation away, so the nearest valid
//! cell is the nearest of a few blocks' cells, not a scan of about M^2 cells. `desc_key` is a keyed hash of
//! the edge's quantised local descriptor (shape of its two coarse triangles), so
//! edges of different shape have unrelated code books, and the slot (which
//! chunk an edge carries) is a keyed hash of `desc_key`, so the chunks of the
//! seal's identity and payload are spread over the surface.
//!
//! # Paper code book ([`crate::Scheme::Paper`])
//! The scalar Costa scheme lattices of Wang et al. 2008, indexed by a bin of gr
//! ([`lattices`]), kept so that the published scheme stays reproducible.

use crate::frame::{FEATURES, FEATURE_LIMIT};
use crate::keys::{DerivedKeys, KeySet};
use crate::params::Params;
use crate::quantizer::Lattice;
use crate::siphash::Sip;
use std::f64::consts::{FRAC_PI_2, PI};

/// The seal never makes r larger than this (it takes the exact code word
/// instead of compensating when r is above it), so a larger r is a change: an
/// odd vertex thrown far away cannot hide in the tolerance that its own large
/// coordinates buy it. Paper scheme only.
pub const R_MAX: f64 = 8.0;

/// Domain word of [`EdgeBook::strong`] ("strong"): its hash absorbs one
/// more word than a block key, and this one first.
const DOMAIN_STRONG: u64 = 0x7374_726f_6e67;

/// Side of a cell at level 0, in units of the edge's normalisation length.
pub const CELL_BASE: f64 = 1.0 / 1_048_576.0;
/// Levels are half octaves: cell_size(k) = CELL_BASE * 2^(k/2).
pub const LEVELS: u32 = 40;

/// Smallest edge scale with cells above the mesh's level (see [`scale_steps`]).
pub const SCALE_BASE: f64 = 0.25;
/// At most this many half octaves above the mesh's level.
pub const SCALE_STEPS: u32 = 48;

/// Half octaves by which an edge scales its cells above the mesh's level, from
/// its scale `q = kappa * lambda / L`: its conditioning `kappa` (how far
/// rounding moves its coefficient, [`crate::frame::EdgeFrame::kappa`]) times
/// its component's scale (the interquartile mean coarse edge length,
/// [`crate::frame::component_scales`]) over its own length (rounding is
/// absolute, cells are in units of L). So neither a sliver nor a short edge
/// sets the cell size of the whole mesh. Both readings within a relative
/// `window` of a step: q is a smooth function of M1 (the seal and the verifier
/// read it alike up to rounding), and one vertex moves the scale by little
/// (its window, [`crate::frame::component_scales`]).
#[inline]
pub fn scale_steps(q: f64, window: f64) -> std::ops::RangeInclusive<u32> {
    scale_steps_in(q * (1.0 - window), q * (1.0 + window))
}

/// Whether the verifier reads the scale step of an edge with scale `q` two
/// ways (its `window` about q crosses a step boundary): there an edge is
/// valid only in a [`EdgeBook::strong`] cell (header version 4 on). The
/// boundaries are public, so without that rule a forger could move a
/// coefficient onto one and try two code books at once.
#[inline]
pub fn two_steps(q: f64, window: f64) -> bool {
    let r = scale_steps(q, window);
    r.end() > r.start()
}

/// The steps of every q from `lo` to `hi` ([`scale_steps`]).
#[inline]
pub fn scale_steps_in(lo: f64, hi: f64) -> std::ops::RangeInclusive<u32> {
    let j = |k: f64| half_octaves(k / SCALE_BASE, SCALE_STEPS);
    j(lo)..=j(hi)
}

/// `floor(2 log2 x)` clamped to `0..=max`, `max` when it is NaN: the half
/// octaves of [`scale_steps`] and [`sub_steps`]. Read from the exponent and
/// the mantissa (one comparison with sqrt 2); within a relative 1e-9 of a
/// half-octave boundary, where only the logarithm's rounding decides, it is
/// the libm expression itself ([`half_octaves_libm`]), so the result is the
/// same bit for bit (libm's log2 is off by less than an ulp, 2e-16).
#[inline]
pub fn half_octaves(x: f64, max: u32) -> u32 {
    if reference_path() {
        return half_octaves_libm(x, max);
    }
    // NaN, negative (log2 NaN), zero and below one (negative or -inf: 0).
    if x.is_nan() || x < 0.0 {
        return max;
    }
    if x < 1.0 {
        return 0;
    }
    // At or above 2^(max/2 + 1) (infinity included): max, far from a boundary.
    if x >= f64::from_bits(((1023 + max as u64 / 2 + 1) << 52) & 0x7ff0_0000_0000_0000) {
        return max;
    }
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | (1023u64 << 52));
    const GUARD: f64 = 1e-9;
    if m - 1.0 < GUARD || (m - std::f64::consts::SQRT_2).abs() < GUARD || 2.0 - m < GUARD {
        return half_octaves_libm(x, max);
    }
    let j = 2 * e + (m > std::f64::consts::SQRT_2) as i64;
    j.clamp(0, max as i64) as u32
}

/// [`half_octaves`] as the libm expression (the reference it must equal).
pub fn half_octaves_libm(x: f64, max: u32) -> u32 {
    let s = (2.0 * x.log2()).floor();
    if s.is_nan() {
        max
    } else {
        s.clamp(0.0, max as f64) as u32
    }
}

/// `x.floor() as i64` without the libm call (the target has no SSE4.1
/// rounding instruction): the truncation, one less when it lies above x.
/// Identical for every input, NaN (0) and saturation included.
#[inline]
pub fn floor_i64(x: f64) -> i64 {
    if x.is_nan() || x <= -9.0e18 || reference_path() {
        return x.floor() as i64;
    }
    let t = x as i64;
    t - ((t as f64) > x) as i64
}

/// How far (in cells) the seal may move a coefficient, and the share of a cell
/// its box may take at the translation budget (the seal's decision margin):
/// together they say how much an edge's box may grow while it is placed.
pub const SEAL_REACH: f64 = 10.0;
pub const DECIDE_SHARE: f64 = 0.85 * 0.35;
/// Below this share of its cell left for the box after the reach, an edge's
/// scale no longer grows (such an edge raises the level instead).
const MIN_ROOM: f64 = 1.0 / 16.0;

/// The scale `q` of an edge at `level` for [`scale_steps`]: its conditioning
/// `kappa` at its coefficient ([`crate::frame::EdgeFrame::kappa_at`]) times
/// `scale` (its component's scale, the interquartile mean coarse edge, over L), over the room its box
/// leaves once the seal has moved the coefficient by up to [`SEAL_REACH`]
/// cells. `growth` is how fast kappa grows with |u|
/// ([`crate::frame::EdgeFrame::kappa_growth`]). A level stands for a relative
/// vertex error of `DECIDE_SHARE * cell_size(level) / SCALE_BASE` (over the
/// component's scale); at that error the box of a coefficient moved by the
/// reach grows by `error * scale * growth * reach * sqrt 3`, a share of a cell
/// that does not depend on the cell. So an edge whose normal is poorly
/// conditioned gets coarser cells of its own instead of coarsening every edge
/// through the level, and one vertex changes only the scales of its edges.
pub fn edge_scale(kappa: f64, growth: f64, scale: f64, level: u32) -> f64 {
    let error = DECIDE_SHARE * cell_size(level) / SCALE_BASE * scale;
    let room = 1.0 - error * growth * SEAL_REACH * 3f64.sqrt() / DECIDE_SHARE;
    let room = room.max(MIN_ROOM);
    // Where little room is left, the part of kappa that grows with |u| is
    // damped (by room^2): there cells are large next to |u|, and a scale that
    // followed |u| fully would change between neighbouring cells, leaving the
    // seal no valid cell that reads its own step. Such edges' needs then raise
    // the level a little instead.
    let kappa = 2.0 + (kappa - 2.0) * room * room;
    kappa / room * scale
}

/// The normal's direction error (radians) at a level's vertex error beyond
/// which an edge in [`crate::frame::FLAT_BAND`] is read flat. The seal's box
/// of a full frame grows with |u| times that error, and the coefficients
/// whose box fits a cell span fewer than about ten cells about the origin
/// once it passes about 0.025: too few to hold one of the 1/M^2 valid cells
/// reliably, whatever the cell size (such edges refused the seal of meshes
/// far from the origin). A flat frame's box grows with the edge's direction
/// error alone.
pub const FLAT_TURN: f64 = 0.02;

/// Which readings of an edge the verifier makes at `level`: its full frame,
/// its flat frame, and which one the seal took (`seal_flat`, from the
/// values as they are; within the relative `window` of the component scale
/// and the conditioning's rounding about a threshold both are read). Flat
/// where the frame's normal conditioning `n_cond` passes
/// [`crate::frame::FLAT_CONDITION`], or, in the band above
/// [`crate::frame::FLAT_BAND`], where the normal's error at the level's
/// relative vertex error ([`edge_scale`]) passes [`FLAT_TURN`]: a function
/// of M1 and the level alone, read alike by both sides up to rounding.
pub fn flat_readings(n_cond: f64, scale: f64, window: f64, level: u32) -> FlatReadings {
    use crate::frame::{FLAT_BAND, FLAT_CONDITION};
    let error = DECIDE_SHARE * cell_size(level) / SCALE_BASE * scale;
    let turn = n_cond * error / FLAT_TURN;
    // Rounding moves a conditioning by about itself times the level's error
    // (a quarter of `sub_window`): each threshold is read both ways within
    // half that window (capped where the frames stop), the normal's turn
    // within the scale's window and the conditioning's.
    let gate = |t: f64| 1.0 + (0.5 * sub_window(error, t)).min(MAX_GATE);
    let (w, gate_c, gate_b) = (
        window + sub_window(error, n_cond),
        gate(FLAT_CONDITION),
        gate(FLAT_BAND),
    );
    // NaN (never from finite positions) reads both: both frames of such an
    // edge are made.
    if n_cond.is_nan() || turn.is_nan() {
        return FlatReadings {
            full: true,
            flat: true,
            seal_flat: false,
        };
    }
    let seal_flat = n_cond > FLAT_CONDITION || (n_cond > FLAT_BAND && turn > 1.0);
    if window <= 0.0 {
        // The exact reading: the seal's alone.
        return FlatReadings {
            full: !seal_flat,
            flat: seal_flat,
            seal_flat,
        };
    }
    FlatReadings {
        full: n_cond < FLAT_CONDITION * gate_c && (n_cond < FLAT_BAND * gate_b || turn < 1.0 + w),
        flat: n_cond > FLAT_CONDITION / gate_c || (n_cond > FLAT_BAND / gate_b && turn > 1.0 - w),
        seal_flat,
    }
}

/// Whether the box u +- err lies wholly beyond the sealed range (|u| <=
/// [`U_MAX`]): every cell there is invalid.
pub fn beyond_range(u: [f64; 3], err: [f64; 3]) -> bool {
    let lo_norm: f64 = (0..3)
        .map(|k| (u[k].abs() - err[k]).max(0.0).powi(2))
        .sum::<f64>()
        .sqrt();
    lo_norm > U_MAX
}

/// The widest relative window about a flat threshold (see [`flat_readings`];
/// the frames are made within [`crate::frame::FLAT_FRAMES`] of each).
pub const MAX_GATE: f64 = 0.2;

/// See [`flat_readings`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FlatReadings {
    pub full: bool,
    pub flat: bool,
    pub seal_flat: bool,
}

impl FlatReadings {
    /// Whether a frame (flat or not) is read.
    #[inline]
    pub fn reads(&self, flat: bool) -> bool {
        if flat {
            self.flat
        } else {
            self.full
        }
    }
}

/// The relative window of [`scale_steps`] for a component of `edges` coarse edges.
pub fn scale_window(edges: usize) -> f64 {
    (30.0 / edges.max(1) as f64).clamp(3e-3, 0.2)
}

/// Side of a keyed cell at `level`.
#[inline]
pub fn cell_size(level: u32) -> f64 {
    if reference_path() {
        return cell_size_libm(level);
    }
    match cell_sizes().get(level as usize) {
        Some(&c) => c,
        None => cell_size_libm(level),
    }
}

/// [`cell_size`] as computed (the table holds exactly these values).
fn cell_size_libm(level: u32) -> f64 {
    CELL_BASE * f64::powf(2.0, level as f64 * 0.5)
}

/// Levels of the cell size table: every level a cell, a scale step and a
/// descriptor sub-step can add up to.
const CELL_TABLE: usize = (LEVELS + SCALE_STEPS + SUB_STEPS + 1) as usize;

/// [`cell_size_libm`] of each level below [`CELL_TABLE`], computed once.
fn cell_sizes() -> &'static [f64; CELL_TABLE] {
    static TABLE: std::sync::OnceLock<[f64; CELL_TABLE]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|k| cell_size_libm(k as u32)))
}

#[cfg(test)]
thread_local! {
    static REFERENCE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether this thread runs the slow reference path (test builds only: the
/// libm expressions of the descriptor quantisation and the verifier's former
/// passes, against which the fast ones are compared bit for bit); always
/// false in the library.
#[inline(always)]
pub(crate) fn reference_path() -> bool {
    #[cfg(test)]
    {
        REFERENCE.with(|r| r.get())
    }
    #[cfg(not(test))]
    {
        false
    }
}

/// Switch this thread to the reference path (test builds only).
#[cfg(test)]
pub(crate) fn set_reference_path(on: bool) {
    REFERENCE.with(|r| r.set(on));
}

/// The keyed functions of the keyed code book (SipHash-2-4 keys, wiped on drop).
pub struct KeyedBook {
    desc: (u64, u64),
    dither: (u64, u64),
    cell: (u64, u64),
    slot: (u64, u64),
    mac: (u64, u64),
    /// [`KeyedBook::feature_offset`] of each feature, computed once.
    offsets: [f64; FEATURES],
    /// Bits of a cell value: log2(M^2).
    pub bits: u32,
}

impl Drop for KeyedBook {
    fn drop(&mut self) {
        let mut w = [
            self.desc.0,
            self.desc.1,
            self.dither.0,
            self.dither.1,
            self.cell.0,
            self.cell.1,
            self.slot.0,
            self.slot.1,
            self.mac.0,
            self.mac.1,
        ];
        crate::keys::wipe(&mut w);
        self.desc = (0, 0);
        self.dither = (0, 0);
        self.cell = (0, 0);
        self.slot = (0, 0);
        self.mac = (0, 0);
        self.offsets = [0.0; FEATURES];
    }
}

impl KeyedBook {
    /// Stream 16 of the key derivation (see [`crate::keys`]).
    pub fn new(keys: &KeySet, params: &Params) -> KeyedBook {
        let w = keys.stream_words(16, 10);
        let mut book = KeyedBook {
            desc: (w[0], w[1]),
            dither: (w[2], w[3]),
            cell: (w[4], w[5]),
            slot: (w[6], w[7]),
            mac: (w[8], w[9]),
            offsets: [0.0; FEATURES],
            bits: value_bits(params.symbols),
        };
        for j in 0..FEATURES {
            book.offsets[j] = book.feature_offset(j);
        }
        book
    }

    /// The keyed identity of a quantised descriptor.
    pub fn desc_key(&self, cells: &[i64]) -> u64 {
        let s = cells
            .iter()
            .fold(Sip::new(self.desc.0, self.desc.1), |s, &c| {
                s.absorb(c as u64)
            });
        s.finish()
    }

    /// Keyed offsets of the quantisation grid of descriptor feature `j`, in [0, 1).
    pub fn feature_offset(&self, j: usize) -> f64 {
        let h = Sip::new(self.dither.0, self.dither.1)
            .absorb(u64::MAX - j as u64)
            .finish();
        unit(h)
    }

    /// The dither of the cell lattice of one edge at one level, fractions of a cell.
    pub fn dither(&self, desc_key: u64, level: u32) -> [f64; 3] {
        let s = Sip::new(self.dither.0, self.dither.1)
            .absorb(desc_key)
            .absorb(level as u64);
        [
            unit(s.absorb(0).finish()),
            unit(s.absorb(1).finish()),
            unit(s.absorb(2).finish()),
        ]
    }

    /// The state that an edge's block keys continue, for one edge and level.
    #[inline]
    pub fn edge_state(&self, desc_key: u64, level: u32) -> Sip {
        Sip::new(self.cell.0, self.cell.1)
            .absorb(desc_key)
            .absorb(level as u64)
    }

    /// Which chunk an edge carries (see [`crate::identity::Layout`]).
    pub fn slot_hash(&self, desc_key: u64) -> u64 {
        Sip::new(self.slot.0, self.slot.1).absorb(desc_key).finish()
    }

    /// The value an edge carries in an anonymous seal (no identity).
    pub fn anonymous_value(&self, desc_key: u64) -> u32 {
        let h = Sip::new(self.slot.0, self.slot.1)
            .absorb(desc_key)
            .absorb(0x616e_6f6e)
            .finish();
        (h & ((1u64 << self.bits) - 1)) as u32
    }

    /// A keyed 32-bit value of (round, index, words): the round function of the
    /// header's mixing.
    pub fn round_value(&self, round: u64, index: u64, words: &[u64]) -> u32 {
        let s = Sip::new(self.mac.0, self.mac.1)
            .absorb(0x6d69_7800 | round)
            .absorb(index)
            .absorb_all(words);
        (s.finish() & 0xffff_ffff) as u32
    }

    /// Keyed 32-bit tag of a bit string (the header's and payload's MAC).
    pub fn mac(&self, domain: u64, bytes: &[u8]) -> u32 {
        let mut s = Sip::new(self.mac.0, self.mac.1).absorb(domain);
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            s = s.absorb(u64::from_le_bytes(c.try_into().unwrap()));
        }
        (s.finish_with(chunks.remainder()) & 0xffff_ffff) as u32
    }
}

/// Coefficients of sealed edges stay within this norm of u (in units of L); a
/// box wholly beyond it is invalid, so an odd vertex thrown far away cannot
/// hide in the tolerance its own large coordinates buy it.
pub const U_MAX: f64 = 8.0;
/// The seal keeps |u| below this.
pub const U_CAP: f64 = 0.9 * U_MAX;
/// A tolerance box may meet at most this many cells; a larger one is undecidable.
pub const MAX_BOX_CELLS: usize = 8;
/// At most this many readings of an edge (frames times descriptor keys times
/// scale steps); an edge with more is undecidable unless its exact reading,
/// which the verifier tries first, is valid (that one reading alone is then
/// a forger's chance). Each reading is one more
/// chance of 1/M^2 for a forged coefficient, so this bounds a forger's chance
/// on any one edge at MAX_READINGS / M^2. One frame may take them all: the
/// bound is per edge (honest copies of a 4.5M-vertex mesh had single frames
/// of 144-192 keys, every feature near a grid line).
pub const MAX_READINGS: usize = 256;

/// How one box of possible coefficients relates to an edge's valid cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Judgement {
    Valid,
    Invalid,
    Undecidable,
}

/// The code book of one edge at one level.
#[derive(Clone, Copy, Debug)]
pub struct EdgeBook {
    state: Sip,
    dither: [f64; 3],
    pub cell: f64,
    /// Bits of the value that must match (all of them).
    mask: u32,
    /// Bits of a cell value.
    bits: u32,
    /// log2 of a block's side along each axis (the sides multiply to 2^bits
    /// cells; a flat frame's blocks are one cell thick along its fixed axis).
    block: [u32; 3],
}

impl EdgeBook {
    /// Cell index of a coordinate on axis k.
    #[inline]
    pub fn index(&self, x: f64, k: usize) -> i64 {
        let t = (x / self.cell - self.dither[k]).floor();
        t.clamp(-(1i64 << 52) as f64, (1i64 << 52) as f64) as i64
    }

    /// The cell holding `u`.
    #[inline]
    pub fn cell(&self, u: [f64; 3]) -> [i64; 3] {
        [0, 1, 2].map(|k| self.index(u[k], k))
    }

    /// Bounds of cell `i` on axis k.
    #[inline]
    pub fn bounds(&self, i: i64, k: usize) -> (f64, f64) {
        (
            (i as f64 + self.dither[k]) * self.cell,
            (i as f64 + 1.0 + self.dither[k]) * self.cell,
        )
    }

    /// The seal never uses a cell that holds a coordinate plane (index -1 on
    /// some axis): so negating c, or mirroring it across a plane of the frame,
    /// always leaves its cell.
    #[inline]
    pub fn usable(cell: [i64; 3]) -> bool {
        cell.iter().all(|&i| i != -1)
    }

    /// The keyed value of a cell: its place in its block under the block's
    /// keyed permutation.
    #[inline]
    pub fn value(&self, cell: [i64; 3]) -> u32 {
        let mut block = [0i64; 3];
        let mut place = 0u32;
        let mut shift = 0;
        for k in 0..3 {
            block[k] = cell[k] >> self.block[k];
            place |= ((cell[k] & ((1i64 << self.block[k]) - 1)) as u32) << shift;
            shift += self.block[k];
        }
        crate::cellperm::forward(self.block_key(block), self.bits, place) & self.mask
    }

    /// The keyed permutation's key of one block.
    #[inline]
    fn block_key(&self, block: [i64; 3]) -> u64 {
        self.state
            .absorb(block[0] as u64)
            .absorb(block[1] as u64)
            .absorb(block[2] as u64)
            .finish()
    }

    /// The one cell of `block` whose value is `value`.
    #[inline]
    fn cell_of(&self, block: [i64; 3], value: u32) -> [i64; 3] {
        let place = crate::cellperm::inverse(self.block_key(block), self.bits, value);
        let mut cell = [0i64; 3];
        let mut shift = 0;
        for k in 0..3 {
            let local = (place >> shift) & ((1u32 << self.block[k]) - 1);
            cell[k] = (block[k] << self.block[k]) + local as i64;
            shift += self.block[k];
        }
        cell
    }

    /// Whether `cell` is in the strong half of the cells (a keyed bit of the
    /// cell, independent of its value): where the verifier reads an edge's
    /// scale step two ways ([`two_steps`]), only a strong valid cell is
    /// valid (header version 4 on), so the two code books it reads there
    /// hold 1/M^2 valid cells between them, not 2/M^2, and a forger who
    /// aims a coefficient at a public step boundary gains nothing.
    #[inline]
    pub fn strong(&self, cell: [i64; 3]) -> bool {
        self.state
            .absorb(DOMAIN_STRONG)
            .absorb(cell[0] as u64)
            .absorb(cell[1] as u64)
            .absorb(cell[2] as u64)
            .finish()
            & 1
            == 0
    }

    /// The part of a chunk value this edge can carry.
    #[inline]
    pub fn carried(&self, chunk: u32) -> u32 {
        chunk & self.mask
    }

    /// Whether every, no, or some of the coefficients in the box u +- err
    /// sit in a valid cell for `expected` (None: every cell is invalid);
    /// with `strong`, a valid cell must also be [`EdgeBook::strong`].
    pub fn judge(
        &self,
        u: [f64; 3],
        err: [f64; 3],
        expected: Option<u32>,
        strong: bool,
    ) -> Judgement {
        if beyond_range(u, err) {
            return Judgement::Invalid;
        }
        let mut lo = [0i64; 3];
        let mut hi = [0i64; 3];
        let mut cells = 1usize;
        for k in 0..3 {
            if !err[k].is_finite() {
                return Judgement::Undecidable;
            }
            lo[k] = self.index(u[k] - err[k], k);
            hi[k] = self.index(u[k] + err[k], k);
            cells = cells.saturating_mul((hi[k] - lo[k] + 1) as usize);
            if cells > MAX_BOX_CELLS {
                return Judgement::Undecidable;
            }
        }
        let (mut any_valid, mut any_invalid) = (false, false);
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    let cell = [x, y, z];
                    let ok = EdgeBook::usable(cell)
                        && expected.is_some_and(|e| self.value(cell) == self.carried(e))
                        && (!strong || self.strong(cell));
                    any_valid |= ok;
                    any_invalid |= !ok;
                }
            }
        }
        match (any_valid, any_invalid) {
            (true, false) => Judgement::Valid,
            (false, true) => Judgement::Invalid,
            _ => Judgement::Undecidable,
        }
    }

    /// The value of the one usable cell holding the box, if it is one cell.
    pub fn value_of_box(&self, u: [f64; 3], err: [f64; 3]) -> Option<u32> {
        let mut cell = [0i64; 3];
        for k in 0..3 {
            if !err[k].is_finite() {
                return None;
            }
            let (a, b) = (self.index(u[k] - err[k], k), self.index(u[k] + err[k], k));
            if a != b {
                return None;
            }
            cell[k] = a;
        }
        EdgeBook::usable(cell).then(|| self.value(cell))
    }

    /// The point of a valid cell nearest to `u`, at least `margin` cells inside
    /// it, within the ball |u| <= U_CAP, for which `fits` holds; `skip` cells
    /// are passed over (a cell whose placement failed after rounding); `fits`
    /// is given the point and its cell. Cells are
    /// visited by increasing distance, so the first hit of each distance shell
    /// is the nearest. `fixed_z`: a flat frame (the third coordinate is fixed
    /// and the second is a length).
    // One search, its inputs are the search's own (no struct would say more).
    #[allow(clippy::too_many_arguments)]
    pub fn nearest_valid(
        &self,
        u: [f64; 3],
        expected: u32,
        margin: f64,
        skip: &[[i64; 3]],
        fixed_z: bool,
        fits: &dyn Fn([f64; 3], [i64; 3]) -> bool,
    ) -> Option<([f64; 3], [i64; 3])> {
        // Start from u pulled inside the cap.
        let norm = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        let u = if norm > U_CAP * 0.95 {
            let s = U_CAP * 0.95 / norm;
            [u[0] * s, u[1] * s, u[2] * s]
        } else {
            u
        };
        let home = [
            self.index(u[0], 0),
            self.index(u[1], 1),
            self.index(u[2], 2),
        ];
        let m = margin * self.cell;
        // The point of cell `c` (shrunk by the margin) nearest to u.
        let clamp = |c: [i64; 3]| -> [f64; 3] {
            let mut p = [0.0; 3];
            for k in 0..3 {
                let (a, b) = self.bounds(c[k], k);
                p[k] = u[k].clamp(a + m, b - m);
            }
            p
        };
        let dist2 = |p: [f64; 3]| -> f64 { (0..3).map(|k| (p[k] - u[k]).powi(2)).sum() };
        let mut best: Option<(f64, [f64; 3], [i64; 3])> = None;
        let max_radius = if fixed_z {
            MAX_FLAT_RADIUS
        } else {
            MAX_SEARCH_RADIUS
        };
        // Each block holds exactly one cell of each value: the search visits
        // blocks by rings about u's block and takes that cell of each.
        let side = |k: usize| 1i64 << self.block[k];
        let axes = if fixed_z { 2 } else { 3 };
        let home_block = [
            home[0] >> self.block[0],
            home[1] >> self.block[1],
            home[2] >> self.block[2],
        ];
        let min_side = (0..axes).map(side).min().unwrap_or(1);
        let want = self.carried(expected);
        let rings = max_radius / min_side + 2;
        for ring in 0..=rings {
            // Every cell of this ring is at least (ring - 1) blocks away along
            // some axis.
            let ring_min = ((ring - 1).max(0) * min_side) as f64 * self.cell;
            if let Some((d2, _, _)) = best {
                if ring_min * ring_min > d2 {
                    break;
                }
            }
            let zr = if fixed_z { 0 } else { ring };
            for dx in -ring..=ring {
                for dy in -ring..=ring {
                    let edge_xy = dx.abs() == ring || dy.abs() == ring;
                    let zs: &mut dyn Iterator<Item = i64> = if edge_xy {
                        &mut (-zr..=zr)
                    } else if fixed_z {
                        continue;
                    } else {
                        &mut [-ring, ring].into_iter()
                    };
                    for dz in zs {
                        let b = [home_block[0] + dx, home_block[1] + dy, home_block[2] + dz];
                        // The block's nearest point to u: nothing nearer inside.
                        let near2: f64 = (0..3)
                            .map(|k| {
                                let lo = self.bounds(b[k] << self.block[k], k).0;
                                let hi = self.bounds((b[k] + 1) << self.block[k], k).0;
                                (lo - u[k]).max(u[k] - hi).max(0.0).powi(2)
                            })
                            .sum();
                        if best.is_some_and(|x| near2 >= x.0) {
                            continue;
                        }
                        let c = self.cell_of(b, want);
                        let far = (0..3).any(|k| (c[k] - home[k]).abs() > max_radius);
                        // A flat frame's second coordinate is a length.
                        let negative = fixed_z && c[1] < 0;
                        if far || negative || !EdgeBook::usable(c) || skip.contains(&c) {
                            continue;
                        }
                        let p = clamp(c);
                        let d2 = dist2(p);
                        if best.is_some_and(|x| d2 >= x.0) {
                            continue;
                        }
                        let norm2: f64 = p.iter().map(|x| x * x).sum();
                        if norm2 > U_CAP * U_CAP {
                            continue;
                        }
                        debug_assert_eq!(self.value(c), want);
                        // `fits`: the box of the new coefficient stays decidable.
                        if fits(p, c) {
                            best = Some((d2, p, c));
                        }
                    }
                }
            }
        }
        best.map(|(_, p, c)| (p, c))
    }
}

/// Cells searched in each direction before the seal gives up on an edge
/// (the nearest of 1024 equally likely cells is about 6 away).
pub const MAX_SEARCH_RADIUS: i64 = 24;
/// The same for a flat frame (two coordinates, the second a length: the
/// nearest of 1024 cells of a half-plane is about 25 away).
pub const MAX_FLAT_RADIUS: i64 = 80;

impl KeyedBook {
    /// The code book of an edge with descriptor key `desc_key` at `level`. A
    /// flat frame has the same valid density 1/M^2 over its two free
    /// coordinates (its nearest valid cell is farther: [`MAX_FLAT_RADIUS`]).
    pub fn edge_book(&self, desc_key: u64, level: u32, flat: bool) -> EdgeBook {
        let bits = self.bits;
        // Blocks as near to cubes (squares on a flat frame) as powers of two allow.
        let block = if flat {
            [bits - bits / 2, bits / 2, 0]
        } else {
            let x = bits.div_ceil(3);
            let y = (bits - x).div_ceil(2);
            [x, y, bits - x - y]
        };
        EdgeBook {
            state: self.edge_state(desc_key, level),
            dither: self.dither(desc_key, level),
            cell: cell_size(level),
            mask: ((1u64 << bits) - 1) as u32,
            bits,
            block,
        }
    }

    /// The seal's reading of a descriptor: its key at these exact features
    /// (no error bound, no window; see [`KeyedBook::desc_keys`]).
    pub fn exact_desc_key(
        &self,
        features: &[f64],
        cond: &[f64],
        scale: f64,
        level: u32,
        cells: f64,
    ) -> Option<u64> {
        let zero = [0.0; FEATURES];
        let n = features.len();
        if reference_path() {
            // As it was: the general enumeration into a Vec.
            let mut k = Vec::with_capacity(1);
            return self
                .desc_keys(
                    features,
                    &zero[..n],
                    cond,
                    scale,
                    level,
                    cells,
                    0.0,
                    1,
                    &mut k,
                )
                .then(|| k[0]);
        }
        // The enumeration of `desc_keys` at no error and no window: one base
        // step, one sub-step and one word per feature.
        let best = Self::best_conditioning(cond)?;
        // A NaN feature's box would span the whole range: more than one key.
        let (base, words) = self.exact_words(features, cond, scale, level, cells, best)?;
        let s = Sip::new(self.desc.0, self.desc.1).absorb((n as i64 | (base as i64) << 8) as u64);
        Some(
            words[..n]
                .iter()
                .fold(s, |s, &w| s.absorb(w as u64))
                .finish(),
        )
    }

    /// The best (smallest finite) conditioning of a descriptor's features,
    /// which sets its base step; None where no feature has a finite one.
    pub fn best_conditioning(cond: &[f64]) -> Option<f64> {
        let best = cond
            .iter()
            .copied()
            .filter(|c| c.is_finite())
            .fold(f64::INFINITY, f64::min);
        best.is_finite().then_some(best)
    }

    /// The grid step (radians) of the best-conditioned descriptor feature in
    /// the exact reading ([`KeyedBook::exact_desc_key`]): the finest grid of
    /// the descriptor, so a change of several of these in some feature gives
    /// another key. None where no feature has a finite conditioning or the
    /// finest grid is coarser than [`MAX_FEATURE_STEP`] (every feature is
    /// then left out of the key, and no move of the vertices changes it).
    pub fn finest_feature_step(cond: &[f64], scale: f64, level: u32, cells: f64) -> Option<f64> {
        let best = Self::best_conditioning(cond)?;
        let base = half_octaves(best * scale / SCALE_BASE, SCALE_STEPS);
        let step = cells * cell_size(level + base);
        (step <= MAX_FEATURE_STEP).then_some(step)
    }

    /// The descriptor keys the features may quantise to, given their error
    /// bounds `err`: one when every feature is clear of its grid lines, more
    /// near them. Appends to `out`; false when there would be more than `max`.
    ///
    /// Each feature's grid follows its own error bound: the best conditioned
    /// feature's scale `min(cond) * scale` reads a step above `level`
    /// ([`scale_steps`], within `window`; 0 is the exact reading), and
    /// feature j's grid is `cells`
    /// cells at that step plus [`sub_steps`] of `cond[j] / min(cond)` (its
    /// box at the budget is then about `DECIDE_SHARE` of such a cell). So a
    /// poorly conditioned angle (a sliver) coarsens its own grid, not the
    /// others', and a move of an even vertex leaves some feature's cell; a
    /// feature [`SUB_STEPS`] or more above the best (a needle's normal) is
    /// left out, and so is one whose step would exceed [`MAX_FEATURE_STEP`].
    // One enumeration over the features' own inputs.
    #[allow(clippy::too_many_arguments)]
    pub fn desc_keys(
        &self,
        features: &[f64],
        err: &[f64],
        cond: &[f64],
        scale: f64,
        level: u32,
        cells: f64,
        window: f64,
        max: usize,
        out: &mut Vec<u64>,
    ) -> bool {
        self.desc_keys_marked(
            features,
            err,
            cond,
            scale,
            level,
            cells,
            window,
            max,
            false,
            Spread::Own,
            &mut |k, _| out.push(k),
        )
    }

    /// The exact reading's words: its base step and, per feature, the word
    /// [`KeyedBook::exact_desc_key`] hashes (None where it has no key).
    fn exact_words(
        &self,
        features: &[f64],
        cond: &[f64],
        scale: f64,
        level: u32,
        cells: f64,
        best: f64,
    ) -> Option<(u32, [i64; FEATURES])> {
        let base = half_octaves(best * scale / SCALE_BASE, SCALE_STEPS);
        let mut words = [0i64; FEATURES];
        for j in 0..features.len() {
            let sub = half_octaves(cond[j] / best, SUB_STEPS);
            let step = cells * cell_size(level + base + sub);
            let limit = FEATURE_LIMIT[j];
            let f = features[j];
            words[j] = if sub >= SUB_STEPS || step > MAX_FEATURE_STEP || f < -limit || f > limit {
                i64::MIN
            } else if f.is_nan() {
                return None;
            } else {
                floor_i64(f / step + self.offsets[j])
                    .wrapping_mul(64)
                    .wrapping_add(sub as i64)
            };
        }
        Some((base, words))
    }

    /// [`KeyedBook::desc_keys`], each key handed to `out` in the same order
    /// with whether it is the exact reading's
    /// ([`KeyedBook::exact_desc_key`]; only when `mark`):
    /// the exact features lie in their boxes, so that reading is one of the
    /// enumerated ones, found by its words instead of hashed again.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn desc_keys_marked(
        &self,
        features: &[f64],
        err: &[f64],
        cond: &[f64],
        scale: f64,
        level: u32,
        cells: f64,
        window: f64,
        max: usize,
        mark: bool,
        spread: Spread,
        out: &mut impl FnMut(u64, bool),
    ) -> bool {
        let n = features.len();
        let Some(best) = Self::best_conditioning(cond) else {
            return false;
        };
        let exact = if mark {
            self.exact_words(features, cond, scale, level, cells, best)
        } else {
            None
        };
        let error = DECIDE_SHARE * cell_size(level) / SCALE_BASE * scale;
        let mut total = 0usize;
        // Feature j's words at a base step, for its error bound and sub-steps.
        let words_of =
            |j: usize, e: f64, subs: (u32, u32), base, push: &mut dyn FnMut(Words) -> bool| {
                self.feature_words(j, features[j], e, subs, base, level, cells, push)
            };
        // Every copy's reading within the bound first (the seal's check);
        // the keys handed out are this mesh's own.
        if let Spread::Copies(widen) = spread {
            let err: [f64; FEATURES] =
                std::array::from_fn(|j| if j < n { err[j] * (1.0 + widen) } else { 0.0 });
            let mut total = 0usize;
            let (bases, subs) =
                self.reading_steps(cond, &err[..n], best, scale, error, window, spread);
            for base in bases {
                let mut combos = 1usize;
                for j in 0..n {
                    let mut count = 0usize;
                    let ok = words_of(j, err[j], subs[j], base, &mut |run| {
                        count = count.saturating_add(run.len());
                        count <= 8
                    });
                    combos = combos.saturating_mul(count);
                    if !ok || total.saturating_add(combos) > max {
                        return false;
                    }
                }
                total += combos;
            }
        }
        let (bases, subs) = self.reading_steps(cond, err, best, scale, error, window, Spread::Own);
        for base in bases {
            // Per feature, the (step, grid index) words it may read.
            let mut words = [[0i64; 8]; 8];
            let mut count = [0usize; 8];
            let mut combos = 1usize;
            for j in 0..n {
                let (w, c) = (&mut words[j], &mut count[j]);
                let ok = words_of(j, err[j], subs[j], base, &mut |run| {
                    run.each(|word| {
                        if *c == 8 {
                            return false;
                        }
                        w[*c] = word;
                        *c += 1;
                        true
                    })
                });
                if !ok {
                    return false;
                }
                combos = combos.saturating_mul(count[j]);
                if total.saturating_add(combos) > max {
                    return false;
                }
            }
            total += combos;
            let mut cur = [0usize; 8];
            // The exact words, where this is the exact base step.
            let exact_here = exact.filter(|e| e.0 == base).map(|e| e.1);
            // Tag the feature count (boundary and inner edges never share
            // keys) and the base step.
            loop {
                let mut w = [0i64; 9];
                w[0] = n as i64 | (base as i64) << 8;
                for j in 0..n {
                    w[1 + j] = words[j][cur[j]];
                }
                let is_exact = exact_here.is_some_and(|e| e[..n] == w[1..=n]);
                out(self.desc_key(&w[..=n]), is_exact);
                let mut j = 0;
                loop {
                    if j == n {
                        break;
                    }
                    if cur[j] + 1 < count[j] {
                        cur[j] += 1;
                        break;
                    }
                    cur[j] = 0;
                    j += 1;
                }
                if j == n {
                    break;
                }
            }
        }
        true
    }

    /// The base steps, and each feature's sub-steps (they do not depend on
    /// the base step), that a reading within `window` covers; the exact
    /// reading (window 0, the seal's) reads one of each.
    #[allow(clippy::too_many_arguments)]
    fn reading_steps(
        &self,
        cond: &[f64],
        err: &[f64],
        best: f64,
        scale: f64,
        error: f64,
        window: f64,
        spread: Spread,
    ) -> (std::ops::RangeInclusive<u32>, [(u32, u32); FEATURES]) {
        let sub_window = |c: f64| {
            if window > 0.0 {
                sub_window(error, c)
            } else {
                0.0
            }
        };
        let mut subs = [(0u32, 0u32); FEATURES];
        for j in 0..cond.len() {
            let w = sub_window(cond[j]);
            let (lo, hi) = spread.bounds(cond[j] / best, w, err[j].min(w));
            subs[j] = sub_steps(lo, hi);
        }
        // The base step follows the best feature's conditioning times the
        // edge's scale (a feature's error bound is its conditioning times the
        // relative vertex error, which the component's scale scales), read
        // within the scale's window and a rounding window.
        let base_window = if window > 0.0 {
            window.max(sub_window(best))
        } else {
            0.0
        };
        let (lo, hi) = spread.bounds(best * scale, base_window, sub_window(best));
        (scale_steps_in(lo, hi), subs)
    }

    /// The words feature `j` (value `f`, error bound `e`) may read at base
    /// step `base` over its sub-steps `subs`, handed to `push` a run at a
    /// time (which says whether there is room for them); false where `push`
    /// has none or the bound is not finite.
    #[allow(clippy::too_many_arguments)]
    fn feature_words(
        &self,
        j: usize,
        f: f64,
        e: f64,
        subs: (u32, u32),
        base: u32,
        level: u32,
        cells: f64,
        push: &mut dyn FnMut(Words) -> bool,
    ) -> bool {
        let off = self.offsets[j];
        for sub in subs.0..=subs.1 {
            let step = cells * cell_size(level + base + sub);
            if sub >= SUB_STEPS || step > MAX_FEATURE_STEP {
                if !push(Words::LeftOut) {
                    return false;
                }
                continue;
            }
            if !e.is_finite() {
                return false;
            }
            // Beyond its limit a feature is left out (a box reaching past it
            // reads both); the grid covers only what is inside.
            let limit = FEATURE_LIMIT[j];
            let (lo, hi) = (f - e, f + e);
            if (lo < -limit || hi > limit) && !push(Words::LeftOut) {
                return false;
            }
            let (lo, hi) = (lo.max(-limit), hi.min(limit));
            if lo > hi {
                continue;
            }
            let q = |x: f64| floor_i64(x / step + off);
            if !push(Words::Grid(q(lo), q(hi), sub)) {
                return false;
            }
        }
        true
    }
}

/// A run of a feature's words ([`KeyedBook::desc_keys_marked`]).
#[derive(Clone, Copy)]
enum Words {
    /// The feature is left out (one word).
    LeftOut,
    /// Grid indices `lo..=hi` at sub-step `sub`.
    Grid(i64, i64, u32),
}

impl Words {
    fn len(self) -> usize {
        match self {
            Words::LeftOut => 1,
            Words::Grid(lo, hi, _) => (hi.saturating_sub(lo).saturating_add(1)).max(0) as usize,
        }
    }

    /// Each word (the step is part of it: two readings never share keys),
    /// while `f` says there is room.
    fn each(self, mut f: impl FnMut(i64) -> bool) -> bool {
        match self {
            Words::LeftOut => f(i64::MIN),
            Words::Grid(lo, hi, sub) => {
                (lo..=hi).all(|i| f(i.wrapping_mul(64).wrapping_add(sub as i64)))
            }
        }
    }
}

/// A feature this many half octaves (or more) worse conditioned than its
/// edge's best is left out of the descriptor (a needle's normal).
pub const SUB_STEPS: u32 = 16;
/// A feature whose grid step would exceed this (radians) is left out too: it
/// tells little about the shape, and its error bound at the budget may be
/// unbounded (a triangle that degenerates within the storage error).
pub const MAX_FEATURE_STEP: f64 = 0.5;

/// Half octaves of a feature's grid above its edge's best feature's, from
/// their conditioning ratio (>= 1), for every ratio read from `lo` to `hi`.
/// The ratio is a function of the four even vertices alone (no component
/// statistic), so only rounding moves it ([`sub_window`]).
#[inline]
pub fn sub_steps(lo: f64, hi: f64) -> (u32, u32) {
    (half_octaves(lo, SUB_STEPS), half_octaves(hi, SUB_STEPS))
}

/// The relative window within which the verifier reads an edge's cell step
/// ([`scale_steps`] of [`edge_scale`]): its component scale's `window`, or,
/// where larger, how far rounding may move q. Rounding moves the conditioning
/// `kappa` and its `growth` with |u| by about their own relative error
/// ([`sub_window`]), and q follows both through [`edge_scale`]: by no more
/// than kappa's change, but by up to 1/room times growth's where little room
/// is left, so q is evaluated at the corners of that range. An edge whose q
/// sits that close to a step boundary reads both steps. (The median scale's
/// window, a few percent, hid this; the interquartile mean's, down to 0.3%,
/// does not: a similarity stored at f32 flagged one edge of bunny_remesh_70k
/// in about one seal of eight, and, with kappa's change alone read, an edge
/// whose room was 0.07 in about one seal of twelve, its q moved 0.9% by a
/// 0.05% change of its growth.) The exact reading (window 0) reads one step.
pub fn step_window(window: f64, kappa: f64, growth: f64, scale: f64, level: u32) -> f64 {
    if window <= 0.0 {
        return 0.0;
    }
    let error = DECIDE_SHARE * cell_size(level) / SCALE_BASE * scale;
    let rel = sub_window(error, kappa);
    let q = edge_scale(kappa, growth, scale, level);
    let mut moved: f64 = 0.0;
    for a in [1.0 - rel, 1.0 + rel] {
        for b in [1.0 - rel, 1.0 + rel] {
            let corner = edge_scale(kappa * a, growth * b, scale, level);
            moved = moved.max((corner / q - 1.0).abs());
        }
    }
    // NaN (a degenerate edge) reads as wide as allowed.
    window.max(if moved.is_nan() { 0.5 } else { moved.min(0.5) })
}

/// Whose readings [`KeyedBook::desc_keys_marked`] enumerates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Spread {
    /// This mesh's own (the verifier's reading of what it was given).
    Own,
    /// Every copy's whose stored positions round within the error bounds
    /// (the seal's bound on what a copy within the budget reads; the keys
    /// handed out are still this mesh's own). A copy's boxes are centred on
    /// its own rounded features and conditionings: its feature boxes reach
    /// the given share of their half-widths further (its rounding, over the
    /// tolerance), and its step and sub-step windows reach as far again as
    /// rounding may move what they are centred on (a feature's conditioning
    /// by at most its own error). Two copies of fandisk_remesh_51k moved
    /// 1.99 diagonals read too much where the seal's reading did not: an
    /// ill-conditioned angle's sub-steps from 180.9 / 2 instead of 181.3 /
    /// 2, across a half octave, on a grid twice as fine; and an angle's box
    /// (half-width 0.047) 0.002 off the seal's, across a grid line. Both
    /// left nine words for one feature: undecidable.
    Copies(f64),
}

impl Spread {
    /// The ends of a relative `window` read about `x`, where rounding may
    /// move `x` by up to a relative `moved`.
    #[inline]
    pub fn bounds(self, x: f64, window: f64, moved: f64) -> (f64, f64) {
        let (lo, hi) = (x * (1.0 - window), x * (1.0 + window));
        match self {
            Spread::Own => (lo, hi),
            Spread::Copies(_) if window > 0.0 => (lo * (1.0 - moved), hi * (1.0 + moved)),
            Spread::Copies(_) => (lo, hi),
        }
    }
}

/// The relative window of a conditioning reading: rounding moves a
/// feature's conditioning `cond` (its error bound over the relative vertex
/// error) by about its own relative error, `cond * error`, where `error` is the
/// relative vertex error a level stands for (see [`edge_scale`]); four times
/// that, for the ratio of two of them and a margin.
pub fn sub_window(error: f64, cond: f64) -> f64 {
    (4.0 * cond * error).clamp(1e-4, 0.5)
}

/// A 64-bit hash as a fraction in [0, 1).
#[inline]
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * f64::powi(2.0, -53)
}

/// Bits of a cell value for M symbols: the valid density is 1/M^2 = 2^-bits.
pub fn value_bits(symbols: u32) -> u32 {
    (2 * (32 - (symbols.max(2) - 1).leading_zeros())).min(24)
}

/// Lattices of the three paper primitives for one edge's bin.
pub struct EdgeLattices {
    pub theta: Lattice,
    pub r: Lattice,
    pub phi: Lattice,
}

/// The scalar Costa scheme lattices of a gr bin (paper scheme).
pub fn lattices(bin: usize, keys: &DerivedKeys, params: &Params) -> EdgeLattices {
    let m = params.symbols;
    EdgeLattices {
        theta: Lattice::new(
            params.step_theta(),
            m,
            keys.theta.dither_of_bin(bin),
            0.0,
            FRAC_PI_2,
        ),
        r: Lattice::new(
            params.step_r,
            m,
            keys.r.dither_of_bin(bin),
            0.0,
            f64::INFINITY,
        ),
        phi: Lattice::new(params.step_phi(), m, keys.phi.dither_of_bin(bin), 0.0, PI),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Inputs for the quantisation helpers: every half-octave boundary and
    /// its neighbours a few ulps away, specials, and a fixed pseudo-random spread.
    fn probe_values() -> Vec<f64> {
        let mut v = vec![
            0.0,
            -0.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -9.2e18,
            -9.3e18,
            9.3e18,
        ];
        for j in 0..120 {
            let b = f64::powf(2.0, j as f64 * 0.5);
            for k in -4i64..=4 {
                let x = f64::from_bits((b.to_bits() as i64 + k) as u64);
                v.extend([x, -x, x * 0.25, x - 0.5]);
            }
        }
        let mut h = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            let m = (h >> 11) as f64 / (1u64 << 53) as f64;
            let e = (h & 127) as i32 - 64;
            v.push((m - 0.25) * f64::powi(2.0, e));
        }
        v
    }

    #[test]
    fn the_step_window_covers_q_moved_by_rounding_of_kappa_and_growth() {
        // kappa and growth each moved by the relative error sub_window
        // allows for (a quarter of it: its margin), over conditionings and
        // levels where the room is ample, small and clamped.
        for level in [4u32, 12, 20, 28] {
            let scale = 1.7;
            let error = DECIDE_SHARE * cell_size(level) / SCALE_BASE * scale;
            let full = DECIDE_SHARE / (error * SEAL_REACH * 3f64.sqrt());
            for kappa in [2.0, 2.5, 7.4, 40.0] {
                for g in [0.0, 0.3, 0.9, 0.93, 0.99, 1.5] {
                    let growth = g * full;
                    let w = step_window(1e-9, kappa, growth, scale, level);
                    let rel = sub_window(error, kappa) / 4.0;
                    let q = edge_scale(kappa, growth, scale, level);
                    // Where growth has no room to take, the window is no
                    // wider than kappa's own rounding window.
                    if g == 0.0 {
                        assert!(w <= sub_window(error, kappa).max(1e-9) * (1.0 + 1e-9));
                    }
                    for (a, b) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                        let moved = edge_scale(
                            kappa * (1.0 + a * rel),
                            growth * (1.0 + b * rel),
                            scale,
                            level,
                        );
                        let need = (moved / q - 1.0).abs();
                        assert!(
                            need <= w || w >= 0.5,
                            "level {level}, kappa {kappa}, growth {g} of full: q moved {need:.3e}, window {w:.3e}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_copy_reads_the_frame_the_seal_took_and_one_only_away_from_the_thresholds() {
        use crate::frame::{FLAT_BAND, FLAT_CONDITION};
        let (mut both, mut total) = (0, 0);
        for level in 0..LEVELS {
            for scale in [0.4, 1.0, 1.9, 6.0] {
                let error = DECIDE_SHARE * cell_size(level) / SCALE_BASE * scale;
                for window in [3e-3, 0.05] {
                    for i in 0..400 {
                        let n_cond = 1.5 * 1.02f64.powi(i);
                        let seal = flat_readings(n_cond, scale, 0.0, level);
                        // Never flat below the band, always flat above the threshold.
                        assert!(n_cond > FLAT_BAND || !seal.seal_flat);
                        assert!(n_cond <= FLAT_CONDITION || seal.seal_flat);
                        // The exact reading is the seal's alone.
                        assert!(seal.reads(seal.seal_flat) && seal.full != seal.flat);
                        // A copy: the conditioning moved by a quarter of its
                        // rounding window (the margin sub_window keeps), the
                        // scale within its window.
                        let rel = sub_window(error, n_cond) / 4.0;
                        for (a, b) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                            let copy = flat_readings(
                                n_cond * (1.0 + a * rel),
                                scale * (1.0 + b * 0.99 * window),
                                window,
                                level,
                            );
                            assert!(
                                copy.reads(seal.seal_flat),
                                "level {level} scale {scale} n_cond {n_cond}: {seal:?} vs {copy:?}"
                            );
                            total += 1;
                            both += (copy.full && copy.flat) as usize;
                        }
                    }
                }
            }
        }
        // Both readings only near a threshold.
        assert!(both * 10 < total, "{both} of {total} read both");
    }

    #[test]
    fn fast_quantisation_equals_libm() {
        for x in probe_values() {
            for max in [SUB_STEPS, SCALE_STEPS, 7] {
                assert_eq!(half_octaves(x, max), half_octaves_libm(x, max), "{x:e}");
            }
            assert_eq!(floor_i64(x), x.floor() as i64, "{x:e}");
            assert_eq!(floor_i64(x * 1e6 + 0.5), (x * 1e6 + 0.5).floor() as i64);
        }
        for level in 0..200 {
            assert_eq!(cell_size(level).to_bits(), cell_size_libm(level).to_bits());
        }
    }

    #[test]
    fn exact_desc_key_equals_the_general_enumeration() {
        let book = KeyedBook::new(&KeySet::from_secret([3; 32]), &Params::default());
        let v = probe_values();
        let mut h = 0x2545_f491_4f6c_dd1du64;
        let mut pick = |k: u64| {
            h = h
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (h >> 33) % k
        };
        let (mut some, mut none) = (0, 0);
        for _ in 0..100_000 {
            let n = [2, 5][pick(2) as usize];
            let mut f = [0.0; FEATURES];
            let mut c = [0.0; FEATURES];
            for j in 0..n {
                // Mostly plausible angles and conditionings, sometimes anything.
                f[j] = match pick(16) {
                    0 => v[pick(v.len() as u64) as usize],
                    1 => FEATURE_LIMIT[j] * [1.0, -1.0][pick(2) as usize],
                    2 => f64::NAN,
                    _ => (pick(1 << 20) as f64 / (1 << 20) as f64 - 0.3) * 4.0,
                };
                c[j] = match pick(8) {
                    0 => v[pick(v.len() as u64) as usize],
                    1 => f64::INFINITY,
                    _ => 0.5 + pick(1 << 20) as f64 / 1e3,
                };
            }
            let scale = [1.0, 0.01, 37.5, f64::NAN][pick(4) as usize];
            let level = pick(LEVELS as u64) as u32;
            let cells = [0.5, 2.0, 8.0][pick(3) as usize];
            let fast = book.exact_desc_key(&f[..n], &c[..n], scale, level, cells);
            set_reference_path(true);
            let slow = book.exact_desc_key(&f[..n], &c[..n], scale, level, cells);
            set_reference_path(false);
            assert_eq!(
                fast,
                slow,
                "{:?} {:?} {scale} {level} {cells}",
                &f[..n],
                &c[..n]
            );
            some += fast.is_some() as u32;
            none += fast.is_none() as u32;
        }
        eprintln!("exact_desc_key: {some} keys and {none} none, equal to the enumeration's");
        assert!(some > 30_000 && none > 1000, "{some} keys, {none} none");
    }

    #[test]
    fn value_bits_give_density_one_over_m_squared() {
        assert_eq!(value_bits(32), 10);
        assert_eq!(value_bits(2), 2);
        assert_eq!(value_bits(16), 8);
        assert_eq!(value_bits(256), 16);
    }

    #[test]
    fn cell_values_are_uniform_and_key_dependent() {
        let p = Params::default();
        let a = KeyedBook::new(&KeySet::from_secret([1; 32]), &p).edge_book(7, 3, false);
        let b = KeyedBook::new(&KeySet::from_secret([2; 32]), &p).edge_book(7, 3, false);
        let mut zero = 0;
        let mut same = 0;
        let n = 200_000;
        for i in 0..n as i64 {
            let cell = [i % 97, i / 97 % 89, i / 8633];
            let va = a.value(cell);
            zero += (va == 0) as u32;
            same += (va == b.value(cell)) as u32;
        }
        // Density 1/1024: about 195 of 200000; far from any structure.
        assert!((120..280).contains(&zero), "{zero}");
        assert!((120..280).contains(&same), "{same}");
    }

    /// Half of the cells are strong, whatever their value, under a keyed
    /// bit: about half of one value's valid cells, different cells under
    /// another key or another edge; and a judge that asks for strong cells
    /// takes a valid cell only when it is strong.
    #[test]
    fn strong_cells_are_a_keyed_half_of_the_valid_ones() {
        let p = Params::default();
        let a = KeyedBook::new(&KeySet::from_secret([1; 32]), &p).edge_book(7, 3, false);
        let b = KeyedBook::new(&KeySet::from_secret([2; 32]), &p).edge_book(7, 3, false);
        let c = KeyedBook::new(&KeySet::from_secret([1; 32]), &p).edge_book(8, 3, false);
        let n = 200_000i64;
        let (mut strong, mut same_key, mut same_edge) = (0, 0, 0);
        let (mut valid, mut valid_strong) = (0, 0);
        for i in 0..n {
            let cell = [i % 97, i / 97 % 89, i / 8633];
            let s = a.strong(cell);
            strong += s as i64;
            same_key += (s == b.strong(cell)) as i64;
            same_edge += (s == c.strong(cell)) as i64;
            if a.value(cell) == 5 {
                valid += 1;
                valid_strong += s as i64;
                // The judge at the cell's centre, with and without the rule.
                let u = [0, 1, 2].map(|k| {
                    let (lo, hi) = a.bounds(cell[k], k);
                    (lo + hi) / 2.0
                });
                let tiny = [a.cell * 1e-3; 3];
                assert_eq!(a.judge(u, tiny, Some(5), false), Judgement::Valid);
                let want = if s {
                    Judgement::Valid
                } else {
                    Judgement::Invalid
                };
                assert_eq!(a.judge(u, tiny, Some(5), true), want);
            }
        }
        // Binomial(200000, 1/2): sd 224.
        for x in [strong, same_key, same_edge] {
            assert!((x - n / 2).abs() < 1500, "{x} of {n}");
        }
        // About 195 valid cells, half of them strong.
        assert!(valid > 120, "{valid}");
        assert!(
            (valid_strong * 4 > valid) && (valid_strong * 4 < 3 * valid),
            "{valid_strong} of {valid}"
        );
    }

    /// Each block (16 x 8 x 8 cells, or 32 x 32 x 1 flat) holds every value once.
    #[test]
    fn every_block_holds_each_value_once() {
        let p = Params::default();
        let book = KeyedBook::new(&KeySet::from_secret([3; 32]), &p);
        for (flat, side) in [(false, [16i64, 8, 8]), (true, [32, 32, 1])] {
            let eb = book.edge_book(11, 5, flat);
            for origin in [[0i64, 0, 0], [-16, -8, 8], [32, -64, -8]] {
                let origin = if flat {
                    [origin[0] * 2, origin[1] * 4, origin[2]]
                } else {
                    origin
                };
                let mut seen = vec![0u32; 1024];
                for x in 0..side[0] {
                    for y in 0..side[1] {
                        for z in 0..side[2] {
                            let c = [origin[0] + x, origin[1] + y, origin[2] + z];
                            seen[eb.value(c) as usize] += 1;
                        }
                    }
                }
                assert!(seen.iter().all(|&n| n == 1), "flat {flat} at {origin:?}");
            }
        }
    }

    /// The block search finds the nearest point that a scan of every cell
    /// within the search radius finds.
    #[test]
    fn nearest_valid_is_the_nearest_of_a_full_scan() {
        let p = Params::default();
        let book = KeyedBook::new(&KeySet::from_secret([4; 32]), &p);
        let mut h = 0x1234_5678_9abc_def0u64;
        let mut next = || {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            (h >> 11) as f64 / (1u64 << 53) as f64
        };
        for trial in 0..60 {
            let flat = trial % 3 == 0;
            let eb = book.edge_book(trial, 9, flat);
            let u = [next() - 0.5, next() * 0.4, next() - 0.5].map(|x| x * 40.0 * eb.cell);
            let expected = (next() * 1024.0) as u32;
            let fits = |q: [f64; 3], _: [i64; 3]| q[0] < 6.0 * eb.cell;
            let got = eb.nearest_valid(u, expected, 0.4, &[], flat, &fits);
            // The scan.
            let r = if flat {
                MAX_FLAT_RADIUS
            } else {
                MAX_SEARCH_RADIUS
            };
            let home = eb.cell(u);
            let mut best: Option<(f64, [i64; 3])> = None;
            for dx in -r..=r {
                for dy in -r..=r {
                    for dz in if flat { 0..=0 } else { -r..=r } {
                        let c = [home[0] + dx, home[1] + dy, home[2] + dz];
                        if (flat && c[1] < 0) || !EdgeBook::usable(c) || eb.value(c) != expected {
                            continue;
                        }
                        let mut q = [0.0; 3];
                        for k in 0..3 {
                            let (a, b) = eb.bounds(c[k], k);
                            q[k] = u[k].clamp(a + 0.4 * eb.cell, b - 0.4 * eb.cell);
                        }
                        let d2: f64 = (0..3).map(|k| (q[k] - u[k]).powi(2)).sum();
                        if fits(q, c) && best.is_none_or(|b| d2 < b.0) {
                            best = Some((d2, c));
                        }
                    }
                }
            }
            assert_eq!(got.map(|g| g.1), best.map(|b| b.1), "trial {trial}");
        }
    }
}
