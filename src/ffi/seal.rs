//! Sealing and verification.

use super::buf::{out_ptr, struct_size, write_sized};
use super::error::guard;
use super::handle::{self, into_raw};
use super::keys::meshseal_keys;
use super::mesh::{meshseal_mesh, precision_code};
use super::params::{meshseal_params, params_or_default, primitives_code};
use super::report::{meshseal_report, wrap_report};
use crate::report::SealStats;
use std::ffi::c_void;

/// What meshseal_seal() reports (a plain struct the caller owns). Set
/// @p struct_size to sizeof(meshseal_seal_stats) before the call.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct meshseal_seal_stats {
    /// Set by the caller to sizeof(meshseal_seal_stats); the library writes only what fits.
    pub struct_size: usize,
    /// Coarse edges that carry the seal (one per odd vertex).
    pub edges_sealed: usize,
    /// Edges that needed more than the first placement to verify after rounding.
    pub edges_resealed: usize,
    /// Edges that carry phi (three-primitive mode).
    pub edges_with_phi: usize,
    /// Connected components whose decomposition came from the tie rule.
    pub tie_broken_components: usize,
    /// Largest vertex displacement, divided by the input's bounding-box diagonal.
    pub max_displacement: f64,
    /// Root mean square vertex displacement over the diagonal.
    pub rms_displacement: f64,
    /// Mean vertex displacement over the diagonal.
    pub mean_displacement: f64,
    /// The input's bounding-box diagonal.
    pub diagonal: f64,
    /// D_theta actually used, in degrees.
    pub step_theta_deg: f64,
    /// D_r actually used.
    pub step_r: f64,
    /// D_phi actually used, in degrees.
    pub step_phi_deg: f64,
    /// Precision the output positions are exactly representable in (MESHSEAL_PRECISION_*).
    pub precision: i32,
    /// Number of primitives carrying the symbol (MESHSEAL_PRIMITIVES_*).
    pub primitives: i32,
    /// Translation budget sealed for, in bounding-box diagonals (keyed scheme):
    /// a copy moved by a similarity that keeps it within its sealed distance
    /// from the origin plus this many diagonals stays decidable.
    pub translation_budget: f64,
    /// Side of a keyed cell, in units of an edge's local length (keyed scheme;
    /// the same value as step_r).
    pub cell_size: f64,
    /// Estimated sensitivity, over the bounding-box diagonal (keyed scheme):
    /// the amplitude of uniform noise per coordinate that the cells alone
    /// flag on 97% of the noised odd vertices. Conservative (descriptor
    /// changes flag more); smaller changes may pass unseen. Infinite where
    /// the symbols are too few for any amplitude to reach 97%; 0 for the
    /// paper scheme.
    pub sensitivity: f64,
    /// The cell level chosen (keyed scheme) or step-ladder level (paper scheme).
    pub step_level: u32,
    /// Edges placed beyond the seal's reach rule (keyed scheme): their
    /// tolerance box grows with the coefficient faster than the rule allows (a
    /// thin coarse triangle, a vertex far out), so the seal searched only the
    /// cells whose box fits, at some cost in distortion. Verification judges
    /// them like every other edge: no weaker check.
    pub edges_reach_limited: usize,
    /// Twin edges (keyed scheme): edges whose shape reads another edge's code
    /// book, so that a keyless copy of one's sealed coefficient into the
    /// other would be valid there. The seal moves their coarse vertices apart
    /// and seals again: edges moved, summed over its rounds.
    pub twin_edges_separated: usize,
    /// Twin edges left in the sealed mesh after the last round: between
    /// them such copies pass verification (SECURITY.md: dense, nearly regular
    /// meshes keep many). 0 where none are left.
    pub twin_edges_left: usize,
}

/// sizeof(meshseal_seal_stats) of version 0.1 (up to `primitives`): the
/// smallest struct_size accepted.
pub(crate) const STATS_V1: usize = std::mem::offset_of!(meshseal_seal_stats, translation_budget);

impl From<&SealStats> for meshseal_seal_stats {
    fn from(s: &SealStats) -> Self {
        meshseal_seal_stats {
            struct_size: std::mem::size_of::<meshseal_seal_stats>(),
            edges_sealed: s.edges_sealed,
            edges_resealed: s.edges_resealed,
            edges_with_phi: s.edges_with_phi,
            tie_broken_components: s.tie_broken_components,
            max_displacement: s.max_displacement,
            rms_displacement: s.rms_displacement,
            mean_displacement: s.mean_displacement,
            diagonal: s.diagonal,
            step_theta_deg: s.steps.theta_deg,
            step_r: s.steps.r,
            step_phi_deg: s.steps.phi_deg,
            precision: precision_code(s.precision),
            primitives: primitives_code(s.primitives),
            translation_budget: s.translation_budget,
            cell_size: s.cell_size,
            sensitivity: s.sensitivity,
            step_level: s.step_level,
            edges_reach_limited: s.edges_reach_limited,
            twin_edges_separated: s.twin_edges_separated,
            twin_edges_left: s.twin_edges_left,
        }
    }
}

/// A progress callback: @p fraction is the share of the call done, in [0, 1],
/// never decreasing; @p user is the pointer given with the callback. Return 0 to
/// continue, non-zero to cancel: the call then returns ::MESHSEAL_E_CANCELLED and
/// changes nothing. It is called on the calling thread only (never on the worker
/// threads of meshseal_params_set_threads()), at most 100 times per call (once per
/// whole percent crossed), the last time with exactly 1.0 when the work is done
/// (whose return value is ignored). It must return normally: no longjmp, no C++
/// exception through the library; and it must not call meshseal functions on the
/// mesh being sealed.
pub type meshseal_progress_fn =
    Option<unsafe extern "C" fn(fraction: f32, user: *mut c_void) -> i32>;

/// The Rust callback of a C one.
fn callback(
    progress: unsafe extern "C" fn(f32, *mut c_void) -> i32,
    user: *mut c_void,
) -> impl FnMut(f32) -> bool {
    // SAFETY: the caller promised a valid function and user pointer for the call.
    move |f| unsafe { progress(f, user) } == 0
}

/// Seal a mesh in place: move its odd vertices so that every coarse edge
/// carries the key-dependent watermark. Connectivity and vertex order are
/// unchanged; read the new positions with meshseal_mesh_positions_f32() / _f64().
///
/// @param mesh   a live mesh handle, modified in place. Not NULL. It must not be used by any
///               other thread during the call. On error it is left unchanged.
/// @param keys   a live key-set handle. Not NULL. May be shared with other threads.
/// @param params a live parameter-set handle, or NULL for the calibrated defaults. May be
///               shared with other threads (not while one of them calls a setter).
/// @param stats  if not NULL, receives the statistics of the seal (caller-owned struct whose
///               struct_size the caller set; checked before any work).
/// @return ::MESHSEAL_OK; the topological
///         errors (::MESHSEAL_E_NON_MANIFOLD_EDGE, ::MESHSEAL_E_NON_MANIFOLD_VERTEX,
///         ::MESHSEAL_E_INCONSISTENT_ORIENTATION, ::MESHSEAL_E_DUPLICATE_FACE); the decomposition errors
///         (::MESHSEAL_E_NOT_SEMI_REGULAR, ::MESHSEAL_E_AMBIGUOUS_DECOMPOSITION,
///         ::MESHSEAL_E_ZERO_LENGTH_COARSE_EDGE); ::MESHSEAL_E_INVALID_PARAMETER; ::MESHSEAL_E_SEAL_FAILED;
///         ::MESHSEAL_E_INVALID_ARGUMENT (stats->struct_size not set). meshseal_mesh_analyze()
///         tells beforehand whether a mesh can be sealed.
#[no_mangle]
pub unsafe extern "C" fn meshseal_seal(
    mesh: *mut meshseal_mesh,
    keys: *const meshseal_keys,
    params: *const meshseal_params,
    stats: *mut meshseal_seal_stats,
) -> i32 {
    meshseal_seal_with_progress(mesh, keys, params, stats, None, std::ptr::null_mut())
}

/// meshseal_seal(), reporting progress to @p progress and stoppable by it.
///
/// @param mesh, keys, params, stats as for meshseal_seal().
/// @param progress the callback (see ::meshseal_progress_fn), or NULL for none (then this
///                 is meshseal_seal()).
/// @param user     passed to every call of @p progress; may be NULL. Not used otherwise.
/// @return what meshseal_seal() returns, or ::MESHSEAL_E_CANCELLED when @p progress
///         returned non-zero: the mesh is then bit-identical to what it was before the
///         call and @p stats is not written.
#[no_mangle]
pub unsafe extern "C" fn meshseal_seal_with_progress(
    mesh: *mut meshseal_mesh,
    keys: *const meshseal_keys,
    params: *const meshseal_params,
    stats: *mut meshseal_seal_stats,
    progress: meshseal_progress_fn,
    user: *mut c_void,
) -> i32 {
    guard(|| {
        if !stats.is_null() {
            struct_size(stats, STATS_V1, "stats")?;
        }
        let k = handle::get(keys)?;
        let p = params_or_default(params)?;
        let m = handle::get_mut(mesh)?;
        let options = crate::SealOptions::default();
        let s = match progress {
            None => crate::seal(&mut m.inner, &k.inner, &p)?,
            Some(f) => crate::seal_with_progress(
                &mut m.inner,
                &k.inner,
                &p,
                &options,
                &mut callback(f, user),
            )?,
        };
        if !stats.is_null() {
            write_sized(stats, STATS_V1, "stats", meshseal_seal_stats::from(&s))?;
        }
        Ok(())
    })
}

/// Verify a mesh blindly (no original needed) and create a report of which
/// vertices and coarse edges are valid, and of the tampered regions.
///
/// What the result means for authenticity:
/// - **Any return other than ::MESHSEAL_OK is not authentic.** No report is
///   made then (@p out is NULL): the input cannot be a mesh the seal could
///   be on, or the call itself is wrong. Treat the mesh as unverified.
/// - ::MESHSEAL_OK with a report: read the verdict in the summary
///   (meshseal_report_get_summary()). Only ::MESHSEAL_VERDICT_AUTHENTIC is
///   authentic (every coarse edge decided valid, the seal's identity and the
///   structure it recorded found; meshseal_report_authentic() is then true).
///   ::MESHSEAL_VERDICT_TAMPERED: some coarse edge is invalid, or the
///   subdivision connectivity is broken somewhere (a flipped edge, deleted or
///   added faces, a hole, a remeshed or stitched-in patch: located as regions
///   whose damage is a MESHSEAL_DAMAGE_* code other than NONE), or the
///   structure the seal recorded changed; the regions and the per-vertex
///   states (meshseal_report_vertex_states()) say where.
///   ::MESHSEAL_VERDICT_INDETERMINATE: nothing invalid, but some edge is
///   undecidable (the stored precision cannot carry the seal there): not
///   authentic, no tampering shown.
/// - likely_wrong_key in the summary: most edges fail with no spatial
///   structure, as with another key or other settings; the regions then say
///   nothing about where the mesh was changed.
/// - settings_mismatch in the summary (MESHSEAL_SETTINGS_*): @p params are
///   not the settings the mesh was sealed with; the verifier found the seal's
///   by trying the others, and the report is the seal's own check (never a
///   weaker one) or not authentic. meshseal_report_reason() has the sentence.
///
/// A mesh that can be built and is a consistently oriented manifold triangle
/// mesh always gets a report: connectivity that is not semi-regular is
/// tampering, located, not an error.
///
/// @param mesh   a live mesh handle. Not NULL. Only read: several threads may verify the
///               same mesh at once, but not while one seals it.
/// @param keys   a live key-set handle (the sealer's secret). Not NULL.
/// @param params a live parameter-set handle with the sealer's values, or NULL for the calibrated defaults.
/// @param out    receives the new report (caller frees it with meshseal_report_free()), or NULL
///               on error. Not NULL.
/// @return ::MESHSEAL_OK and a report, whatever the verdict; otherwise no report, and the mesh
///         is not authentic: the topological errors (::MESHSEAL_E_NON_MANIFOLD_EDGE,
///         ::MESHSEAL_E_NON_MANIFOLD_VERTEX, ::MESHSEAL_E_INCONSISTENT_ORIENTATION,
///         ::MESHSEAL_E_DUPLICATE_FACE); ::MESHSEAL_E_INVALID_PARAMETER; the common argument
///         errors (::MESHSEAL_E_NULL_POINTER, ::MESHSEAL_E_INVALID_HANDLE); ::MESHSEAL_E_PANIC.
#[no_mangle]
pub unsafe extern "C" fn meshseal_verify(
    mesh: *const meshseal_mesh,
    keys: *const meshseal_keys,
    params: *const meshseal_params,
    out: *mut *mut meshseal_report,
) -> i32 {
    meshseal_verify_with_progress(mesh, keys, params, out, None, std::ptr::null_mut())
}

/// meshseal_verify(), reporting progress to @p progress and stoppable by it.
///
/// @param mesh, keys, params, out as for meshseal_verify().
/// @param progress the callback (see ::meshseal_progress_fn), or NULL for none (then this
///                 is meshseal_verify()).
/// @param user     passed to every call of @p progress; may be NULL. Not used otherwise.
/// @return what meshseal_verify() returns, or ::MESHSEAL_E_CANCELLED when @p progress
///         returned non-zero: @p *out is then NULL. A cancelled verification says nothing
///         about authenticity (it is not a verdict).
#[no_mangle]
pub unsafe extern "C" fn meshseal_verify_with_progress(
    mesh: *const meshseal_mesh,
    keys: *const meshseal_keys,
    params: *const meshseal_params,
    out: *mut *mut meshseal_report,
    progress: meshseal_progress_fn,
    user: *mut c_void,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(std::ptr::null_mut());
        let m = handle::get(mesh)?;
        let k = handle::get(keys)?;
        let p = params_or_default(params)?;
        let report = match progress {
            None => crate::verify(&m.inner, &k.inner, &p)?,
            Some(f) => crate::verify_with_progress(&m.inner, &k.inner, &p, &mut callback(f, user))?,
        };
        out.write(into_raw(wrap_report(report)));
        Ok(())
    })
}
