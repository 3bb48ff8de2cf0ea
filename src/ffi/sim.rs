//! The simulation handle and its desc: create, destroy, the log callback.

use super::enums::*;
use super::status::*;
use super::versioned::{init_versioned, read_versioned, versioned, Versioned};
use super::{bool01, c_str_arg, cstring, finish, guard, req_mut, with_sim, with_sim_mut};
use crate::desc::{FoamParams, PressurePreconditioner, SimDesc, Transfer};
use crate::sim::Simulation;
use std::cell::{Cell, RefCell};
use std::ffi::{c_char, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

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
    /// Budget of foam particles, a hard cap: at it each birth replaces the foam particle with the
    /// least lifespan left (SpumeStats.foam_recycled counts them). Default 4 M.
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
    /// Inertia weight k, I_p = k m_p r_p^2 with r_p the particle radius (Eq. 13). Default 1/30.
    pub inertia_k: f32,
    /// Projective spacing h, screen pixels per map cell. Default 2.
    pub projective_spacing: f32,
    /// Optional log callback (NULL = none).
    pub log_callback: SpumeLogFn,
    /// Passed to log_callback.
    pub log_user_data: *mut c_void,
    /// Curvature flow iterations on the depth map (Eq. 9). Default 16.
    pub curvature_iterations: u32,
    /// Foam births at full Weber potential (m/s): births = potential x area x spawn_rate x dt /
    /// (one water particle's volume), a surface layer's particles each second. Default 1.
    pub spawn_rate: f32,
    /// Weber numbers over which the spawn potential rises from 0 to 1. Defaults 20, 2000.
    pub weber_min: f32,
    /// Upper Weber number of the spawn clamp. Default 2000.
    pub weber_max: f32,
    /// Lifespan of new foam (s). Default 3.
    pub foam_lifetime: f32,
    /// Lifespan regained per second per m/s of speed (s/m). Default 0.5.
    pub momentum_gain: f32,
    /// Most foam particles per screen map node (0 = no limit). Default 0.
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
    /// Cap of Eq. 15's velocity change, in multiples of the local water speed; 0 = no cap (the
    /// paper has none). Default 10.
    pub angular_velocity_limit: f32,
    /// 1 = also carry the comparison foam set (born identically, advected without the angular
    /// term; spume_sim_get_baseline_foam_buffer), 0 = off (default).
    pub compare_baseline: u32,
    /// 1 = measure the foam after every step (clumping, slip, spread, symmetry: the
    /// SpumeStats fields from metrics_valid on), 0 = off (default). Changes no particle.
    pub metrics: u32,
    /// SPUME_WATER_SOURCE_SIMULATED (default: spume's FLIP) or SPUME_WATER_SOURCE_HOST (your
    /// particles, spume_sim_set_water_particles; the domain and cell_size still give the grid the
    /// foam stages use for the velocity field and the neighbour search).
    pub water_source: u32,
    /// Preconditioner of the pressure solve: SPUME_PRESSURE_PRECONDITIONER_MULTIGRID (default: a
    /// V-cycle, McAdams et al. 2010) or SPUME_PRESSURE_PRECONDITIONER_MIC0. Appended after ABI 2's
    /// first layout: a struct_size that ends before it gets the default.
    pub pressure_preconditioner: u32,
    /// The length l of the Weber number (m); 0 = the cell size (default). Set one to keep the
    /// foam amount across resolutions. Appended after pressure_preconditioner: a struct_size
    /// that ends before it gets the default.
    pub weber_length: f32,
}

/// A simulation handle (opaque). One thread at a time; separate handles are independent.
pub struct SpumeSim {
    pub(super) sim: Simulation,
    pub(super) poisoned: Cell<bool>,
    pub(super) last_error: RefCell<CString>,
    pub(super) generation: u64,
    pub(super) log: SpumeLogFn,
    pub(super) log_user: *mut c_void,
}

pub(super) fn default_sim_desc() -> SpumeSimDesc {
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
        water_source: SPUME_WATER_SOURCE_SIMULATED,
        pressure_preconditioner: SPUME_PRESSURE_PRECONDITIONER_MULTIGRID,
        weber_length: d.foam.weber_length,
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
        pressure_preconditioner: match c.pressure_preconditioner {
            SPUME_PRESSURE_PRECONDITIONER_MULTIGRID => PressurePreconditioner::Multigrid,
            SPUME_PRESSURE_PRECONDITIONER_MIC0 => PressurePreconditioner::Mic0,
            v => {
                return Err(fail(
                    SPUME_ERR_INVALID_ARGUMENT,
                    format!(
                    "pressure_preconditioner {v} is not a SPUME_PRESSURE_PRECONDITIONER_* value"
                ),
                ))
            }
        },
        reseed: bool01(c.reseed, "reseed")?,
        particle_separation: c.particle_separation,
        water_source: match c.water_source {
            SPUME_WATER_SOURCE_SIMULATED => crate::desc::WaterSource::Simulated,
            SPUME_WATER_SOURCE_HOST => crate::desc::WaterSource::Host,
            v => {
                return Err(fail(
                    SPUME_ERR_INVALID_ARGUMENT,
                    format!("water_source {v} is not a SPUME_WATER_SOURCE_* value"),
                ))
            }
        },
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
            weber_length: c.weber_length,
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

// ABI 2 published the struct up to water_source: pressure_preconditioner and weber_length
// (appended since) are optional, taking their defaults when a caller's struct ends before them.
versioned!(SpumeSimDesc, default_sim_desc(),
    min_size = std::mem::offset_of!(SpumeSimDesc, pressure_preconditioner);
    struct_size, abi_version, domain_min, domain_max, cell_size, gravity, worker_count, seed,
    max_water_particles, max_foam_particles, max_substeps, max_cfl, max_dt, flip_ratio, transfer,
    particles_per_cell, density, pressure_tolerance, max_pressure_iterations, reseed,
    particle_separation, angular_momentum, alpha, beta, gamma, inertia_k, projective_spacing,
    log_callback, log_user_data, curvature_iterations, spawn_rate, weber_min, weber_max,
    foam_lifetime, momentum_gain, max_screen_density, spray_drag, bubble_buoyancy, bubble_drag,
    cohesion, angular_support, angular_velocity_limit, compare_baseline, metrics, water_source,
    pressure_preconditioner, weber_length);

/// Fills desc with the defaults. Use SPUME_SIM_DESC_INIT(&desc).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_desc_init(
    desc: *mut SpumeSimDesc,
    abi_version: u32,
    desc_size: usize,
) -> SpumeStatus {
    guard(|| init_versioned(desc, abi_version, desc_size, "desc"))
}

/// Sets a non-NULL out pointer to NULL first, so that it is NULL on every failure.
///
/// # Safety
/// `out` is NULL or valid for a write.
unsafe fn clear_out(out: *mut *mut SpumeSim) {
    if !out.is_null() {
        // SAFETY: non-null, valid for a write by the contract above.
        unsafe { *out = std::ptr::null_mut() };
    }
}

/// Creates a simulation. *out_sim is set on success and NULL on failure (the message is in
/// spume_last_error(NULL, ...)).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_create(
    desc: *const SpumeSimDesc,
    out_sim: *mut *mut SpumeSim,
) -> SpumeStatus {
    // SAFETY: out_sim is the caller's out pointer (NULL is checked).
    unsafe { clear_out(out_sim) };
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
    // SAFETY: out_sim is the caller's out pointer (NULL is checked).
    unsafe { clear_out(out_sim) };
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

/// Writes the whole state of the simulation (either water source, every solid, emitter, field,
/// the camera and the foam) to a checkpoint file: versioned, checksummed, written to path.tmp and
/// renamed over path. SPUME_ERR_IO if it cannot be written (no path.tmp is left behind).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_save(sim: *const SpumeSim, path: *const c_char) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let path = c_str_arg(path, "path")?;
        Ok(s.sim.save(path)?)
    });
    finish(sim, r)
}

/// Creates a simulation from a checkpoint file; stepping it gives bit for bit what the saved one
/// would have. *out_sim is NULL on failure: SPUME_ERR_IO (cannot read) or
/// SPUME_ERR_INVALID_ARGUMENT (not a checkpoint, truncated, corrupted, a newer format), with the
/// message per thread (spume_last_error(NULL, ...)). Set a log callback with
/// spume_sim_set_log_callback.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_load(
    path: *const c_char,
    out_sim: *mut *mut SpumeSim,
) -> SpumeStatus {
    // SAFETY: out_sim is the caller's out pointer (NULL is checked).
    unsafe { clear_out(out_sim) };
    guard(|| {
        let out = req_mut(out_sim, "out_sim")?;
        let path = c_str_arg(path, "path")?;
        let sim = Simulation::load(path)?;
        *out = into_handle(sim, None, std::ptr::null_mut());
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
