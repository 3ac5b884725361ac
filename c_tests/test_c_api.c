/* C11 test of every function of include/meshseal.h, including each error path.
 * Exit status 0 when every check passes; each failed check prints its line. */
#include "common/check.h"
#include "common/test_sphere.h"

#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- version */
static void test_version(void) {
    CHECK(strcmp(meshseal_version(), MESHSEAL_VERSION_STRING) == 0);
    CHECK(meshseal_version_number() == MESHSEAL_VERSION_NUMBER);
    CHECK(MESHSEAL_VERSION_NUMBER ==
          MESHSEAL_VERSION_MAJOR * 10000 + MESHSEAL_VERSION_MINOR * 100 + MESHSEAL_VERSION_PATCH);
}

/* ------------------------------------------------------- errors and panic */
static void test_errors(void) {
    static const int32_t codes[] = {
        MESHSEAL_OK, MESHSEAL_E_NULL_POINTER, MESHSEAL_E_INVALID_HANDLE, MESHSEAL_E_INVALID_ARGUMENT,
        MESHSEAL_E_BUFFER_TOO_SMALL, MESHSEAL_E_EMPTY_MESH, MESHSEAL_E_INDEX_OUT_OF_RANGE,
        MESHSEAL_E_DEGENERATE_FACE, MESHSEAL_E_DUPLICATE_FACE, MESHSEAL_E_NON_FINITE_COORDINATE,
        MESHSEAL_E_NON_MANIFOLD_EDGE, MESHSEAL_E_NON_MANIFOLD_VERTEX, MESHSEAL_E_INCONSISTENT_ORIENTATION,
        MESHSEAL_E_UNREFERENCED_VERTEX, MESHSEAL_E_NOT_SEMI_REGULAR, MESHSEAL_E_AMBIGUOUS_DECOMPOSITION,
        MESHSEAL_E_ZERO_LENGTH_COARSE_EDGE, MESHSEAL_E_INVALID_PARAMETER, MESHSEAL_E_INVALID_KEY,
        MESHSEAL_E_RANDOM_SOURCE, MESHSEAL_E_SEAL_FAILED, MESHSEAL_E_TOO_LARGE, MESHSEAL_E_IO,
        MESHSEAL_E_PARSE, MESHSEAL_E_CANCELLED, MESHSEAL_E_PANIC};
    size_t n = sizeof codes / sizeof codes[0];
    for (size_t i = 0; i < n; ++i) {
        const char *name = meshseal_error_name(codes[i]);
        CHECK(name != NULL && strcmp(name, "unknown") != 0 && name[0] != '\0');
        for (size_t j = 0; j < i; ++j) CHECK(strcmp(name, meshseal_error_name(codes[j])) != 0);
    }
    CHECK(strcmp(meshseal_error_name(MESHSEAL_OK), "ok") == 0);
    CHECK(strcmp(meshseal_error_name(MESHSEAL_E_NOT_SEMI_REGULAR), "not_semi_regular") == 0);
    CHECK(strcmp(meshseal_error_name(MESHSEAL_E_PANIC), "panic") == 0);
    CHECK(strcmp(meshseal_error_name(-1), "unknown") == 0);
    CHECK(strcmp(meshseal_error_name(MESHSEAL_E_CANCELLED), "cancelled") == 0);
    CHECK(!meshseal_error_is_mesh_problem(MESHSEAL_E_CANCELLED));
    CHECK(strcmp(meshseal_error_name(25), "unknown") == 0);
    CHECK(strcmp(meshseal_error_name(100000), "unknown") == 0);

    /* A failure sets the message; the copy variant leaves it alone. */
    EXPECT(meshseal_keys_generate(NULL), MESHSEAL_E_NULL_POINTER);
    const char *msg = meshseal_last_error_message();
    CHECK(contains(msg, "out") && contains(msg, "NULL"));
    size_t needed = 0;
    CHECK(meshseal_last_error_copy(NULL, 0, &needed) == MESHSEAL_E_BUFFER_TOO_SMALL);
    CHECK(needed == strlen(msg) + 1);
    CHECK(meshseal_last_error_copy(NULL, 0, NULL) == MESHSEAL_E_BUFFER_TOO_SMALL);
    char buf[256];
    CHECK(meshseal_last_error_copy(buf, sizeof buf, &needed) == MESHSEAL_OK);
    CHECK(strcmp(buf, msg) == 0);
    char small[5];
    CHECK(meshseal_last_error_copy(small, sizeof small, NULL) == MESHSEAL_E_BUFFER_TOO_SMALL);
    CHECK(strlen(small) == 4 && strncmp(small, msg, 4) == 0);
    CHECK(meshseal_last_error_copy(NULL, 10, NULL) == MESHSEAL_E_NULL_POINTER);
    CHECK(meshseal_last_error_code() == MESHSEAL_E_NULL_POINTER);
    CHECK(strcmp(meshseal_last_error_message(), buf) == 0);

    /* A success clears it. */
    meshseal_keys *k = make_keys();
    CHECK(meshseal_last_error_code() == MESHSEAL_OK);
    CHECK(meshseal_last_error_copy(buf, sizeof buf, &needed) == MESHSEAL_OK && buf[0] == '\0' && needed == 1);
    FREED(meshseal_keys_free(k));

    /* The panic boundary. */
    EXPECT(meshseal_test_panic(), MESHSEAL_E_PANIC);
    CHECK(contains(meshseal_last_error_message(), "deliberate test panic"));
    k = make_keys(); /* still usable after a caught panic */
    CHECK(k != NULL);
    FREED(meshseal_keys_free(k));
}

/* ------------------------------------------------------------------- keys */
static void test_keys(void) {
    uint8_t secret[32];
    for (int i = 0; i < 32; ++i) secret[i] = (uint8_t)i;
    meshseal_keys *k = (meshseal_keys *)(uintptr_t)1;
    OK(meshseal_keys_from_secret(secret, 32, &k));
    CHECK(k != NULL);
    char hex[65];
    OK(meshseal_keys_export_hex(k, hex, sizeof hex, NULL));
    CHECK(strcmp(hex, HEX) == 0);
    uint8_t back[32];
    OK(meshseal_keys_export_secret(k, back, sizeof back, NULL));
    CHECK(memcmp(back, secret, 32) == 0);
    EXPECT(meshseal_keys_export_hex(k, hex, 64, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
    EXPECT(meshseal_keys_export_hex(k, NULL, 65, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_keys_export_hex(NULL, hex, 65, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_keys_export_secret(k, back, 31, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
    EXPECT(meshseal_keys_export_secret(k, NULL, 32, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_keys_export_secret(NULL, back, 32, NULL), MESHSEAL_E_NULL_POINTER);

    meshseal_keys *k2 = (meshseal_keys *)(uintptr_t)1;
    EXPECT(meshseal_keys_from_secret(secret, 31, &k2), MESHSEAL_E_INVALID_KEY);
    CHECK(k2 == NULL);
    EXPECT(meshseal_keys_from_secret(NULL, 32, &k2), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_keys_from_secret(secret, 32, NULL), MESHSEAL_E_NULL_POINTER);

    /* Hex: either case, surrounding white space, and the errors. */
    char upper[80];
    snprintf(upper, sizeof upper, "  %s\n", HEX);
    for (char *c = upper; *c; ++c)
        if (*c >= 'a' && *c <= 'f') *c = (char)(*c - 'a' + 'A');
    OK(meshseal_keys_from_hex(upper, &k2));
    OK(meshseal_keys_export_secret(k2, back, sizeof back, NULL));
    CHECK(memcmp(back, secret, 32) == 0);
    FREED(meshseal_keys_free(k2));
    EXPECT(meshseal_keys_from_hex("abc", &k2), MESHSEAL_E_INVALID_KEY);
    CHECK(k2 == NULL);
    char bad[65];
    memcpy(bad, HEX, 65);
    bad[10] = 'g';
    EXPECT(meshseal_keys_from_hex(bad, &k2), MESHSEAL_E_INVALID_KEY);
    CHECK(contains(meshseal_last_error_message(), "10"));
    bad[10] = (char)0xff;
    EXPECT(meshseal_keys_from_hex(bad, &k2), MESHSEAL_E_INVALID_KEY);
    EXPECT(meshseal_keys_from_hex(NULL, &k2), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_keys_from_hex(HEX, NULL), MESHSEAL_E_NULL_POINTER);

    /* Fresh keys differ. */
    meshseal_keys *g1 = NULL, *g2 = NULL;
    OK(meshseal_keys_generate(&g1));
    OK(meshseal_keys_generate(&g2));
    uint8_t s1[32], s2[32];
    OK(meshseal_keys_export_secret(g1, s1, 32, NULL));
    OK(meshseal_keys_export_secret(g2, s2, 32, NULL));
    CHECK(memcmp(s1, s2, 32) != 0);
    FREED(meshseal_keys_free(g1));
    FREED(meshseal_keys_free(g2));

    /* Handles: NULL free, double free, wrong type, garbage. */
    FREED(meshseal_keys_free(NULL));
    meshseal_params *p = NULL;
    OK(meshseal_params_new_calibrated(&p));
    EXPECT(meshseal_keys_export_hex((const meshseal_keys *)p, hex, 65, NULL), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_keys_free((meshseal_keys *)p), MESHSEAL_E_INVALID_HANDLE);
    FREED(meshseal_params_free(p));
    uint64_t garbage[8] = {0};
    EXPECT(meshseal_keys_export_hex((const meshseal_keys *)garbage, hex, 65, NULL), MESHSEAL_E_INVALID_HANDLE);
    FREED(meshseal_keys_free(k));
    EXPECT(meshseal_keys_free(k), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_keys_export_hex(k, hex, 65, NULL), MESHSEAL_E_INVALID_HANDLE);
}

/* ----------------------------------------------------------------- params */
typedef int32_t (*set_f64)(meshseal_params *, double);
typedef int32_t (*get_f64)(const meshseal_params *, double *);

/* The calibrated default is read back (it is the core's to tune), a good value
 * round-trips, each bad value is refused and leaves the field unchanged. */
static void check_f64_field(meshseal_params *p, const char *name, set_f64 set, get_f64 get, double good,
                            const double *bads, size_t nbad) {
    double v = -1, calibrated = -1;
    OK(get(p, &calibrated));
    CHECK(isfinite(calibrated));
    OK(set(p, calibrated)); /* the default is in range */
    OK(set(p, good));
    OK(get(p, &v));
    CHECK(v == good);
    for (size_t i = 0; i < nbad; ++i) {
        EXPECT(set(p, bads[i]), MESHSEAL_E_INVALID_PARAMETER);
        CHECK(contains(meshseal_last_error_message(), name));
        OK(get(p, &v));
        CHECK(v == good); /* unchanged */
    }
    EXPECT(set(NULL, good), MESHSEAL_E_NULL_POINTER);
    EXPECT(get(NULL, &v), MESHSEAL_E_NULL_POINTER);
    EXPECT(get(p, NULL), MESHSEAL_E_NULL_POINTER);
    OK(set(p, calibrated));
}

static void test_params(void) {
    meshseal_params *p = NULL, *paper = NULL, *c = NULL;
    OK(meshseal_params_new_calibrated(&p));
    OK(meshseal_params_new_paper(&paper));
    OK(meshseal_params_validate(p));
    OK(meshseal_params_validate(paper));
    const double nan = NAN, inf = INFINITY;

    { const double b[] = {0.0, -1.0, 90.5, nan, inf};
      check_f64_field(p, "step_theta_deg", meshseal_params_set_step_theta_deg, meshseal_params_get_step_theta_deg, 45.0, b, 5); }
    { const double b[] = {0.0, 1.5, nan};
      check_f64_field(p, "step_r", meshseal_params_set_step_r, meshseal_params_get_step_r, 0.02, b, 3); }
    { const double b[] = {0.0, 181.0, nan};
      check_f64_field(p, "step_phi_deg", meshseal_params_set_step_phi_deg, meshseal_params_get_step_phi_deg, 90.0, b, 3); }
    { const double b[] = {0.49, 1.01, nan};
      check_f64_field(p, "alpha_theta", meshseal_params_set_alpha_theta, meshseal_params_get_alpha_theta, 0.7, b, 3); }
    { const double b[] = {0.2, 1.5, -inf};
      check_f64_field(p, "alpha_r", meshseal_params_set_alpha_r, meshseal_params_get_alpha_r, 0.9, b, 3); }
    { const double b[] = {0.0, 2.0, nan};
      check_f64_field(p, "alpha_phi", meshseal_params_set_alpha_phi, meshseal_params_get_alpha_phi, 0.6, b, 3); }
    { const double b[] = {-0.1, 2e6, nan};
      check_f64_field(p, "gr_min", meshseal_params_set_gr_min, meshseal_params_get_gr_min, 0.1, b, 3); }
    { const double b[] = {0.0, -1.0, inf, nan}; /* must stay above gr_min = 0 */
      check_f64_field(p, "gr_max", meshseal_params_set_gr_max, meshseal_params_get_gr_max, 2.0, b, 4); }
    { const double b[] = {-0.01, 0.9, nan};
      check_f64_field(p, "r_floor", meshseal_params_set_r_floor, meshseal_params_get_r_floor, 0.01, b, 3); }
    { const double b[] = {0.5, 2e6, nan};
      check_f64_field(p, "tolerance_factor", meshseal_params_set_tolerance_factor, meshseal_params_get_tolerance_factor, 4.0, b, 3); }

    uint32_t u = 0;
    OK(meshseal_params_get_symbols(p, &u));
    CHECK(u >= 2 && u <= 256);
    OK(meshseal_params_set_symbols(p, 64));
    OK(meshseal_params_get_symbols(p, &u));
    CHECK(u == 64);
    EXPECT(meshseal_params_set_symbols(p, 1), MESHSEAL_E_INVALID_PARAMETER);
    EXPECT(meshseal_params_set_symbols(p, 257), MESHSEAL_E_INVALID_PARAMETER);
    OK(meshseal_params_get_symbols(p, &u));
    CHECK(u == 64);
    EXPECT(meshseal_params_set_symbols(NULL, 32), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_symbols(NULL, &u), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_symbols(p, NULL), MESHSEAL_E_NULL_POINTER);
    OK(meshseal_params_set_symbols(p, 32));

    uint32_t bins0 = 0;
    OK(meshseal_params_get_bins(p, &bins0));
    CHECK(bins0 >= 1 && bins0 <= 65536);
    OK(meshseal_params_set_bins(p, 1024));
    OK(meshseal_params_get_bins(p, &u));
    CHECK(u == 1024);
    EXPECT(meshseal_params_set_bins(p, 0), MESHSEAL_E_INVALID_PARAMETER);
    EXPECT(meshseal_params_set_bins(p, 65537), MESHSEAL_E_INVALID_PARAMETER);
    OK(meshseal_params_get_bins(p, &u));
    CHECK(u == 1024);
    EXPECT(meshseal_params_set_bins(NULL, 256), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_bins(NULL, &u), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_bins(p, NULL), MESHSEAL_E_NULL_POINTER);
    OK(meshseal_params_set_bins(p, bins0));

    uint32_t levels0 = 0;
    OK(meshseal_params_get_step_levels(p, &levels0));
    CHECK(levels0 >= 1 && levels0 <= 16);
    OK(meshseal_params_set_step_levels(p, 3));
    OK(meshseal_params_get_step_levels(p, &u));
    CHECK(u == 3);
    EXPECT(meshseal_params_set_step_levels(p, 0), MESHSEAL_E_INVALID_PARAMETER);
    CHECK(contains(meshseal_last_error_message(), "step_levels"));
    EXPECT(meshseal_params_set_step_levels(p, 17), MESHSEAL_E_INVALID_PARAMETER);
    OK(meshseal_params_get_step_levels(p, &u));
    CHECK(u == 3);
    EXPECT(meshseal_params_set_step_levels(NULL, 1), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_step_levels(NULL, &u), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_step_levels(p, NULL), MESHSEAL_E_NULL_POINTER);
    OK(meshseal_params_set_step_levels(p, levels0));

    OK(meshseal_params_get_threads(p, &u));
    CHECK(u == 1);
    OK(meshseal_params_set_threads(p, 0));
    OK(meshseal_params_get_threads(p, &u));
    CHECK(u == 0);
    EXPECT(meshseal_params_set_threads(p, 257), MESHSEAL_E_INVALID_PARAMETER);
    CHECK(contains(meshseal_last_error_message(), "threads"));
    EXPECT(meshseal_params_set_threads(NULL, 1), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_threads(p, NULL), MESHSEAL_E_NULL_POINTER);
    OK(meshseal_params_set_threads(p, 1));

    int32_t e = -1;
    OK(meshseal_params_get_normalization(p, &e));
    CHECK(e == MESHSEAL_NORMALIZATION_LOCAL_MEAN);
    OK(meshseal_params_get_normalization(paper, &e));
    CHECK(e == MESHSEAL_NORMALIZATION_EDGE_LENGTH);
    OK(meshseal_params_set_normalization(p, MESHSEAL_NORMALIZATION_EDGE_LENGTH));
    OK(meshseal_params_get_normalization(p, &e));
    CHECK(e == MESHSEAL_NORMALIZATION_EDGE_LENGTH);
    EXPECT(meshseal_params_set_normalization(p, 2), MESHSEAL_E_INVALID_PARAMETER);
    CHECK(contains(meshseal_last_error_message(), "normalization"));
    OK(meshseal_params_get_normalization(p, &e));
    CHECK(e == MESHSEAL_NORMALIZATION_EDGE_LENGTH);
    EXPECT(meshseal_params_set_normalization(NULL, 0), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_normalization(p, NULL), MESHSEAL_E_NULL_POINTER);
    OK(meshseal_params_set_normalization(p, MESHSEAL_NORMALIZATION_LOCAL_MEAN));

    int32_t prim0 = -1;
    OK(meshseal_params_get_primitives(p, &prim0));
    CHECK(prim0 == MESHSEAL_PRIMITIVES_TWO || prim0 == MESHSEAL_PRIMITIVES_THREE);
    OK(meshseal_params_get_primitives(paper, &e));
    CHECK(e == MESHSEAL_PRIMITIVES_TWO);
    OK(meshseal_params_set_primitives(p, MESHSEAL_PRIMITIVES_THREE));
    OK(meshseal_params_get_primitives(p, &e));
    CHECK(e == MESHSEAL_PRIMITIVES_THREE);
    EXPECT(meshseal_params_set_primitives(p, 4), MESHSEAL_E_INVALID_PARAMETER);
    EXPECT(meshseal_params_set_primitives(p, 1), MESHSEAL_E_INVALID_PARAMETER);
    OK(meshseal_params_get_primitives(p, &e));
    CHECK(e == MESHSEAL_PRIMITIVES_THREE);
    EXPECT(meshseal_params_set_primitives(NULL, 2), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_primitives(NULL, &e), MESHSEAL_E_NULL_POINTER);
    OK(meshseal_params_set_primitives(p, prim0));

    OK(meshseal_params_get_target_precision(p, &e));
    CHECK(e == MESHSEAL_PRECISION_F32);
    OK(meshseal_params_get_target_precision(paper, &e));
    CHECK(e == MESHSEAL_PRECISION_F64);
    OK(meshseal_params_set_target_precision(p, MESHSEAL_PRECISION_F64));
    OK(meshseal_params_get_target_precision(p, &e));
    CHECK(e == MESHSEAL_PRECISION_F64);
    EXPECT(meshseal_params_set_target_precision(p, 7), MESHSEAL_E_INVALID_PARAMETER);
    OK(meshseal_params_get_target_precision(p, &e));
    CHECK(e == MESHSEAL_PRECISION_F64);
    EXPECT(meshseal_params_set_target_precision(NULL, 0), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_target_precision(NULL, &e), MESHSEAL_E_NULL_POINTER);
    OK(meshseal_params_set_target_precision(p, MESHSEAL_PRECISION_F32));

    bool b = false;
    OK(meshseal_params_get_precision_aware(p, &b));
    CHECK(b);
    OK(meshseal_params_get_precision_aware(paper, &b));
    CHECK(!b);
    OK(meshseal_params_set_precision_aware(p, false));
    OK(meshseal_params_get_precision_aware(p, &b));
    CHECK(!b);
    EXPECT(meshseal_params_set_precision_aware(NULL, true), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_get_precision_aware(p, NULL), MESHSEAL_E_NULL_POINTER);
    OK(meshseal_params_set_precision_aware(p, true));

    /* The paper preset is the paper's (Wang et al. 2008). */
    double d = 0;
    OK(meshseal_params_get_symbols(paper, &u));
    CHECK(u == 32);
    OK(meshseal_params_get_step_theta_deg(paper, &d));
    CHECK(d == 60.0);
    OK(meshseal_params_get_step_r(paper, &d));
    CHECK(d == 0.004);
    OK(meshseal_params_get_alpha_theta(paper, &d));
    CHECK(d == 0.80);
    OK(meshseal_params_get_alpha_r(paper, &d));
    CHECK(d == 0.99);
    OK(meshseal_params_get_r_floor(paper, &d));
    CHECK(d == 0.0);
    OK(meshseal_params_get_step_levels(paper, &u));
    CHECK(u == 1);

    /* Clone is independent. */
    OK(meshseal_params_set_symbols(p, 32));
    OK(meshseal_params_clone(p, &c));
    OK(meshseal_params_set_symbols(c, 16));
    OK(meshseal_params_get_symbols(p, &u));
    CHECK(u == 32);
    OK(meshseal_params_get_symbols(c, &u));
    CHECK(u == 16);
    meshseal_params *c2 = (meshseal_params *)(uintptr_t)1;
    EXPECT(meshseal_params_clone(NULL, &c2), MESHSEAL_E_NULL_POINTER);
    CHECK(c2 == NULL);
    EXPECT(meshseal_params_clone(p, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_new_calibrated(NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_new_paper(NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_params_validate(NULL), MESHSEAL_E_NULL_POINTER);

    /* Wrong type and freed handles. */
    meshseal_keys *k = make_keys();
    EXPECT(meshseal_params_set_symbols((meshseal_params *)k, 32), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_params_get_symbols((const meshseal_params *)k, &u), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_params_validate((const meshseal_params *)k), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_params_free((meshseal_params *)k), MESHSEAL_E_INVALID_HANDLE);
    FREED(meshseal_keys_free(k));
    FREED(meshseal_params_free(c));
    EXPECT(meshseal_params_free(c), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_params_get_symbols(c, &u), MESHSEAL_E_INVALID_HANDLE);
    FREED(meshseal_params_free(NULL));
    FREED(meshseal_params_free(p));
    FREED(meshseal_params_free(paper));
}

/* ------------------------------------------------------------------- mesh */
static void test_mesh(void) {
    const float xyz[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    const double xyzd[] = {0.1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    const uint32_t tet[] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3};
    meshseal_mesh *m = (meshseal_mesh *)(uintptr_t)1, *d = NULL, *c = NULL;
    OK(meshseal_mesh_new_f32(xyz, 4, tet, 4, &m));
    CHECK(m != NULL);
    OK(meshseal_mesh_new_f64(xyzd, 4, tet, 4, &d));
    size_t n = 0;
    OK(meshseal_mesh_vertex_count(m, &n));
    CHECK(n == 4);
    OK(meshseal_mesh_face_count(m, &n));
    CHECK(n == 4);
    int32_t prec = -1;
    OK(meshseal_mesh_precision(m, &prec));
    CHECK(prec == MESHSEAL_PRECISION_F32);
    OK(meshseal_mesh_precision(d, &prec));
    CHECK(prec == MESHSEAL_PRECISION_F64);
    float outf[12];
    double outd[12];
    uint32_t outi[12];
    OK(meshseal_mesh_positions_f32(m, outf, 12, NULL));
    CHECK(memcmp(outf, xyz, sizeof xyz) == 0);
    OK(meshseal_mesh_positions_f64(d, outd, 12, NULL));
    CHECK(memcmp(outd, xyzd, sizeof xyzd) == 0);
    OK(meshseal_mesh_positions_f32(d, outf, 12, NULL));
    CHECK(outf[0] == 0.1f);
    OK(meshseal_mesh_triangles(m, outi, 12, NULL));
    CHECK(memcmp(outi, tet, sizeof tet) == 0);
    EXPECT(meshseal_mesh_positions_f32(m, outf, 11, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
    EXPECT(meshseal_mesh_positions_f64(m, outd, 11, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
    EXPECT(meshseal_mesh_triangles(m, outi, 11, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
    EXPECT(meshseal_mesh_positions_f32(m, NULL, 12, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_positions_f64(m, NULL, 12, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_triangles(m, NULL, 12, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_positions_f32(NULL, outf, 12, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_positions_f64(NULL, outd, 12, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_triangles(NULL, outi, 12, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_vertex_count(NULL, &n), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_vertex_count(m, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_face_count(NULL, &n), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_face_count(m, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_precision(NULL, &prec), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_precision(m, NULL), MESHSEAL_E_NULL_POINTER);
    /* Misaligned buffers are refused, not dereferenced. */
    _Alignas(8) unsigned char raw[64];
    EXPECT(meshseal_mesh_positions_f32(m, (float *)(void *)(raw + 1), 12, NULL), MESHSEAL_E_INVALID_ARGUMENT);

    /* Clone. */
    OK(meshseal_mesh_clone(d, &c));
    OK(meshseal_mesh_positions_f64(c, outd, 12, NULL));
    CHECK(memcmp(outd, xyzd, sizeof xyzd) == 0);
    meshseal_mesh *c2 = (meshseal_mesh *)(uintptr_t)1;
    EXPECT(meshseal_mesh_clone(NULL, &c2), MESHSEAL_E_NULL_POINTER);
    CHECK(c2 == NULL);
    EXPECT(meshseal_mesh_clone(d, NULL), MESHSEAL_E_NULL_POINTER);

    /* Construction errors; *out is NULL after each. */
    meshseal_mesh *x = (meshseal_mesh *)(uintptr_t)1;
    EXPECT(meshseal_mesh_new_f32(NULL, 4, tet, 4, &x), MESHSEAL_E_NULL_POINTER);
    CHECK(x == NULL);
    EXPECT(meshseal_mesh_new_f32(xyz, 4, NULL, 4, &x), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_new_f32(xyz, 4, tet, 4, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_new_f64(NULL, 4, tet, 4, &x), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_new_f64(xyzd, 4, NULL, 4, &x), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_new_f64(xyzd, 4, tet, 4, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_mesh_new_f32(xyz, 0, tet, 4, &x), MESHSEAL_E_EMPTY_MESH);
    EXPECT(meshseal_mesh_new_f64(xyzd, 4, tet, 0, &x), MESHSEAL_E_EMPTY_MESH);
    /* Counts whose 3 * count (or byte size) overflows: rejected before any read. */
    EXPECT(meshseal_mesh_new_f32(xyz, SIZE_MAX / 3 + 1, tet, 4, &x), MESHSEAL_E_TOO_LARGE);
    EXPECT(meshseal_mesh_new_f64(xyzd, SIZE_MAX / 8, tet, 4, &x), MESHSEAL_E_TOO_LARGE);
    EXPECT(meshseal_mesh_new_f32(xyz, 4, tet, SIZE_MAX / 3 + 1, &x), MESHSEAL_E_TOO_LARGE);
    EXPECT(meshseal_mesh_new_f32(xyz, 4, tet, SIZE_MAX / 12 + 1, &x), MESHSEAL_E_TOO_LARGE);
    CHECK(x == NULL);
    EXPECT(meshseal_mesh_new_f32((const float *)(const void *)(raw + 2), 4, tet, 4, &x),
           MESHSEAL_E_INVALID_ARGUMENT);
    float nanxyz[12];
    memcpy(nanxyz, xyz, sizeof xyz);
    nanxyz[7] = NAN;
    EXPECT(meshseal_mesh_new_f32(nanxyz, 4, tet, 4, &x), MESHSEAL_E_NON_FINITE_COORDINATE);
    CHECK(contains(meshseal_last_error_message(), "vertex 2"));
    double infxyz[12];
    memcpy(infxyz, xyzd, sizeof xyzd);
    infxyz[0] = -INFINITY;
    EXPECT(meshseal_mesh_new_f64(infxyz, 4, tet, 4, &x), MESHSEAL_E_NON_FINITE_COORDINATE);
    uint32_t badt[12];
    memcpy(badt, tet, sizeof tet);
    badt[7] = 9;
    EXPECT(meshseal_mesh_new_f32(xyz, 4, badt, 4, &x), MESHSEAL_E_INDEX_OUT_OF_RANGE);
    CHECK(contains(meshseal_last_error_message(), "triangle 2"));
    memcpy(badt, tet, sizeof tet);
    badt[4] = badt[3];
    EXPECT(meshseal_mesh_new_f32(xyz, 4, badt, 4, &x), MESHSEAL_E_DEGENERATE_FACE);
    EXPECT(meshseal_mesh_new_f32(xyz, 4, tet, 1, &x), MESHSEAL_E_UNREFERENCED_VERTEX);
    CHECK(x == NULL);

    /* Handles. */
    meshseal_keys *k = make_keys();
    EXPECT(meshseal_mesh_vertex_count((const meshseal_mesh *)k, &n), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_mesh_free((meshseal_mesh *)k), MESHSEAL_E_INVALID_HANDLE);
    FREED(meshseal_keys_free(k));
    FREED(meshseal_mesh_free(NULL));
    FREED(meshseal_mesh_free(c));
    EXPECT(meshseal_mesh_free(c), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_mesh_positions_f64(c, outd, 12, NULL), MESHSEAL_E_INVALID_HANDLE);
    FREED(meshseal_mesh_free(m));
    FREED(meshseal_mesh_free(d));
}

/* ---------------------------------------------------------- seal / verify */
static meshseal_mesh *sphere_mesh(const test_sphere *s) {
    meshseal_mesh *m = NULL;
    OK(meshseal_mesh_new_f64(s->xyz, s->vertex_count, s->indices, s->face_count, &m));
    return m;
}

static void test_seal_verify(void) {
    test_sphere s;
    CHECK(test_sphere_make(3, &s) == 0);
    const size_t nv = s.vertex_count, coarse = 10 * 16 + 2;
    CHECK(nv == 642);
    meshseal_keys *k = make_keys();
    meshseal_params *p = NULL;
    OK(meshseal_params_new_calibrated(&p));
    meshseal_mesh *m = sphere_mesh(&s);

    int32_t prim = -1;
    double step_theta = 0;
    OK(meshseal_params_get_primitives(p, &prim));
    OK(meshseal_params_get_step_theta_deg(p, &step_theta));
    meshseal_seal_stats st;
    memset(&st, 0xab, sizeof st);
    st.struct_size = sizeof st;
    OK(meshseal_seal(m, k, p, &st));
    CHECK(st.edges_sealed == nv - coarse);
    CHECK(st.precision == MESHSEAL_PRECISION_F32);
    CHECK(st.primitives == prim);
    CHECK(st.max_displacement > 0 && st.max_displacement < 0.05);
    CHECK(st.rms_displacement > 0 && st.rms_displacement <= st.max_displacement);
    CHECK(st.mean_displacement > 0 && st.mean_displacement <= st.max_displacement);
    CHECK(st.diagonal > 3 && st.diagonal < 4);
    /* The keyed code book (the default) reports its cell size in step_r; the
     * paper's steps (theta, phi) are 0 there. */
    CHECK(st.step_theta_deg == 0 && step_theta > 0 && st.step_r > 0);
    /* What the seal achieved: the budget sealed for, its cell (= step_r), the
     * level and the sensitivity (over the diagonal). */
    CHECK(st.translation_budget == 2.0);
    CHECK(st.cell_size == st.step_r);
    CHECK(st.step_level < 40);
    CHECK(st.sensitivity > 0 && st.sensitivity < 1e-2);
    /* Twin edges (shapes that read one another's code book): written, and
     * those left are at most the edges sealed (the bytes were 0xab). */
    CHECK(st.twin_edges_left <= st.edges_sealed);
    CHECK(st.twin_edges_separated < ((size_t)1 << 40));
    {
        /* A caller built against 0.1 (struct_size up to primitives) gets those
         * fields only: the bytes after them are untouched. */
        const size_t v1 = offsetof(meshseal_seal_stats, translation_budget);
        meshseal_seal_stats old;
        memset(&old, 0xab, sizeof old);
        old.struct_size = v1;
        meshseal_mesh *m1 = sphere_mesh(&s);
        OK(meshseal_seal(m1, k, p, &old));
        CHECK(old.edges_sealed == st.edges_sealed && old.precision == MESHSEAL_PRECISION_F32);
        const unsigned char *tail = (const unsigned char *)&old + v1;
        size_t untouched = 0;
        for (size_t i = 0; i < sizeof old - v1; ++i) untouched += tail[i] == 0xab;
        CHECK(untouched == sizeof old - v1);
        old.struct_size = v1 - 1;
        EXPECT(meshseal_seal(m1, k, p, &old), MESHSEAL_E_INVALID_ARGUMENT);
        FREED(meshseal_mesh_free(m1));
    }
    int32_t prec = -1;
    OK(meshseal_mesh_precision(m, &prec));
    CHECK(prec == MESHSEAL_PRECISION_F32);

    /* The sealed positions as float32 (exact) make an authentic mesh. */
    float *f = (float *)malloc(3 * nv * sizeof(float));
    uint8_t *valid = (uint8_t *)malloc(nv);
    uint32_t *idx = (uint32_t *)malloc(3 * nv * sizeof(uint32_t));
    OK(meshseal_mesh_positions_f32(m, f, 3 * nv, NULL));
    meshseal_mesh *m32 = NULL;
    OK(meshseal_mesh_new_f32(f, nv, s.indices, s.face_count, &m32));
    meshseal_report *r = (meshseal_report *)(uintptr_t)1;
    OK(meshseal_verify(m32, k, p, &r));
    bool auth = false;
    OK(meshseal_report_authentic(r, &auth));
    CHECK(auth);
    meshseal_report_summary sum = {.struct_size = sizeof sum};
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(sum.authentic && sum.vertex_count == nv && sum.invalid_vertex_count == 0);
    CHECK(sum.coarse_edge_count == nv - coarse && sum.invalid_edge_count == 0 && sum.region_count == 0);
    CHECK(sum.precision == MESHSEAL_PRECISION_F32 && sum.primitives == prim);
    CHECK(sum.edges_without_phi <= sum.coarse_edge_count && sum.edges_needing_tolerance <= sum.coarse_edge_count);
    OK(meshseal_report_vertex_validity(r, valid, nv, NULL));
    size_t ok = 0;
    for (size_t i = 0; i < nv; ++i) ok += valid[i] == 1;
    CHECK(ok == nv);
    OK(meshseal_report_edge_validity(r, valid, sum.coarse_edge_count, NULL));
    ok = 0;
    for (size_t i = 0; i < sum.coarse_edge_count; ++i) ok += valid[i] == 1;
    CHECK(ok == sum.coarse_edge_count);
    OK(meshseal_report_edges(r, idx, 3 * sum.coarse_edge_count, NULL));
    int edges_ok = 1;
    for (size_t i = 0; i < sum.coarse_edge_count; ++i) {
        uint32_t a = idx[3 * i], b = idx[3 * i + 1], o = idx[3 * i + 2];
        edges_ok &= a < coarse && b < coarse && o >= coarse && o < nv && a != b; /* the icosphere's order */
        if (i) edges_ok &= o > idx[3 * i - 1];                                   /* sorted by odd vertex */
    }
    CHECK(edges_ok);
    size_t regions = 99;
    OK(meshseal_report_region_count(r, &regions));
    CHECK(regions == 0);
    OK(meshseal_report_invalid_vertices(r, idx, 0, NULL));
    meshseal_region reg = {.struct_size = sizeof reg};
    EXPECT(meshseal_report_region(r, 0, &reg), MESHSEAL_E_INVALID_ARGUMENT);
    FREED(meshseal_report_free(r));

    /* The sealed f64 handle itself verifies too, with NULL (= calibrated) params. */
    OK(meshseal_verify(m, k, NULL, &r));
    OK(meshseal_report_authentic(r, &auth));
    CHECK(auth);
    FREED(meshseal_report_free(r));

    /* A wrong key: nothing decodes, most of the mesh is not valid (invalid, or
     * undecidable where the boxes cannot be read). */
    meshseal_keys *other = NULL;
    uint8_t sec[32] = {7};
    OK(meshseal_keys_from_secret(sec, 32, &other));
    OK(meshseal_verify(m32, other, p, &r));
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(!sum.authentic && sum.verdict != MESHSEAL_VERDICT_AUTHENTIC && !sum.has_identity);
    CHECK(sum.invalid_edge_count + sum.undecidable_edge_count > sum.coarse_edge_count / 2);
    FREED(meshseal_report_free(r));
    FREED(meshseal_keys_free(other));

    /* Tamper with five scattered odd vertices: each is flagged, regions are reported. */
    const uint32_t moved[5] = {200, 300, 400, 500, 600};
    for (int i = 0; i < 5; ++i) f[3 * moved[i] + 1] += 0.01f;
    meshseal_mesh *t = NULL;
    OK(meshseal_mesh_new_f32(f, nv, s.indices, s.face_count, &t));
    OK(meshseal_verify(t, k, p, &r));
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(!sum.authentic && sum.region_count >= 1 && sum.invalid_vertex_count >= 5);
    OK(meshseal_report_vertex_validity(r, valid, nv, NULL));
    int flagged = 0;
    for (int i = 0; i < 5; ++i) flagged += valid[moved[i]] == 0;
    CHECK(flagged >= 4); /* each escapes with probability ~1/M^2 of the key: this key flags all */
    uint32_t *inv = (uint32_t *)malloc(sum.invalid_vertex_count * sizeof(uint32_t));
    OK(meshseal_report_invalid_vertices(r, inv, sum.invalid_vertex_count, NULL));
    size_t invalid_seen = 0;
    for (size_t i = 0; i < nv; ++i) invalid_seen += valid[i] == 0;
    CHECK(invalid_seen == sum.invalid_vertex_count);
    for (size_t i = 0; i < sum.invalid_vertex_count; ++i) {
        CHECK(valid[inv[i]] == 0);
        if (i) CHECK(inv[i] > inv[i - 1]);
    }
    EXPECT(meshseal_report_invalid_vertices(r, inv, sum.invalid_vertex_count - 1, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
    size_t total = 0;
    for (size_t g = 0; g < sum.region_count; ++g) {
        OK(meshseal_report_region(r, g, &reg));
        CHECK(reg.vertex_count > 0);
        uint32_t *rv = (uint32_t *)malloc(reg.vertex_count * sizeof(uint32_t));
        OK(meshseal_report_region_vertices(r, g, rv, reg.vertex_count, NULL));
        for (size_t i = 0; i < reg.vertex_count; ++i) {
            CHECK(valid[rv[i]] == 0);
            for (int a = 0; a < 3; ++a) {
                CHECK(f[3 * rv[i] + a] >= reg.bbox_min[a] && f[3 * rv[i] + a] <= reg.bbox_max[a]);
            }
        }
        if (reg.vertex_count > 0) {
            EXPECT(meshseal_report_region_vertices(r, g, rv, reg.vertex_count - 1, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
        }
        total += reg.vertex_count;
        free(rv);
    }
    CHECK(total == sum.invalid_vertex_count);
    EXPECT(meshseal_report_region(r, sum.region_count, &reg), MESHSEAL_E_INVALID_ARGUMENT);
    EXPECT(meshseal_report_region_vertices(r, sum.region_count, inv, 1000, NULL), MESHSEAL_E_INVALID_ARGUMENT);
    free(inv);

    /* Report accessor error paths. */
    EXPECT(meshseal_report_authentic(NULL, &auth), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_authentic(r, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_get_summary(NULL, &sum), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_get_summary(r, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_vertex_validity(r, valid, nv - 1, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
    EXPECT(meshseal_report_vertex_validity(r, NULL, nv, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_vertex_validity(NULL, valid, nv, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_edge_validity(r, valid, sum.coarse_edge_count - 1, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
    EXPECT(meshseal_report_edge_validity(r, NULL, nv, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_edge_validity(NULL, valid, nv, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_edges(r, idx, 3 * sum.coarse_edge_count - 1, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
    EXPECT(meshseal_report_edges(r, NULL, 3 * nv, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_edges(NULL, idx, 3 * nv, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_invalid_vertices(r, NULL, nv, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_invalid_vertices(NULL, idx, nv, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_region_count(NULL, &regions), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_region_count(r, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_region(NULL, 0, &reg), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_region(r, 0, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_region_vertices(NULL, 0, idx, nv, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_region_vertices(r, 0, NULL, nv, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_authentic((const meshseal_report *)k, &auth), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_report_free((meshseal_report *)m), MESHSEAL_E_INVALID_HANDLE);
    FREED(meshseal_report_free(NULL));
    FREED(meshseal_report_free(r));
    EXPECT(meshseal_report_free(r), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_report_get_summary(r, &sum), MESHSEAL_E_INVALID_HANDLE);
    FREED(meshseal_mesh_free(t));

    /* Paper parameters and NULL stats; two and three primitives. */
    meshseal_params *paper = NULL;
    OK(meshseal_params_new_paper(&paper));
    meshseal_mesh *mp = sphere_mesh(&s);
    OK(meshseal_seal(mp, k, paper, NULL));
    OK(meshseal_verify(mp, k, paper, &r));
    OK(meshseal_report_authentic(r, &auth));
    CHECK(auth);
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(mp));
    /* Primitive counts are a setting of the paper's code book. */
    meshseal_params *two = NULL;
    OK(meshseal_params_new_paper(&two));
    OK(meshseal_params_set_primitives(two, MESHSEAL_PRIMITIVES_TWO));
    mp = sphere_mesh(&s);
    OK(meshseal_seal(mp, k, two, &st));
    CHECK(st.primitives == MESHSEAL_PRIMITIVES_TWO && st.edges_with_phi == 0);
    OK(meshseal_verify(mp, k, two, &r));
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(sum.authentic && sum.primitives == MESHSEAL_PRIMITIVES_TWO && sum.edges_without_phi == 0);
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(mp));
    FREED(meshseal_params_free(two));
    meshseal_params *three = NULL;
    OK(meshseal_params_new_paper(&three));
    OK(meshseal_params_set_primitives(three, MESHSEAL_PRIMITIVES_THREE));
    mp = sphere_mesh(&s);
    OK(meshseal_seal(mp, k, three, &st));
    CHECK(st.primitives == MESHSEAL_PRIMITIVES_THREE && st.edges_with_phi > 0);
    OK(meshseal_verify(mp, k, three, &r));
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(sum.authentic && sum.primitives == MESHSEAL_PRIMITIVES_THREE);
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(mp));
    FREED(meshseal_params_free(three));
    FREED(meshseal_params_free(paper));

    /* Seal / verify argument errors; the mesh is unchanged after a failed seal. */
    _Alignas(8) unsigned char raw[2 * sizeof(meshseal_seal_stats)];
    meshseal_mesh *u = sphere_mesh(&s);
    EXPECT(meshseal_seal(NULL, k, p, &st), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_seal(u, NULL, p, &st), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_seal(u, (const meshseal_keys *)p, p, &st), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_seal(u, k, (const meshseal_params *)k, &st), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_seal((meshseal_mesh *)k, k, p, &st), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_seal(u, k, p, (meshseal_seal_stats *)(void *)(raw + 1)), MESHSEAL_E_INVALID_ARGUMENT);
    r = (meshseal_report *)(uintptr_t)1;
    EXPECT(meshseal_verify(NULL, k, p, &r), MESHSEAL_E_NULL_POINTER);
    CHECK(r == NULL);
    EXPECT(meshseal_verify(u, NULL, p, &r), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_verify(u, k, p, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_verify((const meshseal_mesh *)p, k, p, &r), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_verify(u, k, (const meshseal_params *)u, &r), MESHSEAL_E_INVALID_HANDLE);
    CHECK(r == NULL);
    /* Unsealed: verifies (no error) but is not authentic. */
    OK(meshseal_verify(u, k, p, &r));
    OK(meshseal_report_authentic(r, &auth));
    CHECK(!auth);
    FREED(meshseal_report_free(r));
    double *before = (double *)malloc(3 * nv * sizeof(double));
    double *after = (double *)malloc(3 * nv * sizeof(double));
    OK(meshseal_mesh_positions_f64(u, before, 3 * nv, NULL));

    /* Topology errors, from seal and verify. A flipped triangle: inconsistent orientation. */
    uint32_t *flip = (uint32_t *)malloc(3 * s.face_count * sizeof(uint32_t));
    memcpy(flip, s.indices, 3 * s.face_count * sizeof(uint32_t));
    uint32_t tmp = flip[1];
    flip[1] = flip[2];
    flip[2] = tmp;
    meshseal_mesh *bad = NULL;
    OK(meshseal_mesh_new_f64(s.xyz, nv, flip, s.face_count, &bad));
    EXPECT(meshseal_seal(bad, k, p, &st), MESHSEAL_E_INCONSISTENT_ORIENTATION);
    r = (meshseal_report *)(uintptr_t)1;
    EXPECT(meshseal_verify(bad, k, p, &r), MESHSEAL_E_INCONSISTENT_ORIENTATION);
    CHECK(r == NULL);
    FREED(meshseal_mesh_free(bad));
    /* Not semi-regular: the coarse icosahedron itself. */
    OK(meshseal_mesh_new_f64(s.xyz, 12, (const uint32_t[]){0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11,
                                                           1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8,
                                                           3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9,
                                                           4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1},
                             20, &bad));
    EXPECT(meshseal_seal(bad, k, p, &st), MESHSEAL_E_NOT_SEMI_REGULAR);
    /* Verify reports on every manifold mesh: broken connectivity is tampering. */
    OK(meshseal_verify(bad, k, p, &r));
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(!sum.authentic && sum.verdict == MESHSEAL_VERDICT_TAMPERED && sum.region_count >= 1);
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(bad));
    /* A non-manifold edge: three triangles on edge (0, 1). */
    const double fan[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
    OK(meshseal_mesh_new_f64(fan, 5, (const uint32_t[]){0, 1, 2, 1, 0, 3, 1, 0, 4}, 3, &bad));
    EXPECT(meshseal_seal(bad, k, p, &st), MESHSEAL_E_NON_MANIFOLD_EDGE);
    FREED(meshseal_mesh_free(bad));
    /* A non-manifold vertex: two triangles touching at vertex 0 (a bowtie). */
    OK(meshseal_mesh_new_f64(fan, 5, (const uint32_t[]){0, 1, 2, 0, 3, 4}, 2, &bad));
    EXPECT(meshseal_seal(bad, k, p, &st), MESHSEAL_E_NON_MANIFOLD_VERTEX);
    FREED(meshseal_mesh_free(bad));
    /* Duplicate faces. */
    OK(meshseal_mesh_new_f64(fan, 3, (const uint32_t[]){0, 1, 2, 1, 2, 0}, 2, &bad));
    EXPECT(meshseal_verify(bad, k, p, &r), MESHSEAL_E_DUPLICATE_FACE);
    FREED(meshseal_mesh_free(bad));

    OK(meshseal_mesh_positions_f64(u, after, 3 * nv, NULL));
    CHECK(memcmp(before, after, 3 * nv * sizeof(double)) == 0);
    FREED(meshseal_mesh_free(u));
    FREED(meshseal_mesh_free(m));
    EXPECT(meshseal_seal(m, k, p, &st), MESHSEAL_E_INVALID_HANDLE);
    EXPECT(meshseal_verify(m, k, p, &r), MESHSEAL_E_INVALID_HANDLE);
    FREED(meshseal_mesh_free(m32));
    FREED(meshseal_params_free(p));
    FREED(meshseal_keys_free(k));
    free(flip), free(before), free(after), free(f), free(valid), free(idx);
    test_sphere_free(&s);
}

/* ---------------------------------------------------------------- threads */
typedef struct shared {
    const meshseal_mesh *mesh;
    const meshseal_keys *keys;
    const meshseal_params *params;
    int ok;
} shared;

/* The two seal errors that need a particular mesh: SEAL_FAILED (a mesh too far
 * from the origin for float32) and ZERO_LENGTH_COARSE_EDGE (two even end points
 * of a coarse edge moved together); a failed seal leaves the mesh as it was. */
static void test_seal_errors(void) {
    test_sphere s;
    CHECK(test_sphere_make(3, &s) == 0);
    const size_t nv = s.vertex_count;
    meshseal_keys *k = make_keys();
    double *far = (double *)malloc(3 * nv * sizeof(double));
    double *back = (double *)malloc(3 * nv * sizeof(double));
    for (size_t i = 0; i < 3 * nv; i++) far[i] = s.xyz[i] + (i % 3 == 0 ? 1e9 : 0.0);
    meshseal_mesh *m = NULL;
    OK(meshseal_mesh_new_f64(far, nv, s.indices, s.face_count, &m));
    EXPECT(meshseal_seal(m, k, NULL, NULL), MESHSEAL_E_SEAL_FAILED);
    CHECK(contains(meshseal_last_error_message(), "too large"));
    OK(meshseal_mesh_positions_f64(m, back, 3 * nv, NULL));
    CHECK(memcmp(far, back, 3 * nv * sizeof(double)) == 0);
    FREED(meshseal_mesh_free(m));

    /* Find a coarse edge through a report, then collapse it. */
    meshseal_mesh *ok = sphere_mesh(&s);
    meshseal_report *r = NULL;
    OK(meshseal_verify(ok, k, NULL, &r));
    const size_t n_edges = nv - 162;
    uint32_t *abo = (uint32_t *)malloc(3 * n_edges * sizeof(uint32_t));
    OK(meshseal_report_edges(r, abo, 3 * n_edges, NULL));
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(ok));
    uint32_t a = abo[0], b = abo[1];
    free(abo);
    memcpy(far, s.xyz, 3 * nv * sizeof(double));
    for (int c = 0; c < 3; c++) far[3 * b + c] = far[3 * a + c];
    OK(meshseal_mesh_new_f64(far, nv, s.indices, s.face_count, &m));
    EXPECT(meshseal_seal(m, k, NULL, NULL), MESHSEAL_E_ZERO_LENGTH_COARSE_EDGE);
    CHECK(contains(meshseal_last_error_message(), "zero length"));
    /* Verify always reports on a manifold mesh: the zero-length coarse edge
     * is located as damage, so the mesh is tampered. */
    OK(meshseal_verify(m, k, NULL, &r));
    bool zero_auth = true;
    OK(meshseal_report_authentic(r, &zero_auth));
    CHECK(!zero_auth);
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(m));
    free(far);
    free(back);
    FREED(meshseal_keys_free(k));
    test_sphere_free(&s);
}

/* ------------------------------------------------- progress and cancel */
typedef struct {
    int calls;
    int stop_at; /* cancel at this call (0: never) */
    float last;
    int ordered;
} progress_log;

static int32_t on_progress(float fraction, void *user) {
    progress_log *log = (progress_log *)user;
    log->ordered &= fraction >= log->last && fraction >= 0.0f && fraction <= 1.0f;
    log->last = fraction;
    log->calls++;
    return log->stop_at > 0 && log->calls >= log->stop_at;
}

static void test_progress(void) {
    test_sphere s;
    CHECK(test_sphere_make(3, &s) == 0);
    const size_t nv = s.vertex_count;
    meshseal_keys *k = make_keys();
    meshseal_params *p = NULL;
    OK(meshseal_params_new_calibrated(&p));
    double *before = (double *)malloc(3 * nv * sizeof(double));
    double *after = (double *)malloc(3 * nv * sizeof(double));

    /* A whole seal: at most 100 calls, non-decreasing, the last one 1.0. */
    meshseal_mesh *full_mesh = sphere_mesh(&s);
    progress_log full = {0, 0, 0.0f, 1};
    OK(meshseal_seal_with_progress(full_mesh, k, p, NULL, on_progress, &full));
    CHECK(full.calls >= 5 && full.calls <= 100);
    CHECK(full.ordered && full.last == 1.0f);

    /* Cancelled at several calls: MESHSEAL_E_CANCELLED, the mesh bit-identical,
     * the stats untouched, no call after the cancelling one. */
    meshseal_mesh *m = sphere_mesh(&s);
    OK(meshseal_mesh_positions_f64(m, before, 3 * nv, NULL));
    const int stops[] = {1, 2, full.calls / 2, full.calls - 1};
    for (size_t i = 0; i < sizeof stops / sizeof stops[0]; ++i) {
        progress_log log = {0, stops[i], 0.0f, 1};
        meshseal_seal_stats st, untouched;
        memset(&st, 0xab, sizeof st);
        st.struct_size = sizeof st;
        untouched = st;
        EXPECT(meshseal_seal_with_progress(m, k, p, &st, on_progress, &log), MESHSEAL_E_CANCELLED);
        CHECK(contains(meshseal_last_error_message(), "cancelled"));
        CHECK(log.calls == stops[i] && log.ordered);
        CHECK(memcmp(&st, &untouched, sizeof st) == 0);
        OK(meshseal_mesh_positions_f64(m, after, 3 * nv, NULL));
        CHECK(memcmp(before, after, 3 * nv * sizeof(double)) == 0);
    }
    int32_t prec = -1;
    OK(meshseal_mesh_precision(m, &prec));
    CHECK(prec == MESHSEAL_PRECISION_F64);
    /* NULL callback: a plain seal. */
    OK(meshseal_seal_with_progress(m, k, p, NULL, NULL, NULL));
    OK(meshseal_mesh_positions_f64(m, after, 3 * nv, NULL));
    CHECK(memcmp(before, after, 3 * nv * sizeof(double)) != 0);

    /* A cancelled verify: MESHSEAL_E_CANCELLED and no report. */
    meshseal_report *r = (meshseal_report *)(uintptr_t)1;
    progress_log vlog = {0, 1, 0.0f, 1};
    EXPECT(meshseal_verify_with_progress(m, k, p, &r, on_progress, &vlog), MESHSEAL_E_CANCELLED);
    CHECK(r == NULL && vlog.calls == 1);
    progress_log vfull = {0, 0, 0.0f, 1};
    OK(meshseal_verify_with_progress(m, k, p, &r, on_progress, &vfull));
    CHECK(vfull.calls >= 5 && vfull.calls <= 100 && vfull.ordered && vfull.last == 1.0f);
    bool auth = false;
    OK(meshseal_report_authentic(r, &auth));
    CHECK(auth);
    FREED(meshseal_report_free(r));
    OK(meshseal_verify_with_progress(m, k, p, &r, NULL, NULL));
    FREED(meshseal_report_free(r));

    free(before);
    free(after);
    FREED(meshseal_mesh_free(m));
    FREED(meshseal_mesh_free(full_mesh));
    FREED(meshseal_params_free(p));
    FREED(meshseal_keys_free(k));
    test_sphere_free(&s);
}

static void *verify_thread(void *arg) {
    shared *sh = (shared *)arg;
    sh->ok = 1;
    for (int i = 0; i < 3; ++i) {
        meshseal_report *r = NULL;
        bool auth = false;
        sh->ok &= meshseal_verify(sh->mesh, sh->keys, sh->params, &r) == MESHSEAL_OK;
        sh->ok &= meshseal_report_authentic(r, &auth) == MESHSEAL_OK && auth;
        sh->ok &= meshseal_report_free(r) == MESHSEAL_OK;
    }
    /* This thread's error does not leak into the others. */
    sh->ok &= meshseal_keys_generate(NULL) == MESHSEAL_E_NULL_POINTER;
    sh->ok &= meshseal_last_error_code() == MESHSEAL_E_NULL_POINTER;
    return NULL;
}

static void test_threads(void) {
    test_sphere s;
    CHECK(test_sphere_make(2, &s) == 0);
    meshseal_keys *k = make_keys();
    meshseal_params *p = NULL;
    OK(meshseal_params_new_calibrated(&p));
    meshseal_mesh *m = sphere_mesh(&s);
    OK(meshseal_seal(m, k, p, NULL));
    EXPECT(meshseal_test_panic(), MESHSEAL_E_PANIC);
    enum { N = 4 };
    pthread_t th[N];
    shared sh[N];
    for (int i = 0; i < N; ++i) {
        sh[i] = (shared){m, k, p, 0};
        CHECK(pthread_create(&th[i], NULL, verify_thread, &sh[i]) == 0);
    }
    for (int i = 0; i < N; ++i) {
        CHECK(pthread_join(th[i], NULL) == 0);
        CHECK(sh[i].ok);
    }
    CHECK(meshseal_last_error_code() == MESHSEAL_E_PANIC); /* main thread's error untouched */
    FREED(meshseal_mesh_free(m));
    FREED(meshseal_params_free(p));
    FREED(meshseal_keys_free(k));
    test_sphere_free(&s);
}

int main(void) {
    size_t live = meshseal_live_handle_count();
    CHECK(live == 0);
    test_version();
    test_errors();
    test_keys();
    test_params();
    test_mesh();
    test_seal_verify();
    test_seal_errors();
    test_progress();
    test_threads();
    CHECK(meshseal_live_handle_count() == live); /* every handle was freed */
    return finish("C API test");
}
