//! A keyed permutation of the integers below 2^bits (bits <= 24): the map from
//! a cell's place in its block to its value ([`crate::codebook`]).
//!
//! The block key comes from SipHash under the secret key, one per block, so
//! each block's permutation is drawn independently; the permutation itself
//! only has to look random to someone who does not know that 64-bit block key.
//! It is an unbalanced Feistel network on the two halves of the integer (the
//! high `bits - bits/2` bits and the low `bits/2`): each half-round XORs one
//! half with a keyed mix of the other, so it is invertible whatever the sizes
//! of the halves, and its inverse applies the half-rounds backwards. Six
//! half-rounds with the murmur3 finaliser as round function.

/// Half-rounds of the network.
const HALF_ROUNDS: u64 = 6;

/// The murmur3 64-bit finaliser: a bijective mix in which every input bit
/// affects every output bit.
#[inline]
fn mix(mut x: u64) -> u64 {
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
    x ^= x >> 33;
    x = x.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    x ^ (x >> 33)
}

/// The round function: a keyed mix of one half, for half-round `i`.
#[inline]
fn round(key: u64, i: u64, half: u64) -> u64 {
    mix(key ^ i.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (half << 32 | half))
}

/// The value at place `x` (below 2^bits) of the block with key `key`.
#[inline]
pub fn forward(key: u64, bits: u32, x: u32) -> u32 {
    network(key, bits, x, 0..HALF_ROUNDS)
}

/// The place in the block with key `key` whose value is `y`: the inverse of
/// [`forward`] (each half-round is its own inverse, so the same rounds
/// backwards).
#[inline]
pub fn inverse(key: u64, bits: u32, y: u32) -> u32 {
    network(key, bits, y, (0..HALF_ROUNDS).rev())
}

/// The half-rounds `order` of the network applied to `x`: even ones XOR the
/// high half with a keyed mix of the low one, odd ones the reverse.
#[inline]
fn network(key: u64, bits: u32, x: u32, order: impl Iterator<Item = u64>) -> u32 {
    let lo_bits = bits / 2;
    let lo_mask = (1u64 << lo_bits) - 1;
    let hi_mask = (1u64 << (bits - lo_bits)) - 1;
    let (mut hi, mut lo) = ((x as u64) >> lo_bits, x as u64 & lo_mask);
    for i in order {
        if i % 2 == 0 {
            hi ^= round(key, i, lo) & hi_mask;
        } else {
            lo ^= round(key, i, hi) & lo_mask;
        }
    }
    (hi << lo_bits | lo) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_a_permutation_with_its_inverse_for_every_size() {
        for bits in 1..=14u32 {
            for key in [0u64, 1, 0xdead_beef, u64::MAX] {
                let n = 1u32 << bits;
                let mut seen = vec![false; n as usize];
                for x in 0..n {
                    let y = forward(key, bits, x);
                    assert!(y < n, "bits {bits}: {x} -> {y}");
                    assert!(!seen[y as usize], "bits {bits}: {y} twice");
                    seen[y as usize] = true;
                    assert_eq!(inverse(key, bits, y), x);
                }
            }
        }
    }

    /// Over keys, the value at a fixed place is uniform (a chi-square test at
    /// 1024 values), and the values of two places are unrelated (the
    /// difference is uniform too): knowing one cell's value says nothing of
    /// another's.
    #[test]
    fn values_are_uniform_over_keys() {
        let bits = 10;
        let n = 1usize << bits;
        let trials = 200 * n;
        let mut at = vec![0u32; n];
        let mut diff = vec![0u32; n];
        for t in 0..trials as u64 {
            let key = mix(t.wrapping_add(0x1234_5678));
            let a = forward(key, bits, 7);
            let b = forward(key, bits, 8);
            at[a as usize] += 1;
            diff[((a ^ b) as usize) % n] += 1;
        }
        // a ^ b is never 0 (a permutation): the other differences are uniform.
        assert_eq!(diff[0], 0);
        for (counts, first) in [(&at, 0), (&diff, 1)] {
            let e = trials as f64 / (n - first) as f64;
            let chi2: f64 = counts[first..]
                .iter()
                .map(|&c| (c as f64 - e).powi(2) / e)
                .sum();
            // About 1023 degrees of freedom: mean 1023, sd 45; 1250 is 5 sd.
            assert!(chi2 < 1250.0, "chi2 {chi2}");
        }
    }
}
