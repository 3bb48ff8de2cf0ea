/*
 * camera_conventions.c: give spume the camera your engine already has, in its own conventions.
 *
 * One physical camera (eye, target, up, vertical field of view, near, far, 800 x 600 pixels) is
 * written out five ways, each matrix built by hand here:
 *   (a) OpenGL:    right-handed view looking down -z, clip depth -1..1
 *   (b) Direct3D:  left-handed view looking down +z, clip depth 0..1
 *   (c) Vulkan:    right-handed view, clip depth 0..1, NDC y pointing down (projection y negated)
 *   (d) reversed Z (Unreal style): clip depth 1..0
 *   (e) the OpenGL matrices transposed (numpy C order, Blender)
 * Matrices use the column-vector convention (clip = P * V * world) and are 16 floats; in the
 * default layout element [4 * column + row] holds (row, column), so the translation is at 12..14.
 * DirectXMath's row-vector XMMATRIX has that same memory layout, so it is also "default".
 *
 * Checks: every convention projects ~20 points to the same pixel and depth as (a); (a) matches the
 * header's screen convention (pixel x, pixel y with y = 0 at the top row, distance along the view
 * direction) worked out by hand; unproject inverts project; a point behind the camera is refused;
 * spume_camera_look_at gives the hand-built OpenGL camera; a simulation accepts every camera, and
 * the five simulations give the same water and the same foam.
 *
 * Env: SPUME_EXAMPLE_STEPS=n steps each simulation n times instead of 10.
 */
#include "spume.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define WIDTH 800
#define HEIGHT 600
#define CONVENTIONS 5
#define POINTS 20

static const float EYE[3] = {0.9f, 0.7f, 1.6f};
static const float TARGET[3] = {0.5f, 0.2f, 0.25f};
static const float UP[3] = {0.0f, 1.0f, 0.0f};
static const float FOV_Y = 0.8f; /* radians (about 46 degrees) */
static const float NEAR_PLANE = 0.1f;
static const float FAR_PLANE = 20.0f;

static int failures = 0;

static void check(const SpumeSim *sim, SpumeStatus status, const char *what)
{
    char message[512];
    if (status == SPUME_OK)
        return;
    spume_last_error(sim, message, sizeof message);
    fflush(stdout); /* keep stdout and stderr in order */
    fprintf(stderr, "camera_conventions: %s failed: %s: %s\n", what, spume_status_name(status),
            message);
    exit(1);
}

/* A failed comparison is reported and counted; main returns 1 at the end if there was any. */
static void expect(int ok, const char *convention, int point, const char *what, double got,
                   double want)
{
    if (ok)
        return;
    fflush(stdout);
    if (point >= 0)
        fprintf(stderr, "camera_conventions: %s, point %d: %s: got %.6f, expected %.6f\n",
                convention, point, what, got, want);
    else
        fprintf(stderr, "camera_conventions: %s: %s: got %.6f, expected %.6f\n", convention, what,
                got, want);
    failures++;
}

/* ---- small vector and matrix helpers ---------------------------------------------------- */

static void sub(const float a[3], const float b[3], float out[3])
{
    out[0] = a[0] - b[0];
    out[1] = a[1] - b[1];
    out[2] = a[2] - b[2];
}

static float dot(const float a[3], const float b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross(const float a[3], const float b[3], float out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static void normalize(float v[3])
{
    float n = sqrtf(dot(v, v));
    v[0] /= n;
    v[1] /= n;
    v[2] /= n;
}

/* Element (row, col) of a default-layout matrix. */
static void set(float m[16], int row, int col, float value)
{
    m[4 * col + row] = value;
}

static void transpose(const float in[16], float out[16])
{
    int r, c;
    for (r = 0; r < 4; r++)
        for (c = 0; c < 4; c++)
            out[4 * c + r] = in[4 * r + c];
}

/* out = m * v for a matrix in the given layout. */
static void transform(const float m[16], uint32_t layout, const float v[4], float out[4])
{
    int r, c;
    for (r = 0; r < 4; r++) {
        out[r] = 0.0f;
        for (c = 0; c < 4; c++) {
            float e = layout == SPUME_MATRIX_LAYOUT_DEFAULT ? m[4 * c + r] : m[4 * r + c];
            out[r] += e * v[c];
        }
    }
}

/* ---- the camera's basis and its matrices -------------------------------------------------- */

/* forward, right and up of the camera in world space (spume's world: right-handed, y up). */
static float F[3], S[3], U[3];

static void camera_basis(void)
{
    sub(TARGET, EYE, F);
    normalize(F);
    cross(F, UP, S);
    normalize(S);
    cross(S, F, U);
}

/* The view matrix: rows are the view axes in world space, then the translation. A right-handed
 * view (OpenGL, Vulkan) has +z pointing back (rows right, up, -forward); a left-handed one
 * (Direct3D) has +z pointing forward (rows right, up, forward). The world stays spume's
 * (right-handed, y up): only the view space flips. (XMMatrixLookAtLH builds right = up x forward,
 * which is right in a left-handed world; in this world right is forward x up.) */
static void view_matrix(float m[16], int left_handed)
{
    float z[3];
    int c;
    float zs = left_handed ? 1.0f : -1.0f;
    z[0] = zs * F[0];
    z[1] = zs * F[1];
    z[2] = zs * F[2];
    memset(m, 0, 16 * sizeof(float));
    for (c = 0; c < 3; c++) {
        set(m, 0, c, S[c]);
        set(m, 1, c, U[c]);
        set(m, 2, c, z[c]);
    }
    set(m, 0, 3, -dot(S, EYE));
    set(m, 1, 3, -dot(U, EYE));
    set(m, 2, 3, -dot(z, EYE));
    set(m, 3, 3, 1.0f);
}

/* Perspective projections. t = cot(fov_y / 2), a = width / height, n and f the near and far
 * planes. Only the depth row (2), the w row (3) and the sign of y differ between conventions. */
static void projection_opengl(float m[16], float t, float a, float n, float f)
{
    memset(m, 0, 16 * sizeof(float));
    set(m, 0, 0, t / a);
    set(m, 1, 1, t);
    set(m, 2, 2, (f + n) / (n - f)); /* z = -n -> -1, z = -f -> +1 */
    set(m, 2, 3, 2.0f * f * n / (n - f));
    set(m, 3, 2, -1.0f); /* w = -z: the distance in front of a right-handed view */
}

static void projection_direct3d(float m[16], float t, float a, float n, float f)
{
    memset(m, 0, 16 * sizeof(float));
    set(m, 0, 0, t / a);
    set(m, 1, 1, t);
    set(m, 2, 2, f / (f - n)); /* z = n -> 0, z = f -> 1 (XMMatrixPerspectiveFovLH) */
    set(m, 2, 3, -n * f / (f - n));
    set(m, 3, 2, 1.0f); /* w = +z: a left-handed view looks down +z */
}

static void projection_vulkan(float m[16], float t, float a, float n, float f)
{
    memset(m, 0, 16 * sizeof(float));
    set(m, 0, 0, t / a);
    set(m, 1, 1, -t); /* NDC y points down in Vulkan */
    set(m, 2, 2, f / (n - f)); /* z = -n -> 0, z = -f -> 1 */
    set(m, 2, 3, n * f / (n - f));
    set(m, 3, 2, -1.0f);
}

/* Reversed Z with the right-handed view and a finite far plane (Unreal also uses an infinite
 * far plane and a left-handed view; neither changes what spume is given to check). */
static void projection_reversed_z(float m[16], float t, float a, float n, float f)
{
    memset(m, 0, 16 * sizeof(float));
    set(m, 0, 0, t / a);
    set(m, 1, 1, t);
    set(m, 2, 2, n / (f - n)); /* z = -n -> 1, z = -f -> 0 */
    set(m, 2, 3, n * f / (f - n));
    set(m, 3, 2, -1.0f);
}

typedef struct Convention {
    const char *name;
    SpumeCameraDesc camera;
    float depth_at_near, depth_at_far; /* clip z / w this projection gives at the two planes */
} Convention;

static void make_conventions(Convention c[CONVENTIONS])
{
    const float t = 1.0f / tanf(0.5f * FOV_Y);
    const float a = (float)WIDTH / (float)HEIGHT;
    int i;
    for (i = 0; i < CONVENTIONS; i++) {
        check(NULL, SPUME_CAMERA_DESC_INIT(&c[i].camera), "SPUME_CAMERA_DESC_INIT");
        c[i].camera.viewport_width = WIDTH;
        c[i].camera.viewport_height = HEIGHT;
        c[i].camera.matrix_layout = SPUME_MATRIX_LAYOUT_DEFAULT;
        c[i].camera.flags = 0;
    }

    c[0].name = "(a) OpenGL";
    view_matrix(c[0].camera.view, 0);
    projection_opengl(c[0].camera.projection, t, a, NEAR_PLANE, FAR_PLANE);
    c[0].camera.clip_depth = SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE;
    c[0].depth_at_near = -1.0f;
    c[0].depth_at_far = 1.0f;

    c[1].name = "(b) Direct3D";
    view_matrix(c[1].camera.view, 1);
    projection_direct3d(c[1].camera.projection, t, a, NEAR_PLANE, FAR_PLANE);
    c[1].camera.clip_depth = SPUME_CLIP_DEPTH_ZERO_TO_ONE;
    c[1].depth_at_near = 0.0f;
    c[1].depth_at_far = 1.0f;

    c[2].name = "(c) Vulkan";
    view_matrix(c[2].camera.view, 0);
    projection_vulkan(c[2].camera.projection, t, a, NEAR_PLANE, FAR_PLANE);
    c[2].camera.clip_depth = SPUME_CLIP_DEPTH_ZERO_TO_ONE;
    c[2].camera.flags = SPUME_CAMERA_NDC_Y_DOWN;
    c[2].depth_at_near = 0.0f;
    c[2].depth_at_far = 1.0f;

    c[3].name = "(d) reversed Z";
    view_matrix(c[3].camera.view, 0);
    projection_reversed_z(c[3].camera.projection, t, a, NEAR_PLANE, FAR_PLANE);
    c[3].camera.clip_depth = SPUME_CLIP_DEPTH_ONE_TO_ZERO;
    c[3].depth_at_near = 1.0f;
    c[3].depth_at_far = 0.0f;

    c[4].name = "(e) OpenGL transposed";
    transpose(c[0].camera.view, c[4].camera.view);
    transpose(c[0].camera.projection, c[4].camera.projection);
    c[4].camera.matrix_layout = SPUME_MATRIX_LAYOUT_TRANSPOSED;
    c[4].camera.clip_depth = SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE;
    c[4].depth_at_near = -1.0f;
    c[4].depth_at_far = 1.0f;
}

/* Clip z / w of the point at `distance` straight ahead, by our own arithmetic: checks that the
 * matrices above really are the conventions they claim to be. */
static float clip_depth_at(const SpumeCameraDesc *cam, float distance)
{
    float world[4], view[4], clip[4];
    int i;
    for (i = 0; i < 3; i++)
        world[i] = EYE[i] + distance * F[i];
    world[3] = 1.0f;
    transform(cam->view, cam->matrix_layout, world, view);
    transform(cam->projection, cam->matrix_layout, view, clip);
    return clip[2] / clip[3];
}

/* Test point i, and where it must land: horizontal and vertical NDC in [-0.9, 0.9] and a distance
 * along the view direction from 0.6 m to 17.7 m. */
static void test_point(int i, float world[3], float expected_screen[3])
{
    const float tan_y = tanf(0.5f * FOV_Y);
    const float tan_x = tan_y * (float)WIDTH / (float)HEIGHT;
    const float nx = -0.9f + 0.45f * (float)(i % 5);
    const float ny = -0.9f + 0.6f * (float)(i / 5);
    const float distance = 0.6f + 0.9f * (float)i;
    int k;
    for (k = 0; k < 3; k++)
        world[k] = EYE[k] + distance * (F[k] + nx * tan_x * S[k] + ny * tan_y * U[k]);
    expected_screen[0] = WIDTH * (0.5f + 0.5f * nx);
    expected_screen[1] = HEIGHT * (0.5f - 0.5f * ny); /* row 0 is the top of the image */
    expected_screen[2] = distance;
}

static uint64_t water_checksum(const SpumeSim *sim)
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

int main(void)
{
    Convention conv[CONVENTIONS];
    float gl_screen[POINTS][3];
    double worst_pixel = 0.0, worst_depth = 0.0, worst_round_trip = 0.0;
    int c, i, k;
    const char *env = getenv("SPUME_EXAMPLE_STEPS");
    const int steps = env && atoi(env) > 0 ? atoi(env) : 10;

    camera_basis();
    make_conventions(conv);

    /* 0. Our matrices give the depth range each convention promises. */
    for (c = 0; c < CONVENTIONS; c++) {
        float zn = clip_depth_at(&conv[c].camera, NEAR_PLANE);
        float zf = clip_depth_at(&conv[c].camera, FAR_PLANE);
        expect(fabsf(zn - conv[c].depth_at_near) < 1e-4f, conv[c].name, -1,
               "clip depth at the near plane", zn, conv[c].depth_at_near);
        expect(fabsf(zf - conv[c].depth_at_far) < 1e-4f, conv[c].name, -1,
               "clip depth at the far plane", zf, conv[c].depth_at_far);
    }

    /* 1. OpenGL against the header's screen convention, worked out by hand. */
    for (i = 0; i < POINTS; i++) {
        float world[3], want[3];
        test_point(i, world, want);
        check(NULL, spume_camera_project(&conv[0].camera, world, gl_screen[i]),
              "spume_camera_project (OpenGL)");
        for (k = 0; k < 2; k++)
            expect(fabsf(gl_screen[i][k] - want[k]) < 1e-3f, conv[0].name, i,
                   k == 0 ? "pixel x against the hand-worked value"
                          : "pixel y (0 = top) against the hand-worked value",
                   gl_screen[i][k], want[k]);
        expect(fabsf(gl_screen[i][2] - want[2]) < 1e-4f * want[2], conv[0].name, i,
               "depth = distance along the view direction", gl_screen[i][2], want[2]);
    }

    /* 2. Every convention gives the same pixel and depth as OpenGL, and unproject inverts it. */
    for (c = 0; c < CONVENTIONS; c++) {
        for (i = 0; i < POINTS; i++) {
            float world[3], want[3], screen[3], back[3];
            double err = 0.0;
            test_point(i, world, want);
            check(NULL, spume_camera_project(&conv[c].camera, world, screen),
                  "spume_camera_project");
            for (k = 0; k < 2; k++) {
                double d = fabs((double)screen[k] - gl_screen[i][k]);
                expect(d <= 1e-3, conv[c].name, i, k == 0 ? "pixel x" : "pixel y", screen[k],
                       gl_screen[i][k]);
                if (d > worst_pixel)
                    worst_pixel = d;
            }
            {
                double d = fabs((double)screen[2] - gl_screen[i][2]) / gl_screen[i][2];
                expect(d <= 1e-4, conv[c].name, i, "depth", screen[2], gl_screen[i][2]);
                if (d > worst_depth)
                    worst_depth = d;
            }

            check(NULL, spume_camera_unproject(&conv[c].camera, screen, back),
                  "spume_camera_unproject");
            for (k = 0; k < 3; k++)
                err += ((double)back[k] - world[k]) * ((double)back[k] - world[k]);
            err = sqrt(err);
            expect(err <= 1e-4, conv[c].name, i, "unproject(project(p)) - p (m)", err, 0.0);
            if (err > worst_round_trip)
                worst_round_trip = err;
        }
    }
    printf("%d conventions x %d points: worst pixel difference %.2e px, depth %.2e (relative), "
           "round trip %.2e m\n",
           CONVENTIONS, POINTS, worst_pixel, worst_depth, worst_round_trip);

    /* 3. A point behind the camera has no pixel: every convention refuses it, output untouched. */
    for (c = 0; c < CONVENTIONS; c++) {
        float behind[3], screen[3] = {-7.0f, -7.0f, -7.0f};
        SpumeStatus status;
        for (k = 0; k < 3; k++)
            behind[k] = EYE[k] - 0.5f * F[k];
        status = spume_camera_project(&conv[c].camera, behind, screen);
        if (status != SPUME_ERR_INVALID_ARGUMENT) {
            fflush(stdout);
            fprintf(stderr, "camera_conventions: %s: a point behind the camera gave %s, expected "
                            "SPUME_ERR_INVALID_ARGUMENT\n",
                    conv[c].name, spume_status_name(status));
            failures++;
        }
        expect(screen[0] == -7.0f && screen[1] == -7.0f && screen[2] == -7.0f, conv[c].name, -1,
               "a refused projection leaves out_screen untouched", screen[0], -7.0);
    }

    /* 4. spume_camera_look_at builds the same OpenGL camera as we did by hand. */
    {
        SpumeCameraDesc look;
        double worst = 0.0;
        check(NULL, SPUME_CAMERA_DESC_INIT(&look), "SPUME_CAMERA_DESC_INIT");
        check(NULL, spume_camera_look_at(&look, EYE, TARGET, UP, FOV_Y, NEAR_PLANE, FAR_PLANE,
                                         WIDTH, HEIGHT),
              "spume_camera_look_at");
        expect(look.matrix_layout == SPUME_MATRIX_LAYOUT_DEFAULT &&
                   look.clip_depth == SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE && look.flags == 0,
               "look_at", -1, "OpenGL conventions", look.clip_depth, 0);
        for (k = 0; k < 16; k++) {
            double dv = fabs((double)look.view[k] - conv[0].camera.view[k]);
            double dp = fabs((double)look.projection[k] - conv[0].camera.projection[k]);
            expect(dv < 1e-5, "look_at", k, "view matrix element", look.view[k],
                   conv[0].camera.view[k]);
            expect(dp < 1e-5, "look_at", k, "projection matrix element", look.projection[k],
                   conv[0].camera.projection[k]);
            if (dv > worst)
                worst = dv;
            if (dp > worst)
                worst = dp;
        }
        for (i = 0; i < POINTS; i++) {
            float world[3], want[3], screen[3];
            test_point(i, world, want);
            check(NULL, spume_camera_project(&look, world, screen), "spume_camera_project");
            for (k = 0; k < 3; k++)
                expect(fabsf(screen[k] - gl_screen[i][k]) <= (k < 2 ? 1e-3f : 1e-4f * want[2]),
                       "look_at", i, "screen coordinate", screen[k], gl_screen[i][k]);
        }
        printf("spume_camera_look_at: worst matrix element difference %.2e\n", worst);
    }

    /* 5. Each camera drives a simulation. The camera decides where foam is found, not how the
     * water moves: the water of the five runs must be bit-identical, and as they all see the same
     * physical camera, so must their foam. */
    {
        uint64_t checksum[CONVENTIONS];
        SpumeFoamParticle *foam_a = NULL; /* run (a)'s foam, the reference */
        size_t count_a = 0;
        for (c = 0; c < CONVENTIONS; c++) {
            SpumeSimDesc desc;
            SpumeSim *sim = NULL;
            SpumeFoamParticle *foam = NULL;
            size_t count = 0;
            const float lo[3] = {0.0f, 0.0f, 0.0f}, hi[3] = {0.3f, 0.3f, 0.5f};
            const float still[3] = {0.0f, 0.0f, 0.0f};
            int s;
            check(NULL, SPUME_SIM_DESC_INIT(&desc), "SPUME_SIM_DESC_INIT");
            desc.domain_max[0] = 1.0f;
            desc.domain_max[1] = 0.5f;
            desc.domain_max[2] = 0.5f;
            desc.cell_size = 1.0f / 16.0f;
            desc.worker_count = 1;
            check(NULL, spume_sim_create(&desc, &sim), "spume_sim_create");
            check(sim, spume_sim_add_fluid_box(sim, lo, hi, still), "spume_sim_add_fluid_box");
            for (s = 0; s < steps; s++) {
                /* Set the camera before each step (this one stands still; yours may not). */
                check(sim, spume_sim_set_projection_matrix(sim, &conv[c].camera),
                      "spume_sim_set_projection_matrix");
                check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step");
            }
            checksum[c] = water_checksum(sim);

            /* Copy the foam out: ask for the count (capacity 0), allocate, copy. */
            {
                SpumeStatus status = spume_sim_copy_foam(sim, NULL, 0, &count);
                if (status != SPUME_OK && status != SPUME_ERR_BUFFER_TOO_SMALL)
                    check(sim, status, "spume_sim_copy_foam(capacity 0)");
            }
            foam = malloc((count > 0 ? count : 1) * sizeof *foam);
            if (foam == NULL) {
                fprintf(stderr, "camera_conventions: out of memory\n");
                return 1;
            }
            check(sim, spume_sim_copy_foam(sim, foam, count, &count), "spume_sim_copy_foam");
            spume_sim_destroy(sim);

            /* ---- THE FOAM OF THE FIVE RUNS IS COMPARED HERE ---------------------------------
             * Same count, same ids in the same order, same kinds, positions within 10 um of run
             * (a)'s. With a library that has no foam stage yet every run has no foam, and this
             * compares empty sets. */
            if (c == 0) {
                foam_a = foam;
                count_a = count;
                continue;
            }
            expect(count == count_a, conv[c].name, -1, "foam count against (a)", (double)count,
                   (double)count_a);
            for (i = 0; i < (int)count && i < (int)count_a; i++) {
                float d = 0.0f;
                for (k = 0; k < 3; k++)
                    d = fmaxf(d, fabsf(foam[i].position[k] - foam_a[i].position[k]));
                expect(foam[i].id == foam_a[i].id && foam[i].kind == foam_a[i].kind, conv[c].name,
                       i, "foam particle id and kind against (a)", (double)foam[i].id,
                       (double)foam_a[i].id);
                expect(d <= 1e-5f, conv[c].name, i, "foam position against (a) (m)", d, 0.0);
            }
            free(foam);
        }
        free(foam_a);
        for (c = 1; c < CONVENTIONS; c++) {
            if (checksum[c] != checksum[0]) {
                fflush(stdout);
                fprintf(stderr, "camera_conventions: %s: the water differs from run (a)\n",
                        conv[c].name);
                failures++;
            }
        }
        printf("%d simulations, one per convention, %d steps each: cameras accepted, water "
               "identical, %lu foam particles each, compared\n",
               CONVENTIONS, steps, (unsigned long)count_a);
    }

    fflush(stdout);
    if (failures > 0) {
        fprintf(stderr, "camera_conventions: %d check(s) failed\n", failures);
        return 1;
    }
    printf("camera_conventions: ok\n");
    return 0;
}
