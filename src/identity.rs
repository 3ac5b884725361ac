//! One identity per seal: the seal header (a fresh random 64-bit identity, the
//! mode the mesh was sealed with, its structure) and an optional payload,
//! spread over the coarse edges as `bits`-bit chunks, and recovered blindly.
//!
//! Every edge carries one chunk: the keyed value of the cell that holds its
//! coefficient ([`crate::codebook`]) equals the chunk of its slot. The slot is
//! a keyed hash of the edge's descriptor, so chunks are repeated all over the
//! surface. The verifier reads each edge's cell value, takes the plurality per
//! slot, and checks the keyed MAC of the header (and of the payload). So:
//! * an edge sealed under another identity (another seal with the same key)
//!   carries other chunks and is invalid, like an edge with random content,
//!   unless its chunk happens to agree (2^-bits);
//! * a minority of damaged edges cannot change the recovered identity, and a
//!   damaged payload is reported as not recovered, never wrong (MAC).
//!
//! Layout: without a payload every edge carries a header chunk; with one, the
//! edges whose slot hash is 0 mod 4 carry the header and the others the payload.

use crate::codebook::KeyedBook;
use crate::params::Precision;

/// Largest payload in bytes.
pub const MAX_PAYLOAD: usize = 256;
/// Version of the header format.
pub const HEADER_VERSION: u64 = 1;
const HEADER_FIELD_BITS: u32 = 4 + 6 + 6 + 6 + 16 + 32 + 16 + 64;
const MAC_BITS: u32 = 32;
const DOMAIN_HEADER: u64 = 0x6d73_6864; // "mshd"
const DOMAIN_PAYLOAD: u64 = 0x6d73_7064; // "mspd"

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
    /// Payload length in bytes.
    pub payload_len: u32,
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
        b.push(HEADER_VERSION, 4);
        b.push(precision_code(self.precision), 6);
        b.push(self.budget_diagonals.min(63) as u64, 6);
        b.push(self.level.min(63) as u64, 6);
        b.push(self.components.min(0xffff) as u64, 16);
        b.push(self.coarse_edges as u64, 32);
        b.push(self.payload_len as u64, 16);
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
        if take(4) != HEADER_VERSION {
            return None;
        }
        let precision = precision_of_code(take(6))?;
        let budget_diagonals = take(6) as u32;
        let level = take(6) as u32;
        let components = take(16) as u32;
        let coarse_edges = take(32) as u32;
        let payload_len = take(16) as u32;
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
            payload_len,
        })
    }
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
    let mut out = Bits::default();
    for i in 0..nbits {
        out.push(Bits::get(&all.words, i, 1), 1);
    }
    (out.words, Bits::get(&all.words, nbits, MAC_BITS) as u32)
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

    /// The chunk index carried by an edge with this slot hash.
    #[inline]
    pub fn chunk_of(&self, slot_hash: u64) -> usize {
        let h = slot_hash >> 2;
        if self.payload == 0 || slot_hash & 3 == 0 {
            (h % self.header as u64) as usize
        } else {
            (self.header as u64 + h % self.payload as u64) as usize
        }
    }

    /// Whether an edge carries the header.
    pub fn is_header(&self, slot_hash: u64) -> bool {
        self.payload == 0 || slot_hash & 3 == 0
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
    if !payload.is_empty() {
        out.extend(chunks_of(
            payload,
            8 * payload.len() as u32,
            book.mac(DOMAIN_PAYLOAD, payload),
            book.bits,
        ));
    }
    out
}

/// Per chunk, the values seen and how often, most frequent first.
pub struct Tally {
    per_chunk: Vec<Vec<(u32, u32)>>,
}

impl Tally {
    /// Count `(slot_hash, value)` votes under a layout.
    pub fn new(votes: &[(u64, u32)], layout: &Layout) -> Tally {
        let mut pairs: Vec<(usize, u32)> = votes
            .iter()
            .map(|&(s, v)| (layout.chunk_of(s), v))
            .collect();
        pairs.sort_unstable();
        let mut per_chunk: Vec<Vec<(u32, u32)>> = vec![Vec::new(); layout.chunks()];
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
    fn decide<T>(
        &self,
        range: std::ops::Range<usize>,
        mut accept: impl FnMut(&[u32]) -> Option<T>,
    ) -> Option<(Vec<u32>, T)> {
        const MAX_REPAIR: usize = 8;
        let mut best: Vec<u32> = Vec::with_capacity(range.len());
        let mut weak: Vec<(usize, u32)> = Vec::new();
        for (i, c) in self.per_chunk[range.clone()].iter().enumerate() {
            match c.as_slice() {
                [] => return None,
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

/// Recover the header (and payload) from `(slot_hash, value)` votes.
pub fn decode(votes: &[(u64, u32)], book: &KeyedBook) -> Option<Recovered> {
    let bits = book.bits;
    let h = header_chunk_count(bits) as usize;
    let header_of = |chunks: &[u32]| -> Option<SealHeader> {
        let (fields, mac) = bytes_of(chunks, HEADER_FIELD_BITS, bits);
        if mac != book.mac(DOMAIN_HEADER, &fields) {
            return None;
        }
        SealHeader::from_field_bytes(&fields)
    };
    // Without a payload every edge carries the header; try that first.
    let plain = Layout::new(0, bits);
    let tally = Tally::new(votes, &plain);
    if let Some((chunks, header)) = tally.decide(0..h, header_of) {
        if header.payload_len == 0 {
            return Some(Recovered {
                header,
                layout: plain,
                chunks,
                payload: None,
                weak: vec![false; h],
            });
        }
    }
    // With a payload: the header from a quarter of the edges, then the payload.
    for len in [1u32] {
        let probe = Layout::new(len, bits);
        let t = Tally::new(
            &votes
                .iter()
                .copied()
                .filter(|v| probe.is_header(v.0))
                .collect::<Vec<_>>(),
            &probe,
        );
        let Some((mut chunks, header)) = t.decide(0..h, header_of) else {
            continue;
        };
        if header.payload_len == 0 {
            continue;
        }
        let layout = Layout::new(header.payload_len, bits);
        let tally = Tally::new(votes, &layout);
        let n = header.payload_len;
        let payload_of = |c: &[u32]| -> Option<Vec<u8>> {
            let (bytes, mac) = bytes_of(c, 8 * n, bits);
            (mac == book.mac(DOMAIN_PAYLOAD, &bytes)).then_some(bytes)
        };
        let decided = tally.decide(h..layout.chunks(), payload_of);
        let (payload, weak) = match decided {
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
        return Some(Recovered {
            header,
            layout,
            chunks,
            payload,
            weak,
        });
    }
    None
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
            payload_len: len,
        }
    }

    fn votes(code: &[u32], layout: &Layout, n: u64, damage: u64) -> Vec<(u64, u32)> {
        (0..n)
            .map(|i| {
                let s = i.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (i >> 7);
                let v = code[layout.chunk_of(s)];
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

    #[test]
    fn header_and_payload_round_trip_under_damage() {
        let b = book();
        for (len, damage) in [(0u32, 0u64), (0, 30), (256, 0), (256, 10), (17, 30)] {
            let payload: Vec<u8> = (0..len).map(|i| (i * 7 + 3) as u8).collect();
            let h = header(len);
            let code = encode(&h, &payload, &b);
            let layout = Layout::new(len, b.bits);
            let got = decode(&votes(&code, &layout, 20_000, damage), &b).expect("decodes");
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
        assert!(decode(&votes(&code, &layout, 5000, 0), &other).is_none());
        // Few votes per payload chunk and heavy damage: exact or absent.
        let payload = vec![0xa5u8; 256];
        let code = encode(&header(256), &payload, &b);
        let layout = Layout::new(256, b.bits);
        for damage in [40u64, 60] {
            if let Some(r) = decode(&votes(&code, &layout, 1500, damage), &b) {
                if let Some(p) = r.payload {
                    assert_eq!(p, payload);
                }
            }
        }
    }
}
