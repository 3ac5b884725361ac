//! The verification-report handle.

use super::buf::{copy_out, out_ptr, output, write_sized};
use super::error::{guard, guard_keep};
use super::handle::{self, handle};
use super::mesh::precision_code;
use super::params::primitives_code;
use super::MESHSEAL_PRECISION_UNKNOWN;
use crate::error::{Error, Result};
use crate::params::Primitives;
use crate::report::{Region, Report, SettingsMismatch, StructureChange};
use crate::subdivision::DamageReason;

/// The result of meshseal_verify(), owned by the library (opaque). Immutable:
/// may be read from several threads at once. Free it with meshseal_report_free().
pub struct meshseal_report {
    tag: u64,
    pub(crate) inner: Report,
}
const MAGIC: u64 = 0x7265_706f_5f72_7074; // "repo_rpt"
handle!(meshseal_report, MAGIC, "report");

pub(crate) fn wrap_report(inner: Report) -> meshseal_report {
    meshseal_report { tag: MAGIC, inner }
}

/// Counts of a report (a plain struct the caller owns). Set @p struct_size to
/// sizeof(meshseal_report_summary) before passing it to meshseal_report_get_summary().
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct meshseal_report_summary {
    /// Set by the caller to sizeof(meshseal_report_summary); the library writes only what fits.
    pub struct_size: usize,
    /// True when every vertex is valid.
    pub authentic: bool,
    /// Storage precision the tolerance assumed (MESHSEAL_PRECISION_*).
    pub precision: i32,
    /// Number of primitives checked (MESHSEAL_PRIMITIVES_*).
    pub primitives: i32,
    /// Vertices of the verified mesh.
    pub vertex_count: usize,
    /// Vertices flagged invalid.
    pub invalid_vertex_count: usize,
    /// Coarse edges (one per odd vertex).
    pub coarse_edge_count: usize,
    /// Coarse edges flagged invalid.
    pub invalid_edge_count: usize,
    /// Edges that were valid only thanks to the precision tolerance.
    pub edges_needing_tolerance: usize,
    /// Edges whose phi was skipped (three-primitive mode).
    pub edges_without_phi: usize,
    /// Connected regions of invalid vertices.
    pub region_count: usize,
    // --- 0.2: the three verdicts, the seal's identity ---
    /// MESHSEAL_VERDICT_AUTHENTIC (every coarse edge decided valid),
    /// MESHSEAL_VERDICT_TAMPERED (some edge invalid, or the structure the seal
    /// recorded changed) or MESHSEAL_VERDICT_INDETERMINATE (nothing invalid,
    /// some edge undecidable: the stored precision cannot carry the seal there).
    /// Only AUTHENTIC means authentic.
    pub verdict: i32,
    /// Coarse edges whose tolerance could not decide them.
    pub undecidable_edge_count: usize,
    /// Most edges fail with no spatial structure: not sealed with this key, or other settings.
    pub likely_wrong_key: bool,
    /// A payload was sealed but could not be recovered intact.
    pub payload_damaged: bool,
    /// The seal's identity was recovered (keyed scheme, not anonymous).
    pub has_identity: bool,
    /// The seal's identity (0 when has_identity is false).
    pub identity: u64,
    /// Bytes of the recovered payload (0 when none); see meshseal_report_payload().
    pub payload_len: usize,
    // --- 0.2 too: the settings the seal was made with ---
    /// ::MESHSEAL_SETTINGS_MATCH, or a MESHSEAL_SETTINGS_SEALED_* code: the
    /// parameters given to meshseal_verify() are not the ones the mesh was
    /// sealed with, which the verifier found by trying the others (the
    /// sentence is in meshseal_report_reason()). A mismatch never makes the
    /// check weaker: the report is the seal's own check, or not authentic.
    pub settings_mismatch: i32,
    // --- 0.2 too: what the seal recorded about itself, read back ---
    /// Coarse edges read in two frames (their two coarse triangles have equal
    /// areas within the error bound): a symmetric configuration where a mirror
    /// of c cannot be told from c (keyed scheme).
    pub symmetric_edge_count: usize,
    /// The precision the mesh was sealed for (MESHSEAL_PRECISION_*), from the
    /// seal's recovered header; ::MESHSEAL_PRECISION_UNKNOWN when none was
    /// recovered (an anonymous seal, the paper scheme, a wrong key).
    pub sealed_precision: i32,
    /// Structure changes against what the seal recorded (MESHSEAL_STRUCTURE_*
    /// bits; 0 when none, or when no record was recovered). Any bit makes the
    /// report not authentic: ::MESHSEAL_VERDICT_TAMPERED, or
    /// ::MESHSEAL_VERDICT_INDETERMINATE where some edge is also undecidable.
    pub structure_changes: u32,
    /// Seal identities seen in the mesh, the recovered one first: see
    /// meshseal_report_provenance() (0 when no identity was recovered).
    pub provenance_count: usize,
}

/// One tampered region (a plain struct the caller owns). Set @p struct_size to
/// sizeof(meshseal_region) before passing it to meshseal_report_region().
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct meshseal_region {
    /// Set by the caller to sizeof(meshseal_region); the library writes only what fits.
    pub struct_size: usize,
    /// Number of (invalid) vertices in the region; see meshseal_report_region_vertices().
    pub vertex_count: usize,
    /// Lower corner of the region's axis-aligned bounding box.
    pub bbox_min: [f64; 3],
    /// Upper corner of the region's axis-aligned bounding box.
    pub bbox_max: [f64; 3],
    // --- 0.2: connectivity damage ---
    /// ::MESHSEAL_DAMAGE_NONE (a region of invalid or undecidable coarse edges:
    /// the positions were changed), or a MESHSEAL_DAMAGE_* code: the region
    /// holds vertices whose subdivision connectivity is broken (faces missing,
    /// an irregular patch, a local connectivity change, a zero-length coarse
    /// edge). Either way the region is tampered.
    pub damage: i32,
    // --- 0.2 too ---
    /// True when no vertex of the region is invalid, only undecidable (the
    /// stored precision cannot carry the seal there): not authentic, no
    /// tampering shown there.
    pub undecidable: bool,
}

/// sizeof(meshseal_report_summary) and sizeof(meshseal_region) of version 0.1: the
/// smallest struct_size accepted. Freeze these numbers when a field is added.
pub(crate) const SUMMARY_V1: usize = std::mem::offset_of!(meshseal_report_summary, verdict);
pub(crate) const REGION_V1: usize = std::mem::offset_of!(meshseal_region, damage);

/// The verifier's parameters are the seal's (or no other settings explain the mesh better).
pub const MESHSEAL_SETTINGS_MATCH: i32 = 0;
/// Sealed with the keyed scheme, verified with the paper preset: judged with the keyed scheme.
pub const MESHSEAL_SETTINGS_SEALED_KEYED: i32 = 1;
/// Sealed with the paper preset (two primitives), verified with the keyed scheme: not
/// authentic (the paper's code book is forgeable, so the keyed verifier never accepts it).
pub const MESHSEAL_SETTINGS_SEALED_PAPER_TWO: i32 = 2;
/// Sealed with the paper preset (three primitives), verified with the keyed scheme: not authentic.
pub const MESHSEAL_SETTINGS_SEALED_PAPER_THREE: i32 = 3;
/// Keyed scheme sealed with the calibrated symbols and descriptor cells, verified with other
/// values: judged with the calibrated ones.
pub const MESHSEAL_SETTINGS_SEALED_KEYED_DEFAULTS: i32 = 4;
/// Paper scheme sealed with three primitives, verified with two: judged with three.
pub const MESHSEAL_SETTINGS_SEALED_THREE_PRIMITIVES: i32 = 5;
/// Paper scheme sealed with two primitives, verified with three: not authentic (the seal
/// cannot carry the check asked for).
pub const MESHSEAL_SETTINGS_SEALED_TWO_PRIMITIVES: i32 = 6;

/// The region's subdivision connectivity is intact: its positions were changed.
pub const MESHSEAL_DAMAGE_NONE: i32 = 0;
/// Faces are missing (a hole, a deleted face).
pub const MESHSEAL_DAMAGE_FACES_MISSING: i32 = 1;
/// A patch whose connectivity is not 1-to-4 (remeshed, or stitched in from elsewhere).
pub const MESHSEAL_DAMAGE_IRREGULAR_PATCH: i32 = 2;
/// A local change of connectivity (a flipped edge, a split or a collapse).
pub const MESHSEAL_DAMAGE_CONNECTIVITY_CHANGED: i32 = 3;
/// A coarse edge of zero length (its two even vertices coincide): it cannot be judged.
pub const MESHSEAL_DAMAGE_DEGENERATE_EDGE: i32 = 4;

fn settings_code(m: Option<SettingsMismatch>) -> i32 {
    match m {
        None => MESHSEAL_SETTINGS_MATCH,
        Some(SettingsMismatch::SealedKeyed) => MESHSEAL_SETTINGS_SEALED_KEYED,
        Some(SettingsMismatch::SealedPaper(Primitives::Two)) => MESHSEAL_SETTINGS_SEALED_PAPER_TWO,
        Some(SettingsMismatch::SealedPaper(Primitives::Three)) => {
            MESHSEAL_SETTINGS_SEALED_PAPER_THREE
        }
        Some(SettingsMismatch::SealedKeyedDefaults) => MESHSEAL_SETTINGS_SEALED_KEYED_DEFAULTS,
        Some(SettingsMismatch::SealedThreePrimitives) => MESHSEAL_SETTINGS_SEALED_THREE_PRIMITIVES,
        Some(SettingsMismatch::SealedTwoPrimitives) => MESHSEAL_SETTINGS_SEALED_TWO_PRIMITIVES,
    }
}

fn damage_code(d: Option<DamageReason>) -> i32 {
    match d {
        None => MESHSEAL_DAMAGE_NONE,
        Some(DamageReason::FacesMissing) => MESHSEAL_DAMAGE_FACES_MISSING,
        Some(DamageReason::IrregularPatch) => MESHSEAL_DAMAGE_IRREGULAR_PATCH,
        Some(DamageReason::ConnectivityChanged) => MESHSEAL_DAMAGE_CONNECTIVITY_CHANGED,
        Some(DamageReason::DegenerateEdge) => MESHSEAL_DAMAGE_DEGENERATE_EDGE,
    }
}

unsafe fn with<'a>(report: *const meshseal_report) -> Result<&'a Report> {
    Ok(&handle::get(report)?.inner)
}

fn region(r: &Report, index: usize) -> Result<&Region> {
    r.regions.get(index).ok_or_else(|| {
        Error::InvalidArgument(format!(
            "region index {index}, but the report has {} regions",
            r.regions.len()
        ))
    })
}

fn structure_bit(c: StructureChange) -> u32 {
    match c {
        StructureChange::ComponentsRemoved => MESHSEAL_STRUCTURE_COMPONENTS_REMOVED,
        StructureChange::ComponentsAdded => MESHSEAL_STRUCTURE_COMPONENTS_ADDED,
        StructureChange::ComponentsDuplicated => MESHSEAL_STRUCTURE_COMPONENTS_DUPLICATED,
        StructureChange::EdgesChanged => MESHSEAL_STRUCTURE_EDGES_CHANGED,
        StructureChange::ComponentsReplaced => MESHSEAL_STRUCTURE_COMPONENTS_REPLACED,
    }
}

/// Fewer connected components than sealed (a part deleted).
pub const MESHSEAL_STRUCTURE_COMPONENTS_REMOVED: u32 = 1;
/// More components than sealed, some of which do not carry the seal (a part
/// added: unsealed, or sealed under another identity).
pub const MESHSEAL_STRUCTURE_COMPONENTS_ADDED: u32 = 2;
/// More components carry the seal than it recorded (a part duplicated).
pub const MESHSEAL_STRUCTURE_COMPONENTS_DUPLICATED: u32 = 4;
/// As many components, but another number of coarse edges (faces deleted or
/// added, or a part deleted and another of another size duplicated).
pub const MESHSEAL_STRUCTURE_EDGES_CHANGED: u32 = 8;
/// As many components and coarse edges, but other parts than sealed (coarse
/// edges moved from one part to another, or a part deleted and another of the
/// same size duplicated).
pub const MESHSEAL_STRUCTURE_COMPONENTS_REPLACED: u32 = 16;

/// One seal identity seen in the verified mesh (keyed scheme) and how many
/// coarse edges are valid under it: the provenance of a collage's parts.
/// Index 0 is the recovered seal (its valid edges); the others are other
/// seals of the same key found among the invalid edges.
///
/// @param report   a live report handle. Not NULL.
/// @param index    below provenance_count of the summary.
/// @param identity receives the seal's identity. Not NULL.
/// @param edges    receives the number of coarse edges valid under it. Not NULL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_INVALID_ARGUMENT (index out of range; nothing written).
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_provenance(
    report: *const meshseal_report,
    index: usize,
    identity: *mut u64,
    edges: *mut usize,
) -> i32 {
    guard(|| {
        out_ptr(identity, "identity")?;
        out_ptr(edges, "edges")?;
        let r = with(report)?;
        let p = r.provenance.get(index).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "provenance index {index}, but the report has {} identities",
                r.provenance.len()
            ))
        })?;
        identity.write(p.identity);
        edges.write(p.edges);
        Ok(())
    })
}

/// Free a report. NULL is a no-op.
///
/// @param report a handle from meshseal_verify(), or NULL.
/// @return ::MESHSEAL_OK (also for NULL), ::MESHSEAL_E_INVALID_HANDLE if @p report is not a live
///         report handle; nothing is freed then.
/// @note A successful free leaves the last error alone.
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_free(report: *mut meshseal_report) -> i32 {
    guard_keep(|| handle::free(report))
}

/// Whether the mesh is authentic (every vertex valid).
///
/// @param report a live report handle. Not NULL.
/// @param out    receives true or false. Not NULL.
/// @return ::MESHSEAL_OK (or a common argument error, see Conventions).
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_authentic(
    report: *const meshseal_report,
    out: *mut bool,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(with(report)?.authentic);
        Ok(())
    })
}

/// All counts of a report at once.
///
/// @param report a live report handle. Not NULL.
/// @param out    receives the counts; the caller sets @p out->struct_size first. Not NULL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_INVALID_ARGUMENT (struct_size not set).
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_get_summary(
    report: *const meshseal_report,
    out: *mut meshseal_report_summary,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        let r = with(report)?;
        let summary = meshseal_report_summary {
            struct_size: std::mem::size_of::<meshseal_report_summary>(),
            authentic: r.authentic,
            precision: precision_code(r.precision),
            primitives: primitives_code(r.primitives),
            vertex_count: r.vertex_count(),
            invalid_vertex_count: r.invalid_vertex_count(),
            coarse_edge_count: r.coarse_edge_count(),
            invalid_edge_count: r.invalid_edge_count(),
            edges_needing_tolerance: r.edges_needing_tolerance,
            edges_without_phi: r.edges_without_phi,
            region_count: r.regions.len(),
            verdict: match r.verdict {
                crate::Verdict::Authentic => MESHSEAL_VERDICT_AUTHENTIC,
                crate::Verdict::Tampered => MESHSEAL_VERDICT_TAMPERED,
                crate::Verdict::Indeterminate => MESHSEAL_VERDICT_INDETERMINATE,
            },
            undecidable_edge_count: r.undecidable_edges,
            likely_wrong_key: r.likely_wrong_key,
            payload_damaged: r.payload_damaged,
            has_identity: r.identity.is_some(),
            identity: r.identity.unwrap_or(0),
            payload_len: r.payload.as_ref().map_or(0, |p| p.len()),
            settings_mismatch: settings_code(r.settings_mismatch),
            symmetric_edge_count: r.symmetric_edges,
            sealed_precision: r
                .sealed
                .map_or(MESHSEAL_PRECISION_UNKNOWN, |s| precision_code(s.precision)),
            structure_changes: r
                .structure_changes
                .iter()
                .fold(0, |bits, &c| bits | structure_bit(c)),
            provenance_count: r.provenance.len(),
        };
        write_sized(out, SUMMARY_V1, "out", summary)
    })
}

/// Why the report is not authentic, as one sentence, when no single region
/// says it: an indeterminate mesh's precision problem, a structure change
/// against what the seal recorded, a likely wrong key, the settings the mesh
/// was sealed with (see settings_mismatch in the summary). NUL-terminated
/// UTF-8; the empty string when there is none (an authentic report, or one
/// whose regions say it all).
///
/// @param report   a live report handle. Not NULL.
/// @param buf      caller buffer of @p capacity bytes. May be NULL when @p capacity is 0 (a
///                 size query).
/// @param capacity size of @p buf in bytes.
/// @param needed   if not NULL, receives the size needed including the NUL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_BUFFER_TOO_SMALL (nothing written).
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_reason(
    report: *const meshseal_report,
    buf: *mut std::ffi::c_char,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let r = with(report)?;
        let mut text = r.reason.as_deref().unwrap_or("").as_bytes().to_vec();
        text.push(0);
        output(buf.cast::<u8>(), capacity, text.len(), needed, "buf")?.copy_from_slice(&text);
        Ok(())
    })
}

/// Every coarse edge decided valid: authentic.
pub const MESHSEAL_VERDICT_AUTHENTIC: i32 = 0;
/// Some coarse edge decided invalid, or the structure the seal recorded changed.
pub const MESHSEAL_VERDICT_TAMPERED: i32 = 1;
/// No edge invalid but some undecidable: not authentic, no tampering shown.
pub const MESHSEAL_VERDICT_INDETERMINATE: i32 = 2;

/// The recovered payload (the bytes given at seal time). (NULL, 0) is a size
/// query; @p needed (may be NULL) receives the payload length (0 when no
/// payload was sealed or it was damaged: see payload_damaged in the summary).
///
/// @return MESHSEAL_OK, or MESHSEAL_E_BUFFER_TOO_SMALL when @p capacity is short.
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_payload(
    report: *const meshseal_report,
    buf: *mut u8,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let r = with(report)?;
        let p = r.payload.as_deref().unwrap_or(&[]);
        copy_out(buf, capacity, p.len(), needed, "buf", p.iter().copied())
    })
}

/// A vertex (or coarse edge) decided valid.
pub const MESHSEAL_STATE_VALID: u8 = 0;
/// Decided invalid: tampering.
pub const MESHSEAL_STATE_INVALID: u8 = 1;
/// Undecidable: the stored precision cannot carry the seal there (not valid).
pub const MESHSEAL_STATE_UNDECIDABLE: u8 = 2;

/// Per-vertex state, in the mesh's vertex order: ::MESHSEAL_STATE_VALID,
/// ::MESHSEAL_STATE_INVALID or ::MESHSEAL_STATE_UNDECIDABLE. Only a mesh whose
/// every vertex is valid (and whose verdict is AUTHENTIC) is authentic.
///
/// @param report   a live report handle. Not NULL.
/// @param states   caller buffer of @p capacity bytes; receives vertex_count bytes. May be NULL
///                 when @p capacity is 0 (a size query).
/// @param capacity size of @p states.
/// @param needed   if not NULL, receives the summary's vertex_count.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_BUFFER_TOO_SMALL (nothing written).
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_vertex_states(
    report: *const meshseal_report,
    states: *mut u8,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let r = with(report)?;
        copy_out(
            states,
            capacity,
            r.vertex_state.len(),
            needed,
            "states",
            r.vertex_state.iter().map(|s| match s {
                crate::EdgeState::Valid => MESHSEAL_STATE_VALID,
                crate::EdgeState::Invalid => MESHSEAL_STATE_INVALID,
                crate::EdgeState::Undecidable => MESHSEAL_STATE_UNDECIDABLE,
            }),
        )
    })
}

/// Per-vertex validity, in the mesh's vertex order: 1 valid, 0 invalid.
///
/// @param report   a live report handle. Not NULL.
/// @param valid    caller buffer of @p capacity bytes; receives vertex_count bytes. May be NULL
///                 when @p capacity is 0 (a size query).
/// @param capacity size of @p valid.
/// @param needed   if not NULL, receives the summary's vertex_count.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_BUFFER_TOO_SMALL (nothing written).
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_vertex_validity(
    report: *const meshseal_report,
    valid: *mut u8,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let r = with(report)?;
        copy_out(
            valid,
            capacity,
            r.vertex_valid.len(),
            needed,
            "valid",
            r.vertex_valid.iter().map(|&v| u8::from(v)),
        )
    })
}

/// Indices of the invalid vertices, ascending.
///
/// @param report   a live report handle. Not NULL.
/// @param vertices caller buffer of @p capacity indices; receives invalid_vertex_count. May be
///                 NULL when @p capacity is 0 (so an authentic report and an empty vector's
///                 NULL data() are fine).
/// @param capacity size of @p vertices in elements.
/// @param needed   if not NULL, receives the summary's invalid_vertex_count.
/// @return as meshseal_report_vertex_validity().
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_invalid_vertices(
    report: *const meshseal_report,
    vertices: *mut u32,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let r = with(report)?;
        let invalid = r.invalid_vertices();
        output(vertices, capacity, invalid.len(), needed, "vertices")?.copy_from_slice(&invalid);
        Ok(())
    })
}

/// Per-coarse-edge validity, parallel to meshseal_report_edges(): 1 valid, 0 invalid.
///
/// @param report   a live report handle. Not NULL.
/// @param valid    caller buffer of @p capacity bytes; receives coarse_edge_count bytes. May be
///                 NULL when @p capacity is 0.
/// @param capacity size of @p valid.
/// @param needed   if not NULL, receives the summary's coarse_edge_count.
/// @return as meshseal_report_vertex_validity().
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_edge_validity(
    report: *const meshseal_report,
    valid: *mut u8,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let r = with(report)?;
        copy_out(
            valid,
            capacity,
            r.edge_valid.len(),
            needed,
            "valid",
            r.edge_valid.iter().map(|&v| u8::from(v)),
        )
    })
}

/// The coarse edges, sorted by odd vertex: three vertex indices per edge,
/// (a, b, odd), where a and b are the even end points (a -> b follows the
/// winding of the first incident coarse triangle) and odd the vertex inserted on it.
///
/// @param report   a live report handle. Not NULL.
/// @param abo      caller buffer of @p capacity indices; receives 3 * coarse_edge_count. May be
///                 NULL when @p capacity is 0.
/// @param capacity size of @p abo in elements.
/// @param needed   if not NULL, receives 3 * the summary's coarse_edge_count.
/// @return as meshseal_report_vertex_validity().
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_edges(
    report: *const meshseal_report,
    abo: *mut u32,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let r = with(report)?;
        let dst = output(abo, capacity, r.edges.len() * 3, needed, "abo")?;
        for (d, e) in dst.chunks_exact_mut(3).zip(&r.edges) {
            d.copy_from_slice(&[e.a, e.b, e.odd]);
        }
        Ok(())
    })
}

/// Number of tampered regions (connected sets of vertices that are not valid: invalid,
/// undecidable, or whose subdivision connectivity is broken; ordered by their lowest vertex).
///
/// @param report a live report handle. Not NULL.
/// @param out    receives the count. Not NULL.
/// @return ::MESHSEAL_OK (or a common argument error, see Conventions).
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_region_count(
    report: *const meshseal_report,
    out: *mut usize,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(with(report)?.regions.len());
        Ok(())
    })
}

/// Vertex count, bounding box and damage reason (MESHSEAL_DAMAGE_*) of one region.
///
/// @param report a live report handle. Not NULL.
/// @param index  region index, below meshseal_report_region_count().
/// @param out    receives the region; the caller sets @p out->struct_size first. Not NULL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_INVALID_ARGUMENT (index out of range, or
///         struct_size not set).
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_region(
    report: *const meshseal_report,
    index: usize,
    out: *mut meshseal_region,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        let g = region(with(report)?, index)?;
        let region = meshseal_region {
            struct_size: std::mem::size_of::<meshseal_region>(),
            vertex_count: g.vertices.len(),
            bbox_min: g.bbox_min,
            bbox_max: g.bbox_max,
            damage: damage_code(g.damage),
            undecidable: g.undecidable,
        };
        write_sized(out, REGION_V1, "out", region)
    })
}

/// The vertices of one region, ascending.
///
/// @param report   a live report handle. Not NULL.
/// @param index    region index, below meshseal_report_region_count().
/// @param vertices caller buffer of @p capacity indices; receives the region's vertex_count. May
///                 be NULL when @p capacity is 0.
/// @param capacity size of @p vertices in elements.
/// @param needed   if not NULL, receives the region's vertex_count.
/// @return ::MESHSEAL_OK, ::MESHSEAL_E_INVALID_ARGUMENT (index out of range; @p needed is then
///         not written), ::MESHSEAL_E_BUFFER_TOO_SMALL (nothing written).
#[no_mangle]
pub unsafe extern "C" fn meshseal_report_region_vertices(
    report: *const meshseal_report,
    index: usize,
    vertices: *mut u32,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let g = region(with(report)?, index)?;
        output(vertices, capacity, g.vertices.len(), needed, "vertices")?
            .copy_from_slice(&g.vertices);
        Ok(())
    })
}
