//! The scene: water, solids, emitters, kill regions, force fields, gravity.

use super::enums::*;
use super::status::*;
use super::versioned::{init_versioned, read_versioned, versioned, Versioned};
use super::{bool01, finish, guard, layout, req, vec3, with_sim_mut, SpumeSim};
use crate::math::motion::{matrix_from_slice, rigid_from_matrix};
use crate::math::Vec3;
use crate::sim::{EmitterId, ForceFieldId, KillRegionId, SolidId};
use crate::water::emitters::{EmitterDesc, EmitterShape};
use crate::water::forces::{Attractor, ForceField, Vortex};

/// Names a solid of one simulation (ids start at 1; 0 is never used).
pub type SpumeSolidId = u32;
/// Names an emitter of one simulation.
pub type SpumeEmitterId = u32;
/// Names a force field of one simulation.
pub type SpumeForceFieldId = u32;
/// Names a kill region of one simulation.
pub type SpumeKillRegionId = u32;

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

versioned!(SpumeEmitterDesc, default_emitter_desc();
    struct_size, shape, half_extents, radius, half_height, transform, matrix_layout, velocity, rate,
    enabled);
versioned!(SpumeForceFieldDesc, default_force_desc();
    struct_size, kind, center, axis, radius, swirl, inward, lift, ramp_start, ramp_duration, strength);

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
