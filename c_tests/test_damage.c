/* C11 test of connectivity damage through the C ABI (issue 13): a sealed mesh
 * with one flipped edge, or with one face deleted, is a report (MESHSEAL_OK),
 * not an error, with verdict TAMPERED, every changed vertex flagged, a region
 * at the change whose damage code says why, nothing flagged beyond 2 fine
 * rings of the change outside the damage regions, and neither a wrong key nor
 * other settings named. Also: the settings the seal was made with
 * (settings_mismatch, meshseal_report_reason()), what the seal recorded
 * (sealed_precision, structure_changes, meshseal_report_provenance()) and the
 * struct_size rule of the fields appended to meshseal_report_summary and
 * meshseal_region.
 * Exit status 0 when every check passes; each failed check prints its line. */
#include "common/check.h"
#include "common/test_sphere.h"

#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { FAR = 1 << 30 };

/* Ring distance (along the edges of `tris`) of every vertex from `from`, up to 3. */
static int *ring_distance(const uint32_t *tris, size_t nf, size_t nv, const uint32_t *from, size_t nfrom) {
    int *d = (int *)malloc(nv * sizeof(int));
    for (size_t v = 0; v < nv; ++v) d[v] = FAR;
    for (size_t i = 0; i < nfrom; ++i) d[from[i]] = 0;
    for (int r = 0; r < 3; ++r)
        for (size_t f = 0; f < nf; ++f)
            for (int k = 0; k < 3; ++k) {
                uint32_t a = tris[3 * f + k], b = tris[3 * f + (k + 1) % 3];
                if (d[a] == r && d[b] > r + 1) d[b] = r + 1;
                if (d[b] == r && d[a] > r + 1) d[a] = r + 1;
            }
    return d;
}

static int adjacent(const uint32_t *tris, size_t nf, uint32_t a, uint32_t b) {
    for (size_t f = 0; f < nf; ++f) {
        int ha = 0, hb = 0;
        for (int k = 0; k < 3; ++k) ha |= tris[3 * f + k] == a, hb |= tris[3 * f + k] == b;
        if (ha && hb) return 1;
    }
    return 0;
}

/* The face holding the half-edge a -> b, or -1. */
static long face_of(const uint32_t *tris, size_t nf, uint32_t a, uint32_t b) {
    for (size_t f = 0; f < nf; ++f)
        for (int k = 0; k < 3; ++k)
            if (tris[3 * f + k] == a && tris[3 * f + (k + 1) % 3] == b) return (long)f;
    return -1;
}

/* Flip the fine edge u -> v of face `start` (or of the next face where the flip
 * makes no duplicate edge): faces (u, v, w) and (v, u, x) become (w, u, x) and
 * (x, v, w). Writes the four changed vertices. */
static void flip_edge(uint32_t *tris, size_t nf, size_t start, uint32_t changed[4]) {
    for (size_t i = 0; i < nf; ++i) {
        size_t f = (start + i) % nf;
        uint32_t u = tris[3 * f], v = tris[3 * f + 1], w = tris[3 * f + 2];
        long g = face_of(tris, nf, v, u);
        if (g < 0) continue;
        uint32_t x = 0;
        for (int k = 0; k < 3; ++k)
            if (tris[3 * g + k] != u && tris[3 * g + k] != v) x = tris[3 * g + k];
        if (adjacent(tris, nf, w, x)) continue;
        const uint32_t a[3] = {w, u, x}, b[3] = {x, v, w};
        memcpy(&tris[3 * f], a, sizeof a);
        memcpy(&tris[3 * (size_t)g], b, sizeof b);
        changed[0] = u, changed[1] = v, changed[2] = w, changed[3] = x;
        return;
    }
    CHECK(!"no edge to flip");
}

/* Verify a damaged copy of the sealed mesh and check the report. */
static void check_damage(const char *what, const float *xyz, size_t nv, const uint32_t *tris, size_t nf,
                         const uint32_t *changed, size_t nchanged, int32_t expect_damage, const meshseal_keys *k) {
    meshseal_mesh *m = NULL;
    OK(meshseal_mesh_new_f32(xyz, nv, tris, nf, &m));
    meshseal_report *r = NULL;
    OK(meshseal_verify(m, k, NULL, &r)); /* a report, not an error */
    CHECK(r != NULL);
    if (!r) {
        FREED(meshseal_mesh_free(m));
        return;
    }
    meshseal_report_summary sum = {.struct_size = sizeof sum};
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(!sum.authentic && sum.verdict == MESHSEAL_VERDICT_TAMPERED);
    CHECK(sum.vertex_count == nv && sum.region_count >= 1 && sum.invalid_vertex_count >= 1);
    CHECK(!sum.likely_wrong_key && sum.settings_mismatch == MESHSEAL_SETTINGS_MATCH);
    bool auth = true;
    OK(meshseal_report_authentic(r, &auth));
    CHECK(!auth);

    uint8_t *state = (uint8_t *)malloc(nv);
    OK(meshseal_report_vertex_states(r, state, nv, NULL));
    size_t covered = 0;
    for (size_t i = 0; i < nchanged; ++i) covered += state[changed[i]] != MESHSEAL_STATE_VALID;
    CHECK(covered == nchanged); /* every changed vertex flagged */

    /* The regions: which vertices are in one with a damage code, and one at the change. */
    uint8_t *in_damage = (uint8_t *)calloc(nv, 1);
    size_t in_regions = 0, damage_at_change = 0;
    int32_t reason_at_change = -1;
    for (size_t g = 0; g < sum.region_count; ++g) {
        meshseal_region reg = {.struct_size = sizeof reg};
        OK(meshseal_report_region(r, g, &reg));
        CHECK(reg.damage >= MESHSEAL_DAMAGE_NONE && reg.damage <= MESHSEAL_DAMAGE_DEGENERATE_EDGE);
        /* Stored as float32, sealed for it: nothing is undecidable here. */
        CHECK(!reg.undecidable);
        uint32_t *rv = (uint32_t *)malloc((reg.vertex_count ? reg.vertex_count : 1) * sizeof(uint32_t));
        OK(meshseal_report_region_vertices(r, g, rv, reg.vertex_count, NULL));
        int at_change = 0;
        for (size_t i = 0; i < reg.vertex_count; ++i) {
            CHECK(rv[i] < nv && state[rv[i]] != MESHSEAL_STATE_VALID);
            if (reg.damage != MESHSEAL_DAMAGE_NONE) in_damage[rv[i]] = 1;
            for (size_t c = 0; c < nchanged; ++c) at_change |= rv[i] == changed[c];
        }
        if (at_change && reg.damage != MESHSEAL_DAMAGE_NONE) {
            ++damage_at_change;
            reason_at_change = reg.damage;
        }
        /* An older caller's 0.1 region (before `damage`): filled up to its end, damage untouched. */
        meshseal_region old;
        memset(&old, 0x5a, sizeof old);
        old.struct_size = offsetof(meshseal_region, damage);
        OK(meshseal_report_region(r, g, &old));
        CHECK(old.vertex_count == reg.vertex_count && old.bbox_max[2] == reg.bbox_max[2]);
        int32_t canary;
        memset(&canary, 0x5a, sizeof canary);
        CHECK(old.damage == canary);
        in_regions += reg.vertex_count;
        free(rv);
    }
    CHECK(damage_at_change >= 1);
    CHECK(reason_at_change == expect_damage);

    /* Nothing flagged beyond 2 rings of the change, except where the subdivision
     * structure could not be recovered (in a damage region). */
    int *d = ring_distance(tris, nf, nv, changed, nchanged);
    size_t flagged = 0, beyond_judged = 0, beyond_unrecovered = 0;
    int max_ring = 0;
    for (size_t v = 0; v < nv; ++v) {
        if (state[v] == MESHSEAL_STATE_VALID) continue;
        ++flagged;
        if (d[v] > max_ring) max_ring = d[v];
        if (d[v] > 2) {
            if (in_damage[v])
                ++beyond_unrecovered;
            else
                ++beyond_judged;
        }
    }
    CHECK(beyond_judged == 0);
    CHECK(flagged == in_regions); /* the regions partition the vertices that are not valid */

    char reason[512];
    OK(meshseal_report_reason(r, reason, sizeof reason, NULL));
    printf("%-12s report OK, verdict %d (TAMPERED=%d), %zu of %zu changed vertices flagged, %zu flagged in all, "
           "max ring %s%d, beyond 2 rings %zu judged / %zu unrecovered, %zu regions, damage code %d at the change; "
           "reason \"%s\"\n",
           what, sum.verdict, MESHSEAL_VERDICT_TAMPERED, covered, nchanged, flagged, max_ring >= FAR ? "far: " : "",
           max_ring >= FAR ? -1 : max_ring, beyond_judged, beyond_unrecovered, sum.region_count, reason_at_change,
           reason);
    free(d), free(in_damage), free(state);
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(m));
}

/* The settings travel with the seal: the paper preset given for a keyed seal is
 * named and the report is the keyed check; the right settings name nothing. */
static void check_settings(const float *xyz, size_t nv, const uint32_t *tris, size_t nf, const meshseal_keys *k) {
    meshseal_mesh *m = NULL;
    OK(meshseal_mesh_new_f32(xyz, nv, tris, nf, &m));
    meshseal_report *r = NULL;
    OK(meshseal_verify(m, k, NULL, &r));
    meshseal_report_summary sum = {.struct_size = sizeof sum};
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(sum.authentic && sum.verdict == MESHSEAL_VERDICT_AUTHENTIC);
    CHECK(sum.settings_mismatch == MESHSEAL_SETTINGS_MATCH && !sum.likely_wrong_key);
    size_t needed = 99;
    EXPECT(meshseal_report_reason(r, NULL, 0, &needed), MESHSEAL_E_BUFFER_TOO_SMALL);
    char reason[512];
    OK(meshseal_report_reason(r, reason, sizeof reason, NULL));
    CHECK(needed == strlen(reason) + 1);
    /* Authentic: no reason, or only the note that a mesh this small carries an
     * anonymous seal (too few distinct carriers for an identity). */
    CHECK(reason[0] == '\0' || strncmp(reason, "anonymous seal", 14) == 0);
    /* A caller of the struct without settings_mismatch: written up to its end only. */
    meshseal_report_summary older;
    memset(&older, 0x5a, sizeof older);
    older.struct_size = offsetof(meshseal_report_summary, settings_mismatch);
    OK(meshseal_report_get_summary(r, &older));
    int32_t canary;
    memset(&canary, 0x5a, sizeof canary);
    CHECK(older.payload_len == sum.payload_len && older.settings_mismatch == canary);
    FREED(meshseal_report_free(r));

    meshseal_params *paper = NULL;
    OK(meshseal_params_new_paper(&paper));
    OK(meshseal_verify(m, k, paper, &r));
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(sum.settings_mismatch == MESHSEAL_SETTINGS_SEALED_KEYED);
    CHECK(sum.verdict == MESHSEAL_VERDICT_AUTHENTIC); /* judged by the keyed scheme, the seal's */
    EXPECT(meshseal_report_reason(r, NULL, 0, &needed), MESHSEAL_E_BUFFER_TOO_SMALL);
    CHECK(needed > 1 && needed <= sizeof reason);
    EXPECT(meshseal_report_reason(r, reason, needed - 1, NULL), MESHSEAL_E_BUFFER_TOO_SMALL);
    OK(meshseal_report_reason(r, reason, sizeof reason, NULL));
    CHECK(strlen(reason) + 1 == needed && contains(reason, "keyed scheme"));
    printf("paper preset on a keyed seal: settings_mismatch %d (SEALED_KEYED=%d), verdict %d; reason \"%s\"\n",
           sum.settings_mismatch, MESHSEAL_SETTINGS_SEALED_KEYED, sum.verdict, reason);
    EXPECT(meshseal_report_reason(NULL, reason, sizeof reason, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_reason(r, NULL, sizeof reason, NULL), MESHSEAL_E_NULL_POINTER);
    FREED(meshseal_report_free(r));
    FREED(meshseal_params_free(paper));
    FREED(meshseal_mesh_free(m));
}

/* Two spheres side by side as one mesh (the second moved 4 along x), float64. */
static meshseal_mesh *two_spheres(const test_sphere *s) {
    const size_t nv = s->vertex_count, nf = s->face_count;
    double *xyz = (double *)malloc(6 * nv * sizeof(double));
    uint32_t *tris = (uint32_t *)malloc(6 * nf * sizeof(uint32_t));
    for (size_t i = 0; i < 3 * nv; ++i) xyz[i] = xyz[3 * nv + i] = s->xyz[i];
    for (size_t v = 0; v < nv; ++v) xyz[3 * (nv + v)] += 4.0;
    for (size_t i = 0; i < 3 * nf; ++i) {
        tris[i] = s->indices[i];
        tris[3 * nf + i] = s->indices[i] + (uint32_t)nv;
    }
    meshseal_mesh *m = NULL;
    OK(meshseal_mesh_new_f64(xyz, 2 * nv, tris, 2 * nf, &m));
    free(xyz), free(tris);
    return m;
}

/* What the seal recorded, read back through the summary's 0.2 fields and
 * meshseal_report_provenance(): a seal with a header (two 2562-vertex spheres)
 * names its precision and its one identity, with every edge valid under it;
 * the same mesh with one sphere deleted is tampered with the
 * COMPONENTS_REMOVED bit. A wrong key recovers no header. */
static void check_provenance(const meshseal_keys *k) {
    test_sphere s;
    CHECK(test_sphere_make(4, &s) == 0);
    const size_t nv = s.vertex_count, nf = s.face_count;
    meshseal_mesh *m = two_spheres(&s);
    OK(meshseal_seal(m, k, NULL, NULL));
    float *xyz = (float *)malloc(6 * nv * sizeof(float));
    OK(meshseal_mesh_positions_f32(m, xyz, 6 * nv, NULL));
    FREED(meshseal_mesh_free(m));
    uint32_t *tris = (uint32_t *)malloc(6 * nf * sizeof(uint32_t));
    for (size_t i = 0; i < 3 * nf; ++i) {
        tris[i] = s.indices[i];
        tris[3 * nf + i] = s.indices[i] + (uint32_t)nv;
    }

    OK(meshseal_mesh_new_f32(xyz, 2 * nv, tris, 2 * nf, &m));
    meshseal_report *r = NULL;
    OK(meshseal_verify(m, k, NULL, &r));
    meshseal_report_summary sum = {.struct_size = sizeof sum};
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(sum.authentic && sum.has_identity);
    CHECK(sum.sealed_precision == MESHSEAL_PRECISION_F32);
    CHECK(sum.structure_changes == 0);
    CHECK(sum.symmetric_edge_count <= sum.coarse_edge_count);
    CHECK(sum.provenance_count == 1);
    uint64_t id = 0;
    size_t edges = 0;
    OK(meshseal_report_provenance(r, 0, &id, &edges));
    CHECK(id == sum.identity && edges == sum.coarse_edge_count);
    id = 7, edges = 7;
    EXPECT(meshseal_report_provenance(r, 1, &id, &edges), MESHSEAL_E_INVALID_ARGUMENT);
    CHECK(id == 7 && edges == 7); /* nothing written */
    EXPECT(meshseal_report_provenance(r, 0, NULL, &edges), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_provenance(r, 0, &id, NULL), MESHSEAL_E_NULL_POINTER);
    EXPECT(meshseal_report_provenance(NULL, 0, &id, &edges), MESHSEAL_E_NULL_POINTER);
    /* A caller of the struct up to settings_mismatch: written up to its end only. */
    meshseal_report_summary older;
    memset(&older, 0x5a, sizeof older);
    older.struct_size = offsetof(meshseal_report_summary, symmetric_edge_count);
    OK(meshseal_report_get_summary(r, &older));
    size_t canary;
    memset(&canary, 0x5a, sizeof canary);
    CHECK(older.settings_mismatch == sum.settings_mismatch && older.symmetric_edge_count == canary);
    printf("two sealed spheres: identity %016llx, sealed precision %d, %zu symmetric of %zu edges, provenance %zu\n",
           (unsigned long long)sum.identity, sum.sealed_precision, sum.symmetric_edge_count, sum.coarse_edge_count,
           sum.provenance_count);
    FREED(meshseal_report_free(r));
    FREED(meshseal_mesh_free(m));

    /* The second sphere deleted: the first alone, every edge of it valid. */
    OK(meshseal_mesh_new_f32(xyz, nv, tris, nf, &m));
    OK(meshseal_verify(m, k, NULL, &r));
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(!sum.authentic && sum.verdict == MESHSEAL_VERDICT_TAMPERED);
    CHECK(sum.structure_changes & MESHSEAL_STRUCTURE_COMPONENTS_REMOVED);
    CHECK(sum.invalid_edge_count == 0);
    printf("one sphere deleted: verdict %d, structure changes 0x%x (COMPONENTS_REMOVED=%d)\n", sum.verdict,
           sum.structure_changes, MESHSEAL_STRUCTURE_COMPONENTS_REMOVED);
    FREED(meshseal_report_free(r));

    /* Another key: no header, so no sealed precision and no identity. */
    meshseal_keys *other = NULL;
    uint8_t sec[32] = {9};
    OK(meshseal_keys_from_secret(sec, 32, &other));
    OK(meshseal_verify(m, other, NULL, &r));
    OK(meshseal_report_get_summary(r, &sum));
    CHECK(!sum.authentic && !sum.has_identity);
    CHECK(sum.sealed_precision == MESHSEAL_PRECISION_UNKNOWN && sum.provenance_count == 0);
    CHECK(sum.structure_changes == 0);
    FREED(meshseal_report_free(r));
    FREED(meshseal_keys_free(other));
    FREED(meshseal_mesh_free(m));
    free(xyz), free(tris);
    test_sphere_free(&s);
}

int main(void) {
    test_sphere s;
    CHECK(test_sphere_make(3, &s) == 0);
    const size_t nv = s.vertex_count, nf = s.face_count;
    meshseal_keys *k = make_keys();
    meshseal_mesh *m = NULL;
    OK(meshseal_mesh_new_f64(s.xyz, nv, s.indices, nf, &m));
    OK(meshseal_seal(m, k, NULL, NULL));
    float *xyz = (float *)malloc(3 * nv * sizeof(float));
    OK(meshseal_mesh_positions_f32(m, xyz, 3 * nv, NULL));
    FREED(meshseal_mesh_free(m));

    check_settings(xyz, nv, s.indices, nf, k);
    check_provenance(k);

    /* One flipped edge. */
    uint32_t *tris = (uint32_t *)malloc(3 * nf * sizeof(uint32_t));
    memcpy(tris, s.indices, 3 * nf * sizeof(uint32_t));
    uint32_t changed[4];
    flip_edge(tris, nf, nf / 3 + 7, changed);
    check_damage("flipped edge", xyz, nv, tris, nf, changed, 4, MESHSEAL_DAMAGE_CONNECTIVITY_CHANGED, k);

    /* One deleted face (its vertices stay: every one is in other faces). */
    memcpy(tris, s.indices, 3 * nf * sizeof(uint32_t));
    const size_t gone = 2 * nf / 3 + 5;
    memcpy(changed, &tris[3 * gone], 3 * sizeof(uint32_t));
    memmove(&tris[3 * gone], &tris[3 * (gone + 1)], 3 * (nf - gone - 1) * sizeof(uint32_t));
    check_damage("deleted face", xyz, nv, tris, nf - 1, changed, 3, MESHSEAL_DAMAGE_FACES_MISSING, k);

    free(tris), free(xyz);
    FREED(meshseal_keys_free(k));
    test_sphere_free(&s);
    CHECK(meshseal_live_handle_count() == 0);
    return finish("connectivity damage test");
}
