// vcglib harness for the meshseal C API (through include/meshseal_vcg.hpp).
//
// For each mesh (float and double vcg meshes):
//   - the adapter hands the C API exactly the mesh's arrays and writes back exactly the
//     handle's sealed positions;
//   - the sealed mesh verifies authentic: every vertex white, quality 1, unselected;
//   - vcglib's binary PLY and its OFF writer (7 significant digits for float) are read
//     back and verified;
//   - a local patch moved along the normals is flagged (red, quality 0, selected), the
//     colours are exactly the report's invalid vertices, nothing far from the patch;
//   - the same mesh with deleted vertices and faces interleaved in the containers
//     (vcglib's lazy deletion): meshseal gets exactly the live part through the index map,
//     the seal leaves the deleted elements untouched and verifies, a moved vertex flags
//     the same vertices as in the compacted mesh, marked through the map;
//   - errors: a mesh that is not semi-regular, a live face on a deleted vertex, a mesh
//     without colours to mark, all thrown as meshseal::vcglib::Error.
//
//   vcg_harness OUTDIR --synthetic       bumpy icospheres (c_tests/common/test_sphere.h)
//   vcg_harness OUTDIR FILE.off...       the given OFF files
#include <vcg/complex/complex.h>
#include <wrap/io_trimesh/export_off.h>
#include <wrap/io_trimesh/export_ply.h>
#include <wrap/io_trimesh/import_off.h>
#include <wrap/io_trimesh/import_ply.h>

#include "meshseal_vcg.hpp"

#include "common/test_sphere.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace mv = meshseal::vcglib;

// ---- mesh types: float (like MeshLab's CMeshO), double, and one without colour/quality
class FVertex;
class FFace;
struct FTypes : vcg::UsedTypes<vcg::Use<FVertex>::AsVertexType, vcg::Use<FFace>::AsFaceType> {};
class FVertex : public vcg::Vertex<FTypes, vcg::vertex::Coord3f, vcg::vertex::Normal3f, vcg::vertex::BitFlags,
                                   vcg::vertex::Qualityf, vcg::vertex::Color4b> {};
class FFace : public vcg::Face<FTypes, vcg::face::VertexRef, vcg::face::Normal3f, vcg::face::BitFlags> {};
class FMesh : public vcg::tri::TriMesh<std::vector<FVertex>, std::vector<FFace>> {};

class DVertex;
class DFace;
struct DTypes : vcg::UsedTypes<vcg::Use<DVertex>::AsVertexType, vcg::Use<DFace>::AsFaceType> {};
class DVertex : public vcg::Vertex<DTypes, vcg::vertex::Coord3d, vcg::vertex::Normal3d, vcg::vertex::BitFlags,
                                   vcg::vertex::Qualityf, vcg::vertex::Color4b> {};
class DFace : public vcg::Face<DTypes, vcg::face::VertexRef, vcg::face::Normal3d, vcg::face::BitFlags> {};
class DMesh : public vcg::tri::TriMesh<std::vector<DVertex>, std::vector<DFace>> {};

class PVertex;
class PFace;
struct PTypes : vcg::UsedTypes<vcg::Use<PVertex>::AsVertexType, vcg::Use<PFace>::AsFaceType> {};
class PVertex : public vcg::Vertex<PTypes, vcg::vertex::Coord3f, vcg::vertex::BitFlags> {};
class PFace : public vcg::Face<PTypes, vcg::face::VertexRef, vcg::face::BitFlags> {};
class PMesh : public vcg::tri::TriMesh<std::vector<PVertex>, std::vector<PFace>> {};

static int failures = 0;

#define EXPECT(cond, ...)                                                                  \
    do {                                                                                   \
        if (!(cond)) {                                                                     \
            ++failures;                                                                    \
            std::fprintf(stderr, "  FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);         \
            std::fprintf(stderr, __VA_ARGS__);                                             \
            std::fprintf(stderr, "\n");                                                    \
        }                                                                                  \
    } while (0)

static const char* kHex = "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08";

// Flat arrays of a mesh without deleted elements.
template <class M>
static void flat(const M& m, std::vector<double>& xyz, std::vector<uint32_t>& idx) {
    xyz.clear();
    idx.clear();
    for (const auto& v : m.vert)
        for (int k = 0; k < 3; ++k) xyz.push_back(double(v.cP()[k]));
    for (const auto& f : m.face)
        for (int k = 0; k < 3; ++k) idx.push_back(uint32_t(vcg::tri::Index(m, f.cV(k))));
}

template <class M>
static void build(M& m, const std::vector<double>& xyz, const std::vector<uint32_t>& idx) {
    using P = typename M::CoordType;
    using S = typename M::ScalarType;
    m.Clear();
    auto vi = vcg::tri::Allocator<M>::AddVertices(m, xyz.size() / 3);
    for (size_t i = 0; i < xyz.size() / 3; ++i, ++vi) vi->P() = P(S(xyz[3 * i]), S(xyz[3 * i + 1]), S(xyz[3 * i + 2]));
    auto fi = vcg::tri::Allocator<M>::AddFaces(m, idx.size() / 3);
    for (size_t f = 0; f < idx.size() / 3; ++f, ++fi)
        for (int k = 0; k < 3; ++k) fi->V(k) = &m.vert[idx[3 * f + k]];
}

template <class M>
static void copy_mesh(M& to, const M& from) {
    std::vector<double> xyz;
    std::vector<uint32_t> idx;
    flat(from, xyz, idx);
    build(to, xyz, idx);
    for (size_t i = 0; i < from.vert.size(); ++i) to.vert[i].C() = from.vert[i].cC();
}

// Ring distance of every vertex from seed (-1 beyond max_ring), through the faces.
template <class M>
static std::vector<int> rings(const M& m, size_t seed, int max_ring) {
    std::vector<std::vector<size_t>> adj(m.vert.size());
    for (const auto& f : m.face) {
        if (f.IsD()) continue;
        for (int k = 0; k < 3; ++k) {
            size_t a = vcg::tri::Index(m, f.cV(k)), b = vcg::tri::Index(m, f.cV((k + 1) % 3));
            adj[a].push_back(b);
            adj[b].push_back(a);
        }
    }
    std::vector<int> d(m.vert.size(), -1);
    std::vector<size_t> front{seed};
    d[seed] = 0;
    for (int r = 1; r <= max_ring && !front.empty(); ++r) {
        std::vector<size_t> next;
        for (size_t v : front)
            for (size_t w : adj[v])
                if (d[w] < 0) {
                    d[w] = r;
                    next.push_back(w);
                }
        front.swap(next);
    }
    return d;
}

template <class M>
static size_t count_marked(const M& m, const mv::Verdict& v, size_t* bad_marks) {
    size_t red = 0, bad = 0;
    for (size_t slot = 0; slot < m.vert.size(); ++slot) {
        const auto& vert = m.vert[slot];
        if (vert.IsD()) continue;
        const uint32_t i = v.map.to_meshseal[slot];
        const bool valid = v.vertex_valid[i] != 0;
        const bool is_red = vert.cC() == vcg::Color4b(vcg::Color4b::Red);
        const bool is_white = vert.cC() == vcg::Color4b(vcg::Color4b::White);
        red += is_red;
        if (v.state(i) == mv::VertexState::undecidable) {
            // Undecidable (a box that straddles a cell next to an edit): the
            // adapter's third colour, half quality, selected.
            if (is_red || is_white || vert.cQ() != 0.5f || !vert.IsS()) ++bad;
            continue;
        }
        if (valid != is_white || valid == is_red || vert.cQ() != (valid ? 1.0f : 0.0f) || vert.IsS() == valid) ++bad;
    }
    *bad_marks = bad;
    return red;
}

// The adapter's two transfers, checked against the C API on the same handle (a seal draws
// a fresh random identity, so two seals of one mesh need not agree): to_meshseal() hands
// over exactly the mesh's coordinates and triangles, copy_positions() writes back exactly
// the handle's sealed positions.
template <class M>
static void transfer_matches_c_api(const M& original, const mv::Keys& keys, const char* what) {
    using S = typename M::ScalarType;
    std::vector<double> xyz;
    std::vector<uint32_t> idx;
    flat(original, xyz, idx);
    M copy;
    copy_mesh(copy, original);
    mv::IndexMap map;
    mv::MeshHandle h = mv::to_meshseal(copy, map);
    std::vector<S> in(xyz.size());
    std::vector<uint32_t> tri(idx.size());
    int32_t rc = std::is_same<S, float>::value
                     ? meshseal_mesh_positions_f32(h, reinterpret_cast<float*>(in.data()), in.size(), nullptr)
                     : meshseal_mesh_positions_f64(h, reinterpret_cast<double*>(in.data()), in.size(), nullptr);
    EXPECT(rc == MESHSEAL_OK, "%s: positions: %s", what, meshseal_last_error_message());
    EXPECT(meshseal_mesh_triangles(h, tri.data(), tri.size(), nullptr) == MESHSEAL_OK, "%s: triangles", what);
    size_t differ = 0;
    for (size_t i = 0; i < xyz.size(); ++i) differ += in[i] != S(xyz[i]);
    EXPECT(differ == 0 && tri == idx, "%s: to_meshseal: %zu coordinates differ, triangles %s", what, differ,
           tri == idx ? "equal" : "differ");
    rc = meshseal_seal(h, keys, nullptr, nullptr);
    EXPECT(rc == MESHSEAL_OK, "%s: seal: %s", what, meshseal_last_error_message());
    std::vector<S> out(in.size());
    rc = std::is_same<S, float>::value
             ? meshseal_mesh_positions_f32(h, reinterpret_cast<float*>(out.data()), out.size(), nullptr)
             : meshseal_mesh_positions_f64(h, reinterpret_cast<double*>(out.data()), out.size(), nullptr);
    EXPECT(rc == MESHSEAL_OK, "%s: positions: %s", what, meshseal_last_error_message());
    mv::copy_positions(h.get(), copy, map);
    size_t back = 0, moved = 0;
    for (size_t i = 0; i < copy.vert.size(); ++i)
        for (int k = 0; k < 3; ++k) {
            back += copy.vert[i].cP()[k] != out[3 * i + k];
            moved += copy.vert[i].cP()[k] != original.vert[i].cP()[k];
        }
    EXPECT(back == 0, "%s: copy_positions: %zu coordinates differ from the handle's", what, back);
    EXPECT(moved > 0, "%s: the seal moved nothing", what);
}

template <class M>
static void file_round_trip(const M& sealed, const std::string& base, const mv::Keys& keys) {
    for (int kind = 0; kind < 2; ++kind) {
        const std::string path = base + (kind == 0 ? ".vcg.ply" : ".vcg.off");
        int rc = kind == 0 ? vcg::tri::io::ExporterPLY<M>::Save(const_cast<M&>(sealed), path.c_str(), true)
                           : vcg::tri::io::ExporterOFF<M>::Save(const_cast<M&>(sealed), path.c_str());
        EXPECT(rc == 0, "cannot write %s (%d)", path.c_str(), rc);
        M back;
        rc = kind == 0 ? vcg::tri::io::ImporterPLY<M>::Open(back, path.c_str())
                       : vcg::tri::io::ImporterOFF<M>::Open(back, path.c_str());
        EXPECT(rc == 0, "cannot read %s (%d)", path.c_str(), rc);
        if (back.vert.size() != sealed.vert.size()) {
            EXPECT(false, "%s: %zu vertices read back, %zu written", path.c_str(), back.vert.size(), sealed.vert.size());
            continue;
        }
        size_t changed = 0;
        for (size_t i = 0; i < back.vert.size(); ++i) changed += back.vert[i].cP() != sealed.vert[i].cP();
        mv::Verdict v = mv::verify_and_mark(back, keys);
        size_t bad = 0;
        const size_t red = count_marked(back, v, &bad);
        EXPECT(v.authentic && red == 0 && bad == 0, "%s: authentic=%d, %zu red, %zu wrongly marked", path.c_str(),
               v.authentic, red, bad);
        std::printf("  %-30s authentic=%d, %zu positions changed by the format, %zu edges needed the tolerance\n",
                    kind == 0 ? "vcglib binary PLY" : "vcglib OFF (7 digits)", v.authentic, changed,
                    v.summary.edges_needing_tolerance);
    }
}

template <class M>
static void tamper(const M& sealed, const mv::Keys& keys, const std::string& out_ply) {
    const int patch_rings = 2, slack = 6;
    M t;
    copy_mesh(t, sealed);
    vcg::tri::UpdateNormal<M>::PerVertexNormalized(t);
    vcg::tri::UpdateBounding<M>::Box(t);
    const double diag = t.bbox.Diag();
    const size_t seed = t.vert.size() / 3;
    const std::vector<int> d = rings(t, seed, patch_rings + slack);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.5, 1.0);
    size_t patch = 0;
    for (size_t i = 0; i < t.vert.size(); ++i)
        if (d[i] >= 0 && d[i] <= patch_rings) {
            t.vert[i].P() += t.vert[i].cN() * typename M::ScalarType(1e-3 * diag * u(rng));
            ++patch;
        }
    mv::Verdict v = mv::verify_and_mark(t, keys);
    size_t flagged = 0, far = 0;
    for (uint32_t i : v.invalid_vertices) {
        if (d[i] >= 0 && d[i] <= patch_rings) ++flagged;
        if (d[i] < 0) ++far;
    }
    size_t bad = 0;
    const size_t red = count_marked(t, v, &bad);
    size_t selected = 0;
    for (const auto& vert : t.vert) selected += vert.IsS();
    size_t in_regions = 0;
    for (const auto& r : v.regions) in_regions += r.vertices.size();
    // Regions hold the invalid vertices and the undecidable ones.
    size_t undecidable = 0;
    for (size_t i = 0; i < v.vertex_state.size(); ++i) undecidable += v.state(i) == mv::VertexState::undecidable;
    EXPECT(!v.authentic, "tampered mesh reported authentic");
    EXPECT(v.summary.region_count >= 1 && v.regions.size() == v.summary.region_count, "regions");
    EXPECT(in_regions == v.invalid_vertices.size() + undecidable, "%zu vertices in regions, %zu invalid, %zu undecidable",
           in_regions, v.invalid_vertices.size(), undecidable);
    EXPECT(flagged * 2 >= patch, "only %zu of %zu patch vertices flagged", flagged, patch);
    EXPECT(far == 0, "%zu invalid vertices more than %d rings from the patch", far, slack);
    EXPECT(red == v.invalid_vertices.size() && selected == red + undecidable && bad == 0,
           "%zu red, %zu selected, %zu invalid, %zu undecidable, %zu wrongly marked", red, selected,
           v.invalid_vertices.size(), undecidable, bad);
    if constexpr (std::is_same<M, FMesh>::value) {
        if (!out_ply.empty()) {
            const int mask = vcg::tri::io::Mask::IOM_VERTCOLOR | vcg::tri::io::Mask::IOM_VERTQUALITY;
            EXPECT(vcg::tri::io::ExporterPLY<M>::Save(t, out_ply.c_str(), mask, true) == 0, "cannot write %s",
                   out_ply.c_str());
        }
    }
    std::printf("  %-30s %zu/%zu patch vertices flagged, %zu red = %zu selected = %zu invalid, %zu region(s), none far away: %s\n",
                "local patch moved", flagged, patch, red, selected, v.invalid_vertices.size(), v.regions.size(),
                far == 0 ? "yes" : "NO");
}

// The same mesh, with dead vertices and faces interleaved in the containers.
template <class M>
static void deleted_elements(const M& original, const mv::Keys& keys) {
    using P = typename M::CoordType;
    std::vector<double> xyz;
    std::vector<uint32_t> idx;
    flat(original, xyz, idx);
    const size_t nv = xyz.size() / 3, nf = idx.size() / 3;
    // Slot layout: a dead vertex before every 7th live vertex; dead faces every 5th slot.
    std::vector<size_t> live_slot(nv);
    size_t slots = 0;
    for (size_t i = 0; i < nv; ++i) {
        if (i % 7 == 0) ++slots;  // dead
        live_slot[i] = slots++;
    }
    M m;
    vcg::tri::Allocator<M>::AddVertices(m, slots);
    std::vector<size_t> dead_v;
    {
        size_t s = 0;
        for (size_t i = 0; i < nv; ++i) {
            if (i % 7 == 0) dead_v.push_back(s++);
            m.vert[s].P() = P(typename M::ScalarType(xyz[3 * i]), typename M::ScalarType(xyz[3 * i + 1]),
                              typename M::ScalarType(xyz[3 * i + 2]));
            ++s;
        }
    }
    for (size_t k = 0; k < dead_v.size(); ++k)
        m.vert[dead_v[k]].P() = P(typename M::ScalarType(1e6 + k), 0, 0);  // far away: must never be read
    const size_t dead_faces = (nf + 4) / 5;  // one before every 5th live face
    vcg::tri::Allocator<M>::AddFaces(m, nf + dead_faces);
    std::vector<size_t> dead_f;
    {
        size_t s = 0;
        for (size_t f = 0; f < nf; ++f) {
            if (f % 5 == 0) {
                // a dead face on two dead vertices and one live one
                m.face[s].V(0) = &m.vert[dead_v[f % dead_v.size()]];
                m.face[s].V(1) = &m.vert[live_slot[idx[3 * f]]];
                m.face[s].V(2) = &m.vert[dead_v[(f + 1) % dead_v.size()]];
                dead_f.push_back(s++);
            }
            for (int k = 0; k < 3; ++k) m.face[s].V(k) = &m.vert[live_slot[idx[3 * f + k]]];
            ++s;
        }
    }
    for (size_t f : dead_f) vcg::tri::Allocator<M>::DeleteFace(m, m.face[f]);
    for (size_t v : dead_v) vcg::tri::Allocator<M>::DeleteVertex(m, m.vert[v]);
    for (size_t v : dead_v) m.vert[v].C() = vcg::Color4b(vcg::Color4b::Blue);
    EXPECT(size_t(m.vn) == nv && size_t(m.fn) == nf, "vn %d fn %d", m.vn, m.fn);

    // meshseal gets exactly the live part, in order, through the index map.
    {
        mv::IndexMap map;
        mv::MeshHandle h = mv::to_meshseal(m, map);
        std::vector<uint32_t> tri(idx.size());
        EXPECT(meshseal_mesh_triangles(h, tri.data(), tri.size(), nullptr) == MESHSEAL_OK && tri == idx &&
                   map.to_mesh.size() == nv && map.live_faces == nf,
               "the index map does not give the compact mesh");
        for (size_t i = 0; i < nv; ++i) EXPECT(map.to_mesh[i] == live_slot[i], "map of vertex %zu", i);
    }
    mv::seal(m, keys);
    size_t dead_moved = 0, moved = 0;
    for (size_t k = 0; k < dead_v.size(); ++k) dead_moved += m.vert[dead_v[k]].cP() != P(typename M::ScalarType(1e6 + k), 0, 0);
    for (size_t i = 0; i < nv; ++i) moved += m.vert[live_slot[i]].cP() != original.vert[i].cP();
    EXPECT(dead_moved == 0, "%zu deleted vertices were written", dead_moved);
    EXPECT(moved > 0, "the seal moved no live vertex");
    // The live vertices, compacted, are a sealed mesh.
    M compact;
    {
        std::vector<double> sxyz;
        for (size_t i = 0; i < nv; ++i)
            for (int k = 0; k < 3; ++k) sxyz.push_back(double(m.vert[live_slot[i]].cP()[k]));
        build(compact, sxyz, idx);
    }
    EXPECT(mv::verify(compact, keys).authentic, "the compacted live vertices do not verify");

    mv::Verdict v = mv::verify_and_mark(m, keys);
    EXPECT(v.authentic, "the sealed mesh with deleted elements is not authentic");
    // Move a few live vertices (one alone escapes with the valid density
    // times its readings, about 0.1-0.5% on a mesh this small): the flagged
    // set is the compact mesh's, through the map.
    vcg::tri::UpdateBounding<M>::Box(compact);
    for (size_t k = 0; k < 5; ++k) {
        const size_t target = (nv / 2 + 37 * k) % nv;
        m.vert[live_slot[target]].P() += P(1, 2, -1) * typename M::ScalarType(1e-3 * compact.bbox.Diag());
        compact.vert[target].P() = m.vert[live_slot[target]].cP();
    }
    v = mv::verify_and_mark(m, keys);
    mv::Verdict vc = mv::verify(compact, keys);
    EXPECT(!v.authentic && v.invalid_vertices == vc.invalid_vertices,
           "with deleted elements %zu invalid, compact %zu", v.invalid_vertices.size(), vc.invalid_vertices.size());
    size_t bad = 0;
    const size_t red = count_marked(m, v, &bad);
    size_t dead_touched = 0;
    for (size_t d : dead_v) dead_touched += m.vert[d].cC() != vcg::Color4b(vcg::Color4b::Blue);
    EXPECT(red == v.invalid_vertices.size() && bad == 0 && dead_touched == 0,
           "%zu red, %zu invalid, %zu wrongly marked, %zu deleted vertices recoloured", red, v.invalid_vertices.size(),
           bad, dead_touched);
    // A live face on a deleted vertex is refused, not read.
    m.face[1].V(0) = &m.vert[dead_v[0]];
    bool refused = false;
    try {
        mv::verify(m, keys);
    } catch (const mv::Error& e) {
        refused = e.code() == MESHSEAL_E_INDEX_OUT_OF_RANGE;
    }
    EXPECT(refused, "a live face on a deleted vertex was not refused");
    std::printf("  %-30s %zu dead vertices, %zu dead faces: live part handed over exactly, sealed, authentic; %zu invalid as compact, deleted untouched\n",
                "deleted elements", dead_v.size(), dead_f.size(), v.invalid_vertices.size());
}

template <class M>
static void pipeline(const M& original, const std::string& name, const std::string& outdir, bool files) {
    std::printf("%s: %zu vertices, %zu faces (%s)\n", name.c_str(), original.vert.size(), original.face.size(),
                std::is_same<typename M::ScalarType, float>::value ? "float" : "double");
    mv::Keys keys = mv::Keys::from_hex(kHex);
    M sealed;
    copy_mesh(sealed, original);
    meshseal_seal_stats st{};
    try {
        st = mv::seal(sealed, keys);
    } catch (const mv::Error& e) {
        if (e.code() == MESHSEAL_E_AMBIGUOUS_DECOMPOSITION) {
            std::printf("  refused as documented (no order-free decomposition): %s\n", e.what());
            return;
        }
        EXPECT(false, "seal failed: %s", e.what());
        return;
    }
    std::printf("  %-30s %zu edges, max displacement %.3e of the diagonal\n", "sealed", st.edges_sealed,
                st.max_displacement);
    transfer_matches_c_api(original, keys, name.c_str());
    mv::Verdict v = mv::verify_and_mark(sealed, keys);
    size_t bad = 0;
    const size_t red = count_marked(sealed, v, &bad);
    EXPECT(v.authentic && red == 0 && bad == 0 && v.invalid_vertices.empty(), "sealed: authentic=%d, %zu red, %zu bad",
           v.authentic, red, bad);
    std::printf("  %-30s authentic=%d, all white, quality 1, none selected: %s\n", "verify sealed", v.authentic,
                red == 0 && bad == 0 ? "yes" : "NO");
    // vcglib's PLY/OFF I/O is instantiated for the float mesh only (what MeshLab stores),
    // which keeps the harness quick to compile under the sanitizers.
    if constexpr (std::is_same<M, FMesh>::value) {
        if (files) file_round_trip(sealed, outdir + "/" + name, keys);
    }
    std::string tampered_ply;
    if constexpr (std::is_same<M, FMesh>::value) {
        if (files) tampered_ply = outdir + "/" + name + ".tampered.ply";
    }
    tamper(sealed, keys, tampered_ply);
    deleted_elements(original, keys);
}

static void error_cases(const std::string& outdir) {
    mv::Keys keys = mv::Keys::from_hex(kHex);
    // One icosahedron: no 1-to-4 structure.
    test_sphere s;
    EXPECT(test_sphere_make(0, &s) == 0, "test sphere");
    FMesh ico;
    build(ico, std::vector<double>(s.xyz, s.xyz + 3 * s.vertex_count),
          std::vector<uint32_t>(s.indices, s.indices + 3 * s.face_count));
    test_sphere_free(&s);
    int32_t code = MESHSEAL_OK;
    const std::vector<float> before = [&] {
        std::vector<float> p;
        for (const auto& v : ico.vert)
            for (int k = 0; k < 3; ++k) p.push_back(v.cP()[k]);
        return p;
    }();
    try {
        mv::seal(ico, keys);
    } catch (const mv::Error& e) {
        code = e.code();
    }
    size_t changed = 0;
    for (size_t i = 0; i < ico.vert.size(); ++i)
        for (int k = 0; k < 3; ++k) changed += ico.vert[i].cP()[k] != before[3 * i + k];
    EXPECT(code == MESHSEAL_E_NOT_SEMI_REGULAR && changed == 0, "icosahedron: code %d, %zu changed", code, changed);
    // Marking needs colour and quality.
    test_sphere_make(2, &s);
    PMesh plain;
    build(plain, std::vector<double>(s.xyz, s.xyz + 3 * s.vertex_count),
          std::vector<uint32_t>(s.indices, s.indices + 3 * s.face_count));
    test_sphere_free(&s);
    mv::seal(plain, keys);
    mv::Verdict v = mv::verify(plain, keys);
    code = MESHSEAL_OK;
    try {
        mv::mark(plain, v);
    } catch (const mv::Error& e) {
        code = e.code();
    }
    EXPECT(v.authentic && code == MESHSEAL_E_INVALID_ARGUMENT, "mesh without colours: authentic %d, code %d",
           v.authentic, code);
    // The OpenMesh adapter's names, and a key from raw bytes.
    {
        uint8_t secret[32];
        for (int i = 0; i < 32; ++i) secret[i] = uint8_t(7 * i + 1);
        mv::Keys raw = mv::Keys::from_secret(secret);
        test_sphere_make(2, &s);
        FMesh f;
        build(f, std::vector<double>(s.xyz, s.xyz + 3 * s.vertex_count),
              std::vector<uint32_t>(s.indices, s.indices + 3 * s.face_count));
        test_sphere_free(&s);
        mv::seal(f, raw);
        f.vert[5].P()[0] += 0.05f;
        mv::Verdict c = mv::verify_and_colour(f, raw);
        size_t bad = 0;
        const size_t red = count_marked(f, c, &bad);
        EXPECT(!c.authentic && red == c.invalid_vertices.size() && bad == 0 && !mv::verify(f, keys).authentic,
               "from_secret/verify_and_colour: authentic %d, %zu red, %zu bad", c.authentic, red, bad);
    }
    // A bad key.
    code = MESHSEAL_OK;
    try {
        mv::Keys::from_hex("12ab");
    } catch (const mv::Error& e) {
        code = e.code();
    }
    EXPECT(code == MESHSEAL_E_INVALID_KEY, "short key: code %d", code);
    // An empty mesh.
    FMesh empty;
    code = MESHSEAL_OK;
    try {
        mv::verify(empty, keys);
    } catch (const mv::Error& e) {
        code = e.code();
    }
    EXPECT(code == MESHSEAL_E_EMPTY_MESH, "empty mesh: code %d", code);
    std::printf("errors: not semi-regular, no colour to mark, short key, empty mesh; from_secret + verify_and_colour: %s\n",
                failures == 0 ? "as expected" : "see above");
    (void)outdir;
}

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s OUTDIR --synthetic | OUTDIR FILE.off...\n", argv[0]);
        return 2;
    }
    const std::string outdir = argv[1], mode = argv[2];
    if (mode == "--synthetic") {
        for (unsigned level : {3u, 5u}) {
            test_sphere s;
            if (test_sphere_make(level, &s) != 0) return 2;
            std::vector<double> xyz(s.xyz, s.xyz + 3 * s.vertex_count);
            std::vector<uint32_t> idx(s.indices, s.indices + 3 * s.face_count);
            test_sphere_free(&s);
            FMesh f;
            build(f, xyz, idx);
            DMesh d;
            build(d, xyz, idx);
            try {
                pipeline(f, "sphere" + std::to_string(level), outdir, true);
                pipeline(d, "sphere" + std::to_string(level) + "d", outdir, false);
            } catch (const std::exception& e) {
                EXPECT(false, "unexpected exception: %s", e.what());
            }
        }
        try {
            error_cases(outdir);
        } catch (const std::exception& e) {
            EXPECT(false, "unexpected exception: %s", e.what());
        }
    } else {
        for (int i = 2; i < argc; ++i) {
            FMesh m;
            int rc = vcg::tri::io::ImporterOFF<FMesh>::Open(m, argv[i]);
            if (rc != 0) {
                EXPECT(false, "cannot read %s: %s", argv[i], vcg::tri::io::ImporterOFF<FMesh>::ErrorMsg(rc));
                continue;
            }
            std::string name = argv[i];
            name = name.substr(name.find_last_of('/') + 1);
            name = name.substr(0, name.find_last_of('.'));
            try {
                pipeline(m, name, outdir, true);
            } catch (const std::exception& e) {
                EXPECT(false, "%s: unexpected exception: %s", name.c_str(), e.what());
            }
        }
    }
    if (failures) {
        std::fprintf(stderr, "%d failure(s)\n", failures);
        return 1;
    }
    std::printf("vcg harness: all checks passed\n");
    return 0;
}
