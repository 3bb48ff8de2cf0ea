/*
 * dlopen_threads.c: load libspume.so at run time, run simulations on several threads at once,
 * unload it; 200 times.
 *
 * Each round dlopen()s the library, resolves the calls it uses with dlsym(), starts 3 threads
 * that each create a tiny simulation (a dam break of 288 particles seen by a camera; worker_count
 * 1, 2, 1, ...: some own a worker pool, some run on the caller's thread), step it 4 times, read
 * the water and foam back, provoke and read a per-thread create error, and destroy it; joins
 * them, and dlclose()s the library. Checks: every call succeeds, every simulation of every round
 * ends bit-identical (same scene and seed, any worker count), and no thread of the library is
 * left after the destroys (/proc/self/task), so dlclose is safe. The library is linked with
 * -z nodelete (see build.rs), so it stays mapped and the next dlopen finds it: valgrind then shows
 * no definite leak. Built without -lspume; a ctest-style test (exit 0 = pass).
 *
 * Library: argv[1], else $SPUME_LIBRARY, else SPUME_LIBRARY_PATH given at compile time.
 * Env: SPUME_DLOPEN_ROUNDS (default 200), SPUME_DLOPEN_THREADS (default 3),
 *      SPUME_DLOPEN_WORKERS=1 gives every simulation worker_count 1 (for Helgrind).
 */
#define _POSIX_C_SOURCE 200809L
#include "spume.h"

#include <dirent.h>
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifndef SPUME_LIBRARY_PATH
#define SPUME_LIBRARY_PATH "libspume.so"
#endif

#define MAX_THREADS 16

typedef struct {
    uint32_t (*abi_version)(void);
    const char *(*status_name)(SpumeStatus);
    size_t (*last_error)(const SpumeSim *, char *, size_t);
    SpumeStatus (*desc_init)(SpumeSimDesc *, uint32_t, size_t);
    SpumeStatus (*create)(const SpumeSimDesc *, SpumeSim **);
    void (*destroy)(SpumeSim *);
    SpumeStatus (*add_fluid_box)(SpumeSim *, const float *, const float *, const float *);
    SpumeStatus (*camera_init)(SpumeCameraDesc *, uint32_t, size_t);
    SpumeStatus (*look_at)(SpumeCameraDesc *, const float *, const float *, const float *, float,
                           float, float, uint32_t, uint32_t);
    SpumeStatus (*set_camera)(SpumeSim *, const SpumeCameraDesc *);
    SpumeStatus (*step)(SpumeSim *, float);
    SpumeStatus (*water_buffer)(const SpumeSim *, SpumeWaterBuffer *);
    SpumeStatus (*foam_buffer)(const SpumeSim *, SpumeFoamBuffer *);
} Api;

typedef struct {
    const Api *api;
    int index;
    int workers;
    uint64_t hash;
    size_t water, foam;
    char error[512];
} Job;

static void die(const char *what, const char *detail)
{
    fflush(stdout);
    fprintf(stderr, "dlopen_threads: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
    exit(1);
}

/* dlsym's object pointer to a function pointer without a cast ISO C forbids. */
static void resolve(void *lib, const char *name, void *fn_ptr, size_t size)
{
    void *sym = dlsym(lib, name);
    if (sym == NULL)
        die("dlsym failed", name);
    memcpy(fn_ptr, &sym, size);
}
#define RESOLVE(lib, field, name) resolve((lib), (name), &(field), sizeof(field))

static int env_int(const char *name, int fallback)
{
    const char *v = getenv(name);
    int n = v ? atoi(v) : fallback;
    return n > 0 ? n : fallback;
}

/* Threads of this process (Linux: the entries of /proc/self/task). */
static int thread_count(void)
{
    DIR *d = opendir("/proc/self/task");
    struct dirent *e;
    int n = 0;
    if (d == NULL)
        die("cannot list /proc/self/task", NULL);
    while ((e = readdir(d)) != NULL)
        if (e->d_name[0] != '.')
            n++;
    closedir(d);
    return n;
}

/* Threads of this process once joined threads are gone: a joined thread can stay listed in
   /proc/self/task for a moment after pthread_join returns (the kernel wakes the joiner before it
   releases the task), so wait up to 2 s for the count to drop; a thread never joined stays. */
static int settled_thread_count(int want)
{
    struct timespec ms = {0, 1000000};
    int i, n = thread_count();
    for (i = 0; i < 2000 && n != want; i++) {
        nanosleep(&ms, NULL);
        n = thread_count();
    }
    return n;
}

static uint64_t mix(uint64_t h, const void *data, size_t len)
{
    const unsigned char *p = data;
    size_t i;
    for (i = 0; i < len; i++)
        h = (h ^ p[i]) * 1099511628211ull; /* FNV-1a */
    return h;
}

static void *run(void *arg)
{
    Job *job = arg;
    const Api *api = job->api;
    const float lo[3] = {0, 0, 0}, hi[3] = {0.2f, 0.2f, 0.25f}, v0[3] = {0, 0, 0};
    const float eye[3] = {0.25f, 0.3f, 1.0f}, at[3] = {0.25f, 0.1f, 0.125f}, up[3] = {0, 1, 0};
    SpumeSimDesc desc;
    SpumeCameraDesc cam;
    SpumeSim *sim = NULL, *bad = NULL;
    SpumeWaterBuffer w;
    SpumeFoamBuffer f;
    SpumeStatus st;
    int i;

    job->error[0] = 0;
    api->desc_init(&desc, SPUME_ABI_VERSION, sizeof desc);
    desc.domain_max[0] = 0.5f;
    desc.domain_max[1] = 0.25f;
    desc.domain_max[2] = 0.25f;
    desc.cell_size = 1.0f / 16.0f;
    desc.worker_count = (uint32_t)job->workers;
    desc.seed = 11;
    if ((st = api->create(&desc, &sim)) != SPUME_OK) {
        api->last_error(NULL, job->error, sizeof job->error);
        return NULL;
    }
    api->camera_init(&cam, SPUME_ABI_VERSION, sizeof cam);
    if (api->look_at(&cam, eye, at, up, 0.9f, 0.05f, 10.0f, 64, 48) != SPUME_OK ||
        api->set_camera(sim, &cam) != SPUME_OK || api->add_fluid_box(sim, lo, hi, v0) != SPUME_OK)
        goto failed;
    for (i = 0; i < 4; i++)
        if (api->step(sim, 1.0f / 60.0f) != SPUME_OK)
            goto failed;
    if (api->water_buffer(sim, &w) != SPUME_OK || api->foam_buffer(sim, &f) != SPUME_OK)
        goto failed;
    job->water = w.count;
    job->foam = f.count;
    job->hash = mix(mix(1469598103934665603ull, w.positions, 3 * sizeof(float) * w.count),
                    w.velocities, 3 * sizeof(float) * w.count);
    api->destroy(sim);

    /* A refused create: its message is kept per thread (thread-local storage in the library). */
    desc.cell_size = -1.0f;
    if (api->create(&desc, &bad) != SPUME_ERR_INVALID_ARGUMENT || bad != NULL) {
        snprintf(job->error, sizeof job->error, "a negative cell_size was not refused");
        return NULL;
    }
    if (api->last_error(NULL, NULL, 0) < 2)
        snprintf(job->error, sizeof job->error, "no per-thread error message");
    return NULL;

failed:
    api->last_error(sim, job->error, sizeof job->error);
    if (job->error[0] == 0)
        snprintf(job->error, sizeof job->error, "a call failed without a message");
    api->destroy(sim);
    return NULL;
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : getenv("SPUME_LIBRARY");
    const int rounds = env_int("SPUME_DLOPEN_ROUNDS", 200);
    const int threads = env_int("SPUME_DLOPEN_THREADS", 3);
    const int serial = getenv("SPUME_DLOPEN_WORKERS") && atoi(getenv("SPUME_DLOPEN_WORKERS")) == 1;
    uint64_t first_hash = 0;
    int round, t;

    if (path == NULL || path[0] == 0)
        path = SPUME_LIBRARY_PATH;
    if (threads > MAX_THREADS)
        die("SPUME_DLOPEN_THREADS is above 16", NULL);
    printf("%s: %d rounds of dlopen, %d threads each creating, stepping and destroying a "
           "simulation, dlclose\n",
           path, rounds, threads);
    for (round = 0; round < rounds; round++) {
        Api api;
        Job jobs[MAX_THREADS];
        pthread_t tid[MAX_THREADS];
        void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
        if (lib == NULL)
            die("dlopen failed", dlerror());
        RESOLVE(lib, api.abi_version, "spume_abi_version");
        RESOLVE(lib, api.status_name, "spume_status_name");
        RESOLVE(lib, api.last_error, "spume_last_error");
        RESOLVE(lib, api.desc_init, "spume_sim_desc_init");
        RESOLVE(lib, api.create, "spume_sim_create");
        RESOLVE(lib, api.destroy, "spume_sim_destroy");
        RESOLVE(lib, api.add_fluid_box, "spume_sim_add_fluid_box");
        RESOLVE(lib, api.camera_init, "spume_camera_desc_init");
        RESOLVE(lib, api.look_at, "spume_camera_look_at");
        RESOLVE(lib, api.set_camera, "spume_sim_set_projection_matrix");
        RESOLVE(lib, api.step, "spume_sim_step");
        RESOLVE(lib, api.water_buffer, "spume_sim_get_water_buffer");
        RESOLVE(lib, api.foam_buffer, "spume_sim_get_foam_buffer");
        if (api.abi_version() != SPUME_ABI_VERSION)
            die("ABI version of the library and the header differ", NULL);

        for (t = 0; t < threads; t++) {
            jobs[t].api = &api;
            jobs[t].index = t;
            jobs[t].workers = serial ? 1 : 1 + t % 2;
            jobs[t].hash = 0;
            if (pthread_create(&tid[t], NULL, run, &jobs[t]) != 0)
                die("pthread_create failed", NULL);
        }
        for (t = 0; t < threads; t++)
            pthread_join(tid[t], NULL);
        for (t = 0; t < threads; t++) {
            if (jobs[t].error[0] != 0)
                die("a simulation thread failed", jobs[t].error);
            if (jobs[t].water == 0)
                die("a simulation has no water", NULL);
            if (round == 0 && t == 0)
                first_hash = jobs[t].hash;
            if (jobs[t].hash != first_hash)
                die("simulations of one scene and seed differ (threads, worker count or round)",
                    NULL);
        }
        if (round == 0)
            printf("round 1: %zu water particles, %zu foam, water hash %016llx in every thread\n",
                   jobs[0].water, jobs[0].foam, (unsigned long long)first_hash);

        if (settled_thread_count(1) != 1)
            die("threads are left after every simulation was destroyed (workers not joined)",
                NULL);
        if (dlclose(lib) != 0)
            die("dlclose failed", dlerror());
    }
    printf("ok  %d rounds: every simulation identical, no thread left before each dlclose\n",
           rounds);
    return 0;
}
