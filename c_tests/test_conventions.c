/* C99 test of the conventions of include/meshseal.h (compiled with -std=c99
 * -pedantic -Werror, which also proves the header is C99-clean):
 *   - a successful *_free leaves the last error alone;
 *   - every copy-out accepts (NULL, 0) as a size query, reports `needed`, and
 *     writes nothing unless everything fits: each capacity 0..needed is tried in
 *     an exactly sized malloc buffer (ASan sees any overrun) filled with canaries;
 *   - caller-allocated structs honour struct_size;
 *   - strided positions in and out;
 *   - parameters to and from a string, exactly;
 *   - meshseal_mesh_analyze() on semi-regular, non-semi-regular and non-manifold meshes;
 *   - a caught panic prints nothing on stderr;
 *   - the error family helper and the named sizes.
 * Exit status 0 when every check passes. */
#define _POSIX_C_SOURCE 200809L /* dup, dup2, fileno */
#include "common/check.h"
#include "common/test_sphere.h"

#include <stdint.h>
#include <stdlib.h>
#include <unistd.h>

#define CANARY 0xA5

/* One copy-out function, bound to its arguments: `f(ctx, buf, capacity, needed)`. */
typedef int32_t (*copy_fn)(const void *ctx, void *buf, size_t capacity, size_t *needed);

static int all_canary(const unsigned char *p, size_t n) {
    for (size_t i = 0; i < n; ++i)
        if (p[i] != CANARY) return 0;
    return 1;
}

/* The whole copy-out contract of `f`, whose elements are `elem` bytes. Returns
 * the number of elements needed (and the full data in *data, to be freed, when
 * data is not NULL). */
static size_t check_copy_out(const char *what, copy_fn f, const void *ctx, size_t elem, void **data) {
    size_t needed = (size_t)-1, again = (size_t)-1;
    int32_t rc = f(ctx, NULL, 0, &needed);
    CHECK(needed != (size_t)-1);
    CHECK(rc == (needed == 0 ? MESHSEAL_OK : MESHSEAL_E_BUFFER_TOO_SMALL));
    CHECK(meshseal_last_error_code() == rc);
    CHECK(f(ctx, NULL, 0, NULL) == rc); /* needed may be NULL */
    if (needed > 0) CHECK(f(ctx, NULL, 1, &again) == MESHSEAL_E_NULL_POINTER);
    /* The full data, once, in a buffer with room to spare: the spare stays untouched. */
    const size_t spare = 3;
    unsigned char *full = (unsigned char *)malloc((needed + spare) * elem);
    memset(full, CANARY, (needed + spare) * elem);
    again = 0;
    CHECK(f(ctx, full, needed + spare, &again) == MESHSEAL_OK && again == needed);
    CHECK(all_canary(full + needed * elem, spare * elem));
    /* Every capacity up to needed, each in an exactly sized heap buffer. */
    int sweep_ok = 1;
    for (size_t cap = 0; cap <= needed; ++cap) {
        unsigned char *buf = (unsigned char *)malloc(cap * elem > 0 ? cap * elem : 1);
        memset(buf, CANARY, cap * elem);
        size_t n = 0;
        rc = f(ctx, buf, cap, &n);
        sweep_ok &= n == needed;
        if (cap < needed)
            sweep_ok &= rc == MESHSEAL_E_BUFFER_TOO_SMALL && all_canary(buf, cap * elem) &&
                        meshseal_last_error_code() == MESHSEAL_E_BUFFER_TOO_SMALL;
        else
            sweep_ok &= rc == MESHSEAL_OK && memcmp(buf, full, needed * elem) == 0;
        free(buf);
    }
    if (!sweep_ok) fprintf(stderr, "capacity sweep of %s failed\n", what);
    CHECK(sweep_ok);
    if (data)
        *data = full;
    else
        free(full);
    return needed;
}

/* Adapters binding each copy-out function to its handle (and index). */
typedef struct bound {
    const void *handle;
    size_t index;
    size_t stride;
} bound;
#define B(ctx) ((const bound *)(ctx))
static int32_t c_hex(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_keys_export_hex((const meshseal_keys *)B(c)->handle, (char *)b, n, nd);
}
static int32_t c_secret(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_keys_export_secret((const meshseal_keys *)B(c)->handle, (uint8_t *)b, n, nd);
}
static int32_t c_pos32(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_mesh_positions_f32((const meshseal_mesh *)B(c)->handle, (float *)b, n, nd);
}
static int32_t c_pos64(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_mesh_positions_f64((const meshseal_mesh *)B(c)->handle, (double *)b, n, nd);
}
static int32_t c_pos32s(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_mesh_positions_f32_strided((const meshseal_mesh *)B(c)->handle, (float *)b, B(c)->stride, n, nd);
}
static int32_t c_pos64s(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_mesh_positions_f64_strided((const meshseal_mesh *)B(c)->handle, (double *)b, B(c)->stride, n, nd);
}
static int32_t c_tris(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_mesh_triangles((const meshseal_mesh *)B(c)->handle, (uint32_t *)b, n, nd);
}
static int32_t c_vvalid(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_report_vertex_validity((const meshseal_report *)B(c)->handle, (uint8_t *)b, n, nd);
}
static int32_t c_invalid(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_report_invalid_vertices((const meshseal_report *)B(c)->handle, (uint32_t *)b, n, nd);
}
static int32_t c_evalid(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_report_edge_validity((const meshseal_report *)B(c)->handle, (uint8_t *)b, n, nd);
}
static int32_t c_edges(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_report_edges((const meshseal_report *)B(c)->handle, (uint32_t *)b, n, nd);
}
static int32_t c_region(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_report_region_vertices((const meshseal_report *)B(c)->handle, B(c)->index, (uint32_t *)b, n, nd);
}
static int32_t c_params(const void *c, void *b, size_t n, size_t *nd) {
    return meshseal_params_to_string((const meshseal_params *)B(c)->handle, (char *)b, n, nd);
}

static meshseal_mesh *sphere_mesh(const test_sphere *s) {
    meshseal_mesh *m = NULL;
    OK(meshseal_mesh_new_f64(s->xyz, s->vertex_count, s->indices, s->face_count, &m));
    return m;
}

/* ------------------------------------------------------------ last error */
static void test_free_keeps_last_error(void) {
    meshseal_keys *k = make_keys();
    meshseal_params *p = NULL;
    OK(meshseal_params_new_calibrated(&p));
    test_sphere s;
    CHECK(test_sphere_make(1, &s) == 0);
    meshseal_mesh *m = sphere_mesh(&s);
    meshseal_report *r = NULL;
    OK(meshseal_verify(m, k, NULL, &r));

    /* The cleanup-then-report pattern: fail, free everything, then print. */
    EXPECT(meshseal_keys_generate(NULL), MESHSEAL_E_NULL_POINTER);
    char msg[256];
    CHECK(meshseal_last_error_copy(msg, sizeof msg, NULL) == MESHSEAL_OK && msg[0] != '\0');
    FREED(meshseal_report_free(NULL));
    FREED(meshseal_mesh_free(NULL));
    FREED(meshseal_keys_free(NULL));
    FREED(meshseal_params_free(NULL));
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(m));
    FREED(meshseal_keys_free(k));
    FREED(meshseal_params_free(p));
    CHECK(meshseal_last_error_code() == MESHSEAL_E_NULL_POINTER);
    CHECK(strcmp(meshseal_last_error_message(), msg) == 0);
    /* A failed free does record its own error. */
    EXPECT(meshseal_keys_free(k), MESHSEAL_E_INVALID_HANDLE);
    test_sphere_free(&s);
}

/* --------------------------------------------------- buffers and queries */
static void test_copy_out(void) {
    test_sphere s;
    CHECK(test_sphere_make(1, &s) == 0);
    const size_t nv = s.vertex_count;
    meshseal_keys *k = make_keys();
    meshseal_mesh *m = sphere_mesh(&s);
    bound b = {k, 0, 0};
    CHECK(check_copy_out("hex", c_hex, &b, 1, NULL) == MESHSEAL_SECRET_HEX_SIZE);
    CHECK(check_copy_out("secret", c_secret, &b, 1, NULL) == MESHSEAL_SECRET_BYTES);
    b.handle = m;
    CHECK(check_copy_out("positions_f32", c_pos32, &b, sizeof(float), NULL) == 3 * nv);
    CHECK(check_copy_out("positions_f64", c_pos64, &b, sizeof(double), NULL) == 3 * nv);
    CHECK(check_copy_out("triangles", c_tris, &b, sizeof(uint32_t), NULL) == 3 * s.face_count);
    b.stride = 20;
    CHECK(check_copy_out("positions_f32_strided", c_pos32s, &b, 1, NULL) == (nv - 1) * 20 + 12);
    b.stride = 24;
    CHECK(check_copy_out("positions_f64_strided", c_pos64s, &b, 1, NULL) == (nv - 1) * 24 + 24);

    /* An authentic report: the empty lists take (NULL, 0), as an empty std::vector gives. */
    OK(meshseal_seal(m, k, NULL, NULL));
    meshseal_report *r = NULL;
    OK(meshseal_verify(m, k, NULL, &r));
    size_t n = 99;
    OK(meshseal_report_invalid_vertices(r, NULL, 0, &n));
    CHECK(n == 0);
    OK(meshseal_report_invalid_vertices(r, NULL, 0, NULL));
    b.handle = r;
    CHECK(check_copy_out("invalid_vertices (authentic)", c_invalid, &b, sizeof(uint32_t), NULL) == 0);
    CHECK(check_copy_out("vertex_validity", c_vvalid, &b, 1, NULL) == nv);
    size_t ne = check_copy_out("edges", c_edges, &b, sizeof(uint32_t), NULL);
    CHECK(ne == 3 * (nv - 12));
    CHECK(check_copy_out("edge_validity", c_evalid, &b, 1, NULL) == ne / 3);
    FREED(meshseal_report_free(r));

    /* A tampered report: regions and the invalid list. */
    float *f = (float *)malloc(3 * nv * sizeof(float));
    OK(meshseal_mesh_positions_f32(m, f, 3 * nv, NULL));
    f[3 * 30 + 2] += 0.05f;
    meshseal_mesh *t = NULL;
    OK(meshseal_mesh_new_f32(f, nv, s.indices, s.face_count, &t));
    OK(meshseal_verify(t, k, NULL, &r));
    meshseal_report_summary sum = {.struct_size = sizeof sum};
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(!sum.authentic && sum.region_count >= 1);
    b.handle = r;
    CHECK(check_copy_out("invalid_vertices (tampered)", c_invalid, &b, sizeof(uint32_t), NULL) ==
          sum.invalid_vertex_count);
    for (size_t g = 0; g < sum.region_count; ++g) {
        meshseal_region reg = {.struct_size = sizeof reg};
        OK(meshseal_report_region(r, g, &reg));
        b.index = g;
        CHECK(check_copy_out("region_vertices", c_region, &b, sizeof(uint32_t), NULL) == reg.vertex_count);
    }
    n = 7;
    EXPECT(meshseal_report_region_vertices(r, sum.region_count, NULL, 0, &n), MESHSEAL_E_INVALID_ARGUMENT);
    CHECK(n == 7); /* not written for a bad index */
    /* A misaligned `needed` is refused before anything is written. */
    union {
        size_t align;
        unsigned char b[2 * sizeof(size_t)];
    } raw;
    EXPECT(meshseal_report_vertex_validity(r, NULL, 0, (size_t *)(void *)(raw.b + 1)), MESHSEAL_E_INVALID_ARGUMENT);
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(t));
    FREED(meshseal_mesh_free(m));
    FREED(meshseal_keys_free(k));
    free(f);
    test_sphere_free(&s);
}

/* ---------------------------------------------------------- struct_size */
static void test_struct_size(void) {
    test_sphere s;
    CHECK(test_sphere_make(1, &s) == 0);
    meshseal_keys *k = make_keys();
    meshseal_mesh *m = sphere_mesh(&s);
    meshseal_report *r = NULL;
    OK(meshseal_verify(m, k, NULL, &r));

    /* Not set (0) or too small: refused, nothing written. */
    meshseal_report_summary sum;
    memset(&sum, CANARY, sizeof sum);
    sum.struct_size = 0;
    EXPECT(meshseal_report_get_summary(r, &sum), MESHSEAL_E_INVALID_ARGUMENT);
    CHECK(contains(meshseal_last_error_message(), "struct_size"));
    sum.struct_size = sizeof sum - 1;
    EXPECT(meshseal_report_get_summary(r, &sum), MESHSEAL_E_INVALID_ARGUMENT);
    CHECK(all_canary((const unsigned char *)&sum + sizeof(size_t), sizeof sum - sizeof(size_t)));
    /* A newer caller's larger struct: the library writes its own fields and not past them. */
    struct {
        meshseal_report_summary s;
        unsigned char later[32];
    } big;
    memset(&big, CANARY, sizeof big);
    big.s.struct_size = sizeof big;
    OK(meshseal_report_get_summary(r, &big.s));
    CHECK(big.s.struct_size == sizeof big && big.s.vertex_count == s.vertex_count);
    CHECK(all_canary(big.later, sizeof big.later));

    meshseal_seal_stats st;
    memset(&st, 0, sizeof st);
    EXPECT(meshseal_seal(m, k, NULL, &st), MESHSEAL_E_INVALID_ARGUMENT); /* refused before sealing */
    meshseal_report *again = NULL;
    OK(meshseal_verify(m, k, NULL, &again));
    bool auth = true;
    OK(meshseal_report_authentic(again, &auth));
    CHECK(!auth); /* the mesh was not sealed */
    FREED(meshseal_report_free(again));
    st.struct_size = sizeof st;
    OK(meshseal_seal(m, k, NULL, &st));
    CHECK(st.struct_size == sizeof st && st.edges_sealed == s.vertex_count - 12);

    meshseal_region reg = {.struct_size = 0};
    meshseal_mesh_info info = {.struct_size = 0};
    EXPECT(meshseal_mesh_analyze(m, &info), MESHSEAL_E_INVALID_ARGUMENT);
    EXPECT(meshseal_report_region(r, 0, &reg), MESHSEAL_E_INVALID_ARGUMENT); /* no region, bad index */
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(m));
    FREED(meshseal_keys_free(k));
    test_sphere_free(&s);
}

/* --------------------------------------------------------------- stride */
typedef struct vertex32 {
    float normal[3];
    float pos[3];
    uint32_t colour;
} vertex32;

static void test_stride(void) {
    test_sphere s;
    CHECK(test_sphere_make(2, &s) == 0);
    const size_t nv = s.vertex_count;
    meshseal_keys *k = make_keys();
    meshseal_mesh *packed = sphere_mesh(&s);
    OK(meshseal_seal(packed, k, NULL, NULL));
    float *want32 = (float *)malloc(3 * nv * sizeof(float));
    double *want64 = (double *)malloc(3 * nv * sizeof(double));
    OK(meshseal_mesh_positions_f32(packed, want32, 3 * nv, NULL));
    OK(meshseal_mesh_positions_f64(packed, want64, 3 * nv, NULL));

    /* float32 inside an interleaved vertex struct (positions at offset 12). */
    vertex32 *vb = (vertex32 *)malloc(nv * sizeof(vertex32));
    for (size_t i = 0; i < nv; ++i) {
        for (int c = 0; c < 3; ++c) {
            vb[i].normal[c] = -1.0f;
            vb[i].pos[c] = (float)s.xyz[3 * i + c];
        }
        vb[i].colour = 0xdeadbeefu ^ (uint32_t)i;
    }
    meshseal_mesh *m = NULL;
    OK(meshseal_mesh_new_f32_strided(vb[0].pos, nv, sizeof(vertex32), s.indices, s.face_count, &m));
    OK(meshseal_seal(m, k, NULL, NULL));
    size_t needed = 0;
    OK(meshseal_mesh_positions_f32_strided(m, vb[0].pos, sizeof(vertex32),
                                           nv * sizeof(vertex32) - offsetof(vertex32, pos), &needed));
    CHECK(needed == (nv - 1) * sizeof(vertex32) + 12);
    int same = 1, untouched = 1;
    for (size_t i = 0; i < nv; ++i) {
        for (int c = 0; c < 3; ++c) {
            same &= vb[i].pos[c] == want32[3 * i + c]; /* sealing the strided mesh = sealing the packed one */
            untouched &= vb[i].normal[c] == -1.0f;
        }
        untouched &= vb[i].colour == (0xdeadbeefu ^ (uint32_t)i);
    }
    CHECK(same);
    CHECK(untouched);
    FREED(meshseal_mesh_free(m));

    /* float64 at an odd stride and an odd address (no alignment required). */
    const size_t stride = 29;
    unsigned char *bytes = (unsigned char *)malloc(1 + nv * stride);
    memset(bytes, 0x5c, 1 + nv * stride);
    for (size_t i = 0; i < nv; ++i) memcpy(bytes + 1 + i * stride, &s.xyz[3 * i], 24);
    OK(meshseal_mesh_new_f64_strided((const double *)(const void *)(bytes + 1), nv, stride, s.indices,
                                     s.face_count, &m));
    OK(meshseal_seal(m, k, NULL, NULL));
    OK(meshseal_mesh_positions_f64_strided(m, (double *)(void *)(bytes + 1), stride, nv * stride, NULL));
    same = 1;
    untouched = bytes[0] == 0x5c;
    for (size_t i = 0; i < nv; ++i) {
        double p[3];
        memcpy(p, bytes + 1 + i * stride, 24);
        for (int c = 0; c < 3; ++c) same &= p[c] == want64[3 * i + c];
        for (size_t j = 24; j < stride && 1 + i * stride + j < 1 + nv * stride; ++j)
            untouched &= bytes[1 + i * stride + j] == 0x5c;
    }
    CHECK(same);
    CHECK(untouched);

    /* Errors: a stride below one triple, NULL, overflow. */
    meshseal_mesh *x = (meshseal_mesh *)(uintptr_t)1;
    EXPECT(meshseal_mesh_new_f32_strided(vb[0].pos, nv, 11, s.indices, s.face_count, &x), MESHSEAL_E_INVALID_ARGUMENT);
    CHECK(x == NULL && contains(meshseal_last_error_message(), "stride"));
    EXPECT(meshseal_mesh_new_f64_strided((const double *)(const void *)bytes, nv, 23, s.indices, s.face_count, &x),
           MESHSEAL_E_INVALID_ARGUMENT);
    EXPECT(meshseal_mesh_new_f32_strided(NULL, nv, 12, s.indices, s.face_count, &x), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_new_f32_strided(vb[0].pos, SIZE_MAX / 16, 16, s.indices, s.face_count, &x),
           MESHSEAL_E_TOO_LARGE);
    EXPECT(meshseal_mesh_positions_f32_strided(m, NULL, 8, 0, NULL), MESHSEAL_E_INVALID_ARGUMENT);
    EXPECT(meshseal_mesh_positions_f64_strided(m, NULL, stride, 0, &needed), MESHSEAL_E_BUFFER_TOO_SMALL);
    CHECK(needed == (nv - 1) * stride + 24);
    FREED(meshseal_mesh_free(m));
    FREED(meshseal_mesh_free(packed));
    FREED(meshseal_keys_free(k));
    free(vb), free(bytes), free(want32), free(want64);
    test_sphere_free(&s);
}

/* --------------------------------------------------------- params text */
static char *params_text(const meshseal_params *p) {
    size_t n = 0;
    EXPECT(meshseal_params_to_string(p, NULL, 0, &n), MESHSEAL_E_BUFFER_TOO_SMALL);
    char *t = (char *)malloc(n);
    OK(meshseal_params_to_string(p, t, n, NULL));
    CHECK(strlen(t) + 1 == n);
    return t;
}

static void test_params_string(void) {
    meshseal_params *p = NULL, *back = NULL;
    OK(meshseal_params_new_paper(&p));
    OK(meshseal_params_set_step_r(p, 0.1 + 0.2));
    OK(meshseal_params_set_step_theta_deg(p, 45.123456789012345));
    OK(meshseal_params_set_tolerance_factor(p, 3.0000000000000004));
    OK(meshseal_params_set_primitives(p, MESHSEAL_PRIMITIVES_THREE));
    OK(meshseal_params_set_threads(p, 0));
    char *t = params_text(p);
    CHECK(contains(t, "symbols=32;") && contains(t, "step_r=0.30000000000000004;"));
    CHECK(contains(t, "normalization=edge_length") && contains(t, "target_precision=f64"));
    OK(meshseal_params_from_string(t, &back));
    char *t2 = params_text(back);
    CHECK(strcmp(t, t2) == 0);
    double a = 0, b = 0;
    OK(meshseal_params_get_step_r(back, &a));
    CHECK(a == 0.1 + 0.2);
    OK(meshseal_params_get_step_theta_deg(back, &a));
    OK(meshseal_params_get_step_theta_deg(p, &b));
    CHECK(a == b);
    OK(meshseal_params_get_tolerance_factor(back, &a));
    CHECK(a == 3.0000000000000004);
    uint32_t u = 9;
    OK(meshseal_params_get_threads(back, &u));
    CHECK(u == 0);
    bound bd = {p, 0, 0};
    CHECK(check_copy_out("params_to_string", c_params, &bd, 1, NULL) == strlen(t) + 1);
    FREED(meshseal_params_free(back));

    /* "" is the calibrated set; a partial text changes only its keys. */
    meshseal_params *cal = NULL;
    OK(meshseal_params_new_calibrated(&cal));
    char *tc = params_text(cal);
    OK(meshseal_params_from_string("", &back));
    char *te = params_text(back);
    CHECK(strcmp(tc, te) == 0);
    FREED(meshseal_params_free(back));
    OK(meshseal_params_from_string(" symbols = 16 ;", &back));
    OK(meshseal_params_get_symbols(back, &u));
    CHECK(u == 16);
    FREED(meshseal_params_free(back));

    /* Errors name the key; *out is NULL. */
    back = (meshseal_params *)(uintptr_t)1;
    EXPECT(meshseal_params_from_string("symbols=32;colour=red", &back), MESHSEAL_E_INVALID_PARAMETER);
    CHECK(back == NULL && contains(meshseal_last_error_message(), "colour"));
    EXPECT(meshseal_params_from_string("step_r=2", &back), MESHSEAL_E_INVALID_PARAMETER);
    CHECK(contains(meshseal_last_error_message(), "step_r"));
    EXPECT(meshseal_params_from_string("symbols=16;symbols=32", &back), MESHSEAL_E_INVALID_PARAMETER);
    EXPECT(meshseal_params_from_string("primitives=4", &back), MESHSEAL_E_INVALID_PARAMETER);
    EXPECT(meshseal_params_from_string("\xff", &back), MESHSEAL_E_INVALID_PARAMETER);
    EXPECT(meshseal_params_from_string(NULL, &back), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_from_string("", NULL), MESHSEAL_E_NULL_POINTER);
    FREED(meshseal_params_free(cal));
    FREED(meshseal_params_free(p));
    free(t), free(t2), free(tc), free(te);
}

/* -------------------------------------------------------------- analyze */
static void test_analyze(void) {
    test_sphere s;
    CHECK(test_sphere_make(2, &s) == 0);
    meshseal_mesh *m = sphere_mesh(&s);
    meshseal_mesh_info info = {.struct_size = sizeof info};
    OK(meshseal_mesh_analyze(m, &info));
    CHECK(info.semi_regular && info.status == MESHSEAL_OK && info.topology_status == MESHSEAL_OK);
    CHECK(info.vertex_count == 162 && info.face_count == 320 && info.components == 1 && info.genus == 0);
    CHECK(info.euler_characteristic == 2 && info.boundary_loops == 0 && info.boundary_edges == 0);
    CHECK(info.even_vertices == 42 && info.odd_vertices == 120 && info.coarse_edges == 120 && info.coarse_faces == 80);
    CHECK(info.reason[0] == '\0');
    FREED(meshseal_mesh_free(m));

    /* The coarse icosahedron itself: not semi-regular, and the reason says why. */
    OK(meshseal_mesh_new_f64(s.xyz, 12, (const uint32_t[]){0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11,
                                                         1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8,
                                                         3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9,
                                                         4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1},
                             20, &m));
    memset(&info, 0, sizeof info);
    info.struct_size = sizeof info;
    OK(meshseal_mesh_analyze(m, &info));
    CHECK(!info.semi_regular && info.status == MESHSEAL_E_NOT_SEMI_REGULAR);
    CHECK(info.topology_status == MESHSEAL_OK && info.components == 1 && info.euler_characteristic == 2);
    CHECK(meshseal_error_is_mesh_problem(info.status));
    CHECK(strlen(info.reason) > 10 && strlen(info.reason) < MESHSEAL_REASON_SIZE);
    CHECK(contains(info.reason, "semi-regular"));
    /* The same reason as the refusal of meshseal_seal(). */
    meshseal_keys *k = make_keys();
    EXPECT(meshseal_seal(m, k, NULL, NULL), MESHSEAL_E_NOT_SEMI_REGULAR);
    CHECK(strcmp(meshseal_last_error_message(), info.reason) == 0);
    FREED(meshseal_mesh_free(m));

    /* A non-manifold edge: described, not refused. */
    const double fan[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
    OK(meshseal_mesh_new_f64(fan, 5, (const uint32_t[]){0, 1, 2, 1, 0, 3, 1, 0, 4}, 3, &m));
    memset(&info, 0xff, sizeof info);
    info.struct_size = sizeof info;
    OK(meshseal_mesh_analyze(m, &info));
    CHECK(!info.semi_regular && info.topology_status == MESHSEAL_E_NON_MANIFOLD_EDGE);
    CHECK(info.status == MESHSEAL_E_NON_MANIFOLD_EDGE && info.components == 0 && info.coarse_edges == 0);
    CHECK(info.vertex_count == 5 && info.face_count == 3 && contains(info.reason, "edge (0, 1)"));
    EXPECT(meshseal_mesh_analyze(NULL, &info), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_analyze(m, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_analyze((const meshseal_mesh *)k, &info), MESHSEAL_E_INVALID_HANDLE);
    FREED(meshseal_mesh_free(m));
    FREED(meshseal_keys_free(k));
    test_sphere_free(&s);
}

/* ------------------------------------------------------ silent panics */
static void test_silent_panic(void) {
    fflush(stderr);
    FILE *capture = tmpfile();
    CHECK(capture != NULL);
    if (!capture) return;
    int saved = dup(2);
    dup2(fileno(capture), 2);
    int32_t rc = meshseal_test_panic();
    fflush(stderr);
    dup2(saved, 2);
    close(saved);
    fseek(capture, 0, SEEK_END);
    long written = ftell(capture);
    fclose(capture);
    CHECK(rc == MESHSEAL_E_PANIC);
    CHECK(written == 0); /* nothing on the host's stderr */
    CHECK(meshseal_last_error_code() == MESHSEAL_E_PANIC);
    CHECK(contains(meshseal_last_error_message(), "deliberate test panic"));
}

/* ------------------------------------------------ families and sizes */
static void test_families(void) {
    CHECK(MESHSEAL_SECRET_BYTES == 32 && MESHSEAL_SECRET_HEX_SIZE == 65);
    for (int32_t c = -2; c < 120; ++c) {
        bool mesh = c >= MESHSEAL_E_EMPTY_MESH && c <= MESHSEAL_E_ZERO_LENGTH_COARSE_EDGE;
        CHECK(meshseal_error_is_mesh_problem(c) == mesh);
    }
    CHECK(meshseal_error_is_mesh_problem(MESHSEAL_E_NON_MANIFOLD_VERTEX));
    CHECK(!meshseal_error_is_mesh_problem(MESHSEAL_E_NULL_POINTER));
    CHECK(!meshseal_error_is_mesh_problem(MESHSEAL_E_PANIC));
    char abi[32];
    if (MESHSEAL_VERSION_MAJOR == 0)
        snprintf(abi, sizeof abi, "0.%d", MESHSEAL_VERSION_MINOR);
    else
        snprintf(abi, sizeof abi, "%d", MESHSEAL_VERSION_MAJOR);
    CHECK(strcmp(MESHSEAL_ABI_VERSION, abi) == 0);
}

int main(void) {
    size_t live = meshseal_live_handle_count();
    test_free_keeps_last_error();
    test_copy_out();
    test_struct_size();
    test_stride();
    test_params_string();
    test_analyze();
    test_silent_panic();
    test_families();
    CHECK(meshseal_live_handle_count() == live);
    return finish("conventions test");
}
