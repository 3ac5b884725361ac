//! Arbitrary parameter values (every field from the input, NaN and extremes
//! included) on a small sealed-able mesh: validation must refuse or the seal and
//! verification must run to an answer without panicking or hanging; a seal that
//! succeeds verifies.
#![no_main]

use libfuzzer_sys::fuzz_target;
use meshseal::{
    seal, shapes, verify, ErrorCode, KeySet, Normalization, Params, Precision, Primitives, Scheme,
    Verdict,
};
use meshseal_fuzz::Reader;

fn pick(r: &mut Reader, lo: f64, hi: f64) -> f64 {
    // Mostly in range (so validation passes), sometimes any bit pattern.
    match r.u8() % 8 {
        0 => r.f64(),
        1 => lo,
        2 => hi,
        _ => lo + (hi - lo) * r.unit().max(1e-9),
    }
}

fuzz_target!(|data: &[u8]| {
    let mut r = Reader::new(data);
    let p = Params {
        scheme: if r.u8() & 1 == 0 {
            Scheme::Keyed
        } else {
            Scheme::Paper
        },
        translation_budget: pick(&mut r, 0.0, 8.0),
        descriptor_cells: pick(&mut r, 1.0, 64.0),
        symbols: 2 + (r.u32() % 300),
        step_theta_deg: pick(&mut r, 0.0, 90.0),
        step_r: pick(&mut r, 0.0, 1.0),
        step_phi_deg: pick(&mut r, 0.0, 180.0),
        alpha_theta: pick(&mut r, 0.5, 1.0),
        alpha_r: pick(&mut r, 0.5, 1.0),
        alpha_phi: pick(&mut r, 0.5, 1.0),
        bins: r.u32() % 70000,
        gr_min: pick(&mut r, 0.0, 2.0),
        gr_max: pick(&mut r, 0.0, 4.0),
        normalization: if r.u8() & 1 == 0 {
            Normalization::LocalMean
        } else {
            Normalization::EdgeLength
        },
        r_floor: pick(&mut r, 0.0, 0.5),
        step_levels: r.u32() % 18,
        primitives: if r.u8() & 1 == 0 {
            Primitives::Three
        } else {
            Primitives::Two
        },
        target_precision: if r.u8() & 1 == 0 {
            Precision::F32
        } else {
            Precision::F64
        },
        precision_aware: r.u8() & 1 == 0,
        tolerance_factor: pick(&mut r, 1.0, 64.0),
        threads: r.u32() % 4,
    };
    if p.validate().is_err() {
        return;
    }
    let mesh = shapes::icosphere(1, 0.1, r.u64());
    let keys = KeySet::from_secret(r.secret());
    let mut sealed = mesh.clone();
    match seal(&mut sealed, &keys, &p) {
        Ok(_) => {
            let report = verify(&sealed, &keys, &p).expect("a sealed mesh verifies");
            match p.scheme {
                // The keyed seal guarantees its own output is decided valid.
                Scheme::Keyed => {
                    assert!(report.authentic, "sealed mesh not authentic with {p:?}");
                }
                // The paper's seal knows no tolerance: a tolerant verifier may
                // find its own output undecidable (never invalid).
                Scheme::Paper => {
                    if p.precision_aware || p.target_precision == Precision::F64 {
                        assert_ne!(
                            report.verdict,
                            Verdict::Tampered,
                            "sealed mesh tampered with {p:?}"
                        );
                    }
                }
            }
        }
        Err(e) => {
            assert_eq!(sealed, mesh, "a failed seal changed the mesh ({e})");
            assert_ne!(e.code(), ErrorCode::Panic);
        }
    }
});
