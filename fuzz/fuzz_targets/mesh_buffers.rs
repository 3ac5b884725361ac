//! Mesh validation, decomposition and blind verification on arbitrary
//! position and index buffers (see the buffer format in fuzz/src/lib.rs).
//! Nothing may panic, hang or allocate by a declared count; every error must
//! carry a code and a message; a decomposition that is returned must be
//! internally consistent.
#![no_main]

use libfuzzer_sys::fuzz_target;
use meshseal::{decompose, info, verify, ErrorCode, KeySet};
use meshseal_fuzz::decode;

fuzz_target!(|data: &[u8]| {
    let buf = decode(data);
    // The flat constructors also see the raw (possibly not multiple-of-3) lengths.
    let odd = data.len() % 3;
    let _ =
        meshseal::Mesh::from_flat_f64(&buf.xyz[..buf.xyz.len().saturating_sub(odd)], &buf.indices);
    let mesh = match buf.mesh() {
        Ok(m) => m,
        Err(e) => {
            check_error(&e);
            return;
        }
    };
    match info(&mesh) {
        Ok(i) => {
            assert_eq!(i.vertices, mesh.vertex_count());
            if let Err(e) = &i.decomposition {
                check_error(e);
            }
        }
        Err(e) => check_error(&e),
    }
    let dec = match decompose(&mesh) {
        Ok(d) => d,
        Err(e) => {
            check_error(&e);
            return;
        }
    };
    // Structure of a returned decomposition.
    assert_eq!(dec.is_even.len(), mesh.vertex_count());
    assert_eq!(dec.even_count() + dec.edges.len(), mesh.vertex_count());
    for e in &dec.edges {
        assert!(!dec.is_even[e.odd as usize]);
        assert!(dec.is_even[e.a as usize] && dec.is_even[e.b as usize]);
        assert_ne!(e.a, e.b);
    }
    assert_eq!(dec.coarse_triangles.len() * 4, mesh.face_count());
    let keys = KeySet::from_secret([0x5a; 32]);
    match verify(&mesh, &keys, &buf.params) {
        Ok(r) => {
            assert_eq!(r.vertex_valid.len(), mesh.vertex_count());
            assert_eq!(r.authentic, r.verdict == meshseal::Verdict::Authentic);
            let not_valid = r.vertex_valid.iter().filter(|&&v| !v).count();
            if r.authentic {
                assert_eq!(not_valid, 0);
            }
            let in_regions: usize = r.regions.iter().map(|g| g.vertices.len()).sum();
            assert_eq!(in_regions, not_valid);
        }
        Err(e) => check_error(&e),
    }
});

fn check_error(e: &meshseal::Error) {
    let code = e.code();
    assert_ne!(code, ErrorCode::Ok);
    assert_ne!(code, ErrorCode::Panic);
    assert_eq!(ErrorCode::from_i32(code as i32), Some(code));
    assert!(!e.to_string().is_empty());
}
