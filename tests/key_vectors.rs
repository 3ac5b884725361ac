//! Normative test vectors of the key derivation (src/keys.rs, SECURITY.md):
//! fixed secrets -> first keystream words, symbol permutations, bin
//! scrambles and dither tables. Any other implementation of meshseal must
//! reproduce these numbers to interoperate.
//!
//! The file also holds an independent implementation of the derivation, written
//! from the documentation alone (its own ChaCha20 block function, `uniform`,
//! Fisher-Yates and dither rules), checked against the library over many
//! secrets and parameter sizes: the documentation is complete and exact.
//!
//! `cargo test --test key_vectors -- --ignored --nocapture print_vectors`
//! prints the vectors in the form used below and in SECURITY.md.

use meshseal::keys::PrimitiveKeys;
use meshseal::{KeySet, Params};

// ---------------------------------------------------------------------------
// Independent reference implementation (from the documentation only).

/// ChaCha20 block (original variant: 64-bit counter in words 12-13, 64-bit
/// nonce in words 14-15), as 16 little-endian u32 words.
fn chacha20_block(key: &[u8; 32], counter: u64, nonce: u64) -> [u32; 16] {
    let mut s = [0u32; 16];
    s[0] = 0x6170_7865;
    s[1] = 0x3320_646e;
    s[2] = 0x7962_2d32;
    s[3] = 0x6b20_6574;
    for i in 0..8 {
        s[4 + i] = u32::from_le_bytes(key[4 * i..4 * i + 4].try_into().unwrap());
    }
    s[12] = counter as u32;
    s[13] = (counter >> 32) as u32;
    s[14] = nonce as u32;
    s[15] = (nonce >> 32) as u32;
    let mut x = s;
    fn qr(x: &mut [u32; 16], a: usize, b: usize, c: usize, d: usize) {
        x[a] = x[a].wrapping_add(x[b]);
        x[d] = (x[d] ^ x[a]).rotate_left(16);
        x[c] = x[c].wrapping_add(x[d]);
        x[b] = (x[b] ^ x[c]).rotate_left(12);
        x[a] = x[a].wrapping_add(x[b]);
        x[d] = (x[d] ^ x[a]).rotate_left(8);
        x[c] = x[c].wrapping_add(x[d]);
        x[b] = (x[b] ^ x[c]).rotate_left(7);
    }
    for _ in 0..10 {
        qr(&mut x, 0, 4, 8, 12);
        qr(&mut x, 1, 5, 9, 13);
        qr(&mut x, 2, 6, 10, 14);
        qr(&mut x, 3, 7, 11, 15);
        qr(&mut x, 0, 5, 10, 15);
        qr(&mut x, 1, 6, 11, 12);
        qr(&mut x, 2, 7, 8, 13);
        qr(&mut x, 3, 4, 9, 14);
    }
    for i in 0..16 {
        x[i] = x[i].wrapping_add(s[i]);
    }
    x
}

/// The keystream of one derived key: nonce = stream id, counter from 0.
struct Stream {
    key: [u8; 32],
    nonce: u64,
    counter: u64,
    block: [u32; 16],
    at: usize,
}

impl Stream {
    fn new(key: [u8; 32], id: u64) -> Stream {
        Stream {
            key,
            nonce: id,
            counter: 0,
            block: [0; 16],
            at: 16,
        }
    }
    fn word(&mut self) -> u32 {
        if self.at == 16 {
            self.block = chacha20_block(&self.key, self.counter, self.nonce);
            self.counter += 1;
            self.at = 0;
        }
        self.at += 1;
        self.block[self.at - 1]
    }
    fn uniform(&mut self, n: u32) -> u32 {
        let zone = (1u64 << 32) / n as u64 * n as u64;
        loop {
            let w = self.word() as u64;
            if w < zone {
                return (w % n as u64) as u32;
            }
        }
    }
    fn permutation(&mut self, n: usize) -> Vec<u32> {
        let mut p: Vec<u32> = (0..n as u32).collect();
        for i in (1..n).rev() {
            let j = self.uniform(i as u32 + 1) as usize;
            p.swap(i, j);
        }
        p
    }
    /// Dither entries as the 53-bit integers k (the fraction is k * 2^-53).
    fn dither53(&mut self, bins: usize) -> Vec<u64> {
        (0..bins)
            .map(|_| {
                let lo = self.word() as u64;
                let hi = self.word() as u64;
                (hi << 32 | lo) >> 11
            })
            .collect()
    }
}

struct Reference {
    class_of_symbol: Vec<u32>,
    dither53: Vec<u64>,
    scramble: Vec<u32>,
}

/// Keys of the primitive whose streams start at `base` (theta 1, r 4, phi 7).
fn reference(secret: [u8; 32], base: u64, symbols: usize, bins: usize) -> Reference {
    Reference {
        class_of_symbol: Stream::new(secret, base).permutation(symbols),
        dither53: Stream::new(secret, base + 1).dither53(bins),
        scramble: Stream::new(secret, base + 2).permutation(bins),
    }
}

fn to53(d: f64) -> u64 {
    let k = d * f64::powi(2.0, 53);
    assert_eq!(k.fract(), 0.0);
    k as u64
}

fn agree(lib: &PrimitiveKeys, r: &Reference, what: &str) {
    assert_eq!(
        lib.class_of_symbol, r.class_of_symbol,
        "{what}: permutation"
    );
    assert_eq!(lib.scramble, r.scramble, "{what}: scramble");
    let d: Vec<u64> = lib.dither.iter().map(|&d| to53(d)).collect();
    assert_eq!(d, r.dither53, "{what}: dither");
    for (s, &c) in lib.class_of_symbol.iter().enumerate() {
        assert_eq!(lib.symbol_of_class[c as usize], s as u32, "{what}: inverse");
    }
}

#[test]
fn reference_chacha_matches_rfc7539_block_function() {
    // RFC 7539 section 2.3.2 uses the IETF layout (32-bit counter, 96-bit nonce).
    // Its block: key 00..1f, counter 1, nonce 00:00:00:09:00:00:00:4a:00:00:00:00.
    // In the original layout that is counter = 1 | 0x09000000 << 32 and nonce =
    // 0x4a000000, so the same 16 words must come out.
    let mut key = [0u8; 32];
    for (i, b) in key.iter_mut().enumerate() {
        *b = i as u8;
    }
    let out = chacha20_block(&key, 1 | (0x0900_0000u64 << 32), 0x4a00_0000);
    assert_eq!(
        out,
        [
            0xe4e7f110, 0x15593bd1, 0x1fdd0f50, 0xc47120a3, 0xc7f4d1c7, 0x0368c033, 0x9aaa2204,
            0x4e6cd4c3, 0x466482d2, 0x09aa9f07, 0x05d7c214, 0xa2028bd9, 0xd19c12b5, 0xb94e16de,
            0xe883d0cb, 0x4e3c50a2,
        ]
    );
}

#[test]
fn library_matches_the_documented_derivation() {
    let mut secrets: Vec<[u8; 32]> = vec![[0; 32], [0xff; 32], counting()];
    for k in 0..6u8 {
        let mut s = [0u8; 32];
        for (i, b) in s.iter_mut().enumerate() {
            *b = (i as u8).wrapping_mul(37).wrapping_add(k.wrapping_mul(101));
        }
        secrets.push(s);
    }
    let sizes = [(32u32, 256u32), (2, 1), (7, 3), (256, 65536), (33, 1000)];
    for secret in &secrets {
        let keys = KeySet::from_secret(*secret);
        for &(symbols, bins) in &sizes {
            let p = Params {
                symbols,
                bins,
                ..Params::calibrated()
            };
            let d = keys.derive(&p);
            for (lib, base, name) in [(&d.theta, 1, "theta"), (&d.r, 4, "r"), (&d.phi, 7, "phi")] {
                let r = reference(*secret, base, symbols as usize, bins as usize);
                agree(lib, &r, &format!("{name} M={symbols} bins={bins}"));
            }
        }
    }
}

// ---------------------------------------------------------------------------
// The normative vectors (Params::calibrated(): M = 32 symbols, 256 bins).

fn counting() -> [u8; 32] {
    let mut s = [0u8; 32];
    for (i, b) in s.iter_mut().enumerate() {
        *b = i as u8;
    }
    s
}

struct Vector {
    secret_hex: &'static str,
    /// First 4 keystream words of stream 1 (counter 0).
    stream1: [u32; 4],
    /// (class_of_symbol[0..8], scramble[0..8], dither[0..3] as 53-bit integers)
    /// for theta, r, phi.
    prims: [([u32; 8], [u32; 8], [u64; 3]); 3],
}

const VECTORS: &[Vector] = &[
    Vector {
        secret_hex: "0000000000000000000000000000000000000000000000000000000000000000",
        stream1: [0xd6df3fef, 0xfb7815c6, 0xbd35cff5, 0x803bd33d],
        prims: [
            (
                [9, 20, 22, 12, 17, 27, 8, 31],
                [103, 39, 255, 107, 72, 61, 217, 129],
                [4026433199863608, 4551756570715632, 3493076022994326],
            ),
            (
                [9, 8, 14, 27, 10, 22, 11, 19],
                [60, 88, 252, 71, 240, 96, 75, 101],
                [7268658999362769, 896415207938514, 8773740437060463],
            ),
            (
                [18, 9, 7, 3, 14, 4, 11, 13],
                [102, 133, 76, 52, 35, 188, 79, 45],
                [4586113547869000, 6680441334453320, 5621630807692793],
            ),
        ],
    },
    Vector {
        secret_hex: "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f",
        stream1: [0x02f1a42f, 0x898e8050, 0xe53152a2, 0xe06edf0f],
        prims: [
            (
                [10, 4, 13, 24, 25, 29, 3, 19],
                [233, 139, 174, 130, 131, 223, 148, 232],
                [838981757054646, 229281895756952, 7135181266704615],
            ),
            (
                [17, 24, 5, 13, 27, 18, 19, 26],
                [157, 240, 192, 70, 12, 110, 209, 3],
                [6606042669073184, 1674710374781791, 5432363439769501],
            ),
            (
                [28, 12, 23, 4, 26, 19, 16, 30],
                [11, 84, 156, 27, 83, 121, 241, 150],
                [2679273639979021, 6903570102517754, 6759511796416160],
            ),
        ],
    },
    Vector {
        secret_hex: "2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a2a",
        stream1: [0xc4538e15, 0xf371e05c, 0x09b8dce4, 0x2465ef5c],
        prims: [
            (
                [20, 30, 19, 9, 13, 22, 8, 0],
                [207, 238, 179, 91, 48, 147, 102, 44],
                [4322187787656370, 8983883527974310, 7278273748976146],
            ),
            (
                [0, 21, 24, 26, 30, 17, 22, 4],
                [178, 27, 67, 214, 109, 156, 34, 167],
                [6857619335243556, 3660298111425993, 5331377507278199],
            ),
            (
                [2, 8, 30, 19, 10, 23, 14, 18],
                [105, 134, 133, 165, 234, 228, 149, 52],
                [854377208876302, 1207460239439640, 4851120735323068],
            ),
        ],
    },
];

fn secret_of(hex: &str) -> KeySet {
    KeySet::from_hex(hex).unwrap()
}

#[test]
fn normative_vectors() {
    let p = Params::calibrated();
    for v in VECTORS {
        let keys = secret_of(v.secret_hex);
        let mut s = Stream::new(*keys.secret(), 1);
        let words = [s.word(), s.word(), s.word(), s.word()];
        assert_eq!(words, v.stream1, "{}: stream 1", v.secret_hex);
        let d = keys.derive(&p);
        for (k, lib) in [&d.theta, &d.r, &d.phi].into_iter().enumerate() {
            let (perm, scr, dit) = &v.prims[k];
            assert_eq!(&lib.class_of_symbol[..8], perm, "{} prim {k}", v.secret_hex);
            assert_eq!(&lib.scramble[..8], scr, "{} prim {k}", v.secret_hex);
            let got: Vec<u64> = lib.dither[..3].iter().map(|&x| to53(x)).collect();
            assert_eq!(&got[..], dit, "{} prim {k}", v.secret_hex);
        }
    }
}

#[test]
#[ignore = "prints the vectors (for SECURITY.md and VECTORS)"]
fn print_vectors() {
    let p = Params::calibrated();
    let hexes = [
        KeySet::from_secret([0; 32]).to_hex(),
        KeySet::from_secret(counting()).to_hex(),
        KeySet::from_secret([42; 32]).to_hex(),
    ];
    for hex in hexes {
        let keys = secret_of(&hex);
        let mut s = Stream::new(*keys.secret(), 1);
        let words = [s.word(), s.word(), s.word(), s.word()];
        let d = keys.derive(&p);
        println!("secret {hex}");
        println!(
            "  stream 1 words 0..4: [{:#010x}, {:#010x}, {:#010x}, {:#010x}]",
            words[0], words[1], words[2], words[3]
        );
        for (name, lib) in [("theta", &d.theta), ("r", &d.r), ("phi", &d.phi)] {
            let dit: Vec<u64> = lib.dither[..3].iter().map(|&x| to53(x)).collect();
            println!(
                "  {name}: class_of_symbol[0..8] {:?} scramble[0..8] {:?} dither53[0..3] {:?} = {:?}",
                &lib.class_of_symbol[..8],
                &lib.scramble[..8],
                dit,
                &lib.dither[..3]
            );
        }
    }
}

// ---------------------------------------------------------------------------
// Handling of the secret.

#[test]
fn secret_is_wiped_when_dropped() {
    use std::mem::{size_of, MaybeUninit};
    let mut slot = MaybeUninit::<KeySet>::uninit();
    slot.write(KeySet::from_secret([0xa7; 32]));
    let bytes = |slot: &MaybeUninit<KeySet>| -> Vec<u8> {
        // SAFETY: every byte of the slot was written (a KeySet is its 32-byte
        // secret and nothing else), and the slot outlives the read.
        unsafe { std::slice::from_raw_parts(slot.as_ptr().cast::<u8>(), size_of::<KeySet>()) }
            .to_vec()
    };
    assert!(bytes(&slot).iter().filter(|&&b| b == 0xa7).count() >= 32);
    // SAFETY: the slot holds an initialised KeySet that is dropped once.
    unsafe { slot.assume_init_drop() };
    assert!(
        bytes(&slot).iter().all(|&b| b != 0xa7),
        "secret bytes survive the drop"
    );
}

#[test]
fn secret_is_never_formatted() {
    let hex = "a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7a7";
    let keys = KeySet::from_hex(hex).unwrap();
    assert_eq!(format!("{keys:?}"), "KeySet(<secret>)");
    assert_eq!(format!("{keys:#?}"), "KeySet(<secret>)");
    // Errors about keys name positions, not key material.
    let bad = format!("{}z", &hex[..63]);
    let e = KeySet::from_hex(&bad).unwrap_err().to_string();
    assert!(!e.contains("a7a7"), "{e}");
}
