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
 * meshseal::openmesh::write_sealed(mesh, "sealed.ply"); // not OpenMesh::IO::write_mesh()
 * @endcode
 *
 * Saving: OpenMesh's default write_mesh() writes 6 significant digits (and PLY
 * as ascii). A seal made for float32 (the default) needs 9 digits or a binary
 * file; a copy saved with 6 digits verifies INDETERMINATE (its summary's
 * verdict), with a reason naming the digits. write_sealed() writes binary PLY
 * for a .ply path and enough digits for the sealed precision otherwise; or seal
 * for text with Params::from_string("target_precision=digits:6") (see
 * docs/PRECISION.md for what that costs).
 *
 * Requirements: a triangle mesh. Deleted elements (a mesh edited without
 * garbage_collection()) are skipped: meshseal sees the live vertices and faces,
 * numbered in OpenMesh index order (IndexMap), and every result (positions,
 * validity, regions) is written back or reported in OpenMesh indices. Float
 * points (the OpenMesh default) are handed over as float32, double points as
 * float64. Errors are thrown as meshseal::openmesh::Error, carrying the meshseal
 * error code and message; the mesh is unchanged then.
 *
 * Ownership: the Keys and Params wrappers own their handles (move-only, freed in
 * the destructor). Thread-safety is that of the C API: Keys and Params may be
 * shared across threads once set up; a mesh must not be sealed while another
 * thread uses it. Link with meshseal::meshseal (or -lmeshseal) and OpenMeshCore.
 */
#ifndef MESHSEAL_OPENMESH_HPP
#define MESHSEAL_OPENMESH_HPP

#include "meshseal.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Utils/color_cast.hh>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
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
    /** The secret as 64 lowercase hexadecimal digits (handle with care: it is the secret). */
    std::string to_hex() const {
        char hex[MESHSEAL_SECRET_HEX_SIZE];
        check(meshseal_keys_export_hex(get(), hex, sizeof hex, nullptr));
        return std::string(hex);
    }
    /** The 32 secret bytes (handle with care). */
    std::array<uint8_t, MESHSEAL_SECRET_BYTES> secret() const {
        std::array<uint8_t, MESHSEAL_SECRET_BYTES> s{};
        check(meshseal_keys_export_secret(get(), s.data(), s.size(), nullptr));
        return s;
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
    /** From a to_string() text (keys not given keep their calibrated value). */
    static Params from_string(const std::string& text) {
        meshseal_params* p = nullptr;
        check(meshseal_params_from_string(text.c_str(), &p));
        return Params(p);
    }
    /** Every parameter as `key=value;...`; from_string() reads it back exactly. */
    std::string to_string() const {
        const meshseal_params* p = get();
        Params calibrated_;
        if (!p) p = (calibrated_ = calibrated()).get();
        size_t n = 0;
        int32_t rc = meshseal_params_to_string(p, nullptr, 0, &n);
        if (rc != MESHSEAL_E_BUFFER_TOO_SMALL) check(rc);
        std::string text(n, '\0');
        check(meshseal_params_to_string(p, &text[0], text.size(), nullptr));
        text.resize(n - 1);
        return text;
    }

    // Setters (chainable). On a default-constructed (NULL = calibrated) Params they
    // first create the calibrated set. A value out of range throws; the set is then unchanged.
    Params& set_symbols(uint32_t v) { return set(meshseal_params_set_symbols, v); }
    Params& set_step_theta_deg(double v) { return set(meshseal_params_set_step_theta_deg, v); }
    Params& set_step_r(double v) { return set(meshseal_params_set_step_r, v); }
    Params& set_step_phi_deg(double v) { return set(meshseal_params_set_step_phi_deg, v); }
    Params& set_alpha_theta(double v) { return set(meshseal_params_set_alpha_theta, v); }
    Params& set_alpha_r(double v) { return set(meshseal_params_set_alpha_r, v); }
    Params& set_alpha_phi(double v) { return set(meshseal_params_set_alpha_phi, v); }
    Params& set_bins(uint32_t v) { return set(meshseal_params_set_bins, v); }
    Params& set_gr_min(double v) { return set(meshseal_params_set_gr_min, v); }
    Params& set_gr_max(double v) { return set(meshseal_params_set_gr_max, v); }
    /** MESHSEAL_NORMALIZATION_* */
    Params& set_normalization(int32_t v) { return set(meshseal_params_set_normalization, v); }
    Params& set_r_floor(double v) { return set(meshseal_params_set_r_floor, v); }
    Params& set_step_levels(uint32_t v) { return set(meshseal_params_set_step_levels, v); }
    Params& set_threads(uint32_t v) { return set(meshseal_params_set_threads, v); }
    /** MESHSEAL_PRIMITIVES_* */
    Params& set_primitives(int32_t v) { return set(meshseal_params_set_primitives, v); }
    /** MESHSEAL_PRECISION_* */
    Params& set_target_precision(int32_t v) { return set(meshseal_params_set_target_precision, v); }
    Params& set_precision_aware(bool v) { return set(meshseal_params_set_precision_aware, v); }
    Params& set_tolerance_factor(double v) { return set(meshseal_params_set_tolerance_factor, v); }

private:
    template <class T>
    Params& set(int32_t (*setter)(meshseal_params*, T), T v) {
        if (!get()) *this = calibrated();
        check(setter(get(), v));
        return *this;
    }
};

/** Owning wrapper of a meshseal_mesh handle. */
using MeshHandle = detail::Handle<meshseal_mesh, meshseal_mesh_free>;

/** A tampered region: its vertices (OpenMesh indices, ascending), bounding box, and
 *  why: MESHSEAL_DAMAGE_NONE (positions changed) or a MESHSEAL_DAMAGE_* code (the
 *  subdivision connectivity is broken there: faces missing, an irregular patch, a
 *  changed connectivity such as a flipped edge). */
struct Region {
    std::vector<uint32_t> vertices;
    double bbox_min[3];
    double bbox_max[3];
    int32_t damage = MESHSEAL_DAMAGE_NONE;
    bool undecidable = false;  ///< no vertex invalid, only undecidable
};

/** One seal identity seen in the mesh and the coarse edges valid under it
 *  (meshseal_report_provenance()); the recovered seal first. */
struct Provenance {
    uint64_t identity;
    size_t edges;
};

/** What verify() returns. Only authentic (summary.verdict == MESHSEAL_VERDICT_AUTHENTIC)
 *  means authentic; summary.likely_wrong_key and summary.settings_mismatch name a wrong
 *  key or other settings than the seal's, and reason says why in one sentence. */
struct Verdict {
    bool authentic = false;
    meshseal_report_summary summary{};  ///< counts of the live mesh
    std::vector<uint8_t> vertex_valid;  ///< per OpenMesh vertex index: 1 valid, 0 invalid or undecidable
    std::vector<Region> regions;
    std::vector<Provenance> provenance; ///< the seals of this key seen (collages: more than one)
    std::string reason;                 ///< meshseal_report_reason(): "" when none
};

/** Between OpenMesh indices (which count deleted elements) and the meshseal mesh
 *  made of the live ones, in OpenMesh index order. */
struct IndexMap {
    static constexpr uint32_t none = std::numeric_limits<uint32_t>::max();
    std::vector<uint32_t> to_meshseal;  ///< per OpenMesh vertex: its meshseal index, or none if deleted
    std::vector<int> to_openmesh;       ///< per meshseal vertex: its OpenMesh index
};

/** Copy the live part of an OpenMesh triangle mesh into a new meshseal mesh handle
 *  (the caller owns it); @p map, if not NULL, receives the index map. */
template <class Mesh>
MeshHandle to_meshseal(const Mesh& mesh, IndexMap* map = nullptr) {
    using Scalar = typename Mesh::Point::value_type;
    static_assert(std::is_same<Scalar, float>::value || std::is_same<Scalar, double>::value,
                  "meshseal needs float or double points");
    IndexMap local;
    IndexMap& m = map ? *map : local;
    const size_t nv_all = mesh.n_vertices(), nf_all = mesh.n_faces();
    m.to_meshseal.assign(nv_all, IndexMap::none);
    m.to_openmesh.clear();
    std::vector<Scalar> xyz;
    xyz.reserve(3 * nv_all);
    for (size_t i = 0; i < nv_all; ++i) {
        const typename Mesh::VertexHandle vh(static_cast<int>(i));
        if (mesh.has_vertex_status() && mesh.status(vh).deleted()) continue;
        m.to_meshseal[i] = static_cast<uint32_t>(m.to_openmesh.size());
        m.to_openmesh.push_back(static_cast<int>(i));
        const auto& p = mesh.point(vh);
        xyz.insert(xyz.end(), {p[0], p[1], p[2]});
    }
    std::vector<uint32_t> idx;
    idx.reserve(3 * nf_all);
    size_t nf = 0;
    for (size_t f = 0; f < nf_all; ++f) {
        const typename Mesh::FaceHandle fh(static_cast<int>(f));
        if (mesh.has_face_status() && mesh.status(fh).deleted()) continue;
        size_t n = 0;
        for (auto vh : mesh.fv_range(fh)) {
            const uint32_t v = m.to_meshseal[static_cast<size_t>(vh.idx())];
            if (v == IndexMap::none)
                throw Error(MESHSEAL_E_INVALID_ARGUMENT, "face " + std::to_string(f) + " uses a deleted vertex");
            idx.push_back(v);
            ++n;
        }
        if (n != 3) throw Error(MESHSEAL_E_INVALID_ARGUMENT, "face " + std::to_string(f) + " is not a triangle");
        ++nf;
    }
    const size_t nv = m.to_openmesh.size();
    meshseal_mesh* h = nullptr;
    if (std::is_same<Scalar, float>::value)
        check(meshseal_mesh_new_f32(reinterpret_cast<const float*>(xyz.data()), nv, idx.data(), nf, &h));
    else
        check(meshseal_mesh_new_f64(reinterpret_cast<const double*>(xyz.data()), nv, idx.data(), nf, &h));
    return MeshHandle(h);
}

/** Copy the positions of a meshseal mesh back into the OpenMesh mesh it was made
 *  from, through the index map of to_meshseal() (deleted vertices are left alone). */
template <class Mesh>
void copy_positions(const meshseal_mesh* from, const IndexMap& map, Mesh& mesh) {
    using Scalar = typename Mesh::Point::value_type;
    std::vector<Scalar> xyz(3 * map.to_openmesh.size());
    if (std::is_same<Scalar, float>::value)
        check(meshseal_mesh_positions_f32(from, reinterpret_cast<float*>(xyz.data()), xyz.size(), nullptr));
    else
        check(meshseal_mesh_positions_f64(from, reinterpret_cast<double*>(xyz.data()), xyz.size(), nullptr));
    for (size_t i = 0; i < map.to_openmesh.size(); ++i)
        mesh.set_point(typename Mesh::VertexHandle(map.to_openmesh[i]),
                       typename Mesh::Point(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]));
}

/** Seal @p mesh in place (only odd vertices move; connectivity and order are kept).
 *  @p params NULL means the calibrated defaults. Throws Error; the mesh is then unchanged. */
template <class Mesh>
meshseal_seal_stats seal(Mesh& mesh, const meshseal_keys* keys, const meshseal_params* params = nullptr) {
    IndexMap map;
    MeshHandle m = to_meshseal(mesh, &map);
    meshseal_seal_stats stats{};
    stats.struct_size = sizeof stats;
    check(meshseal_seal(m, keys, params, &stats));
    copy_positions(m.get(), map, mesh);
    return stats;
}

/** Verify @p mesh blindly. Every manifold, consistently oriented triangle mesh gets a
 *  Verdict: broken subdivision connectivity (a flipped edge, deleted faces, a remeshed
 *  patch) is a tampered region with a damage code, not an error. Throws Error when the
 *  mesh cannot be verified at all (non-manifold, inconsistent orientation, a bad
 *  parameter): that mesh is not authentic. vertex_valid is indexed by OpenMesh vertex
 *  index (deleted vertices count as valid: they are not part of the mesh); regions hold
 *  OpenMesh indices. */
template <class Mesh>
Verdict verify(const Mesh& mesh, const meshseal_keys* keys, const meshseal_params* params = nullptr) {
    IndexMap map;
    MeshHandle m = to_meshseal(mesh, &map);
    meshseal_report* raw = nullptr;
    check(meshseal_verify(m, keys, params, &raw));
    detail::Handle<meshseal_report, meshseal_report_free> report(raw);
    Verdict v;
    v.summary.struct_size = sizeof v.summary;
    check(meshseal_report_get_summary(report, &v.summary));
    v.authentic = v.summary.authentic;
    std::vector<uint8_t> valid(v.summary.vertex_count);
    check(meshseal_report_vertex_validity(report, valid.data(), valid.size(), nullptr));
    v.vertex_valid.assign(mesh.n_vertices(), 1);
    for (size_t i = 0; i < valid.size(); ++i) v.vertex_valid[static_cast<size_t>(map.to_openmesh[i])] = valid[i];
    for (size_t g = 0; g < v.summary.region_count; ++g) {
        meshseal_region info{};
        info.struct_size = sizeof info;
        check(meshseal_report_region(report, g, &info));
        Region r;
        r.vertices.resize(info.vertex_count);
        check(meshseal_report_region_vertices(report, g, r.vertices.data(), r.vertices.size(), nullptr));
        for (auto& vi : r.vertices) vi = static_cast<uint32_t>(map.to_openmesh[vi]);
        for (int k = 0; k < 3; ++k) {
            r.bbox_min[k] = info.bbox_min[k];
            r.bbox_max[k] = info.bbox_max[k];
        }
        r.damage = info.damage;
        r.undecidable = info.undecidable;
        v.regions.push_back(std::move(r));
    }
    for (size_t i = 0; i < v.summary.provenance_count; ++i) {
        Provenance p{};
        check(meshseal_report_provenance(report, i, &p.identity, &p.edges));
        v.provenance.push_back(p);
    }
    size_t n = 0;
    int32_t rc = meshseal_report_reason(report, nullptr, 0, &n);
    if (rc != MESHSEAL_E_BUFFER_TOO_SMALL) check(rc);
    std::string reason(n, '\0');
    check(meshseal_report_reason(report, &reason[0], reason.size(), nullptr));
    reason.resize(n - 1);
    v.reason = std::move(reason);
    return v;
}

/** Significant decimal digits a text file needs to keep every coordinate of a
 *  mesh sealed for @p precision (MESHSEAL_PRECISION_*): 9 for float32 (every
 *  float round-trips), 17 for float64, N for MESHSEAL_PRECISION_DIGITS_BASE + N. */
inline int digits_for(int32_t precision) {
    if (precision == MESHSEAL_PRECISION_F64) return 17;
    if (precision > MESHSEAL_PRECISION_DIGITS_BASE && precision <= MESHSEAL_PRECISION_DIGITS_BASE + 17)
        return precision - MESHSEAL_PRECISION_DIGITS_BASE;
    return 9;
}

/** Save a sealed mesh so that the seal survives: binary PLY when @p path ends in
 *  .ply (any letter case), otherwise the format OpenMesh picks from the extension
 *  (OFF, OBJ, STL, ...) as text with digits_for(@p precision) significant digits
 *  (OBJ, which OpenMesh writes with fixed decimals: as many decimals as the
 *  smallest non-zero coordinate needs for those digits).
 *  Pass the precision the mesh was sealed for (meshseal_seal_stats::precision;
 *  float32 by default). @p options are added (e.g. vertex colours). Throws Error
 *  (MESHSEAL_E_IO) when OpenMesh cannot write the file. */
template <class Mesh>
void write_sealed(const Mesh& mesh, const std::string& path, int32_t precision = MESHSEAL_PRECISION_F32,
                  OpenMesh::IO::Options options = OpenMesh::IO::Options::Default) {
    std::string ext = path.substr(path.find_last_of('.') == std::string::npos ? path.size() : path.find_last_of('.'));
    for (auto& c : ext) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    int digits = digits_for(precision);
    if (ext == ".ply") options += OpenMesh::IO::Options::Binary;
    if (ext == ".obj") {
        // OpenMesh's OBJ writer prints a fixed number of decimals, not of significant
        // digits: enough decimals for the smallest non-zero coordinate (at most 40).
        double smallest = 1.0;
        for (auto vh : mesh.vertices())
            for (int k = 0; k < 3; ++k) {
                const double x = std::abs(static_cast<double>(mesh.point(vh)[k]));
                if (x > 0 && x < smallest) smallest = x;
            }
        digits = std::min(40, digits - 1 - static_cast<int>(std::floor(std::log10(smallest))));
    }
    if (!OpenMesh::IO::write_mesh(mesh, path, options, digits))
        throw Error(MESHSEAL_E_IO, "OpenMesh cannot write " + path);
}

/** Counts, shape and semi-regularity of @p mesh (its live part), and why it cannot be
 *  sealed when it cannot: info.reason. Throws only for a mesh meshseal cannot even hold
 *  (e.g. an unreferenced vertex or a degenerate face). */
template <class Mesh>
meshseal_mesh_info analyze(const Mesh& mesh) {
    MeshHandle m = to_meshseal(mesh);
    meshseal_mesh_info info{};
    info.struct_size = sizeof info;
    check(meshseal_mesh_analyze(m, &info));
    return info;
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
