/**
 * @file meshseal_vcg.hpp
 * @brief Header-only C++ adapter between vcglib triangle meshes (the meshes of MeshLab)
 *        and the meshseal C API.
 *
 * The twin of meshseal_openmesh.hpp: seal a vcg::tri::TriMesh in place, verify it
 * blindly and show the verdict as vertex colours (white valid, red invalid),
 * vertex quality (1 valid, 0 invalid) and vertex selection (the invalid
 * vertices), as the MeshLab filter plugin in plugins/meshlab does.
 *
 * @code
 * #include <vcg/complex/complex.h>
 * #include <meshseal_vcg.hpp>
 * namespace mv = meshseal::vcglib;
 *
 * mv::Keys keys = mv::Keys::from_hex(hex);
 * meshseal_seal_stats st = mv::seal(mesh, keys);      // moves odd vertices in place
 * mv::Verdict v = mv::verify_and_mark(mesh, keys);    // colour, quality, selection
 * if (!v.authentic) { ... v.regions ... }
 * @endcode
 *
 * Deleted elements: vcglib keeps deleted vertices and faces in its containers,
 * flagged (IsD()), until tri::Allocator<M>::CompactEveryVector(). This adapter
 * never reads them: it hands meshseal the live vertices in container order
 * (meshseal index i = the i-th live vertex, which is also the vertex's index in
 * a file MeshLab saves) and the live faces, through an IndexMap, and writes back
 * only through that map. Faces are read through their vertex pointers, converted
 * to container indices with vcg::tri::Index(); a live face referring to a deleted
 * vertex is refused.
 *
 * Requirements: a triangle mesh (vcg faces always have three vertices) whose
 * scalar is float (sent as float32, what MeshLab stores) or double (float64).
 * The marking functions need per-vertex colour and quality (always present in
 * MeshLab's CMeshO; optional-component meshes must enable them). Errors are
 * thrown as meshseal::vcglib::Error carrying the meshseal error code and
 * message; the mesh is unchanged then.
 *
 * Ownership: the Keys and Params wrappers own their handles (move-only, freed
 * in the destructor, the key wiped by meshseal_keys_free()). Thread-safety is
 * that of the C API. Link with meshseal::meshseal (or -lmeshseal); vcglib is
 * header-only for what this file uses.
 */
#ifndef MESHSEAL_VCG_HPP
#define MESHSEAL_VCG_HPP

#include "meshseal.h"

#include <vcg/complex/complex.h>

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace meshseal {
namespace vcglib {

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

/** Between vcg container positions and meshseal indices (the live vertices in order). */
struct IndexMap {
    enum : uint32_t { none = 0xffffffffu };  // an enumerator: no out-of-line definition needed before C++17
    std::vector<uint32_t> to_meshseal;  ///< per m.vert slot: meshseal index, or none if deleted
    std::vector<size_t> to_mesh;        ///< per meshseal vertex: its m.vert slot
    size_t live_faces = 0;
};

/** The state a verdict gives a vertex. */
enum class VertexState : int {
    valid = MESHSEAL_STATE_VALID,
    invalid = MESHSEAL_STATE_INVALID,
    undecidable = MESHSEAL_STATE_UNDECIDABLE,  ///< the stored precision cannot carry the seal here
};

/** How a state is shown: vertex colour, vertex quality, selected or not. */
struct Style {
    vcg::Color4b colour;
    float quality;
    bool selected;
};

inline Style style(VertexState s) {
    switch (s) {
        case VertexState::valid: return {vcg::Color4b(vcg::Color4b::White), 1.0f, false};
        case VertexState::invalid: return {vcg::Color4b(vcg::Color4b::Red), 0.0f, true};
        case VertexState::undecidable: return {vcg::Color4b(240, 200, 40, 255), 0.5f, true};
    }
    return {vcg::Color4b(vcg::Color4b::Red), 0.0f, true};
}

/** A tampered region: its vertices (meshseal indices, ascending), bounding box, and
 *  MESHSEAL_DAMAGE_NONE (positions changed) or the MESHSEAL_DAMAGE_* code of its broken
 *  subdivision connectivity. */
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

/** What verify() returns. Vertex indices are meshseal indices (see IndexMap). */
struct Verdict {
    bool authentic = false;
    meshseal_report_summary summary{};
    std::vector<uint8_t> vertex_valid;        ///< per meshseal vertex: 1 valid, 0 invalid
    std::vector<uint8_t> vertex_state;        ///< per meshseal vertex: MESHSEAL_STATE_*
    std::vector<uint32_t> invalid_vertices;   ///< ascending meshseal indices
    std::vector<uint8_t> payload;             ///< the recovered payload (summary.payload_len bytes)
    std::vector<Region> regions;
    std::vector<Provenance> provenance;
    std::string reason;                       ///< meshseal_report_reason(): "" when none
    IndexMap map;
    VertexState state(size_t meshseal_index) const {
        return static_cast<VertexState>(vertex_state[meshseal_index]);
    }
};

/** The index map of @p mesh: live vertices in container order. */
template <class Mesh>
IndexMap index_map(const Mesh& mesh) {
    IndexMap map;
    map.to_meshseal.assign(mesh.vert.size(), IndexMap::none);
    for (size_t i = 0; i < mesh.vert.size(); ++i) {
        if (mesh.vert[i].IsD()) continue;
        if (map.to_mesh.size() >= IndexMap::none)
            throw Error(MESHSEAL_E_TOO_LARGE, "more than 2^32 - 1 vertices");
        map.to_meshseal[i] = static_cast<uint32_t>(map.to_mesh.size());
        map.to_mesh.push_back(i);
    }
    return map;
}

/** Copy the live part of a vcg triangle mesh into a new meshseal mesh handle; fills @p map. */
template <class Mesh>
MeshHandle to_meshseal(const Mesh& mesh, IndexMap& map) {
    using Scalar = typename Mesh::ScalarType;
    static_assert(std::is_same<Scalar, float>::value || std::is_same<Scalar, double>::value,
                  "meshseal needs float or double coordinates");
    map = index_map(mesh);
    std::vector<Scalar> xyz;
    xyz.reserve(3 * map.to_mesh.size());
    for (size_t slot : map.to_mesh) {
        const auto& p = mesh.vert[slot].cP();
        xyz.insert(xyz.end(), {p[0], p[1], p[2]});
    }
    std::vector<uint32_t> idx;
    idx.reserve(3 * static_cast<size_t>(mesh.fn > 0 ? mesh.fn : 0));
    map.live_faces = 0;
    const auto* first = mesh.vert.empty() ? nullptr : &mesh.vert[0];
    for (size_t f = 0; f < mesh.face.size(); ++f) {
        const auto& face = mesh.face[f];
        if (face.IsD()) continue;
        for (int k = 0; k < 3; ++k) {
            const auto* v = face.cV(k);
            if (v == nullptr || first == nullptr || v < first || v >= first + mesh.vert.size())
                throw Error(MESHSEAL_E_INDEX_OUT_OF_RANGE,
                            "face " + std::to_string(f) + " refers to no vertex of the mesh");
            const size_t slot = vcg::tri::Index(mesh, v);
            const uint32_t i = map.to_meshseal[slot];
            if (i == IndexMap::none)
                throw Error(MESHSEAL_E_INDEX_OUT_OF_RANGE,
                            "face " + std::to_string(f) + " refers to deleted vertex " + std::to_string(slot));
            idx.push_back(i);
        }
        ++map.live_faces;
    }
    meshseal_mesh* m = nullptr;
    const size_t nv = map.to_mesh.size(), nf = map.live_faces;
    if (nv == 0 || nf == 0) throw Error(MESHSEAL_E_EMPTY_MESH, "the mesh has no live vertex or no live face");
    if (std::is_same<Scalar, float>::value)
        check(meshseal_mesh_new_f32(reinterpret_cast<const float*>(xyz.data()), nv, idx.data(), nf, &m));
    else
        check(meshseal_mesh_new_f64(reinterpret_cast<const double*>(xyz.data()), nv, idx.data(), nf, &m));
    return MeshHandle(m);
}

/** Copy the positions of a meshseal mesh back into the live vertices of @p mesh through @p map. */
template <class Mesh>
void copy_positions(const meshseal_mesh* from, Mesh& mesh, const IndexMap& map) {
    using Scalar = typename Mesh::ScalarType;
    size_t nv = 0;
    check(meshseal_mesh_vertex_count(from, &nv));
    if (nv != map.to_mesh.size() || map.to_meshseal.size() != mesh.vert.size())
        throw Error(MESHSEAL_E_INVALID_ARGUMENT, "the index map does not match the meshes");
    std::vector<Scalar> xyz(3 * nv);
    if (std::is_same<Scalar, float>::value)
        check(meshseal_mesh_positions_f32(from, reinterpret_cast<float*>(xyz.data()), xyz.size(), nullptr));
    else
        check(meshseal_mesh_positions_f64(from, reinterpret_cast<double*>(xyz.data()), xyz.size(), nullptr));
    for (size_t i = 0; i < nv; ++i) {
        auto& p = mesh.vert[map.to_mesh[i]].P();
        p[0] = xyz[3 * i];
        p[1] = xyz[3 * i + 1];
        p[2] = xyz[3 * i + 2];
    }
}

/** Seal @p mesh in place (only odd vertices move; connectivity and order are kept).
 *  @p params NULL means the calibrated defaults. Throws Error; the mesh is then unchanged.
 *  Normals and bounding box are not updated: call vcg::tri::UpdateNormal / UpdateBounding. */
template <class Mesh>
meshseal_seal_stats seal(Mesh& mesh, const meshseal_keys* keys, const meshseal_params* params = nullptr) {
    IndexMap map;
    MeshHandle m = to_meshseal(mesh, map);
    meshseal_seal_stats stats{};
    stats.struct_size = sizeof stats;
    check(meshseal_seal(m, keys, params, &stats));
    copy_positions(m.get(), mesh, map);
    return stats;
}

/** Verify @p mesh blindly. Throws Error when the mesh cannot be analysed (e.g. not semi-regular). */
template <class Mesh>
Verdict verify(const Mesh& mesh, const meshseal_keys* keys, const meshseal_params* params = nullptr) {
    Verdict v;
    MeshHandle m = to_meshseal(mesh, v.map);
    meshseal_report* raw = nullptr;
    check(meshseal_verify(m, keys, params, &raw));
    detail::Handle<meshseal_report, meshseal_report_free> report(raw);
    v.summary.struct_size = sizeof v.summary;
    check(meshseal_report_get_summary(report, &v.summary));
    v.authentic = v.summary.authentic;
    v.vertex_valid.resize(v.summary.vertex_count);
    check(meshseal_report_vertex_validity(report, v.vertex_valid.data(), v.vertex_valid.size(), nullptr));
    v.vertex_state.resize(v.summary.vertex_count);
    check(meshseal_report_vertex_states(report, v.vertex_state.data(), v.vertex_state.size(), nullptr));
    v.invalid_vertices.resize(v.summary.invalid_vertex_count);
    check(meshseal_report_invalid_vertices(report, v.invalid_vertices.data(), v.invalid_vertices.size(), nullptr));
    if (v.summary.payload_len > 0) {
        v.payload.resize(v.summary.payload_len);
        check(meshseal_report_payload(report, v.payload.data(), v.payload.size(), nullptr));
    }
    // A size query: the NUL counts, so it always reports "too small".
    size_t n = 0;
    const int32_t rc = meshseal_report_reason(report, nullptr, 0, &n);
    if (rc != MESHSEAL_E_BUFFER_TOO_SMALL) check(rc);
    std::string reason(n, '\0');
    check(meshseal_report_reason(report, &reason[0], reason.size(), nullptr));
    reason.resize(n - 1);
    v.reason = std::move(reason);
    for (size_t g = 0; g < v.summary.region_count; ++g) {
        meshseal_region info{};
        info.struct_size = sizeof info;
        check(meshseal_report_region(report, g, &info));
        Region r;
        r.vertices.resize(info.vertex_count);
        check(meshseal_report_region_vertices(report, g, r.vertices.data(), r.vertices.size(), nullptr));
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
    return v;
}

/** Show a verdict on the live vertices of @p mesh: colour, quality and selection from
 *  style(state). Deleted vertices are not touched. @p mesh must be the verified mesh
 *  (same containers). Needs per-vertex colour and quality. */
template <class Mesh>
void mark(Mesh& mesh, const Verdict& v) {
    if (!vcg::tri::HasPerVertexColor(mesh) || !vcg::tri::HasPerVertexQuality(mesh))
        throw Error(MESHSEAL_E_INVALID_ARGUMENT, "the mesh has no per-vertex colour or quality");
    if (v.map.to_meshseal.size() != mesh.vert.size() || v.map.to_mesh.size() != v.vertex_valid.size())
        throw Error(MESHSEAL_E_INVALID_ARGUMENT, "the verdict is not of this mesh");
    for (size_t i = 0; i < v.map.to_mesh.size(); ++i) {
        auto& vert = mesh.vert[v.map.to_mesh[i]];
        const Style s = style(v.state(i));
        vert.C() = s.colour;
        vert.Q() = s.quality;
        if (s.selected)
            vert.SetS();
        else
            vert.ClearS();
    }
}

/** verify() then mark(): the mesh shows its tampered regions in red, selected. */
template <class Mesh>
Verdict verify_and_mark(Mesh& mesh, const meshseal_keys* keys, const meshseal_params* params = nullptr) {
    Verdict v = verify(mesh, keys, params);
    mark(mesh, v);
    return v;
}

/** The names of the OpenMesh adapter: colour() is mark(), verify_and_colour() is verify_and_mark(). */
template <class Mesh>
void colour(Mesh& mesh, const Verdict& v) {
    mark(mesh, v);
}
template <class Mesh>
Verdict verify_and_colour(Mesh& mesh, const meshseal_keys* keys, const meshseal_params* params = nullptr) {
    return verify_and_mark(mesh, keys, params);
}

}  // namespace vcglib
}  // namespace meshseal

#endif
