//! Seal then verify on generated semi-regular meshes whose shape, size, bumps,
//! similarity transform, vertex/face order, key and parameter preset are all
//! chosen by the fuzzer. A seal that succeeds must verify as authentic, also
//! after a reordering of vertices and faces; a failed seal leaves the mesh as
//! it was.
#![no_main]

use libfuzzer_sys::fuzz_target;
use meshseal::{seal, shapes, verify, ErrorCode, KeySet, Precision};
use meshseal_fuzz::{params_of, shuffle, similarity, Reader};

fuzz_target!(|data: &[u8]| {
    let mut r = Reader::new(data);
    let kind = r.u8() % 5;
    let levels = 1 + (r.u8() % 2) as u32;
    let amplitude = 0.2 * r.unit();
    let seed = r.u64();
    let base = match kind {
        0 => shapes::icosphere(levels, amplitude, seed),
        1 => shapes::octasphere(levels, amplitude, seed),
        2 => shapes::patch(2 + (r.u8() % 4) as u32, levels, amplitude, seed),
        3 => shapes::torus(
            6 + (r.u8() % 4) as u32,
            4 + (r.u8() % 3) as u32,
            levels,
            amplitude,
            seed,
            true,
        ),
        _ => shapes::torus(6, 4, levels, amplitude, seed, false),
    };
    let q = [
        r.unit() - 0.5,
        r.unit() - 0.5,
        r.unit() - 0.5,
        r.unit() - 0.5,
    ];
    // Scale 2^-20 .. 2^20, translation up to 2^12 times the scale.
    let scale = f64::powf(2.0, 40.0 * r.unit() - 20.0);
    let reach = scale * f64::powf(2.0, 12.0 * r.unit()) * (r.u8() & 1) as f64;
    let t = [
        reach * (r.unit() - 0.5),
        reach * (r.unit() - 0.5),
        reach * (r.unit() - 0.5),
    ];
    let prec = if r.u8() & 1 == 0 {
        Precision::F32
    } else {
        Precision::F64
    };
    let Some(mut mesh) = similarity(&base, q, scale, t, prec) else {
        return;
    };
    if r.u8() & 1 == 1 {
        mesh = shuffle(&mesh, r.u64());
    }
    let params = params_of(r.u8());
    let keys = KeySet::from_secret(r.secret());
    let mut sealed = mesh.clone();
    match seal(&mut sealed, &keys, &params) {
        Ok(_) => {
            let report = verify(&sealed, &keys, &params).expect("a sealed mesh verifies");
            assert!(
                report.authentic,
                "sealed mesh not authentic: {} of {} edges invalid",
                report.invalid_edge_count(),
                report.coarse_edge_count()
            );
            let moved = shuffle(&sealed, seed ^ 0x9e37_79b9_7f4a_7c15);
            let report = verify(&moved, &keys, &params).expect("a reordered sealed mesh verifies");
            assert!(report.authentic, "reordering broke the seal");
        }
        Err(e) => {
            assert_eq!(sealed, mesh, "a failed seal changed the mesh ({e})");
            assert_ne!(e.code(), ErrorCode::Panic);
        }
    }
});
