/*
 * error_handling.c: what every kind of bad input gets back from the spume C API.
 *
 * Every call returns a SpumeStatus; on failure spume_last_error() has a message saying what to
 * change. Messages of calls on a simulation are kept on its handle (spume_last_error(sim, ...)) and
 * also sent to the log callback given in its description. Calls without a handle (create, the
 * camera helpers, the *_INIT macros, any call given a NULL handle) keep theirs per thread, in
 * spume_last_error(NULL, ...), and log nothing: not even spume_sim_create calls the log callback
 * of the desc it rejects. A rejected call changes nothing, which this example checks after every
 * one: the water is bit-identical, one SPUME_LOG_ERROR was logged with the same message, and the
 * simulation still steps.
 *
 * A ctest-style test: prints one line per case, exit code 0 when every case gets exactly the
 * expected status, 1 otherwise.
 */
#include "spume.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static SpumeSim *sim = NULL; /* the simulation every rejected call is tried on */
static int failures = 0;

/* ---- the log callback: counts what the library reports ------------------------------------- */

typedef struct LogCounter {
    int errors;
    int warnings;
    char last_error[512];
} LogCounter;

static LogCounter log_counter;

static void on_log(void *user_data, uint32_t level, const char *message)
{
    LogCounter *counter = user_data;
    if (level == SPUME_LOG_ERROR) {
        counter->errors++;
        strncpy(counter->last_error, message, sizeof counter->last_error - 1);
        counter->last_error[sizeof counter->last_error - 1] = '\0';
    } else if (level == SPUME_LOG_WARNING) {
        counter->warnings++;
    }
}

/* ---- helpers ------------------------------------------------------------------------------- */

static void fail(const char *what, const char *detail)
{
    fflush(stdout); /* keep stdout and stderr in order */
    fprintf(stderr, "FAIL %s: %s\n", what, detail);
    failures++;
}

/* For set-up calls that must succeed. */
static void check(const SpumeSim *s, SpumeStatus status, const char *what)
{
    char message[512];
    if (status == SPUME_OK)
        return;
    spume_last_error(s, message, sizeof message);
    fflush(stdout);
    fprintf(stderr, "error_handling: %s failed: %s: %s\n", what, spume_status_name(status),
            message);
    exit(1);
}

static uint64_t water_checksum(void)
{
    SpumeWaterBuffer water;
    uint64_t h = 1469598103934665603ull; /* FNV-1a over the position bits */
    size_t i;
    check(sim, spume_sim_get_water_buffer(sim, &water), "spume_sim_get_water_buffer");
    for (i = 0; i < 3 * water.count; i++) {
        uint32_t bits;
        memcpy(&bits, &water.positions[i], sizeof bits);
        h = (h ^ bits) * 1099511628211ull;
    }
    return h ^ water.count;
}

static uint64_t steps_taken(void)
{
    SpumeStats stats;
    SPUME_STATS_INIT(&stats);
    check(sim, spume_sim_get_stats(sim, &stats), "spume_sim_get_stats");
    return stats.step;
}

typedef struct Snapshot {
    uint64_t water;
    uint64_t step;
    int logged_errors;
} Snapshot;

static Snapshot snapshot(void)
{
    Snapshot s;
    s.water = water_checksum();
    s.step = steps_taken();
    s.logged_errors = log_counter.errors;
    return s;
}

/* Checks a rejected call: the exact status, its message, that nothing changed, and that the
 * simulation still steps. on_handle: the call was made on `sim` (message on the handle and in the
 * log), otherwise it had no handle (message in spume_last_error(NULL, ...); only a failed
 * spume_sim_create logs, through its own desc's callback). */
static void rejected(Snapshot before, SpumeStatus got, SpumeStatus want, int on_handle,
                     const char *call)
{
    char message[512], detail[1024];
    spume_last_error(on_handle ? sim : NULL, message, sizeof message);
    if (got == SPUME_OK) {
        sprintf(detail, "accepted (SPUME_OK), expected %s", spume_status_name(want));
        fail(call, detail);
    } else if (got != want) {
        sprintf(detail, "got %s, expected %s (message: \"%.400s\")", spume_status_name(got),
                spume_status_name(want), message);
        fail(call, detail);
    } else {
        printf("ok  %-27s %s\n    -> %s\n", spume_status_name(got), call, message);
        if (message[0] == '\0')
            fail(call, "spume_last_error gave an empty message");
    }
    if (on_handle && got != SPUME_OK) {
        if (log_counter.errors != before.logged_errors + 1)
            fail(call, "the log callback did not get exactly one SPUME_LOG_ERROR");
        else if (strcmp(log_counter.last_error, message) != 0)
            fail(call, "the logged message differs from spume_last_error");
    }
    /* Without a handle there is nobody's callback to call, except spume_sim_create's own desc:
     * a create that fails validation logs once through desc.log_callback. */
    if (!on_handle && log_counter.errors > before.logged_errors + 1)
        fail(call, "a call without the handle logged more than once");
    if (water_checksum() != before.water)
        fail(call, "the rejected call changed the water");
    if (steps_taken() != before.step)
        fail(call, "the rejected call changed the step count");
    check(sim, spume_sim_step(sim, 1.0f / 120.0f), "spume_sim_step after a rejected call");
}

/* REJECT(want, call): `call` on the simulation must return `want` and change nothing.
 * REJECT_NO_HANDLE(want, call): the same for a call that has no (or a NULL) handle. */
#define REJECT(want, call)                                                                        \
    do {                                                                                          \
        Snapshot before_ = snapshot();                                                            \
        rejected(before_, (call), (want), 1, #call);                                              \
    } while (0)
#define REJECT_NO_HANDLE(want, call)                                                              \
    do {                                                                                          \
        Snapshot before_ = snapshot();                                                            \
        rejected(before_, (call), (want), 0, #call);                                              \
    } while (0)

/* A 4x4 in the default layout: rotation part r (row-major 3x3, or NULL = identity), translation t. */
static void matrix(float m[16], const float *r, float tx, float ty, float tz)
{
    int row, col;
    memset(m, 0, 16 * sizeof(float));
    for (row = 0; row < 3; row++)
        for (col = 0; col < 3; col++)
            m[4 * col + row] = r ? r[3 * row + col] : (row == col ? 1.0f : 0.0f);
    m[12] = tx;
    m[13] = ty;
    m[14] = tz;
    m[15] = 1.0f;
}

/* A closed box mesh from lo to hi: vertex v has x from bit 0, y from bit 1, z from bit 2; the
 * triangles wind counter-clockwise seen from outside. */
static float cube_positions[8 * 3];
static void make_cube(const float lo[3], const float hi[3])
{
    int v, k;
    for (v = 0; v < 8; v++)
        for (k = 0; k < 3; k++)
            cube_positions[3 * v + k] = (v >> k) & 1 ? hi[k] : lo[k];
}
static const uint32_t cube_indices[12 * 3] = {
    0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5, 0, 1, 5, 0, 5, 4,
    2, 6, 7, 2, 7, 3, 0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6,
};

int main(void)
{
    SpumeSimDesc desc, bad;
    SpumeSimDesc *no_desc = NULL;
    SpumeSim *out = NULL;
    SpumeSolidId solid = 0, mesh_solid = 0;
    SpumeEmitterId emitter = 0;
    SpumeForceFieldId field = 0;
    SpumeKillRegionId kill = 0;
    SpumeCameraDesc camera, bad_camera;
    SpumeEmitterDesc emitter_desc, bad_emitter;
    SpumeForceFieldDesc field_desc, bad_field;
    SpumeWaterBuffer water;
    SpumeFoamBuffer foam;
    SpumeStats stats;
    size_t count = 0;
    const float lo[3] = {0.0f, 0.0f, 0.0f};
    const float hi[3] = {0.25f, 0.15f, 0.25f};
    const float zero[3] = {0.0f, 0.0f, 0.0f};
    const float nan3[3] = {NAN, 0.0f, 0.0f};
    const float inf3[3] = {0.0f, INFINITY, 0.0f};
    const float up[3] = {0.0f, 1.0f, 0.0f};
    const float eye[3] = {0.25f, 0.2f, 1.0f};
    const float target[3] = {0.25f, 0.1f, 0.1f};
    const float ahead[3] = {0.25f, 0.1f, 0.0f};
    const float behind[3] = {0.25f, 0.2f, 2.0f};
    float screen[3];
    float identity[16], scaled[16], mirrored[16], not_finite[16], wrong_layout[16];
    float projective[16];
    int i;

    /* ==== 1. The library ========================================================== */
    {
        static const char *names[11] = {
            "SPUME_OK",
            "SPUME_ERR_NULL_ARGUMENT",
            "SPUME_ERR_INVALID_ARGUMENT",
            "SPUME_ERR_ABI_MISMATCH",
            "SPUME_ERR_NOT_FOUND",
            "SPUME_ERR_CAPACITY_EXCEEDED",
            "SPUME_ERR_BUFFER_TOO_SMALL",
            "SPUME_ERR_IO",
            "SPUME_ERR_PANICKED",
            "SPUME_ERR_POISONED",
            "SPUME_ERR_NUMERICAL",
        };
        const SpumeStatus codes[11] = {
            SPUME_OK,
            SPUME_ERR_NULL_ARGUMENT,
            SPUME_ERR_INVALID_ARGUMENT,
            SPUME_ERR_ABI_MISMATCH,
            SPUME_ERR_NOT_FOUND,
            SPUME_ERR_CAPACITY_EXCEEDED,
            SPUME_ERR_BUFFER_TOO_SMALL,
            SPUME_ERR_IO,
            SPUME_ERR_PANICKED,
            SPUME_ERR_POISONED,
            SPUME_ERR_NUMERICAL,
        };
        const SpumeStatus unknown[3] = {11, 999, 0xffffffffu};
        for (i = 0; i < 11; i++) {
            if (strcmp(spume_status_name(codes[i]), names[i]) != 0)
                fail(names[i], "spume_status_name gives another name");
        }
        for (i = 0; i < 3; i++) {
            if (strcmp(spume_status_name(unknown[i]), "SPUME_STATUS_UNKNOWN") != 0)
                fail("spume_status_name(unknown code)", "is not SPUME_STATUS_UNKNOWN");
        }
        printf("ok  spume_status_name: the 11 codes, and 11, 999 and 0xffffffff -> %s\n",
               spume_status_name(999));
        if (spume_abi_version() != SPUME_ABI_VERSION)
            fail("spume_abi_version", "library and header differ");
        spume_sim_destroy(NULL); /* destroying NULL is fine, like free(NULL) */
        printf("ok  spume_sim_destroy(NULL) is a no-op\n");
    }

    /* ==== 2. The simulation the handle cases run on ================================ */
    check(NULL, SPUME_SIM_DESC_INIT(&desc), "SPUME_SIM_DESC_INIT");
    desc.domain_max[0] = 0.5f;
    desc.domain_max[1] = 0.25f;
    desc.domain_max[2] = 0.25f;
    desc.cell_size = 1.0f / 16.0f;
    desc.worker_count = 1;
    desc.log_callback = on_log;
    desc.log_user_data = &log_counter;
    check(NULL, spume_sim_create(&desc, &sim), "spume_sim_create");
    check(sim, spume_sim_add_fluid_box(sim, lo, hi, zero), "spume_sim_add_fluid_box");
    check(sim, spume_sim_step(sim, 1.0f / 120.0f), "spume_sim_step");

    /* ==== 3. Creating: descriptions, ABI checks, the thread's last error ============ */
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_sim_desc_init(NULL, SPUME_ABI_VERSION, sizeof desc));
    REJECT_NO_HANDLE(SPUME_ERR_ABI_MISMATCH, spume_sim_desc_init(&bad, SPUME_ABI_VERSION + 1, sizeof bad));
    /* Smaller than ABI 2's first SpumeSimDesc (which ended before pressure_preconditioner). */
    REJECT_NO_HANDLE(SPUME_ERR_ABI_MISMATCH,
                     spume_sim_desc_init(&bad, SPUME_ABI_VERSION,
                                         offsetof(SpumeSimDesc, pressure_preconditioner) - 8));

    out = sim; /* any non-NULL value: a failed create must set it to NULL */
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_sim_create(no_desc, &out));
    if (out != NULL)
        fail("spume_sim_create(NULL, &out)", "out was not set to NULL");
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_sim_create(&desc, NULL));

    bad = desc;
    bad.abi_version = SPUME_ABI_VERSION + 1; /* built against another header */
    REJECT_NO_HANDLE(SPUME_ERR_ABI_MISMATCH, spume_sim_create(&bad, &out));
    bad = desc;
    bad.struct_size = offsetof(SpumeSimDesc, pressure_preconditioner) - 8; /* too small */
    REJECT_NO_HANDLE(SPUME_ERR_ABI_MISMATCH, spume_sim_create(&bad, &out));
    bad = desc;
    bad.pressure_preconditioner = 9;
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_sim_create(&bad, &out));
    /* An ABI 2 caller's first struct, without pressure_preconditioner: accepted (multigrid). */
    bad = desc;
    bad.struct_size = offsetof(SpumeSimDesc, pressure_preconditioner);
    bad.pressure_preconditioner = 9; /* beyond its struct_size: not read */
    check(NULL, spume_sim_create(&bad, &out), "spume_sim_create(ABI 2's first SpumeSimDesc)");
    spume_sim_destroy(out);
    out = NULL;
    bad = desc;
    bad.transfer = 9;
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_sim_create(&bad, &out));
    bad = desc;
    bad.cell_size = 0.0f;
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_sim_create(&bad, &out));
    bad.cell_size = -0.1f;
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_sim_create(&bad, &out));
    bad.cell_size = NAN;
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_sim_create(&bad, &out));
    bad = desc;
    bad.domain_min[1] = 1.0f; /* above domain_max[1]: inverted */
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_sim_create(&bad, &out));
    bad = desc;
    bad.gravity[1] = -INFINITY;
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_sim_create(&bad, &out));
    bad = desc;
    bad.reseed = 2; /* flags are 0 or 1 */
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_sim_create(&bad, &out));
    bad = desc;
    bad.max_dt = -1.0f;
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_sim_create(&bad, &out));
    bad = desc;
    bad.domain_max[0] = bad.domain_max[1] = bad.domain_max[2] = 100.0f; /* 3200^3 cells */
    REJECT_NO_HANDLE(SPUME_ERR_CAPACITY_EXCEEDED, spume_sim_create(&bad, &out));
    if (out != NULL)
        fail("spume_sim_create", "a failed create left out non-NULL");

    /* spume_last_error after a failed create: NULL means "this thread, no handle". It returns the
     * size the whole message needs (NUL included), and truncates to fit a small buffer. */
    {
        char full[512], small[8];
        size_t needed, needed_small, needed_none;
        needed_none = spume_last_error(NULL, NULL, 0);
        needed = spume_last_error(NULL, full, sizeof full);
        memset(small, 'x', sizeof small);
        needed_small = spume_last_error(NULL, small, sizeof small);
        if (needed < 2 || needed != strlen(full) + 1)
            fail("spume_last_error(NULL, ...)", "does not return strlen + 1 of the message");
        if (needed_none != needed || needed_small != needed)
            fail("spume_last_error", "the needed size depends on the buffer");
        if (small[sizeof small - 1] != '\0' || strncmp(small, full, sizeof small - 1) != 0)
            fail("spume_last_error(small buffer)", "not truncated to a NUL-terminated prefix");
        memset(small, 'x', sizeof small);
        spume_last_error(NULL, small, 1);
        if (small[0] != '\0' || small[1] != 'x')
            fail("spume_last_error(buf_len 1)", "did not write exactly the NUL");
        if (strstr(full, "cells") == NULL)
            fail("spume_last_error(NULL, ...)", "the message does not say what was wrong");
        printf("ok  spume_last_error(NULL, buf, 8) = %lu: \"%s\" of \"%s\"\n",
               (unsigned long)needed_small, small, full);
    }

    /* ==== 4. Stepping =============================================================== */
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_step(sim, NAN));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_step(sim, INFINITY));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_step(sim, -INFINITY));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_step(sim, 0.0f));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_step(sim, -0.01f));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_step(sim, 0.5f)); /* above max_dt (0.1 s) */
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_sim_step(NULL, 0.01f));

    /* ==== 5. Water and solids ====================================================== */
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_fluid_box(NULL, lo, hi, zero));
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_fluid_box(sim, NULL, hi, zero));
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_fluid_box(sim, lo, NULL, zero));
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_fluid_box(sim, lo, hi, NULL));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_fluid_box(sim, hi, lo, zero)); /* inverted */
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_fluid_box(sim, lo, lo, zero)); /* empty */
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_fluid_box(sim, nan3, hi, zero));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_fluid_box(sim, lo, hi, inf3));

    solid = 12345; /* outputs are written only on success */
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_solid_box(sim, NULL, hi, &solid));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_box(sim, hi, lo, &solid));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_box(sim, nan3, hi, &solid));
    if (solid != 12345)
        fail("spume_sim_add_solid_box", "a rejected call wrote out_id");
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_solid_sphere(sim, NULL, 0.1f, NULL));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_sphere(sim, hi, 0.0f, NULL));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_sphere(sim, hi, -0.1f, NULL));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_sphere(sim, hi, NAN, NULL));
    {
        const float box_lo[3] = {0.35f, 0.05f, 0.05f}, box_hi[3] = {0.45f, 0.2f, 0.2f};
        check(sim, spume_sim_add_solid_box(sim, box_lo, box_hi, &solid), "spume_sim_add_solid_box");
    }

    /* Meshes must be closed, consistently wound, with no degenerate triangles. */
    {
        /* A tetrahedron whose vertex 3 sits on vertex 0: triangles with zero area. */
        const float tetra[4 * 3] = {0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0, 0, 0, 0};
        const uint32_t tetra_indices[4 * 3] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3};
        const uint32_t repeated[3 * 1] = {0, 0, 1}; /* a triangle using a vertex twice */
        const uint32_t out_of_range[3 * 1] = {0, 1, 8};
        const float cube_lo[3] = {0.05f, 0.17f, 0.05f}, cube_hi[3] = {0.15f, 0.24f, 0.1f};
        make_cube(cube_lo, cube_hi); /* above the water, clear of the solid box */
        REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_solid_mesh(sim, NULL, 8, cube_indices, 36, NULL));
        REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_solid_mesh(sim, cube_positions, 8, NULL, 36, NULL));
        REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_mesh(sim, cube_positions, 0, cube_indices, 36, NULL));
        REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_mesh(sim, cube_positions, 8, cube_indices, 35, NULL));
        /* open: the cube without its last triangle */
        REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_mesh(sim, cube_positions, 8, cube_indices, 33, NULL));
        REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_mesh(sim, tetra, 4, tetra_indices, 12, NULL));
        REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_mesh(sim, cube_positions, 8, repeated, 3, NULL));
        REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_solid_mesh(sim, cube_positions, 8, out_of_range, 3, NULL));
        check(sim, spume_sim_add_solid_mesh(sim, cube_positions, 8, cube_indices, 36, &mesh_solid),
              "spume_sim_add_solid_mesh");
    }

    /* Transforms are rigid 4x4 matrices (rotation + translation) in a SPUME_MATRIX_LAYOUT_*. */
    {
        const float scale2[9] = {2, 0, 0, 0, 2, 0, 0, 0, 2};
        const float mirror[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
        float zmove[16];
        matrix(identity, NULL, 0.0f, 0.0f, 0.0f);
        matrix(scaled, scale2, 0.0f, 0.0f, 0.0f);
        matrix(mirrored, mirror, 0.0f, 0.0f, 0.0f);
        matrix(not_finite, NULL, NAN, 0.0f, 0.0f);
        /* A translation written transposed but passed as default lands in the bottom row: the
         * library sees a projective matrix and says "check the matrix layout". */
        matrix(zmove, NULL, 0.0f, 0.0f, 0.05f);
        for (i = 0; i < 16; i++)
            wrong_layout[i] = zmove[4 * (i % 4) + i / 4];
        matrix(projective, NULL, 0.0f, 0.0f, 0.0f);
        projective[3] = 0.5f;
    }
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_set_solid_transform(sim, solid, NULL, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_solid_transform(sim, solid, scaled, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_solid_transform(sim, solid, mirrored, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_solid_transform(sim, solid, not_finite, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_solid_transform(sim, solid, wrong_layout, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_solid_transform(sim, solid, projective, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_solid_transform(sim, solid, identity, 7));
    REJECT(SPUME_ERR_NOT_FOUND, spume_sim_set_solid_transform(sim, 999, identity, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_NOT_FOUND, spume_sim_set_solid_transform(sim, 0, identity, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_NOT_FOUND, spume_sim_remove_solid(sim, 999));
    check(sim, spume_sim_set_solid_transform(sim, mesh_solid, wrong_layout, SPUME_MATRIX_LAYOUT_TRANSPOSED),
          "spume_sim_set_solid_transform (transposed layout)");

    /* ==== 6. Emitters, force fields, kill regions, gravity ========================== */
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_emitter_desc_init(NULL, SPUME_ABI_VERSION, sizeof emitter_desc));
    check(NULL, SPUME_EMITTER_DESC_INIT(&emitter_desc), "SPUME_EMITTER_DESC_INIT");
    emitter_desc.rate = 0.0f; /* emits nothing: the water only changes by stepping */
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_emitter(sim, NULL, &emitter));
    bad_emitter = emitter_desc;
    bad_emitter.struct_size = 8;
    REJECT(SPUME_ERR_ABI_MISMATCH, spume_sim_add_emitter(sim, &bad_emitter, &emitter));
    bad_emitter = emitter_desc;
    bad_emitter.shape = 4;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_emitter(sim, &bad_emitter, &emitter));
    bad_emitter = emitter_desc;
    bad_emitter.rate = -1.0f;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_emitter(sim, &bad_emitter, &emitter));
    bad_emitter = emitter_desc;
    bad_emitter.radius = 0.0f;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_emitter(sim, &bad_emitter, &emitter));
    bad_emitter = emitter_desc;
    bad_emitter.velocity[0] = NAN;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_emitter(sim, &bad_emitter, &emitter));
    bad_emitter = emitter_desc;
    memcpy(bad_emitter.transform, scaled, sizeof scaled);
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_emitter(sim, &bad_emitter, &emitter));
    bad_emitter = emitter_desc;
    bad_emitter.matrix_layout = 7;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_emitter(sim, &bad_emitter, &emitter));
    bad_emitter = emitter_desc;
    bad_emitter.enabled = 2;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_emitter(sim, &bad_emitter, &emitter));
    check(sim, spume_sim_add_emitter(sim, &emitter_desc, &emitter), "spume_sim_add_emitter");
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_set_emitter_transform(sim, emitter, NULL, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_emitter_transform(sim, emitter, scaled, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_emitter_transform(sim, emitter, identity, 7));
    REJECT(SPUME_ERR_NOT_FOUND, spume_sim_set_emitter_transform(sim, 999, identity, SPUME_MATRIX_LAYOUT_DEFAULT));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_emitter_enabled(sim, emitter, 2));
    REJECT(SPUME_ERR_NOT_FOUND, spume_sim_set_emitter_enabled(sim, 999, 1));
    REJECT(SPUME_ERR_NOT_FOUND, spume_sim_remove_emitter(sim, 999));

    check(NULL, SPUME_FORCE_FIELD_DESC_INIT(&field_desc), "SPUME_FORCE_FIELD_DESC_INIT");
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_force_field(sim, NULL, &field));
    bad_field = field_desc;
    bad_field.struct_size = 8;
    REJECT(SPUME_ERR_ABI_MISMATCH, spume_sim_add_force_field(sim, &bad_field, &field));
    bad_field = field_desc;
    bad_field.kind = 3;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_force_field(sim, &bad_field, &field));
    bad_field = field_desc;
    bad_field.radius = 0.0f;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_force_field(sim, &bad_field, &field));
    bad_field = field_desc;
    bad_field.axis[0] = bad_field.axis[1] = bad_field.axis[2] = 0.0f;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_force_field(sim, &bad_field, &field));
    bad_field = field_desc;
    bad_field.swirl = INFINITY;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_force_field(sim, &bad_field, &field));
    bad_field = field_desc;
    bad_field.ramp_duration = -1.0f;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_force_field(sim, &bad_field, &field));
    check(sim, spume_sim_add_force_field(sim, &field_desc, &field), "spume_sim_add_force_field");
    bad_field = field_desc;
    bad_field.kind = 3;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_force_field(sim, field, &bad_field));
    REJECT(SPUME_ERR_NOT_FOUND, spume_sim_set_force_field(sim, 999, &field_desc));
    REJECT(SPUME_ERR_NOT_FOUND, spume_sim_remove_force_field(sim, 999));

    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_add_kill_box(sim, lo, NULL, &kill));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_add_kill_box(sim, hi, lo, &kill));
    REJECT(SPUME_ERR_NOT_FOUND, spume_sim_remove_kill_region(sim, 999));
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_set_gravity(sim, NULL));
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_gravity(sim, nan3));

    /* ==== 7. Cameras ================================================================ */
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_camera_desc_init(NULL, SPUME_ABI_VERSION, sizeof camera));
    check(NULL, SPUME_CAMERA_DESC_INIT(&camera), "SPUME_CAMERA_DESC_INIT");
    /* spume_camera_look_at needs an initialised desc (it checks struct_size). */
    memset(&bad_camera, 0, sizeof bad_camera);
    REJECT_NO_HANDLE(SPUME_ERR_ABI_MISMATCH, spume_camera_look_at(&bad_camera, eye, target, up, 1.0f, 0.1f, 10.0f, 800, 600));
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_camera_look_at(&camera, NULL, target, up, 1.0f, 0.1f, 10.0f, 800, 600));
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_camera_look_at(&camera, eye, eye, up, 1.0f, 0.1f, 10.0f, 800, 600));
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_camera_look_at(&camera, eye, target, zero, 1.0f, 0.1f, 10.0f, 800, 600));
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_camera_look_at(&camera, eye, target, up, 0.0f, 0.1f, 10.0f, 800, 600));
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_camera_look_at(&camera, eye, target, up, NAN, 0.1f, 10.0f, 800, 600));
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_camera_look_at(&camera, eye, target, up, 1.0f, 10.0f, 0.1f, 800, 600));
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_camera_look_at(&camera, eye, target, up, 1.0f, 0.1f, 10.0f, 0, 600));
    check(NULL, spume_camera_look_at(&camera, eye, target, up, 1.0f, 0.1f, 10.0f, 800, 600),
          "spume_camera_look_at");

    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_set_projection_matrix(sim, NULL));
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_sim_set_projection_matrix(NULL, &camera));
    bad_camera = camera;
    bad_camera.struct_size = 8;
    REJECT(SPUME_ERR_ABI_MISMATCH, spume_sim_set_projection_matrix(sim, &bad_camera));
    bad_camera = camera;
    bad_camera.clip_depth = 5;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_projection_matrix(sim, &bad_camera));
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_camera_project(&bad_camera, ahead, screen));
    bad_camera = camera;
    bad_camera.matrix_layout = 7;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_projection_matrix(sim, &bad_camera));
    bad_camera = camera;
    bad_camera.flags = 4; /* only SPUME_CAMERA_NDC_Y_DOWN is defined */
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_projection_matrix(sim, &bad_camera));
    bad_camera = camera;
    bad_camera.viewport_width = 0;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_projection_matrix(sim, &bad_camera));
    bad_camera = camera;
    bad_camera.view[13] = NAN;
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_projection_matrix(sim, &bad_camera));
    bad_camera = camera;
    memset(bad_camera.projection, 0, sizeof bad_camera.projection); /* singular */
    REJECT(SPUME_ERR_INVALID_ARGUMENT, spume_sim_set_projection_matrix(sim, &bad_camera));
    check(sim, spume_sim_set_projection_matrix(sim, &camera), "spume_sim_set_projection_matrix");

    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_camera_project(NULL, ahead, screen));
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_camera_project(&camera, NULL, screen));
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_camera_project(&camera, ahead, NULL));
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_camera_project(&camera, behind, screen));
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_camera_unproject(&camera, NULL, screen));
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_camera_unproject(&camera, ahead, NULL));
    /* Non-finite points have no pixel and no world position: like every other non-finite input
     * they must be refused. (At the time of writing both calls return SPUME_OK and write NaN: a
     * bug in src/ffi, reported; this example fails until it is fixed.) */
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_camera_project(&camera, nan3, screen));
    REJECT_NO_HANDLE(SPUME_ERR_INVALID_ARGUMENT, spume_camera_unproject(&camera, inf3, screen));

    /* ==== 8. Reading back ============================================================ */
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_get_water_buffer(sim, NULL));
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_sim_get_water_buffer(NULL, &water));
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_get_foam_buffer(sim, NULL));
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_sim_get_foam_buffer(NULL, &foam));
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_copy_foam(sim, NULL, 0, NULL));
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_sim_copy_foam(NULL, NULL, 0, &count));
    REJECT(SPUME_ERR_NULL_ARGUMENT, spume_sim_get_stats(sim, NULL));
    REJECT_NO_HANDLE(SPUME_ERR_NULL_ARGUMENT, spume_sim_get_stats(NULL, &stats));
    stats.struct_size = 8; /* forgot SPUME_STATS_INIT, or an older header */
    REJECT(SPUME_ERR_ABI_MISMATCH, spume_sim_get_stats(sim, &stats));

    /* spume_sim_copy_foam with too small a buffer returns SPUME_ERR_BUFFER_TOO_SMALL, writes the
     * count needed and leaves dst untouched. While the foam is empty (no camera yet, or a library
     * without the foam stage) no buffer is too small: capacity 0 and dst NULL give SPUME_OK and a
     * count of 0. So: ask with capacity 0, allocate what it says, copy (see hello_foam.c). */
    {
        SpumeFoamParticle one[1];
        size_t needed = 0;
        SpumeStatus status = spume_sim_copy_foam(sim, NULL, 0, &needed);
        SPUME_STATS_INIT(&stats);
        check(sim, spume_sim_get_stats(sim, &stats), "spume_sim_get_stats");
        if (needed != stats.foam_count)
            fail("spume_sim_copy_foam(sim, NULL, 0, &count)", "count is not the foam count");
        if (needed == 0) {
            if (status != SPUME_OK)
                fail("spume_sim_copy_foam(sim, NULL, 0, &count)", "no foam, yet not SPUME_OK");
            printf("ok  SPUME_OK                    spume_sim_copy_foam(sim, NULL, 0, &count): "
                   "count 0 (no foam: every capacity is enough)\n");
        } else {
            if (status != SPUME_ERR_BUFFER_TOO_SMALL)
                fail("spume_sim_copy_foam(sim, NULL, 0, &count)", "foam, yet not TOO_SMALL");
            count = 0;
            REJECT(SPUME_ERR_BUFFER_TOO_SMALL, spume_sim_copy_foam(sim, NULL, 0, &count));
            if (count != needed)
                fail("spume_sim_copy_foam(NULL, 0)", "did not write the needed count");
        }
        status = spume_sim_copy_foam(sim, NULL, 0, &needed); /* REJECT stepped: a new count */
        if (status != SPUME_OK && status != SPUME_ERR_BUFFER_TOO_SMALL)
            check(sim, status, "spume_sim_copy_foam(sim, NULL, 0, &count)");
        if (needed > 1) {
            memset(one, 0x5a, sizeof one);
            count = 0;
            REJECT(SPUME_ERR_BUFFER_TOO_SMALL, spume_sim_copy_foam(sim, one, 1, &count));
            if (count != needed || one[0].reserved != 0x5a5a5a5au)
                fail("spume_sim_copy_foam(one, 1)", "not the needed count, or dst was written");
        }
    }

    /* The handle's last error, like the thread's: the needed size, truncation, NUL. */
    {
        char full[512], small[8];
        size_t needed;
        check(sim, spume_sim_step(sim, 1.0f / 120.0f), "spume_sim_step");
        if (spume_sim_remove_solid(sim, 4242) != SPUME_ERR_NOT_FOUND)
            fail("spume_sim_remove_solid(4242)", "not SPUME_ERR_NOT_FOUND");
        needed = spume_last_error(sim, full, sizeof full);
        memset(small, 'x', sizeof small);
        if (spume_last_error(sim, small, sizeof small) != needed || needed != strlen(full) + 1 ||
            small[sizeof small - 1] != '\0' || strncmp(small, full, sizeof small - 1) != 0)
            fail("spume_last_error(sim, small buffer)", "not the needed size and a NUL-terminated prefix");
        if (strstr(full, "4242") == NULL)
            fail("spume_last_error(sim, ...)", "the message does not name the id");
        printf("ok  spume_last_error(sim, buf, 8) = %lu: \"%s\" of \"%s\"\n", (unsigned long)needed,
               small, full);
    }

    /* ==== 9. The simulation is still fine ============================================ */
    for (i = 0; i < 5; i++)
        check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step");
    check(sim, spume_sim_get_water_buffer(sim, &water), "spume_sim_get_water_buffer");
    if (water.count == 0)
        fail("the water", "is gone");
    printf("after every rejected call the simulation stepped on: %lu steps, %lu particles, "
           "%d errors and %d warnings logged\n",
           (unsigned long)steps_taken(), (unsigned long)water.count, log_counter.errors,
           log_counter.warnings);
    spume_sim_destroy(sim);

    fflush(stdout);
    if (failures > 0) {
        fprintf(stderr, "error_handling: %d check(s) failed\n", failures);
        return 1;
    }
    printf("error_handling: ok\n");
    return 0;
}
