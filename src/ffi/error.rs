//! Error codes, the thread-local last error, and the panic boundary.

use crate::error::{Error, ErrorCode, Result};
use std::cell::{Cell, RefCell};
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Once, OnceLock};

/// Success.
pub const MESHSEAL_OK: i32 = 0;
/// A required pointer argument was NULL.
pub const MESHSEAL_E_NULL_POINTER: i32 = 1;
/// A handle argument is not a live handle of the expected type (wrong type, foreign pointer or already freed).
pub const MESHSEAL_E_INVALID_HANDLE: i32 = 2;
/// An argument outside its documented domain (e.g. a misaligned buffer, a region index past the end).
pub const MESHSEAL_E_INVALID_ARGUMENT: i32 = 3;
/// A caller buffer is smaller than the data to copy; nothing was written.
pub const MESHSEAL_E_BUFFER_TOO_SMALL: i32 = 4;
/// The mesh has no vertex or no triangle.
pub const MESHSEAL_E_EMPTY_MESH: i32 = 5;
/// A triangle refers to a vertex index >= the vertex count.
pub const MESHSEAL_E_INDEX_OUT_OF_RANGE: i32 = 6;
/// A triangle repeats a vertex.
pub const MESHSEAL_E_DEGENERATE_FACE: i32 = 7;
/// Two triangles use the same three vertices.
pub const MESHSEAL_E_DUPLICATE_FACE: i32 = 8;
/// A coordinate is NaN or infinite.
pub const MESHSEAL_E_NON_FINITE_COORDINATE: i32 = 9;
/// An edge is shared by more than two triangles.
pub const MESHSEAL_E_NON_MANIFOLD_EDGE: i32 = 10;
/// The triangles around a vertex form more than one fan.
pub const MESHSEAL_E_NON_MANIFOLD_VERTEX: i32 = 11;
/// Two triangles traverse an edge in the same direction.
pub const MESHSEAL_E_INCONSISTENT_ORIENTATION: i32 = 12;
/// A vertex is used by no triangle.
pub const MESHSEAL_E_UNREFERENCED_VERTEX: i32 = 13;
/// The mesh has no 1-to-4 subdivision structure.
pub const MESHSEAL_E_NOT_SEMI_REGULAR: i32 = 14;
/// Several subdivision structures are valid and no order-free rule separates them.
pub const MESHSEAL_E_AMBIGUOUS_DECOMPOSITION: i32 = 15;
/// A coarse edge whose two end points coincide.
pub const MESHSEAL_E_ZERO_LENGTH_COARSE_EDGE: i32 = 16;
/// A parameter outside its range; the parameter set was left unchanged.
pub const MESHSEAL_E_INVALID_PARAMETER: i32 = 17;
/// A key that is not 32 bytes / 64 hexadecimal digits.
pub const MESHSEAL_E_INVALID_KEY: i32 = 18;
/// The operating system's random source failed.
pub const MESHSEAL_E_RANDOM_SOURCE: i32 = 19;
/// Sealing could not produce a mesh that verifies at the target precision; the mesh is unchanged.
pub const MESHSEAL_E_SEAL_FAILED: i32 = 20;
/// A count overflows what the library can index or allocate.
pub const MESHSEAL_E_TOO_LARGE: i32 = 21;
/// File input/output (not produced by the C API).
pub const MESHSEAL_E_IO: i32 = 22;
/// Malformed file (not produced by the C API).
pub const MESHSEAL_E_PARSE: i32 = 23;
/// The progress callback returned non-zero: the call stopped early and changed nothing
/// (a seal leaves the mesh bit-identical; a verify creates no report). Not a verdict.
pub const MESHSEAL_E_CANCELLED: i32 = 24;
/// A Rust panic was caught at the C boundary (a bug: please report it with the last error message).
pub const MESHSEAL_E_PANIC: i32 = 99;

/// The C constants, in the order of [`ErrorCode::ALL`] (checked by a test).
#[cfg(test)]
pub(crate) const C_CODES: [i32; 26] = [
    MESHSEAL_OK,
    MESHSEAL_E_NULL_POINTER,
    MESHSEAL_E_INVALID_HANDLE,
    MESHSEAL_E_INVALID_ARGUMENT,
    MESHSEAL_E_BUFFER_TOO_SMALL,
    MESHSEAL_E_EMPTY_MESH,
    MESHSEAL_E_INDEX_OUT_OF_RANGE,
    MESHSEAL_E_DEGENERATE_FACE,
    MESHSEAL_E_DUPLICATE_FACE,
    MESHSEAL_E_NON_FINITE_COORDINATE,
    MESHSEAL_E_NON_MANIFOLD_EDGE,
    MESHSEAL_E_NON_MANIFOLD_VERTEX,
    MESHSEAL_E_INCONSISTENT_ORIENTATION,
    MESHSEAL_E_UNREFERENCED_VERTEX,
    MESHSEAL_E_NOT_SEMI_REGULAR,
    MESHSEAL_E_AMBIGUOUS_DECOMPOSITION,
    MESHSEAL_E_ZERO_LENGTH_COARSE_EDGE,
    MESHSEAL_E_INVALID_PARAMETER,
    MESHSEAL_E_INVALID_KEY,
    MESHSEAL_E_RANDOM_SOURCE,
    MESHSEAL_E_SEAL_FAILED,
    MESHSEAL_E_TOO_LARGE,
    MESHSEAL_E_IO,
    MESHSEAL_E_PARSE,
    MESHSEAL_E_CANCELLED,
    MESHSEAL_E_PANIC,
];

struct LastError {
    code: i32,
    message: CString,
}

thread_local! {
    static LAST: RefCell<LastError> = RefCell::new(LastError { code: 0, message: CString::default() });
}

fn set_last(code: i32, message: String) {
    let message = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    // `try_with`: during thread teardown the slot may be gone; then we just drop it.
    let _ = LAST.try_with(|l| *l.borrow_mut() = LastError { code, message });
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    }
}

thread_local! {
    /// How many panic boundaries the current thread is inside.
    static DEPTH: Cell<u32> = const { Cell::new(0) };
}

/// Marks the current thread as inside the panic boundary while it lives: a
/// panic there is caught and reported through the last error, so the panic
/// hook stays silent instead of printing on the host's stderr.
pub(crate) struct Boundary(());

impl Boundary {
    pub(crate) fn enter() -> Boundary {
        install_quiet_hook();
        let _ = DEPTH.try_with(|d| d.set(d.get() + 1));
        Boundary(())
    }

    /// Whether the current thread is inside a boundary (worker threads spawned
    /// inside one enter their own with [`Boundary::enter`]).
    pub(crate) fn active() -> bool {
        DEPTH.try_with(|d| d.get() > 0).unwrap_or(false)
    }
}

impl Drop for Boundary {
    fn drop(&mut self) {
        let _ = DEPTH.try_with(|d| d.set(d.get().saturating_sub(1)));
    }
}

/// Chain a panic hook that says nothing for panics inside a boundary and hands
/// every other panic to the previous hook (the host's, or Rust's default).
fn install_quiet_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !Boundary::active() {
                previous(info);
            }
        }));
    });
}

fn catch<T>(f: impl FnOnce() -> T) -> std::thread::Result<T> {
    let _inside = Boundary::enter();
    catch_unwind(AssertUnwindSafe(f))
}

/// Run `f` behind the panic boundary and turn its outcome into a code; the
/// error (if any) is returned alongside for recording.
fn run(f: impl FnOnce() -> Result<()>) -> std::result::Result<(), Error> {
    match catch(f) {
        Ok(r) => r,
        Err(payload) => {
            let text = panic_text(&*payload);
            // Dropping a payload can itself panic; never let that unwind into C.
            let _ = catch(move || drop(payload));
            Err(Error::Panic(text))
        }
    }
}

fn record(err: Error) -> i32 {
    let code = err.code() as i32;
    set_last(code, err.to_string());
    code
}

/// Run `f` behind the panic boundary, record its outcome as the thread's last
/// error and return its code.
pub(crate) fn guard(f: impl FnOnce() -> Result<()>) -> i32 {
    match run(f) {
        Ok(()) => {
            set_last(MESHSEAL_OK, String::new());
            MESHSEAL_OK
        }
        Err(e) => record(e),
    }
}

/// As [`guard`], but a success leaves the last error alone (the `*_free`
/// functions: cleanup before reporting an earlier failure must not erase it).
pub(crate) fn guard_keep(f: impl FnOnce() -> Result<()>) -> i32 {
    match run(f) {
        Ok(()) => MESHSEAL_OK,
        Err(e) => record(e),
    }
}

/// Run `f` behind the panic boundary without touching the last error, for the
/// infallible accessors; `fallback` is returned if it panics.
pub(crate) fn quiet<T>(fallback: T, f: impl FnOnce() -> T) -> T {
    catch(f).unwrap_or(fallback)
}

fn names() -> &'static [(i32, CString)] {
    static NAMES: OnceLock<Vec<(i32, CString)>> = OnceLock::new();
    NAMES.get_or_init(|| {
        ErrorCode::ALL
            .iter()
            .map(|c| (*c as i32, CString::new(c.name()).unwrap_or_default()))
            .collect()
    })
}

/// The stable short name of an error code, e.g. `"not_semi_regular"` for
/// ::MESHSEAL_E_NOT_SEMI_REGULAR and `"ok"` for ::MESHSEAL_OK.
///
/// @param code any integer.
/// @return a static NUL-terminated string owned by the library (never free it),
///         `"unknown"` for a number that is not a meshseal error code. Never NULL.
/// @note Thread-safe. Does not change the last error.
#[no_mangle]
pub extern "C" fn meshseal_error_name(code: i32) -> *const c_char {
    const UNKNOWN: &[u8] = b"unknown\0";
    quiet(UNKNOWN.as_ptr().cast(), || {
        names()
            .iter()
            .find(|(c, _)| *c == code)
            .map_or(UNKNOWN.as_ptr().cast(), |(_, n)| n.as_ptr())
    })
}

/// The code returned by the calling thread's most recent fallible meshseal call
/// (::MESHSEAL_OK after a success, or if none was made yet).
///
/// @note Thread-local: each thread sees only its own calls. Does not change the last error.
#[no_mangle]
pub extern "C" fn meshseal_last_error_code() -> i32 {
    quiet(MESHSEAL_E_PANIC, || {
        LAST.try_with(|l| l.borrow().code).unwrap_or(MESHSEAL_OK)
    })
}

/// The message of the calling thread's most recent fallible meshseal call: what
/// went wrong and where (indices are 0-based), or `""` after a success.
///
/// @return a NUL-terminated UTF-8 string owned by the library, valid until the
///         next meshseal call on this thread (other than this function,
///         meshseal_last_error_code(), meshseal_last_error_copy() and
///         meshseal_error_name()); do not free it. Never NULL.
/// @note Thread-local. Does not change the last error.
#[no_mangle]
pub extern "C" fn meshseal_last_error_message() -> *const c_char {
    const EMPTY: &[u8] = b"\0";
    quiet(EMPTY.as_ptr().cast(), || {
        LAST.try_with(|l| l.borrow().message.as_ptr())
            .unwrap_or(EMPTY.as_ptr().cast())
    })
}

/// Copy the calling thread's last error message into a caller buffer.
///
/// @param buf       destination; may be NULL only when @p capacity is 0 (a size query).
/// @param capacity  size of @p buf in bytes.
/// @param needed    if not NULL, receives the size needed including the terminating NUL.
/// @return ::MESHSEAL_OK when the whole message and its NUL fit;
///         ::MESHSEAL_E_BUFFER_TOO_SMALL when it was truncated (if @p capacity > 0 the
///         buffer then holds the NUL-terminated prefix); ::MESHSEAL_E_NULL_POINTER when
///         @p buf is NULL and @p capacity > 0.
/// @note Thread-local. Unlike every other fallible function it does NOT change the
///       last error, so it can be called repeatedly (e.g. first to get the size).
#[no_mangle]
pub unsafe extern "C" fn meshseal_last_error_copy(
    buf: *mut c_char,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    quiet(MESHSEAL_E_PANIC, || {
        LAST.try_with(|l| {
            let l = l.borrow();
            let bytes = l.message.as_bytes_with_nul();
            if !needed.is_null() {
                needed.write_unaligned(bytes.len());
            }
            if capacity == 0 {
                return MESHSEAL_E_BUFFER_TOO_SMALL;
            }
            if buf.is_null() {
                return MESHSEAL_E_NULL_POINTER;
            }
            let n = bytes.len().min(capacity);
            std::ptr::copy_nonoverlapping(bytes.as_ptr().cast::<c_char>(), buf, n);
            if n < bytes.len() {
                *buf.add(n - 1) = 0;
                MESHSEAL_E_BUFFER_TOO_SMALL
            } else {
                MESHSEAL_OK
            }
        })
        .unwrap_or(MESHSEAL_E_PANIC)
    })
}

/// Whether @p code is a problem of the caller's mesh (5 to 16: ::MESHSEAL_E_EMPTY_MESH
/// to ::MESHSEAL_E_ZERO_LENGTH_COARSE_EDGE): show the message to the user, whose
/// mesh cannot be sealed or verified as it is. False for ::MESHSEAL_OK, for caller
/// bugs (1 to 4), parameter and key errors (17, 18), the environment (19, 21),
/// ::MESHSEAL_E_SEAL_FAILED (20), the CLI-only codes (22, 23), ::MESHSEAL_E_CANCELLED
/// (24, the caller's own request), ::MESHSEAL_E_PANIC (99, a meshseal bug) and unknown numbers.
///
/// @note Thread-safe. Does not change the last error.
#[no_mangle]
pub extern "C" fn meshseal_error_is_mesh_problem(code: i32) -> bool {
    (MESHSEAL_E_EMPTY_MESH..=MESHSEAL_E_ZERO_LENGTH_COARSE_EDGE).contains(&code)
}

/// Diagnostic (not ABI-stable; only in a library built with the cargo feature
/// `test-panic`, and declared when MESHSEAL_TEST_PANIC is defined): panics inside
/// the library on purpose, to let C tests check the panic boundary.
///
/// @return always ::MESHSEAL_E_PANIC; the last error message then contains
///         `"deliberate test panic"`. Nothing is printed on stderr.
#[cfg(feature = "test-panic")]
#[no_mangle]
pub extern "C" fn meshseal_test_panic() -> i32 {
    guard(|| panic!("deliberate test panic"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c_codes_mirror_error_code() {
        for (c, code) in C_CODES.iter().zip(ErrorCode::ALL) {
            assert_eq!(*c, code as i32, "{}", code.name());
        }
        for code in ErrorCode::ALL {
            let name = unsafe { std::ffi::CStr::from_ptr(meshseal_error_name(code as i32)) };
            assert_eq!(name.to_str().unwrap(), code.name());
        }
        let unknown = unsafe { std::ffi::CStr::from_ptr(meshseal_error_name(12345)) };
        assert_eq!(unknown.to_str().unwrap(), "unknown");
    }

    #[test]
    fn panics_are_caught() {
        assert_eq!(guard(|| panic!("deliberate test panic")), MESHSEAL_E_PANIC);
        assert_eq!(meshseal_last_error_code(), MESHSEAL_E_PANIC);
        let msg = unsafe { std::ffi::CStr::from_ptr(meshseal_last_error_message()) };
        assert!(msg.to_str().unwrap().contains("deliberate test panic"));
        assert!(!Boundary::active());
    }

    #[test]
    fn a_successful_free_keeps_the_last_error() {
        assert_ne!(guard(|| Err(Error::EmptyMesh)), MESHSEAL_OK);
        assert_eq!(guard_keep(|| Ok(())), MESHSEAL_OK);
        assert_eq!(meshseal_last_error_code(), MESHSEAL_E_EMPTY_MESH);
        assert_eq!(guard(|| Ok(())), MESHSEAL_OK);
        assert_eq!(meshseal_last_error_code(), MESHSEAL_OK);
    }

    #[test]
    fn mesh_problems_are_5_to_16() {
        let mesh: Vec<i32> = (-1..120)
            .filter(|&c| meshseal_error_is_mesh_problem(c))
            .collect();
        assert_eq!(mesh, (5..=16).collect::<Vec<_>>());
    }
}
