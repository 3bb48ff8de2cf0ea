//! Read-back: borrowed views of the foam and water, foam copies, screen maps.

use super::enums::*;
use super::status::*;
use super::versioned::{init_versioned, read_versioned, versioned, Versioned};
use super::{finish, guard, req_mut, with_sim, with_sim_mut, SpumeSim};
use crate::math::Vec3;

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
    /// Stable ids, unique over the simulation's life. The foam's order changes from step to step
    /// (sorted by grid cell): follow a particle by its id, not its index.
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

/// The host's water for the next step (SPUME_WATER_SOURCE_HOST). Fill with
/// SPUME_WATER_INPUT_INIT, then set count and the arrays (tightly packed, count entries each).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct SpumeWaterInput {
    /// sizeof(SpumeWaterInput) as the caller compiled it (set by SPUME_WATER_INPUT_INIT).
    pub struct_size: usize,
    /// SPUME_ABI_VERSION as the caller compiled it (set by SPUME_WATER_INPUT_INIT).
    pub abi_version: u32,
    /// Number of water particles (at most max_water_particles).
    pub count: usize,
    /// 3 floats per particle (m), inside the domain.
    pub positions: *const f32,
    /// 3 floats per particle (m/s), at the end of the step.
    pub velocities: *const f32,
    /// Optional (NULL): stable ids, one per particle (a particle keeps its id from frame to
    /// frame). Angular momentum L rides with them, and the acceleration is the change of the same
    /// particle's velocity. NULL: every frame's particles are new (see README, "Foam on your water").
    pub ids: *const u64,
    /// Optional (NULL): 3 floats per particle, the non-gravitational force per unit mass over the
    /// step (m/s^2). NULL: derived from the change of velocity of the same id, minus gravity.
    pub forces: *const f32,
    /// Radius of one particle (m); 0 = from cell_size and particles_per_cell (default).
    pub particle_radius: f32,
}

pub(super) fn default_water_input() -> SpumeWaterInput {
    SpumeWaterInput {
        struct_size: std::mem::size_of::<SpumeWaterInput>(),
        abi_version: SPUME_ABI_VERSION,
        count: 0,
        positions: std::ptr::null(),
        velocities: std::ptr::null(),
        ids: std::ptr::null(),
        forces: std::ptr::null(),
        particle_radius: 0.0,
    }
}

versioned!(SpumeWaterInput, default_water_input();
    struct_size, abi_version, count, positions, velocities, ids, forces, particle_radius);

/// Fills a SpumeWaterInput with the defaults. Use SPUME_WATER_INPUT_INIT(&input).
#[no_mangle]
pub unsafe extern "C" fn spume_water_input_init(
    input: *mut SpumeWaterInput,
    abi_version: u32,
    input_size: usize,
) -> SpumeStatus {
    guard(|| init_versioned(input, abi_version, input_size, "water input"))
}

/// Hands the host's water particles to a SPUME_WATER_SOURCE_HOST simulation (copied in); the next
/// spume_sim_step finds and moves foam on them. Rejected, with nothing changed: on a simulated-water
/// sim; a NaN or out-of-domain particle (the message gives the index of the first); a repeated id;
/// count above max_water_particles (SPUME_ERR_CAPACITY_EXCEEDED).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_set_water_particles(
    sim: *mut SpumeSim,
    input: *const SpumeWaterInput,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let c = read_versioned(input, "input")?;
        if c.abi_version != SPUME_ABI_VERSION {
            return Err(fail(
                SPUME_ERR_ABI_MISMATCH,
                format!(
                    "input.abi_version is {}, the library's is {SPUME_ABI_VERSION}: initialise it with SPUME_WATER_INPUT_INIT",
                    c.abi_version
                ),
            ));
        }
        let n = c.count;
        if n > u32::MAX as usize {
            return Err(fail(
                SPUME_ERR_CAPACITY_EXCEEDED,
                format!("count {n} is above max_water_particles"),
            ));
        }
        if n > 0 && (c.positions.is_null() || c.velocities.is_null()) {
            return Err(fail(
                SPUME_ERR_NULL_ARGUMENT,
                "input.positions and input.velocities must not be NULL when count > 0",
            ));
        }
        // SAFETY: the caller gives count entries in each non-NULL array (3 floats for vectors).
        let v3 = |p: *const f32| unsafe {
            (!p.is_null() && n > 0).then(|| std::slice::from_raw_parts(p as *const [f32; 3], n))
        };
        // SAFETY: as above.
        let ids =
            unsafe { (!c.ids.is_null() && n > 0).then(|| std::slice::from_raw_parts(c.ids, n)) };
        let w = crate::WaterInput {
            positions: v3(c.positions).unwrap_or(&[]),
            velocities: v3(c.velocities).unwrap_or(&[]),
            ids: ids.or((!c.ids.is_null()).then_some(&[][..])),
            forces: v3(c.forces),
            particle_radius: c.particle_radius,
        };
        s.sim.set_water_particles(&w)?;
        s.generation += 1;
        Ok(())
    });
    finish(sim, r)
}
