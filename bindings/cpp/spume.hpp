// spume.hpp: header-only C++17 wrapper of the spume C API (include/spume.h).
//
// Add both include/ and bindings/cpp/ to the include path and link against libspume.so.
// Every call that fails throws spume::Error (status + the library's message); a rejected call
// leaves the simulation as it was, so it can be caught and the simulation used further.
// Views (WaterView, FoamView) borrow the library's memory: they are valid until the next call that
// mutates the simulation (anything non-const on Simulation); do not keep them across such calls.
#ifndef SPUME_HPP
#define SPUME_HPP

#include "spume.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace spume {

/// A 3-vector (x, y, z), metres or m/s as the call says.
using Vec3 = std::array<float, 3>;
/// A 4x4 matrix as 16 floats in a SPUME_MATRIX_LAYOUT_* layout.
using Mat4 = std::array<float, 16>;

static_assert(sizeof(Vec3) == 3 * sizeof(float), "std::array<float, 3> must be tightly packed");
static_assert(sizeof(Mat4) == 16 * sizeof(float), "std::array<float, 16> must be tightly packed");

/// The identity matrix (the same in both layouts).
inline constexpr Mat4 identity() noexcept {
    return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
}

/// A rigid translation matrix in SPUME_MATRIX_LAYOUT_DEFAULT (translation at 12..14).
inline constexpr Mat4 translation(const Vec3& t) noexcept {
    return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, t[0], t[1], t[2], 1};
}

/// The static name of a status, e.g. "SPUME_ERR_NOT_FOUND".
inline const char* status_name(SpumeStatus status) noexcept { return spume_status_name(status); }

/// The library version string, e.g. "0.1.0".
inline const char* version() noexcept { return spume_version_string(); }

/// The library's ABI version (compare with SPUME_ABI_VERSION).
inline std::uint32_t abi_version() noexcept { return spume_abi_version(); }

/// The last error message of sim (nullptr: this thread's last handle-less error).
inline std::string last_error(const SpumeSim* sim) {
    const std::size_t need = spume_last_error(sim, nullptr, 0);
    if (need <= 1) return std::string();
    std::string buf(need, '\0');
    const std::size_t got = spume_last_error(sim, &buf[0], buf.size());
    buf.resize((got < need ? got : need) - 1);  // drop the NUL
    return buf;
}

/// A failed call: the SpumeStatus and the library's message (what() is "NAME: message").
class Error : public std::runtime_error {
public:
    /// Builds an error from a status and a message.
    Error(SpumeStatus status, const std::string& message)
        : std::runtime_error(std::string(spume_status_name(status)) + ": " + message),
          status_(status),
          message_(message) {}
    /// The SPUME_ERR_* code.
    SpumeStatus status() const noexcept { return status_; }
    /// The static name of the status.
    const char* status_name() const noexcept { return spume_status_name(status_); }
    /// The library's message alone.
    const std::string& message() const noexcept { return message_; }

private:
    SpumeStatus status_;
    std::string message_;
};

namespace detail {
/// Throws spume::Error for a non-OK status, with sim's (or the thread's) last message.
inline void check(SpumeStatus status, const SpumeSim* sim) {
    if (status != SPUME_OK) {
        // A NULL handle records its error on the thread, like the handle-less calls.
        throw Error(status, last_error(sim));
    }
}
}  // namespace detail

/// A simulation description: SpumeSimDesc filled with SPUME_SIM_DESC_INIT; change raw or chain.
class SimDesc {
public:
    /// The defaults of the library (throws on an ABI mismatch).
    SimDesc() : raw{} { detail::check(SPUME_SIM_DESC_INIT(&raw), nullptr); }
    /// The C struct itself (every field is settable; keep struct_size and abi_version).
    SpumeSimDesc raw;
    /// Direct field access, e.g. desc->max_dt = 0.05f.
    SpumeSimDesc* operator->() noexcept { return &raw; }
    /// Direct read-only field access.
    const SpumeSimDesc* operator->() const noexcept { return &raw; }
    /// Sets the simulated box (m).
    SimDesc& domain(const Vec3& min, const Vec3& max) noexcept {
        copy3(raw.domain_min, min);
        copy3(raw.domain_max, max);
        return *this;
    }
    /// Sets the grid cell size (m).
    SimDesc& cell_size(float h) noexcept { raw.cell_size = h; return *this; }
    /// Sets gravity (m/s^2).
    SimDesc& gravity(const Vec3& g) noexcept { copy3(raw.gravity, g); return *this; }
    /// Sets the worker thread count (0 = one per core, 1 = the caller's thread only).
    SimDesc& worker_count(std::uint32_t n) noexcept { raw.worker_count = n; return *this; }
    /// Sets the random seed.
    SimDesc& seed(std::uint64_t s) noexcept { raw.seed = s; return *this; }
    /// Sets the water particle budget.
    SimDesc& max_water_particles(std::uint32_t n) noexcept { raw.max_water_particles = n; return *this; }
    /// Sets the largest dt step() accepts (s).
    SimDesc& max_dt(float dt) noexcept { raw.max_dt = dt; return *this; }
    /// Sets the most substeps per step.
    SimDesc& max_substeps(std::uint32_t n) noexcept { raw.max_substeps = n; return *this; }
    /// Sets the velocity transfer (SPUME_TRANSFER_*).
    SimDesc& transfer(std::uint32_t t) noexcept { raw.transfer = t; return *this; }
    /// Sets where the water comes from: SPUME_WATER_SOURCE_SIMULATED (spume's FLIP, the default)
    /// or SPUME_WATER_SOURCE_HOST (yours, handed over with Simulation::set_water_particles before
    /// each step; the scene calls are then refused).
    SimDesc& water_source(std::uint32_t source) noexcept {
        raw.water_source = source;
        return *this;
    }
    /// Sets the pressure preconditioner (SPUME_PRESSURE_PRECONDITIONER_*; default multigrid).
    SimDesc& pressure_preconditioner(std::uint32_t p) noexcept {
        raw.pressure_preconditioner = p;
        return *this;
    }
    /// The host's water: water_source(SPUME_WATER_SOURCE_HOST).
    SimDesc& host_water() noexcept { return water_source(SPUME_WATER_SOURCE_HOST); }

private:
    static void copy3(float* dst, const Vec3& v) noexcept {
        dst[0] = v[0];
        dst[1] = v[1];
        dst[2] = v[2];
    }
};

/// An emitter description: SpumeEmitterDesc filled with SPUME_EMITTER_DESC_INIT.
class EmitterDesc {
public:
    /// The defaults (a 5 cm sphere at the origin, rate 0, enabled).
    EmitterDesc() : raw{} { detail::check(SPUME_EMITTER_DESC_INIT(&raw), nullptr); }
    /// The C struct itself.
    SpumeEmitterDesc raw;
    /// Direct field access.
    SpumeEmitterDesc* operator->() noexcept { return &raw; }
    /// Direct read-only field access.
    const SpumeEmitterDesc* operator->() const noexcept { return &raw; }
    /// A box emitter with these half extents (m).
    EmitterDesc& box(const Vec3& half_extents) noexcept {
        raw.shape = SPUME_EMITTER_SHAPE_BOX;
        for (std::size_t i = 0; i < 3; ++i) raw.half_extents[i] = half_extents[i];
        return *this;
    }
    /// A sphere emitter of this radius (m).
    EmitterDesc& sphere(float radius) noexcept {
        raw.shape = SPUME_EMITTER_SHAPE_SPHERE;
        raw.radius = radius;
        return *this;
    }
    /// A cylinder emitter along local y (m).
    EmitterDesc& cylinder(float radius, float half_height) noexcept {
        raw.shape = SPUME_EMITTER_SHAPE_CYLINDER;
        raw.radius = radius;
        raw.half_height = half_height;
        return *this;
    }
    /// Sets the world-from-local rigid transform.
    EmitterDesc& transform(const Mat4& m, std::uint32_t layout = SPUME_MATRIX_LAYOUT_DEFAULT) noexcept {
        for (std::size_t i = 0; i < 16; ++i) raw.transform[i] = m[i];
        raw.matrix_layout = layout;
        return *this;
    }
    /// Sets the velocity of the emitted water in the emitter's frame (m/s).
    EmitterDesc& velocity(const Vec3& v) noexcept {
        for (std::size_t i = 0; i < 3; ++i) raw.velocity[i] = v[i];
        return *this;
    }
    /// Sets the water volume per second (m^3/s).
    EmitterDesc& rate(float r) noexcept { raw.rate = r; return *this; }
    /// Turns the emitter on or off from the start.
    EmitterDesc& enabled(bool on) noexcept { raw.enabled = on ? 1u : 0u; return *this; }
};

/// A force field description: SpumeForceFieldDesc filled with SPUME_FORCE_FIELD_DESC_INIT.
class ForceFieldDesc {
public:
    /// The defaults (a vortex about +y at the origin).
    ForceFieldDesc() : raw{} { detail::check(SPUME_FORCE_FIELD_DESC_INIT(&raw), nullptr); }
    /// The C struct itself.
    SpumeForceFieldDesc raw;
    /// Direct field access.
    SpumeForceFieldDesc* operator->() noexcept { return &raw; }
    /// Direct read-only field access.
    const SpumeForceFieldDesc* operator->() const noexcept { return &raw; }
    /// A vortex about axis through center, core radius, swirl/inward/lift accelerations (m/s^2).
    ForceFieldDesc& vortex(const Vec3& center, const Vec3& axis, float radius, float swirl,
                           float inward = 0.0f, float lift = 0.0f) noexcept {
        raw.kind = SPUME_FORCE_FIELD_VORTEX;
        for (std::size_t i = 0; i < 3; ++i) {
            raw.center[i] = center[i];
            raw.axis[i] = axis[i];
        }
        raw.radius = radius;
        raw.swirl = swirl;
        raw.inward = inward;
        raw.lift = lift;
        return *this;
    }
    /// A point attractor (negative strength repels) with this range (m).
    ForceFieldDesc& attractor(const Vec3& center, float strength, float radius) noexcept {
        raw.kind = SPUME_FORCE_FIELD_ATTRACTOR;
        for (std::size_t i = 0; i < 3; ++i) raw.center[i] = center[i];
        raw.strength = strength;
        raw.radius = radius;
        return *this;
    }
    /// Sets the vortex strength ramp (s).
    ForceFieldDesc& ramp(float start, float duration) noexcept {
        raw.ramp_start = start;
        raw.ramp_duration = duration;
        return *this;
    }
};

/// A camera: SpumeCameraDesc filled with SPUME_CAMERA_DESC_INIT (OpenGL, origin, looking down -z).
class Camera {
public:
    /// The default camera (60 degree fov, near 0.1 m, far 100 m, 800 x 600).
    Camera() : raw{} { detail::check(SPUME_CAMERA_DESC_INIT(&raw), nullptr); }
    /// The C struct itself (set view/projection/layout/clip_depth/flags for your engine).
    SpumeCameraDesc raw;
    /// A perspective camera at eye looking at target (fov_y in radians, near/far in m, pixels).
    static Camera look_at(const Vec3& eye, const Vec3& target, const Vec3& up, float fov_y,
                          float near_plane, float far_plane, std::uint32_t width,
                          std::uint32_t height) {
        Camera c;
        detail::check(spume_camera_look_at(&c.raw, eye.data(), target.data(), up.data(), fov_y,
                                           near_plane, far_plane, width, height),
                      nullptr);
        return c;
    }
    /// World point to (pixel x, pixel y from the top, view distance); throws if behind the camera.
    Vec3 project(const Vec3& world) const {
        Vec3 out{};
        detail::check(spume_camera_project(&raw, world.data(), out.data()), nullptr);
        return out;
    }
    /// (pixel x, pixel y from the top, view distance) back to the world point.
    Vec3 unproject(const Vec3& screen) const {
        Vec3 out{};
        detail::check(spume_camera_unproject(&raw, screen.data(), out.data()), nullptr);
        return out;
    }
    /// The view matrix (world to view) in raw.matrix_layout.
    Mat4 view() const noexcept { return to_mat4(raw.view); }
    /// The projection matrix (view to clip) in raw.matrix_layout.
    Mat4 projection() const noexcept { return to_mat4(raw.projection); }

private:
    static Mat4 to_mat4(const float* m) noexcept {
        Mat4 r{};
        for (std::size_t i = 0; i < 16; ++i) r[i] = m[i];
        return r;
    }
};

/// Borrowed view of the water particles; valid until the next mutating call on the simulation.
struct WaterView {
    /// The C view (raw pointers; all NULL when count is 0).
    SpumeWaterBuffer raw;
    /// Number of particles.
    std::size_t count() const noexcept { return raw.count; }
    /// Number of particles (std::span spelling).
    std::size_t size() const noexcept { return raw.count; }
    /// True when there are no particles.
    bool empty() const noexcept { return raw.count == 0; }
    /// Positions, 3 floats per particle (m).
    const float* positions() const noexcept { return raw.positions; }
    /// Velocities, 3 floats per particle (m/s).
    const float* velocities() const noexcept { return raw.velocities; }
    /// Angular velocities, 3 floats per particle (rad/s), or nullptr until that stage is in.
    const float* angular_velocities() const noexcept { return raw.angular_velocities; }
    /// Stable ids, one per particle.
    const std::uint64_t* ids() const noexcept { return raw.ids; }
    /// Changes at every step: compare to know whether the data is new.
    std::uint64_t generation() const noexcept { return raw.generation; }
    /// Position of particle i (throws std::out_of_range).
    Vec3 position(std::size_t i) const { return vec(raw.positions, i); }
    /// Velocity of particle i (throws std::out_of_range).
    Vec3 velocity(std::size_t i) const { return vec(raw.velocities, i); }
    /// Id of particle i (throws std::out_of_range).
    std::uint64_t id(std::size_t i) const {
        if (i >= raw.count) throw std::out_of_range("spume::WaterView::id: index out of range");
        return raw.ids[i];
    }

private:
    Vec3 vec(const float* p, std::size_t i) const {
        if (i >= raw.count) throw std::out_of_range("spume::WaterView: index out of range");
        return {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
    }
};

/// Borrowed view of the foam particles; valid until the next mutating call on the simulation.
struct FoamView {
    /// The C view (raw pointers; all NULL when count is 0).
    SpumeFoamBuffer raw;
    /// Number of foam particles.
    std::size_t count() const noexcept { return raw.count; }
    /// Number of foam particles (std::span spelling).
    std::size_t size() const noexcept { return raw.count; }
    /// True when there are no foam particles.
    bool empty() const noexcept { return raw.count == 0; }
    /// Positions, 3 floats per particle (m).
    const float* positions() const noexcept { return raw.positions; }
    /// Velocities, 3 floats per particle (m/s).
    const float* velocities() const noexcept { return raw.velocities; }
    /// Remaining lifespans (s).
    const float* lifetimes() const noexcept { return raw.lifetimes; }
    /// SPUME_FOAM_KIND_* per particle.
    const std::uint32_t* kinds() const noexcept { return raw.kinds; }
    /// |omega| of the water around each particle (rad/s).
    const float* angular_speeds() const noexcept { return raw.angular_speeds; }
    /// Stable ids, one per particle.
    const std::uint64_t* ids() const noexcept { return raw.ids; }
    /// Changes at every step: compare to know whether the data is new.
    std::uint64_t generation() const noexcept { return raw.generation; }
    /// Position of foam particle i (throws std::out_of_range).
    Vec3 position(std::size_t i) const {
        if (i >= raw.count) throw std::out_of_range("spume::FoamView: index out of range");
        return {raw.positions[3 * i], raw.positions[3 * i + 1], raw.positions[3 * i + 2]};
    }
};

/// A screen map of the last step: its size and width * height floats, row 0 at the top.
struct ScreenMap {
    /// Width, height (map nodes) and spacing (pixels per node).
    SpumeScreenMap info;
    /// The values, row-major, row 0 at the top.
    std::vector<float> data;
    /// The value at node (x, y) (throws std::out_of_range).
    float at(std::uint32_t x, std::uint32_t y) const {
        if (x >= info.width || y >= info.height) throw std::out_of_range("spume::ScreenMap::at");
        return data[static_cast<std::size_t>(y) * info.width + x];
    }
};

/// The host's water for one step: SpumeWaterInput filled with SPUME_WATER_INPUT_INIT. The arrays
/// are borrowed (count entries each, 3 floats per vector); Simulation::set_water_particles copies
/// them in, so they may change or go away once it returns.
class WaterInput {
public:
    /// The defaults: no particles, no ids, no forces, particle_radius 0 (from cell_size).
    WaterInput() : raw{} { detail::check(SPUME_WATER_INPUT_INIT(&raw), nullptr); }
    /// The C struct itself.
    SpumeWaterInput raw;
    /// Direct field access.
    SpumeWaterInput* operator->() noexcept { return &raw; }
    /// Direct read-only field access.
    const SpumeWaterInput* operator->() const noexcept { return &raw; }
    /// Sets count particles: positions (m) and velocities (m/s), 3 floats each.
    WaterInput& particles(std::size_t count, const float* positions,
                          const float* velocities) noexcept {
        raw.count = count;
        raw.positions = positions;
        raw.velocities = velocities;
        return *this;
    }
    /// Sets stable ids, count of them (nullptr: none; every frame's particles are new).
    WaterInput& ids(const std::uint64_t* ids) noexcept { raw.ids = ids; return *this; }
    /// Sets non-gravitational accelerations (m/s^2), 3 floats each (nullptr: from the velocities).
    WaterInput& forces(const float* forces) noexcept { raw.forces = forces; return *this; }
    /// Sets the particle radius (m); 0 = from cell_size and particles_per_cell.
    WaterInput& particle_radius(float r) noexcept { raw.particle_radius = r; return *this; }
};

/// Log callback of a Simulation: level (SPUME_LOG_*) and message (valid during the call only).
using LogFn = std::function<void(std::uint32_t level, const char* message)>;

/// A simulation (owns a SpumeSim*; move-only; destroyed, worker threads joined, in the destructor).
class Simulation {
public:
    /// Creates a simulation from desc (throws spume::Error; desc.raw's own log callback is kept).
    explicit Simulation(const SimDesc& desc = SimDesc()) { create(desc.raw); }
    /// Creates a simulation whose log messages go to log (it must not throw; exceptions are dropped).
    Simulation(const SimDesc& desc, LogFn log) : log_(new LogFn(std::move(log))) {
        SpumeSimDesc d = desc.raw;
        d.log_callback = &Simulation::log_trampoline;
        d.log_user_data = log_.get();
        create(d);
    }
    /// Creates a simulation from a scene file (TOML); size names a [size.NAME] table or is null.
    /// Throws spume::Error whose message names the file, line and field.
    static Simulation from_scene_file(const std::string& path, const char* size = nullptr) {
        SpumeSim* s = nullptr;
        detail::check(spume_sim_create_from_scene_file(path.c_str(), size, &s), nullptr);
        return Simulation(s);
    }
    /// Creates a simulation from a checkpoint written by save(); it steps on bit for bit as the
    /// saved one would have. Throws spume::Error naming what is wrong with the file.
    static Simulation load(const std::string& path) {
        SpumeSim* s = nullptr;
        detail::check(spume_sim_load(path.c_str(), &s), nullptr);
        return Simulation(s);
    }
    /// Writes the whole state to a checkpoint file (through path.tmp and a rename).
    void save(const std::string& path) const { check(spume_sim_save(sim_, path.c_str())); }
    /// Destroys the simulation.
    ~Simulation() { spume_sim_destroy(sim_); }
    Simulation(const Simulation&) = delete;
    Simulation& operator=(const Simulation&) = delete;
    /// Takes other's simulation; other is left empty (its calls throw SPUME_ERR_NULL_ARGUMENT).
    Simulation(Simulation&& other) noexcept
        : sim_(std::exchange(other.sim_, nullptr)), log_(std::move(other.log_)) {}
    /// Destroys this simulation and takes other's.
    Simulation& operator=(Simulation&& other) noexcept {
        if (this != &other) {
            spume_sim_destroy(sim_);
            sim_ = std::exchange(other.sim_, nullptr);
            log_ = std::move(other.log_);
        }
        return *this;
    }

    /// The C handle (still owned by this object).
    SpumeSim* handle() const noexcept { return sim_; }
    /// True unless moved from.
    explicit operator bool() const noexcept { return sim_ != nullptr; }
    /// The message of this simulation's last failed call.
    std::string last_error() const { return spume::last_error(sim_); }

    /// Fills a box (clipped to the domain, minus solids) with water moving at velocity (m/s).
    void add_fluid_box(const Vec3& min, const Vec3& max, const Vec3& velocity = {0, 0, 0}) {
        check(spume_sim_add_fluid_box(sim_, min.data(), max.data(), velocity.data()));
    }
    /// Adds a solid box in its local frame; returns its id.
    SpumeSolidId add_solid_box(const Vec3& min, const Vec3& max) {
        SpumeSolidId id = 0;
        check(spume_sim_add_solid_box(sim_, min.data(), max.data(), &id));
        return id;
    }
    /// Adds a solid sphere in its local frame; returns its id.
    SpumeSolidId add_solid_sphere(const Vec3& center, float radius) {
        SpumeSolidId id = 0;
        check(spume_sim_add_solid_sphere(sim_, center.data(), radius, &id));
        return id;
    }
    /// Adds a closed triangle mesh (3 floats per vertex, 3 indices per triangle); returns its id.
    SpumeSolidId add_solid_mesh(const float* positions, std::size_t vertex_count,
                                const std::uint32_t* indices, std::size_t index_count) {
        SpumeSolidId id = 0;
        check(spume_sim_add_solid_mesh(sim_, positions, vertex_count, indices, index_count, &id));
        return id;
    }
    /// Adds a closed triangle mesh from vertices and a flat index list; returns its id.
    SpumeSolidId add_solid_mesh(const std::vector<Vec3>& vertices,
                                const std::vector<std::uint32_t>& indices) {
        return add_solid_mesh(vertices.empty() ? nullptr : vertices.front().data(),
                              vertices.size(), indices.empty() ? nullptr : indices.data(),
                              indices.size());
    }
    /// Sets where a solid is at the end of the next step (rigid world-from-local matrix).
    void set_solid_transform(SpumeSolidId id, const Mat4& world_from_local,
                             std::uint32_t layout = SPUME_MATRIX_LAYOUT_DEFAULT) {
        check(spume_sim_set_solid_transform(sim_, id, world_from_local.data(), layout));
    }
    /// Removes a solid.
    void remove_solid(SpumeSolidId id) { check(spume_sim_remove_solid(sim_, id)); }

    /// Adds an emitter; returns its id.
    SpumeEmitterId add_emitter(const EmitterDesc& desc) {
        SpumeEmitterId id = 0;
        check(spume_sim_add_emitter(sim_, &desc.raw, &id));
        return id;
    }
    /// Sets where an emitter is at the end of the next step (rigid world-from-local matrix).
    void set_emitter_transform(SpumeEmitterId id, const Mat4& world_from_local,
                               std::uint32_t layout = SPUME_MATRIX_LAYOUT_DEFAULT) {
        check(spume_sim_set_emitter_transform(sim_, id, world_from_local.data(), layout));
    }
    /// Turns an emitter on or off.
    void set_emitter_enabled(SpumeEmitterId id, bool enabled) {
        check(spume_sim_set_emitter_enabled(sim_, id, enabled ? 1u : 0u));
    }
    /// Removes an emitter.
    void remove_emitter(SpumeEmitterId id) { check(spume_sim_remove_emitter(sim_, id)); }

    /// Adds a world-space box where water is removed (outflow); returns its id.
    SpumeKillRegionId add_kill_box(const Vec3& min, const Vec3& max) {
        SpumeKillRegionId id = 0;
        check(spume_sim_add_kill_box(sim_, min.data(), max.data(), &id));
        return id;
    }
    /// Removes a kill region.
    void remove_kill_region(SpumeKillRegionId id) { check(spume_sim_remove_kill_region(sim_, id)); }

    /// Adds a force field; returns its id.
    SpumeForceFieldId add_force_field(const ForceFieldDesc& desc) {
        SpumeForceFieldId id = 0;
        check(spume_sim_add_force_field(sim_, &desc.raw, &id));
        return id;
    }
    /// Replaces a force field's parameters.
    void set_force_field(SpumeForceFieldId id, const ForceFieldDesc& desc) {
        check(spume_sim_set_force_field(sim_, id, &desc.raw));
    }
    /// Removes a force field.
    void remove_force_field(SpumeForceFieldId id) { check(spume_sim_remove_force_field(sim_, id)); }

    /// Sets gravity (m/s^2).
    void set_gravity(const Vec3& g) { check(spume_sim_set_gravity(sim_, g.data())); }

    /// Hands the host's water for the next step to a host-water simulation (SimDesc::host_water);
    /// the data is copied in. Throws spume::Error, with nothing changed, for a NaN or out-of-domain
    /// particle (the message names its index), a repeated id, more than max_water_particles
    /// (SPUME_ERR_CAPACITY_EXCEEDED), or a simulation with its own water.
    void set_water_particles(const WaterInput& input) {
        check(spume_sim_set_water_particles(sim_, &input.raw));
    }
    /// The same from count particles: positions and velocities (3 floats each), optional ids
    /// (count of them; stable from frame to frame) and forces (3 floats each, m/s^2), and the
    /// particle radius (0 = from cell_size).
    void set_water_particles(std::size_t count, const float* positions, const float* velocities,
                             const std::uint64_t* ids = nullptr, const float* forces = nullptr,
                             float particle_radius = 0.0f) {
        WaterInput in;
        in.particles(count, positions, velocities).ids(ids).forces(forces).particle_radius(
            particle_radius);
        set_water_particles(in);
    }
    /// The same from vectors: ids and forces empty = not given; otherwise each has one entry per
    /// position (else spume::Error SPUME_ERR_INVALID_ARGUMENT before the library is called).
    void set_water_particles(const std::vector<Vec3>& positions,
                             const std::vector<Vec3>& velocities,
                             const std::vector<std::uint64_t>& ids = {},
                             const std::vector<Vec3>& forces = {}, float particle_radius = 0.0f) {
        const std::size_t n = positions.size();
        const auto mismatch = [n](const char* what, std::size_t got) {
            throw Error(SPUME_ERR_INVALID_ARGUMENT,
                        std::to_string(got) + " " + what + " for " + std::to_string(n) +
                            " positions: give one per particle; nothing was changed");
        };
        if (velocities.size() != n) mismatch("velocities", velocities.size());
        if (!ids.empty() && ids.size() != n) mismatch("ids", ids.size());
        if (!forces.empty() && forces.size() != n) mismatch("forces", forces.size());
        set_water_particles(n, n ? positions.front().data() : nullptr,
                            n ? velocities.front().data() : nullptr,
                            ids.empty() ? nullptr : ids.data(),
                            forces.empty() ? nullptr : forces.front().data(), particle_radius);
    }
    /// Sets the camera the foam is found from (spume_sim_set_projection_matrix; copied).
    void set_camera(const Camera& camera) {
        check(spume_sim_set_projection_matrix(sim_, &camera.raw));
    }

    /// Advances by dt seconds (finite, > 0, <= max_dt).
    void step(float dt) { check(spume_sim_step(sim_, dt)); }
    /// Statistics of the last step.
    SpumeStats stats() const {
        SpumeStats s{};
        SPUME_STATS_INIT(&s);
        check(spume_sim_get_stats(sim_, &s));
        return s;
    }
    /// Borrowed view of the water particles (valid until the next mutating call).
    WaterView water() const {
        WaterView v{};
        check(spume_sim_get_water_buffer(sim_, &v.raw));
        return v;
    }
    /// Borrowed view of the foam particles (valid until the next mutating call).
    FoamView foam() const {
        FoamView v{};
        check(spume_sim_get_foam_buffer(sim_, &v.raw));
        return v;
    }
    /// A copy of the foam particles, interleaved.
    std::vector<SpumeFoamParticle> copy_foam() const {
        std::vector<SpumeFoamParticle> out;
        std::size_t need = 0;
        for (;;) {
            SpumeStatus st = spume_sim_copy_foam(sim_, out.empty() ? nullptr : out.data(),
                                                 out.size(), &need);
            if (st == SPUME_ERR_BUFFER_TOO_SMALL && need > out.size()) {
                out.resize(need);
                continue;
            }
            check(st);
            out.resize(need);
            return out;
        }
    }

    /// A copy of a screen map (SPUME_SCREEN_MAP_*) of the last step; NOT_FOUND before one.
    ScreenMap screen_map(std::uint32_t kind = SPUME_SCREEN_MAP_DEPTH) const {
        ScreenMap m{};
        for (;;) {
            SpumeStatus st = spume_sim_get_screen_map(
                sim_, kind, m.data.empty() ? nullptr : m.data.data(), m.data.size(), &m.info);
            const std::size_t need = static_cast<std::size_t>(m.info.width) * m.info.height;
            if (st == SPUME_ERR_BUFFER_TOO_SMALL && need > m.data.size()) {
                m.data.resize(need);
                continue;
            }
            check(st);
            m.data.resize(need);
            return m;
        }
    }

private:
    explicit Simulation(SpumeSim* s) noexcept : sim_(s) {}
    void create(const SpumeSimDesc& d) {
        SpumeSim* s = nullptr;
        detail::check(spume_sim_create(&d, &s), nullptr);
        sim_ = s;
    }
    void check(SpumeStatus status) const { detail::check(status, sim_); }
    static void log_trampoline(void* user, std::uint32_t level, const char* message) {
        // Never let an exception cross the C boundary.
        try {
            const LogFn* f = static_cast<const LogFn*>(user);
            if (f && *f) (*f)(level, message);
        } catch (...) {
        }
    }

    SpumeSim* sim_ = nullptr;
    // Heap-held so its address (the callback's user_data) survives moves of the Simulation.
    std::unique_ptr<LogFn> log_;
};

}  // namespace spume

#endif  // SPUME_HPP
