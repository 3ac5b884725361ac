//! The mesh handle.

use super::buf::{copy_out, elements, input, out_ptr, output, write_sized};
use super::error::{guard, guard_keep};
use super::handle::{self, handle, into_raw};
use super::{MESHSEAL_PRECISION_DIGITS_BASE, MESHSEAL_PRECISION_F32, MESHSEAL_PRECISION_F64};
use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::params::Precision;
use std::ffi::c_char;

/// An indexed triangle mesh owned by the library (opaque).
///
/// Created by meshseal_mesh_new_f32(), meshseal_mesh_new_f64(), their _strided
/// variants or meshseal_mesh_clone(); freed with meshseal_mesh_free().
/// Not thread-safe: do not use one mesh handle from two threads at once
/// (read-only calls such as meshseal_verify() may run concurrently with each
/// other, but not with meshseal_seal() on the same handle).
pub struct meshseal_mesh {
    tag: u64,
    pub(crate) inner: Mesh,
}
const MAGIC: u64 = 0x6d65_7368_5f6d_7368; // "mesh_msh"
handle!(meshseal_mesh, MAGIC, "mesh");

pub(crate) fn precision_code(p: Precision) -> i32 {
    match p {
        Precision::F32 => MESHSEAL_PRECISION_F32,
        Precision::F64 => MESHSEAL_PRECISION_F64,
        Precision::Digits(n) => MESHSEAL_PRECISION_DIGITS_BASE + n as i32,
    }
}

/// A coordinate type of the C API (float or double).
pub(crate) trait Coord: Copy + Default {
    /// Bytes of one x, y, z triple.
    const TRIPLE: usize = 3 * std::mem::size_of::<Self>();
    fn from_f64(x: f64) -> Self;
    fn build(xyz: &[Self], indices: &[u32]) -> crate::Result<Mesh>;
}
impl Coord for f32 {
    fn from_f64(x: f64) -> f32 {
        x as f32
    }
    fn build(xyz: &[f32], indices: &[u32]) -> crate::Result<Mesh> {
        Mesh::from_flat_f32(xyz, indices)
    }
}
impl Coord for f64 {
    fn from_f64(x: f64) -> f64 {
        x
    }
    fn build(xyz: &[f64], indices: &[u32]) -> crate::Result<Mesh> {
        Mesh::from_flat_f64(xyz, indices)
    }
}

/// Bytes spanned by `count` triples `stride` bytes apart: (count - 1) * stride + TRIPLE,
/// rejecting a stride below TRIPLE and sizes beyond `isize::MAX`.
fn strided_span<T: Coord>(count: usize, stride: usize) -> Result<usize> {
    if stride < T::TRIPLE {
        return Err(Error::InvalidArgument(format!(
            "stride {stride} is below the {} bytes of one x, y, z triple",
            T::TRIPLE
        )));
    }
    match count {
        0 => Ok(0),
        n => (n - 1)
            .checked_mul(stride)
            .and_then(|b| b.checked_add(T::TRIPLE))
            .filter(|&b| b <= isize::MAX as usize)
            .ok_or_else(|| {
                Error::TooLarge(format!(
                    "{n} vertices {stride} bytes apart overflow the address space"
                ))
            }),
    }
}

/// Where the positions of a new mesh come from.
#[derive(Clone, Copy)]
enum Source<T> {
    /// 3 * vertex_count packed, aligned coordinates.
    Packed(*const T),
    /// One x, y, z triple every `stride` bytes, any alignment.
    Strided(*const T, usize),
}

unsafe fn new_mesh<T: Coord>(
    src: Source<T>,
    vertex_count: usize,
    indices: *const u32,
    face_count: usize,
    out: *mut *mut meshseal_mesh,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(std::ptr::null_mut());
        let (Source::Packed(xyz) | Source::Strided(xyz, _)) = src;
        if xyz.is_null() {
            return Err(Error::NullPointer("xyz"));
        }
        if indices.is_null() {
            return Err(Error::NullPointer("indices"));
        }
        if vertex_count == 0 || face_count == 0 {
            return Err(Error::EmptyMesh);
        }
        let nc = elements::<T>(vertex_count, 3, "vertices")?;
        let ni = elements::<u32>(face_count, 3, "triangles")?;
        let gathered;
        let coords: &[T] = match src {
            Source::Packed(xyz) => input(xyz, nc, "xyz")?,
            Source::Strided(xyz, stride) => {
                strided_span::<T>(vertex_count, stride)?;
                let base = xyz.cast::<u8>();
                gathered = (0..nc)
                    .map(|c| {
                        let at = (c / 3) * stride + (c % 3) * std::mem::size_of::<T>();
                        base.add(at).cast::<T>().read_unaligned()
                    })
                    .collect::<Vec<T>>();
                &gathered
            }
        };
        let mesh = T::build(coords, input(indices, ni, "indices")?)?;
        out.write(into_raw(meshseal_mesh {
            tag: MAGIC,
            inner: mesh,
        }));
        Ok(())
    })
}

/// Create a mesh from float32 positions (copied in). The mesh's precision is
/// ::MESHSEAL_PRECISION_F32.
///
/// @param xyz          interleaved x, y, z of @p vertex_count vertices (3 * @p vertex_count floats). Not NULL.
/// @param vertex_count number of vertices (> 0).
/// @param indices      3 * @p face_count vertex indices (0-based), counter-clockwise seen from outside. Not NULL.
/// @param face_count   number of triangles (> 0).
/// @param out          receives the new handle, or NULL on error. Not NULL. The caller owns the
///                     handle and frees it with meshseal_mesh_free().
/// @return ::MESHSEAL_OK, ::MESHSEAL_E_EMPTY_MESH, ::MESHSEAL_E_TOO_LARGE (3 * count overflows),
///         ::MESHSEAL_E_NON_FINITE_COORDINATE, ::MESHSEAL_E_INDEX_OUT_OF_RANGE,
///         ::MESHSEAL_E_DEGENERATE_FACE, ::MESHSEAL_E_UNREFERENCED_VERTEX (the message names
///         the vertex or triangle). Topological checks (manifoldness, semi-regularity) happen
///         in meshseal_seal(), meshseal_verify() and meshseal_mesh_analyze().
/// @note Thread-safe; the buffers are only read during the call.
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_new_f32(
    xyz: *const f32,
    vertex_count: usize,
    indices: *const u32,
    face_count: usize,
    out: *mut *mut meshseal_mesh,
) -> i32 {
    new_mesh(Source::Packed(xyz), vertex_count, indices, face_count, out)
}

/// Create a mesh from float64 positions (copied in). The mesh's precision is
/// ::MESHSEAL_PRECISION_F64. Same contract as meshseal_mesh_new_f32().
///
/// @param xyz          interleaved x, y, z (3 * @p vertex_count doubles). Not NULL.
/// @param vertex_count number of vertices (> 0).
/// @param indices      3 * @p face_count vertex indices (0-based). Not NULL.
/// @param face_count   number of triangles (> 0).
/// @param out          receives the new handle (caller frees it with meshseal_mesh_free()), or NULL on error. Not NULL.
/// @return as meshseal_mesh_new_f32().
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_new_f64(
    xyz: *const f64,
    vertex_count: usize,
    indices: *const u32,
    face_count: usize,
    out: *mut *mut meshseal_mesh,
) -> i32 {
    new_mesh(Source::Packed(xyz), vertex_count, indices, face_count, out)
}

/// Create a mesh from float32 positions inside an interleaved vertex buffer
/// (meshoptimizer's `vertex_positions_stride`): vertex i's x, y, z are the three
/// floats at byte offset i * @p stride from @p xyz. No alignment is required.
/// The mesh's precision is ::MESHSEAL_PRECISION_F32.
///
/// @param xyz          the first vertex's x. Not NULL. The buffer spans
///                     (@p vertex_count - 1) * @p stride + 12 bytes, only read during the call.
/// @param vertex_count number of vertices (> 0).
/// @param stride       bytes from one vertex to the next, at least 12.
/// @param indices      3 * @p face_count vertex indices (0-based). Not NULL.
/// @param face_count   number of triangles (> 0).
/// @param out          receives the new handle (caller frees it with meshseal_mesh_free()), or NULL on error. Not NULL.
/// @return as meshseal_mesh_new_f32(), and ::MESHSEAL_E_INVALID_ARGUMENT for a stride below 12.
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_new_f32_strided(
    xyz: *const f32,
    vertex_count: usize,
    stride: usize,
    indices: *const u32,
    face_count: usize,
    out: *mut *mut meshseal_mesh,
) -> i32 {
    new_mesh(
        Source::Strided(xyz, stride),
        vertex_count,
        indices,
        face_count,
        out,
    )
}

/// Create a mesh from float64 positions inside an interleaved vertex buffer:
/// vertex i's x, y, z are the three doubles at byte offset i * @p stride from @p xyz
/// (any alignment). The mesh's precision is ::MESHSEAL_PRECISION_F64.
///
/// @param xyz          the first vertex's x. Not NULL. Spans (@p vertex_count - 1) * @p stride + 24 bytes.
/// @param vertex_count number of vertices (> 0).
/// @param stride       bytes from one vertex to the next, at least 24.
/// @param indices      3 * @p face_count vertex indices (0-based). Not NULL.
/// @param face_count   number of triangles (> 0).
/// @param out          receives the new handle (caller frees it with meshseal_mesh_free()), or NULL on error. Not NULL.
/// @return as meshseal_mesh_new_f32_strided() (stride at least 24).
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_new_f64_strided(
    xyz: *const f64,
    vertex_count: usize,
    stride: usize,
    indices: *const u32,
    face_count: usize,
    out: *mut *mut meshseal_mesh,
) -> i32 {
    new_mesh(
        Source::Strided(xyz, stride),
        vertex_count,
        indices,
        face_count,
        out,
    )
}

/// Copy a mesh.
///
/// @param mesh a live mesh handle. Not NULL.
/// @param out  receives the new handle (caller frees it with meshseal_mesh_free()), or NULL on error. Not NULL.
/// @return ::MESHSEAL_OK (or a common argument error, see Conventions).
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_clone(
    mesh: *const meshseal_mesh,
    out: *mut *mut meshseal_mesh,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(std::ptr::null_mut());
        let m = handle::get(mesh)?;
        out.write(into_raw(meshseal_mesh {
            tag: MAGIC,
            inner: m.inner.clone(),
        }));
        Ok(())
    })
}

/// Free a mesh handle. NULL is a no-op.
///
/// @param mesh a handle from meshseal_mesh_new_f32() / _f64() / _clone(), or NULL.
/// @return ::MESHSEAL_OK (also for NULL), ::MESHSEAL_E_INVALID_HANDLE if @p mesh is not a live
///         mesh handle (e.g. freed twice); nothing is freed then.
/// @note A successful free leaves the last error alone.
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_free(mesh: *mut meshseal_mesh) -> i32 {
    guard_keep(|| handle::free(mesh))
}

/// Number of vertices.
///
/// @param mesh a live mesh handle. Not NULL.
/// @param out  receives the count. Not NULL.
/// @return ::MESHSEAL_OK (or a common argument error, see Conventions).
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_vertex_count(
    mesh: *const meshseal_mesh,
    out: *mut usize,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(handle::get(mesh)?.inner.vertex_count());
        Ok(())
    })
}

/// Number of triangles.
///
/// @param mesh a live mesh handle. Not NULL.
/// @param out  receives the count. Not NULL.
/// @return ::MESHSEAL_OK (or a common argument error, see Conventions).
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_face_count(
    mesh: *const meshseal_mesh,
    out: *mut usize,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(handle::get(mesh)?.inner.face_count());
        Ok(())
    })
}

/// Storage precision of the positions: ::MESHSEAL_PRECISION_F32 or ::MESHSEAL_PRECISION_F64.
/// After meshseal_seal() it is the parameters' target precision.
///
/// @param mesh a live mesh handle. Not NULL.
/// @param out  receives the precision. Not NULL.
/// @return ::MESHSEAL_OK (or a common argument error, see Conventions).
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_precision(mesh: *const meshseal_mesh, out: *mut i32) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(precision_code(handle::get(mesh)?.inner.precision()));
        Ok(())
    })
}

/// Copy the positions out as float32 (rounded to nearest; exact after sealing
/// with target precision ::MESHSEAL_PRECISION_F32).
///
/// @param mesh     a live mesh handle. Not NULL.
/// @param xyz      caller buffer of @p capacity floats, receives 3 * vertex count floats; may be
///                 NULL when @p capacity is 0 (a size query).
/// @param capacity size of @p xyz in floats (not bytes).
/// @param needed   if not NULL, receives 3 * vertex count.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_BUFFER_TOO_SMALL (nothing written).
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_positions_f32(
    mesh: *const meshseal_mesh,
    xyz: *mut f32,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    positions(mesh, xyz, capacity, needed)
}

/// Copy the positions out as float64. Same contract as meshseal_mesh_positions_f32().
///
/// @param mesh     a live mesh handle. Not NULL.
/// @param xyz      caller buffer of @p capacity doubles, receives 3 * vertex count doubles; may be
///                 NULL when @p capacity is 0.
/// @param capacity size of @p xyz in doubles.
/// @param needed   if not NULL, receives 3 * vertex count.
/// @return as meshseal_mesh_positions_f32().
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_positions_f64(
    mesh: *const meshseal_mesh,
    xyz: *mut f64,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    positions(mesh, xyz, capacity, needed)
}

unsafe fn positions<T: Coord>(
    mesh: *const meshseal_mesh,
    xyz: *mut T,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let m = &handle::get(mesh)?.inner;
        let values = m.positions().iter().flatten().map(|&c| T::from_f64(c));
        copy_out(xyz, capacity, m.vertex_count() * 3, needed, "xyz", values)
    })
}

unsafe fn positions_strided<T: Coord>(
    mesh: *const meshseal_mesh,
    xyz: *mut T,
    stride: usize,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let m = &handle::get(mesh)?.inner;
        let span = strided_span::<T>(m.vertex_count(), stride)?;
        let dst = output(xyz.cast::<u8>(), capacity, span, needed, "xyz")?;
        let size = std::mem::size_of::<T>();
        for (i, p) in m.positions().iter().enumerate() {
            for (k, &c) in p.iter().enumerate() {
                let at = i * stride + k * size;
                dst[at..at + size]
                    .as_mut_ptr()
                    .cast::<T>()
                    .write_unaligned(T::from_f64(c));
            }
        }
        Ok(())
    })
}

/// Copy the positions out as float32 into an interleaved vertex buffer: vertex i's
/// x, y, z go to the 12 bytes at byte offset i * @p stride; the other bytes of each
/// vertex are left alone. No alignment is required.
///
/// @param mesh     a live mesh handle. Not NULL.
/// @param xyz      where vertex 0's x goes; may be NULL when @p capacity is 0 (a size query).
/// @param stride   bytes from one vertex to the next, at least 12.
/// @param capacity size of the buffer at @p xyz in BYTES.
/// @param needed   if not NULL, receives the bytes needed: (vertex count - 1) * @p stride + 12.
/// @return ::MESHSEAL_OK, ::MESHSEAL_E_BUFFER_TOO_SMALL (nothing written),
///         ::MESHSEAL_E_INVALID_ARGUMENT (stride below 12).
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_positions_f32_strided(
    mesh: *const meshseal_mesh,
    xyz: *mut f32,
    stride: usize,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    positions_strided(mesh, xyz, stride, capacity, needed)
}

/// Copy the positions out as float64 into an interleaved vertex buffer (24 bytes per
/// vertex at byte offset i * @p stride). Same contract as meshseal_mesh_positions_f32_strided().
///
/// @param mesh     a live mesh handle. Not NULL.
/// @param xyz      where vertex 0's x goes; may be NULL when @p capacity is 0.
/// @param stride   bytes from one vertex to the next, at least 24.
/// @param capacity size of the buffer in bytes.
/// @param needed   if not NULL, receives (vertex count - 1) * @p stride + 24.
/// @return as meshseal_mesh_positions_f32_strided().
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_positions_f64_strided(
    mesh: *const meshseal_mesh,
    xyz: *mut f64,
    stride: usize,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    positions_strided(mesh, xyz, stride, capacity, needed)
}

/// Copy the triangle indices out (as given at creation; sealing never changes them).
///
/// @param mesh     a live mesh handle. Not NULL.
/// @param indices  caller buffer of @p capacity indices, receives 3 * face count; may be NULL
///                 when @p capacity is 0.
/// @param capacity size of @p indices in elements.
/// @param needed   if not NULL, receives 3 * face count.
/// @return as meshseal_mesh_positions_f32().
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_triangles(
    mesh: *const meshseal_mesh,
    indices: *mut u32,
    capacity: usize,
    needed: *mut usize,
) -> i32 {
    guard(|| {
        let m = &handle::get(mesh)?.inner;
        copy_out(
            indices,
            capacity,
            m.face_count() * 3,
            needed,
            "indices",
            m.triangles().iter().flatten().copied(),
        )
    })
}

/// Capacity of meshseal_mesh_info::reason, in bytes (including the NUL).
pub const MESHSEAL_REASON_SIZE: usize = 256;

/// What meshseal_mesh_analyze() tells about a mesh (a plain struct the caller
/// owns). Set @p struct_size to sizeof(meshseal_mesh_info) before the call.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct meshseal_mesh_info {
    /// Set by the caller to sizeof(meshseal_mesh_info); the library writes only what fits.
    pub struct_size: usize,
    /// Vertices of the mesh.
    pub vertex_count: usize,
    /// Triangles of the mesh.
    pub face_count: usize,
    /// ::MESHSEAL_OK when the mesh is manifold and consistently oriented, else the
    /// code meshseal_seal() would fail with (e.g. ::MESHSEAL_E_NON_MANIFOLD_EDGE);
    /// the shape and decomposition fields are then 0.
    pub topology_status: i32,
    /// ::MESHSEAL_OK when a 1-to-4 subdivision structure was recovered (the mesh is
    /// semi-regular), else why not: ::MESHSEAL_E_NOT_SEMI_REGULAR,
    /// ::MESHSEAL_E_AMBIGUOUS_DECOMPOSITION, or topology_status when that is not OK.
    pub status: i32,
    /// status == ::MESHSEAL_OK: meshseal_seal() and meshseal_verify() can analyse the mesh.
    pub semi_regular: bool,
    /// Connected components.
    pub components: usize,
    /// Boundary loops.
    pub boundary_loops: usize,
    /// Boundary edges.
    pub boundary_edges: usize,
    /// Sum of the genera of the components.
    pub genus: usize,
    /// V - E + F.
    pub euler_characteristic: i64,
    /// Even (kept) vertices of the decomposition.
    pub even_vertices: usize,
    /// Odd (inserted) vertices, one per coarse edge.
    pub odd_vertices: usize,
    /// Coarse edges (the ones that carry the seal).
    pub coarse_edges: usize,
    /// Coarse triangles.
    pub coarse_faces: usize,
    /// Coarse edges on a boundary.
    pub boundary_coarse_edges: usize,
    /// Components whose decomposition came from the tie rule.
    pub tie_broken_components: usize,
    /// Why status is not OK, NUL-terminated UTF-8 (truncated to fit), or "" when it is.
    pub reason: [c_char; MESHSEAL_REASON_SIZE],
}

/// Analyse a mesh without a key: its counts, its shape (components, boundaries,
/// genus) and whether it is semi-regular, and if not why (a code and a sentence).
/// Succeeds for every live mesh handle, whatever its topology: a mesh meshseal
/// cannot seal is described, not refused.
///
/// @param mesh a live mesh handle. Not NULL. Only read.
/// @param out  caller-owned struct with @p out->struct_size = sizeof(meshseal_mesh_info). Not NULL.
/// @return ::MESHSEAL_OK, or ::MESHSEAL_E_INVALID_ARGUMENT (struct_size not set).
/// @note Costs about as much as the analysis part of meshseal_verify().
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_analyze(
    mesh: *const meshseal_mesh,
    out: *mut meshseal_mesh_info,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        let m = &handle::get(mesh)?.inner;
        let mut info = meshseal_mesh_info {
            struct_size: std::mem::size_of::<meshseal_mesh_info>(),
            vertex_count: m.vertex_count(),
            face_count: m.face_count(),
            topology_status: 0,
            status: 0,
            semi_regular: false,
            components: 0,
            boundary_loops: 0,
            boundary_edges: 0,
            genus: 0,
            euler_characteristic: 0,
            even_vertices: 0,
            odd_vertices: 0,
            coarse_edges: 0,
            coarse_faces: 0,
            boundary_coarse_edges: 0,
            tie_broken_components: 0,
            reason: [0; MESHSEAL_REASON_SIZE],
        };
        let problem = match crate::info(m) {
            Err(e) => {
                info.topology_status = e.code() as i32;
                Some(e)
            }
            Ok(i) => {
                let s = &i.shape;
                info.components = s.components;
                info.boundary_loops = s.boundary_loops;
                info.boundary_edges = s.boundary_edges;
                info.genus = s.genus;
                info.euler_characteristic = s.euler_characteristic;
                match i.decomposition {
                    Ok(d) => {
                        info.even_vertices = d.even_vertices;
                        info.odd_vertices = d.odd_vertices;
                        info.coarse_edges = d.coarse_edges;
                        info.coarse_faces = d.coarse_faces;
                        info.boundary_coarse_edges = d.boundary_coarse_edges;
                        info.tie_broken_components = d.tie_broken_components;
                        None
                    }
                    Err(e) => Some(e),
                }
            }
        };
        match problem {
            None => info.semi_regular = true,
            Some(e) => {
                info.status = e.code() as i32;
                let text = e.to_string();
                let mut n = text.len().min(MESHSEAL_REASON_SIZE - 1);
                while !text.is_char_boundary(n) {
                    n -= 1;
                }
                for (d, &b) in info.reason.iter_mut().zip(&text.as_bytes()[..n]) {
                    *d = b as c_char;
                }
            }
        }
        write_sized(out, MESH_INFO_V1, "out", info)
    })
}

/// sizeof(meshseal_mesh_info) of version 0.1: the smallest struct_size accepted.
/// Freeze this number when a field is added.
pub(crate) const MESH_INFO_V1: usize = std::mem::size_of::<meshseal_mesh_info>();
