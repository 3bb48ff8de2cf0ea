/*
 * hello_foam.c: the smallest complete use of the spume C API.
 *
 * Creates a simulation, adds a dam-break column of water, gives it the host's camera, steps it at
 * 60 Hz and reads back the statistics, the water and the foam. A ctest-style test: exit code 0
 * when every check passes, 1 with a message on stderr otherwise.
 *
 * Build: cc -std=c99 -I include examples/c/hello_foam.c -L target/release -lspume -lm \
 *          -Wl,-rpath,target/release     (or with examples/CMakeLists.txt)
 * Env:   SPUME_EXAMPLE_STEPS=n runs n steps instead of 30 (e.g. under valgrind).
 */
#include "spume.h"

#include <stdio.h>
#include <stdlib.h>

/* On failure: print the status name and the library's message, and exit non-zero. Messages of calls
 * on a simulation are kept on its handle; pass NULL for calls that take no handle. */
static void check(const SpumeSim *sim, SpumeStatus status, const char *what)
{
    char message[512];
    if (status == SPUME_OK)
        return;
    spume_last_error(sim, message, sizeof message);
    fflush(stdout); /* keep stdout and stderr in order */
    fprintf(stderr, "hello_foam: %s failed: %s: %s\n", what, spume_status_name(status), message);
    exit(1);
}

static void require(int ok, const char *what)
{
    if (!ok) {
        fflush(stdout);
        fprintf(stderr, "hello_foam: check failed: %s\n", what);
        exit(1);
    }
}

static int steps_to_run(int default_steps)
{
    const char *env = getenv("SPUME_EXAMPLE_STEPS");
    int n = env ? atoi(env) : default_steps;
    return n > 0 ? n : default_steps;
}

int main(void)
{
    const float domain_min[3] = {0.0f, 0.0f, 0.0f};
    float domain_max[3] = {1.0f, 0.5f, 0.25f};
    const int steps = steps_to_run(30);
    SpumeSimDesc desc;
    SpumeSim *sim = NULL;
    SpumeCameraDesc camera;
    uint64_t last_generation = 0;
    int step, i;

    printf("spume %s, ABI %u (header %d)\n", spume_version_string(), spume_abi_version(),
           SPUME_ABI_VERSION);
    require(spume_abi_version() == SPUME_ABI_VERSION, "library and header ABI versions match");

    /* 1. Describe the simulation: start from the defaults, change what the scene needs. */
    check(NULL, SPUME_SIM_DESC_INIT(&desc), "SPUME_SIM_DESC_INIT");
    for (i = 0; i < 3; i++) {
        desc.domain_min[i] = domain_min[i];
        desc.domain_max[i] = domain_max[i];
    }
    desc.cell_size = 1.0f / 32.0f; /* 32 x 16 x 8 cells */
    desc.worker_count = 2;
    check(NULL, spume_sim_create(&desc, &sim), "spume_sim_create");

    /* What was built: the domain is rounded up to whole cells (here it already is). */
    {
        SpumeSimInfo info;
        SPUME_SIM_INFO_INIT(&info); /* sets struct_size: required */
        check(sim, spume_sim_get_info(sim, &info), "spume_sim_get_info");
        printf("grid %u x %u x %u cells, domain up to (%g, %g, %g) m, particle radius %.4f m, "
               "%u workers\n",
               info.resolution[0], info.resolution[1], info.resolution[2], info.domain_max[0],
               info.domain_max[1], info.domain_max[2], info.particle_radius, info.worker_count);
        for (i = 0; i < 3; i++)
            domain_max[i] = info.domain_max[i]; /* the bound particles must stay within */
    }

    /* 2. The scene: a column of still water against the left wall (a dam break). */
    {
        const float lo[3] = {0.0f, 0.0f, 0.0f};
        const float hi[3] = {0.3f, 0.4f, 0.25f};
        const float still[3] = {0.0f, 0.0f, 0.0f};
        check(sim, spume_sim_add_fluid_box(sim, lo, hi, still), "spume_sim_add_fluid_box");
    }

    /* 3. The host's camera (foam is found in its screen space). spume_camera_look_at fills an
     * OpenGL-convention camera; an engine would pass its own view and projection matrices. */
    {
        const float eye[3] = {0.5f, 0.6f, 1.2f};
        const float target[3] = {0.5f, 0.1f, 0.125f};
        const float up[3] = {0.0f, 1.0f, 0.0f};
        check(NULL, SPUME_CAMERA_DESC_INIT(&camera), "SPUME_CAMERA_DESC_INIT");
        check(NULL, spume_camera_look_at(&camera, eye, target, up, 1.0472f /* 60 deg */, 0.05f,
                                         10.0f, 800, 600),
              "spume_camera_look_at");
        check(sim, spume_sim_set_projection_matrix(sim, &camera), "spume_sim_set_projection_matrix");
    }

    /* 4. Step at 60 Hz and read back what each step did. */
    for (step = 1; step <= steps; step++) {
        SpumeStats stats;
        SpumeWaterBuffer water;
        size_t p;

        check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step");

        SPUME_STATS_INIT(&stats); /* sets struct_size: required */
        check(sim, spume_sim_get_stats(sim, &stats), "spume_sim_get_stats");
        require(stats.step == (uint64_t)step, "stats.step counts the steps");
        require(stats.substeps >= 1, "a step takes at least one substep");

        /* The water buffer is a borrowed view: read it now, it is invalid after the next step. */
        check(sim, spume_sim_get_water_buffer(sim, &water), "spume_sim_get_water_buffer");
        require(water.count > 0, "the water buffer is not empty");
        require(water.count == stats.water_count, "the buffer and the stats agree on the count");
        require(water.generation != last_generation, "the generation changes at every step");
        last_generation = water.generation;
        for (p = 0; p < water.count; p++) {
            for (i = 0; i < 3; i++) {
                float x = water.positions[3 * p + i];
                if (!(x >= domain_min[i] && x <= domain_max[i])) {
                    fflush(stdout);
                    fprintf(stderr, "hello_foam: step %d: particle %lu (id %llu) is outside the "
                                    "domain on axis %d: %g\n",
                            step, (unsigned long)p, (unsigned long long)water.ids[p], i, x);
                    return 1;
                }
            }
        }
        printf("step %2d  t %.3f s  water %lu  substeps %u  cfl %.2f  pcg %u  max speed %.2f m/s"
               "  %.1f ms\n",
               step, stats.time, (unsigned long)water.count, stats.substeps, stats.cfl,
               stats.pressure_iterations, stats.max_speed, stats.ms_total);
    }

    /* 5. The foam, read both ways: the borrowed view and an interleaved copy. Foam is found from
     * the camera. A library without the foam stage has none: count 0, NULL pointers, every
     * per-kind count zero; that is correct, and so is what follows. */
    {
        SpumeFoamBuffer foam;
        SpumeStats stats;
        SpumeFoamParticle *copy = NULL;
        size_t needed = 0, copied = 0, p;
        unsigned long per_kind[4] = {0, 0, 0, 0};
        SpumeStatus status;

        check(sim, spume_sim_get_foam_buffer(sim, &foam), "spume_sim_get_foam_buffer");
        for (p = 0; p < foam.count; p++) {
            require(foam.kinds[p] <= SPUME_FOAM_KIND_BUBBLE, "foam kinds are SPUME_FOAM_KIND_*");
            per_kind[foam.kinds[p]]++;
        }
        require(foam.count > 0 || foam.positions == NULL, "an empty foam buffer has NULL pointers");

        /* Ask for the size first (capacity 0), then copy into a buffer of that size. */
        status = spume_sim_copy_foam(sim, NULL, 0, &needed);
        require(status == SPUME_OK || status == SPUME_ERR_BUFFER_TOO_SMALL,
                "spume_sim_copy_foam with capacity 0 gives the needed count");
        if (needed > 0) {
            copy = malloc(needed * sizeof *copy);
            require(copy != NULL, "malloc");
        }
        check(sim, spume_sim_copy_foam(sim, copy, needed, &copied), "spume_sim_copy_foam");
        require(copied == foam.count, "the copy and the view hold the same foam");
        for (p = 0; p < copied; p++)
            require(copy[p].id == foam.ids[p], "the copy keeps the view's order");
        free(copy);

        SPUME_STATS_INIT(&stats);
        check(sim, spume_sim_get_stats(sim, &stats), "spume_sim_get_stats");
        require(stats.foam_count == foam.count, "the stats and the buffer agree on the foam count");
        for (i = 0; i < 4; i++)
            require(stats.foam_by_kind[i] == per_kind[i], "the stats count each kind the same");

        printf("foam %lu: spray %lu, wave %lu, surface %lu, bubble %lu%s\n",
               (unsigned long)foam.count, per_kind[SPUME_FOAM_KIND_SPRAY],
               per_kind[SPUME_FOAM_KIND_WAVE], per_kind[SPUME_FOAM_KIND_SURFACE],
               per_kind[SPUME_FOAM_KIND_BUBBLE],
               foam.count == 0 ? " (none formed, or a library without the foam stage)" : "");
    }

    /* 6. Destroy: frees everything and joins the worker threads. */
    spume_sim_destroy(sim);
    printf("hello_foam: ok\n");
    return 0;
}
