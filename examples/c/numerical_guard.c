/*
 * numerical_guard.c: a step that blows up is refused with SPUME_ERR_NUMERICAL and undone.
 *
 * Two ways to blow a step up: a huge force field (an attractor of 1e6 m/s^2) and a solid that
 * jumps 7 m in one step (set_solid_transform instead of place_solid). Each time the step must
 * return SPUME_ERR_NUMERICAL with a message naming the particle, leave the water and foam buffers
 * byte for byte as they were (generation included), and the simulation must keep working: a
 * smaller dt, or placing the solid, then steps. A ctest-style test: exit 0 when every check passes.
 */
#include "spume.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void check(const SpumeSim *sim, SpumeStatus status, const char *what)
{
    char message[1024];
    if (status == SPUME_OK)
        return;
    spume_last_error(sim, message, sizeof message);
    fflush(stdout);
    fprintf(stderr, "numerical_guard: %s failed: %s: %s\n", what, spume_status_name(status),
            message);
    exit(1);
}

static void require(int ok, const char *what)
{
    if (!ok) {
        fflush(stdout);
        fprintf(stderr, "numerical_guard: check failed: %s\n", what);
        exit(1);
    }
}

/* Everything a host can read back, copied. */
typedef struct {
    size_t water, foam;
    float *x, *v;
    uint64_t *ids, generation, step;
    SpumeFoamParticle *foam_copy;
    double time;
} Snapshot;

static Snapshot take(const SpumeSim *sim)
{
    Snapshot s;
    SpumeWaterBuffer w;
    SpumeStats st;
    size_t n = 0;
    memset(&s, 0, sizeof s);
    check(sim, spume_sim_get_water_buffer(sim, &w), "spume_sim_get_water_buffer");
    s.water = w.count;
    s.generation = w.generation;
    s.x = malloc(3 * sizeof(float) * (w.count + 1));
    s.v = malloc(3 * sizeof(float) * (w.count + 1));
    s.ids = malloc(sizeof(uint64_t) * (w.count + 1));
    require(s.x && s.v && s.ids, "malloc");
    memcpy(s.x, w.positions, 3 * sizeof(float) * w.count);
    memcpy(s.v, w.velocities, 3 * sizeof(float) * w.count);
    memcpy(s.ids, w.ids, sizeof(uint64_t) * w.count);
    {
        SpumeStatus c = spume_sim_copy_foam(sim, NULL, 0, &n);
        require(c == SPUME_OK || c == SPUME_ERR_BUFFER_TOO_SMALL, "spume_sim_copy_foam: count");
    }
    s.foam_copy = calloc(n + 1, sizeof(SpumeFoamParticle));
    require(s.foam_copy != NULL, "calloc");
    if (n > 0)
        check(sim, spume_sim_copy_foam(sim, s.foam_copy, n, &s.foam), "spume_sim_copy_foam");
    SPUME_STATS_INIT(&st);
    check(sim, spume_sim_get_stats(sim, &st), "spume_sim_get_stats");
    s.step = st.step;
    s.time = st.time;
    return s;
}

static int same(const Snapshot *a, const Snapshot *b)
{
    return a->water == b->water && a->foam == b->foam && a->generation == b->generation &&
           a->step == b->step && memcmp(&a->time, &b->time, sizeof a->time) == 0 &&
           memcmp(a->x, b->x, 3 * sizeof(float) * a->water) == 0 &&
           memcmp(a->v, b->v, 3 * sizeof(float) * a->water) == 0 &&
           memcmp(a->ids, b->ids, sizeof(uint64_t) * a->water) == 0 &&
           memcmp(a->foam_copy, b->foam_copy, sizeof(SpumeFoamParticle) * a->foam) == 0;
}

static void release(Snapshot *s)
{
    free(s->x);
    free(s->v);
    free(s->ids);
    free(s->foam_copy);
}

static int errors_logged = 0;
static void on_log(void *user, uint32_t level, const char *message)
{
    (void)user;
    if (level == SPUME_LOG_ERROR && strstr(message, "step refused") != NULL)
        errors_logged++;
}

/* The step must be refused with SPUME_ERR_NUMERICAL, its message naming `want`, state unchanged. */
static void refused(SpumeSim *sim, float dt, const char *want)
{
    char message[1024];
    Snapshot before = take(sim), after;
    SpumeStatus st = spume_sim_step(sim, dt);
    spume_last_error(sim, message, sizeof message);
    printf("    %s: %s\n", spume_status_name(st), message);
    require(st == SPUME_ERR_NUMERICAL, "the step is refused with SPUME_ERR_NUMERICAL");
    require(strcmp(spume_status_name(st), "SPUME_ERR_NUMERICAL") == 0, "status name");
    require(strstr(message, "water particle") != NULL, "the message names the particle");
    require(strstr(message, want) != NULL, "the message says what blew up");
    after = take(sim);
    require(same(&before, &after), "water, foam, stats and generation unchanged, byte for byte");
    release(&before);
    release(&after);
}

static SpumeSim *create(float x_max, float cell, SpumeStatus (*setup)(SpumeSim *))
{
    SpumeSimDesc desc;
    SpumeSim *sim = NULL;
    SPUME_SIM_DESC_INIT(&desc);
    desc.domain_max[0] = x_max;
    desc.domain_max[1] = 0.5f;
    desc.domain_max[2] = 0.25f;
    desc.cell_size = cell;
    desc.worker_count = 2;
    desc.log_callback = on_log;
    check(NULL, spume_sim_create(&desc, &sim), "spume_sim_create");
    check(sim, setup(sim), "scene");
    return sim;
}

static SpumeStatus dam_break(SpumeSim *sim)
{
    const float lo[3] = {0, 0, 0}, hi[3] = {0.35f, 0.35f, 0.25f}, v0[3] = {0, 0, 0};
    const float eye[3] = {0.5f, 0.6f, 1.6f}, at[3] = {0.5f, 0.15f, 0.125f}, up[3] = {0, 1, 0};
    SpumeCameraDesc cam;
    SpumeStatus st = spume_sim_add_fluid_box(sim, lo, hi, v0);
    if (st != SPUME_OK)
        return st;
    SPUME_CAMERA_DESC_INIT(&cam);
    st = spume_camera_look_at(&cam, eye, at, up, 0.9f, 0.05f, 10.0f, 160, 120);
    return st != SPUME_OK ? st : spume_sim_set_projection_matrix(sim, &cam);
}

static SpumeStatus far_water(SpumeSim *sim)
{
    const float lo[3] = {6.5f, 0, 0}, hi[3] = {8.0f, 0.3f, 0.25f}, v0[3] = {0, 0, 0};
    return spume_sim_add_fluid_box(sim, lo, hi, v0);
}

int main(void)
{
    int i;

    /* 1. A huge force field: refused at 1/60 s, fine at 1e-4 s. */
    {
        SpumeSim *sim = create(1.0f, 1.0f / 16.0f, dam_break);
        SpumeForceFieldDesc f;
        SpumeStats st;
        for (i = 0; i < 20; i++)
            check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step");
        SPUME_FORCE_FIELD_DESC_INIT(&f);
        f.kind = SPUME_FORCE_FIELD_ATTRACTOR;
        f.center[0] = 0.5f;
        f.center[1] = 0.1f;
        f.center[2] = 0.125f;
        f.radius = 2.0f;
        f.strength = 1e6f;
        check(sim, spume_sim_add_force_field(sim, &f, NULL), "spume_sim_add_force_field");
        printf("force field of 1e6 m/s^2, dt = 1/60 s:\n");
        refused(sim, 1.0f / 60.0f, "speed");
        refused(sim, 1.0f / 60.0f, "speed"); /* again: still nothing changed */
        for (i = 0; i < 3; i++)
            check(sim, spume_sim_step(sim, 1e-4f), "spume_sim_step with a smaller dt");
        SPUME_STATS_INIT(&st);
        check(sim, spume_sim_get_stats(sim, &st), "spume_sim_get_stats");
        require(st.step == 23, "20 + 3 steps taken, the refused ones not counted");
        printf("ok  refused twice, state unchanged byte for byte; then 3 steps of 1e-4 s work\n");
        /* The guard off: the same step goes through (and the water is wherever it blew to). */
        require(spume_sim_set_numerical_guard(sim, 2) == SPUME_ERR_INVALID_ARGUMENT,
                "spume_sim_set_numerical_guard takes 0 or 1");
        check(sim, spume_sim_set_numerical_guard(sim, 0), "spume_sim_set_numerical_guard");
        check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step without the guard");
        printf("ok  with the guard off the step is taken\n");
        spume_sim_destroy(sim);
    }

    /* 2. A solid that jumps 7 m (224 cells) in one step: refused; placed there, it steps. */
    {
        SpumeSim *sim = create(8.0f, 1.0f / 32.0f, far_water);
        const float lo[3] = {-0.1f, 0, -0.2f}, hi[3] = {0.1f, 0.25f, 0.2f};
        float start[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.2f, 0, 0.125f, 1};
        float jump[16];
        SpumeSolidId paddle = 0;
        memcpy(jump, start, sizeof jump);
        jump[12] = 7.2f;
        check(sim, spume_sim_add_solid_box(sim, lo, hi, &paddle), "spume_sim_add_solid_box");
        check(sim, spume_sim_place_solid(sim, paddle, start, SPUME_MATRIX_LAYOUT_DEFAULT),
              "spume_sim_place_solid");
        for (i = 0; i < 5; i++)
            check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step");
        check(sim, spume_sim_set_solid_transform(sim, paddle, jump, SPUME_MATRIX_LAYOUT_DEFAULT),
              "spume_sim_set_solid_transform");
        printf("a solid swept 7 m in one step:\n");
        refused(sim, 1.0f / 60.0f, "place_solid");
        check(sim, spume_sim_place_solid(sim, paddle, jump, SPUME_MATRIX_LAYOUT_DEFAULT),
              "spume_sim_place_solid");
        for (i = 0; i < 3; i++)
            check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step after place_solid");
        printf("ok  refused, state unchanged; placed with spume_sim_place_solid, it steps\n");
        spume_sim_destroy(sim);
    }
    require(errors_logged == 3, "each refusal went to the log callback as an error");
    require(spume_sim_set_numerical_guard(NULL, 1) == SPUME_ERR_NULL_ARGUMENT, "NULL sim");
    printf("ok  3 refusals logged as errors\n");
    return 0;
}
