/*
 * host_water.c: foam on the host's own water (SPUME_WATER_SOURCE_HOST).
 *
 * The host moves its water itself (here an analytic wave, Eq. 17 of the paper lifted to 3D, on a
 * small lattice of particles with stable ids); spume runs no FLIP and only finds and moves foam on
 * it. Before every spume_sim_step the host hands its particles over with
 * spume_sim_set_water_particles (copied in). The example also checks what a host-water simulation
 * refuses: bad particles (NaN, out of the domain, a repeated id, over the budget) leave the last
 * good water in place; scene calls (fluid boxes, solids, emitters, kill boxes, force fields) are
 * for spume's own water; a simulated-water simulation refuses host particles; and a host-water
 * simulation cannot step before it has water. Last, a control: the same lattice held still makes
 * no foam.
 *
 * A ctest-style test: exit code 0 when every check passes, 1 with a message on stderr otherwise.
 *
 * Build: cc -std=c99 -I include examples/c/host_water.c -L target/release -lspume -lm \
 *          -Wl,-rpath,target/release     (or with examples/CMakeLists.txt)
 * Env:   SPUME_EXAMPLE_STEPS=n runs n steps instead of 40 (foam is required from 10 steps on).
 */
#include "spume.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

/* For calls that must succeed: print the status name and the library's message, and exit. */
static void check(const SpumeSim *sim, SpumeStatus status, const char *what)
{
    char message[512];
    if (status == SPUME_OK)
        return;
    spume_last_error(sim, message, sizeof message);
    fflush(stdout); /* keep stdout and stderr in order */
    fprintf(stderr, "host_water: %s failed: %s: %s\n", what, spume_status_name(status), message);
    exit(1);
}

static void require(int ok, const char *what)
{
    if (!ok) {
        fflush(stdout);
        fprintf(stderr, "host_water: check failed: %s\n", what);
        failures++;
    }
}

/* A call that must be refused with `want`, with a message that contains `needle` (or NULL). */
static void refused(const SpumeSim *sim, SpumeStatus got, SpumeStatus want, const char *needle,
                    const char *call)
{
    char message[512];
    spume_last_error(sim, message, sizeof message);
    if (got != want) {
        fflush(stdout);
        fprintf(stderr, "host_water: FAIL %s: got %s, expected %s (message: \"%.400s\")\n", call,
                spume_status_name(got), spume_status_name(want), got == SPUME_OK ? "" : message);
        failures++;
        return;
    }
    printf("ok  %-27s %s\n    -> %s\n", spume_status_name(got), call, message);
    if (needle != NULL && strstr(message, needle) == NULL) {
        fflush(stdout);
        fprintf(stderr, "host_water: FAIL %s: the message does not mention \"%s\"\n", call,
                needle);
        failures++;
    }
}

static int steps_to_run(int default_steps)
{
    const char *env = getenv("SPUME_EXAMPLE_STEPS");
    int n = env ? atoi(env) : default_steps;
    return n > 0 ? n : default_steps;
}

/* ---- the host's water: Eq. 17's wave on a lattice ------------------------------------------ */

/* The tank: L x H (still water depth) x W metres, in a domain twice as high. */
#define TANK_L 0.5f
#define TANK_H 0.1f
#define TANK_W 0.25f
/* Lattice: about two particles per 1/32 m cell along each axis. */
#define NX 32
#define NY 6
#define NZ 16
#define N_WATER (NX * NY * NZ)
/* The wave (Eq. 17): drift speed v0, amplitude y0, wavelength (TANK_L is a whole number of them,
 * so the drift wraps around seamlessly), frequency f0; the crest bends along z. */
static const float drift_speed = 0.5f, amplitude = 0.035f, wave_lambda = 0.25f, wave_f0 = 1.5f;
static const float wave_bend = 1.0f;

/* Positions and velocities (3 floats each) of the lattice at time t, for a wave of this drift
 * speed and amplitude (both 0: still water). Particle i is always the same lattice place: ids[i] =
 * i + 1000 stays with it from frame to frame. */
static void wave(float t, float drift, float amplitude, float *positions, float *velocities)
{
    const float tau = 6.28318531f;
    const float k = tau / wave_lambda, om = tau * wave_f0;
    const float wave_v0 = drift, wave_y0 = amplitude;
    int ix, iy, iz, i = 0;
    for (iz = 0; iz < NZ; iz++)
        for (iy = 0; iy < NY; iy++)
            for (ix = 0; ix < NX; ix++, i++) {
                const float x0 = (ix + 0.5f) / NX * TANK_L;
                const float s = (iy + 0.5f) / NY; /* height as a share of the column */
                const float z0 = (iz + 0.5f) / NZ * TANK_W;
                const float x = fmodf(x0 + wave_v0 * t, TANK_L);
                const float ph = k * x + wave_bend * sinf(tau * z0 / TANK_W);
                const float eta = wave_y0 * sinf(ph) * cosf(om * t);
                const float deta = wave_y0 * (k * wave_v0 * cosf(ph) * cosf(om * t) -
                                              om * sinf(ph) * sinf(om * t));
                positions[3 * i + 0] = x;
                positions[3 * i + 1] = s * (TANK_H + eta);
                positions[3 * i + 2] = z0;
                velocities[3 * i + 0] = wave_v0;
                velocities[3 * i + 1] = s * deta;
                velocities[3 * i + 2] = 0.0f;
            }
}

/* What the simulation's water is now: its count and a hash of the position bits. */
typedef struct WaterState {
    size_t count;
    uint64_t hash;
} WaterState;

static WaterState water_state(const SpumeSim *sim)
{
    SpumeWaterBuffer water;
    WaterState s;
    uint64_t h = 1469598103934665603ull; /* FNV-1a */
    size_t i;
    check(sim, spume_sim_get_water_buffer(sim, &water), "spume_sim_get_water_buffer");
    for (i = 0; i < 3 * water.count; i++) {
        uint32_t bits;
        memcpy(&bits, &water.positions[i], sizeof bits);
        h = (h ^ bits) * 1099511628211ull;
    }
    s.count = water.count;
    s.hash = h;
    return s;
}

/* ---- the error paths ----------------------------------------------------------------------- */

/* Bad particles on the host simulation: each is refused and leaves the last good water, which
 * the next step (with no new frame) still holds. The bad frames have another count than the good
 * one, so water taken from any of them would show. */
static void bad_particles(SpumeSim *sim, const float *good_positions, const float *velocities,
                          const uint64_t *ids)
{
    static float positions[3 * (N_WATER + 1)];
    static uint64_t bad_ids[N_WATER + 1];
    const size_t half = N_WATER / 2;
    SpumeWaterInput input;
    WaterState before, after;

    before = water_state(sim);
    require(before.count == N_WATER, "the water buffer holds the host's particles");

    check(NULL, SPUME_WATER_INPUT_INIT(&input), "SPUME_WATER_INPUT_INIT");
    memcpy(positions, good_positions, 3 * N_WATER * sizeof(float));
    memcpy(bad_ids, ids, N_WATER * sizeof(uint64_t));
    input.positions = positions;
    input.velocities = velocities;
    input.ids = bad_ids;

    /* A NaN position: the message names the particle's index. */
    input.count = half;
    positions[3 * 7 + 1] = NAN;
    refused(sim, spume_sim_set_water_particles(sim, &input), SPUME_ERR_INVALID_ARGUMENT,
            "water particle 7", "spume_sim_set_water_particles(NaN position of particle 7)");
    positions[3 * 7 + 1] = good_positions[3 * 7 + 1];

    /* Out of the domain (below y = 0). */
    positions[3 * 11 + 1] = -0.5f;
    refused(sim, spume_sim_set_water_particles(sim, &input), SPUME_ERR_INVALID_ARGUMENT,
            "water particle 11", "spume_sim_set_water_particles(particle 11 outside the domain)");
    positions[3 * 11 + 1] = good_positions[3 * 11 + 1];

    /* A repeated id. */
    bad_ids[13] = bad_ids[3];
    refused(sim, spume_sim_set_water_particles(sim, &input), SPUME_ERR_INVALID_ARGUMENT,
            "water particle 13", "spume_sim_set_water_particles(particle 13 repeats an id)");
    bad_ids[13] = ids[13];

    /* Positions without velocities. */
    input.velocities = NULL;
    refused(sim, spume_sim_set_water_particles(sim, &input), SPUME_ERR_NULL_ARGUMENT, NULL,
            "spume_sim_set_water_particles(velocities NULL)");
    input.velocities = velocities;

    /* One particle over max_water_particles (N_WATER, see main). */
    {
        static float more_velocities[3 * (N_WATER + 1)];
        memcpy(more_velocities, velocities, 3 * N_WATER * sizeof(float));
        positions[3 * N_WATER + 0] = 0.1f;
        positions[3 * N_WATER + 1] = 0.05f;
        positions[3 * N_WATER + 2] = 0.1f;
        bad_ids[N_WATER] = 999999;
        input.count = N_WATER + 1;
        input.velocities = more_velocities;
        refused(sim, spume_sim_set_water_particles(sim, &input), SPUME_ERR_CAPACITY_EXCEEDED,
                "max_water_particles",
                "spume_sim_set_water_particles(count > max_water_particles)");
        input.velocities = velocities;
    }

    /* A negative particle radius. */
    input.count = half;
    input.particle_radius = -0.01f;
    refused(sim, spume_sim_set_water_particles(sim, &input), SPUME_ERR_INVALID_ARGUMENT,
            "particle_radius", "spume_sim_set_water_particles(particle_radius -0.01)");

    after = water_state(sim);
    require(after.count == before.count && after.hash == before.hash,
            "rejected frames do not change the water buffer");
    /* No new frame since the last good one: this step holds that water still. */
    check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step after rejected frames");
    after = water_state(sim);
    require(after.count == before.count, "after rejected frames the step keeps the last good "
                                         "water's count");
    require(after.hash == before.hash, "after rejected frames the step keeps the last good "
                                       "water's positions");
    printf("after the rejected frames: %lu water particles, unchanged\n",
           (unsigned long)after.count);
}

/* Scene calls build spume's own water: a host-water simulation refuses each. */
static void scene_calls_refused(SpumeSim *sim)
{
    const float lo[3] = {0.1f, 0.0f, 0.1f}, hi[3] = {0.2f, 0.08f, 0.2f};
    const float zero[3] = {0.0f, 0.0f, 0.0f};
    SpumeEmitterDesc emitter;
    SpumeForceFieldDesc field;
    SpumeSolidId solid = 77;
    check(NULL, SPUME_EMITTER_DESC_INIT(&emitter), "SPUME_EMITTER_DESC_INIT");
    check(NULL, SPUME_FORCE_FIELD_DESC_INIT(&field), "SPUME_FORCE_FIELD_DESC_INIT");
    refused(sim, spume_sim_add_fluid_box(sim, lo, hi, zero), SPUME_ERR_INVALID_ARGUMENT,
            "from the host", "spume_sim_add_fluid_box on a host-water sim");
    refused(sim, spume_sim_add_solid_box(sim, lo, hi, &solid), SPUME_ERR_INVALID_ARGUMENT,
            "from the host", "spume_sim_add_solid_box on a host-water sim");
    require(solid == 77, "a refused spume_sim_add_solid_box does not write out_id");
    refused(sim, spume_sim_add_emitter(sim, &emitter, NULL), SPUME_ERR_INVALID_ARGUMENT,
            "from the host", "spume_sim_add_emitter on a host-water sim");
    refused(sim, spume_sim_add_kill_box(sim, lo, hi, NULL), SPUME_ERR_INVALID_ARGUMENT,
            "from the host", "spume_sim_add_kill_box on a host-water sim");
    refused(sim, spume_sim_add_force_field(sim, &field, NULL), SPUME_ERR_INVALID_ARGUMENT,
            "from the host", "spume_sim_add_force_field on a host-water sim");
}

/* A simulation with spume's own water refuses the host's particles. */
static void simulated_sim_refuses_host_water(const float *positions, const float *velocities,
                                             const uint64_t *ids)
{
    SpumeSimDesc desc;
    SpumeSim *own = NULL;
    SpumeWaterInput input;
    check(NULL, SPUME_SIM_DESC_INIT(&desc), "SPUME_SIM_DESC_INIT");
    require(desc.water_source == SPUME_WATER_SOURCE_SIMULATED, "spume's own water by default");
    desc.domain_max[0] = TANK_L;
    desc.domain_max[1] = 2.0f * TANK_H;
    desc.domain_max[2] = TANK_W;
    desc.cell_size = 1.0f / 8.0f;
    desc.worker_count = 1;
    check(NULL, spume_sim_create(&desc, &own), "spume_sim_create (simulated water)");
    check(NULL, SPUME_WATER_INPUT_INIT(&input), "SPUME_WATER_INPUT_INIT");
    input.count = 16;
    input.positions = positions;
    input.velocities = velocities;
    input.ids = ids;
    refused(own, spume_sim_set_water_particles(own, &input), SPUME_ERR_INVALID_ARGUMENT,
            "runs its own water", "spume_sim_set_water_particles on a simulated-water sim");
    spume_sim_destroy(own);
}

/* ---- the host-water simulation ------------------------------------------------------------- */

/* A host-water simulation over the tank, with the host's camera (as in hello_foam.c: foam is
 * found in its screen space). The domain and cell size give the grid the foam stages use for the
 * water's velocity field and the neighbour search. */
static SpumeSim *create_host_sim(void)
{
    const float eye[3] = {0.25f, 0.35f, 0.75f};
    const float target[3] = {0.25f, 0.05f, 0.125f};
    const float up[3] = {0.0f, 1.0f, 0.0f};
    SpumeSimDesc desc;
    SpumeCameraDesc camera;
    SpumeSim *sim = NULL;
    check(NULL, SPUME_SIM_DESC_INIT(&desc), "SPUME_SIM_DESC_INIT");
    desc.water_source = SPUME_WATER_SOURCE_HOST;
    desc.domain_max[0] = TANK_L;
    desc.domain_max[1] = 2.0f * TANK_H; /* room above the crests for spray */
    desc.domain_max[2] = TANK_W;
    desc.cell_size = 1.0f / 32.0f;
    desc.max_water_particles = N_WATER;
    desc.worker_count = 2;
    check(NULL, spume_sim_create(&desc, &sim), "spume_sim_create (host water)");
    check(NULL, SPUME_CAMERA_DESC_INIT(&camera), "SPUME_CAMERA_DESC_INIT");
    check(NULL, spume_camera_look_at(&camera, eye, target, up, 1.0472f /* 60 deg */, 0.05f, 10.0f,
                                     256, 192),
          "spume_camera_look_at");
    check(sim, spume_sim_set_projection_matrix(sim, &camera), "spume_sim_set_projection_matrix");
    return sim;
}

/* The control: the same lattice, still (no drift, no wave), makes no foam. */
static void still_water_makes_no_foam(float *positions, float *velocities, const uint64_t *ids)
{
    SpumeSim *sim = create_host_sim();
    SpumeWaterInput input;
    SpumeFoamBuffer foam;
    size_t total = 0;
    int step;
    check(NULL, SPUME_WATER_INPUT_INIT(&input), "SPUME_WATER_INPUT_INIT");
    input.count = N_WATER;
    input.positions = positions;
    input.velocities = velocities;
    input.ids = ids;
    for (step = 1; step <= 6; step++) {
        wave(step / 60.0f, 0.0f, 0.0f, positions, velocities);
        check(sim, spume_sim_set_water_particles(sim, &input), "spume_sim_set_water_particles");
        check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step");
        check(sim, spume_sim_get_foam_buffer(sim, &foam), "spume_sim_get_foam_buffer");
        total += foam.count;
    }
    printf("still water, 6 steps: %lu foam particles in all\n", (unsigned long)total);
    require(total == 0, "still water makes no foam");
    spume_sim_destroy(sim);
}

/* ---- main ---------------------------------------------------------------------------------- */

int main(void)
{
    static float positions[3 * N_WATER], velocities[3 * N_WATER];
    static uint64_t ids[N_WATER];
    const int steps = steps_to_run(40);
    const int check_at = steps / 2 > 0 ? steps / 2 : 1; /* the error paths run after this step */
    const float dt = 1.0f / 60.0f;
    SpumeSim *sim = NULL;
    SpumeWaterInput input;
    size_t most_foam = 0, foam_at_end = 0;
    uint64_t taken = 0; /* steps taken */
    int step, i;

    printf("spume %s, ABI %u (header %d)\n", spume_version_string(), spume_abi_version(),
           SPUME_ABI_VERSION);
    require(spume_abi_version() == SPUME_ABI_VERSION, "library and header ABI versions match");

    for (i = 0; i < N_WATER; i++)
        ids[i] = 1000u + (uint64_t)i;
    wave(0.0f, drift_speed, amplitude, positions, velocities);
    simulated_sim_refuses_host_water(positions, velocities, ids);

    /* 1. A host-water simulation with the host's camera. */
    sim = create_host_sim();

    /* Before its first frame a host-water simulation has no water to step. */
    refused(sim, spume_sim_step(sim, dt), SPUME_ERR_INVALID_ARGUMENT, "no water yet",
            "spume_sim_step before any water");
    scene_calls_refused(sim);

    /* 3. The host loop: move the water, hand it over, step, read the foam. */
    check(NULL, SPUME_WATER_INPUT_INIT(&input), "SPUME_WATER_INPUT_INIT");
    input.count = N_WATER;
    input.positions = positions;
    input.velocities = velocities;
    input.ids = ids; /* stable ids: angular momentum rides with them */
    /* input.forces = NULL: the force is the change of each particle's velocity, minus gravity.
     * input.particle_radius = 0: from cell_size and particles_per_cell. */
    for (step = 1; step <= steps; step++) {
        SpumeStats stats;
        SpumeFoamBuffer foam;
        SpumeWaterBuffer water;
        size_t p;
        int k;

        wave(step * dt, drift_speed, amplitude, positions, velocities);
        check(sim, spume_sim_set_water_particles(sim, &input), "spume_sim_set_water_particles");
        check(sim, spume_sim_step(sim, dt), "spume_sim_step");

        SPUME_STATS_INIT(&stats);
        check(sim, spume_sim_get_stats(sim, &stats), "spume_sim_get_stats");
        check(sim, spume_sim_get_water_buffer(sim, &water), "spume_sim_get_water_buffer");
        check(sim, spume_sim_get_foam_buffer(sim, &foam), "spume_sim_get_foam_buffer");
        taken++;
        require(stats.step == taken, "stats.step counts the steps");
        require(water.count == N_WATER, "the water buffer holds every particle handed over");
        require(stats.water_count == N_WATER, "stats.water_count is the host's count");
        require(stats.foam_count == foam.count, "the stats and the buffer agree on the foam count");
        for (p = 0; p < foam.count; p++) {
            int finite = 1;
            for (k = 0; k < 3; k++)
                finite = finite && isfinite(foam.positions[3 * p + k]);
            if (!finite || foam.kinds[p] > SPUME_FOAM_KIND_BUBBLE) {
                require(0, "foam positions are finite and kinds are SPUME_FOAM_KIND_*");
                break;
            }
        }
        if (foam.count > most_foam)
            most_foam = foam.count;
        foam_at_end = foam.count;
        printf("step %2d  t %.3f s  water %lu  foam %lu (+%u -%u)  spray %u wave %u surface %u "
               "bubble %u  %.1f ms\n",
               step, stats.time, (unsigned long)water.count, (unsigned long)foam.count,
               stats.foam_spawned, stats.foam_dissolved, stats.foam_by_kind[0],
               stats.foam_by_kind[1], stats.foam_by_kind[2], stats.foam_by_kind[3],
               stats.ms_total);

        if (step == check_at) {
            bad_particles(sim, positions, velocities, ids);
            taken++; /* it stepped once more, on the same water */
        }
    }

    /* 4. Foam on the host's water, and none on still water. */
    printf("foam: %lu at the end, at most %lu\n", (unsigned long)foam_at_end,
           (unsigned long)most_foam);
    if (steps >= 10)
        require(foam_at_end > 0, "foam appears on the host's wave (foam buffer count > 0)");
    else
        printf("(only %d steps: foam is not required)\n", steps);
    spume_sim_destroy(sim);
    still_water_makes_no_foam(positions, velocities, ids);

    fflush(stdout);
    if (failures > 0) {
        fprintf(stderr, "host_water: %d check(s) failed\n", failures);
        return 1;
    }
    printf("host_water: ok\n");
    return 0;
}
