//! The mesh handle.

use super::buf::{copy_out, elements, input, out_ptr};
use super::error::guard;
use super::handle::{self, handle, into_raw};
use super::{MESHSEAL_PRECISION_DIGITS_BASE, MESHSEAL_PRECISION_F32, MESHSEAL_PRECISION_F64};
use crate::mesh::Mesh;
use crate::params::Precision;

/// An indexed triangle mesh owned by the library (opaque).
///
/// Created by meshseal_mesh_new_f32(), meshseal_mesh_new_f64() or
/// meshseal_mesh_clone(); freed with meshseal_mesh_free().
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

unsafe fn new_mesh<T: Copy>(
    xyz: *const T,
    vertex_count: usize,
    indices: *const u32,
    face_count: usize,
    out: *mut *mut meshseal_mesh,
    build: fn(&[T], &[u32]) -> crate::Result<Mesh>,
) -> i32 {
    guard(|| {
        out_ptr(out, "out")?;
        out.write(std::ptr::null_mut());
        if xyz.is_null() {
            return Err(crate::Error::NullPointer("xyz"));
        }
        if indices.is_null() {
            return Err(crate::Error::NullPointer("indices"));
        }
        if vertex_count == 0 || face_count == 0 {
            return Err(crate::Error::EmptyMesh);
        }
        let nc = elements::<T>(vertex_count, 3, "vertices")?;
        let ni = elements::<u32>(face_count, 3, "triangles")?;
        let mesh = build(input(xyz, nc, "xyz")?, input(indices, ni, "indices")?)?;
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
/// @return ::MESHSEAL_OK, ::MESHSEAL_E_NULL_POINTER, ::MESHSEAL_E_EMPTY_MESH, ::MESHSEAL_E_TOO_LARGE
///         (3 * count overflows), ::MESHSEAL_E_INVALID_ARGUMENT (misaligned buffer),
///         ::MESHSEAL_E_NON_FINITE_COORDINATE, ::MESHSEAL_E_INDEX_OUT_OF_RANGE,
///         ::MESHSEAL_E_DEGENERATE_FACE, ::MESHSEAL_E_UNREFERENCED_VERTEX.
///         Topological checks (manifoldness, semi-regularity) happen in meshseal_seal() and meshseal_verify().
/// @note Thread-safe; the buffers are only read during the call.
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_new_f32(
    xyz: *const f32,
    vertex_count: usize,
    indices: *const u32,
    face_count: usize,
    out: *mut *mut meshseal_mesh,
) -> i32 {
    new_mesh(
        xyz,
        vertex_count,
        indices,
        face_count,
        out,
        Mesh::from_flat_f32,
    )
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
    new_mesh(
        xyz,
        vertex_count,
        indices,
        face_count,
        out,
        Mesh::from_flat_f64,
    )
}

/// Copy a mesh.
///
/// @param mesh a live mesh handle. Not NULL.
/// @param out  receives the new handle (caller frees it with meshseal_mesh_free()), or NULL on error. Not NULL.
/// @return ::MESHSEAL_OK, ::MESHSEAL_E_NULL_POINTER, ::MESHSEAL_E_INVALID_HANDLE.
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
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_free(mesh: *mut meshseal_mesh) -> i32 {
    guard(|| handle::free(mesh))
}

/// Number of vertices.
///
/// @param mesh a live mesh handle. Not NULL.
/// @param out  receives the count. Not NULL.
/// @return ::MESHSEAL_OK, ::MESHSEAL_E_NULL_POINTER, ::MESHSEAL_E_INVALID_HANDLE.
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
/// @return ::MESHSEAL_OK, ::MESHSEAL_E_NULL_POINTER, ::MESHSEAL_E_INVALID_HANDLE.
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
/// @return ::MESHSEAL_OK, ::MESHSEAL_E_NULL_POINTER, ::MESHSEAL_E_INVALID_HANDLE.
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
/// @param xyz      caller buffer of @p capacity floats, receives 3 * vertex count floats. Not NULL.
/// @param capacity size of @p xyz in floats (not bytes); at least 3 * vertex count.
/// @return ::MESHSEAL_OK, ::MESHSEAL_E_NULL_POINTER, ::MESHSEAL_E_INVALID_HANDLE,
///         ::MESHSEAL_E_BUFFER_TOO_SMALL (nothing written), ::MESHSEAL_E_INVALID_ARGUMENT (misaligned).
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_positions_f32(
    mesh: *const meshseal_mesh,
    xyz: *mut f32,
    capacity: usize,
) -> i32 {
    guard(|| {
        let m = &handle::get(mesh)?.inner;
        let values = m.positions().iter().flatten().map(|&c| c as f32);
        copy_out(xyz, capacity, m.vertex_count() * 3, "xyz", values)
    })
}

/// Copy the positions out as float64. Same contract as meshseal_mesh_positions_f32().
///
/// @param mesh     a live mesh handle. Not NULL.
/// @param xyz      caller buffer of @p capacity doubles, receives 3 * vertex count doubles. Not NULL.
/// @param capacity size of @p xyz in doubles; at least 3 * vertex count.
/// @return as meshseal_mesh_positions_f32().
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_positions_f64(
    mesh: *const meshseal_mesh,
    xyz: *mut f64,
    capacity: usize,
) -> i32 {
    guard(|| {
        let m = &handle::get(mesh)?.inner;
        copy_out(
            xyz,
            capacity,
            m.vertex_count() * 3,
            "xyz",
            m.positions().iter().flatten().copied(),
        )
    })
}

/// Copy the triangle indices out (as given at creation; sealing never changes them).
///
/// @param mesh     a live mesh handle. Not NULL.
/// @param indices  caller buffer of @p capacity indices, receives 3 * face count. Not NULL.
/// @param capacity size of @p indices in elements; at least 3 * face count.
/// @return as meshseal_mesh_positions_f32().
#[no_mangle]
pub unsafe extern "C" fn meshseal_mesh_triangles(
    mesh: *const meshseal_mesh,
    indices: *mut u32,
    capacity: usize,
) -> i32 {
    guard(|| {
        let m = &handle::get(mesh)?.inner;
        copy_out(
            indices,
            capacity,
            m.face_count() * 3,
            "indices",
            m.triangles().iter().flatten().copied(),
        )
    })
}
