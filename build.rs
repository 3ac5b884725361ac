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

    link_names();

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

/// The ABI's compatibility version: "major.minor" before 1.0 (every 0.x minor
/// may break the ABI), "major" from 1.0 on.
fn abi_version() -> String {
    let major = env::var("CARGO_PKG_VERSION_MAJOR").expect("set by cargo");
    let minor = env::var("CARGO_PKG_VERSION_MINOR").expect("set by cargo");
    if major == "0" {
        format!("0.{minor}")
    } else {
        major
    }
}

/// The shared library's name as the dynamic loader records it, per target OS:
/// Linux (and other ELF systems) `libmeshseal.so.<abi>` as soname, macOS
/// `@rpath/libmeshseal.<abi>.dylib` as install name (with matching compatibility
/// and current versions). Windows needs nothing: the DLL is `meshseal.dll` and
/// its import library `meshseal.dll.lib`, and the ABI version is in the file
/// name a packager gives it.
fn link_names() {
    let abi = abi_version();
    let version = env::var("CARGO_PKG_VERSION").expect("set by cargo");
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let arg = |a: String| println!("cargo:rustc-cdylib-link-arg={a}");
    match os.as_str() {
        "linux" | "android" | "freebsd" | "netbsd" | "openbsd" | "dragonfly" | "illumos" => {
            arg(format!("-Wl,-soname,libmeshseal.so.{abi}"))
        }
        "macos" | "ios" => {
            arg(format!("-Wl,-install_name,@rpath/libmeshseal.{abi}.dylib"));
            arg(format!("-Wl,-compatibility_version,{abi}"));
            arg(format!("-Wl,-current_version,{version}"));
        }
        _ => {}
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
    let abi = abi_version();
    let intro_text = format!(
        "@file meshseal.h
@brief C API of meshseal {version}: fragile watermarking for the authentication of
       semi-regular triangle meshes (Wang, Lavoue, Denis & Baskurt, Eurographics 2008).

Needs C99 or later (stdbool.h, stdint.h, // comments), or C++. Guide: docs/C_API.md.

Conventions:
- Fallible functions return an int32_t error code: ::MESHSEAL_OK (0) or a MESHSEAL_E_*
  value. The numbers are stable and grouped: 1-4 a caller bug (NULL_POINTER,
  INVALID_HANDLE, INVALID_ARGUMENT, BUFFER_TOO_SMALL); 5-16 a problem of the caller's
  mesh, to show the user (meshseal_error_is_mesh_problem()); 17-18 parameters and keys;
  19-21 the environment or the seal; 22-23 the CLI only; 99 a meshseal bug (PANIC).
  meshseal_error_name() names a code and meshseal_last_error_message() explains the
  calling thread's last failure.
- Every handle or buffer argument can fail with ::MESHSEAL_E_NULL_POINTER (NULL where
  not allowed), ::MESHSEAL_E_INVALID_HANDLE (wrong type or freed),
  ::MESHSEAL_E_INVALID_ARGUMENT (misaligned) or ::MESHSEAL_E_BUFFER_TOO_SMALL; each
  function's @return lists only its other codes.
- The last error: every fallible call records its outcome (\"\" on success), except
  the *_free functions, which leave it alone on success (cleanup before reporting an
  earlier failure does not erase it), and meshseal_last_error_copy().
- Handles (meshseal_mesh, meshseal_keys, meshseal_params, meshseal_report) are opaque,
  created by the library and owned by the caller, who frees each exactly once with its
  *_free function. *_free(NULL) is a no-op. A wrong-type or already freed handle is
  rejected with ::MESHSEAL_E_INVALID_HANDLE (unless its address was reused by a new
  handle of the same type).
- Copy-out buffers, one convention: (buf, capacity, needed). capacity counts elements
  (bytes for strings and strided buffers); needed, if not NULL, receives the size the
  data needs, on success and on ::MESHSEAL_E_BUFFER_TOO_SMALL alike; buf may be NULL
  only when capacity is 0, so (NULL, 0, &needed) is a size query (it returns
  ::MESHSEAL_OK when nothing is needed, else ::MESHSEAL_E_BUFFER_TOO_SMALL). Nothing is
  written unless everything fits (meshseal_last_error_copy() alone truncates).
- Caller-allocated structs (meshseal_seal_stats, meshseal_report_summary,
  meshseal_region, meshseal_mesh_info) start with size_t struct_size, which the caller
  sets to sizeof(the struct); the library writes only the fields that fit, so fields
  can be appended without an ABI break. struct_size 0 (not set) is refused.
- Authenticity: a mesh is authentic only when meshseal_verify() returns ::MESHSEAL_OK
  and the report's verdict is ::MESHSEAL_VERDICT_AUTHENTIC. Any other return of
  meshseal_verify() is not authentic (no report); TAMPERED and INDETERMINATE reports
  are not authentic either. Connectivity damage is a tampered region, not an error.
- Input buffers are copied in during the call; the library keeps no pointer to them.
  Returned `const char *` strings are owned by the library.
- Threads: key sets, parameter sets (once set up) and reports are immutable and may be
  shared by any number of threads. A mesh handle must not be used from two threads at
  once while one of them seals it. No handle may be freed while another thread uses it.
  The last error is per thread.
- Every function catches Rust panics (::MESHSEAL_E_PANIC, the message in the last
  error); none unwinds into C and none prints on stderr.
- Diagnostics (not ABI-stable): meshseal_live_handle_count(), and meshseal_test_panic()
  in test builds only (cargo feature test-panic, declared when MESHSEAL_TEST_PANIC is
  defined). They may change or go in any release.
- Versioning: the ABI version is {abi}: the shared library is libmeshseal.so.{abi}
  (soname) on Linux and @rpath/libmeshseal.{abi}.dylib on macOS; any incompatible
  change of the ABI bumps it (before 1.0 every minor version may)."
    );
    let intro: Vec<&str> = intro_text.lines().collect();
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
        "\n#if !defined(__cplusplus) && !defined(_MSC_VER) && \\\n    (!defined(__STDC_VERSION__) || __STDC_VERSION__ < 199901L)\n\
         #error \"meshseal.h needs C99 or later (or C++)\"\n\
         #endif\n\
         \n/** Version of the header (compare with meshseal_version_number() at run time). */\n\
         #define MESHSEAL_VERSION_MAJOR {major}\n\
         #define MESHSEAL_VERSION_MINOR {minor}\n\
         #define MESHSEAL_VERSION_PATCH {patch}\n\
         #define MESHSEAL_VERSION_STRING \"{major}.{minor}.{patch}\"\n\
         /** MESHSEAL_VERSION_MAJOR * 10000 + MESHSEAL_VERSION_MINOR * 100 + MESHSEAL_VERSION_PATCH */\n\
         #define MESHSEAL_VERSION_NUMBER {number}\n\
         /** The ABI version: the shared library's soname is libmeshseal.so.<this>. */\n\
         #define MESHSEAL_ABI_VERSION \"{abi}\""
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
