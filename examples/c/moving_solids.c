/*
 * moving_solids.c: a scene that moves. A tank of water stirred by a rotating paddle (a solid box),
 * with a fixed triangle-mesh obstacle (a closed prism), a rotating cylinder emitter spraying water
 * in, and a vortex force field swirling it.
 *
 * Moving things take a new rigid transform (world from local, 16 floats) before each step: where
 * they are at the END of that step. spume moves them there over the step and derives their
 * velocity from the change, so the paddle pushes the water.
 *
 * Checks, every step: no water particle outside the domain or non-finite; none deep inside the
 * paddle; the particle count adds up with the stats (emitted, killed, reseeded, thinned). At the
 * end: water was emitted, the largest speed shows it moving (and no blow-up), and it turns
 * counter-clockwise about the vortex axis, the way the vortex and the paddle push it.
 *
 * Env: SPUME_EXAMPLE_STEPS=n runs n steps instead of 100 (e.g. under valgrind).
 */
#include "spume.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CELL (1.0f / 16.0f)
static const float DOMAIN_MAX[3] = {0.75f, 0.5f, 0.75f}; /* 12 x 8 x 12 cells */
static const float TANK_CENTRE[3] = {0.375f, 0.0f, 0.375f};
static const float DT = 1.0f / 60.0f;

static void check(const SpumeSim *sim, SpumeStatus status, const char *what)
{
    char message[512];
    if (status == SPUME_OK)
        return;
    spume_last_error(sim, message, sizeof message);
    fflush(stdout); /* keep stdout and stderr in order */
    fprintf(stderr, "moving_solids: %s failed: %s: %s\n", what, spume_status_name(status),
            message);
    exit(1);
}

static void require(int ok, int step, const char *what)
{
    if (!ok) {
        fflush(stdout);
        fprintf(stderr, "moving_solids: step %d: check failed: %s\n", step, what);
        exit(1);
    }
}

/* A rotation by `angle` about the vertical (y) axis, then a translation, in the default layout
 * (column-major: element [4 * column + row], translation at 12..14). */
static void rotation_y(float m[16], float angle, float tx, float ty, float tz)
{
    const float c = cosf(angle), s = sinf(angle);
    memset(m, 0, 16 * sizeof(float));
    m[0] = c;  /* column 0: where local x goes */
    m[2] = -s;
    m[5] = 1.0f; /* column 1: local y stays vertical */
    m[8] = s;  /* column 2: where local z goes */
    m[10] = c;
    m[12] = tx;
    m[13] = ty;
    m[14] = tz;
    m[15] = 1.0f;
}

static void transpose(const float in[16], float out[16])
{
    int r, c;
    for (r = 0; r < 4; r++)
        for (c = 0; c < 4; c++)
            out[4 * c + r] = in[4 * r + c];
}

/* The paddle: a box around the tank's vertical centre line, turning about that line.
 *
 * A solid starts with the identity transform, and a transform set before a step is where it is at
 * the END of that step: spume sweeps it there during the step. So a solid whose geometry is given
 * about its own origin and then placed with its first transform would fly from the world origin
 * to its place in one step, at tens of m/s, and blast the water. The C API has no way to place a
 * solid without that motion, so the geometry is given where the paddle stands at t = 0 and its
 * transforms turn it about the centre line (identity at t = 0). */
static const float PADDLE_MIN[3] = {0.2f, 0.02f, 0.335f}; /* 35 x 28 x 8 cm */
static const float PADDLE_MAX[3] = {0.55f, 0.30f, 0.415f};
static const float PADDLE_SPIN = 2.0f; /* rad/s, counter-clockwise seen from above */

/* Turn by `angle` about the vertical line through TANK_CENTRE: rotation R, translation c - R c. */
static void turn_about_centre(float m[16], float angle)
{
    const float c = cosf(angle), s = sinf(angle);
    rotation_y(m, angle, 0.0f, 0.0f, 0.0f);
    m[12] = TANK_CENTRE[0] - (c * TANK_CENTRE[0] + s * TANK_CENTRE[2]);
    m[13] = 0.0f;
    m[14] = TANK_CENTRE[2] - (-s * TANK_CENTRE[0] + c * TANK_CENTRE[2]);
}

/* How deep world point p is inside the paddle when it is turned by `angle` (negative: outside). */
static float depth_in_paddle(const float p[3], float angle)
{
    /* Turn p back by -angle about the centre line, then compare with the box at t = 0. */
    const float dx = p[0] - TANK_CENTRE[0], dz = p[2] - TANK_CENTRE[2];
    const float c = cosf(angle), s = sinf(angle);
    const float rest[3] = {TANK_CENTRE[0] + c * dx - s * dz, p[1], TANK_CENTRE[2] + s * dx + c * dz};
    float depth = 1e30f;
    int k;
    for (k = 0; k < 3; k++) {
        depth = fminf(depth, rest[k] - PADDLE_MIN[k]);
        depth = fminf(depth, PADDLE_MAX[k] - rest[k]);
    }
    return depth;
}

/* The obstacle: a closed triangular prism (a ridge along z) as a vertex and an index array,
 * triangles wound counter-clockwise seen from outside. Vertices 0-2 are the end at z = 0.05,
 * 3-5 the end at z = 0.25. */
static const float PRISM_POSITIONS[6 * 3] = {
    0.56f, 0.00f, 0.05f, 0.71f, 0.00f, 0.05f, 0.635f, 0.20f, 0.05f,
    0.56f, 0.00f, 0.25f, 0.71f, 0.00f, 0.25f, 0.635f, 0.20f, 0.25f,
};
static const uint32_t PRISM_INDICES[8 * 3] = {
    0, 2, 1, 3, 4, 5,       /* the two ends */
    0, 1, 4, 0, 4, 3,       /* bottom */
    1, 2, 5, 1, 5, 4,       /* right slope */
    2, 0, 3, 2, 3, 5,       /* left slope */
};

static int steps_to_run(int default_steps)
{
    const char *env = getenv("SPUME_EXAMPLE_STEPS");
    int n = env ? atoi(env) : default_steps;
    return n > 0 ? n : default_steps;
}

int main(void)
{
    const int steps = steps_to_run(100);
    const int transposed_step = (steps + 1) / 2; /* this step gives the paddle matrix transposed */
    SpumeSimDesc desc;
    SpumeSim *sim = NULL;
    SpumeSolidId paddle = 0, prism = 0;
    SpumeEmitterId emitter = 0;
    SpumeForceFieldId vortex = 0;
    SpumeWaterBuffer water;
    float transform[16], transposed[16];
    float fastest = 0.0f;
    unsigned long emitted = 0;
    size_t count;
    int step, i, k;

    check(NULL, SPUME_SIM_DESC_INIT(&desc), "SPUME_SIM_DESC_INIT");
    for (k = 0; k < 3; k++)
        desc.domain_max[k] = DOMAIN_MAX[k];
    desc.cell_size = CELL;
    desc.worker_count = 2;
    check(NULL, spume_sim_create(&desc, &sim), "spume_sim_create");

    /* The paddle, where it stands at t = 0 (see PADDLE_MIN above). */
    check(sim, spume_sim_add_solid_box(sim, PADDLE_MIN, PADDLE_MAX, &paddle),
          "spume_sim_add_solid_box");

    /* The prism: its vertices are already in world space, so its transform stays the identity. */
    check(sim, spume_sim_add_solid_mesh(sim, PRISM_POSITIONS, 6, PRISM_INDICES, 8 * 3, &prism),
          "spume_sim_add_solid_mesh");

    /* Water 12.5 cm deep over the floor, added after the solids so that it fills only the space
     * around them (water left inside a solid would be thrown out violently on the first step). */
    {
        const float lo[3] = {0.0f, 0.0f, 0.0f}, hi[3] = {0.75f, 0.125f, 0.75f};
        const float still[3] = {0.0f, 0.0f, 0.0f};
        check(sim, spume_sim_add_fluid_box(sim, lo, hi, still), "spume_sim_add_fluid_box");
    }

    /* A cylinder emitter (axis = its local y) high in one corner, spraying along its local x. */
    {
        SpumeEmitterDesc e;
        check(NULL, SPUME_EMITTER_DESC_INIT(&e), "SPUME_EMITTER_DESC_INIT");
        e.shape = SPUME_EMITTER_SHAPE_CYLINDER;
        e.radius = 0.03f;
        e.half_height = 0.03f;
        rotation_y(e.transform, 0.0f, 0.2f, 0.38f, 0.6f);
        e.matrix_layout = SPUME_MATRIX_LAYOUT_DEFAULT;
        e.velocity[0] = 0.8f; /* m/s, in the emitter's frame */
        e.velocity[1] = -0.3f;
        e.velocity[2] = 0.0f;
        e.rate = 2e-3f; /* m^3/s: 2 litres a second */
        check(sim, spume_sim_add_emitter(sim, &e, &emitter), "spume_sim_add_emitter");
    }

    /* A vortex about the tank's vertical axis, reaching full strength after half a second. */
    {
        SpumeForceFieldDesc f;
        check(NULL, SPUME_FORCE_FIELD_DESC_INIT(&f), "SPUME_FORCE_FIELD_DESC_INIT");
        f.kind = SPUME_FORCE_FIELD_VORTEX;
        for (k = 0; k < 3; k++)
            f.center[k] = TANK_CENTRE[k];
        f.axis[0] = 0.0f;
        f.axis[1] = 1.0f;
        f.axis[2] = 0.0f;
        f.radius = 0.3f;
        f.swirl = 2.0f;  /* m/s^2 around the axis */
        f.inward = 0.5f; /* m/s^2 toward it */
        f.lift = 0.0f;
        f.ramp_start = 0.0f;
        f.ramp_duration = 0.5f;
        check(sim, spume_sim_add_force_field(sim, &f, &vortex), "spume_sim_add_force_field");
    }

    check(sim, spume_sim_get_water_buffer(sim, &water), "spume_sim_get_water_buffer");
    count = water.count;

    for (step = 1; step <= steps; step++) {
        const float t = (float)step * DT; /* time at the end of this step */
        const float paddle_angle = PADDLE_SPIN * t;
        SpumeStats stats;

        /* Where the paddle is at the end of this step. Once, the same matrix goes in transposed
         * (numpy C order, as from Blender or Python): the layout flag says which. */
        turn_about_centre(transform, paddle_angle);
        if (step == transposed_step) {
            transpose(transform, transposed);
            check(sim, spume_sim_set_solid_transform(sim, paddle, transposed,
                                                     SPUME_MATRIX_LAYOUT_TRANSPOSED),
                  "spume_sim_set_solid_transform (transposed)");
        } else {
            check(sim, spume_sim_set_solid_transform(sim, paddle, transform,
                                                     SPUME_MATRIX_LAYOUT_DEFAULT),
                  "spume_sim_set_solid_transform");
        }

        /* The emitter turns the other way, sweeping its jet around. */
        rotation_y(transform, -1.5f * t, 0.2f, 0.38f, 0.6f);
        check(sim, spume_sim_set_emitter_transform(sim, emitter, transform,
                                                   SPUME_MATRIX_LAYOUT_DEFAULT),
              "spume_sim_set_emitter_transform");

        check(sim, spume_sim_step(sim, DT), "spume_sim_step");

        SPUME_STATS_INIT(&stats);
        check(sim, spume_sim_get_stats(sim, &stats), "spume_sim_get_stats");
        check(sim, spume_sim_get_water_buffer(sim, &water), "spume_sim_get_water_buffer");

        /* Every particle created or removed is counted in the stats. */
        require(water.count == count + stats.water_emitted - stats.water_killed +
                                   stats.water_reseeded - stats.water_thinned,
                step, "count = last count + emitted - killed + reseeded - thinned");
        require(stats.water_refused == 0, step, "no particle refused (far below the budget)");
        count = water.count;
        emitted += stats.water_emitted;
        fastest = fmaxf(fastest, stats.max_speed);

        for (i = 0; i < (int)water.count; i++) {
            const float *p = &water.positions[3 * i];
            const float *v = &water.velocities[3 * i];
            for (k = 0; k < 3; k++) {
                if (!(p[k] >= 0.0f && p[k] <= DOMAIN_MAX[k]) || !isfinite(v[k])) {
                    fflush(stdout);
                    fprintf(stderr, "moving_solids: step %d: particle %d (id %llu) at (%g, %g, %g)"
                                    " with velocity (%g, %g, %g) is outside the domain or not "
                                    "finite\n",
                            step, i, (unsigned long long)water.ids[i], p[0], p[1], p[2], v[0],
                            v[1], v[2]);
                    return 1;
                }
            }
            /* Solids push the water out: allow a quarter cell of slack at the surface. */
            if (depth_in_paddle(p, paddle_angle) > 0.25f * CELL) {
                fflush(stdout);
                fprintf(stderr, "moving_solids: step %d: particle %d (id %llu) at (%g, %g, %g) is "
                                "%g m inside the paddle\n",
                        step, i, (unsigned long long)water.ids[i], p[0], p[1], p[2],
                        depth_in_paddle(p, paddle_angle));
                return 1;
            }
        }
        if (step % 10 == 0 || step == steps)
            printf("step %3d  t %.2f s  water %lu (+%u emitted)  substeps %u  max speed %.2f m/s"
                   "  %.1f ms\n",
                   step, t, (unsigned long)water.count, stats.water_emitted, stats.substeps,
                   stats.max_speed, stats.ms_total);
    }

    /* The water turns counter-clockwise about the vertical axis through the tank centre:
     * the y component of the angular momentum, sum of (r x v).y = r.z v.x - r.x v.z, is > 0. */
    {
        double angular_momentum = 0.0;
        for (i = 0; i < (int)water.count; i++) {
            const float *p = &water.positions[3 * i];
            const float *v = &water.velocities[3 * i];
            const double rx = p[0] - TANK_CENTRE[0], rz = p[2] - TANK_CENTRE[2];
            angular_momentum += rz * v[0] - rx * v[2];
        }
        angular_momentum /= (double)water.count;
        printf("%lu particles emitted, largest speed %.2f m/s, mean angular momentum about the "
               "axis %.4f m^2/s\n",
               emitted, fastest, angular_momentum);
        require(emitted > 0, steps, "the emitter emitted water");
        require(fastest > 0.5f, steps, "the largest speed shows the water moving (> 0.5 m/s)");
        require(fastest < 10.0f, steps, "no blow-up: nothing here moves faster than 10 m/s");
        require(angular_momentum > 0.0, steps, "the water turns counter-clockwise about +y");
    }

    spume_sim_destroy(sim);
    printf("moving_solids: ok\n");
    return 0;
}
