//! Verification (and sealing of separate copies) from several threads at once,
//! sharing one key set and one parameter set by reference: every thread gets
//! exactly the single-threaded result. `KeySet`, `Params` and `Mesh` are
//! `Send + Sync`, and the library keeps no global mutable state.

mod common;

use meshseal::*;
use std::sync::Barrier;

const THREADS: usize = 6;
const ROUNDS: usize = 3;

fn assert_send_sync<T: Send + Sync>() {}

#[test]
fn shared_types_are_send_and_sync() {
    assert_send_sync::<KeySet>();
    assert_send_sync::<Params>();
    assert_send_sync::<Mesh>();
    assert_send_sync::<Report>();
    assert_send_sync::<Error>();
}

/// A sealed mesh with some tampering (so reports have invalid regions too).
fn tampered(keys: &KeySet, params: &Params) -> (Mesh, Mesh) {
    let mut sealed = shapes::icosphere(4, 0.05, 11);
    seal(&mut sealed, keys, params).unwrap();
    let verts = common::patch(&sealed, 0.02, 5);
    let bad = common::noise(&sealed, &verts, 1e-3, 9, Precision::F32);
    (sealed, bad)
}

#[test]
fn verify_from_many_threads_gives_identical_reports() {
    let keys = KeySet::from_secret([7; 32]);
    for params in [
        Params::calibrated(),
        Params {
            primitives: Primitives::Two,
            ..Params::calibrated()
        },
        Params::paper(),
    ] {
        let (sealed, bad) = tampered(&keys, &params);
        let expect_ok = verify(&sealed, &keys, &params).unwrap();
        let expect_bad = verify(&bad, &keys, &params).unwrap();
        if params.precision_aware {
            assert!(expect_ok.authentic);
        }
        assert!(!expect_bad.authentic);
        let barrier = Barrier::new(THREADS);
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..THREADS)
                .map(|t| {
                    let (keys, params, sealed, bad, barrier) =
                        (&keys, &params, &sealed, &bad, &barrier);
                    s.spawn(move || {
                        barrier.wait();
                        let mut out = Vec::new();
                        for round in 0..ROUNDS {
                            // Alternate the order so threads overlap on both meshes.
                            let (first, second) = if (t + round) % 2 == 0 {
                                (sealed, bad)
                            } else {
                                (bad, sealed)
                            };
                            let a = verify(first, keys, params).unwrap();
                            let b = verify(second, keys, params).unwrap();
                            out.push(if (t + round) % 2 == 0 { (a, b) } else { (b, a) });
                        }
                        out
                    })
                })
                .collect();
            for h in handles {
                for (ok, bad) in h.join().unwrap() {
                    assert_eq!(ok, expect_ok);
                    assert_eq!(bad, expect_bad);
                }
            }
        });
    }
}

#[test]
fn seal_from_many_threads_gives_identical_meshes() {
    let keys = KeySet::from_secret([9; 32]);
    let params = Params::calibrated();
    let base = shapes::torus(12, 8, 2, 0.05, 3, true);
    let mut expect = base.clone();
    // A fixed identity: every seal of the same input is then the same mesh.
    let opts = SealOptions {
        payload: vec![],
        identity: Some(42),
    };
    let expect_stats = seal_with(&mut expect, &keys, &params, &opts).unwrap();
    let barrier = Barrier::new(THREADS);
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..THREADS)
            .map(|_| {
                let (keys, params, base, barrier, opts) = (&keys, &params, &base, &barrier, &opts);
                s.spawn(move || {
                    barrier.wait();
                    let mut m = base.clone();
                    let stats = seal_with(&mut m, keys, params, opts).unwrap();
                    let report = verify(&m, keys, params).unwrap();
                    (m, stats, report.authentic)
                })
            })
            .collect();
        for h in handles {
            let (m, stats, authentic) = h.join().unwrap();
            assert_eq!(m, expect);
            assert_eq!(stats, expect_stats);
            assert!(authentic);
        }
    });
}
