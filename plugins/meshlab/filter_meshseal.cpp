/* meshseal filter plugin for MeshLab 2020.09 (see filter_meshseal.h and README.md). */
#include "filter_meshseal.h"
#include "json_number.hpp"

#include <meshseal.h>
#include <meshseal_vcg.hpp>

#include <QDir>
#include <QFileInfo>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <string>
#include <sys/stat.h>
#include <utility>
#include <unistd.h>

namespace mv = meshseal::vcglib;

namespace {

// Zero a buffer in a way the compiler may not drop.
void wipe(void* p, size_t n) {
    volatile unsigned char* q = static_cast<volatile unsigned char*>(p);
    while (n--) *q++ = 0;
}

std::string errno_text(int e) { return std::strerror(e); }

// Read a key file (64 hex digits, white space around) into a key set; the bytes are wiped.
mv::Keys read_key(const QString& path) {
    if (path.isEmpty()) throw std::runtime_error("no key file given (parameter KeyFile)");
    const QByteArray name = QFile::encodeName(path);
    int fd = ::open(name.constData(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error(path.toStdString() + ": cannot open the key file: " + errno_text(errno));
    char buf[257];
    size_t n = 0;
    for (;;) {
        ssize_t r = ::read(fd, buf + n, sizeof buf - 1 - n);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) {
            const int e = errno;
            ::close(fd);
            wipe(buf, sizeof buf);
            throw std::runtime_error(path.toStdString() + ": cannot read the key file: " + errno_text(e));
        }
        if (r == 0) break;
        n += size_t(r);
        if (n == sizeof buf - 1) break;
    }
    ::close(fd);
    buf[n] = '\0';
    if (n == sizeof buf - 1) {
        wipe(buf, sizeof buf);
        throw std::runtime_error(path.toStdString() + ": not a meshseal key file (too long)");
    }
    meshseal_keys* k = nullptr;
    const int32_t rc = meshseal_keys_from_hex(buf, &k);
    wipe(buf, sizeof buf);
    if (rc != MESHSEAL_OK)
        throw std::runtime_error(path.toStdString() + ": " + meshseal_error_name(rc) + ": " +
                                 meshseal_last_error_message());
    return mv::Keys(k);
}

std::string json_number(double x) { return meshseal_json::number(x); }

std::string json_string(const std::string& t) {
    std::string s = "\"";
    for (unsigned char c : t) {
        switch (c) {
            case '"': s += "\\\""; break;
            case '\\': s += "\\\\"; break;
            case '\n': s += "\\n"; break;
            case '\r': s += "\\r"; break;
            case '\t': s += "\\t"; break;
            default:
                if (c < 0x20) {
                    char u[8];
                    std::snprintf(u, sizeof u, "\\u%04x", c);
                    s += u;
                } else {
                    s += char(c);
                }
        }
    }
    return s + "\"";
}

std::string precision_name(int32_t p) {
    if (p == MESHSEAL_PRECISION_F64) return "f64";
    if (p > MESHSEAL_PRECISION_DIGITS_BASE) return "digits:" + std::to_string(p - MESHSEAL_PRECISION_DIGITS_BASE);
    return "f32";
}

// The CLI's verdict names (cli/src/commands.rs, verdict_name).
const char* verdict_name(int32_t v) {
    switch (v) {
        case MESHSEAL_VERDICT_AUTHENTIC: return "authentic";
        case MESHSEAL_VERDICT_TAMPERED: return "tampered";
        default: return "indeterminate";
    }
}

// The CLI's names of a settings mismatch and of a region's damage (cli/src/commands.rs,
// mismatch_name and damage_name); "" for none.
const char* mismatch_name(int32_t m) {
    switch (m) {
        case MESHSEAL_SETTINGS_SEALED_KEYED: return "sealed_keyed";
        case MESHSEAL_SETTINGS_SEALED_PAPER_TWO: return "sealed_paper_2";
        case MESHSEAL_SETTINGS_SEALED_PAPER_THREE: return "sealed_paper_3";
        case MESHSEAL_SETTINGS_SEALED_KEYED_DEFAULTS: return "sealed_keyed_defaults";
        case MESHSEAL_SETTINGS_SEALED_THREE_PRIMITIVES: return "sealed_3_primitives";
        case MESHSEAL_SETTINGS_SEALED_TWO_PRIMITIVES: return "sealed_2_primitives";
        default: return "";
    }
}

const char* damage_name(int32_t d) {
    switch (d) {
        case MESHSEAL_DAMAGE_FACES_MISSING: return "faces_missing";
        case MESHSEAL_DAMAGE_IRREGULAR_PATCH: return "irregular_patch";
        case MESHSEAL_DAMAGE_CONNECTIVITY_CHANGED: return "connectivity_changed";
        case MESHSEAL_DAMAGE_DEGENERATE_EDGE: return "degenerate_edge";
        default: return "";
    }
}

// A JSON string, or null for "".
std::string json_string_or_null(const std::string& t) { return t.empty() ? "null" : json_string(t); }

// The CLI's names of the structure changes, in the order the verifier finds them
// (src/verify/structure.rs): removed, duplicated, added, edges changed, replaced.
std::string structure_json(uint32_t bits) {
    const std::pair<uint32_t, const char*> names[] = {
        {MESHSEAL_STRUCTURE_COMPONENTS_REMOVED, "components_removed"},
        {MESHSEAL_STRUCTURE_COMPONENTS_DUPLICATED, "components_duplicated"},
        {MESHSEAL_STRUCTURE_COMPONENTS_ADDED, "components_added"},
        {MESHSEAL_STRUCTURE_EDGES_CHANGED, "edges_changed"},
        {MESHSEAL_STRUCTURE_COMPONENTS_REPLACED, "components_replaced"},
    };
    std::string j = "[";
    for (const auto& n : names) {
        if (!(bits & n.first)) continue;
        j += (j.size() > 1 ? ", \"" : "\"") + std::string(n.second) + "\"";
    }
    return j + "]";
}

std::string hex16(uint64_t x) {
    char id[32];
    std::snprintf(id, sizeof id, "%016llx", static_cast<unsigned long long>(x));
    return id;
}

// The report of `meshseal verify --json` (cli/src/commands.rs, report_json): every field,
// in the CLI's order and layout. Vertex indices are meshseal indices: the
// live vertices in order, which is the vertex order of the file MeshLab saves.
std::string report_json(const mv::Verdict& v, const std::string& file) {
    const meshseal_report_summary& s = v.summary;
    std::string j = "{\n";
    j += "  \"file\": " + json_string(file) + ",\n";
    j += std::string("  \"authentic\": ") + (v.authentic ? "true" : "false") + ",\n";
    j += std::string("  \"verdict\": \"") + verdict_name(s.verdict) + "\",\n";
    j += "  \"reason\": " + json_string_or_null(v.reason) + ",\n";
    j += std::string("  \"likely_wrong_key\": ") + (s.likely_wrong_key ? "true" : "false") + ",\n";
    j += "  \"settings_mismatch\": " + json_string_or_null(mismatch_name(s.settings_mismatch)) + ",\n";
    j += "  \"identity\": " + (s.has_identity ? "\"" + hex16(s.identity) + "\"" : std::string("null")) + ",\n";
    j += "  \"sealed_precision\": " +
         (s.sealed_precision == MESHSEAL_PRECISION_UNKNOWN ? std::string("null")
                                                            : "\"" + precision_name(s.sealed_precision) + "\"") +
         ",\n";
    if (v.payload.empty()) {
        j += "  \"payload_hex\": null,\n";
    } else {
        std::string hex;
        char b[4];
        for (uint8_t c : v.payload) {
            std::snprintf(b, sizeof b, "%02x", c);
            hex += b;
        }
        j += "  \"payload_hex\": \"" + hex + "\",\n";
    }
    j += std::string("  \"payload_damaged\": ") + (s.payload_damaged ? "true" : "false") + ",\n";
    j += "  \"structure_changes\": " + structure_json(s.structure_changes) + ",\n";
    j += "  \"provenance\": [";
    for (size_t i = 0; i < v.provenance.size(); ++i) {
        j += i ? ",\n    {\n" : "\n    {\n";
        j += "      \"identity\": \"" + hex16(v.provenance[i].identity) + "\",\n";
        j += "      \"edges\": " + std::to_string(v.provenance[i].edges) + "\n    }";
    }
    j += v.provenance.empty() ? "],\n" : "\n  ],\n";
    j += "  \"undecidable_edge_count\": " + std::to_string(s.undecidable_edge_count) + ",\n";
    j += "  \"symmetric_edge_count\": " + std::to_string(s.symmetric_edge_count) + ",\n";
    j += "  \"undecidable_vertices\": [";
    bool first = true;
    for (size_t i = 0; i < v.vertex_state.size(); ++i) {
        if (v.vertex_state[i] != MESHSEAL_STATE_UNDECIDABLE) continue;
        j += (first ? "" : ", ") + std::to_string(i);
        first = false;
    }
    j += "],\n";
    j += "  \"vertex_count\": " + std::to_string(s.vertex_count) + ",\n";
    j += "  \"invalid_vertex_count\": " + std::to_string(s.invalid_vertex_count) + ",\n";
    j += "  \"coarse_edge_count\": " + std::to_string(s.coarse_edge_count) + ",\n";
    j += "  \"invalid_edge_count\": " + std::to_string(s.invalid_edge_count) + ",\n";
    j += "  \"edges_needing_tolerance\": " + std::to_string(s.edges_needing_tolerance) + ",\n";
    j += "  \"primitives\": " + std::to_string(s.primitives) + ",\n";
    j += "  \"precision\": \"" + precision_name(s.precision) + "\",\n";
    j += "  \"invalid_vertices\": [";
    for (size_t i = 0; i < v.invalid_vertices.size(); ++i) j += (i ? ", " : "") + std::to_string(v.invalid_vertices[i]);
    j += "],\n  \"regions\": [";
    for (size_t g = 0; g < v.regions.size(); ++g) {
        const mv::Region& r = v.regions[g];
        j += g ? ",\n    {\n" : "\n    {\n";
        j += "      \"vertex_count\": " + std::to_string(r.vertices.size()) + ",\n";
        j += "      \"bbox_min\": [" + json_number(r.bbox_min[0]) + ", " + json_number(r.bbox_min[1]) + ", " +
             json_number(r.bbox_min[2]) + "],\n";
        j += "      \"bbox_max\": [" + json_number(r.bbox_max[0]) + ", " + json_number(r.bbox_max[1]) + ", " +
             json_number(r.bbox_max[2]) + "],\n";
        j += std::string("      \"undecidable\": ") + (r.undecidable ? "true" : "false") + ",\n";
        j += "      \"reason\": " + json_string_or_null(damage_name(r.damage)) + "\n    }";
    }
    j += v.regions.empty() ? "]\n}\n" : "\n  ]\n}\n";
    return j;
}

void write_file(const QString& path, const std::string& text) {
    const QByteArray name = QFile::encodeName(path);
    FILE* f = std::fopen(name.constData(), "wb");
    if (!f) throw std::runtime_error(path.toStdString() + ": cannot write: " + errno_text(errno));
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    if (std::fclose(f) != 0 || !ok) throw std::runtime_error(path.toStdString() + ": cannot write: " + errno_text(errno));
}

void progress(vcg::CallBackPos* cb, int pos, const char* what) {
    if (cb) cb(pos, what);
}

}  // namespace

FilterMeshsealPlugin::FilterMeshsealPlugin() {
    typeList << FP_GENERATE_KEY << FP_SEAL << FP_VERIFY;
    for (FilterIDType tt : types()) actionList << new QAction(filterName(tt), this);
}

QString FilterMeshsealPlugin::pluginName() const { return "FilterMeshseal"; }

QString FilterMeshsealPlugin::filterName(FilterIDType filter) const {
    switch (filter) {
        case FP_GENERATE_KEY: return "meshseal: Generate Key";
        case FP_SEAL: return "meshseal: Seal Mesh";
        case FP_VERIFY: return "meshseal: Verify Mesh";
    }
    return QString();
}

QString FilterMeshsealPlugin::filterInfo(FilterIDType filter) const {
    const QString ref =
        "<br><br>meshseal " MESHSEAL_VERSION_STRING ", after <i>Kai Wang, Guillaume Lavou&eacute;, Florence Denis, "
        "Atilla Baskurt</i>, <b>\"A Fragile Watermarking Scheme for Authentication of Semi-regular Meshes\"</b>, "
        "Eurographics 2008 short paper.";
    switch (filter) {
        case FP_GENERATE_KEY:
            return "Writes a new meshseal key (a 32-byte secret from the operating system's random source, as 64 "
                   "hexadecimal digits) to <i>KeyFile</i>, created with mode 0600. An existing file is never "
                   "replaced. Keep the key: verification needs it." +
                   ref;
        case FP_SEAL:
            return "Seals the current mesh in place with a fragile watermark: only the odd vertices of its 1-to-4 "
                   "subdivision structure move, by less than about 0.1% of the bounding-box diagonal; "
                   "connectivity and vertex order are kept. The mesh must be a semi-regular triangle mesh (manifold, "
                   "consistently oriented, every vertex used). <i>Precision</i> is the precision the positions are "
                   "rounded to and re-verified at; this MeshLab stores float32, so choose float32 unless it was "
                   "built with MESHLAB_SCALAR=double. Save the mesh afterwards (PLY or OFF keep the seal)." +
                   ref;
        case FP_VERIFY:
            return "Verifies the current mesh blindly (no original needed) with the key in <i>KeyFile</i>. Valid "
                   "vertices become white with quality 1, invalid (tampered) vertices red with quality 0 and "
                   "selected. The log gives the verdict and the tampered regions. If <i>ReportFile</i> is not "
                   "empty, the JSON report of <tt>meshseal verify --json</tt> is written there." +
                   ref;
    }
    return QString();
}

// Filters > Quality Measure and Computations holds the three together (MeshLab refuses the
// Generic class); Verify is also under Color Creation and Processing and under Selection.
MeshFilterInterface::FilterClass FilterMeshsealPlugin::getClass(QAction* a) {
    if (ID(a) == FP_VERIFY)
        return FilterClass(MeshFilterInterface::Measure | MeshFilterInterface::VertexColoring |
                           MeshFilterInterface::Selection);
    return MeshFilterInterface::Measure;
}

MeshFilterInterface::FILTER_ARITY FilterMeshsealPlugin::filterArity(QAction* a) const {
    return ID(a) == FP_GENERATE_KEY ? NONE : SINGLE_MESH;
}

int FilterMeshsealPlugin::getRequirements(QAction* a) {
    return ID(a) == FP_VERIFY ? (MeshModel::MM_VERTCOLOR | MeshModel::MM_VERTQUALITY) : MeshModel::MM_NONE;
}

int FilterMeshsealPlugin::getPreConditions(QAction* a) const {
    return ID(a) == FP_GENERATE_KEY ? MeshModel::MM_NONE : MeshModel::MM_FACENUMBER;
}

int FilterMeshsealPlugin::postCondition(QAction* a) const {
    switch (ID(a)) {
        case FP_SEAL: return MeshModel::MM_VERTCOORD | MeshModel::MM_VERTNORMAL | MeshModel::MM_FACENORMAL;
        case FP_VERIFY:
            return MeshModel::MM_VERTCOLOR | MeshModel::MM_VERTQUALITY | MeshModel::MM_VERTFLAGSELECT;
        default: return MeshModel::MM_NONE;
    }
}

// MeshLab calls the MeshDocument overload (below), whose default forwards to this one with
// *md.mm(): a null dereference for Generate Key when no mesh is open. Both are overridden.
void FilterMeshsealPlugin::initParameterSet(QAction* a, MeshModel& m, RichParameterList& par) {
    MeshDocument* doc = m.parent;
    if (doc != nullptr) initParameterSet(a, *doc, par);
}

void FilterMeshsealPlugin::initParameterSet(QAction* a, MeshDocument& md, RichParameterList& par) {
    const QStringList key_exts = QStringList() << "*.hex" << "*.key" << "*";
    QString dir = QDir::homePath();
    if (md.mm() != nullptr && !md.mm()->fullName().isEmpty()) dir = md.mm()->pathName();
    switch (ID(a)) {
        case FP_GENERATE_KEY:
            par.addParam(RichSaveFile("KeyFile", dir + "/meshseal.key.hex", ".hex", "Key file",
                                      "Where to write the new key (64 hex digits, mode 0600). An existing file is "
                                      "never replaced."));
            break;
        case FP_SEAL:
            par.addParam(RichOpenFile("KeyFile", "", key_exts, "Key file",
                                      "The secret key: a file of 64 hexadecimal digits, as written by "
                                      "'meshseal: Generate Key' or 'meshseal keygen'."));
            par.addParam(RichEnum("Precision", 0, QStringList() << "float32" << "float64", "Precision",
                                  "The precision the sealed positions are rounded to and re-verified at. MeshLab "
                                  "stores float32 (float64 needs a MeshLab built with MESHLAB_SCALAR=double)."));
            break;
        case FP_VERIFY:
            par.addParam(RichOpenFile("KeyFile", "", key_exts, "Key file",
                                      "The key the mesh was sealed with (64 hexadecimal digits)."));
            par.addParam(RichSaveFile("ReportFile", "", ".json", "JSON report",
                                      "If not empty, the JSON report of 'meshseal verify --json' is written to "
                                      "this file."));
            break;
        default: break;
    }
}

bool FilterMeshsealPlugin::fail(const QString& message) {
    errorMessage = "meshseal: " + message;
    // meshlabserver 2020.09 prints the log but not errorMsg(): log it too.
    Log(GLLogStream::WARNING, "%s", qUtf8Printable(errorMessage));
    return false;
}

bool FilterMeshsealPlugin::applyFilter(QAction* filter, MeshDocument& md, const RichParameterList& par,
                                       vcg::CallBackPos* cb) {
    try {
        switch (ID(filter)) {
            case FP_GENERATE_KEY: return generateKey(par);
            case FP_SEAL: return seal(md, par, cb);
            case FP_VERIFY: return verify(md, par, cb);
        }
        return fail("unknown filter");
    } catch (const mv::Error& e) {
        return fail(QString::fromStdString(e.what()));
    } catch (const std::exception& e) {
        return fail(QString::fromStdString(e.what()));
    } catch (...) {
        return fail("unexpected error");
    }
}

bool FilterMeshsealPlugin::generateKey(const RichParameterList& par) {
    const QString path = par.getSaveFileName("KeyFile");
    if (path.isEmpty()) return fail("no key file given (parameter KeyFile)");
    mv::Keys keys = mv::Keys::generate();
    char hex[66];
    mv::check(meshseal_keys_export_hex(keys, hex, 65, nullptr));
    hex[64] = '\n';
    const QByteArray name = QFile::encodeName(path);
    int fd = ::open(name.constData(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0) {
        const int e = errno;
        wipe(hex, sizeof hex);
        if (e == EEXIST) return fail(path + ": the file exists; a key file is never replaced (choose another name)");
        return fail(path + ": cannot create the key file: " + QString::fromStdString(errno_text(e)));
    }
    size_t done = 0;
    int e = 0;
    while (done < 65) {
        ssize_t w = ::write(fd, hex + done, 65 - done);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            e = w < 0 ? errno : EIO;
            break;
        }
        done += size_t(w);
    }
    wipe(hex, sizeof hex);
    if (e == 0 && ::fsync(fd) != 0) e = errno;
    if (::close(fd) != 0 && e == 0) e = errno;
    if (e != 0) {
        ::unlink(name.constData());
        return fail(path + ": cannot write the key file: " + QString::fromStdString(errno_text(e)));
    }
    Log("meshseal: wrote a new key to %s (mode 0600)", qUtf8Printable(path));
    return true;
}

bool FilterMeshsealPlugin::seal(MeshDocument& md, const RichParameterList& par, vcg::CallBackPos* cb) {
    MeshModel* m = md.mm();
    if (m == nullptr) return fail("no current mesh");
    const int precision = par.getEnum("Precision") == 1 ? MESHSEAL_PRECISION_F64 : MESHSEAL_PRECISION_F32;
    if (precision == MESHSEAL_PRECISION_F64 && sizeof(Scalarm) < sizeof(double))
        return fail("this MeshLab stores positions as float32 (MESHLAB_SCALAR=float): a float64 seal would be "
                    "rounded away when written back; choose Precision float32");
    progress(cb, 0, "meshseal: reading the key");
    mv::Keys keys = read_key(par.getOpenFileName("KeyFile"));
    mv::Params params = mv::Params::calibrated();
    mv::check(meshseal_params_set_target_precision(params, precision));
    progress(cb, 10, "meshseal: sealing");
    const meshseal_seal_stats st = mv::seal(m->cm, keys, params);
    progress(cb, 90, "meshseal: updating normals");
    m->UpdateBoxAndNormals();
    Log("meshseal: sealed %s: %zu coarse edges (%zu resealed, %zu with phi, %zu components by the tie rule)",
        qUtf8Printable(m->label()), st.edges_sealed, st.edges_resealed, st.edges_with_phi, st.tie_broken_components);
    Log("meshseal: displacement over the bounding-box diagonal (%g): max %.3e, rms %.3e, mean %.3e", st.diagonal,
        st.max_displacement, st.rms_displacement, st.mean_displacement);
    Log("meshseal: precision %s, %d primitives, steps theta %g deg, r %g, phi %g deg", precision_name(st.precision).c_str(),
        st.primitives, st.step_theta_deg, st.step_r, st.step_phi_deg);
    progress(cb, 100, "meshseal: sealed");
    return true;
}

bool FilterMeshsealPlugin::verify(MeshDocument& md, const RichParameterList& par, vcg::CallBackPos* cb) {
    MeshModel* m = md.mm();
    if (m == nullptr) return fail("no current mesh");
    const QString report_path = par.getSaveFileName("ReportFile");
    progress(cb, 0, "meshseal: reading the key");
    mv::Keys keys = read_key(par.getOpenFileName("KeyFile"));
    progress(cb, 10, "meshseal: verifying");
    mv::Verdict v = mv::verify(m->cm, keys);
    // The report first: if it cannot be written the filter fails with the mesh unchanged.
    if (!report_path.isEmpty()) write_file(report_path, report_json(v, m->fullName().toStdString()));
    progress(cb, 90, "meshseal: marking the vertices");
    m->updateDataMask(MeshModel::MM_VERTCOLOR | MeshModel::MM_VERTQUALITY);
    mv::mark(m->cm, v);
    m->cm.svn = int(v.invalid_vertices.size());
    const meshseal_report_summary& s = v.summary;
    if (s.verdict == MESHSEAL_VERDICT_INDETERMINATE)
        Log("meshseal: %s is INDETERMINATE: no edge invalid, %zu of %zu coarse edges undecidable at the stored "
            "precision (not authentic; %zu vertices marked invalid, fail closed)",
            qUtf8Printable(m->label()), s.undecidable_edge_count, s.coarse_edge_count, s.invalid_vertex_count);
    else if (v.authentic)
        Log("meshseal: %s is AUTHENTIC: all %zu vertices valid (%zu coarse edges, %zu valid within the %s rounding "
            "tolerance)",
            qUtf8Printable(m->label()), s.vertex_count, s.coarse_edge_count, s.edges_needing_tolerance,
            precision_name(s.precision).c_str());
    else
        Log("meshseal: %s is TAMPERED: %zu of %zu vertices invalid (red, selected), %zu of %zu coarse edges, in %zu "
            "region(s)",
            qUtf8Printable(m->label()), s.invalid_vertex_count, s.vertex_count, s.invalid_edge_count,
            s.coarse_edge_count, s.region_count);
    if (s.likely_wrong_key) Log("meshseal: most edges fail with no spatial structure: likely the wrong key or settings");
    if (s.has_identity) Log("meshseal: seal identity %016llx", static_cast<unsigned long long>(s.identity));
    const size_t shown = 10;
    for (size_t g = 0; g < v.regions.size() && g < shown; ++g) {
        const mv::Region& r = v.regions[g];
        Log("meshseal:   region %zu: %zu vertices, bbox [%.4g, %.4g, %.4g] .. [%.4g, %.4g, %.4g]", g + 1,
            r.vertices.size(), r.bbox_min[0], r.bbox_min[1], r.bbox_min[2], r.bbox_max[0], r.bbox_max[1],
            r.bbox_max[2]);
    }
    if (v.regions.size() > shown) Log("meshseal:   ... and %zu more region(s)", v.regions.size() - shown);
    if (!report_path.isEmpty()) Log("meshseal: wrote the JSON report to %s", qUtf8Printable(report_path));
    progress(cb, 100, "meshseal: verified");
    return true;
}
