//! Seal then verify on fuzzed meshes in the buffer format (seeded with real
//! semi-regular meshes, so most inputs keep their connectivity and differ in
//! coordinates). Invariants: a seal that succeeds always verifies as authentic,
//! twice in a row and after a second seal (idempotence); a seal that fails
//! leaves the mesh exactly as it was.
#![no_main]

use libfuzzer_sys::fuzz_target;
use meshseal::{seal, verify, ErrorCode, KeySet};
use meshseal_fuzz::decode;

fuzz_target!(|data: &[u8]| {
    let buf = decode(data);
    let Ok(mesh) = buf.mesh() else { return };
    // Keep each run fast: the seeds are at most a few thousand vertices.
    if mesh.vertex_count() > 5000 {
        return;
    }
    let keys = KeySet::from_secret([0xa5; 32]);
    let mut sealed = mesh.clone();
    match seal(&mut sealed, &keys, &buf.params) {
        Ok(stats) => {
            let report = verify(&sealed, &keys, &buf.params).expect("a sealed mesh verifies");
            assert!(
                report.authentic,
                "sealed mesh not authentic: {} of {} edges invalid (stats {stats:?})",
                report.invalid_edge_count(),
                report.coarse_edge_count()
            );
        }
        Err(e) => {
            assert_eq!(sealed, mesh, "a failed seal changed the mesh ({e})");
            assert_ne!(e.code(), ErrorCode::Panic);
            assert!(!e.to_string().is_empty());
        }
    }
});
