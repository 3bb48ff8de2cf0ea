//! The water's part of a checkpoint: particles, scene (solids, emitters, kill boxes, fields),
//! grid velocity, warm-start pressure, solid geometry cache, counters, and host-water state.

use super::emitters::{Emitter, EmitterDesc, EmitterShape, KillRegion};
use super::forces::{Attractor, ForceField, Vortex};
use super::host::HostState;
use super::mesh::TriMesh;
use super::solids::{MeshSdf, Shape, Solid};
use super::{Flip, Geometry};
use crate::error::{Error, Result};
use crate::io::bin::{Dec, Enc};
use crate::math::motion::Motion;
use crate::par::Exec;
use std::sync::Arc;

fn corrupt(what: &str) -> Error {
    Error::invalid(format!("checkpoint is corrupt: {what}"))
}

fn motion(e: &mut Enc, m: &Motion) {
    e.iso(&m.prev);
    e.iso(&m.target);
}

fn get_motion(d: &mut Dec, what: &str) -> Result<Motion> {
    Ok(Motion {
        prev: d.iso(what)?,
        target: d.iso(what)?,
    })
}

impl Flip {
    /// Writes the water's state (spume's own or the host's).
    pub(crate) fn encode(&self, e: &mut Enc) {
        let p = &self.p;
        e.vec3s(&p.x);
        e.vec3s(&p.v);
        e.vec3s(&p.force);
        e.f32s(&p.accel);
        e.u64s(&p.id);
        e.vec3s(&p.aux);
        e.len(p.affine.len());
        for a in &p.affine {
            a.iter().for_each(|v| e.vec3(v));
        }
        e.len(self.solids.len());
        for s in &self.solids {
            e.u32(s.id);
            match &s.shape {
                Shape::Box { center, half } => {
                    e.u8(0);
                    e.vec3(center);
                    e.vec3(half);
                }
                Shape::Sphere { center, radius } => {
                    e.u8(1);
                    e.vec3(center);
                    e.f32(*radius);
                }
                Shape::Mesh(m) => {
                    // The input mesh; the SDF is rebuilt from it on load (deterministic).
                    let (x, idx) = m.mesh.source();
                    e.u8(2);
                    e.vec3s(x);
                    e.u32s(idx);
                }
            }
            motion(e, &s.motion);
        }
        e.len(self.emitters.len());
        for em in &self.emitters {
            e.u32(em.id);
            let d = &em.desc;
            match d.shape {
                EmitterShape::Box { half_extents } => {
                    e.u8(0);
                    e.vec3(&half_extents);
                }
                EmitterShape::Sphere { radius } => {
                    e.u8(1);
                    e.f32(radius);
                }
                EmitterShape::Cylinder {
                    radius,
                    half_height,
                } => {
                    e.u8(2);
                    e.f32(radius);
                    e.f32(half_height);
                }
            }
            e.iso(&d.transform);
            e.vec3(&d.velocity);
            e.f32(d.rate);
            e.bool(d.enabled);
            motion(e, &em.motion);
            e.f64(em.carry);
            e.u64(em.emitted);
        }
        e.len(self.kills.len());
        for k in &self.kills {
            e.u32(k.id);
            e.vec3(&k.min);
            e.vec3(&k.max);
        }
        e.len(self.fields.len());
        for (id, f) in &self.fields {
            e.u32(*id);
            match f {
                ForceField::Vortex(v) => {
                    e.u8(0);
                    e.vec3(&v.center);
                    e.vec3(&v.axis);
                    for x in [
                        v.radius,
                        v.swirl,
                        v.inward,
                        v.lift,
                        v.ramp_start,
                        v.ramp_duration,
                    ] {
                        e.f32(x);
                    }
                }
                ForceField::Attractor(a) => {
                    e.u8(1);
                    e.vec3(&a.center);
                    e.f32(a.strength);
                    e.f32(a.radius);
                }
            }
        }
        for c in &self.grid.c {
            e.f32s(c);
        }
        e.bools(&self.near_surface);
        e.bool(self.grid_valid);
        e.f32s(&self.pressure.pressure);
        e.bool(self.geometry.is_some());
        if let Some(g) = &self.geometry {
            for a in 0..3 {
                e.f32s(&g.open[a]);
                e.f32s(&g.solid_vel.c[a]);
            }
        }
        e.vec3(&self.gravity);
        e.u64(self.next_id);
        e.f64(self.time);
        e.u64(self.steps);
        e.bool(self.host.is_some());
        if let Some(h) = &self.host {
            h.encode(e);
        }
        e.f32(self.host_radius);
    }

    /// Reads what `encode` wrote into a new `Flip` made from the same description (`version`:
    /// the file's format; before 3 the particles' velocities at the last step's start follow
    /// their velocities: read and dropped, as the next step sets v(t) itself).
    pub(crate) fn decode(&mut self, exec: &Exec, d: &mut Dec, version: u32) -> Result<()> {
        let p = &mut self.p;
        p.x = d.vec3s("water positions")?;
        p.v = d.vec3s("water velocities")?;
        let v_prev = if version < 3 {
            d.vec3s("water previous velocities")?.len()
        } else {
            p.v.len()
        };
        p.force = d.vec3s("water forces")?;
        p.accel = d.f32s("water accelerations")?;
        p.id = d.u64s("water ids")?;
        p.aux = d.vec3s("water angular momentum")?;
        let n = d.len(36, "APIC vectors")?;
        p.affine = (0..n)
            .map(|_| Ok([d.vec3("APIC")?, d.vec3("APIC")?, d.vec3("APIC")?]))
            .collect::<Result<_>>()?;
        let n = p.x.len();
        // Host water keeps no APIC vectors (the host's particles carry none).
        let apic_len = if self.apic && self.host.is_none() {
            n
        } else {
            0
        };
        let lens = [
            p.v.len(),
            v_prev,
            p.force.len(),
            p.accel.len(),
            p.id.len(),
            p.aux.len(),
        ];
        if lens.iter().any(|&l| l != n) || p.affine.len() != apic_len {
            // Format 3 has no previous velocities (their slot holds the velocities' length).
            let (names, shown): (&str, Vec<usize>) = if version < 3 {
                (
                    "velocities, previous velocities, forces, accelerations, ids, angular momenta",
                    lens.to_vec(),
                )
            } else {
                let mut l = lens.to_vec();
                l.remove(1);
                ("velocities, forces, accelerations, ids, angular momenta", l)
            };
            return Err(corrupt(&format!(
                "the water particle arrays differ in length ({n} positions; {names} {shown:?}; {} APIC of {apic_len})",
                p.affine.len()
            )));
        }
        if !crate::io::bin::all_unique(&p.id) {
            return Err(corrupt("a water particle id repeats"));
        }
        let ns = d.len(5, "solids")?;
        self.solids.clear();
        for _ in 0..ns {
            let id = d.u32("solid id")?;
            let shape = match d.u8("solid shape")? {
                0 => Shape::Box {
                    center: d.vec3("box centre")?,
                    half: d.vec3("box half size")?,
                },
                1 => Shape::Sphere {
                    center: d.vec3("sphere centre")?,
                    radius: d.f32("sphere radius")?,
                },
                2 => {
                    let x = d.vec3s("mesh vertices")?;
                    let idx = d.u32s("mesh indices")?;
                    let mesh = TriMesh::new(&x, &idx)
                        .map_err(|e| corrupt(&format!("solid {id}'s mesh: {}", e.message)))?;
                    Shape::Mesh(Arc::new(MeshSdf::new(exec, mesh, self.dims.dx)))
                }
                k => return Err(corrupt(&format!("solid shape {k}"))),
            };
            let motion = get_motion(d, "solid motion")?;
            self.solids.push(Solid { id, shape, motion });
        }
        let ne = d.len(5, "emitters")?;
        self.emitters.clear();
        for _ in 0..ne {
            let id = d.u32("emitter id")?;
            let shape = match d.u8("emitter shape")? {
                0 => EmitterShape::Box {
                    half_extents: d.vec3("emitter box")?,
                },
                1 => EmitterShape::Sphere {
                    radius: d.f32("emitter radius")?,
                },
                2 => EmitterShape::Cylinder {
                    radius: d.f32("emitter radius")?,
                    half_height: d.f32("emitter half height")?,
                },
                k => return Err(corrupt(&format!("emitter shape {k}"))),
            };
            let desc = EmitterDesc {
                shape,
                transform: d.iso("emitter transform")?,
                velocity: d.vec3("emitter velocity")?,
                rate: d.f32("emitter rate")?,
                enabled: d.bool("emitter enabled")?,
            };
            desc.validate()
                .map_err(|e| corrupt(&format!("emitter {id}: {}", e.message)))?;
            let e = Emitter {
                id,
                desc,
                motion: get_motion(d, "emitter motion")?,
                carry: d.f64("emitter carry")?,
                emitted: d.u64("emitter count")?,
            };
            // The fraction of a particle left over from the last substep.
            if !(0.0..1.0).contains(&e.carry) {
                return Err(corrupt(&format!("emitter {id}'s carried fraction")));
            }
            self.emitters.push(e);
        }
        let nk = d.len(28, "kill boxes")?;
        self.kills = (0..nk)
            .map(|_| {
                Ok(KillRegion {
                    id: d.u32("kill box id")?,
                    min: d.vec3("kill box")?,
                    max: d.vec3("kill box")?,
                })
            })
            .collect::<Result<_>>()?;
        let nf = d.len(5, "force fields")?;
        self.fields.clear();
        for _ in 0..nf {
            let id = d.u32("force field id")?;
            let f = match d.u8("force field kind")? {
                0 => ForceField::Vortex(Vortex {
                    center: d.vec3("vortex")?,
                    axis: d.vec3("vortex")?,
                    radius: d.f32("vortex")?,
                    swirl: d.f32("vortex")?,
                    inward: d.f32("vortex")?,
                    lift: d.f32("vortex")?,
                    ramp_start: d.f32("vortex")?,
                    ramp_duration: d.f32("vortex")?,
                }),
                1 => ForceField::Attractor(Attractor {
                    center: d.vec3("attractor")?,
                    strength: d.f32("attractor")?,
                    radius: d.f32("attractor")?,
                }),
                k => return Err(corrupt(&format!("force field kind {k}"))),
            };
            f.validate()
                .map_err(|e| corrupt(&format!("force field {id}: {}", e.message)))?;
            self.fields.push((id, f));
        }
        let dims = self.dims;
        for a in 0..3 {
            let c = d.f32s("grid velocity")?;
            if c.len() != dims.faces(a) {
                return Err(corrupt("the grid does not match the description's"));
            }
            self.grid.c[a] = c;
        }
        // Any length: flags of the last step stay as they were when particles were added since
        // (they are used only while their count matches the particles').
        self.near_surface = d.bools("surface flags")?;
        self.grid_valid = d.bool("grid flag")?;
        self.pressure.pressure = d.f32s("pressure")?;
        self.geometry = if d.bool("geometry flag")? {
            let mut open: [Vec<f32>; 3] = Default::default();
            let mut solid_vel = super::grid::Mac::new(dims);
            for a in 0..3 {
                open[a] = d.f32s("solid fractions")?;
                solid_vel.c[a] = d.f32s("solid velocities")?;
                if open[a].len() != dims.faces(a) || solid_vel.c[a].len() != dims.faces(a) {
                    return Err(corrupt("the solid geometry does not match the grid"));
                }
            }
            Some(Arc::new(Geometry { open, solid_vel }))
        } else {
            None
        };
        self.gravity = d.vec3("gravity")?;
        self.next_id = d.u64("next particle id")?;
        if self.p.id.iter().any(|&i| i >= self.next_id) {
            return Err(corrupt("a water particle id is not below the next id"));
        }
        self.time = d.f64("time")?;
        self.steps = d.u64("step count")?;
        let host = d.bool("host water flag")?;
        if host != self.host.is_some() {
            return Err(corrupt(
                "the host water does not match the description's water_source",
            ));
        }
        if host {
            self.host = Some(HostState::decode(d, n, &self.dims)?);
        }
        self.host_radius = d.f32("host particle radius")?;
        super::host::check_radius(self.host_radius)
            .map_err(|e| corrupt(&format!("the host particle radius: {}", e.message)))?;
        Ok(())
    }
}
