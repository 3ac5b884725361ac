//! The C ABI (`include/meshseal.h`, generated from this module by cbindgen in
//! `build.rs`).
//!
//! Conventions, for every `meshseal_*` function:
//! * fallible functions return an `int32_t` error code (`MESHSEAL_OK` = 0 or a
//!   `MESHSEAL_E_*` value mirrored from [`crate::ErrorCode`]) and record a
//!   thread-local message (`meshseal_last_error_message`);
//! * results are written through out-pointers, which are set to NULL first for
//!   handle constructors;
//! * every export runs behind `catch_unwind`: a panic becomes `MESHSEAL_E_PANIC`
//!   and, inside the boundary, the panic hook stays silent (the message goes to
//!   the last error, not to the host's stderr);
//! * a successful `*_free` leaves the last error alone (`guard_keep`);
//! * copy-out buffers follow one convention (`buf::output`): `(buf, capacity,
//!   needed)`, `(NULL, 0)` is a size query, nothing is written unless it fits;
//! * caller-allocated structs start with `struct_size` (`buf::write_sized`);
//! * handles are type-tagged and registered (see [`handle`]), so wrong-type or
//!   freed handles are rejected with `MESHSEAL_E_INVALID_HANDLE`;
//! * buffers are checked for NULL, alignment and size; counts whose element or
//!   byte size overflows are rejected with `MESHSEAL_E_TOO_LARGE`.
//!
//! The safety contract of each function is its pointer rules in the doc comment
//! (pointers point to the stated number of elements, handles come from this
//! library and are not freed or mutated concurrently).
#![allow(non_camel_case_types, clippy::missing_safety_doc)]

mod buf;
pub mod error;
pub(crate) mod handle;
pub mod keys;
pub mod mesh;
pub mod params;
pub mod report;
pub mod seal;

use std::ffi::c_char;

/// Positions stored as IEEE binary32 (what OpenMesh and MeshLab store).
pub const MESHSEAL_PRECISION_F32: i32 = 0;
/// Positions stored as IEEE binary64.
pub const MESHSEAL_PRECISION_F64: i32 = 1;
/// Text with N significant decimal digits: `MESHSEAL_PRECISION_DIGITS_BASE + N`, 6 <= N <= 17.
pub const MESHSEAL_PRECISION_DIGITS_BASE: i32 = 100;
/// Not known: a report whose seal header was not recovered (its sealed_precision).
pub const MESHSEAL_PRECISION_UNKNOWN: i32 = -1;
/// r = |c| / |e_i| (the paper).
pub const MESHSEAL_NORMALIZATION_EDGE_LENGTH: i32 = 0;
/// r = |c| / mean length of the coarse edges of e_i's incident coarse triangles (calibrated).
pub const MESHSEAL_NORMALIZATION_LOCAL_MEAN: i32 = 1;
/// theta and r carry the symbol (the paper).
pub const MESHSEAL_PRIMITIVES_TWO: i32 = 2;
/// theta, r and the azimuth phi carry the symbol.
pub const MESHSEAL_PRIMITIVES_THREE: i32 = 3;

/// The library's version as a NUL-terminated string, e.g. `"0.1.0"`. Compare
/// with the MESHSEAL_VERSION_* macros of the header the caller was compiled with.
///
/// @return a static string owned by the library (never free it). Never NULL.
/// @note Thread-safe. Does not change the last error.
#[no_mangle]
pub extern "C" fn meshseal_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// The library's version as one number, major * 10000 + minor * 100 + patch,
/// comparable with the header's MESHSEAL_VERSION_NUMBER.
///
/// @note Thread-safe. Does not change the last error.
#[no_mangle]
pub extern "C" fn meshseal_version_number() -> u32 {
    error::quiet(0, || {
        let n = |s: &str| s.parse::<u32>().unwrap_or(0);
        n(env!("CARGO_PKG_VERSION_MAJOR")) * 10000
            + n(env!("CARGO_PKG_VERSION_MINOR")) * 100
            + n(env!("CARGO_PKG_VERSION_PATCH"))
    })
}

/// Diagnostic (not ABI-stable): the number of live handles of all types in the
/// process, for leak checks (it returns to its previous value once every handle
/// made since is freed).
///
/// @note Thread-safe. Does not change the last error.
#[no_mangle]
pub extern "C" fn meshseal_live_handle_count() -> usize {
    error::quiet(0, handle::live_count)
}

#[cfg(all(test, target_pointer_width = "64"))]
mod tests {
    /// The smallest struct_size each caller-allocated struct accepts is its
    /// 0.1 size. Adding a field changes size_of but must not change these:
    /// freeze the `*_V1` constant at the number below when this test fails.
    #[test]
    fn struct_sizes_of_version_0_1_are_frozen() {
        assert_eq!(super::seal::STATS_V1, 104);
        assert_eq!(super::report::SUMMARY_V1, 80);
        assert_eq!(super::report::REGION_V1, 64);
        assert_eq!(super::mesh::MESH_INFO_V1, 384);
    }
}
