/* Seal a small semi-regular mesh and verify it, through an installed meshseal. */
#include <meshseal.h>

#include <stdio.h>
#include <stdlib.h>

/* An octahedron subdivided once (1-to-4): 18 vertices, 32 triangles; the odd
 * vertices are pushed off the midpoints so the wavelet coefficients are not 0. */
static const double xyz[] = {
    1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, /* 0-5: even */
    .62, .55, .05, -.52, .61, -.04, -.58, -.5, .06, .51, -.63, -.03, /* 6-9: xy midpoints */
    .6, .04, .57, -.55, -.05, .62, .03, .59, .52, -.06, -.54, .6, /* 10-13: +z */
    .58, -.03, -.6, -.6, .05, -.53, .04, .55, -.61, -.05, -.62, -.56, /* 14-17: -z */
};
/* The 8 octahedron faces (a b c), each split into 4. */
static const unsigned oct[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                   {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};

static unsigned mid(unsigned a, unsigned b) {
    static const unsigned pairs[12][3] = {{0, 2, 6},  {1, 2, 7},  {1, 3, 8},  {0, 3, 9},
                                          {0, 4, 10}, {1, 4, 11}, {2, 4, 12}, {3, 4, 13},
                                          {0, 5, 14}, {1, 5, 15}, {2, 5, 16}, {3, 5, 17}};
    for (int i = 0; i < 12; ++i)
        if ((pairs[i][0] == a && pairs[i][1] == b) || (pairs[i][0] == b && pairs[i][1] == a)) return pairs[i][2];
    return 0;
}

#define TRY(call)                                                                                   \
    do {                                                                                            \
        int32_t rc_ = (call);                                                                       \
        if (rc_ != MESHSEAL_OK) {                                                                   \
            fprintf(stderr, "%s: %s (%s)\n", #call, meshseal_error_name(rc_), meshseal_last_error_message()); \
            return 1;                                                                               \
        }                                                                                           \
    } while (0)

int main(void) {
    uint32_t idx[32 * 3];
    for (int f = 0; f < 8; ++f) {
        unsigned a = oct[f][0], b = oct[f][1], c = oct[f][2];
        unsigned ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
        unsigned q[12] = {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca};
        for (int k = 0; k < 12; ++k) idx[12 * f + k] = q[k];
    }
    if (meshseal_version_number() / 100 != MESHSEAL_VERSION_NUMBER / 100) {
        fprintf(stderr, "header %s, library %s\n", MESHSEAL_VERSION_STRING, meshseal_version());
        return 1;
    }
    meshseal_mesh *mesh = NULL;
    meshseal_keys *keys = NULL;
    meshseal_report *report = NULL;
    meshseal_seal_stats stats = {.struct_size = sizeof stats};
    bool authentic = false;
    TRY(meshseal_mesh_new_f64(xyz, 18, idx, 32, &mesh));
    TRY(meshseal_keys_generate(&keys));
    TRY(meshseal_seal(mesh, keys, NULL, &stats));
    TRY(meshseal_verify(mesh, keys, NULL, &report));
    TRY(meshseal_report_authentic(report, &authentic));
    printf("meshseal %s: sealed %zu coarse edges, authentic = %s\n", meshseal_version(), stats.edges_sealed,
           authentic ? "yes" : "no");
    meshseal_report_free(report);
    meshseal_keys_free(keys);
    meshseal_mesh_free(mesh);
    return authentic && stats.edges_sealed == 12 ? 0 : 1;
}
