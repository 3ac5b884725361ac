//! Build script: sets the shared library's soname and generates the C header.
//!
//! The header is generated from `src/ffi/` into `$OUT_DIR/meshseal.h` on every
//! build. The committed copy `include/meshseal.h` is only rewritten when the
//! environment variable `MESHSEAL_UPDATE_HEADER=1` is set:
//!
//! ```sh
//! MESHSEAL_UPDATE_HEADER=1 cargo build
//! ```
//!
//! `tests/header_drift.rs` fails when the committed header differs from the
//! fresh one, so a change to the C ABI cannot go unnoticed; a build with a
//! stale committed header also prints a cargo warning.

use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let out_dir = PathBuf::from(env::var("OUT_DIR").expect("OUT_DIR"));

    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=cbindgen.toml");
    println!("cargo:rerun-if-changed=src/ffi");
    println!("cargo:rerun-if-changed=include/meshseal.h");
    println!("cargo:rerun-if-env-changed=MESHSEAL_UPDATE_HEADER");

    // A deliberate soname: the ABI's major version (0 until 1.0).
    if env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libmeshseal.so.0");
    }

    let header = generate(&root);
    let fresh = out_dir.join("meshseal.h");
    write_if_changed(&fresh, &header);

    let committed = root.join("include").join("meshseal.h");
    if env::var("MESHSEAL_UPDATE_HEADER").as_deref() == Ok("1") {
        fs::create_dir_all(root.join("include")).expect("create include/");
        write_if_changed(&committed, &header);
    } else if fs::read_to_string(&committed).ok().as_deref() != Some(header.as_str()) {
        println!(
            "cargo:warning=include/meshseal.h is stale (differs from the header generated from src/ffi); \
             run `MESHSEAL_UPDATE_HEADER=1 cargo build` and commit it"
        );
    }
}

fn generate(root: &std::path::Path) -> String {
    let mut config =
        cbindgen::Config::from_file(root.join("cbindgen.toml")).expect("read cbindgen.toml");
    let v = |k: &str| env::var(k).unwrap_or_else(|_| panic!("{k} is set by cargo"));
    let (major, minor, patch) = (
        v("CARGO_PKG_VERSION_MAJOR"),
        v("CARGO_PKG_VERSION_MINOR"),
        v("CARGO_PKG_VERSION_PATCH"),
    );
    let version = v("CARGO_PKG_VERSION");
    let intro = [
        "@file meshseal.h".to_string(),
        format!(
            "@brief C API of meshseal {version}: fragile watermarking for the authentication of"
        ),
        "       semi-regular triangle meshes (Wang, Lavoue, Denis & Baskurt, Eurographics 2008)."
            .into(),
        String::new(),
        "Conventions:".into(),
        "- Fallible functions return an int32_t error code: ::MESHSEAL_OK (0) or a MESHSEAL_E_*"
            .into(),
        "  value. The numbers are stable. meshseal_error_name() names a code and".into(),
        "  meshseal_last_error_message() explains the calling thread's last failure.".into(),
        "- Handles (meshseal_mesh, meshseal_keys, meshseal_params, meshseal_report) are opaque,"
            .into(),
        "  created by the library and owned by the caller, who frees each exactly once with its"
            .into(),
        "  *_free function. *_free(NULL) is a no-op. A wrong-type or already freed handle is"
            .into(),
        "  rejected with ::MESHSEAL_E_INVALID_HANDLE (unless its address was reused by a new"
            .into(),
        "  handle of the same type).".into(),
        "- Caller buffers are copied in or out during the call; the library keeps no pointer to"
            .into(),
        "  them. Capacities are in elements unless stated otherwise. Returned `const char *`"
            .into(),
        "  strings are owned by the library.".into(),
        "- Threads: key sets, parameter sets (once set up) and reports are immutable and may be"
            .into(),
        "  shared by any number of threads. A mesh handle must not be used from two threads at"
            .into(),
        "  once while one of them seals it. No handle may be freed while another thread uses it."
            .into(),
        "  The last error is per thread.".into(),
        "- Every function catches Rust panics (::MESHSEAL_E_PANIC); none unwinds into C.".into(),
        "- Versioning: the shared library's soname is libmeshseal.so.0; any incompatible change"
            .into(),
        "  of the ABI (including the layout of the plain structs) bumps it.".into(),
    ];
    let body: Vec<String> = intro
        .iter()
        .map(|l| {
            if l.is_empty() {
                " *".to_string()
            } else {
                format!(" * {l}")
            }
        })
        .collect();
    config.header = Some(format!("/**\n{}\n */", body.join("\n")));
    let number: u32 = [&major, &minor, &patch]
        .iter()
        .map(|s| s.parse::<u32>().expect("numeric version"))
        .fold(0, |acc, x| acc * 100 + x);
    config.after_includes = Some(format!(
        "\n/** Version of the header (compare with meshseal_version_number() at run time). */\n\
         #define MESHSEAL_VERSION_MAJOR {major}\n\
         #define MESHSEAL_VERSION_MINOR {minor}\n\
         #define MESHSEAL_VERSION_PATCH {patch}\n\
         #define MESHSEAL_VERSION_STRING \"{major}.{minor}.{patch}\"\n\
         /** MESHSEAL_VERSION_MAJOR * 10000 + MESHSEAL_VERSION_MINOR * 100 + MESHSEAL_VERSION_PATCH */\n\
         #define MESHSEAL_VERSION_NUMBER {number}"
    ));
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(root.join("src").join("ffi").join("mod.rs"))
        .generate()
        .expect("cbindgen could not generate the header from src/ffi");
    let mut buf = Vec::new();
    bindings.write(&mut buf);
    String::from_utf8(buf).expect("cbindgen writes UTF-8")
}

fn write_if_changed(path: &std::path::Path, text: &str) {
    if fs::read_to_string(path).ok().as_deref() != Some(text) {
        fs::write(path, text).unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
    }
}
