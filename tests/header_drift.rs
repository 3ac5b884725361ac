//! The committed C header must equal the one generated from `src/ffi/`.
//!
//! `build.rs` writes the fresh header to `$OUT_DIR/meshseal.h` on every build and
//! only touches `include/meshseal.h` when `MESHSEAL_UPDATE_HEADER=1` is set, so a
//! change of the C ABI that was not regenerated and committed fails here.
//! Fix: `MESHSEAL_UPDATE_HEADER=1 cargo build`, review and commit the header.

const FRESH: &str = include_str!(concat!(env!("OUT_DIR"), "/meshseal.h"));

#[test]
fn committed_header_matches_generated() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/include/meshseal.h");
    let committed = std::fs::read_to_string(path).unwrap_or_else(|e| {
        panic!("cannot read {path}: {e}; run `MESHSEAL_UPDATE_HEADER=1 cargo build`")
    });
    if committed == FRESH {
        return;
    }
    let first = committed
        .lines()
        .zip(FRESH.lines())
        .position(|(a, b)| a != b)
        .unwrap_or_else(|| committed.lines().count().min(FRESH.lines().count()));
    panic!(
        "include/meshseal.h differs from the header generated from src/ffi, first at line {}:\n  \
         committed: {:?}\n  generated: {:?}\n\
         Regenerate it with `MESHSEAL_UPDATE_HEADER=1 cargo build` and commit it.",
        first + 1,
        committed.lines().nth(first).unwrap_or("<end of file>"),
        FRESH.lines().nth(first).unwrap_or("<end of file>"),
    );
}

#[test]
fn header_declares_every_error_code() {
    for code in meshseal::ErrorCode::ALL {
        let name = if code == meshseal::ErrorCode::Ok {
            "MESHSEAL_OK".to_string()
        } else {
            format!("MESHSEAL_E_{}", code.name().to_uppercase())
        };
        let define = format!("#define {name} {}\n", code as i32);
        assert!(
            FRESH.contains(&define),
            "the header lacks `{}`",
            define.trim()
        );
    }
}

#[test]
fn header_carries_the_crate_version() {
    let v = format!("#define MESHSEAL_VERSION_STRING \"{}\"", meshseal::VERSION);
    assert!(FRESH.contains(&v), "the header lacks `{v}`");
}
