//! The parameter-set handle: presets, one checked setter and one getter per field.
//!
//! A handle always holds a valid parameter set: a setter applies the new value
//! to a copy, validates the whole set and only then stores it, so on error the
//! handle is unchanged.

use super::buf::{out_ptr, output};
use super::error::{guard, guard_keep};
use super::handle::{self, handle, into_raw};
use super::mesh::precision_code;
use super::*;
use crate::error::{Error, Result};
use crate::params::{Normalization, Params, Precision, Primitives};
use std::ffi::c_char;

/// A parameter set owned by the library (opaque). The verifier must use the
/// same values as the sealer. Setters need exclusive access; once set up, a
/// parameter set may be shared read-only by any number of threads.
pub struct meshseal_params {
    tag: u64,
    pub(crate) inner: Params,
}
const MAGIC: u64 = 0x7061_7261_5f70_726d; // "para_prm"
handle!(meshseal_params, MAGIC, "params");

unsafe fn create(out: *mut *mut meshseal_params, p: Params) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(into_raw(meshseal_params {
            tag: MAGIC,
            inner: p,
        }));
        Ok(())
    })
}

unsafe fn set(params: *mut meshseal_params, f: impl FnOnce(&mut Params)) -> i32 {
    try_set(params, |p| {
        f(p);
        Ok(())
    })
}

unsafe fn try_set(params: *mut meshseal_params, f: impl FnOnce(&mut Params) -> Result<()>) -> i32 {
    guard(|| {
        let h = handle::get_mut(params)?;
        let mut next = h.inner.clone();
        f(&mut next)?;
        next.validate()?;
        h.inner = next;
        Ok(())
    })
}

unsafe fn get<T>(params: *const meshseal_params, out: *mut T, f: impl FnOnce(&Params) -> T) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(f(&handle::get(params)?.inner));
        Ok(())
    })
}

fn bad(name: &'static str, reason: String) -> Error {
    Error::InvalidParameter { name, reason }
}

/// Create a parameter set with the calibrated, float32-safe defaults (r
/// normalised by the local mean coarse edge length, a floor on |c|, a step
/// ladder, precision-aware verification, target precision float32; the values
/// and why are in docs/PRECISION.md, and readable with the getters or
/// meshseal_params_to_string()). This is what NULL parameters mean in
/// meshseal_seal() and meshseal_verify().
///
/// @param out receives the new handle (caller frees it with meshseal_params_free()). Not NULL.
/// @return ::MESHSEAL_OK (or ::MESHSEAL_E_NULL_POINTER).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_new_calibrated(out: *mut *mut meshseal_params) -> i32 {
    create(out, Params::calibrated())
}

/// Create a parameter set with exactly the paper's values (M = 32,
/// D_theta = 60 deg, D_r = 0.004, alpha_theta = 0.80, alpha_r = 0.99,
/// r = |c| / |e|, strict verification, target precision float64). NOT
/// float32-safe: a mesh sealed with it and stored in float32 may not verify.
///
/// @param out receives the new handle (caller frees it with meshseal_params_free()). Not NULL.
/// @return ::MESHSEAL_OK (or ::MESHSEAL_E_NULL_POINTER).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_new_paper(out: *mut *mut meshseal_params) -> i32 {
    create(out, Params::paper())
}

/// Copy a parameter set.
///
/// @param params a live parameter-set handle. Not NULL.
/// @param out    receives the new handle (caller frees it with meshseal_params_free()), or NULL on error. Not NULL.
/// @return ::MESHSEAL_OK (or a common argument error, see Conventions).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_clone(
    params: *const meshseal_params,
    out: *mut *mut meshseal_params,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(std::ptr::null_mut());
        let p = handle::get(params)?.inner.clone();
        out.write(into_raw(meshseal_params {
            tag: MAGIC,
            inner: p,
        }));
        Ok(())
    })
}

/// Free a parameter set. NULL is a no-op.
///
/// @param params a handle from a meshseal_params_* constructor, or NULL.
/// @return ::MESHSEAL_OK (also for NULL), ::MESHSEAL_E_INVALID_HANDLE if @p params is not a live
///         parameter-set handle; nothing is freed then.
/// @note A successful free leaves the last error alone.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_free(params: *mut meshseal_params) -> i32 {
    guard_keep(|| handle::free(params))
}

/// Write every parameter as one line of text, `key=value` pairs joined by `;`
/// (e.g. `symbols=32;step_theta_deg=60;...`), NUL-terminated. Numbers use the
/// shortest form that reads back exactly, so meshseal_params_from_string() of it
/// gives an identical parameter set: store it beside a sealed mesh to verify
/// with the sealer's values.
///
/// @param params   a live parameter-set handle. Not NULL.
/// @param buf      caller buffer of @p capacity bytes; may be NULL when @p capacity is 0
///                 (a size query).
/// @param capacity size of @p buf in bytes.
/// @param needed   if not NULL, receives the size needed including the NUL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_BUFFER_TOO_SMALL (nothing written).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_to_string(
    params: *const meshseal_params,
    buf: *mut c_char,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let mut text = handle::get(params)?.inner.to_text().into_bytes();
        text.push(0);
        output(buf.cast::<u8>(), capacity, text.len(), needed, "buf")?.copy_from_slice(&text);
        Ok(())
    })
}

/// Create a parameter set from a meshseal_params_to_string() text: `key=value`
/// pairs joined by `;`, white space around keys and values ignored. Keys not
/// given keep their calibrated value (`""` gives the calibrated set).
///
/// @param text NUL-terminated UTF-8. Not NULL.
/// @param out  receives the new handle (caller frees it with meshseal_params_free()), or NULL on error. Not NULL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_INVALID_PARAMETER (an unknown or repeated key, a
///         malformed value or a value out of range; the message names the key).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_from_string(
    text: *const c_char,
    out: *mut *mut meshseal_params,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(std::ptr::null_mut());
        if text.is_null() {
            return Err(Error::NullPointer("text"));
        }
        let s = std::ffi::CStr::from_ptr(text)
            .to_str()
            .map_err(|_| bad("text", "the parameter text is not valid UTF-8".into()))?;
        out.write(into_raw(meshseal_params {
            tag: MAGIC,
            inner: Params::from_text(s)?,
        }));
        Ok(())
    })
}

/// Check every range (always passes for a handle: setters keep it valid).
///
/// @param params a live parameter-set handle. Not NULL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_INVALID_PARAMETER.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_validate(params: *const meshseal_params) -> i32 {
    guard(|| handle::get(params)?.inner.validate())
}

/// Set M, the number of symbols, in [2, 256] (paper: 32).
///
/// Every setter: @p params is a live parameter-set handle, not NULL, not used by another
/// thread during the call. Returns ::MESHSEAL_OK, ::MESHSEAL_E_NULL_POINTER,
/// ::MESHSEAL_E_INVALID_HANDLE or ::MESHSEAL_E_INVALID_PARAMETER (value out of range,
/// NaN or infinite; the parameter set is then unchanged and the last error names the field).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_symbols(
    params: *mut meshseal_params,
    value: u32,
) -> i32 {
    set(params, |p| p.symbols = value)
}

/// Set D_theta in degrees, in (0, 90] (paper: 60).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_step_theta_deg(
    params: *mut meshseal_params,
    value: f64,
) -> i32 {
    set(params, |p| p.step_theta_deg = value)
}

/// Set D_r, in units of the normalising length, in (0, 1] (paper: 0.004).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_step_r(
    params: *mut meshseal_params,
    value: f64,
) -> i32 {
    set(params, |p| p.step_r = value)
}

/// Set D_phi in degrees (three-primitive mode), in (0, 180].
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_step_phi_deg(
    params: *mut meshseal_params,
    value: f64,
) -> i32 {
    set(params, |p| p.step_phi_deg = value)
}

/// Set alpha_theta, the compensation factor of theta, in [0.5, 1] (paper: 0.80).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_alpha_theta(
    params: *mut meshseal_params,
    value: f64,
) -> i32 {
    set(params, |p| p.alpha_theta = value)
}

/// Set alpha_r, the compensation factor of r, in [0.5, 1] (paper: 0.99).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_alpha_r(
    params: *mut meshseal_params,
    value: f64,
) -> i32 {
    set(params, |p| p.alpha_r = value)
}

/// Set alpha_phi, the compensation factor of phi, in [0.5, 1].
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_alpha_phi(
    params: *mut meshseal_params,
    value: f64,
) -> i32 {
    set(params, |p| p.alpha_phi = value)
}

/// Set the number of bins of the dither look-up tables, in [1, 65536].
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_bins(params: *mut meshseal_params, value: u32) -> i32 {
    set(params, |p| p.bins = value)
}

/// Set the lower end of the gr range covered by the bins, in [0, 1e6] and below gr_max.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_gr_min(
    params: *mut meshseal_params,
    value: f64,
) -> i32 {
    set(params, |p| p.gr_min = value)
}

/// Set the upper end of the gr range, finite and above gr_min.
/// To move the range above the current gr_max, set gr_max first.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_gr_max(
    params: *mut meshseal_params,
    value: f64,
) -> i32 {
    set(params, |p| p.gr_max = value)
}

/// Set what r is normalised by: ::MESHSEAL_NORMALIZATION_EDGE_LENGTH (paper) or
/// ::MESHSEAL_NORMALIZATION_LOCAL_MEAN.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_normalization(
    params: *mut meshseal_params,
    value: i32,
) -> i32 {
    try_set(params, |p| {
        p.normalization = match value {
            MESHSEAL_NORMALIZATION_EDGE_LENGTH => Normalization::EdgeLength,
            MESHSEAL_NORMALIZATION_LOCAL_MEAN => Normalization::LocalMean,
            v => {
                return Err(bad(
                    "normalization",
                    format!("{v} is not a MESHSEAL_NORMALIZATION_* value"),
                ))
            }
        };
        Ok(())
    })
}

/// Set r_floor, the smallest r the seal produces (|c| >= r_floor * L), in [0, 0.5] (paper: 0).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_r_floor(
    params: *mut meshseal_params,
    value: f64,
) -> i32 {
    set(params, |p| p.r_floor = value)
}

/// Set the number of levels of the step ladder, in [1, 16] (paper: 1 = always the steps
/// above). With n > 1 the seal picks a level k in 0..n from the mesh's precision budget and
/// scales every step and r_floor by 2^-k; the verifier recovers k blindly.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_step_levels(
    params: *mut meshseal_params,
    value: u32,
) -> i32 {
    set(params, |p| p.step_levels = value)
}

/// Set the number of threads for the per-edge work of seal and verify: 1 (the default)
/// runs on the calling thread only, 0 uses every available core, at most 256. Results do
/// not depend on it.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_threads(
    params: *mut meshseal_params,
    value: u32,
) -> i32 {
    set(params, |p| p.threads = value)
}

/// Set the number of primitives: ::MESHSEAL_PRIMITIVES_TWO (theta and r, the paper)
/// or ::MESHSEAL_PRIMITIVES_THREE (theta, r and phi).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_primitives(
    params: *mut meshseal_params,
    value: i32,
) -> i32 {
    try_set(params, |p| {
        p.primitives = match value {
            MESHSEAL_PRIMITIVES_TWO => Primitives::Two,
            MESHSEAL_PRIMITIVES_THREE => Primitives::Three,
            v => return Err(bad("primitives", format!("{v} is neither 2 nor 3"))),
        };
        Ok(())
    })
}

/// Set the precision the sealed positions are rounded to and re-verified at:
/// ::MESHSEAL_PRECISION_F32 (default), ::MESHSEAL_PRECISION_F64, or
/// ::MESHSEAL_PRECISION_DIGITS_BASE + N for text with N significant digits (6..17).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_target_precision(
    params: *mut meshseal_params,
    value: i32,
) -> i32 {
    try_set(params, |p| {
        p.target_precision = match value {
            MESHSEAL_PRECISION_F32 => Precision::F32,
            MESHSEAL_PRECISION_F64 => Precision::F64,
            v if (MESHSEAL_PRECISION_DIGITS_BASE + 6..=MESHSEAL_PRECISION_DIGITS_BASE + 17)
                .contains(&v) =>
            {
                Precision::Digits((v - MESHSEAL_PRECISION_DIGITS_BASE) as u8)
            }
            v => {
                return Err(bad(
                    "target_precision",
                    format!("{v} is not a MESHSEAL_PRECISION_* value"),
                ))
            }
        };
        Ok(())
    })
}

/// Set precision-aware verification on or off (paper: off).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_precision_aware(
    params: *mut meshseal_params,
    value: bool,
) -> i32 {
    set(params, |p| p.precision_aware = value)
}

/// Set the safety factor on the rounding bound (how many roundings of a coordinate the
/// verifier tolerates), in [1, 1e6].
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_set_tolerance_factor(
    params: *mut meshseal_params,
    value: f64,
) -> i32 {
    set(params, |p| p.tolerance_factor = value)
}

/// Get M, the number of symbols.
///
/// Every getter: @p params is a live parameter-set handle and @p out receives the value;
/// neither may be NULL. Returns ::MESHSEAL_OK, ::MESHSEAL_E_NULL_POINTER or
/// ::MESHSEAL_E_INVALID_HANDLE. Getters may run concurrently from several threads.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_symbols(
    params: *const meshseal_params,
    out: *mut u32,
) -> i32 {
    get(params, out, |p| p.symbols)
}

/// Get D_theta in degrees.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_step_theta_deg(
    params: *const meshseal_params,
    out: *mut f64,
) -> i32 {
    get(params, out, |p| p.step_theta_deg)
}

/// Get D_r.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_step_r(
    params: *const meshseal_params,
    out: *mut f64,
) -> i32 {
    get(params, out, |p| p.step_r)
}

/// Get D_phi in degrees.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_step_phi_deg(
    params: *const meshseal_params,
    out: *mut f64,
) -> i32 {
    get(params, out, |p| p.step_phi_deg)
}

/// Get alpha_theta.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_alpha_theta(
    params: *const meshseal_params,
    out: *mut f64,
) -> i32 {
    get(params, out, |p| p.alpha_theta)
}

/// Get alpha_r.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_alpha_r(
    params: *const meshseal_params,
    out: *mut f64,
) -> i32 {
    get(params, out, |p| p.alpha_r)
}

/// Get alpha_phi.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_alpha_phi(
    params: *const meshseal_params,
    out: *mut f64,
) -> i32 {
    get(params, out, |p| p.alpha_phi)
}

/// Get the number of bins.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_bins(
    params: *const meshseal_params,
    out: *mut u32,
) -> i32 {
    get(params, out, |p| p.bins)
}

/// Get gr_min.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_gr_min(
    params: *const meshseal_params,
    out: *mut f64,
) -> i32 {
    get(params, out, |p| p.gr_min)
}

/// Get gr_max.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_gr_max(
    params: *const meshseal_params,
    out: *mut f64,
) -> i32 {
    get(params, out, |p| p.gr_max)
}

/// Get the normalisation (a MESHSEAL_NORMALIZATION_* value).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_normalization(
    params: *const meshseal_params,
    out: *mut i32,
) -> i32 {
    get(params, out, |p| match p.normalization {
        Normalization::EdgeLength => MESHSEAL_NORMALIZATION_EDGE_LENGTH,
        Normalization::LocalMean => MESHSEAL_NORMALIZATION_LOCAL_MEAN,
    })
}

/// Get r_floor.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_r_floor(
    params: *const meshseal_params,
    out: *mut f64,
) -> i32 {
    get(params, out, |p| p.r_floor)
}

/// Get the number of levels of the step ladder.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_step_levels(
    params: *const meshseal_params,
    out: *mut u32,
) -> i32 {
    get(params, out, |p| p.step_levels)
}

/// Get the number of threads (0 = every available core).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_threads(
    params: *const meshseal_params,
    out: *mut u32,
) -> i32 {
    get(params, out, |p| p.threads)
}

/// Get the number of primitives (a MESHSEAL_PRIMITIVES_* value: 2 or 3).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_primitives(
    params: *const meshseal_params,
    out: *mut i32,
) -> i32 {
    get(params, out, |p| primitives_code(p.primitives))
}

/// Get the target precision (a MESHSEAL_PRECISION_* value).
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_target_precision(
    params: *const meshseal_params,
    out: *mut i32,
) -> i32 {
    get(params, out, |p| precision_code(p.target_precision))
}

/// Get whether verification is precision-aware.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_precision_aware(
    params: *const meshseal_params,
    out: *mut bool,
) -> i32 {
    get(params, out, |p| p.precision_aware)
}

/// Get the tolerance factor.
#[no_mangle]
pub unsafe extern "C" fn meshseal_params_get_tolerance_factor(
    params: *const meshseal_params,
    out: *mut f64,
) -> i32 {
    get(params, out, |p| p.tolerance_factor)
}

pub(crate) fn primitives_code(p: Primitives) -> i32 {
    match p {
        Primitives::Two => MESHSEAL_PRIMITIVES_TWO,
        Primitives::Three => MESHSEAL_PRIMITIVES_THREE,
    }
}

/// The parameters behind a nullable handle: NULL means the calibrated defaults.
pub(crate) unsafe fn params_or_default(params: *const meshseal_params) -> Result<Params> {
    if params.is_null() {
        Ok(Params::calibrated())
    } else {
        Ok(handle::get(params)?.inner.clone())
    }
}
