//! The key-set handle.

use super::buf::{input, out_ptr, output};
use super::error::{guard, guard_keep};
use super::handle::{self, handle, into_raw};
use crate::error::Error;
use crate::keys::KeySet;
use std::ffi::{c_char, CStr};

/// A 32-byte secret owned by the library (opaque). Immutable after creation,
/// so one key set may be shared by any number of threads. The secret is wiped
/// from memory when the handle is freed with meshseal_keys_free().
pub struct meshseal_keys {
    tag: u64,
    pub(crate) inner: KeySet,
}
const MAGIC: u64 = 0x6b65_7973_5f6b_6579; // "keys_key"

/// Size of a secret in bytes.
pub const MESHSEAL_SECRET_BYTES: usize = 32;
/// Size of a secret written as hexadecimal digits, including the terminating NUL
/// (what meshseal_keys_export_hex() needs).
pub const MESHSEAL_SECRET_HEX_SIZE: usize = 2 * MESHSEAL_SECRET_BYTES + 1;
handle!(meshseal_keys, MAGIC, "keys");

fn emit(out: *mut *mut meshseal_keys, keys: KeySet) {
    // SAFETY: every caller checked `out` with `out_ptr` first.
    unsafe {
        out.write(into_raw(meshseal_keys {
            tag: MAGIC,
            inner: keys,
        }))
    };
}

/// Create a key set from a 32-byte secret (copied; the caller's copy is not wiped).
///
/// @param secret pointer to @p len bytes. Not NULL.
/// @param len    must be ::MESHSEAL_SECRET_BYTES (32).
/// @param out    receives the new handle (caller frees it with meshseal_keys_free()), or NULL on error. Not NULL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_INVALID_KEY (len != 32).
#[no_mangle]
pub unsafe extern "C" fn meshseal_keys_from_secret(
    secret: *const u8,
    len: usize,
    out: *mut *mut meshseal_keys,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(std::ptr::null_mut());
        if secret.is_null() {
            return Err(Error::NullPointer("secret"));
        }
        if len != MESHSEAL_SECRET_BYTES {
            return Err(Error::InvalidKey(format!(
                "a secret is 32 bytes, got {len}"
            )));
        }
        emit(out, KeySet::from_bytes(input(secret, len, "secret")?)?);
        Ok(())
    })
}

/// Create a key set from 64 hexadecimal digits (either case; surrounding white space ignored).
///
/// @param hex NUL-terminated string. Not NULL.
/// @param out receives the new handle (caller frees it with meshseal_keys_free()), or NULL on error. Not NULL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_INVALID_KEY (wrong length, a non-hex character,
///         or invalid UTF-8; the message gives the position).
#[no_mangle]
pub unsafe extern "C" fn meshseal_keys_from_hex(
    hex: *const c_char,
    out: *mut *mut meshseal_keys,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(std::ptr::null_mut());
        if hex.is_null() {
            return Err(Error::NullPointer("hex"));
        }
        let s = CStr::from_ptr(hex)
            .to_str()
            .map_err(|_| Error::InvalidKey("the hex key is not valid UTF-8".into()))?;
        emit(out, KeySet::from_hex(s)?);
        Ok(())
    })
}

/// Create a key set with a fresh secret from the operating system's random
/// source (getrandom). Export it with meshseal_keys_export_hex() to keep it:
/// verification needs the same secret.
///
/// @param out receives the new handle (caller frees it with meshseal_keys_free()), or NULL on error. Not NULL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_RANDOM_SOURCE.
#[no_mangle]
pub unsafe extern "C" fn meshseal_keys_generate(out: *mut *mut meshseal_keys) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(std::ptr::null_mut());
        emit(out, KeySet::generate()?);
        Ok(())
    })
}

/// Write the secret as 64 lowercase hexadecimal digits and a NUL. Handle the
/// result with care: it is the secret.
///
/// @param keys     a live key-set handle. Not NULL.
/// @param buf      caller buffer of @p capacity bytes; may be NULL when @p capacity is 0.
/// @param capacity at least ::MESHSEAL_SECRET_HEX_SIZE (65).
/// @param needed   if not NULL, receives 65 (the digits and the NUL).
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_BUFFER_TOO_SMALL (nothing written).
#[no_mangle]
pub unsafe extern "C" fn meshseal_keys_export_hex(
    keys: *const meshseal_keys,
    buf: *mut c_char,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let k = handle::get(keys)?;
        let dst = output(
            buf.cast::<u8>(),
            capacity,
            MESHSEAL_SECRET_HEX_SIZE,
            needed,
            "buf",
        )?;
        let mut hex = k.inner.to_hex().into_bytes();
        dst[..hex.len()].copy_from_slice(&hex);
        dst[hex.len()] = 0;
        crate::keys::wipe(&mut hex);
        Ok(())
    })
}

/// Copy the 32 secret bytes out. Handle the result with care.
///
/// @param keys     a live key-set handle. Not NULL.
/// @param secret   caller buffer of @p capacity bytes; may be NULL when @p capacity is 0.
/// @param capacity at least ::MESHSEAL_SECRET_BYTES (32).
/// @param needed   if not NULL, receives 32.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_BUFFER_TOO_SMALL (nothing written).
#[no_mangle]
pub unsafe extern "C" fn meshseal_keys_export_secret(
    keys: *const meshseal_keys,
    secret: *mut u8,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let k = handle::get(keys)?;
        output(secret, capacity, MESHSEAL_SECRET_BYTES, needed, "secret")?
            .copy_from_slice(k.inner.secret());
        Ok(())
    })
}

/// Free a key set and wipe its secret. NULL is a no-op.
///
/// @param keys a handle from a meshseal_keys_* constructor, or NULL.
/// @return ::MESHSEAL_OK (also for NULL), ::MESHSEAL_E_INVALID_HANDLE if @p keys is not a live
///         key-set handle (e.g. freed twice); nothing is freed then.
/// @note A successful free leaves the last error alone (like every *_free). No other
///       thread may be using the key set.
#[no_mangle]
pub unsafe extern "C" fn meshseal_keys_free(keys: *mut meshseal_keys) -> i32 {
    guard_keep(|| handle::free(keys))
}
