/**
 * @file meshseal_openmesh.hpp
 * @brief Header-only C++ adapter between OpenMesh triangle meshes and the meshseal C API.
 *
 * Seal and verify an OpenMesh TriMesh in place, and show the verdict as vertex
 * colours (white valid, red invalid, like Figure 4 of Wang et al. 2008). A host
 * application or a MeshLab-style plugin needs a few lines:
 *
 * @code
 * #include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
 * #include <meshseal_openmesh.hpp>
 * using Mesh = OpenMesh::TriMesh_ArrayKernelT<>;
 *
 * meshseal::openmesh::Keys keys = meshseal::openmesh::Keys::from_hex(hex);
 * meshseal::openmesh::seal(mesh, keys);                 // moves odd vertices in place
 * auto result = meshseal::openmesh::verify_and_colour(mesh, keys);
 * if (!result.authentic) { ... result.regions ... }     // mesh now shows red patches
 * @endcode
 *
 * Requirements: the mesh is a triangle mesh without deleted elements (call
 * garbage_collection() first); OpenMesh vertex indices are the meshseal vertex
 * indices. Float points (the OpenMesh default) are handed over as float32,
 * double points as float64. Errors are thrown as meshseal::openmesh::Error,
 * carrying the meshseal error code and message; the mesh is unchanged then.
 *
 * Ownership: the Keys and Params wrappers own their handles (move-only, freed in
 * the destructor). Thread-safety is that of the C API: Keys and Params may be
 * shared across threads once set up; a mesh must not be sealed while another
 * thread uses it. Link with meshseal::meshseal (or -lmeshseal) and OpenMeshCore.
 */
#ifndef MESHSEAL_OPENMESH_HPP
#define MESHSEAL_OPENMESH_HPP

#include "meshseal.h"

#include <OpenMesh/Core/Utils/color_cast.hh>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace meshseal {
namespace openmesh {

/** A meshseal error: code() is a MESHSEAL_E_* value, what() the library's message. */
class Error : public std::runtime_error {
public:
    Error(int32_t code, const std::string& message)
        : std::runtime_error(std::string(meshseal_error_name(code)) + ": " + message), code_(code) {}
    int32_t code() const noexcept { return code_; }

private:
    int32_t code_;
};

/** Throw Error if @p rc is not MESHSEAL_OK (reads the thread's last error message). */
inline void check(int32_t rc) {
    if (rc != MESHSEAL_OK) throw Error(rc, meshseal_last_error_message());
}

namespace detail {
template <class T, int32_t (*Free)(T*)>
class Handle {
public:
    Handle() noexcept = default;
    explicit Handle(T* p) noexcept : p_(p) {}
    Handle(Handle&& o) noexcept : p_(o.p_) { o.p_ = nullptr; }
    Handle& operator=(Handle&& o) noexcept {
        if (this != &o) {
            reset();
            p_ = o.p_;
            o.p_ = nullptr;
        }
        return *this;
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    ~Handle() { reset(); }
    T* get() const noexcept { return p_; }
    operator T*() const noexcept { return p_; }
    void reset() noexcept {
        if (p_) (void)Free(p_);
        p_ = nullptr;
    }

private:
    T* p_ = nullptr;
};
}  // namespace detail

/** Owning wrapper of a meshseal_keys handle (the secret is wiped on destruction). */
class Keys : public detail::Handle<meshseal_keys, meshseal_keys_free> {
public:
    using Handle::Handle;
    static Keys from_hex(const std::string& hex) {
        meshseal_keys* k = nullptr;
        check(meshseal_keys_from_hex(hex.c_str(), &k));
        return Keys(k);
    }
    static Keys from_secret(const uint8_t (&secret)[32]) {
        meshseal_keys* k = nullptr;
        check(meshseal_keys_from_secret(secret, 32, &k));
        return Keys(k);
    }
    static Keys generate() {
        meshseal_keys* k = nullptr;
        check(meshseal_keys_generate(&k));
        return Keys(k);
    }
};

/** Owning wrapper of a meshseal_params handle; default-constructed means NULL = calibrated. */
class Params : public detail::Handle<meshseal_params, meshseal_params_free> {
public:
    using Handle::Handle;
    static Params calibrated() {
        meshseal_params* p = nullptr;
        check(meshseal_params_new_calibrated(&p));
        return Params(p);
    }
    static Params paper() {
        meshseal_params* p = nullptr;
        check(meshseal_params_new_paper(&p));
        return Params(p);
    }
};

/** Owning wrapper of a meshseal_mesh handle. */
using MeshHandle = detail::Handle<meshseal_mesh, meshseal_mesh_free>;

/** A tampered region: its vertices (OpenMesh indices, ascending) and bounding box. */
struct Region {
    std::vector<uint32_t> vertices;
    double bbox_min[3];
    double bbox_max[3];
};

/** What verify() returns. */
struct Verdict {
    bool authentic = false;
    meshseal_report_summary summary{};
    std::vector<uint8_t> vertex_valid;  ///< per vertex: 1 valid, 0 invalid
    std::vector<Region> regions;
};

/** Copy an OpenMesh triangle mesh into a new meshseal mesh handle (the caller owns it). */
template <class Mesh>
MeshHandle to_meshseal(const Mesh& mesh) {
    using Scalar = typename Mesh::Point::value_type;
    static_assert(std::is_same<Scalar, float>::value || std::is_same<Scalar, double>::value,
                  "meshseal needs float or double points");
    const size_t nv = mesh.n_vertices(), nf = mesh.n_faces();
    std::vector<Scalar> xyz;
    xyz.reserve(3 * nv);
    for (auto vh : mesh.vertices()) {
        if (mesh.has_vertex_status() && mesh.status(vh).deleted())
            throw Error(MESHSEAL_E_INVALID_ARGUMENT, "the mesh has deleted vertices: call garbage_collection() first");
        const auto& p = mesh.point(vh);
        xyz.insert(xyz.end(), {p[0], p[1], p[2]});
    }
    std::vector<uint32_t> idx;
    idx.reserve(3 * nf);
    for (auto fh : mesh.faces()) {
        if (mesh.has_face_status() && mesh.status(fh).deleted())
            throw Error(MESHSEAL_E_INVALID_ARGUMENT, "the mesh has deleted faces: call garbage_collection() first");
        size_t n = 0;
        for (auto vh : mesh.fv_range(fh)) {
            idx.push_back(static_cast<uint32_t>(vh.idx()));
            ++n;
        }
        if (n != 3) throw Error(MESHSEAL_E_INVALID_ARGUMENT, "face " + std::to_string(fh.idx()) + " is not a triangle");
    }
    meshseal_mesh* m = nullptr;
    if (std::is_same<Scalar, float>::value)
        check(meshseal_mesh_new_f32(reinterpret_cast<const float*>(xyz.data()), nv, idx.data(), nf, &m));
    else
        check(meshseal_mesh_new_f64(reinterpret_cast<const double*>(xyz.data()), nv, idx.data(), nf, &m));
    return MeshHandle(m);
}

/** Copy the positions of a meshseal mesh back into an OpenMesh mesh of the same vertex count. */
template <class Mesh>
void copy_positions(const meshseal_mesh* from, Mesh& mesh) {
    using Scalar = typename Mesh::Point::value_type;
    std::vector<Scalar> xyz(3 * mesh.n_vertices());
    if (std::is_same<Scalar, float>::value)
        check(meshseal_mesh_positions_f32(from, reinterpret_cast<float*>(xyz.data()), xyz.size()));
    else
        check(meshseal_mesh_positions_f64(from, reinterpret_cast<double*>(xyz.data()), xyz.size()));
    for (auto vh : mesh.vertices()) {
        const size_t i = 3 * static_cast<size_t>(vh.idx());
        mesh.set_point(vh, typename Mesh::Point(xyz[i], xyz[i + 1], xyz[i + 2]));
    }
}

/** Seal @p mesh in place (only odd vertices move; connectivity and order are kept).
 *  @p params NULL means the calibrated defaults. Throws Error; the mesh is then unchanged. */
template <class Mesh>
meshseal_seal_stats seal(Mesh& mesh, const meshseal_keys* keys, const meshseal_params* params = nullptr) {
    MeshHandle m = to_meshseal(mesh);
    meshseal_seal_stats stats{};
    check(meshseal_seal(m, keys, params, &stats));
    copy_positions(m.get(), mesh);
    return stats;
}

/** Verify @p mesh blindly. Throws Error when the mesh cannot be analysed (e.g. not semi-regular). */
template <class Mesh>
Verdict verify(const Mesh& mesh, const meshseal_keys* keys, const meshseal_params* params = nullptr) {
    MeshHandle m = to_meshseal(mesh);
    meshseal_report* raw = nullptr;
    check(meshseal_verify(m, keys, params, &raw));
    detail::Handle<meshseal_report, meshseal_report_free> report(raw);
    Verdict v;
    check(meshseal_report_get_summary(report, &v.summary));
    v.authentic = v.summary.authentic;
    v.vertex_valid.resize(v.summary.vertex_count);
    check(meshseal_report_vertex_validity(report, v.vertex_valid.data(), v.vertex_valid.size()));
    for (size_t g = 0; g < v.summary.region_count; ++g) {
        meshseal_region info{};
        check(meshseal_report_region(report, g, &info));
        Region r;
        r.vertices.resize(info.vertex_count);
        check(meshseal_report_region_vertices(report, g, r.vertices.data(), r.vertices.size()));
        for (int k = 0; k < 3; ++k) {
            r.bbox_min[k] = info.bbox_min[k];
            r.bbox_max[k] = info.bbox_max[k];
        }
        v.regions.push_back(std::move(r));
    }
    return v;
}

/** Write a verdict as vertex colours: white valid, red invalid (requests vertex colours). */
template <class Mesh>
void colour(Mesh& mesh, const Verdict& v) {
    if (!mesh.has_vertex_colors()) mesh.request_vertex_colors();
    using Color = typename Mesh::Color;
    const Color white = OpenMesh::color_cast<Color>(OpenMesh::Vec3uc(255, 255, 255));
    const Color red = OpenMesh::color_cast<Color>(OpenMesh::Vec3uc(255, 0, 0));
    for (auto vh : mesh.vertices()) {
        const size_t i = static_cast<size_t>(vh.idx());
        mesh.set_color(vh, i < v.vertex_valid.size() && v.vertex_valid[i] ? white : red);
    }
}

/** verify() then colour(): the mesh shows its tampered regions in red. */
template <class Mesh>
Verdict verify_and_colour(Mesh& mesh, const meshseal_keys* keys, const meshseal_params* params = nullptr) {
    Verdict v = verify(mesh, keys, params);
    colour(mesh, v);
    return v;
}

}  // namespace openmesh
}  // namespace meshseal

#endif
