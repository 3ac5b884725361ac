// The CLI's JSON numbers in C++, so the plugin's report can equal `meshseal verify
// --json` byte for byte. Rust's `{}` of a finite f64 writes the fewest significant
// digits that read back to the same double; among candidates of that length the one
// nearest the double's exact value; an exact tie rounds away from zero; no exponent.
// printf alone is not enough: "%.*e" rounds ties to even, so a float32 coordinate
// such as -0.88953399658203125 came out ...312 where Rust writes ...313.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace meshseal_json {

// The exact decimal expansion of |x| (x finite, not 0): its significant digits
// (at least 18) and the power of ten of the first one. glibc's printf prints exact
// digits when asked for enough: x = m 2^e with m odd has the digits of m 5^-e
// (e < 0) or of m 2^e, so about log10 m + |e| log10 5 of them, never more than 767.
inline void exact_digits(double x, std::string& digits, int& exp10) {
    int e = 0;
    double m = std::frexp(std::fabs(x), &e) * 9007199254740992.0;  // 2^53: m is an integer
    e -= 53;
    while (std::fmod(m, 2.0) == 0) {
        m /= 2;
        ++e;
    }
    const double count = std::log10(m) + (e < 0 ? -e * std::log10(5.0) : e * std::log10(2.0));
    const int precision = std::max(18, int(count) + 2);
    std::string buf(size_t(precision) + 16, '\0');
    const int n = std::snprintf(&buf[0], buf.size(), "%.*e", precision, std::fabs(x));
    buf.resize(size_t(n));
    const size_t at = buf.find('e');
    digits.clear();
    for (size_t k = 0; k < at; ++k)
        if (buf[k] != '.') digits += buf[k];
    exp10 = std::atoi(buf.c_str() + at + 1);
}

// The first p digits, plus one unit in the last place if `up` (a carry may add a digit).
inline std::string cut(const std::string& digits, size_t p, bool up, int& exp10) {
    std::string d = digits.substr(0, p);
    if (up) {
        size_t k = p;
        while (k > 0 && d[k - 1] == '9') d[--k] = '0';
        if (k == 0) {
            d.insert(d.begin(), '1');
            d.pop_back();
            ++exp10;
        } else {
            ++d[k - 1];
        }
    }
    return d;
}

inline bool reads_back(const std::string& d, int exp10, double ax) {
    const std::string t = d.substr(0, 1) + "." + d.substr(1) + "e" + std::to_string(exp10);
    return std::strtod(t.c_str(), nullptr) == ax;
}

inline std::string number(double x) {
    if (!std::isfinite(x)) return "null";
    if (x == 0) return std::signbit(x) ? "-0" : "0";
    const double ax = std::fabs(x);
    std::string all;
    int e0 = 0;
    exact_digits(x, all, e0);
    std::string digits;
    int exp10 = e0;
    for (size_t p = 1; p <= 17; ++p) {
        // Nearest first (a dropped part of half or more rounds up: ties away from
        // zero), then the neighbour on the other side: near a power of two the
        // interval that reads back is lopsided and may hold only the farther one.
        const bool nearest_up = all[p] >= '5';
        int e1 = e0, e2 = e0;
        const std::string a = cut(all, p, nearest_up, e1);
        if (reads_back(a, e1, ax)) {
            digits = a;
            exp10 = e1;
            break;
        }
        const std::string b = cut(all, p, !nearest_up, e2);
        if (reads_back(b, e2, ax)) {
            digits = b;
            exp10 = e2;
            break;
        }
    }
    while (digits.size() > 1 && digits.back() == '0') digits.pop_back();
    std::string out;
    if (exp10 >= 0) {
        const size_t int_len = size_t(exp10) + 1;
        if (digits.size() <= int_len)
            out = digits + std::string(int_len - digits.size(), '0');
        else
            out = digits.substr(0, int_len) + "." + digits.substr(int_len);
    } else {
        out = "0." + std::string(size_t(-exp10 - 1), '0') + digits;
    }
    return (x < 0 ? "-" : "") + out;
}

}  // namespace meshseal_json
