//! SipHash-2-4 (Aumasson & Bernstein, "SipHash: a fast short-input PRF", 2012),
//! the keyed pseudo-random function behind the keyed code book.
//!
//! Inputs here are short sequences of 64-bit words, so the state can absorb a
//! common prefix once ([`Sip::absorb`]) and be cloned for each cell: a cell
//! costs two compressions and the finalisation. Word-oriented use is SipHash of
//! the little-endian bytes of the words, so the test vectors of the paper apply.

/// A SipHash-2-4 state after absorbing whole 64-bit words.
#[derive(Clone, Copy, Debug)]
pub struct Sip {
    v: [u64; 4],
    /// Bytes absorbed so far (the length byte of the final block).
    len: u64,
}

#[inline(always)]
fn round(v: &mut [u64; 4]) {
    v[0] = v[0].wrapping_add(v[1]);
    v[1] = v[1].rotate_left(13);
    v[1] ^= v[0];
    v[0] = v[0].rotate_left(32);
    v[2] = v[2].wrapping_add(v[3]);
    v[3] = v[3].rotate_left(16);
    v[3] ^= v[2];
    v[0] = v[0].wrapping_add(v[3]);
    v[3] = v[3].rotate_left(21);
    v[3] ^= v[0];
    v[2] = v[2].wrapping_add(v[1]);
    v[1] = v[1].rotate_left(17);
    v[1] ^= v[2];
    v[2] = v[2].rotate_left(32);
}

impl Sip {
    /// A fresh state keyed by (k0, k1), the key's two little-endian halves.
    pub fn new(k0: u64, k1: u64) -> Sip {
        Sip {
            v: [
                k0 ^ 0x736f_6d65_7073_6575,
                k1 ^ 0x646f_7261_6e64_6f6d,
                k0 ^ 0x6c79_6765_6e65_7261,
                k1 ^ 0x7465_6462_7974_6573,
            ],
            len: 0,
        }
    }

    /// Absorb one 64-bit word (8 little-endian bytes).
    #[inline(always)]
    pub fn absorb(mut self, m: u64) -> Sip {
        self.v[3] ^= m;
        round(&mut self.v);
        round(&mut self.v);
        self.v[0] ^= m;
        self.len += 8;
        self
    }

    /// Absorb several words.
    #[inline]
    pub fn absorb_all(self, words: &[u64]) -> Sip {
        words.iter().fold(self, |s, &w| s.absorb(w))
    }

    /// Finish with the tail bytes `tail` (fewer than 8) and return the 64-bit tag.
    #[inline(always)]
    pub fn finish_with(mut self, tail: &[u8]) -> u64 {
        debug_assert!(tail.len() < 8);
        let mut b = ((self.len + tail.len() as u64) & 0xff) << 56;
        for (i, &t) in tail.iter().enumerate() {
            b |= (t as u64) << (8 * i);
        }
        self.v[3] ^= b;
        round(&mut self.v);
        round(&mut self.v);
        self.v[0] ^= b;
        self.v[2] ^= 0xff;
        for _ in 0..4 {
            round(&mut self.v);
        }
        self.v[0] ^ self.v[1] ^ self.v[2] ^ self.v[3]
    }

    /// The tag of the words absorbed so far.
    #[inline(always)]
    pub fn finish(self) -> u64 {
        self.finish_with(&[])
    }
}

/// SipHash-2-4 of a byte string (the reference interface, for the test vectors
/// and for hashing the header bits).
pub fn siphash(k0: u64, k1: u64, bytes: &[u8]) -> u64 {
    let mut s = Sip::new(k0, k1);
    let mut chunks = bytes.chunks_exact(8);
    for c in &mut chunks {
        s = s.absorb(u64::from_le_bytes(c.try_into().unwrap()));
    }
    s.finish_with(chunks.remainder())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first vectors of the reference implementation's vectors.h: key
    /// 00 01 .. 0f, message 00 01 .. (n-1).
    #[test]
    fn reference_vectors() {
        let k0 = u64::from_le_bytes([0, 1, 2, 3, 4, 5, 6, 7]);
        let k1 = u64::from_le_bytes([8, 9, 10, 11, 12, 13, 14, 15]);
        let msg: Vec<u8> = (0..64u8).collect();
        let expect: [(usize, u64); 4] = [
            (0, 0x726f_db47_dd0e_0e31),
            (1, 0x74f8_39c5_93dc_67fd),
            (8, 0x93f5_f579_9a93_2462),
            (15, 0xa129_ca61_49be_45e5),
        ];
        for (n, tag) in expect {
            assert_eq!(siphash(k0, k1, &msg[..n]), tag, "length {n}");
        }
    }

    #[test]
    fn word_interface_matches_bytes() {
        let words = [1u64, 0xdead_beef, u64::MAX];
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        assert_eq!(
            Sip::new(3, 4).absorb_all(&words).finish(),
            siphash(3, 4, &bytes)
        );
    }
}
