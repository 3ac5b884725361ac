//! Sealing and verification.

use super::buf::{out_ptr, struct_size, write_sized};
use super::error::guard;
use super::handle::{self, into_raw};
use super::keys::meshseal_keys;
use super::mesh::{meshseal_mesh, precision_code};
use super::params::{meshseal_params, params_or_default, primitives_code};
use super::report::{meshseal_report, wrap_report};
use crate::report::SealStats;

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
    /// Estimated sensitivity, over the bounding-box diagonal: the patch-noise
    /// amplitude that moves a typical coefficient out of its cell (keyed
    /// scheme). Smaller changes may pass unseen.
    pub sensitivity: f64,
    /// The cell level chosen (keyed scheme) or step-ladder level (paper scheme).
    pub step_level: u32,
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
        }
    }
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
    guard(|| {
        if !stats.is_null() {
            struct_size(stats, STATS_V1, "stats")?;
        }
        let k = handle::get(keys)?;
        let p = params_or_default(params)?;
        let m = handle::get_mut(mesh)?;
        let s = crate::seal(&mut m.inner, &k.inner, &p)?;
        if !stats.is_null() {
            write_sized(stats, STATS_V1, "stats", meshseal_seal_stats::from(&s))?;
        }
        Ok(())
    })
}

/// Verify a mesh blindly (no original needed) and create a report of which
/// vertices and coarse edges are valid, and of the tampered regions.
///
/// @param mesh   a live mesh handle. Not NULL. Only read: several threads may verify the
///               same mesh at once, but not while one seals it.
/// @param keys   a live key-set handle (the sealer's secret). Not NULL.
/// @param params a live parameter-set handle with the sealer's values, or NULL for the calibrated defaults.
/// @param out    receives the new report (caller frees it with meshseal_report_free()), or NULL
///               on error. Not NULL.
/// @return ::MESHSEAL_OK (whether or not the mesh is authentic: see meshseal_report_authentic());
///         the topological and decomposition
///         errors listed for meshseal_seal(); ::MESHSEAL_E_INVALID_PARAMETER.
#[no_mangle]
pub unsafe extern "C" fn meshseal_verify(
    mesh: *const meshseal_mesh,
    keys: *const meshseal_keys,
    params: *const meshseal_params,
    out: *mut *mut meshseal_report,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(std::ptr::null_mut());
        let m = handle::get(mesh)?;
        let k = handle::get(keys)?;
        let p = params_or_default(params)?;
        let report = crate::verify(&m.inner, &k.inner, &p)?;
        out.write(into_raw(wrap_report(report)));
        Ok(())
    })
}
