// A small helper for scripts/meshlab.sh (no dependencies beyond the C++ library):
//
//   meshtool move-patch IN.off OUT.off SEED RINGS FRACTION
//       moves the vertices within RINGS rings of vertex SEED (an index, or "front": the
//       vertex of largest z, which faces MeshLab's default camera) by FRACTION of the
//       bounding-box diagonal (a deterministic direction per vertex) and writes OUT.off
//       with the shortest text that reads back to each float32 coordinate (so the CLI
//       and MeshLab both read the same float32 positions). Prints the moved indices.
//   meshtool add-junk IN.off OUT.off K
//       inserts K unreferenced vertices spread through the vertex list (the faces are
//       renumbered): MeshLab's "Remove Unreferenced Vertices" then leaves deleted
//       vertices inside its vertex vector, which the plugin must skip.
//   meshtool red-vertices IN.ply
//       prints the indices of the vertices whose colour is pure red (255 0 0), as
//       "i, j, k" (the layout of the CLI's JSON arrays), and on stderr the counts of
//       red, white and other vertices. ascii and binary_little_endian PLY.
//   meshtool faces IN.ply
//       prints the vertex and face counts, then one line per face (its vertex indices):
//       the connectivity, to compare two files whose positions differ.
//   meshtool json-bits N
//       prints N doubles as 16 hex digits of their bits, one per line, from a fixed
//       generator: float32 values (many with the low mantissa bits clear, whose exact
//       decimal expansions end in a tie at 16 or 17 digits), random doubles and powers
//       of two (lopsided rounding intervals).
//   meshtool json-numbers
//       reads such lines on stdin and prints the plugin's JSON number for each
//       (../json_number.hpp), to compare with the CLI's (cli/examples/json_numbers.rs).
#include "../json_number.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

[[noreturn]] static void die(const std::string& m) {
    std::cerr << "meshtool: " << m << "\n";
    std::exit(2);
}

static std::string shortest(float x) {
    char buf[64];
    for (int p = 1; p <= 9; ++p) {
        std::snprintf(buf, sizeof buf, "%.*g", p, double(x));
        if (std::strtof(buf, nullptr) == x) break;
    }
    return buf;
}

struct Off {
    std::vector<float> p;
    std::vector<long> idx;
    long nv = 0, nf = 0;
};

static Off read_off(const char* in) {
    std::ifstream f(in);
    if (!f) die(std::string(in) + ": cannot open");
    std::string tok;
    auto next = [&]() -> std::string {
        for (;;) {
            if (!(f >> tok)) die(std::string(in) + ": unexpected end of file");
            if (tok[0] == '#') {
                std::getline(f, tok);
                continue;
            }
            return tok;
        }
    };
    if (next() != "OFF") die(std::string(in) + ": not an OFF file");
    const long nv = std::stol(next()), nf = std::stol(next());
    next();
    std::vector<float> p(3 * size_t(nv));
    for (auto& c : p) c = std::strtof(next().c_str(), nullptr);
    std::vector<long> idx;
    for (long i = 0; i < nf; ++i) {
        if (std::stol(next()) != 3) die("face " + std::to_string(i) + " is not a triangle");
        for (int k = 0; k < 3; ++k) idx.push_back(std::stol(next()));
        std::getline(f, tok);  // face colours, if any
    }
    Off o;
    o.p = std::move(p);
    o.idx = std::move(idx);
    o.nv = nv;
    o.nf = nf;
    return o;
}

static void write_off(const char* out, const std::vector<float>& p, const std::vector<long>& idx) {
    std::ofstream o(out);
    o << "OFF\n" << p.size() / 3 << " " << idx.size() / 3 << " 0\n";
    for (size_t i = 0; i < p.size(); i += 3)
        o << shortest(p[i]) << " " << shortest(p[i + 1]) << " " << shortest(p[i + 2]) << "\n";
    for (size_t t = 0; t < idx.size(); t += 3) o << "3 " << idx[t] << " " << idx[t + 1] << " " << idx[t + 2] << "\n";
    if (!o.flush()) die(std::string(out) + ": cannot write");
}

static int add_junk(const char* in, const char* out, long k) {
    Off m = read_off(in);
    if (k < 1 || k > m.nv) die("K out of range");
    std::vector<float> p;
    std::vector<long> where(static_cast<size_t>(m.nv));
    const long every = m.nv / k;
    long added = 0;
    for (long i = 0; i < m.nv; ++i) {
        if (i % every == 0 && added < k) {
            p.insert(p.end(), {1000.0f + float(added), -1000.0f, 0.5f});
            ++added;
        }
        where[size_t(i)] = long(p.size() / 3);
        p.insert(p.end(), {m.p[3 * size_t(i)], m.p[3 * size_t(i) + 1], m.p[3 * size_t(i) + 2]});
    }
    for (auto& v : m.idx) v = where[size_t(v)];
    write_off(out, p, m.idx);
    std::cout << added << " unreferenced vertices added\n";
    return 0;
}

static int move_patch(const char* in, const char* out, const std::string& seed_arg, int rings, double fraction) {
    Off m = read_off(in);
    std::vector<float>& p = m.p;
    const std::vector<long>& idx = m.idx;
    const long nv = m.nv;
    long seed = 0;
    if (seed_arg == "front") {
        for (long i = 1; i < nv; ++i)
            if (p[3 * size_t(i) + 2] > p[3 * size_t(seed) + 2]) seed = i;
    } else {
        seed = std::atol(seed_arg.c_str());
    }
    if (seed < 0 || seed >= nv) die("seed out of range");
    std::vector<std::vector<long>> adj(static_cast<size_t>(nv));
    for (size_t t = 0; t < idx.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            adj[size_t(idx[t + k])].push_back(idx[t + (k + 1) % 3]);
            adj[size_t(idx[t + (k + 1) % 3])].push_back(idx[t + k]);
        }
    std::vector<int> d(size_t(nv), -1);
    std::vector<long> front{seed}, patch{seed};
    d[size_t(seed)] = 0;
    for (int r = 1; r <= rings; ++r) {
        std::vector<long> nxt;
        for (long v : front)
            for (long w : adj[size_t(v)])
                if (d[size_t(w)] < 0) {
                    d[size_t(w)] = r;
                    nxt.push_back(w);
                    patch.push_back(w);
                }
        front.swap(nxt);
    }
    float lo[3] = {p[0], p[1], p[2]}, hi[3] = {p[0], p[1], p[2]};
    for (long i = 0; i < nv; ++i)
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::fmin(lo[k], p[3 * size_t(i) + k]);
            hi[k] = std::fmax(hi[k], p[3 * size_t(i) + k]);
        }
    const double diag = std::sqrt(double(hi[0] - lo[0]) * (hi[0] - lo[0]) + double(hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                  double(hi[2] - lo[2]) * (hi[2] - lo[2]));
    uint64_t state = 0x9E3779B97F4A7C15ull;
    auto rnd = [&]() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        return double(state >> 11) / double(1ull << 53) * 2.0 - 1.0;
    };
    for (long v : patch)
        for (int k = 0; k < 3; ++k) p[3 * size_t(v) + k] = float(p[3 * size_t(v) + k] + fraction * diag * rnd());
    write_off(out, p, idx);
    std::cout << patch.size() << " vertices moved\n";
    return 0;
}

static size_t type_size(const std::string& t) {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
    if (t == "double" || t == "float64") return 8;
    die("unknown PLY type " + t);
}

static double read_binary(const unsigned char* b, const std::string& t) {
    if (t == "uchar" || t == "uint8") return b[0];
    if (t == "char" || t == "int8") return double(int8_t(b[0]));
    if (t == "float" || t == "float32") {
        float x;
        std::memcpy(&x, b, 4);
        return x;
    }
    if (t == "double" || t == "float64") {
        double x;
        std::memcpy(&x, b, 8);
        return x;
    }
    if (t == "int" || t == "int32") {
        int32_t x;
        std::memcpy(&x, b, 4);
        return x;
    }
    if (t == "uint" || t == "uint32") {
        uint32_t x;
        std::memcpy(&x, b, 4);
        return x;
    }
    if (t == "short" || t == "int16") {
        int16_t x;
        std::memcpy(&x, b, 2);
        return x;
    }
    uint16_t x;
    std::memcpy(&x, b, 2);
    return x;
}

struct PlyHeader {
    std::string format;
    long nv = -1, nf = -1;
    std::vector<std::string> vtypes, vnames;
    std::string count_type, index_type;  // the face list
};

static PlyHeader read_ply_header(std::ifstream& f, const char* in) {
    PlyHeader h;
    std::string line, element;
    while (std::getline(f, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream s(line);
        std::string w;
        s >> w;
        if (w == "format") s >> h.format;
        if (w == "element") {
            long n;
            s >> element >> n;
            if (element == "vertex") h.nv = n;
            else if (element == "face") h.nf = n;
            else if (h.nv < 0) die("the vertex element must come first");
        }
        if (w == "property" && element == "vertex") {
            std::string t, name;
            s >> t;
            if (t == "list") die("list property in the vertex element");
            s >> name;
            h.vtypes.push_back(t);
            h.vnames.push_back(name);
        }
        if (w == "property" && element == "face") {
            std::string t;
            s >> t;
            if (t != "list" || !h.count_type.empty()) die("the face element must be one list");
            s >> h.count_type >> h.index_type;
        }
        if (w == "end_header") break;
    }
    if (h.nv < 0) die(std::string(in) + ": no vertex element");
    return h;
}

static int faces(const char* in) {
    std::ifstream f(in, std::ios::binary);
    if (!f) die(std::string(in) + ": cannot open");
    const PlyHeader h = read_ply_header(f, in);
    if (h.nf < 0) die(std::string(in) + ": no face element");
    std::cout << h.nv << " " << h.nf << "\n";
    if (h.format == "ascii") {
        std::string line;
        for (long v = 0; v < h.nv; ++v) std::getline(f >> std::ws, line);
        for (long i = 0; i < h.nf; ++i) {
            std::getline(f >> std::ws, line);
            std::cout << line << "\n";
        }
        return 0;
    }
    if (h.format != "binary_little_endian") die("unsupported PLY format " + h.format);
    size_t stride = 0;
    for (auto& t : h.vtypes) stride += type_size(t);
    f.seekg(std::streamoff(stride) * h.nv, std::ios::cur);
    const size_t cs = type_size(h.count_type), is = type_size(h.index_type);
    std::vector<unsigned char> b(8);
    for (long i = 0; i < h.nf; ++i) {
        if (!f.read(reinterpret_cast<char*>(b.data()), std::streamsize(cs))) die("truncated face list");
        const long n = long(read_binary(b.data(), h.count_type));
        std::cout << n;
        for (long k = 0; k < n; ++k) {
            if (!f.read(reinterpret_cast<char*>(b.data()), std::streamsize(is))) die("truncated face list");
            std::cout << " " << long(read_binary(b.data(), h.index_type));
        }
        std::cout << "\n";
    }
    return 0;
}

static int red_vertices(const char* in) {
    std::ifstream f(in, std::ios::binary);
    if (!f) die(std::string(in) + ": cannot open");
    std::string line, format;
    long nv = -1;
    bool in_vertex = false;
    std::vector<std::string> types, names;
    while (std::getline(f, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream s(line);
        std::string w;
        s >> w;
        if (w == "format") s >> format;
        if (w == "element") {
            std::string name;
            long n;
            s >> name >> n;
            in_vertex = name == "vertex";
            if (in_vertex) nv = n;
            else if (nv < 0) die("the vertex element must come first");
        }
        if (w == "property" && in_vertex) {
            std::string t, name;
            s >> t;
            if (t == "list") die("list property in the vertex element");
            s >> name;
            types.push_back(t);
            names.push_back(name);
        }
        if (w == "end_header") break;
    }
    if (nv < 0) die(std::string(in) + ": no vertex element");
    int ir = -1, ig = -1, ib = -1;
    for (size_t i = 0; i < names.size(); ++i) {
        if (names[i] == "red") ir = int(i);
        if (names[i] == "green") ig = int(i);
        if (names[i] == "blue") ib = int(i);
    }
    if (ir < 0 || ig < 0 || ib < 0) die(std::string(in) + ": no vertex colours");
    size_t stride = 0;
    for (auto& t : types) stride += type_size(t);
    std::vector<long> red;
    long white = 0, other = 0;
    std::vector<unsigned char> rec(stride);
    std::vector<double> val(types.size());
    for (long v = 0; v < nv; ++v) {
        if (format == "ascii") {
            for (auto& x : val)
                if (!(f >> x)) die("truncated vertex list");
        } else if (format == "binary_little_endian") {
            if (!f.read(reinterpret_cast<char*>(rec.data()), std::streamsize(stride))) die("truncated vertex list");
            size_t off = 0;
            for (size_t i = 0; i < types.size(); ++i) {
                val[i] = read_binary(rec.data() + off, types[i]);
                off += type_size(types[i]);
            }
        } else {
            die("unsupported PLY format " + format);
        }
        const double r = val[size_t(ir)], g = val[size_t(ig)], b = val[size_t(ib)];
        if (r == 255 && g == 0 && b == 0) red.push_back(v);
        else if (r == 255 && g == 255 && b == 255) ++white;
        else ++other;
    }
    for (size_t i = 0; i < red.size(); ++i) std::cout << (i ? ", " : "") << red[i];
    std::cout << "\n";
    std::cerr << "red " << red.size() << " white " << white << " other " << other << "\n";
    return 0;
}

static int json_bits(long n) {
    uint64_t s = 0x9e3779b97f4a7c15ull;  // xorshift64
    auto next = [&s] {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        return s;
    };
    for (long i = 0; i < n;) {
        const uint64_t r = next();
        double x = 0;
        switch (i % 4) {
            case 0: {
                const uint32_t b = uint32_t(r) & ~uint32_t(0x7f);
                float f;
                std::memcpy(&f, &b, 4);
                x = f;
                break;
            }
            case 1: {
                const uint32_t b = uint32_t(r);
                float f;
                std::memcpy(&f, &b, 4);
                x = f;
                break;
            }
            case 2: std::memcpy(&x, &r, 8); break;
            default: x = std::ldexp((r >> 40) & 1 ? -1.0 : 1.0, int(r % 2000) - 1000); break;
        }
        if (!std::isfinite(x)) continue;
        uint64_t b;
        std::memcpy(&b, &x, 8);
        std::printf("%016llx\n", (unsigned long long)b);
        ++i;
    }
    return 0;
}

static int json_numbers() {
    std::string line;
    while (std::getline(std::cin, line)) {
        const uint64_t b = std::strtoull(line.c_str(), nullptr, 16);
        double x;
        std::memcpy(&x, &b, 8);
        std::cout << meshseal_json::number(x) << "\n";
    }
    return 0;
}

int main(int argc, char** argv) {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "move-patch" && argc == 7) return move_patch(argv[2], argv[3], argv[4], std::atoi(argv[5]), std::atof(argv[6]));
    if (mode == "add-junk" && argc == 5) return add_junk(argv[2], argv[3], std::atol(argv[4]));
    if (mode == "red-vertices" && argc == 3) return red_vertices(argv[2]);
    if (mode == "faces" && argc == 3) return faces(argv[2]);
    if (mode == "json-bits" && argc == 3) return json_bits(std::atol(argv[2]));
    if (mode == "json-numbers" && argc == 2) return json_numbers();
    std::cerr << "usage: meshtool move-patch IN.off OUT.off SEED RINGS FRACTION | add-junk IN.off OUT.off K | red-vertices IN.ply | faces IN.ply | json-bits N | json-numbers\n";
    return 2;
}
