//! One identity per seal: the seal header (a fresh random 64-bit identity, the
//! mode the mesh was sealed with, its structure) and an optional payload,
//! spread over the coarse edges as `bits`-bit chunks, and recovered blindly.
//!
//! Every edge carries one value: the keyed value of the cell that holds its
//! coefficient ([`crate::codebook`]) equals the value of its slot. The slot is
//! a keyed hash of the edge's descriptor. A quarter of the edges (slot hash 0
//! mod 4) carry the header's chunks, repeated all over the surface; the others
//! carry the payload's chunks (when there is one), each masked by a keyed hash
//! of the identity and the edge's slot, or (without payload) that hash alone.
//! The verifier reads each edge's cell value, takes the plurality per header
//! chunk, checks the header's keyed MAC, then unmasks and reads the payload.
//! So:
//! * an edge sealed under another identity (another seal with the same key) is
//!   invalid, like an edge with random content: on the three quarters bound to
//!   the identity edge by edge it passes with probability 2^-bits; on the
//!   header quarter it passes when its header chunk happens to agree (each of
//!   the ~20 chunks with probability 2^-bits);
//! * a minority of damaged edges cannot change the recovered identity, and a
//!   damaged payload is reported as not recovered, never wrong (MAC).

use crate::codebook::KeyedBook;
use crate::params::Precision;

/// Largest payload in bytes.
pub const MAX_PAYLOAD: usize = 256;
/// Version of the header format the seal writes: 3 records the parts' area
/// shares in [`SealHeader::parts`] ([`parts_digest`]); 4 also says that an
/// edge whose scale step the verifier reads two ways was sealed in a strong
/// cell ([`STRONG_CELLS_VERSION`]).
pub const HEADER_VERSION: u64 = 4;
/// The first header version whose seals put every edge that the verifier
/// may read at two scale steps in a [`crate::codebook::EdgeBook::strong`]
/// cell: the verifier then asks for one there (an older seal's edges there
/// are valid in any valid cell, as they were sealed).
pub const STRONG_CELLS_VERSION: u32 = 4;
/// The oldest header format read: 2 recorded the parts' coarse-edge counts
/// alone ([`parts_digest_of_counts`]).
pub const OLDEST_HEADER_VERSION: u64 = 2;
const HEADER_FIELD_BITS: u32 = 4 + 6 + 6 + 6 + 16 + 32 + 16 + 16 + 64;
const MAC_BITS: u32 = 32;
const DOMAIN_HEADER: u64 = 0x6d73_6864; // "mshd"
const DOMAIN_PAYLOAD: u64 = 0x6d73_7064; // "mspd"
const DOMAIN_PARTS: u64 = 0x6d73_7074; // "mspt"
const ROUND_EDGE: u64 = 0x6564_6765; // "edge"

/// What the seal records about itself.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SealHeader {
    /// Random identity of this seal.
    pub id: u64,
    /// Precision the seal was made for.
    pub precision: Precision,
    /// Translation budget in bounding-box diagonals.
    pub budget_diagonals: u32,
    /// Cell level of the keyed code book.
    pub level: u32,
    /// Connected components and coarse edges of the sealed mesh (saturated).
    pub components: u32,
    pub coarse_edges: u32,
    /// Keyed 16-bit digest of the parts ([`parts_digest`]; in a version 2
    /// header, [`parts_digest_of_counts`]).
    pub parts: u32,
    /// Payload length in bytes.
    pub payload_len: u32,
    /// Header format ([`HEADER_VERSION`] when sealed by this library).
    pub version: u32,
}

fn precision_code(p: Precision) -> u64 {
    match p {
        Precision::F32 => 0,
        Precision::F64 => 1,
        Precision::Digits(n) => n as u64,
    }
}

fn precision_of_code(c: u64) -> Option<Precision> {
    match c {
        0 => Some(Precision::F32),
        1 => Some(Precision::F64),
        6..=17 => Some(Precision::Digits(c as u8)),
        _ => None,
    }
}

/// Little-endian bit string writer/reader.
#[derive(Default)]
struct Bits {
    words: Vec<u8>,
    len: u32,
}

impl Bits {
    fn push(&mut self, value: u64, n: u32) {
        for i in 0..n {
            if self.len % 8 == 0 {
                self.words.push(0);
            }
            if value >> i & 1 == 1 {
                *self.words.last_mut().unwrap() |= 1 << (self.len % 8);
            }
            self.len += 1;
        }
    }
    fn get(bytes: &[u8], at: u32, n: u32) -> u64 {
        let mut v = 0u64;
        for i in 0..n {
            let b = at + i;
            let byte = bytes.get((b / 8) as usize).copied().unwrap_or(0);
            v |= ((byte >> (b % 8) & 1) as u64) << i;
        }
        v
    }
}

impl SealHeader {
    fn field_bytes(&self) -> Vec<u8> {
        let mut b = Bits::default();
        b.push(self.version as u64, 4);
        b.push(precision_code(self.precision), 6);
        b.push(self.budget_diagonals.min(63) as u64, 6);
        b.push(self.level.min(63) as u64, 6);
        b.push(self.components.min(0xffff) as u64, 16);
        b.push(self.coarse_edges as u64, 32);
        b.push(self.payload_len as u64, 16);
        b.push(self.parts as u64 & 0xffff, 16);
        b.push(self.id, 64);
        b.words
    }

    fn from_field_bytes(bytes: &[u8]) -> Option<SealHeader> {
        let mut at = 0;
        let mut take = |n: u32| {
            let v = Bits::get(bytes, at, n);
            at += n;
            v
        };
        let version = take(4);
        if !(OLDEST_HEADER_VERSION..=HEADER_VERSION).contains(&version) {
            return None;
        }
        let precision = precision_of_code(take(6))?;
        let budget_diagonals = take(6) as u32;
        let level = take(6) as u32;
        let components = take(16) as u32;
        let coarse_edges = take(32) as u32;
        let payload_len = take(16) as u32;
        let parts = take(16) as u32;
        let id = take(64);
        if payload_len as usize > MAX_PAYLOAD {
            return None;
        }
        Some(SealHeader {
            id,
            precision,
            budget_diagonals,
            level,
            components,
            coarse_edges,
            parts,
            payload_len,
            version: version as u32,
        })
    }
}

/// Connected components of a triangle mesh: a label per vertex (0..count, in
/// order of each component's lowest vertex) and the count.
pub fn vertex_components(vertex_count: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, usize) {
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            let q = p[x as usize];
            p[x as usize] = p[q as usize];
            x = q;
        }
        x
    }
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    // Two of a triangle's edges join its three corners (the third adds nothing).
    for t in triangles {
        for k in 0..2 {
            let (a, b) = (find(&mut parent, t[k]), find(&mut parent, t[k + 1]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut label = vec![u32::MAX; vertex_count];
    let mut out = vec![0u32; vertex_count];
    let mut count = 0u32;
    for v in 0..vertex_count as u32 {
        let r = find(&mut parent, v) as usize;
        if label[r] == u32::MAX {
            label[r] = count;
            count += 1;
        }
        out[v as usize] = label[r];
    }
    (out, count as usize)
}

/// Keyed 16-bit digest of the multiset of the parts' (coarse-edge count,
/// area bin) pairs ([`component_parts`]): deleting one part and duplicating
/// another changes it even when the totals agree, whether the two parts
/// differ in size or only in shape.
pub fn parts_digest(parts: &[(u32, u32)], book: &KeyedBook) -> u32 {
    let mut sorted = parts.to_vec();
    sorted.sort_unstable();
    let bytes: Vec<u8> = sorted
        .iter()
        .flat_map(|&(c, a)| c.to_le_bytes().into_iter().chain(a.to_le_bytes()))
        .collect();
    book.mac(DOMAIN_PARTS, &bytes) & 0xffff
}

/// The parts digest of a version 2 header: the multiset of the parts'
/// coarse-edge counts alone (a part deleted and another of the same size
/// duplicated keeps it).
pub fn parts_digest_of_counts(parts: &[Part], book: &KeyedBook) -> u32 {
    let mut sorted: Vec<u32> = parts.iter().map(|p| p.edges).collect();
    sorted.sort_unstable();
    let bytes: Vec<u8> = sorted.iter().flat_map(|c| c.to_le_bytes()).collect();
    book.mac(DOMAIN_PARTS, &bytes) & 0xffff
}

/// Bins per unit of a part's share of the coarse area ([`component_parts`]).
pub const AREA_BINS: f64 = 4096.0;

/// One part (connected component) of a mesh, as the parts digest sees it:
/// its coarse-edge count and the bins its share of the whole coarse (M1)
/// area may fall in, `lo..=hi` (one bin where its error bound allows).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Part {
    pub edges: u32,
    pub lo: u32,
    pub hi: u32,
}

/// The parts of a mesh with components `component_of_vertex`
/// ([`vertex_components`]), odd vertices `odd` and coarse triangles
/// `coarse`, each vertex within `delta(v)` of where the seal put it (the
/// seal's own reading: 0). The coarse area is M1's (even vertices alone), so
/// placing the coefficients does not change it (the seal reads it after any
/// move of twins' coarse vertices), and a part's share of it is a
/// similarity invariant. Parts without coarse edges are left out, as they carry nothing.
pub fn component_parts(
    component_of_vertex: &[u32],
    odd: &[u32],
    coarse: &[[u32; 3]],
    pos: &[[f64; 3]],
    delta: &dyn Fn(u32) -> f64,
) -> Vec<Part> {
    let n = component_of_vertex
        .iter()
        .map(|&c| c + 1)
        .max()
        .unwrap_or(0) as usize;
    let mut edges = vec![0u32; n];
    for &v in odd {
        edges[component_of_vertex[v as usize] as usize] += 1;
    }
    let mut area = vec![(0.0f64, 0.0f64); n];
    for t in coarse {
        let [p, q, r] = t.map(|v| crate::wavelet::v3(pos[v as usize]));
        let a = 0.5 * (q - p).cross(r - p).length();
        let d = t.iter().map(|&v| delta(v)).fold(0.0, f64::max);
        let perimeter = (q - p).length() + (r - q).length() + (p - r).length();
        // Each vertex within d: the area moves by at most d times the
        // perimeter, and d^2 times a constant.
        let da = d * perimeter + 2.0 * d * d;
        let c = &mut area[component_of_vertex[t[0] as usize] as usize];
        c.0 += a;
        c.1 += da;
    }
    let (total, total_err) = area.iter().fold((0.0, 0.0), |s, a| (s.0 + a.0, s.1 + a.1));
    let bin = |x: f64| (x.clamp(0.0, 1.0) * AREA_BINS).floor() as u32;
    (0..n)
        .filter(|&c| edges[c] > 0)
        .map(|c| {
            let (a, da) = area[c];
            let lo = (a - da).max(0.0) / (total + total_err);
            let hi = if total > total_err {
                (a + da) / (total - total_err)
            } else {
                1.0
            };
            let share = if total > 0.0 { a / total } else { 0.0 };
            Part {
                edges: edges[c],
                lo: bin(lo.min(share)),
                hi: bin(hi.max(share)),
            }
        })
        .collect()
}

/// The mask that binds an edge (by its slot hash) to a seal's identity.
#[inline]
pub fn edge_mask(book: &KeyedBook, id: u64, slot_hash: u64) -> u32 {
    book.round_value(ROUND_EDGE, id, &[slot_hash]) & ((1u32 << book.bits) - 1)
}

/// Chunks of a bit string of `nbits` bits plus its 32-bit MAC.
fn chunks_of(bytes: &[u8], nbits: u32, mac: u32, bits: u32) -> Vec<u32> {
    let mut all = Bits::default();
    for i in 0..nbits {
        all.push(Bits::get(bytes, i, 1), 1);
    }
    all.push(mac as u64, MAC_BITS);
    let total = nbits + MAC_BITS;
    (0..total.div_ceil(bits))
        .map(|c| Bits::get(&all.words, c * bits, bits) as u32)
        .collect()
}

/// Inverse of `chunks_of`: the bit string and the MAC it carries.
fn bytes_of(chunks: &[u32], nbits: u32, bits: u32) -> (Vec<u8>, u32) {
    let mut all = Bits::default();
    for &c in chunks {
        all.push(c as u64, bits);
    }
    // The first `nbits` bits, whole bytes copied (this runs once per header
    // candidate the verifier tries: up to a few thousand per call).
    let mut out = all.words.clone();
    out.resize(nbits.div_ceil(8) as usize, 0);
    if nbits % 8 != 0 {
        *out.last_mut().unwrap() &= (1u8 << (nbits % 8)) - 1;
    }
    (out, Bits::get(&all.words, nbits, MAC_BITS) as u32)
}

fn header_chunk_count(bits: u32) -> u32 {
    (HEADER_FIELD_BITS + MAC_BITS).div_ceil(bits)
}

fn payload_chunk_count(len: u32, bits: u32) -> u32 {
    if len == 0 {
        0
    } else {
        (8 * len + MAC_BITS).div_ceil(bits)
    }
}

/// Which chunk each edge carries, for a payload length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    header: u32,
    payload: u32,
}

impl Layout {
    pub fn new(payload_len: u32, bits: u32) -> Layout {
        Layout {
            header: header_chunk_count(bits),
            payload: payload_chunk_count(payload_len, bits),
        }
    }

    /// Total number of chunks.
    pub fn chunks(&self) -> usize {
        (self.header + self.payload) as usize
    }

    /// Number of header chunks (they come first).
    pub fn header_chunks(&self) -> usize {
        self.header as usize
    }

    /// The chunk index carried by an edge with this slot hash: a header chunk,
    /// a payload chunk, or None for an edge bound to the identity alone.
    #[inline]
    pub fn chunk_of(&self, slot_hash: u64) -> Option<usize> {
        let h = slot_hash >> 2;
        if slot_hash & 3 == 0 {
            Some((h % self.header as u64) as usize)
        } else if self.payload > 0 {
            Some((self.header as u64 + h % self.payload as u64) as usize)
        } else {
            None
        }
    }

    /// Whether an edge carries the header.
    pub fn is_header(&self, slot_hash: u64) -> bool {
        slot_hash & 3 == 0
    }

    /// Whether an edge carries the payload.
    pub fn is_payload(&self, slot_hash: u64) -> bool {
        self.payload > 0 && slot_hash & 3 != 0
    }

    /// The value an edge with this slot hash carries under code word `chunks`
    /// of identity `id` (u32::MAX for a chunk whose value is unknown).
    #[inline]
    pub fn value(&self, chunks: &[u32], id: u64, slot_hash: u64, book: &KeyedBook) -> u32 {
        match self.chunk_of(slot_hash) {
            Some(c) if self.is_header(slot_hash) => chunks[c],
            Some(c) if chunks[c] == u32::MAX => u32::MAX,
            Some(c) => chunks[c] ^ edge_mask(book, id, slot_hash),
            None => edge_mask(book, id, slot_hash),
        }
    }
}

/// The code word of a seal: header chunks, then payload chunks.
pub fn encode(header: &SealHeader, payload: &[u8], book: &KeyedBook) -> Vec<u32> {
    debug_assert_eq!(header.payload_len as usize, payload.len());
    let fields = header.field_bytes();
    let mut out = chunks_of(
        &fields,
        HEADER_FIELD_BITS,
        book.mac(DOMAIN_HEADER, &fields),
        book.bits,
    );
    mix(&mut out, book, false);
    if !payload.is_empty() {
        let mut p = chunks_of(
            payload,
            8 * payload.len() as u32,
            book.mac(DOMAIN_PAYLOAD, payload),
            book.bits,
        );
        mask_payload(&mut p, header.id, book);
        out.extend(p);
    }
    out
}

/// Keyed invertible mixing of the header chunks (a four-round Feistel network
/// over the two halves), so that every chunk depends on every header bit: two
/// seals of one mesh share their precision, budget, level and counts, and
/// without mixing the edges carrying those fields would be interchangeable
/// between them. `inverse` undoes it.
fn mix(chunks: &mut [u32], book: &KeyedBook, inverse: bool) {
    let half = chunks.len() / 2;
    let mask = (1u32 << book.bits) - 1;
    let rounds: [u64; 4] = if inverse { [3, 2, 1, 0] } else { [0, 1, 2, 3] };
    for r in rounds {
        let (a, b) = chunks.split_at_mut(half);
        let (dst, src): (&mut [u32], &[u32]) = if r % 2 == 0 { (a, b) } else { (b, a) };
        let words: Vec<u64> = src.iter().map(|&c| c as u64).collect();
        for (i, d) in dst.iter_mut().enumerate() {
            *d ^= book.round_value(r, i as u64, &words) & mask;
        }
    }
}

/// Payload chunks masked by the seal's identity: two seals with the same
/// payload carry different chunks.
fn mask_payload(chunks: &mut [u32], id: u64, book: &KeyedBook) {
    let mask = (1u32 << book.bits) - 1;
    for (i, c) in chunks.iter_mut().enumerate() {
        *c ^= book.round_value(0x7061_796c, id ^ (i as u64).rotate_left(32), &[]) & mask;
    }
}

/// Per chunk, the values seen and how often, most frequent first.
pub struct Tally {
    per_chunk: Vec<Vec<(u32, u32)>>,
}

impl Tally {
    /// Count the `(slot_hash, value)` votes of the edges that carry a chunk
    /// under a layout (payload votes as read, not unmasked).
    pub fn new(votes: &[(u64, u32)], layout: &Layout) -> Tally {
        let pairs: Vec<(usize, u32)> = votes
            .iter()
            .filter_map(|&(s, v)| layout.chunk_of(s).map(|c| (c, v)))
            .collect();
        Tally::of_pairs(pairs, layout.chunks())
    }

    /// Count `(chunk, value)` votes over `chunks` chunks.
    fn of_pairs(mut pairs: Vec<(usize, u32)>, chunks: usize) -> Tally {
        pairs.sort_unstable();
        let mut per_chunk: Vec<Vec<(u32, u32)>> = vec![Vec::new(); chunks];
        let mut i = 0;
        while i < pairs.len() {
            let run = pairs[i..].iter().take_while(|p| **p == pairs[i]).count();
            per_chunk[pairs[i].0].push((pairs[i].1, run as u32));
            i += run;
        }
        for c in &mut per_chunk {
            // Most votes first; ties by value, so the order does not depend on input order.
            c.sort_unstable_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        }
        Tally { per_chunk }
    }

    /// Sum over chunks of the plurality count (how well the votes agree).
    pub fn agreement(&self) -> u32 {
        self.per_chunk
            .iter()
            .map(|c| c.first().map_or(0, |v| v.1))
            .sum()
    }

    /// Plurality values of chunks `range`, then up to 2^MAX_REPAIR alternatives
    /// where the plurality is weak (a tie or one vote), each tried with `accept`.
    /// A chunk without votes takes its value from `known` where given (see
    /// [`decode_beside`]), otherwise nothing decodes.
    fn decide<T>(
        &self,
        range: std::ops::Range<usize>,
        known: Option<&[u32]>,
        mut accept: impl FnMut(&[u32]) -> Option<T>,
    ) -> Option<(Vec<u32>, T)> {
        const MAX_REPAIR: usize = 8;
        let mut best: Vec<u32> = Vec::with_capacity(range.len());
        let mut weak: Vec<(usize, u32)> = Vec::new();
        for (i, c) in self.per_chunk[range.clone()].iter().enumerate() {
            match c.as_slice() {
                [] => best.push(*known?.get(range.start + i)?),
                [(v, n), rest @ ..] => {
                    best.push(*v);
                    if let Some(&(w, m)) = rest.first() {
                        if m + 1 >= *n && weak.len() < MAX_REPAIR {
                            weak.push((i, w));
                        }
                    }
                }
            }
        }
        for mask in 0u32..(1 << weak.len()) {
            let mut cand = best.clone();
            for (k, &(i, w)) in weak.iter().enumerate() {
                if mask >> k & 1 == 1 {
                    cand[i] = w;
                }
            }
            if let Some(t) = accept(&cand) {
                return Some((cand, t));
            }
        }
        None
    }

    /// Chunks whose plurality rests on fewer than two agreeing votes or a tie.
    pub fn weak_chunks(&self) -> Vec<bool> {
        self.per_chunk
            .iter()
            .map(|c| match c.as_slice() {
                [] => true,
                [(_, n)] => *n < 2,
                [(_, n), (_, m), ..] => *n < 2 || m >= n,
            })
            .collect()
    }
}

/// What the verifier recovered from the votes.
#[derive(Clone, Debug)]
pub struct Recovered {
    pub header: SealHeader,
    pub layout: Layout,
    /// The code word every edge is judged against.
    pub chunks: Vec<u32>,
    /// The payload, when its MAC holds.
    pub payload: Option<Vec<u8>>,
    /// Chunks whose value is not established (see [`Tally::weak_chunks`]);
    /// only filled when a MAC failed (otherwise the MAC vouches for them).
    pub weak: Vec<bool>,
}

impl Recovered {
    /// What an edge with this slot hash must carry: `None` when its chunk is
    /// not established (the edge is undecidable), `Some(None)` when no value
    /// is known (every cell invalid).
    pub fn expected(&self, slot_hash: u64, book: &KeyedBook) -> Option<Option<u32>> {
        if let Some(c) = self.layout.chunk_of(slot_hash) {
            if self.weak.get(c).copied().unwrap_or(false) {
                return None;
            }
        }
        let v = self
            .layout
            .value(&self.chunks, self.header.id, slot_hash, book);
        Some((v != u32::MAX).then_some(v))
    }
}

/// Recover the header (and payload) from `(slot_hash, value)` votes.
///
/// Congruent edges share a descriptor, so a slot and a value: each distinct
/// vote counts once, so that a block of congruent edges from another seal (a
/// flat region of a collage) cannot outvote the distinct carriers of a chunk.
pub fn decode(votes: &[(u64, u32)], book: &KeyedBook) -> Option<Recovered> {
    decode_beside(votes, book, None)
}

/// [`decode`] for the edges left invalid by a seal already recovered, whose
/// header chunks are `known`: a header chunk with no vote among them takes
/// the known seal's value. Two seals of one key share a header chunk's value
/// about one time in fifty (20 chunks of 10 bits); that chunk's carriers are
/// then valid under both, so none is left among the invalid edges, and the
/// other seal's header could not decode without it (the MAC still decides).
pub fn decode_beside(
    votes: &[(u64, u32)],
    book: &KeyedBook,
    known: Option<&[u32]>,
) -> Option<Recovered> {
    let mut distinct = votes.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    let votes = &distinct[..];
    let bits = book.bits;
    let h = header_chunk_count(bits) as usize;
    let header_of = |chunks: &[u32]| -> Option<SealHeader> {
        let mut plain = chunks.to_vec();
        mix(&mut plain, book, true);
        let (fields, mac) = bytes_of(&plain, HEADER_FIELD_BITS, bits);
        if mac != book.mac(DOMAIN_HEADER, &fields) {
            return None;
        }
        SealHeader::from_field_bytes(&fields)
    };
    // The header from the quarter of the edges that carry it.
    let probe = Layout::new(0, bits);
    let (mut chunks, header) = Tally::new(votes, &probe).decide(0..h, known, header_of)?;
    let layout = Layout::new(header.payload_len, bits);
    if header.payload_len == 0 {
        return Some(Recovered {
            header,
            layout,
            chunks,
            payload: None,
            weak: vec![false; h],
        });
    }
    // Then the payload, each vote unmasked by the identity and its slot.
    let (n, id) = (header.payload_len, header.id);
    let pairs: Vec<(usize, u32)> = votes
        .iter()
        .filter(|v| layout.is_payload(v.0))
        .filter_map(|&(s, v)| layout.chunk_of(s).map(|c| (c, v ^ edge_mask(book, id, s))))
        .collect();
    let tally = Tally::of_pairs(pairs, layout.chunks());
    let payload_of = |c: &[u32]| -> Option<Vec<u8>> {
        let mut plain = c.to_vec();
        mask_payload(&mut plain, id, book);
        let (bytes, mac) = bytes_of(&plain, 8 * n, bits);
        (mac == book.mac(DOMAIN_PAYLOAD, &bytes)).then_some(bytes)
    };
    let (payload, weak) = match tally.decide(h..layout.chunks(), None, payload_of) {
        Some((pc, bytes)) => {
            chunks.extend(pc);
            (Some(bytes), vec![false; layout.chunks()])
        }
        None => {
            // Judge against the plurality, but its weak chunks prove nothing.
            let mut weak = tally.weak_chunks();
            weak[..h].iter_mut().for_each(|w| *w = false);
            for c in &tally.per_chunk[h..] {
                chunks.push(c.first().map_or(u32::MAX, |v| v.0));
            }
            (None, weak)
        }
    };
    Some(Recovered {
        header,
        layout,
        chunks,
        payload,
        weak,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{KeySet, Params};

    fn book() -> KeyedBook {
        KeyedBook::new(&KeySet::from_secret([9; 32]), &Params::default())
    }

    fn header(len: u32) -> SealHeader {
        SealHeader {
            id: 0x0123_4567_89ab_cdef,
            precision: Precision::F32,
            budget_diagonals: 2,
            level: 17,
            components: 3,
            coarse_edges: 12345,
            parts: 0xbeef,
            payload_len: len,
            version: HEADER_VERSION as u32,
        }
    }

    fn votes(
        code: &[u32],
        layout: &Layout,
        id: u64,
        b: &KeyedBook,
        n: u64,
        damage: u64,
    ) -> Vec<(u64, u32)> {
        (0..n)
            .map(|i| {
                let s = i.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (i >> 7);
                let v = layout.value(code, id, s, b);
                (
                    s,
                    if i % 100 < damage {
                        (v + 1 + i as u32) % 1024
                    } else {
                        v
                    },
                )
            })
            .collect()
    }

    /// Version 2 headers (the parts' counts alone) and 3 (no strong cells)
    /// are still read, and say so; unknown versions are not.
    #[test]
    fn header_versions_two_to_four_are_read() {
        for v in [2u32, 3, 4] {
            let h = SealHeader {
                version: v,
                ..header(0)
            };
            let back = SealHeader::from_field_bytes(&h.field_bytes()).expect("read");
            assert_eq!(back, h);
        }
        for v in [1u32, 5] {
            let h = SealHeader {
                version: v,
                ..header(0)
            };
            assert!(SealHeader::from_field_bytes(&h.field_bytes()).is_none());
        }
        // The version 2 digest: the sorted counts' MAC, whatever the areas.
        let parts = [
            Part {
                edges: 30,
                lo: 7,
                hi: 8,
            },
            Part {
                edges: 12,
                lo: 1,
                hi: 1,
            },
        ];
        let bytes: Vec<u8> = [12u32, 30].iter().flat_map(|c| c.to_le_bytes()).collect();
        let b = book();
        assert_eq!(
            parts_digest_of_counts(&parts, &b),
            b.mac(DOMAIN_PARTS, &bytes) & 0xffff
        );
    }

    #[test]
    fn header_and_payload_round_trip_under_damage() {
        let b = book();
        for (len, damage) in [(0u32, 0u64), (0, 30), (256, 0), (256, 10), (17, 30)] {
            let payload: Vec<u8> = (0..len).map(|i| (i * 7 + 3) as u8).collect();
            let h = header(len);
            let code = encode(&h, &payload, &b);
            let layout = Layout::new(len, b.bits);
            let got =
                decode(&votes(&code, &layout, h.id, &b, 20_000, damage), &b).expect("decodes");
            assert_eq!(got.header, h);
            assert_eq!(got.chunks, code);
            if len > 0 {
                assert_eq!(got.payload.as_deref(), Some(&payload[..]));
            }
        }
    }

    #[test]
    fn a_wrong_key_decodes_nothing_and_damage_never_gives_a_wrong_payload() {
        let b = book();
        let code = encode(&header(0), &[], &b);
        let layout = Layout::new(0, b.bits);
        let other = KeyedBook::new(&KeySet::from_secret([8; 32]), &Params::default());
        let id = header(0).id;
        assert!(decode(&votes(&code, &layout, id, &b, 5000, 0), &other).is_none());
        // Few votes per payload chunk and heavy damage: exact or absent.
        let payload = vec![0xa5u8; 256];
        let code = encode(&header(256), &payload, &b);
        let layout = Layout::new(256, b.bits);
        for damage in [40u64, 60] {
            if let Some(r) = decode(&votes(&code, &layout, id, &b, 1500, damage), &b) {
                if let Some(p) = r.payload {
                    assert_eq!(p, payload);
                }
            }
        }
    }

    #[test]
    fn a_header_chunk_shared_with_the_known_seal_is_filled_in() {
        // Two seals of one key: b's carriers of a chunk whose value a shares
        // are valid under a, so none is among the edges left invalid.
        let b = book();
        let (ha, hb) = (
            header(0),
            SealHeader {
                id: 0x0bad_cafe,
                ..header(0)
            },
        );
        let (ca, cb) = (encode(&ha, &[], &b), encode(&hb, &[], &b));
        let layout = Layout::new(0, b.bits);
        let shared = 5;
        let mut known = ca.clone();
        known[shared] = cb[shared];
        let left: Vec<(u64, u32)> = votes(&cb, &layout, hb.id, &b, 5000, 0)
            .into_iter()
            .filter(|&(s, _)| layout.chunk_of(s) != Some(shared) || !layout.is_header(s))
            .collect();
        assert!(decode(&left, &b).is_none());
        let got = decode_beside(&left, &b, Some(&known)).expect("decodes");
        assert_eq!(got.header, hb);
        // A chunk the known seal does not share gives a wrong value: no header.
        assert!(decode_beside(&left, &b, Some(&ca)).is_none() || ca[shared] == cb[shared]);
    }
}
