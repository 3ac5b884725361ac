/* A bumpy icosphere in plain C, for the C tests and the consumer example:
 * an icosahedron subdivided 1-to-4 `levels` times, every new vertex projected
 * onto a bumpy sphere, so the mesh is semi-regular with non-zero wavelet
 * coefficients. 10 * 4^levels + 2 vertices, 20 * 4^levels triangles. */
#ifndef MESHSEAL_TEST_SPHERE_H
#define MESHSEAL_TEST_SPHERE_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct test_sphere {
    double *xyz;       /* 3 * vertex_count */
    uint32_t *indices; /* 3 * face_count */
    size_t vertex_count;
    size_t face_count;
} test_sphere;

static void test_sphere_surface(double *p) {
    double n = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    double x = p[0] / n, y = p[1] / n, z = p[2] / n;
    double r = 1.0 + 0.04 * sin(3.0 * x + 1.0) * cos(2.0 * y - 0.5) + 0.03 * sin(5.0 * z + 0.3);
    p[0] = x * r;
    p[1] = y * r;
    p[2] = z * r;
}

/* Index of the midpoint vertex of edge (a, b), created on first use. The edge
 * table is open addressing over (min, max) keys. */
static uint32_t test_sphere_mid(test_sphere *s, uint64_t *keys, uint32_t *vals, size_t cap, uint32_t a,
                                uint32_t b) {
    uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
    uint64_t key = ((uint64_t)lo << 32 | hi) + 1;
    size_t h = (size_t)((key * 0x9E3779B97F4A7C15ull) >> 20) % cap;
    while (keys[h] != 0 && keys[h] != key) h = (h + 1) % cap;
    if (keys[h] == key) return vals[h];
    uint32_t v = (uint32_t)s->vertex_count++;
    for (int k = 0; k < 3; ++k) s->xyz[3 * v + k] = 0.5 * (s->xyz[3 * a + k] + s->xyz[3 * b + k]);
    test_sphere_surface(&s->xyz[3 * v]);
    keys[h] = key;
    vals[h] = v;
    return v;
}

/* Returns 0 on success (free with test_sphere_free). */
static int test_sphere_make(unsigned levels, test_sphere *s) {
    static const double t = 1.6180339887498949;
    static const double P[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    static const uint32_t T[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                      {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                      {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                      {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
    size_t vmax = 10 * ((size_t)1 << (2 * levels)) + 2, fmax = 20 * ((size_t)1 << (2 * levels));
    memset(s, 0, sizeof *s);
    s->xyz = (double *)malloc(3 * vmax * sizeof(double));
    s->indices = (uint32_t *)malloc(3 * fmax * sizeof(uint32_t));
    uint32_t *next = (uint32_t *)malloc(3 * fmax * sizeof(uint32_t));
    size_t cap = 4 * fmax;
    uint64_t *keys = (uint64_t *)malloc(cap * sizeof(uint64_t));
    uint32_t *vals = (uint32_t *)malloc(cap * sizeof(uint32_t));
    if (!s->xyz || !s->indices || !next || !keys || !vals) {
        free(next), free(keys), free(vals);
        return -1;
    }
    memcpy(s->xyz, P, sizeof P);
    for (int v = 0; v < 12; ++v) test_sphere_surface(&s->xyz[3 * v]);
    memcpy(s->indices, T, sizeof T);
    s->vertex_count = 12;
    s->face_count = 20;
    for (unsigned l = 0; l < levels; ++l) {
        memset(keys, 0, cap * sizeof(uint64_t));
        for (size_t f = 0; f < s->face_count; ++f) {
            uint32_t a = s->indices[3 * f], b = s->indices[3 * f + 1], c = s->indices[3 * f + 2];
            uint32_t ab = test_sphere_mid(s, keys, vals, cap, a, b);
            uint32_t bc = test_sphere_mid(s, keys, vals, cap, b, c);
            uint32_t ca = test_sphere_mid(s, keys, vals, cap, c, a);
            uint32_t q[4][3] = {{a, ab, ca}, {ab, b, bc}, {ca, bc, c}, {ab, bc, ca}};
            memcpy(&next[12 * f], q, sizeof q);
        }
        s->face_count *= 4;
        memcpy(s->indices, next, 3 * s->face_count * sizeof(uint32_t));
    }
    free(next), free(keys), free(vals);
    return 0;
}

static void test_sphere_free(test_sphere *s) {
    free(s->xyz);
    free(s->indices);
    memset(s, 0, sizeof *s);
}

#endif
