/*
 * checkpoint.c: save a simulation, load it into a new handle, step both: they stay identical.
 *
 * A dam break with a solid and a camera is stepped 20 times and saved (spume_sim_save); the
 * checkpoint is loaded (spume_sim_load) and both handles step 20 more: their water and foam must
 * be equal byte for byte. A truncated copy of the file and a missing file are refused, with no
 * handle made. A ctest-style test (exit 0 = pass). Env: SPUME_CHECKPOINT_DIR (default ".").
 */
#include "spume.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void check(const SpumeSim *sim, SpumeStatus status, const char *what)
{
    char message[512];
    if (status == SPUME_OK)
        return;
    spume_last_error(sim, message, sizeof message);
    fflush(stdout);
    fprintf(stderr, "checkpoint: %s failed: %s: %s\n", what, spume_status_name(status), message);
    exit(1);
}

static void require(int ok, const char *what)
{
    if (!ok) {
        fflush(stdout);
        fprintf(stderr, "checkpoint: check failed: %s\n", what);
        exit(1);
    }
}

static int same(const SpumeSim *a, const SpumeSim *b)
{
    SpumeWaterBuffer wa, wb;
    SpumeFoamBuffer fa, fb;
    check(a, spume_sim_get_water_buffer(a, &wa), "spume_sim_get_water_buffer");
    check(b, spume_sim_get_water_buffer(b, &wb), "spume_sim_get_water_buffer");
    check(a, spume_sim_get_foam_buffer(a, &fa), "spume_sim_get_foam_buffer");
    check(b, spume_sim_get_foam_buffer(b, &fb), "spume_sim_get_foam_buffer");
    return wa.count == wb.count && fa.count == fb.count &&
           memcmp(wa.positions, wb.positions, 12 * wa.count) == 0 &&
           memcmp(wa.velocities, wb.velocities, 12 * wa.count) == 0 &&
           memcmp(wa.ids, wb.ids, 8 * wa.count) == 0 &&
           (fa.count == 0 || (memcmp(fa.positions, fb.positions, 12 * fa.count) == 0 &&
                              memcmp(fa.velocities, fb.velocities, 12 * fa.count) == 0));
}

int main(void)
{
    const char *dir = getenv("SPUME_CHECKPOINT_DIR") ? getenv("SPUME_CHECKPOINT_DIR") : ".";
    const float lo[3] = {0, 0, 0}, hi[3] = {0.35f, 0.3f, 0.25f}, v0[3] = {0, 0, 0};
    const float c[3] = {0.7f, 0.05f, 0.125f};
    const float eye[3] = {0.5f, 0.6f, 1.6f}, at[3] = {0.5f, 0.15f, 0.125f}, up[3] = {0, 1, 0};
    char path[1024], cut[1100], message[512];
    SpumeSimDesc desc;
    SpumeCameraDesc cam;
    SpumeSim *sim = NULL, *back = NULL;
    SpumeStats st;
    FILE *in, *out;
    char *bytes;
    long size;
    int i;

    snprintf(path, sizeof path, "%s/checkpoint_example.spumeckp", dir);
    snprintf(cut, sizeof cut, "%s.cut", path);
    SPUME_SIM_DESC_INIT(&desc);
    desc.domain_max[0] = 1.0f;
    desc.domain_max[1] = 0.5f;
    desc.domain_max[2] = 0.25f;
    desc.cell_size = 1.0f / 24.0f;
    desc.worker_count = 2;
    check(NULL, spume_sim_create(&desc, &sim), "spume_sim_create");
    check(sim, spume_sim_add_fluid_box(sim, lo, hi, v0), "spume_sim_add_fluid_box");
    check(sim, spume_sim_add_solid_sphere(sim, c, 0.05f, NULL), "spume_sim_add_solid_sphere");
    SPUME_CAMERA_DESC_INIT(&cam);
    check(NULL, spume_camera_look_at(&cam, eye, at, up, 0.9f, 0.05f, 10.0f, 160, 120),
          "spume_camera_look_at");
    check(sim, spume_sim_set_projection_matrix(sim, &cam), "spume_sim_set_projection_matrix");
    for (i = 0; i < 20; i++)
        check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step");

    check(sim, spume_sim_save(sim, path), "spume_sim_save");
    check(NULL, spume_sim_load(path, &back), "spume_sim_load");
    require(same(sim, back), "the loaded simulation equals the saved one");
    SPUME_STATS_INIT(&st);
    check(back, spume_sim_get_stats(back, &st), "spume_sim_get_stats");
    require(st.step == 20, "the loaded simulation is at step 20");
    for (i = 0; i < 20; i++) {
        check(sim, spume_sim_step(sim, 1.0f / 60.0f), "spume_sim_step");
        check(back, spume_sim_step(back, 1.0f / 60.0f), "spume_sim_step (loaded)");
    }
    require(same(sim, back), "after 20 more steps both are identical");
    printf("ok  saved at step 20, loaded, 20 more steps: water and foam identical\n");

    /* A truncated file and a missing one: refused, no handle. */
    in = fopen(path, "rb");
    require(in != NULL, "open the checkpoint");
    fseek(in, 0, SEEK_END);
    size = ftell(in);
    fseek(in, 0, SEEK_SET);
    bytes = malloc((size_t)size);
    require(bytes && fread(bytes, 1, (size_t)size, in) == (size_t)size, "read the checkpoint");
    fclose(in);
    out = fopen(cut, "wb");
    require(out && fwrite(bytes, 1, (size_t)size / 2, out) == (size_t)size / 2, "write a half");
    fclose(out);
    free(bytes);
    spume_sim_destroy(back);
    back = (SpumeSim *)1;
    require(spume_sim_load(cut, &back) == SPUME_ERR_INVALID_ARGUMENT && back == NULL,
            "a truncated checkpoint is refused");
    spume_last_error(NULL, message, sizeof message);
    printf("ok  truncated: %s\n", message);
    require(strstr(message, "truncated") != NULL, "the message says truncated");
    require(spume_sim_load("no/such/checkpoint", &back) == SPUME_ERR_IO && back == NULL,
            "a missing file is SPUME_ERR_IO");
    require(spume_sim_load(NULL, &back) == SPUME_ERR_NULL_ARGUMENT, "NULL path");
    require(spume_sim_save(sim, NULL) == SPUME_ERR_NULL_ARGUMENT, "NULL path on save");
    remove(path);
    remove(cut);
    spume_sim_destroy(sim);
    printf("ok  broken and missing files refused\n");
    return 0;
}
