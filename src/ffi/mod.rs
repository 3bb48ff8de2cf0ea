//! The C ABI: the only place with `extern "C"`, raw pointers and `unsafe`.
//!
//! Every exported function catches panics (a panic returns `SPUME_ERR_PANICKED` and poisons the
//! handle), checks every pointer, enum, size and number, writes outputs only on success, and leaves
//! the simulation as it was when it rejects a call. The header `include/spume.h` is generated from
//! this file by cbindgen (see `build.rs`); its comments come from the doc comments here.

#![allow(clippy::missing_safety_doc)] // the safety contract is the header's documentation

use crate::desc::{FoamParams, SimDesc, Transfer};
use crate::error::{Error, ErrorKind};
use crate::math::camera::{look_at, Camera, CameraDesc, ClipDepth};
use crate::math::motion::{matrix_from_slice, rigid_from_matrix, MatrixLayout};
use crate::math::Vec3;
use crate::sim::{EmitterId, ForceFieldId, KillRegionId, Simulation, SolidId};
use crate::water::emitters::{EmitterDesc, EmitterShape};
use crate::water::forces::{Attractor, ForceField, Vortex};
use std::cell::{Cell, RefCell};
use std::ffi::{c_char, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Status of every call: `SPUME_OK` (0) or an error code; `spume_last_error` has the message.
pub type SpumeStatus = u32;
/// Success.
pub const SPUME_OK: SpumeStatus = 0;
/// A required pointer was NULL.
pub const SPUME_ERR_NULL_ARGUMENT: SpumeStatus = 1;
/// A value was out of range, not finite, an unknown enum, or inconsistent.
pub const SPUME_ERR_INVALID_ARGUMENT: SpumeStatus = 2;
/// abi_version or struct_size does not match this library (use the *_INIT macros).
pub const SPUME_ERR_ABI_MISMATCH: SpumeStatus = 3;
/// An id that names nothing in this simulation.
pub const SPUME_ERR_NOT_FOUND: SpumeStatus = 4;
/// A budget (max_water_particles, memory) would be exceeded.
pub const SPUME_ERR_CAPACITY_EXCEEDED: SpumeStatus = 5;
/// The caller's buffer is too small; the needed count was written where the call says.
pub const SPUME_ERR_BUFFER_TOO_SMALL: SpumeStatus = 6;
/// Reading or writing a file failed.
pub const SPUME_ERR_IO: SpumeStatus = 7;
/// The library panicked (a bug): the handle is poisoned; destroy it.
pub const SPUME_ERR_PANICKED: SpumeStatus = 8;
/// An earlier call panicked; only spume_sim_destroy and spume_last_error still work.
pub const SPUME_ERR_POISONED: SpumeStatus = 9;

/// Version of the ABI this header describes; spume_abi_version() returns the library's.
pub const SPUME_ABI_VERSION: u32 = 1;

/// Matrix layout: translation at elements 12..14 (OpenGL, glm, Unity, Unreal, DirectXMath, Houdini, nalgebra).
pub const SPUME_MATRIX_LAYOUT_DEFAULT: u32 = 0;
/// Matrix layout: translation at elements 3, 7, 11 (numpy C order, Blender mathutils flattened).
pub const SPUME_MATRIX_LAYOUT_TRANSPOSED: u32 = 1;
/// Clip depth -1..1 (OpenGL).
pub const SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE: u32 = 0;
/// Clip depth 0..1 (Direct3D, Vulkan, Metal).
pub const SPUME_CLIP_DEPTH_ZERO_TO_ONE: u32 = 1;
/// Clip depth 1..0, reversed Z (Unreal).
pub const SPUME_CLIP_DEPTH_ONE_TO_ZERO: u32 = 2;
/// Camera flag: NDC y points down (Vulkan).
pub const SPUME_CAMERA_NDC_Y_DOWN: u32 = 1;

/// Velocity transfer: FLIP/PIC blend (flip_ratio).
pub const SPUME_TRANSFER_FLIP_PIC: u32 = 0;
/// Velocity transfer: APIC.
pub const SPUME_TRANSFER_APIC: u32 = 1;

/// Emitter shape: box with half_extents.
pub const SPUME_EMITTER_SHAPE_BOX: u32 = 0;
/// Emitter shape: sphere with radius.
pub const SPUME_EMITTER_SHAPE_SPHERE: u32 = 1;
/// Emitter shape: cylinder along local y with radius and half_height.
pub const SPUME_EMITTER_SHAPE_CYLINDER: u32 = 2;

/// Force field: vortex / tornado about an axis.
pub const SPUME_FORCE_FIELD_VORTEX: u32 = 0;
/// Force field: point attractor (negative strength repels).
pub const SPUME_FORCE_FIELD_ATTRACTOR: u32 = 1;

/// Foam kind: spray (fewer than 4 water neighbours within 2 particle radii), ballistic.
pub const SPUME_FOAM_KIND_SPRAY: u32 = 0;
/// Foam kind: wave-crest foam (born in C*), carried by the water.
pub const SPUME_FOAM_KIND_WAVE: u32 = 1;
/// Foam kind: surface foam, carried by the water, held together.
pub const SPUME_FOAM_KIND_SURFACE: u32 = 2;
/// Foam kind: bubble (more than 13 water neighbours within 2 particle radii), buoyant.
pub const SPUME_FOAM_KIND_BUBBLE: u32 = 3;

/// Log level: an error (also returned as a status).
pub const SPUME_LOG_ERROR: u32 = 1;
/// Log level: a warning (the call succeeded, but look).
pub const SPUME_LOG_WARNING: u32 = 2;

/// Names a solid of one simulation (ids start at 1; 0 is never used).
pub type SpumeSolidId = u32;
/// Names an emitter of one simulation.
pub type SpumeEmitterId = u32;
/// Names a force field of one simulation.
pub type SpumeForceFieldId = u32;
/// Names a kill region of one simulation.
pub type SpumeKillRegionId = u32;

/// Log callback: called on the calling thread, inside the call that logs; `message` is valid only
/// during the callback.
pub type SpumeLogFn =
    Option<unsafe extern "C" fn(user_data: *mut c_void, level: u32, message: *const c_char)>;

/// Everything a simulation is created with. Fill with SPUME_SIM_DESC_INIT, then change fields.
/// Units are SI (metres, seconds, kilograms).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct SpumeSimDesc {
    /// sizeof(SpumeSimDesc) as the caller compiled it (set by SPUME_SIM_DESC_INIT).
    pub struct_size: usize,
    /// SPUME_ABI_VERSION as the caller compiled it (set by SPUME_SIM_DESC_INIT).
    pub abi_version: u32,
    /// Lower corner of the simulated box (m). Default (0, 0, 0).
    pub domain_min: [f32; 3],
    /// Upper corner (m), rounded up to whole cells. Default (1, 1, 1).
    pub domain_max: [f32; 3],
    /// Grid cell size (m). Default 1/32.
    pub cell_size: f32,
    /// Gravity (m/s^2). Default (0, -9.81, 0).
    pub gravity: [f32; 3],
    /// Worker threads: 0 = one per core (default), 1 = the caller's thread only.
    pub worker_count: u32,
    /// Seed of every random number. Default 0.
    pub seed: u64,
    /// Budget of water particles. Default 16 M.
    pub max_water_particles: u32,
    /// Budget of foam particles. Default 4 M.
    pub max_foam_particles: u32,
    /// Most substeps per spume_sim_step. Default 8.
    pub max_substeps: u32,
    /// Largest CFL number a substep runs at. Default 2.
    pub max_cfl: f32,
    /// Largest dt spume_sim_step accepts (s). Default 0.1.
    pub max_dt: f32,
    /// FLIP share of the FLIP/PIC blend in [0, 1]. Default 0.95.
    pub flip_ratio: f32,
    /// SPUME_TRANSFER_FLIP_PIC (default) or SPUME_TRANSFER_APIC.
    pub transfer: u32,
    /// Particles seeded per cell. Default 8.
    pub particles_per_cell: u32,
    /// Liquid density (kg/m^3). Default 1000.
    pub density: f32,
    /// Relative residual the pressure solve stops at. Default 1e-6.
    pub pressure_tolerance: f32,
    /// Most PCG iterations per solve. Default 1000.
    pub max_pressure_iterations: u32,
    /// 1 = refill holes and thin over-full cells (default), 0 = off.
    pub reseed: u32,
    /// Strength in [0, 1] of the particle separation pass. Default 0.5.
    pub particle_separation: f32,
    /// 1 = foam advected with angular momentum (the paper's method, default); 0 = the baseline.
    pub angular_momentum: u32,
    /// Angular momentum transfer alpha (Eq. 15). Default 10.
    pub alpha: f32,
    /// Curvature threshold beta (Eq. 10). Default 0.1.
    pub beta: f32,
    /// Acceleration threshold gamma (Eq. 6). Default 0.0001.
    pub gamma: f32,
    /// Inertia weight k, I = k m (Eq. 13). Default 1/30.
    pub inertia_k: f32,
    /// Projective spacing h, screen pixels per map cell. Default 2.
    pub projective_spacing: f32,
    /// Optional log callback (NULL = none).
    pub log_callback: SpumeLogFn,
    /// Passed to log_callback.
    pub log_user_data: *mut c_void,
    /// Curvature flow iterations on the depth map (Eq. 9). Default 16.
    pub curvature_iterations: u32,
    /// Foam born per m^2 of candidate surface per second at full Weber potential. Default 20000.
    pub spawn_rate: f32,
    /// Weber numbers over which the spawn potential rises from 0 to 1. Defaults 20, 2000.
    pub weber_min: f32,
    /// Upper Weber number of the spawn clamp. Default 2000.
    pub weber_max: f32,
    /// Lifespan of new foam (s). Default 3.
    pub foam_lifetime: f32,
    /// Lifespan regained per second per m/s of speed (s/m). Default 0.5.
    pub momentum_gain: f32,
    /// Most foam particles per screen map node (0 = no limit). Default 16.
    pub max_screen_density: u32,
    /// Air drag on spray (1/s). Default 0.5.
    pub spray_drag: f32,
    /// Bubble buoyancy k_b. Default 2.
    pub bubble_buoyancy: f32,
    /// Bubble drag k_d toward the water velocity, in [0, 1]. Default 0.8.
    pub bubble_drag: f32,
    /// Surface foam cohesion strength in [0, 1]. Default 0.25.
    pub cohesion: f32,
    /// Support of the angular kernel (Eq. 11, 15) in water particle radii. Default 2.
    pub angular_support: f32,
    /// Cap of Eq. 15's velocity change, in multiples of the local water speed. Default 1.
    pub angular_velocity_limit: f32,
    /// 1 = also carry the comparison foam set (born identically, advected without the angular
    /// term; spume_sim_get_baseline_foam_buffer), 0 = off (default).
    pub compare_baseline: u32,
    /// 1 = measure the foam after every step (clumping, slip, spread, symmetry: the
    /// SpumeStats fields from metrics_valid on), 0 = off (default). Changes no particle.
    pub metrics: u32,
}

/// A camera: the host's own view and projection matrices. Fill with SPUME_CAMERA_DESC_INIT (a
/// perspective camera at the origin looking down -z) or spume_camera_look_at.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct SpumeCameraDesc {
    /// sizeof(SpumeCameraDesc) as the caller compiled it.
    pub struct_size: usize,
    /// SPUME_MATRIX_LAYOUT_DEFAULT or SPUME_MATRIX_LAYOUT_TRANSPOSED, for both matrices.
    pub matrix_layout: u32,
    /// SPUME_CLIP_DEPTH_*: the depth range the projection produces.
    pub clip_depth: u32,
    /// SPUME_CAMERA_NDC_Y_DOWN or 0.
    pub flags: u32,
    /// View from world.
    pub view: [f32; 16],
    /// Clip from view.
    pub projection: [f32; 16],
    /// Viewport in pixels.
    pub viewport_width: u32,
    /// Viewport height in pixels.
    pub viewport_height: u32,
}

/// An emitter. Fill with SPUME_EMITTER_DESC_INIT.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct SpumeEmitterDesc {
    /// sizeof(SpumeEmitterDesc) as the caller compiled it.
    pub struct_size: usize,
    /// SPUME_EMITTER_SHAPE_*.
    pub shape: u32,
    /// Box half extents (m), local frame.
    pub half_extents: [f32; 3],
    /// Sphere or cylinder radius (m).
    pub radius: f32,
    /// Cylinder half height along local y (m).
    pub half_height: f32,
    /// World from local, rigid; default identity.
    pub transform: [f32; 16],
    /// Layout of `transform`.
    pub matrix_layout: u32,
    /// Velocity of the emitted water in the emitter's frame (m/s).
    pub velocity: [f32; 3],
    /// Water volume per second (m^3/s).
    pub rate: f32,
    /// 1 = on (default), 0 = off.
    pub enabled: u32,
}

/// A force field. Fill with SPUME_FORCE_FIELD_DESC_INIT.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct SpumeForceFieldDesc {
    /// sizeof(SpumeForceFieldDesc) as the caller compiled it.
    pub struct_size: usize,
    /// SPUME_FORCE_FIELD_VORTEX or SPUME_FORCE_FIELD_ATTRACTOR.
    pub kind: u32,
    /// Vortex: a point on the axis; attractor: its centre (m).
    pub center: [f32; 3],
    /// Vortex axis (any length); swirl is counter-clockwise about it.
    pub axis: [f32; 3],
    /// Vortex core radius, or attractor range (m).
    pub radius: f32,
    /// Vortex tangential acceleration (m/s^2).
    pub swirl: f32,
    /// Vortex acceleration toward the axis (m/s^2).
    pub inward: f32,
    /// Vortex acceleration along the axis (m/s^2).
    pub lift: f32,
    /// Vortex: time the strength ramp starts (s).
    pub ramp_start: f32,
    /// Vortex: time to reach full strength (s); 0 = at once.
    pub ramp_duration: f32,
    /// Attractor: acceleration at the centre (m/s^2).
    pub strength: f32,
}

/// Borrowed view of the foam particles. Valid until the next call that mutates the simulation;
/// do not store the pointers. Arrays are tightly packed (3 floats per particle for vectors); all
/// pointers are NULL when count is 0.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct SpumeFoamBuffer {
    /// Number of foam particles.
    pub count: usize,
    /// 3 floats per particle (m).
    pub positions: *const f32,
    /// 3 floats per particle (m/s).
    pub velocities: *const f32,
    /// Remaining lifespan (s).
    pub lifetimes: *const f32,
    /// SPUME_FOAM_KIND_*.
    pub kinds: *const u32,
    /// |omega| of the water around each foam particle (rad/s).
    pub angular_speeds: *const f32,
    /// Stable ids, unique over the simulation's life.
    pub ids: *const u64,
    /// Changes at every step: compare to know whether the data is new.
    pub generation: u64,
}

/// Borrowed view of the water particles, with the same rules as SpumeFoamBuffer.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct SpumeWaterBuffer {
    /// Number of water particles.
    pub count: usize,
    /// 3 floats per particle (m).
    pub positions: *const f32,
    /// 3 floats per particle (m/s).
    pub velocities: *const f32,
    /// Angular velocity per particle (Eq. 13, rad/s); NULL when the angular stage is off
    /// (angular_momentum = 0 and no comparison mode) or before the first step.
    pub angular_velocities: *const f32,
    /// Stable ids, unique over the simulation's life.
    pub ids: *const u64,
    /// Changes at every step.
    pub generation: u64,
}

/// One foam particle, interleaved, for spume_sim_copy_foam (48 bytes).
#[repr(C)]
#[derive(Clone, Copy, Default)]
pub struct SpumeFoamParticle {
    /// Position (m).
    pub position: [f32; 3],
    /// Velocity (m/s).
    pub velocity: [f32; 3],
    /// Remaining lifespan (s).
    pub lifetime: f32,
    /// SPUME_FOAM_KIND_*.
    pub kind: u32,
    /// |omega| of the water around it (rad/s).
    pub angular_speed: f32,
    /// Zero; keeps the record 48 bytes.
    pub reserved: u32,
    /// Stable id.
    pub id: u64,
}

/// What the last step did. Set struct_size = sizeof(SpumeStats) (SPUME_STATS_INIT) before
/// spume_sim_get_stats.
#[repr(C)]
#[derive(Clone, Copy, Default)]
pub struct SpumeStats {
    /// sizeof(SpumeStats) as the caller compiled it (SPUME_STATS_INIT).
    pub struct_size: usize,
    /// Steps taken so far.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Water particles after the step.
    pub water_count: u32,
    /// Foam particles after the step.
    pub foam_count: u32,
    /// Foam particles born in the last step.
    pub foam_spawned: u32,
    /// Foam particles dissolved in the last step.
    pub foam_dissolved: u32,
    /// Substeps the step took.
    pub substeps: u32,
    /// Largest CFL number a substep ran at.
    pub cfl: f32,
    /// 1 when max_substeps was not enough for max_cfl.
    pub cfl_limited: u32,
    /// PCG iterations, summed over substeps.
    pub pressure_iterations: u32,
    /// Worst final relative residual of the pressure solves.
    pub pressure_residual: f64,
    /// 1 when every pressure solve reached pressure_tolerance.
    pub pressure_converged: u32,
    /// Water particles emitted, killed, added and removed by reseeding in the last step.
    pub water_emitted: u32,
    /// Water removed by kill regions.
    pub water_killed: u32,
    /// Water added by reseeding.
    pub water_reseeded: u32,
    /// Water removed by thinning over-full cells.
    pub water_thinned: u32,
    /// Water particles not created because max_water_particles was reached.
    pub water_refused: u32,
    /// Largest water speed (m/s).
    pub max_speed: f32,
    /// Milliseconds of the last step, in all (water and foam) and per stage.
    pub ms_total: f32,
    /// Counting sort of the water by cell.
    pub ms_sort: f32,
    /// Particle-to-grid transfer.
    pub ms_transfer: f32,
    /// Forces, level set, pressure solve.
    pub ms_pressure: f32,
    /// Velocity extrapolation.
    pub ms_extrapolate: f32,
    /// Grid-to-particle transfer and advection.
    pub ms_advect: f32,
    /// Solid geometry on the grid.
    pub ms_solids: f32,
    /// Emitters, kill regions, reseeding, separation.
    pub ms_sources: f32,
    /// Foam stages: screen maps (Eq. 1-5), curvature flow (Eq. 9), candidates and marching squares
    /// (Eq. 6, 10), spawning (Eq. 7-8), advection, dissolution.
    pub ms_maps: f32,
    /// Curvature flow (Eq. 9).
    pub ms_curvature: f32,
    /// Candidates and marching squares (Eq. 6, 10).
    pub ms_candidates: f32,
    /// Spawning (Eq. 7-8).
    pub ms_spawn: f32,
    /// Foam advection per kind.
    pub ms_foam_advect: f32,
    /// Dissolution.
    pub ms_dissolve: f32,
    /// Foam spawns refused because max_foam_particles was reached.
    pub foam_refused: u32,
    /// Foam particles of each SPUME_FOAM_KIND_* after the step.
    pub foam_by_kind: [u32; 4],
    /// The water's share of ms_total, and the angular stage's (Eq. 11-15).
    pub ms_water: f32,
    /// The angular stage (Eq. 11-15).
    pub ms_angular: f32,
    /// 1 when the last step measured the foam (desc.metrics = 1); then the foam_* measures below
    /// are set, else they are 0. A measure that is undefined is NaN (test with isnan): the
    /// Clark-Evans ratio without a camera or with fewer than 2 visible particles over water, the
    /// slip without water-carried foam, the spread without foam, the sector ratio with no foam
    /// near the axis; the sector ratio is +inf when some sector is empty and another is not.
    pub metrics_valid: u32,
    /// Foam that is not a bubble and is inside the camera's view.
    pub foam_visible: u32,
    /// Clark-Evans ratio of the visible foam over water in screen space (pixels): mean
    /// nearest-neighbour distance / (0.5 / sqrt(N / A)), A the screen area the water covers.
    /// 1 = random, < 1 clumped, 2 = square lattice.
    pub foam_clark_evans_r: f32,
    /// RMS speed of wave, surface and bubble foam relative to the water's velocity field (m/s).
    pub foam_slip_rms: f32,
    /// RMS distance of the foam from its centroid (m).
    pub foam_spread: f32,
    /// max / min of foam_sectors.
    pub foam_sector_ratio: f32,
    /// Non-bubble foam within a quarter of the domain's smaller horizontal extent of the vertical
    /// line through the domain's centre, in 8 sectors of 45 degrees counter-clockwise from +x
    /// (seen from above, gravity along -y).
    pub foam_sectors: [u32; 8],
    /// 1 when the comparison set was measured too (metrics and compare_baseline); then the
    /// baseline_* fields are set like the foam_* ones, else they are 0.
    pub baseline_metrics_valid: u32,
    /// Particles of the comparison set.
    pub baseline_count: u32,
    /// Comparison-set particles of each SPUME_FOAM_KIND_*.
    pub baseline_by_kind: [u32; 4],
    /// As foam_visible, for the comparison set.
    pub baseline_visible: u32,
    /// As foam_clark_evans_r, for the comparison set.
    pub baseline_clark_evans_r: f32,
    /// As foam_slip_rms, for the comparison set.
    pub baseline_slip_rms: f32,
    /// As foam_spread, for the comparison set.
    pub baseline_spread: f32,
    /// As foam_sector_ratio, for the comparison set.
    pub baseline_sector_ratio: f32,
    /// As foam_sectors, for the comparison set.
    pub baseline_sectors: [u32; 8],
}

/// A simulation handle (opaque). One thread at a time; separate handles are independent.
pub struct SpumeSim {
    sim: Simulation,
    poisoned: Cell<bool>,
    last_error: RefCell<CString>,
    generation: u64,
    log: SpumeLogFn,
    log_user: *mut c_void,
}

thread_local! {
    static THREAD_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// Why a call failed.
struct Fail {
    status: SpumeStatus,
    message: String,
}

type Call<T> = Result<T, Fail>;

fn fail(status: SpumeStatus, message: impl Into<String>) -> Fail {
    Fail {
        status,
        message: message.into(),
    }
}

impl From<Error> for Fail {
    fn from(e: Error) -> Self {
        let status = match e.kind {
            ErrorKind::InvalidArgument => SPUME_ERR_INVALID_ARGUMENT,
            ErrorKind::NotFound => SPUME_ERR_NOT_FOUND,
            ErrorKind::CapacityExceeded => SPUME_ERR_CAPACITY_EXCEEDED,
            ErrorKind::Io => SPUME_ERR_IO,
        };
        fail(status, e.message)
    }
}

fn cstring(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    let what = p
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    format!("internal error (a bug in spume, please report it): {what}; the simulation is poisoned, destroy it")
}

fn set_thread_error(msg: &str) {
    THREAD_ERROR.with(|e| *e.borrow_mut() = cstring(msg));
}

impl SpumeSim {
    fn set_error(&self, msg: &str) {
        *self.last_error.borrow_mut() = cstring(msg);
    }
    fn emit_log(&self, level: u32, msg: &str) {
        if let Some(cb) = self.log {
            let c = cstring(msg);
            // SAFETY: the host gave this callback and user pointer in the desc for exactly this use.
            unsafe { cb(self.log_user, level, c.as_ptr()) };
        }
    }
}

/// Runs `f` on a live handle: NULL and poisoned handles are refused, panics are caught and poison it.
fn with_sim<T>(sim: *const SpumeSim, f: impl FnOnce(&SpumeSim) -> Call<T>) -> Call<T> {
    if sim.is_null() {
        return Err(fail(SPUME_ERR_NULL_ARGUMENT, "sim is NULL"));
    }
    // SAFETY: the host passes a handle from spume_sim_create that it has not destroyed.
    let s = unsafe { &*sim };
    if s.poisoned.get() {
        return Err(fail(
            SPUME_ERR_POISONED,
            "the simulation is poisoned by an earlier panic: destroy it",
        ));
    }
    match catch_unwind(AssertUnwindSafe(|| f(s))) {
        Ok(r) => r,
        Err(p) => {
            s.poisoned.set(true);
            Err(fail(SPUME_ERR_PANICKED, panic_message(&*p)))
        }
    }
}

fn with_sim_mut<T>(sim: *mut SpumeSim, f: impl FnOnce(&mut SpumeSim) -> Call<T>) -> Call<T> {
    if sim.is_null() {
        return Err(fail(SPUME_ERR_NULL_ARGUMENT, "sim is NULL"));
    }
    // SAFETY: as in `with_sim`; the host uses one handle from one thread at a time.
    let s = unsafe { &mut *sim };
    if s.poisoned.get() {
        return Err(fail(
            SPUME_ERR_POISONED,
            "the simulation is poisoned by an earlier panic: destroy it",
        ));
    }
    let raw: *mut SpumeSim = s;
    // SAFETY: `raw` is the same live handle; it is not touched again until the closure is done.
    match catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *raw }))) {
        Ok(r) => r,
        Err(p) => {
            s.poisoned.set(true);
            Err(fail(SPUME_ERR_PANICKED, panic_message(&*p)))
        }
    }
}

/// Turns a call's result into a status, recording the error on the handle (or the thread).
fn finish(sim: *const SpumeSim, r: Call<()>) -> SpumeStatus {
    match r {
        Ok(()) => SPUME_OK,
        Err(e) => {
            if sim.is_null() {
                set_thread_error(&e.message);
            } else {
                // SAFETY: non-null handle from spume_sim_create (checked by the caller's contract).
                let s = unsafe { &*sim };
                s.set_error(&e.message);
                s.emit_log(SPUME_LOG_ERROR, &e.message);
            }
            e.status
        }
    }
}

/// Catches panics of calls that take no handle.
fn guard(f: impl FnOnce() -> Call<()>) -> SpumeStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => SPUME_OK,
        Ok(Err(e)) => {
            set_thread_error(&e.message);
            e.status
        }
        Err(p) => {
            set_thread_error(&panic_message(&*p));
            SPUME_ERR_PANICKED
        }
    }
}

fn req<'a, T>(p: *const T, name: &str) -> Call<&'a T> {
    if p.is_null() {
        Err(fail(SPUME_ERR_NULL_ARGUMENT, format!("{name} is NULL")))
    } else {
        // SAFETY: non-null; the header documents that it must point to a valid object.
        Ok(unsafe { &*p })
    }
}

fn req_mut<'a, T>(p: *mut T, name: &str) -> Call<&'a mut T> {
    if p.is_null() {
        Err(fail(SPUME_ERR_NULL_ARGUMENT, format!("{name} is NULL")))
    } else {
        // SAFETY: as in `req`.
        Ok(unsafe { &mut *p })
    }
}

fn vec3(p: *const f32, name: &str) -> Call<Vec3> {
    let a = req(p as *const [f32; 3], name)?;
    if a.iter().any(|v| !v.is_finite()) {
        return Err(fail(
            SPUME_ERR_INVALID_ARGUMENT,
            format!("{name} must be finite, got {a:?}"),
        ));
    }
    Ok(Vec3::from(*a))
}

fn layout(v: u32) -> Call<MatrixLayout> {
    match v {
        SPUME_MATRIX_LAYOUT_DEFAULT => Ok(MatrixLayout::Default),
        SPUME_MATRIX_LAYOUT_TRANSPOSED => Ok(MatrixLayout::Transposed),
        _ => Err(fail(
            SPUME_ERR_INVALID_ARGUMENT,
            format!("matrix_layout {v} is not a SPUME_MATRIX_LAYOUT_* value"),
        )),
    }
}

/// A C struct that starts with `size_t struct_size` and only ever grows by appending fields.
trait Versioned: Copy {
    /// Start offset of every field, in order.
    fn offsets() -> Vec<usize>;
    /// Default value of every field.
    fn defaults() -> Self;
    /// The smallest struct_size accepted: the size of the struct as first published with ABI 1
    /// (today's: fields appended later will be optional, taking their defaults when missing).
    fn min_size() -> usize {
        std::mem::size_of::<Self>()
    }
}

macro_rules! versioned {
    ($t:ty, $defaults:expr; $($f:ident),+ $(,)?) => {
        impl Versioned for $t {
            fn offsets() -> Vec<usize> {
                vec![$(std::mem::offset_of!($t, $f)),+]
            }
            fn defaults() -> Self {
                $defaults
            }
        }
    };
}

/// Bytes of a caller's struct of `size` bytes that hold whole fields of ours: min(size, ours),
/// rounded down to the start of the first field that does not fit. None below `min_size`.
fn versioned_len<T: Versioned>(size: usize) -> Option<usize> {
    let own = std::mem::size_of::<T>();
    if size >= own {
        return Some(own);
    }
    if size < T::min_size() {
        return None;
    }
    // A field is whole when the next one starts at or before `size`.
    Some(
        T::offsets()
            .into_iter()
            .skip(1)
            .take_while(|&o| o <= size)
            .last()
            .unwrap_or(0),
    )
}

/// Reads a caller's versioned struct: the library reads min(struct_size, its own size) bytes
/// (whole fields only) and defaults the rest, so callers built against an older header keep
/// working when fields are appended; a newer caller's extra fields are ignored.
fn read_versioned<T: Versioned>(p: *const T, what: &str) -> Call<T> {
    let size = *req(p as *const usize, what)?;
    let n = versioned_len::<T>(size).ok_or_else(|| {
        fail(
            SPUME_ERR_ABI_MISMATCH,
            format!(
                "{what}.struct_size is {size}, smaller than any published size ({}): initialise it with its SPUME_*_INIT macro",
                T::min_size()
            ),
        )
    })?;
    let mut v = T::defaults();
    // SAFETY: non-null; the caller's struct holds struct_size >= n readable bytes, and the first n
    // bytes of T are whole plain-data fields (any bit pattern is a value).
    unsafe { std::ptr::copy_nonoverlapping(p as *const u8, &mut v as *mut T as *mut u8, n) };
    Ok(v)
}

/// Writes an output struct into a caller's struct of struct_size bytes: whole fields only, never
/// past the caller's size. `value.struct_size` is the caller's.
fn write_versioned<T: Versioned>(out: *mut T, value: &T, what: &str) -> Call<()> {
    let size = *req(out as *const usize, what)?;
    let n = versioned_len::<T>(size).ok_or_else(|| {
        fail(
            SPUME_ERR_ABI_MISMATCH,
            format!("{what}.struct_size is {size}: set it to sizeof the struct first"),
        )
    })?;
    // SAFETY: out is non-null (checked above) and holds struct_size >= n writable bytes.
    unsafe { std::ptr::copy_nonoverlapping(value as *const T as *const u8, out as *mut u8, n) };
    Ok(())
}

/// Writes defaults into a caller's versioned struct of `size` bytes (whole fields only).
fn init_versioned<T: Versioned>(p: *mut T, abi_version: u32, size: usize, what: &str) -> Call<()> {
    req_mut(p, what)?;
    if abi_version != SPUME_ABI_VERSION {
        return Err(fail(
            SPUME_ERR_ABI_MISMATCH,
            format!(
                "header ABI version {abi_version} does not match the library's {SPUME_ABI_VERSION}: rebuild against this library's spume.h"
            ),
        ));
    }
    let n = versioned_len::<T>(size).ok_or_else(|| {
        fail(
            SPUME_ERR_ABI_MISMATCH,
            format!(
                "{what} size {size} is too small for its leading fields: pass sizeof the struct"
            ),
        )
    })?;
    let mut v = T::defaults();
    // SAFETY: struct_size is the first field of every versioned struct.
    unsafe { *(&mut v as *mut T as *mut usize) = size };
    // SAFETY: p is non-null and holds `size` >= n writable bytes.
    unsafe { std::ptr::copy_nonoverlapping(&v as *const T as *const u8, p as *mut u8, n) };
    Ok(())
}

fn default_sim_desc() -> SpumeSimDesc {
    let d = SimDesc::default();
    SpumeSimDesc {
        struct_size: std::mem::size_of::<SpumeSimDesc>(),
        abi_version: SPUME_ABI_VERSION,
        domain_min: d.domain_min,
        domain_max: d.domain_max,
        cell_size: d.cell_size,
        gravity: d.gravity,
        worker_count: d.worker_count,
        seed: d.seed,
        max_water_particles: d.max_water_particles,
        max_foam_particles: d.foam.max_foam_particles,
        max_substeps: d.max_substeps,
        max_cfl: d.max_cfl,
        max_dt: d.max_dt,
        flip_ratio: d.flip_ratio,
        transfer: SPUME_TRANSFER_FLIP_PIC,
        particles_per_cell: d.particles_per_cell,
        density: d.density,
        pressure_tolerance: d.pressure_tolerance,
        max_pressure_iterations: d.max_pressure_iterations,
        reseed: d.reseed as u32,
        particle_separation: d.particle_separation,
        angular_momentum: d.foam.angular_momentum as u32,
        alpha: d.foam.alpha,
        beta: d.foam.beta,
        gamma: d.foam.gamma,
        inertia_k: d.foam.inertia_k,
        projective_spacing: d.foam.projective_spacing,
        log_callback: None,
        log_user_data: std::ptr::null_mut(),
        curvature_iterations: d.foam.curvature_iterations,
        spawn_rate: d.foam.spawn_rate,
        weber_min: d.foam.weber_min,
        weber_max: d.foam.weber_max,
        foam_lifetime: d.foam.lifetime,
        momentum_gain: d.foam.momentum_gain,
        max_screen_density: d.foam.max_screen_density,
        spray_drag: d.foam.spray_drag,
        bubble_buoyancy: d.foam.bubble_buoyancy,
        bubble_drag: d.foam.bubble_drag,
        cohesion: d.foam.cohesion,
        angular_support: d.foam.support,
        angular_velocity_limit: d.foam.velocity_limit,
        compare_baseline: d.foam.compare_baseline as u32,
        metrics: d.foam.metrics as u32,
    }
}

fn bool01(v: u32, name: &str) -> Call<bool> {
    match v {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(fail(
            SPUME_ERR_INVALID_ARGUMENT,
            format!("{name} must be 0 or 1, got {v}"),
        )),
    }
}

fn sim_desc_from_c(c: &SpumeSimDesc) -> Call<SimDesc> {
    let transfer = match c.transfer {
        SPUME_TRANSFER_FLIP_PIC => Transfer::FlipPic,
        SPUME_TRANSFER_APIC => Transfer::Apic,
        v => {
            return Err(fail(
                SPUME_ERR_INVALID_ARGUMENT,
                format!("transfer {v} is not a SPUME_TRANSFER_* value"),
            ))
        }
    };
    Ok(SimDesc {
        domain_min: c.domain_min,
        domain_max: c.domain_max,
        cell_size: c.cell_size,
        gravity: c.gravity,
        worker_count: c.worker_count,
        seed: c.seed,
        max_water_particles: c.max_water_particles,
        max_substeps: c.max_substeps,
        max_cfl: c.max_cfl,
        max_dt: c.max_dt,
        flip_ratio: c.flip_ratio,
        transfer,
        particles_per_cell: c.particles_per_cell,
        density: c.density,
        pressure_tolerance: c.pressure_tolerance,
        max_pressure_iterations: c.max_pressure_iterations,
        reseed: bool01(c.reseed, "reseed")?,
        particle_separation: c.particle_separation,
        water_source: crate::desc::WaterSource::Simulated,
        foam: FoamParams {
            max_foam_particles: c.max_foam_particles,
            angular_momentum: bool01(c.angular_momentum, "angular_momentum")?,
            alpha: c.alpha,
            beta: c.beta,
            gamma: c.gamma,
            inertia_k: c.inertia_k,
            projective_spacing: c.projective_spacing,
            curvature_iterations: c.curvature_iterations,
            spawn_rate: c.spawn_rate,
            weber_min: c.weber_min,
            weber_max: c.weber_max,
            lifetime: c.foam_lifetime,
            momentum_gain: c.momentum_gain,
            max_screen_density: c.max_screen_density,
            spray_drag: c.spray_drag,
            bubble_buoyancy: c.bubble_buoyancy,
            bubble_drag: c.bubble_drag,
            cohesion: c.cohesion,
            support: c.angular_support,
            velocity_limit: c.angular_velocity_limit,
            compare_baseline: bool01(c.compare_baseline, "compare_baseline")?,
            metrics: bool01(c.metrics, "metrics")?,
        },
    })
}

versioned!(SpumeSimDesc, default_sim_desc();
    struct_size, abi_version, domain_min, domain_max, cell_size, gravity, worker_count, seed,
    max_water_particles, max_foam_particles, max_substeps, max_cfl, max_dt, flip_ratio, transfer,
    particles_per_cell, density, pressure_tolerance, max_pressure_iterations, reseed,
    particle_separation, angular_momentum, alpha, beta, gamma, inertia_k, projective_spacing,
    log_callback, log_user_data, curvature_iterations, spawn_rate, weber_min, weber_max,
    foam_lifetime, momentum_gain, max_screen_density, spray_drag, bubble_buoyancy, bubble_drag,
    cohesion, angular_support, angular_velocity_limit, compare_baseline, metrics);
versioned!(SpumeCameraDesc, default_camera_desc();
    struct_size, matrix_layout, clip_depth, flags, view, projection, viewport_width, viewport_height);
versioned!(SpumeEmitterDesc, default_emitter_desc();
    struct_size, shape, half_extents, radius, half_height, transform, matrix_layout, velocity, rate,
    enabled);
versioned!(SpumeForceFieldDesc, default_force_desc();
    struct_size, kind, center, axis, radius, swirl, inward, lift, ramp_start, ramp_duration, strength);
versioned!(SpumeStats, SpumeStats::default();
    struct_size, step, time, water_count, foam_count, foam_spawned, foam_dissolved, substeps, cfl,
    cfl_limited, pressure_iterations, pressure_residual, pressure_converged, water_emitted,
    water_killed, water_reseeded, water_thinned, water_refused, max_speed, ms_total, ms_sort,
    ms_transfer, ms_pressure, ms_extrapolate, ms_advect, ms_solids, ms_sources, ms_maps,
    ms_curvature, ms_candidates, ms_spawn, ms_foam_advect, ms_dissolve, foam_refused, foam_by_kind,
    ms_water, ms_angular, metrics_valid, foam_visible, foam_clark_evans_r, foam_slip_rms,
    foam_spread, foam_sector_ratio, foam_sectors, baseline_metrics_valid, baseline_count,
    baseline_by_kind, baseline_visible, baseline_clark_evans_r, baseline_slip_rms, baseline_spread,
    baseline_sector_ratio, baseline_sectors);
versioned!(SpumeSimInfo, SpumeSimInfo::default();
    struct_size, resolution, domain_min, domain_max, cell_size, particle_radius, particle_mass,
    worker_count);

// ---------------------------------------------------------------------------------------------
// Library

/// The ABI version of the library (compare with SPUME_ABI_VERSION of the header you built with).
#[no_mangle]
pub extern "C" fn spume_abi_version() -> u32 {
    SPUME_ABI_VERSION
}

/// The library version, e.g. "0.1.0" (static, never free it).
#[no_mangle]
pub extern "C" fn spume_version_string() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}

/// The name of a status, e.g. "SPUME_ERR_NULL_ARGUMENT" (static); unknown codes give
/// "SPUME_STATUS_UNKNOWN".
#[no_mangle]
pub extern "C" fn spume_status_name(status: SpumeStatus) -> *const c_char {
    let s: &'static str = match status {
        SPUME_OK => "SPUME_OK\0",
        SPUME_ERR_NULL_ARGUMENT => "SPUME_ERR_NULL_ARGUMENT\0",
        SPUME_ERR_INVALID_ARGUMENT => "SPUME_ERR_INVALID_ARGUMENT\0",
        SPUME_ERR_ABI_MISMATCH => "SPUME_ERR_ABI_MISMATCH\0",
        SPUME_ERR_NOT_FOUND => "SPUME_ERR_NOT_FOUND\0",
        SPUME_ERR_CAPACITY_EXCEEDED => "SPUME_ERR_CAPACITY_EXCEEDED\0",
        SPUME_ERR_BUFFER_TOO_SMALL => "SPUME_ERR_BUFFER_TOO_SMALL\0",
        SPUME_ERR_IO => "SPUME_ERR_IO\0",
        SPUME_ERR_PANICKED => "SPUME_ERR_PANICKED\0",
        SPUME_ERR_POISONED => "SPUME_ERR_POISONED\0",
        _ => "SPUME_STATUS_UNKNOWN\0",
    };
    s.as_ptr() as *const c_char
}

/// Copies the last error message into buf (always NUL-terminated when buf_len > 0) and returns the
/// buffer size the whole message needs, NUL included. sim NULL: this thread's last error from a
/// call that had no handle (spume_sim_create, the camera and *_init calls).
#[no_mangle]
pub unsafe extern "C" fn spume_last_error(
    sim: *const SpumeSim,
    buf: *mut c_char,
    buf_len: usize,
) -> usize {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let msg = if sim.is_null() {
            THREAD_ERROR.with(|e| e.borrow().clone())
        } else {
            // SAFETY: a live handle, per the contract.
            unsafe { &*sim }.last_error.borrow().clone()
        };
        let bytes = msg.as_bytes();
        if !buf.is_null() && buf_len > 0 {
            let n = bytes.len().min(buf_len - 1);
            // SAFETY: the caller gives buf_len writable bytes at buf.
            unsafe {
                std::ptr::copy_nonoverlapping(bytes.as_ptr(), buf as *mut u8, n);
                *buf.add(n) = 0;
            }
        }
        bytes.len() + 1
    }));
    r.unwrap_or(0)
}

// ---------------------------------------------------------------------------------------------
// Create, destroy

/// Fills desc with the defaults. Use SPUME_SIM_DESC_INIT(&desc).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_desc_init(
    desc: *mut SpumeSimDesc,
    abi_version: u32,
    desc_size: usize,
) -> SpumeStatus {
    guard(|| init_versioned(desc, abi_version, desc_size, "desc"))
}

/// Creates a simulation. *out_sim is set on success and NULL on failure (the message is in
/// spume_last_error(NULL, ...)).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_create(
    desc: *const SpumeSimDesc,
    out_sim: *mut *mut SpumeSim,
) -> SpumeStatus {
    if !out_sim.is_null() {
        // SAFETY: non-null out pointer given by the caller.
        unsafe { *out_sim = std::ptr::null_mut() };
    }
    guard(|| {
        let out = req_mut(out_sim, "out_sim")?;
        let c = read_versioned(desc, "desc")?;
        if c.abi_version != SPUME_ABI_VERSION {
            return Err(fail(
                SPUME_ERR_ABI_MISMATCH,
                format!(
                    "desc.abi_version is {}, the library's is {SPUME_ABI_VERSION}: initialise desc with SPUME_SIM_DESC_INIT and rebuild against this spume.h",
                    c.abi_version
                ),
            ));
        }
        let made = sim_desc_from_c(&c).and_then(|d| Simulation::new(d).map_err(Fail::from));
        let sim = match made {
            Ok(sim) => sim,
            Err(e) => {
                if let Some(cb) = c.log_callback {
                    let m = cstring(&e.message);
                    // SAFETY: the callback and user pointer the host put in the desc.
                    unsafe { cb(c.log_user_data, SPUME_LOG_ERROR, m.as_ptr()) };
                }
                return Err(e);
            }
        };
        *out = into_handle(sim, c.log_callback, c.log_user_data);
        Ok(())
    })
}

/// A new handle owning `sim` (freed by spume_sim_destroy).
fn into_handle(sim: Simulation, log: SpumeLogFn, log_user: *mut c_void) -> *mut SpumeSim {
    Box::into_raw(Box::new(SpumeSim {
        sim,
        poisoned: Cell::new(false),
        last_error: RefCell::new(CString::default()),
        generation: 1,
        log,
        log_user,
    }))
}

fn c_str_arg<'a>(p: *const c_char, name: &str) -> Call<&'a str> {
    if p.is_null() {
        return Err(fail(SPUME_ERR_NULL_ARGUMENT, format!("{name} is NULL")));
    }
    // SAFETY: non-null; the header documents a NUL-terminated string.
    let c = unsafe { std::ffi::CStr::from_ptr(p) };
    c.to_str()
        .map_err(|_| fail(SPUME_ERR_INVALID_ARGUMENT, format!("{name} is not UTF-8")))
}

/// Creates a simulation from a scene file (TOML; see the README's "Scene files"): its domain,
/// water, solids (spinning and keyframed ones move by themselves as you step), emitters, force
/// fields, camera and foam parameters. `size` names one of the file's [size.NAME] tables
/// ("preview", "paper", ...) or is NULL for the base values. The file's [run] settings are for the
/// `spume` command: step with your own dt. Errors name the file, line and field. *out_sim is set on
/// success and NULL on failure. Set a log callback with spume_sim_set_log_callback.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_create_from_scene_file(
    path: *const c_char,
    size: *const c_char,
    out_sim: *mut *mut SpumeSim,
) -> SpumeStatus {
    if !out_sim.is_null() {
        // SAFETY: non-null out pointer given by the caller.
        unsafe { *out_sim = std::ptr::null_mut() };
    }
    guard(|| {
        let out = req_mut(out_sim, "out_sim")?;
        let path = c_str_arg(path, "path")?;
        let size = if size.is_null() {
            None
        } else {
            Some(c_str_arg(size, "size")?)
        };
        let scene = crate::scene::Scene::from_file(path)?;
        let built = scene.build(size)?;
        *out = into_handle(built.sim, None, std::ptr::null_mut());
        Ok(())
    })
}

/// Sets (or with NULL clears) the log callback and its user pointer, as the desc's log_callback
/// and log_user_data do at create: for simulations made by spume_sim_create_from_scene_file.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_set_log_callback(
    sim: *mut SpumeSim,
    log_callback: SpumeLogFn,
    log_user_data: *mut c_void,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        s.log = log_callback;
        s.log_user = log_user_data;
        Ok(())
    });
    finish(sim, r)
}

/// Destroys a simulation and joins its worker threads. NULL is fine. Works on a poisoned handle.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_destroy(sim: *mut SpumeSim) {
    if sim.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the handle came from Box::into_raw in spume_sim_create and is destroyed once.
        drop(unsafe { Box::from_raw(sim) });
    }));
}

// ---------------------------------------------------------------------------------------------
// Scene

fn write_id<T>(out: *mut T, v: T) {
    if !out.is_null() {
        // SAFETY: non-null out pointer given by the caller.
        unsafe { *out = v };
    }
}

/// Fills a box (clipped to the domain, minus solids) with water moving at velocity (m/s).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_add_fluid_box(
    sim: *mut SpumeSim,
    box_min: *const f32,
    box_max: *const f32,
    velocity: *const f32,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let (lo, hi, v) = (
            vec3(box_min, "box_min")?,
            vec3(box_max, "box_max")?,
            vec3(velocity, "velocity")?,
        );
        s.sim.add_fluid_box(lo, hi, v)?;
        s.generation += 1;
        Ok(())
    });
    finish(sim, r)
}

/// Adds a solid box given in its local frame (world = local until a transform is set).
/// out_id may be NULL.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_add_solid_box(
    sim: *mut SpumeSim,
    box_min: *const f32,
    box_max: *const f32,
    out_id: *mut SpumeSolidId,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let id = s
            .sim
            .add_solid_box(vec3(box_min, "box_min")?, vec3(box_max, "box_max")?)?;
        write_id(out_id, id.0);
        Ok(())
    });
    finish(sim, r)
}

/// Adds a solid sphere given in its local frame. out_id may be NULL.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_add_solid_sphere(
    sim: *mut SpumeSim,
    center: *const f32,
    radius: f32,
    out_id: *mut SpumeSolidId,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let id = s.sim.add_solid_sphere(vec3(center, "center")?, radius)?;
        write_id(out_id, id.0);
        Ok(())
    });
    finish(sim, r)
}

/// Adds a closed, watertight triangle mesh: vertex_count positions (3 floats each, local frame) and
/// index_count indices (3 per triangle). The data is copied. out_id may be NULL.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_add_solid_mesh(
    sim: *mut SpumeSim,
    positions: *const f32,
    vertex_count: usize,
    indices: *const u32,
    index_count: usize,
    out_id: *mut SpumeSolidId,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        if positions.is_null() {
            return Err(fail(SPUME_ERR_NULL_ARGUMENT, "positions is NULL"));
        }
        if indices.is_null() {
            return Err(fail(SPUME_ERR_NULL_ARGUMENT, "indices is NULL"));
        }
        if vertex_count == 0
            || index_count == 0
            || vertex_count > (1 << 28)
            || index_count > (1 << 30)
        {
            return Err(fail(
                SPUME_ERR_INVALID_ARGUMENT,
                format!("mesh needs 1..2^28 vertices and 1..2^30 indices, got {vertex_count} and {index_count}"),
            ));
        }
        // SAFETY: the caller gives vertex_count * 3 floats and index_count indices.
        let (pos, idx) = unsafe {
            (
                std::slice::from_raw_parts(positions as *const [f32; 3], vertex_count),
                std::slice::from_raw_parts(indices, index_count),
            )
        };
        let id = s.sim.add_solid_mesh(pos, idx)?;
        write_id(out_id, id.0);
        Ok(())
    });
    finish(sim, r)
}

/// Sets where a solid is at the end of the next step (world from local, rigid, 16 floats in
/// matrix_layout). It moves there over the step; its velocity comes from the change.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_set_solid_transform(
    sim: *mut SpumeSim,
    id: SpumeSolidId,
    world_from_local: *const f32,
    matrix_layout: u32,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let m = req(world_from_local as *const [f32; 16], "world_from_local")?;
        s.sim
            .set_solid_transform_matrix(SolidId(id), m, layout(matrix_layout)?)?;
        Ok(())
    });
    finish(sim, r)
}

/// Puts a solid where it is, now, without moving it there (no velocity): for placing a solid
/// after adding it, or teleporting it. spume_sim_set_solid_transform moves it over the next step.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_place_solid(
    sim: *mut SpumeSim,
    id: SpumeSolidId,
    world_from_local: *const f32,
    matrix_layout: u32,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let m = req(world_from_local as *const [f32; 16], "world_from_local")?;
        let t = rigid_from_matrix(&matrix_from_slice(m, layout(matrix_layout)?))?;
        Ok(s.sim.place_solid(SolidId(id), t)?)
    });
    finish(sim, r)
}

/// Removes a solid.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_remove_solid(
    sim: *mut SpumeSim,
    id: SpumeSolidId,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| Ok(s.sim.remove_solid(SolidId(id))?));
    finish(sim, r)
}

fn default_emitter_desc() -> SpumeEmitterDesc {
    let mut t = [0f32; 16];
    t[0] = 1.0;
    t[5] = 1.0;
    t[10] = 1.0;
    t[15] = 1.0;
    SpumeEmitterDesc {
        struct_size: std::mem::size_of::<SpumeEmitterDesc>(),
        shape: SPUME_EMITTER_SHAPE_SPHERE,
        half_extents: [0.05; 3],
        radius: 0.05,
        half_height: 0.05,
        transform: t,
        matrix_layout: SPUME_MATRIX_LAYOUT_DEFAULT,
        velocity: [0.0; 3],
        rate: 0.0,
        enabled: 1,
    }
}

/// Fills an emitter desc with defaults (a 5 cm sphere at the origin, rate 0). Use
/// SPUME_EMITTER_DESC_INIT(&desc).
#[no_mangle]
pub unsafe extern "C" fn spume_emitter_desc_init(
    desc: *mut SpumeEmitterDesc,
    abi_version: u32,
    desc_size: usize,
) -> SpumeStatus {
    guard(|| init_versioned(desc, abi_version, desc_size, "emitter desc"))
}

/// Adds an emitter. out_id may be NULL.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_add_emitter(
    sim: *mut SpumeSim,
    desc: *const SpumeEmitterDesc,
    out_id: *mut SpumeEmitterId,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let c = read_versioned(desc, "emitter desc")?;
        let shape = match c.shape {
            SPUME_EMITTER_SHAPE_BOX => EmitterShape::Box {
                half_extents: Vec3::from(c.half_extents),
            },
            SPUME_EMITTER_SHAPE_SPHERE => EmitterShape::Sphere { radius: c.radius },
            SPUME_EMITTER_SHAPE_CYLINDER => EmitterShape::Cylinder {
                radius: c.radius,
                half_height: c.half_height,
            },
            v => {
                return Err(fail(
                    SPUME_ERR_INVALID_ARGUMENT,
                    format!("emitter shape {v} is not a SPUME_EMITTER_SHAPE_* value"),
                ))
            }
        };
        let transform =
            rigid_from_matrix(&matrix_from_slice(&c.transform, layout(c.matrix_layout)?))?;
        let id = s.sim.add_emitter(EmitterDesc {
            shape,
            transform,
            velocity: Vec3::from(c.velocity),
            rate: c.rate,
            enabled: bool01(c.enabled, "enabled")?,
        })?;
        write_id(out_id, id.0);
        Ok(())
    });
    finish(sim, r)
}

/// Sets where an emitter is at the end of the next step (rigid world from local).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_set_emitter_transform(
    sim: *mut SpumeSim,
    id: SpumeEmitterId,
    world_from_local: *const f32,
    matrix_layout: u32,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let m = req(world_from_local as *const [f32; 16], "world_from_local")?;
        let t = rigid_from_matrix(&matrix_from_slice(m, layout(matrix_layout)?))?;
        Ok(s.sim.set_emitter_transform(EmitterId(id), t)?)
    });
    finish(sim, r)
}

/// Turns an emitter on (1) or off (0).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_set_emitter_enabled(
    sim: *mut SpumeSim,
    id: SpumeEmitterId,
    enabled: u32,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        Ok(s.sim
            .set_emitter_enabled(EmitterId(id), bool01(enabled, "enabled")?)?)
    });
    finish(sim, r)
}

/// Removes an emitter.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_remove_emitter(
    sim: *mut SpumeSim,
    id: SpumeEmitterId,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| Ok(s.sim.remove_emitter(EmitterId(id))?));
    finish(sim, r)
}

/// Adds a world-space box where water is removed (outflow). out_id may be NULL.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_add_kill_box(
    sim: *mut SpumeSim,
    box_min: *const f32,
    box_max: *const f32,
    out_id: *mut SpumeKillRegionId,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let id = s
            .sim
            .add_kill_box(vec3(box_min, "box_min")?, vec3(box_max, "box_max")?)?;
        write_id(out_id, id.0);
        Ok(())
    });
    finish(sim, r)
}

/// Removes a kill region.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_remove_kill_region(
    sim: *mut SpumeSim,
    id: SpumeKillRegionId,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| Ok(s.sim.remove_kill_region(KillRegionId(id))?));
    finish(sim, r)
}

fn default_force_desc() -> SpumeForceFieldDesc {
    let v = Vortex::default();
    SpumeForceFieldDesc {
        struct_size: std::mem::size_of::<SpumeForceFieldDesc>(),
        kind: SPUME_FORCE_FIELD_VORTEX,
        center: v.center.into(),
        axis: v.axis.into(),
        radius: v.radius,
        swirl: v.swirl,
        inward: v.inward,
        lift: v.lift,
        ramp_start: v.ramp_start,
        ramp_duration: v.ramp_duration,
        strength: 0.0,
    }
}

fn force_from_c(c: &SpumeForceFieldDesc) -> Call<ForceField> {
    match c.kind {
        SPUME_FORCE_FIELD_VORTEX => Ok(ForceField::Vortex(Vortex {
            center: Vec3::from(c.center),
            axis: Vec3::from(c.axis),
            radius: c.radius,
            swirl: c.swirl,
            inward: c.inward,
            lift: c.lift,
            ramp_start: c.ramp_start,
            ramp_duration: c.ramp_duration,
        })),
        SPUME_FORCE_FIELD_ATTRACTOR => Ok(ForceField::Attractor(Attractor {
            center: Vec3::from(c.center),
            strength: c.strength,
            radius: c.radius,
        })),
        v => Err(fail(
            SPUME_ERR_INVALID_ARGUMENT,
            format!("force field kind {v} is not a SPUME_FORCE_FIELD_* value"),
        )),
    }
}

/// Fills a force field desc with defaults (a vortex about +y at the origin). Use
/// SPUME_FORCE_FIELD_DESC_INIT(&desc).
#[no_mangle]
pub unsafe extern "C" fn spume_force_field_desc_init(
    desc: *mut SpumeForceFieldDesc,
    abi_version: u32,
    desc_size: usize,
) -> SpumeStatus {
    guard(|| init_versioned(desc, abi_version, desc_size, "force field desc"))
}

/// Adds a force field. out_id may be NULL.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_add_force_field(
    sim: *mut SpumeSim,
    desc: *const SpumeForceFieldDesc,
    out_id: *mut SpumeForceFieldId,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let c = read_versioned(desc, "force field desc")?;
        let id = s.sim.add_force_field(force_from_c(&c)?)?;
        write_id(out_id, id.0);
        Ok(())
    });
    finish(sim, r)
}

/// Replaces a force field's parameters (e.g. to animate it).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_set_force_field(
    sim: *mut SpumeSim,
    id: SpumeForceFieldId,
    desc: *const SpumeForceFieldDesc,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let c = read_versioned(desc, "force field desc")?;
        Ok(s.sim.set_force_field(ForceFieldId(id), force_from_c(&c)?)?)
    });
    finish(sim, r)
}

/// Removes a force field.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_remove_force_field(
    sim: *mut SpumeSim,
    id: SpumeForceFieldId,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| Ok(s.sim.remove_force_field(ForceFieldId(id))?));
    finish(sim, r)
}

/// Sets gravity (m/s^2).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_set_gravity(
    sim: *mut SpumeSim,
    gravity: *const f32,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| Ok(s.sim.set_gravity(vec3(gravity, "gravity")?)?));
    finish(sim, r)
}

// ---------------------------------------------------------------------------------------------
// Camera

fn default_camera_desc() -> SpumeCameraDesc {
    let d = look_at(
        Vec3::zeros(),
        -Vec3::z(),
        Vec3::y(),
        std::f32::consts::FRAC_PI_3,
        0.1,
        100.0,
        [800, 600],
    )
    .expect("valid default camera");
    SpumeCameraDesc {
        struct_size: std::mem::size_of::<SpumeCameraDesc>(),
        matrix_layout: SPUME_MATRIX_LAYOUT_DEFAULT,
        clip_depth: SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE,
        flags: 0,
        view: d.view,
        projection: d.projection,
        viewport_width: 800,
        viewport_height: 600,
    }
}

fn camera_from_c(p: *const SpumeCameraDesc) -> Call<Camera> {
    let c = read_versioned(p, "camera")?;
    let clip_depth = match c.clip_depth {
        SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE => ClipDepth::NegOneToOne,
        SPUME_CLIP_DEPTH_ZERO_TO_ONE => ClipDepth::ZeroToOne,
        SPUME_CLIP_DEPTH_ONE_TO_ZERO => ClipDepth::OneToZero,
        v => {
            return Err(fail(
                SPUME_ERR_INVALID_ARGUMENT,
                format!("clip_depth {v} is not a SPUME_CLIP_DEPTH_* value"),
            ))
        }
    };
    if c.flags & !SPUME_CAMERA_NDC_Y_DOWN != 0 {
        return Err(fail(
            SPUME_ERR_INVALID_ARGUMENT,
            format!(
                "camera flags {:#x} has unknown bits (only SPUME_CAMERA_NDC_Y_DOWN is defined)",
                c.flags
            ),
        ));
    }
    Ok(Camera::new(CameraDesc {
        view: c.view,
        projection: c.projection,
        layout: layout(c.matrix_layout)?,
        clip_depth,
        ndc_y_down: c.flags & SPUME_CAMERA_NDC_Y_DOWN != 0,
        viewport: [c.viewport_width, c.viewport_height],
    })?)
}

/// Fills a camera desc with defaults: OpenGL conventions, at the origin looking down -z, 60 degree
/// vertical field of view, near 0.1 m, far 100 m, 800 x 600. Use SPUME_CAMERA_DESC_INIT(&camera).
#[no_mangle]
pub unsafe extern "C" fn spume_camera_desc_init(
    camera: *mut SpumeCameraDesc,
    abi_version: u32,
    desc_size: usize,
) -> SpumeStatus {
    guard(|| init_versioned(camera, abi_version, desc_size, "camera"))
}

/// Fills the matrices of an initialised camera desc for a perspective camera at eye looking at
/// target (OpenGL conventions, default layout); fov_y in radians; near and far in metres.
#[no_mangle]
pub unsafe extern "C" fn spume_camera_look_at(
    camera: *mut SpumeCameraDesc,
    eye: *const f32,
    target: *const f32,
    up: *const f32,
    fov_y: f32,
    near_plane: f32,
    far_plane: f32,
    viewport_width: u32,
    viewport_height: u32,
) -> SpumeStatus {
    guard(|| {
        let c = read_versioned(camera as *const SpumeCameraDesc, "camera")?;
        let d = look_at(
            vec3(eye, "eye")?,
            vec3(target, "target")?,
            vec3(up, "up")?,
            fov_y,
            near_plane,
            far_plane,
            [viewport_width, viewport_height],
        )?;
        let v = SpumeCameraDesc {
            struct_size: c.struct_size,
            matrix_layout: SPUME_MATRIX_LAYOUT_DEFAULT,
            clip_depth: SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE,
            flags: 0,
            view: d.view,
            projection: d.projection,
            viewport_width,
            viewport_height,
        };
        write_versioned(camera, &v, "camera")
    })
}

/// Sets the camera the foam is found from (call whenever it moves). The desc is copied.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_set_projection_matrix(
    sim: *mut SpumeSim,
    camera: *const SpumeCameraDesc,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let cam = camera_from_c(camera)?;
        s.sim.set_camera(cam);
        Ok(())
    });
    finish(sim, r)
}

/// Projects a world point to (pixel x, pixel y with y = 0 at the top row, view-space distance along
/// the view direction). SPUME_ERR_INVALID_ARGUMENT for a point behind a perspective camera.
#[no_mangle]
pub unsafe extern "C" fn spume_camera_project(
    camera: *const SpumeCameraDesc,
    world: *const f32,
    out_screen: *mut f32,
) -> SpumeStatus {
    guard(|| {
        let cam = camera_from_c(camera)?;
        let x = vec3(world, "world")?;
        let out = req_mut(out_screen as *mut [f32; 3], "out_screen")?;
        let s = cam
            .project(&x)
            .ok_or_else(|| fail(SPUME_ERR_INVALID_ARGUMENT, "the point is behind the camera"))?;
        *out = s.into();
        Ok(())
    })
}

/// Inverse of spume_camera_project: the world point at (pixel x, pixel y from the top, depth).
#[no_mangle]
pub unsafe extern "C" fn spume_camera_unproject(
    camera: *const SpumeCameraDesc,
    screen: *const f32,
    out_world: *mut f32,
) -> SpumeStatus {
    guard(|| {
        let cam = camera_from_c(camera)?;
        let s = vec3(screen, "screen")?;
        let out = req_mut(out_world as *mut [f32; 3], "out_world")?;
        *out = cam.unproject(&s).into();
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Step and read back

/// Advances the simulation by dt seconds (CFL-limited substeps inside). dt must be finite, > 0 and
/// <= max_dt; otherwise nothing changes.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_step(sim: *mut SpumeSim, dt: f32) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let st = *s.sim.step(dt)?;
        s.generation += 1;
        if st.water.cfl_limited {
            s.emit_log(
                SPUME_LOG_WARNING,
                &format!(
                    "step ran at CFL {:.2} with max_substeps = {}: raise max_substeps or take smaller steps",
                    st.water.cfl, st.water.substeps
                ),
            );
        }
        if !st.water.pressure_converged {
            s.emit_log(
                SPUME_LOG_WARNING,
                &format!(
                    "pressure solve stopped at residual {:.1e} after {} iterations (max_pressure_iterations)",
                    st.water.pressure_residual, st.water.pressure_iterations
                ),
            );
        }
        Ok(())
    });
    finish(sim, r)
}

/// Borrowed view of the foam particles (see SpumeFoamBuffer for its lifetime). Foam is found from
/// the camera set with spume_sim_set_projection_matrix: without a camera there is none.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_get_foam_buffer(
    sim: *const SpumeSim,
    out: *mut SpumeFoamBuffer,
) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let o = req_mut(out, "out")?;
        *o = foam_view(s.sim.foam(), s.generation);
        Ok(())
    });
    finish(sim, r)
}

/// Comparison mode (desc.compare_baseline = 1): the foam born with the main set and advected without
/// the angular term (the paper's Fig. 15: main set white, this one red). Same lifetime rules as
/// spume_sim_get_foam_buffer. SPUME_ERR_NOT_FOUND when comparison mode is off.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_get_baseline_foam_buffer(
    sim: *const SpumeSim,
    out: *mut SpumeFoamBuffer,
) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let o = req_mut(out, "out")?;
        let b = s.sim.baseline_foam().ok_or_else(|| {
            fail(SPUME_ERR_NOT_FOUND, "comparison mode is off: create the simulation with desc.compare_baseline = 1 and step")
        })?;
        *o = foam_view(b, s.generation);
        Ok(())
    });
    finish(sim, r)
}

fn foam_view(f: &crate::foam::FoamSet, generation: u64) -> SpumeFoamBuffer {
    let n = f.len();
    let nn = |p: *const f32| if n == 0 { std::ptr::null() } else { p };
    SpumeFoamBuffer {
        count: n,
        positions: nn(f.x.as_ptr() as *const f32),
        velocities: nn(f.v.as_ptr() as *const f32),
        lifetimes: nn(f.life.as_ptr()),
        kinds: if n == 0 {
            std::ptr::null()
        } else {
            f.kind.as_ptr()
        },
        angular_speeds: nn(f.angular_speed.as_ptr()),
        ids: if n == 0 {
            std::ptr::null()
        } else {
            f.id.as_ptr()
        },
        generation,
    }
}

/// Copies the foam particles into dst (capacity records). On success *out_count is the number
/// written. If capacity is too small: SPUME_ERR_BUFFER_TOO_SMALL, *out_count = the count needed,
/// dst untouched. dst may be NULL when capacity is 0.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_copy_foam(
    sim: *const SpumeSim,
    dst: *mut SpumeFoamParticle,
    capacity: usize,
    out_count: *mut usize,
) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let oc = req_mut(out_count, "out_count")?;
        let f = s.sim.foam();
        let count = f.len();
        if capacity < count {
            *oc = count;
            return Err(fail(
                SPUME_ERR_BUFFER_TOO_SMALL,
                format!("dst holds {capacity} foam particles, {count} are needed"),
            ));
        }
        if count > 0 && dst.is_null() {
            return Err(fail(SPUME_ERR_NULL_ARGUMENT, "dst is NULL"));
        }
        for i in 0..count {
            let rec = SpumeFoamParticle {
                position: f.x[i].into(),
                velocity: f.v[i].into(),
                lifetime: f.life[i],
                kind: f.kind[i],
                angular_speed: f.angular_speed[i],
                reserved: 0,
                id: f.id[i],
            };
            // SAFETY: dst holds capacity >= count records.
            unsafe { dst.add(i).write_unaligned(rec) };
        }
        *oc = count;
        Ok(())
    });
    finish(sim, r)
}

/// Screen map kinds for spume_sim_get_screen_map.
pub const SPUME_SCREEN_MAP_DEPTH: u32 = 0;
/// Acceleration map D (m/s^2).
pub const SPUME_SCREEN_MAP_ACCELERATION: u32 = 1;
/// Curvature map F (1/m, positive at crests).
pub const SPUME_SCREEN_MAP_CURVATURE: u32 = 2;
/// Candidates: 0 none, 1 in C, 2 in C*.
pub const SPUME_SCREEN_MAP_CANDIDATES: u32 = 3;

/// A screen map of the last step, copied into the caller's buffer of width * height floats (row 0 at
/// the top). Depth is +infinity where no water is seen.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct SpumeScreenMap {
    /// Map nodes across.
    pub width: u32,
    /// Map nodes down.
    pub height: u32,
    /// Pixels per map node (the projective spacing h).
    pub spacing: f32,
}

/// Copies a screen map of the last step (SPUME_SCREEN_MAP_*) into data (capacity floats) and its
/// size into out. SPUME_ERR_NOT_FOUND before a step with a camera; SPUME_ERR_BUFFER_TOO_SMALL (with
/// out filled, data untouched) if capacity < width * height.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_get_screen_map(
    sim: *const SpumeSim,
    kind: u32,
    data: *mut f32,
    capacity: usize,
    out: *mut SpumeScreenMap,
) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let k = match kind {
            SPUME_SCREEN_MAP_DEPTH => crate::screen::MapKind::Depth,
            SPUME_SCREEN_MAP_ACCELERATION => crate::screen::MapKind::Acceleration,
            SPUME_SCREEN_MAP_CURVATURE => crate::screen::MapKind::Curvature,
            SPUME_SCREEN_MAP_CANDIDATES => crate::screen::MapKind::Candidates,
            v => {
                return Err(fail(
                    SPUME_ERR_INVALID_ARGUMENT,
                    format!("screen map kind {v} is not a SPUME_SCREEN_MAP_* value"),
                ))
            }
        };
        let o = req_mut(out, "out")?;
        let m = s.sim.screen_maps().ok_or_else(|| {
            fail(
                SPUME_ERR_NOT_FOUND,
                "no screen maps yet: set a camera and step",
            )
        })?;
        *o = SpumeScreenMap {
            width: m.nx as u32,
            height: m.ny as u32,
            spacing: m.spacing,
        };
        let need = m.nx * m.ny;
        if capacity < need {
            return Err(fail(
                SPUME_ERR_BUFFER_TOO_SMALL,
                format!("data holds {capacity} floats, the map needs {need}"),
            ));
        }
        if data.is_null() && need > 0 {
            return Err(fail(SPUME_ERR_NULL_ARGUMENT, "data is NULL"));
        }
        let v = m.view(k);
        // SAFETY: data holds capacity >= need floats.
        unsafe { std::ptr::copy_nonoverlapping(v.as_ptr(), data, need) };
        Ok(())
    });
    finish(sim, r)
}

/// Borrowed view of the water particles (same lifetime rules as the foam buffer).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_get_water_buffer(
    sim: *const SpumeSim,
    out: *mut SpumeWaterBuffer,
) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let o = req_mut(out, "out")?;
        let w = s.sim.water();
        let n = w.len();
        let p = |v: &[Vec3]| {
            if n == 0 {
                std::ptr::null()
            } else {
                v.as_ptr() as *const f32
            }
        };
        *o = SpumeWaterBuffer {
            count: n,
            positions: p(w.positions),
            velocities: p(w.velocities),
            angular_velocities: {
                let om = s.sim.water_angular_velocities();
                if n == 0 || om.len() != n {
                    std::ptr::null()
                } else {
                    om.as_ptr() as *const f32
                }
            },
            ids: if n == 0 {
                std::ptr::null()
            } else {
                w.ids.as_ptr()
            },
            generation: s.generation,
        };
        Ok(())
    });
    finish(sim, r)
}

/// What a simulation is, after create: the grid the desc gave (the domain rounded up to whole
/// cells) and the size of a water particle. Set struct_size = sizeof(SpumeSimInfo) first.
#[repr(C)]
#[derive(Clone, Copy, Default)]
pub struct SpumeSimInfo {
    /// sizeof(SpumeSimInfo) as the caller compiled it (SPUME_SIM_INFO_INIT).
    pub struct_size: usize,
    /// Cells along x, y, z.
    pub resolution: [u32; 3],
    /// Lower corner of the domain (m).
    pub domain_min: [f32; 3],
    /// Upper corner after rounding up to whole cells (m).
    pub domain_max: [f32; 3],
    /// Grid cell size (m).
    pub cell_size: f32,
    /// Radius (m) and mass (kg) of one water particle.
    pub particle_radius: f32,
    /// Mass of one water particle (kg).
    pub particle_mass: f32,
    /// Worker threads in use (1 = the caller's thread only).
    pub worker_count: u32,
}

/// Fills out with what the simulation is (see SpumeSimInfo). out->struct_size must be set.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_get_info(
    sim: *const SpumeSim,
    out: *mut SpumeSimInfo,
) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let size = *req(out as *const usize, "out")?;
        let w = s.sim.water();
        let v = SpumeSimInfo {
            struct_size: size,
            resolution: s.sim.resolution().map(|v| v as u32),
            domain_min: s.sim.desc().domain_min,
            domain_max: s.sim.domain_max(),
            cell_size: w.cell_size,
            particle_radius: w.particle_radius,
            particle_mass: w.particle_mass,
            worker_count: s.sim.worker_count() as u32,
        };
        write_versioned(out, &v, "info")
    });
    finish(sim, r)
}

/// Statistics of the last step. out->struct_size must be set (SPUME_STATS_INIT).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_get_stats(
    sim: *const SpumeSim,
    out: *mut SpumeStats,
) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let size = *req(out as *const usize, "out")?;
        let st = s.sim.stats();
        let w = &st.water;
        let t = &w.timings;
        let mut v = SpumeStats {
            struct_size: size,
            step: st.step,
            time: st.time,
            water_count: s.sim.water_count() as u32,
            foam_count: st.foam.count,
            foam_spawned: st.foam.spawned,
            foam_dissolved: st.foam.dissolved + st.foam.thinned,
            substeps: w.substeps,
            cfl: w.cfl,
            cfl_limited: w.cfl_limited as u32,
            pressure_iterations: w.pressure_iterations,
            pressure_residual: w.pressure_residual,
            pressure_converged: w.pressure_converged as u32,
            water_emitted: w.emitted,
            water_killed: w.killed,
            water_reseeded: w.reseed_added,
            water_thinned: w.reseed_removed,
            water_refused: w.refused,
            max_speed: w.max_speed,
            ms_total: st.total_ms,
            ms_sort: t.sort_ms,
            ms_transfer: t.p2g_ms,
            ms_pressure: t.pressure_ms,
            ms_extrapolate: t.extrapolate_ms,
            ms_advect: t.advect_ms,
            ms_solids: t.solids_ms,
            ms_sources: t.sources_ms,
            ms_maps: st.foam.timings.maps_ms,
            ms_curvature: st.foam.timings.curvature_ms,
            ms_candidates: st.foam.timings.candidates_ms,
            ms_spawn: st.foam.timings.spawn_ms,
            ms_foam_advect: st.foam.timings.advect_ms,
            ms_dissolve: st.foam.timings.dissolve_ms,
            foam_refused: st.foam.refused,
            foam_by_kind: st.foam.by_kind,
            ms_water: t.total_ms,
            ms_angular: st.foam.timings.angular_ms,
            ..Default::default()
        };
        if let Some(m) = &st.foam.metrics {
            v.metrics_valid = 1;
            v.foam_visible = m.visible;
            v.foam_clark_evans_r = m.clark_evans_r;
            v.foam_slip_rms = m.slip_rms;
            v.foam_spread = m.spread;
            v.foam_sector_ratio = m.sector_ratio;
            v.foam_sectors = m.sectors;
        }
        if let Some(m) = &st.foam.baseline_metrics {
            v.baseline_metrics_valid = 1;
            v.baseline_count = m.count;
            v.baseline_by_kind = m.by_kind;
            v.baseline_visible = m.visible;
            v.baseline_clark_evans_r = m.clark_evans_r;
            v.baseline_slip_rms = m.slip_rms;
            v.baseline_spread = m.spread;
            v.baseline_sector_ratio = m.sector_ratio;
            v.baseline_sectors = m.sectors;
        }
        write_versioned(out, &v, "stats")
    });
    finish(sim, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CStr;

    fn new_sim() -> *mut SpumeSim {
        let mut d = default_sim_desc();
        d.domain_max = [0.5, 0.5, 0.5];
        d.worker_count = 1;
        let mut out = std::ptr::null_mut();
        assert_eq!(unsafe { spume_sim_create(&d, &mut out) }, SPUME_OK);
        assert!(!out.is_null());
        out
    }

    fn last_error(sim: *const SpumeSim) -> String {
        let mut buf = [0 as c_char; 512];
        unsafe { spume_last_error(sim, buf.as_mut_ptr(), buf.len()) };
        unsafe { CStr::from_ptr(buf.as_ptr()) }
            .to_string_lossy()
            .into_owned()
    }

    #[test]
    fn stats_carry_the_foam_measures_when_asked() {
        let mut d = default_sim_desc();
        d.metrics = 2;
        let mut out = std::ptr::null_mut();
        assert_eq!(
            unsafe { spume_sim_create(&d, &mut out) },
            SPUME_ERR_INVALID_ARGUMENT
        );
        for metrics in [0u32, 1] {
            let mut d = default_sim_desc();
            assert_eq!(d.metrics, 0, "off by default");
            d.domain_max = [0.5, 0.25, 0.25];
            d.worker_count = 1;
            d.compare_baseline = 1;
            d.metrics = metrics;
            let mut sim = std::ptr::null_mut();
            assert_eq!(unsafe { spume_sim_create(&d, &mut sim) }, SPUME_OK);
            // SAFETY: a live handle from spume_sim_create.
            let s = unsafe { &mut *sim };
            s.sim
                .add_fluid_box([0.0; 3], [0.15, 0.2, 0.25], [0.0; 3])
                .unwrap();
            let cam = look_at(
                Vec3::new(0.25, 0.3, 1.0),
                Vec3::new(0.25, 0.1, 0.1),
                Vec3::y(),
                0.8,
                0.05,
                10.0,
                [200, 150],
            )
            .unwrap();
            s.sim.set_camera(Camera::new(cam).unwrap());
            for _ in 0..30 {
                assert_eq!(unsafe { spume_sim_step(sim, 1.0 / 120.0) }, SPUME_OK);
            }
            let mut st = SpumeStats {
                struct_size: std::mem::size_of::<SpumeStats>(),
                ..Default::default()
            };
            assert_eq!(unsafe { spume_sim_get_stats(sim, &mut st) }, SPUME_OK);
            assert_eq!(
                (st.metrics_valid, st.baseline_metrics_valid),
                (metrics, metrics)
            );
            // SAFETY: as above; no call is in flight.
            let f = unsafe { &*sim }.sim.stats().foam;
            match (f.metrics, f.baseline_metrics) {
                (Some(m), Some(b)) => {
                    assert_eq!(st.foam_visible, m.visible);
                    assert_eq!(st.foam_sectors, m.sectors);
                    for (c, r) in [
                        (st.foam_clark_evans_r, m.clark_evans_r),
                        (st.foam_slip_rms, m.slip_rms),
                        (st.foam_spread, m.spread),
                        (st.foam_sector_ratio, m.sector_ratio),
                        (st.baseline_clark_evans_r, b.clark_evans_r),
                        (st.baseline_slip_rms, b.slip_rms),
                        (st.baseline_spread, b.spread),
                        (st.baseline_sector_ratio, b.sector_ratio),
                    ] {
                        assert_eq!(c.to_bits(), r.to_bits());
                    }
                    assert_eq!(
                        (st.baseline_count, st.baseline_by_kind),
                        (b.count, b.by_kind)
                    );
                    assert_eq!(st.baseline_visible, b.visible);
                    assert_eq!(st.baseline_sectors, b.sectors);
                    assert!(st.foam_count > 0 && st.foam_spread.is_finite());
                }
                (None, None) => {
                    assert_eq!(metrics, 0);
                    assert_eq!(
                        (st.foam_visible, st.foam_spread, st.baseline_count),
                        (0, 0.0, 0)
                    );
                }
                _ => panic!("both sets are measured, or neither"),
            }
            assert_eq!(st.step, 30);
            unsafe { spume_sim_destroy(sim) };
        }
    }

    #[test]
    fn a_panic_poisons_the_handle_and_destroy_still_works() {
        let sim = new_sim();
        let r = with_sim_mut(sim, |_| -> Call<()> { panic!("boom") });
        assert_eq!(finish(sim, r), SPUME_ERR_PANICKED);
        assert!(last_error(sim).contains("boom"), "{}", last_error(sim));
        assert_eq!(unsafe { spume_sim_step(sim, 0.01) }, SPUME_ERR_POISONED);
        let mut b = std::mem::MaybeUninit::<SpumeWaterBuffer>::uninit();
        assert_eq!(
            unsafe { spume_sim_get_water_buffer(sim, b.as_mut_ptr()) },
            SPUME_ERR_POISONED
        );
        unsafe { spume_sim_destroy(sim) };
    }

    #[test]
    fn versioned_structs_are_checked() {
        let mut d = std::mem::MaybeUninit::<SpumeSimDesc>::zeroed();
        let size = std::mem::size_of::<SpumeSimDesc>();
        let init = |d: &mut std::mem::MaybeUninit<SpumeSimDesc>, v, n| unsafe {
            spume_sim_desc_init(d.as_mut_ptr(), v, n)
        };
        assert_eq!(init(&mut d, 2, size), SPUME_ERR_ABI_MISMATCH);
        assert_eq!(init(&mut d, 1, 4), SPUME_ERR_ABI_MISMATCH);
        assert_eq!(init(&mut d, 1, size), SPUME_OK);
        let mut desc = unsafe { d.assume_init() };
        assert_eq!(desc.max_substeps, 8);
        // A larger struct from a newer header is read up to our size.
        desc.struct_size = size + 64;
        let mut out = std::ptr::null_mut();
        desc.worker_count = 1;
        desc.domain_max = [0.25; 3];
        assert_eq!(unsafe { spume_sim_create(&desc, &mut out) }, SPUME_OK);
        unsafe { spume_sim_destroy(out) };
        // Smaller than the published struct.
        desc.struct_size = size - 8;
        assert_eq!(
            unsafe { spume_sim_create(&desc, &mut out) },
            SPUME_ERR_ABI_MISMATCH
        );
        assert!(out.is_null());
        assert!(last_error(std::ptr::null()).contains("struct_size"));
    }

    /// A later version of a struct: `b` appended after ABI 1 published `a`.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Later {
        struct_size: usize,
        a: u32,
        b: f64,
    }
    impl Versioned for Later {
        fn offsets() -> Vec<usize> {
            vec![
                0,
                std::mem::offset_of!(Later, a),
                std::mem::offset_of!(Later, b),
            ]
        }
        fn defaults() -> Self {
            Later {
                struct_size: 0,
                a: 1,
                b: 2.5,
            }
        }
        fn min_size() -> usize {
            std::mem::offset_of!(Later, a) + 4
        }
    }

    #[test]
    fn an_older_smaller_struct_gets_defaults_for_the_fields_it_lacks() {
        // An old caller's struct: struct_size and a only (12 bytes of data, 16 with padding).
        #[repr(C)]
        struct Old {
            struct_size: usize,
            a: u32,
        }
        let old = Old {
            struct_size: std::mem::size_of::<Old>(),
            a: 7,
        };
        let got = read_versioned(&old as *const Old as *const Later, "later")
            .ok()
            .unwrap();
        assert_eq!((got.a, got.b), (7, 2.5), "a read, b defaulted");
        // Writing back never goes past the caller's size.
        let mut buf = [0xAAu8; 32];
        buf[..8].copy_from_slice(&std::mem::size_of::<Old>().to_ne_bytes());
        let v = Later {
            struct_size: 16,
            a: 9,
            b: 1.0,
        };
        assert!(write_versioned(buf.as_mut_ptr() as *mut Later, &v, "later").is_ok());
        assert_eq!(u32::from_ne_bytes(buf[8..12].try_into().unwrap()), 9);
        assert!(
            buf[16..].iter().all(|&x| x == 0xAA),
            "wrote past struct_size"
        );
        // Below the first published size: refused.
        let tiny = Old {
            struct_size: 8,
            a: 0,
        };
        assert!(read_versioned(&tiny as *const Old as *const Later, "later").is_err());
    }

    #[test]
    fn create_errors_reach_the_thread_and_truncate_cleanly() {
        let mut d = default_sim_desc();
        d.cell_size = -1.0;
        let mut out = 1 as *mut SpumeSim;
        assert_eq!(
            unsafe { spume_sim_create(&d, &mut out) },
            SPUME_ERR_INVALID_ARGUMENT
        );
        assert!(out.is_null(), "out_sim must be NULL on failure");
        let full = last_error(std::ptr::null());
        assert!(full.contains("cell_size"), "{full}");
        let mut small = [1 as c_char; 8];
        let need = unsafe { spume_last_error(std::ptr::null(), small.as_mut_ptr(), small.len()) };
        assert_eq!(need, full.len() + 1);
        assert_eq!(small[7], 0);
        let got = unsafe { CStr::from_ptr(small.as_ptr()) }
            .to_string_lossy()
            .into_owned();
        assert_eq!(got, full[..7]);
        assert_eq!(
            unsafe { spume_sim_create(&d, std::ptr::null_mut()) },
            SPUME_ERR_NULL_ARGUMENT
        );
    }
}
