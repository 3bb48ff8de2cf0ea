// Test of bindings/cpp/spume.hpp: a small dam break with every scene call, the camera, and bad
// input that must throw spume::Error with the right status and leave the simulation stepping.
// Exits 0 on success; otherwise prints what failed and exits 1.
//
//   c++ -std=c++17 -Wall -Wextra -Werror -pedantic -I include -I bindings/cpp
//       bindings/cpp/test_spume.cpp target/debug/libspume.so -Wl,-rpath,DIR
// where DIR holds libspume.so.0 (the library's SONAME; cargo only writes libspume.so).
// tests/bindings.rs does exactly this.
#include "spume.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

namespace {

int failures = 0;

void expect(bool ok, const std::string& what) {
    if (!ok) {
        std::fprintf(stderr, "FAIL: %s\n", what.c_str());
        ++failures;
    }
}

// Runs f, which must throw spume::Error with the given status and a non-empty message.
template <class F>
void expect_error(SpumeStatus want, const std::string& what, F&& f) {
    try {
        f();
        expect(false, what + ": no spume::Error thrown");
    } catch (const spume::Error& e) {
        expect(e.status() == want, what + ": status " + e.status_name() + ", wanted " +
                                       spume::status_name(want));
        expect(!e.message().empty(), what + ": empty message");
        expect(std::string(e.what()).find(e.message()) != std::string::npos,
               what + ": what() does not hold the message");
        std::printf("  ok, threw %s: %s\n", e.status_name(), e.message().c_str());
    }
}

bool near(float a, float b, float tol) { return std::fabs(a - b) <= tol; }

std::string vec_str(const spume::Vec3& v) {
    return "(" + std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " + std::to_string(v[2]) +
           ")";
}

// Host-fed water: a lattice moved by an analytic wave (Eq. 17), handed over every step.
struct Lattice {
    static constexpr int nx = 24, ny = 5, nz = 12;  // 1440 particles, about 2 per 1/24 m cell
    static constexpr float l = 0.5f, h = 0.1f, w = 0.25f;
    std::vector<spume::Vec3> x, v;
    std::vector<std::uint64_t> ids;
    Lattice() : x(nx * ny * nz), v(nx * ny * nz), ids(nx * ny * nz) {
        for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = 5000 + 3 * i;  // any unique ids
    }
    // The wave at time t; amplitude 0 and drift 0 is still water.
    void at(float t, float drift = 0.5f, float amplitude = 0.035f) {
        const float tau = 6.2831853f, k = tau / 0.25f, om = tau * 1.5f;
        std::size_t i = 0;
        for (int iz = 0; iz < nz; ++iz)
            for (int iy = 0; iy < ny; ++iy)
                for (int ix = 0; ix < nx; ++ix, ++i) {
                    const float x0 = (ix + 0.5f) / nx * l, s = (iy + 0.5f) / ny,
                                z0 = (iz + 0.5f) / nz * w;
                    const float px = std::fmod(x0 + drift * t, l);
                    const float ph = k * px + std::sin(tau * z0 / w);
                    const float eta = amplitude * std::sin(ph) * std::cos(om * t);
                    const float deta = amplitude * (k * drift * std::cos(ph) * std::cos(om * t) -
                                                    om * std::sin(ph) * std::sin(om * t));
                    x[i] = {px, s * (h + eta), z0};
                    v[i] = {drift, s * deta, 0.0f};
                }
    }
};

void host_water() {
    std::printf("host water:\n");
    spume::SimDesc desc;
    expect(desc->water_source == SPUME_WATER_SOURCE_SIMULATED, "spume's own water by default");
    desc.domain({0, 0, 0}, {Lattice::l, 2 * Lattice::h, Lattice::w})
        .cell_size(1.0f / 24.0f)
        .worker_count(2)
        .max_water_particles(Lattice::nx * Lattice::ny * Lattice::nz)
        .host_water();
    expect(desc->water_source == SPUME_WATER_SOURCE_HOST, "host_water() sets water_source");
    spume::Simulation sim(desc);
    sim.set_camera(spume::Camera::look_at({0.25f, 0.35f, 0.75f}, {0.25f, 0.05f, 0.125f},
                                          {0, 1, 0}, 1.0f, 0.05f, 10.0f, 320, 240));
    Lattice lat;
    const std::size_t n = lat.x.size();

    expect_error(SPUME_ERR_INVALID_ARGUMENT, "step before any water",
                 [&] { sim.step(1.0f / 60.0f); });
    expect(sim.last_error().find("no water yet") != std::string::npos,
           "the message says there is no water yet: " + sim.last_error());
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "add_fluid_box on host water",
                 [&] { sim.add_fluid_box({0, 0, 0}, {0.1f, 0.1f, 0.1f}); });
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "add_solid_sphere on host water",
                 [&] { sim.add_solid_sphere({0.1f, 0.1f, 0.1f}, 0.05f); });

    std::size_t foam = 0;
    for (int step = 1; step <= 30; ++step) {
        lat.at(step / 60.0f);
        if (step % 2) {
            sim.set_water_particles(lat.x, lat.v, lat.ids);  // vectors
        } else {
            sim.set_water_particles(n, lat.x[0].data(), lat.v[0].data(), lat.ids.data());
        }
        sim.step(1.0f / 60.0f);
        expect(sim.water().count() == n, "the water is the host's particles");
        foam = sim.foam().count();
    }
    std::printf("  30 steps on the wave: %zu foam particles\n", foam);
    expect(foam > 0, "foam appears on the host's wave");

    // Bad frames: refused, the last good water stays (the next step holds it still).
    const spume::WaterView before = sim.water();
    const std::uint64_t gen = before.generation();
    const std::vector<float> kept(before.positions(), before.positions() + 3 * n);
    std::vector<spume::Vec3> bad(lat.x.begin(), lat.x.begin() + n / 2);
    std::vector<spume::Vec3> bad_v(lat.v.begin(), lat.v.begin() + n / 2);
    std::vector<std::uint64_t> bad_ids(lat.ids.begin(), lat.ids.begin() + n / 2);
    bad[9][0] = std::nanf("");
    try {
        sim.set_water_particles(bad, bad_v, bad_ids);
        expect(false, "a NaN position is refused");
    } catch (const spume::Error& e) {
        expect(e.status() == SPUME_ERR_INVALID_ARGUMENT, "NaN: SPUME_ERR_INVALID_ARGUMENT");
        expect(e.message().find("water particle 9") != std::string::npos,
               "the message names particle 9: " + e.message());
        std::printf("  ok, NaN refused: %s\n", e.message().c_str());
    }
    bad[9] = lat.x[9];
    bad[4][1] = 5.0f;  // above the domain
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "position outside the domain",
                 [&] { sim.set_water_particles(bad, bad_v, bad_ids); });
    bad[4] = lat.x[4];
    bad_ids[6] = bad_ids[2];
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "repeated id",
                 [&] { sim.set_water_particles(bad, bad_v, bad_ids); });
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "fewer velocities than positions (wrapper check)",
                 [&] { sim.set_water_particles(lat.x, bad_v); });
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "negative particle radius", [&] {
        sim.set_water_particles(lat.x, lat.v, {}, {}, -1.0f);
    });
    {
        std::vector<spume::Vec3> more = lat.x, more_v = lat.v;
        more.push_back({0.1f, 0.05f, 0.1f});
        more_v.push_back({0, 0, 0});
        expect_error(SPUME_ERR_CAPACITY_EXCEEDED, "one particle over max_water_particles",
                     [&] { sim.set_water_particles(more, more_v); });
    }
    const spume::WaterView same = sim.water();
    expect(same.generation() == gen, "refused frames leave the generation alone");
    sim.step(1.0f / 60.0f);
    const spume::WaterView after = sim.water();
    expect(after.count() == n, "after refused frames the step holds the last good water's count");
    expect(std::vector<float>(after.positions(), after.positions() + 3 * after.count()) == kept,
           "and its positions");

    // Forces given (here: none beyond gravity) and a radius given are accepted.
    lat.at(31 / 60.0f);
    const std::vector<spume::Vec3> no_force(n, spume::Vec3{0, 0, 0});
    sim.set_water_particles(lat.x, lat.v, lat.ids, no_force, 0.01f);
    sim.step(1.0f / 60.0f);

    // Still water makes no foam: the control.
    spume::Simulation still(desc);
    still.set_camera(spume::Camera::look_at({0.25f, 0.35f, 0.75f}, {0.25f, 0.05f, 0.125f},
                                            {0, 1, 0}, 1.0f, 0.05f, 10.0f, 320, 240));
    std::size_t still_foam = 0;
    for (int step = 1; step <= 10; ++step) {
        lat.at(step / 60.0f, 0.0f, 0.0f);
        still.set_water_particles(lat.x, lat.v, lat.ids);
        still.step(1.0f / 60.0f);
        still_foam += still.foam().count();
    }
    expect(still_foam == 0, "still water makes no foam, got " + std::to_string(still_foam));

    // A simulation with its own water refuses the host's particles.
    spume::SimDesc own_desc;
    own_desc.domain({0, 0, 0}, {0.5f, 0.25f, 0.25f}).cell_size(1.0f / 8.0f).worker_count(1);
    spume::Simulation own(own_desc);
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "set_water_particles on simulated water",
                 [&] { own.set_water_particles(lat.x, lat.v, lat.ids); });
    expect(own.last_error().find("runs its own water") != std::string::npos,
           "the message says it runs its own water");
}

// Checkpoints: save, load into a new handle, both step on identically; a bad file throws.
void checkpoint(const spume::SimDesc& desc) {
    std::printf("checkpoints:\n");
    const char* tmp = std::getenv("SPUME_TEST_TMPDIR");
    const std::string dir = tmp ? tmp : std::filesystem::temp_directory_path().string();
    std::filesystem::create_directories(dir);
    const std::string path = dir + "/cpp_checkpoint.spumeckp";
    spume::Simulation a(desc);
    a.add_fluid_box({0, 0, 0}, {0.2f, 0.3f, 0.5f});
    a.add_solid_sphere({0.35f, 0.05f, 0.25f}, 0.05f);
    for (int i = 0; i < 10; ++i) a.step(1.0f / 60.0f);
    a.save(path);
    spume::Simulation b = spume::Simulation::load(path);
    expect(b.stats().step == 10, "the loaded simulation is at step 10");
    for (int i = 0; i < 10; ++i) {
        a.step(1.0f / 60.0f);
        b.step(1.0f / 60.0f);
    }
    const spume::WaterView wa = a.water(), wb = b.water();
    expect(wa.count() == wb.count() && wa.count() > 0 &&
               std::memcmp(wa.positions(), wb.positions(), 12 * wa.count()) == 0,
           "the loaded simulation steps on bit for bit");
    {
        std::ofstream cut(path, std::ios::binary | std::ios::trunc);
        cut << "SPUMECKP";
    }
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "a cut checkpoint",
                 [&] { spume::Simulation::load(path); });
    expect_error(SPUME_ERR_IO, "a missing checkpoint",
                 [&] { spume::Simulation::load(dir + "/no-such.spumeckp"); });
    std::remove(path.c_str());
}

void run() {
    static_assert(!std::is_copy_constructible<spume::Simulation>::value, "move-only");
    static_assert(std::is_nothrow_move_constructible<spume::Simulation>::value, "movable");
    static_assert(std::is_base_of<std::runtime_error, spume::Error>::value, "Error type");

    std::printf("spume %s, ABI %u\n", spume::version(), spume::abi_version());
    expect(spume::abi_version() == SPUME_ABI_VERSION, "library ABI version matches the header");

    // A bad description throws from the constructor, with the thread's message.
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "negative cell size", [] {
        spume::SimDesc bad;
        bad.cell_size(-1.0f);
        spume::Simulation s(bad);
    });

    spume::SimDesc desc;
    desc.domain({0, 0, 0}, {0.5f, 0.5f, 0.5f}).cell_size(1.0f / 32.0f).worker_count(2).seed(7);
    expect(desc->max_dt > 0.0f && desc->particles_per_cell == 8, "SimDesc has the defaults");

    std::vector<std::string> log;
    spume::Simulation sim(desc, [&log](std::uint32_t level, const char* msg) {
        log.push_back(std::to_string(level) + " " + msg);
    });
    expect(static_cast<bool>(sim), "simulation created");

    // Dam break: a column in the corner.
    sim.add_fluid_box({0, 0, 0}, {0.2f, 0.3f, 0.5f});
    const std::size_t seeded = sim.water().count();
    // 0.2 x 0.3 x 0.5 m at 8 particles per (1/32 m)^3 cell: about 7864.
    expect(seeded > 6000 && seeded < 9000, "dam break seeded " + std::to_string(seeded));

    // Every scene call once.
    const SpumeSolidId sphere = sim.add_solid_sphere({0.35f, 0.1f, 0.25f}, 0.05f);
    // A transform is where the solid is at the end of the next step: move it a little (0.3 m/s).
    const SpumeSolidId box = sim.add_solid_box({0.40f, 0.0f, 0.15f}, {0.44f, 0.08f, 0.35f});
    sim.set_solid_transform(box, spume::translation({0.0f, 0.0f, 0.005f}));
    // A tetrahedron, outward-facing triangles.
    const std::vector<spume::Vec3> verts = {
        {0.30f, 0.30f, 0.10f}, {0.40f, 0.30f, 0.10f}, {0.30f, 0.40f, 0.10f}, {0.30f, 0.30f, 0.20f}};
    const std::vector<std::uint32_t> tris = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    const SpumeSolidId mesh = sim.add_solid_mesh(verts, tris);
    expect(sphere != 0 && box != 0 && mesh != 0 && sphere != box && box != mesh, "solid ids");
    sim.remove_solid(mesh);

    spume::EmitterDesc em;
    em.sphere(0.03f).velocity({0, -0.5f, 0}).rate(0.002f).transform(spume::translation({0.1f, 0.4f, 0.25f}));
    const SpumeEmitterId emitter = sim.add_emitter(em);
    sim.set_emitter_transform(emitter, spume::translation({0.12f, 0.4f, 0.25f}));
    sim.set_emitter_enabled(emitter, false);
    sim.set_emitter_enabled(emitter, true);

    const SpumeKillRegionId kill = sim.add_kill_box({0.45f, 0.45f, 0.45f}, {0.5f, 0.5f, 0.5f});
    spume::ForceFieldDesc ff;
    ff.vortex({0.25f, 0.0f, 0.25f}, {0, 1, 0}, 0.2f, 0.5f).ramp(0.0f, 0.1f);
    const SpumeForceFieldId field = sim.add_force_field(ff);
    ff.attractor({0.25f, 0.25f, 0.25f}, 0.1f, 0.1f);
    sim.set_force_field(field, ff);
    sim.set_gravity({0.0f, -9.81f, 0.0f});

    // Camera: look at the domain centre from +z.
    const spume::Vec3 centre = {0.25f, 0.25f, 0.25f};
    const spume::Camera cam =
        spume::Camera::look_at({0.25f, 0.25f, 1.5f}, centre, {0, 1, 0}, 1.0f, 0.1f, 10.0f, 640, 480);
    const spume::Vec3 px = cam.project(centre);
    expect(near(px[0], 320.0f, 0.01f) && near(px[1], 240.0f, 0.01f) && near(px[2], 1.25f, 1e-4f),
           "centre projects to the viewport centre at 1.25 m: " + vec_str(px));
    const spume::Vec3 corner = {0.5f, 0.5f, 0.5f};
    const spume::Vec3 back = cam.unproject(cam.project(corner));
    expect(near(back[0], corner[0], 1e-4f) && near(back[1], corner[1], 1e-4f) &&
               near(back[2], corner[2], 1e-4f),
           "unproject(project(p)) == p: " + vec_str(back));
    expect(cam.project({0.5f, 0.4f, 0.5f})[1] < px[1], "higher points are nearer the top row");
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "project a point behind the camera",
                 [&] { cam.project({0.25f, 0.25f, 3.0f}); });
    sim.set_camera(cam);

    // 20 steps.
    std::uint64_t gen = sim.water().generation();
    for (int i = 0; i < 20; ++i) {
        sim.step(1.0f / 60.0f);
        const spume::WaterView w = sim.water();
        expect(w.generation() != gen, "generation changes at step " + std::to_string(i));
        gen = w.generation();
    }
    sim.remove_emitter(emitter);
    sim.remove_kill_region(kill);
    sim.remove_force_field(field);
    sim.remove_solid(sphere);

    const SpumeStats st = sim.stats();
    const spume::WaterView w = sim.water();
    std::printf("after 20 steps: %zu particles, t = %.4f s, %u substeps, %u PCG iterations, "
                "residual %.1e, max speed %.3f m/s, %.2f ms\n",
                w.count(), st.time, st.substeps, st.pressure_iterations, st.pressure_residual,
                st.max_speed, st.ms_total);
    expect(st.struct_size == sizeof(SpumeStats), "stats.struct_size");
    expect(st.step == 20, "stats.step == 20, got " + std::to_string(st.step));
    expect(std::fabs(st.time - 20.0 / 60.0) < 1e-4, "stats.time == 20/60 s");
    expect(st.water_count == w.count(), "stats.water_count == water().count()");
    expect(w.count() > seeded / 2 && w.count() < 2 * seeded, "water count stays plausible");
    expect(st.substeps >= 1 && st.pressure_converged == 1, "substeps and pressure convergence");
    expect(st.max_speed > 0.1f && st.max_speed < 10.0f, "the column is falling");
    expect(w.positions() != nullptr && w.velocities() != nullptr && w.ids() != nullptr,
           "water pointers");
    bool inside = true;
    for (std::size_t i = 0; i < w.count(); ++i) {
        for (std::size_t a = 0; a < 3; ++a) {
            const float x = w.positions()[3 * i + a];
            inside = inside && std::isfinite(x) && x >= -1e-4f && x <= 0.5f + 1e-4f;
        }
    }
    expect(inside, "every particle inside the domain");
    expect(w.position(0)[0] == w.positions()[0] && w.id(0) == w.ids()[0], "element accessors");
    try {
        (void)w.position(w.count());
        expect(false, "position(count) should throw std::out_of_range");
    } catch (const std::out_of_range&) {
    }

    const spume::FoamView foam = sim.foam();
    expect(foam.generation() == w.generation(), "foam and water generation agree");
    expect(st.foam_count == foam.count(), "stats.foam_count == foam().count()");
    const std::vector<SpumeFoamParticle> copied = sim.copy_foam();
    expect(copied.size() == foam.count(), "copy_foam size == foam().count()");
    bool same = true;
    for (std::size_t i = 0; i < copied.size() && i < foam.count(); ++i) {
        same = same && copied[i].id == foam.ids()[i] && copied[i].kind == foam.kinds()[i] &&
               copied[i].position[0] == foam.positions()[3 * i] &&
               copied[i].lifetime == foam.lifetimes()[i];
    }
    expect(same, "copy_foam holds the foam view's particles");
    std::printf("foam: %zu particles\n", foam.count());

    const spume::ScreenMap depth = sim.screen_map(SPUME_SCREEN_MAP_DEPTH);
    std::size_t seen_water = 0;
    for (float d : depth.data) seen_water += std::isfinite(d) ? 1 : 0;
    std::printf("depth map: %u x %u nodes at %.1f px, %zu see water\n", depth.info.width,
                depth.info.height, depth.info.spacing, seen_water);
    expect(depth.info.width > 0 && depth.info.height > 0 &&
               depth.data.size() == std::size_t(depth.info.width) * depth.info.height,
           "depth map size");
    expect(seen_water > 0 && seen_water < depth.data.size(), "the depth map sees water and air");
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "unknown screen map kind",
                 [&] { sim.screen_map(99); });

    // Bad input: the right status, nothing changed, and the simulation keeps stepping.
    const std::size_t before = w.count();
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "step(-1)", [&] { sim.step(-1.0f); });
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "step(NaN)", [&] { sim.step(std::nanf("")); });
    expect(sim.stats().step == 20, "a rejected step does not step");
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "inverted fluid box",
                 [&] { sim.add_fluid_box({0.3f, 0.3f, 0.3f}, {0.1f, 0.1f, 0.1f}); });
    expect_error(SPUME_ERR_INVALID_ARGUMENT, "inverted solid box",
                 [&] { sim.add_solid_box({0.3f, 0.3f, 0.3f}, {0.1f, 0.1f, 0.1f}); });
    expect(sim.water().count() == before, "a rejected fluid box adds nothing");
    expect(sim.water().generation() == gen, "rejected calls leave the generation alone");
    expect_error(SPUME_ERR_NOT_FOUND, "unknown solid id", [&] { sim.remove_solid(9999); });
    expect_error(SPUME_ERR_NOT_FOUND, "transform of an unknown solid",
                 [&] { sim.set_solid_transform(9999, spume::identity()); });
    expect_error(SPUME_ERR_NOT_FOUND, "unknown emitter id", [&] { sim.remove_emitter(emitter); });
    {
        spume::Mat4 scaled = spume::identity();
        scaled[0] = 2.0f;
        expect_error(SPUME_ERR_INVALID_ARGUMENT, "scaled solid transform",
                     [&] { sim.set_solid_transform(box, scaled); });
        expect_error(SPUME_ERR_INVALID_ARGUMENT, "unknown matrix layout",
                     [&] { sim.set_solid_transform(box, spume::identity(), 7); });
    }
    expect(sim.last_error().find("layout") != std::string::npos, "last_error() is the last message");
    bool logged_error = false;
    for (const std::string& line : log) {
        logged_error = logged_error || line.rfind(std::to_string(SPUME_LOG_ERROR) + " ", 0) == 0;
    }
    expect(logged_error, "errors reach the log callback");

    sim.step(1.0f / 60.0f);
    expect(sim.stats().step == 21, "the simulation steps after the errors");
    expect(sim.water().generation() != gen, "and the generation moves on");

    // Moves: the moved-from object is empty and its calls throw SPUME_ERR_NULL_ARGUMENT.
    spume::Simulation moved(std::move(sim));
    expect(!sim && static_cast<bool>(moved), "move leaves the source empty");
    moved.step(1.0f / 60.0f);
    expect(moved.stats().step == 22, "the moved-to simulation steps (and still logs)");
    expect_error(SPUME_ERR_NULL_ARGUMENT, "step on a moved-from simulation",
                 [&] { sim.step(1.0f / 60.0f); });
    spume::Simulation other(desc);
    expect_error(SPUME_ERR_NOT_FOUND, "screen map before a step with a camera",
                 [&] { other.screen_map(SPUME_SCREEN_MAP_DEPTH); });
    other = std::move(moved);
    expect(other.stats().step == 22, "move assignment");

    host_water();
    checkpoint(desc);

    // Scene files: the preset copies in scenes/ load; a missing file throws with its name.
    const char* root = std::getenv("SPUME_SOURCE_DIR");
    if (root) {
        spume::Simulation scene = spume::Simulation::from_scene_file(
            std::string(root) + "/scenes/dam-break.toml", "tiny");
        scene.step(1.0f / 60.0f);
        expect(scene.stats().step == 1, "a simulation made from a scene file steps");
    }
    try {
        spume::Simulation::from_scene_file("/nonexistent/scene.toml");
        expect(false, "a missing scene file throws");
    } catch (const spume::Error& e) {
        expect(std::string(e.what()).find("/nonexistent/scene.toml") != std::string::npos,
               "the error names the file");
    }
}

}  // namespace

int main() {
    try {
        run();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "FAIL: unexpected exception: %s\n", e.what());
        return 1;
    }
    if (failures != 0) {
        std::fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    std::printf("all C++ binding checks passed\n");
    return 0;
}
