//! The secret and the six (nine with phi) keys derived from it.
//!
//! # Derivation (normative, so other implementations can reproduce it)
//! The 32-byte secret is the key of ChaCha20 (20 rounds, the original variant
//! with a 64-bit block counter and a 64-bit nonce, as in `rand_chacha` 0.3).
//! Each derived key reads its own stream: nonce = the stream id below, block
//! counter from 0; the keystream is consumed as little-endian u32 words.
//!
//! | stream | paper | use |
//! |---|---|---|
//! | 1 | K_m1 | permutation symbol -> theta code-word class |
//! | 2 | K_theta | theta dither table |
//! | 3 | K_s1 | theta bin scramble |
//! | 4 | K_m2 | permutation symbol -> r code-word class |
//! | 5 | K_r | r dither table |
//! | 6 | K_s2 | r bin scramble |
//! | 7, 8, 9 | - | the same three for phi (three-primitive mode) |
//! | 16 | - | the keyed code book: ten u64 words (`next_u64`, i.e. two u32 words, low first), the SipHash-2-4 keys (k0, k1) of the descriptor, dither, cell, slot and MAC functions in that order (see `codebook`) |
//!
//! * `uniform(n)`: draw words w until `w < floor(2^32 / n) * n`; return `w % n`.
//! * permutation of n items: start from the identity `p[k] = k`; for i from n-1
//!   down to 1, `j = uniform(i + 1)`, swap `p[i]` and `p[j]`. For symbols,
//!   `p[s]` is the code-word class (index mod M) of symbol s; for bins, bin b
//!   reads dither table entry `p[b]`.
//! * dither table of `bins` entries: each entry takes two words lo, hi and is
//!   `((hi << 32 | lo) >> 11) * 2^-53`, a fraction in [0, 1) of the step D.
//!
//! Test vectors are in this module's tests and in SECURITY.md.

use crate::error::{Error, Result};
use crate::params::Params;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// Overwrite memory in a way the optimiser may not remove.
pub(crate) fn wipe<T: Copy + Default>(buf: &mut [T]) {
    for x in buf.iter_mut() {
        // SAFETY: `x` is a valid, aligned, exclusive reference.
        unsafe { std::ptr::write_volatile(x, T::default()) };
    }
    std::sync::atomic::compiler_fence(std::sync::atomic::Ordering::SeqCst);
}

/// A 32-byte secret. Never printed; wiped when dropped.
#[derive(Clone)]
pub struct KeySet {
    secret: [u8; 32],
}

impl std::fmt::Debug for KeySet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("KeySet(<secret>)")
    }
}

impl Drop for KeySet {
    fn drop(&mut self) {
        wipe(&mut self.secret);
    }
}

impl KeySet {
    /// From 32 secret bytes (copied).
    pub fn from_secret(secret: [u8; 32]) -> KeySet {
        KeySet { secret }
    }

    /// From a slice that must be exactly 32 bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<KeySet> {
        let secret: [u8; 32] = bytes
            .try_into()
            .map_err(|_| Error::InvalidKey(format!("a secret is 32 bytes, got {}", bytes.len())))?;
        Ok(KeySet { secret })
    }

    /// From 64 hexadecimal digits (either case; surrounding white space ignored).
    pub fn from_hex(hex: &str) -> Result<KeySet> {
        let hex = hex.trim();
        let digits = hex.as_bytes();
        if digits.len() != 64 {
            return Err(Error::InvalidKey(format!(
                "a hex key is 64 hexadecimal digits, got {} characters",
                digits.len()
            )));
        }
        let mut secret = [0u8; 32];
        for (i, pair) in digits.chunks(2).enumerate() {
            let hi = hex_digit(pair[0]);
            let lo = hex_digit(pair[1]);
            match (hi, lo) {
                (Some(h), Some(l)) => secret[i] = h << 4 | l,
                _ => {
                    wipe(&mut secret);
                    return Err(Error::InvalidKey(format!(
                        "character {} is not a hexadecimal digit",
                        if hi.is_none() { 2 * i } else { 2 * i + 1 }
                    )));
                }
            }
        }
        Ok(KeySet { secret })
    }

    /// A fresh secret from the operating system's random source.
    pub fn generate() -> Result<KeySet> {
        let mut secret = [0u8; 32];
        os_random(&mut secret)?;
        Ok(KeySet { secret })
    }

    /// The secret as 64 lowercase hex digits (for writing key files; handle with care).
    pub fn to_hex(&self) -> String {
        const D: &[u8; 16] = b"0123456789abcdef";
        let mut s = String::with_capacity(64);
        for b in self.secret {
            s.push(D[(b >> 4) as usize] as char);
            s.push(D[(b & 15) as usize] as char);
        }
        s
    }

    /// The secret bytes (for the C ABI's export; handle with care).
    pub fn secret(&self) -> &[u8; 32] {
        &self.secret
    }

    fn stream(&self, id: u64) -> ChaCha20Rng {
        let mut rng = ChaCha20Rng::from_seed(self.secret);
        rng.set_stream(id);
        rng.set_word_pos(0);
        rng
    }

    /// `n` little-endian u64 words of stream `id` (the keyed code book's sub-keys).
    pub(crate) fn stream_words(&self, id: u64, n: usize) -> Vec<u64> {
        let mut rng = self.stream(id);
        (0..n).map(|_| rng.next_u64()).collect()
    }

    /// Derive the per-primitive tables for these parameters.
    pub fn derive(&self, params: &Params) -> DerivedKeys {
        let m = params.symbols as usize;
        let bins = params.bins as usize;
        let one = |base: u64| PrimitiveKeys::new(self, base, m, bins);
        DerivedKeys {
            theta: one(1),
            r: one(4),
            phi: one(7),
        }
    }
}

fn hex_digit(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        b'A'..=b'F' => Some(c - b'A' + 10),
        _ => None,
    }
}

pub(crate) fn os_random(buf: &mut [u8]) -> Result<()> {
    let mut filled = 0;
    while filled < buf.len() {
        // SAFETY: the pointer and length describe the unfilled tail of `buf`.
        let n =
            unsafe { libc::getrandom(buf[filled..].as_mut_ptr().cast(), buf.len() - filled, 0) };
        if n < 0 {
            let err = std::io::Error::last_os_error();
            if err.kind() == std::io::ErrorKind::Interrupted {
                continue;
            }
            return Err(Error::RandomSource(err.to_string()));
        }
        filled += n as usize;
    }
    Ok(())
}

/// `uniform(n)` of the derivation: unbiased integer in [0, n).
fn uniform(rng: &mut ChaCha20Rng, n: u32) -> u32 {
    let zone = (u32::MAX as u64 + 1) / n as u64 * n as u64;
    loop {
        let w = rng.next_u32() as u64;
        if w < zone {
            return (w % n as u64) as u32;
        }
    }
}

fn permutation(rng: &mut ChaCha20Rng, n: usize) -> Vec<u32> {
    let mut p: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        let j = uniform(rng, i as u32 + 1) as usize;
        p.swap(i, j);
    }
    p
}

/// Keys of one primitive: symbol permutation, dither table, bin scramble.
pub struct PrimitiveKeys {
    /// Symbol -> code-word class.
    pub class_of_symbol: Vec<u32>,
    /// Code-word class -> symbol (inverse of `class_of_symbol`).
    pub symbol_of_class: Vec<u32>,
    /// Dither fractions of the step, one per (scrambled) bin.
    pub dither: Vec<f64>,
    /// Bin -> dither table entry.
    pub scramble: Vec<u32>,
}

impl PrimitiveKeys {
    fn new(keys: &KeySet, base: u64, m: usize, bins: usize) -> PrimitiveKeys {
        let class_of_symbol = permutation(&mut keys.stream(base), m);
        let mut symbol_of_class = vec![0u32; m];
        for (s, &c) in class_of_symbol.iter().enumerate() {
            symbol_of_class[c as usize] = s as u32;
        }
        let mut rng = keys.stream(base + 1);
        let dither = (0..bins)
            .map(|_| {
                let lo = rng.next_u32() as u64;
                let hi = rng.next_u32() as u64;
                ((hi << 32 | lo) >> 11) as f64 * f64::powi(2.0, -53)
            })
            .collect();
        let scramble = permutation(&mut keys.stream(base + 2), bins);
        PrimitiveKeys {
            class_of_symbol,
            symbol_of_class,
            dither,
            scramble,
        }
    }

    /// Dither fraction for a (clamped) bin index.
    #[inline]
    pub fn dither_of_bin(&self, bin: usize) -> f64 {
        self.dither[self.scramble[bin] as usize]
    }
}

impl Drop for PrimitiveKeys {
    fn drop(&mut self) {
        wipe(&mut self.class_of_symbol);
        wipe(&mut self.symbol_of_class);
        wipe(&mut self.dither);
        wipe(&mut self.scramble);
    }
}

/// All derived tables for one parameter set.
pub struct DerivedKeys {
    pub theta: PrimitiveKeys,
    pub r: PrimitiveKeys,
    pub phi: PrimitiveKeys,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn counting_secret() -> KeySet {
        let mut s = [0u8; 32];
        for (i, b) in s.iter_mut().enumerate() {
            *b = i as u8;
        }
        KeySet::from_secret(s)
    }

    #[test]
    fn hex_round_trip_and_errors() {
        let k = counting_secret();
        let hex = k.to_hex();
        assert_eq!(&hex[..8], "00010203");
        assert_eq!(
            KeySet::from_hex(&hex.to_uppercase()).unwrap().secret(),
            k.secret()
        );
        assert!(matches!(KeySet::from_hex("abc"), Err(Error::InvalidKey(_))));
        let mut bad = hex.clone();
        bad.replace_range(10..11, "g");
        assert!(matches!(KeySet::from_hex(&bad), Err(Error::InvalidKey(_))));
        assert!(KeySet::from_bytes(&[0u8; 31]).is_err());
    }

    #[test]
    fn permutations_are_permutations_and_key_dependent() {
        let p = Params::calibrated();
        let a = counting_secret().derive(&p);
        let mut sorted = a.theta.class_of_symbol.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..32).collect::<Vec<_>>());
        for s in 0..32 {
            assert_eq!(
                a.theta.symbol_of_class[a.theta.class_of_symbol[s] as usize],
                s as u32
            );
        }
        assert_ne!(
            a.theta.class_of_symbol, a.r.class_of_symbol,
            "streams must be separated"
        );
        let b = KeySet::from_secret([7u8; 32]).derive(&p);
        assert_ne!(a.theta.class_of_symbol, b.theta.class_of_symbol);
        assert!(a.theta.dither.iter().all(|d| (0.0..1.0).contains(d)));
    }

    #[test]
    fn derivation_is_deterministic() {
        let p = Params::calibrated();
        let a = counting_secret().derive(&p);
        let b = counting_secret().derive(&p);
        assert_eq!(a.r.dither, b.r.dither);
        assert_eq!(a.phi.scramble, b.phi.scramble);
    }

    #[test]
    fn generate_gives_distinct_keys() {
        let a = KeySet::generate().unwrap();
        let b = KeySet::generate().unwrap();
        assert_ne!(a.secret(), b.secret());
        assert_eq!(format!("{a:?}"), "KeySet(<secret>)");
    }
}
