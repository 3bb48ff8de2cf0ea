//! Simulation: owns the stages and the worker threads, and runs one step in order.

use crate::desc::SimDesc;
use crate::error::{check_finite, Error, Result};
use crate::foam::metrics::{FoamMetrics, MetricsAxis};
use crate::foam::{FoamSet, FoamStage, FoamStats};
use crate::frame::WaterFrame;
use crate::math::camera::Camera;
use crate::math::motion::{matrix_from_slice, rigid_from_matrix, MatrixLayout, Motion, Track};
use crate::math::{Isometry3, Vec3};
use crate::par::Exec;
use crate::screen::ScreenMaps;
use crate::water::emitters::{Emitter, EmitterDesc, KillRegion};
use crate::water::forces::ForceField;
use crate::water::mesh::TriMesh;
use crate::water::solids::{MeshSdf, Shape, Solid, SolidsAt};
use crate::water::{Flip, WaterStats};
use std::sync::Arc;

mod checkpoint;
mod guard;
pub use checkpoint::CHECKPOINT_VERSION;
pub use guard::SPEED_BOUND;

/// Names a solid of one simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SolidId(pub u32);
/// Names an emitter of one simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EmitterId(pub u32);
/// Names a force field of one simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ForceFieldId(pub u32);
/// Names a kill region of one simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct KillRegionId(pub u32);

/// What the last step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Steps taken so far.
    pub step: u64,
    /// Simulated time after the step (s).
    pub time: f64,
    pub water: WaterStats,
    pub foam: FoamStats,
    /// Milliseconds of the whole step (water, foam, angular, guard).
    pub total_ms: f32,
    /// Milliseconds of the numerical guard: the undo copy and the checks.
    pub guard_ms: f32,
}

/// One simulation: the water, its scene, and (later stages) its foam.
pub struct Simulation {
    desc: SimDesc,
    exec: Exec,
    water: Flip,
    stats: StepStats,
    last_dt: f32,
    next_object: u32,
    camera: Option<Camera>,
    foam: FoamStage,
    /// Scripted motions (scene files), applied at the start of every step.
    tracks: Vec<(Animated, Track)>,
    /// The state before the step being taken (the numerical guard's undo).
    undo: guard::Undo,
    guard_on: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Animated {
    Solid(SolidId),
    Emitter(EmitterId),
}

fn vec3(what: &str, v: impl Into<Vec3>) -> Result<Vec3> {
    let v = v.into();
    check_finite(what, v.as_slice())?;
    Ok(v)
}

fn check_iso(t: &Isometry3<f32>) -> Result<()> {
    check_finite("transform translation", t.translation.vector.as_slice())?;
    check_finite("transform rotation", t.rotation.coords.as_slice())
}

fn check_box(min: Vec3, max: Vec3) -> Result<()> {
    for a in 0..3 {
        if max[a] <= min[a] {
            return Err(Error::invalid(format!(
                "box is inverted or empty along axis {a}: min {} >= max {} (pass the lower corner first)",
                min[a], max[a]
            )));
        }
    }
    Ok(())
}

impl Simulation {
    /// Validates the description and builds an empty scene.
    pub fn new(desc: SimDesc) -> Result<Simulation> {
        desc.validate()?;
        let exec = Exec::new(desc.worker_count)?;
        let water = Flip::new(&desc)?;
        Ok(Simulation {
            desc,
            exec,
            water,
            stats: StepStats::default(),
            last_dt: 0.0,
            next_object: 1,
            camera: None,
            foam: FoamStage::default(),
            tracks: Vec::new(),
            undo: guard::Undo::default(),
            guard_on: true,
        })
    }

    pub fn desc(&self) -> &SimDesc {
        &self.desc
    }

    /// Worker threads in use (1 = the caller's thread only).
    pub fn worker_count(&self) -> usize {
        self.exec.threads()
    }

    /// Changes the worker threads (`SimDesc::worker_count`: 0 one per core), for instance after
    /// loading a checkpoint on another machine. The results do not change: they are bit-identical
    /// for any worker count. On error (more than 1024, or threads that cannot start) nothing
    /// changes.
    pub fn set_worker_count(&mut self, workers: u32) -> Result<()> {
        self.exec = Exec::new(workers)?;
        self.desc.worker_count = workers;
        Ok(())
    }

    /// Grid resolution (cells per axis).
    pub fn resolution(&self) -> [usize; 3] {
        self.water.dims.n
    }

    /// Upper corner of the domain after rounding up to whole cells.
    pub fn domain_max(&self) -> [f32; 3] {
        self.water.dims.max_corner().into()
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.water.time
    }

    pub fn stats(&self) -> &StepStats {
        &self.stats
    }

    /// Scene calls build spume's own water; a host-water simulation has none.
    fn simulated(&self, call: &str) -> Result<()> {
        if self.water.is_host_fed() {
            return Err(Error::invalid(format!(
                "{call}: this simulation's water comes from the host (water_source = Host); scene calls need spume's own water (water_source = Simulated)"
            )));
        }
        Ok(())
    }

    /// Host-water simulations (`WaterSource::Host`): the water the next `step` finds foam on,
    /// copied in. Particles are matched to the last frame by `ids` (L rides with them; see
    /// `WaterInput`). Rejected with the index of the first bad particle, nothing changed, if a
    /// value is not finite or a position is outside the domain; `CapacityExceeded` above
    /// `max_water_particles`. An error on a simulation with spume's own water.
    pub fn set_water_particles(&mut self, input: &crate::WaterInput) -> Result<()> {
        if !self.water.is_host_fed() {
            return Err(Error::invalid(
                "set_water_particles: this simulation runs its own water (water_source = Simulated); create it with water_source = Host to hand it your particles",
            ));
        }
        self.water.set_host_water(input)
    }

    fn new_id(&mut self) -> u32 {
        let id = self.next_object;
        self.next_object += 1;
        id
    }

    /// Advances by `dt` seconds. Rejected, with nothing changed, if `dt` is not finite, not positive,
    /// or above `max_dt`. Refused with `ErrorKind::Numerical`, the step undone, if it leaves a
    /// non-finite value or a water speed above `SPEED_BOUND * cell_size / dt` (see `guard`).
    pub fn step(&mut self, dt: f32) -> Result<&StepStats> {
        if !dt.is_finite() {
            return Err(Error::invalid(format!("dt must be finite, got {dt}")));
        }
        if dt <= 0.0 {
            return Err(Error::invalid(format!("dt must be > 0 s, got {dt}")));
        }
        if dt > self.desc.max_dt {
            return Err(Error::invalid(format!(
                "dt = {dt} s is above max_dt = {} s: step more often, or raise max_dt in the description",
                self.desc.max_dt
            )));
        }
        let t_start = std::time::Instant::now();
        let mut guard_ms = 0.0;
        if self.guard_on {
            self.save_for_undo();
            guard_ms = t_start.elapsed().as_secs_f32() * 1e3;
        }
        if let Err(e) = self.step_inner(dt, t_start, guard_ms) {
            if self.guard_on {
                self.undo_step();
            }
            return Err(e);
        }
        Ok(&self.stats)
    }

    /// The numerical guard (on by default): off, a step is neither copied nor checked, saving
    /// one copy of the particle state per step (time and memory) and leaving blow-ups to the host.
    pub fn set_numerical_guard(&mut self, on: bool) {
        self.guard_on = on;
        if !on {
            self.undo = guard::Undo::default();
        }
    }

    fn step_inner(
        &mut self,
        dt: f32,
        t_start: std::time::Instant,
        mut guard_ms: f32,
    ) -> Result<()> {
        let t_end = (self.water.time + dt as f64) as f32;
        let mut solids_moved = false;
        for (what, track) in &self.tracks {
            let iso = track.at(t_end);
            match *what {
                Animated::Solid(id) => {
                    if let Some(s) = self.water.solids.iter_mut().find(|s| s.id == id.0) {
                        solids_moved |= s.motion.target != iso || s.motion.prev != iso;
                        s.motion.target = iso;
                    }
                }
                Animated::Emitter(id) => {
                    if let Some(e) = self.water.emitters.iter_mut().find(|e| e.id == id.0) {
                        e.motion.target = iso;
                        e.desc.transform = iso;
                    }
                }
            }
        }
        if solids_moved {
            self.water.invalidate_geometry();
        }
        let exec = &self.exec;
        let water = &mut self.water;
        let ws = if water.is_host_fed() {
            exec.install(|| water.host_step(exec, dt))?
        } else {
            exec.install(|| water.step(exec, dt))
        };
        if self.guard_on {
            let t0 = std::time::Instant::now();
            self.check_water(dt)?;
            guard_ms += t0.elapsed().as_secs_f32() * 1e3;
        }
        self.last_dt = dt;
        // The angular momentum rides in the water's carried channel; the water never reads it.
        let mut l = std::mem::take(&mut self.water.p.aux);
        let frame = frame_of(&self.water, dt);
        let (foam, cam, fp, seed) = (
            &mut self.foam,
            self.camera.as_ref(),
            &self.desc.foam,
            self.desc.seed,
        );
        exec.install(|| foam.step(exec, &frame, &mut l, cam, fp, seed, dt));
        self.water.p.aux = l;
        // Outflow takes the foam with the water.
        if !self.water.kills.is_empty() {
            let kills = &self.water.kills;
            let sets = std::iter::once(&mut self.foam.set).chain(self.foam.baseline.as_mut());
            for set in sets {
                let keep: Vec<bool> = set
                    .x
                    .iter()
                    .map(|x| !kills.iter().any(|k| k.contains(x)))
                    .collect();
                if keep.iter().any(|k| !k) {
                    set.retain_mask(&keep);
                }
            }
            let st = &mut self.foam.stats;
            st.count = self.foam.set.len() as u32;
            st.by_kind = [0; 4];
            for &k in &self.foam.set.kind {
                st.by_kind[(k as usize).min(3)] += 1;
            }
        }
        if self.guard_on {
            let t0 = std::time::Instant::now();
            self.check_foam(dt)?;
            guard_ms += t0.elapsed().as_secs_f32() * 1e3;
        }
        // The measures of the paper's claim, once per step, of the foam that is left.
        if self.desc.foam.metrics {
            let (m, b) = self.foam_metrics();
            (self.foam.stats.metrics, self.foam.stats.baseline_metrics) = (Some(m), b);
        }
        self.stats = StepStats {
            step: self.water.steps,
            time: self.water.time,
            water: ws,
            foam: self.foam.stats,
            total_ms: t_start.elapsed().as_secs_f32() * 1e3,
            guard_ms,
        };
        Ok(())
    }

    /// Fills a box (clipped to the domain, minus solids) with water moving at `velocity`; returns the
    /// number of particles added.
    pub fn add_fluid_box(
        &mut self,
        min: impl Into<Vec3>,
        max: impl Into<Vec3>,
        velocity: impl Into<Vec3>,
    ) -> Result<usize> {
        self.simulated("add_fluid_box")?;
        let (min, max) = (vec3("box min", min)?, vec3("box max", max)?);
        let velocity = vec3("velocity", velocity)?;
        check_box(min, max)?;
        self.water.add_fluid_box(min, max, velocity)
    }

    fn add_solid(&mut self, shape: Shape) -> SolidId {
        let id = self.new_id();
        self.water.solids.push(Solid {
            id,
            shape,
            motion: Motion::fixed(Isometry3::identity()),
        });
        self.water.invalidate_geometry();
        SolidId(id)
    }

    /// A solid box, given in its local frame (world = local until a transform is set).
    pub fn add_solid_box(&mut self, min: impl Into<Vec3>, max: impl Into<Vec3>) -> Result<SolidId> {
        self.simulated("add_solid_box")?;
        let (min, max) = (vec3("box min", min)?, vec3("box max", max)?);
        check_box(min, max)?;
        Ok(self.add_solid(Shape::Box {
            center: (min + max) * 0.5,
            half: (max - min) * 0.5,
        }))
    }

    /// A solid sphere, given in its local frame.
    pub fn add_solid_sphere(&mut self, center: impl Into<Vec3>, radius: f32) -> Result<SolidId> {
        self.simulated("add_solid_sphere")?;
        let center = vec3("sphere center", center)?;
        if !(radius.is_finite() && radius > 0.0) {
            return Err(Error::invalid(format!(
                "sphere radius must be finite and > 0 m, got {radius}"
            )));
        }
        Ok(self.add_solid(Shape::Sphere { center, radius }))
    }

    /// A closed, watertight triangle mesh (vertex positions in its local frame, 3 indices per
    /// triangle), turned into a signed distance field.
    pub fn add_solid_mesh(&mut self, positions: &[[f32; 3]], indices: &[u32]) -> Result<SolidId> {
        self.simulated("add_solid_mesh")?;
        let pts: Vec<Vec3> = positions.iter().map(|p| Vec3::from(*p)).collect();
        let mesh = TriMesh::new(&pts, indices)?;
        let sdf = MeshSdf::new(&self.exec, mesh, self.water.dims.dx);
        Ok(self.add_solid(Shape::Mesh(Arc::new(sdf))))
    }

    fn solid_mut(&mut self, id: SolidId) -> Result<&mut Solid> {
        self.water
            .solids
            .iter_mut()
            .find(|s| s.id == id.0)
            .ok_or_else(|| {
                Error::not_found(format!("no solid with id {} in this simulation", id.0))
            })
    }

    /// Where the solid is at the end of the next step (world from local). The solid moves there over
    /// the step; its velocity comes from the change.
    pub fn set_solid_transform(
        &mut self,
        id: SolidId,
        world_from_local: Isometry3<f32>,
    ) -> Result<()> {
        check_iso(&world_from_local)?;
        self.solid_mut(id)?.motion.target = world_from_local;
        self.water.invalidate_geometry();
        Ok(())
    }

    /// Puts a solid at `world_from_local` now, without moving it there (no velocity).
    pub fn place_solid(&mut self, id: SolidId, world_from_local: Isometry3<f32>) -> Result<()> {
        check_iso(&world_from_local)?;
        let s = self.solid_mut(id)?;
        s.motion.prev = world_from_local;
        s.motion.target = world_from_local;
        self.water.invalidate_geometry();
        Ok(())
    }

    /// `set_solid_transform` from a 4x4 matrix in the given layout; rejects non-rigid matrices.
    pub fn set_solid_transform_matrix(
        &mut self,
        id: SolidId,
        m: &[f32; 16],
        layout: MatrixLayout,
    ) -> Result<()> {
        let iso = rigid_from_matrix(&matrix_from_slice(m, layout))?;
        self.solid_mut(id)?;
        self.set_solid_transform(id, iso)
    }

    /// Current target transform of a solid.
    pub fn solid_transform(&self, id: SolidId) -> Result<Isometry3<f32>> {
        self.water
            .solids
            .iter()
            .find(|s| s.id == id.0)
            .map(|s| s.motion.target)
            .ok_or_else(|| {
                Error::not_found(format!("no solid with id {} in this simulation", id.0))
            })
    }

    pub fn remove_solid(&mut self, id: SolidId) -> Result<()> {
        let before = self.water.solids.len();
        self.water.solids.retain(|s| s.id != id.0);
        if self.water.solids.len() == before {
            return Err(Error::not_found(format!(
                "no solid with id {} in this simulation",
                id.0
            )));
        }
        self.tracks.retain(|(w, _)| *w != Animated::Solid(id));
        self.water.invalidate_geometry();
        Ok(())
    }

    /// Moves a solid by a script from now on: it is placed at `track.at(now)` at once, then every step
    /// sweeps it to `track.at(end of step)`. Replaces any transform the host sets.
    pub fn animate_solid(&mut self, id: SolidId, track: Track) -> Result<()> {
        track.validate()?;
        let now = track.at(self.water.time as f32);
        self.place_solid(id, now)?;
        self.tracks.retain(|(w, _)| *w != Animated::Solid(id));
        self.tracks.push((Animated::Solid(id), track));
        Ok(())
    }

    /// Moves an emitter by a script from now on (see `animate_solid`).
    pub fn animate_emitter(&mut self, id: EmitterId, track: Track) -> Result<()> {
        track.validate()?;
        let now = track.at(self.water.time as f32);
        let e = self.emitter_mut(id)?;
        e.motion = Motion::fixed(now);
        e.desc.transform = now;
        self.tracks.retain(|(w, _)| *w != Animated::Emitter(id));
        self.tracks.push((Animated::Emitter(id), track));
        Ok(())
    }

    /// Whether `p` is inside any solid, by exact geometry (for checks).
    pub fn inside_solid(&self, p: impl Into<Vec3>) -> bool {
        SolidsAt::new(&self.water.solids, 1.0, 1.0).inside_exact(&p.into())
    }

    pub fn add_emitter(&mut self, desc: EmitterDesc) -> Result<EmitterId> {
        self.simulated("add_emitter")?;
        desc.validate()?;
        let id = self.new_id();
        self.water.emitters.push(Emitter {
            id,
            desc,
            motion: Motion::fixed(desc.transform),
            carry: 0.0,
            emitted: 0,
        });
        Ok(EmitterId(id))
    }

    fn emitter_mut(&mut self, id: EmitterId) -> Result<&mut Emitter> {
        self.water
            .emitters
            .iter_mut()
            .find(|e| e.id == id.0)
            .ok_or_else(|| {
                Error::not_found(format!("no emitter with id {} in this simulation", id.0))
            })
    }

    /// Where the emitter is at the end of the next step; it moves there over the step.
    pub fn set_emitter_transform(
        &mut self,
        id: EmitterId,
        world_from_local: Isometry3<f32>,
    ) -> Result<()> {
        check_iso(&world_from_local)?;
        let e = self.emitter_mut(id)?;
        e.motion.target = world_from_local;
        e.desc.transform = world_from_local;
        Ok(())
    }

    /// Turns an emitter on or off.
    pub fn set_emitter_enabled(&mut self, id: EmitterId, enabled: bool) -> Result<()> {
        self.emitter_mut(id)?.desc.enabled = enabled;
        Ok(())
    }

    pub fn remove_emitter(&mut self, id: EmitterId) -> Result<()> {
        self.emitter_mut(id)?;
        self.water.emitters.retain(|e| e.id != id.0);
        self.tracks.retain(|(w, _)| *w != Animated::Emitter(id));
        Ok(())
    }

    /// Water entering this world box is removed (outflow).
    pub fn add_kill_box(
        &mut self,
        min: impl Into<Vec3>,
        max: impl Into<Vec3>,
    ) -> Result<KillRegionId> {
        self.simulated("add_kill_box")?;
        let (min, max) = (vec3("box min", min)?, vec3("box max", max)?);
        check_box(min, max)?;
        let id = self.new_id();
        self.water.kills.push(KillRegion { id, min, max });
        Ok(KillRegionId(id))
    }

    pub fn remove_kill_region(&mut self, id: KillRegionId) -> Result<()> {
        let before = self.water.kills.len();
        self.water.kills.retain(|k| k.id != id.0);
        if before == self.water.kills.len() {
            return Err(Error::not_found(format!(
                "no kill region with id {} in this simulation",
                id.0
            )));
        }
        Ok(())
    }

    pub fn add_force_field(&mut self, field: ForceField) -> Result<ForceFieldId> {
        self.simulated("add_force_field")?;
        field.validate()?;
        let id = self.new_id();
        self.water.fields.push((id, field));
        Ok(ForceFieldId(id))
    }

    /// Replaces a force field's parameters (e.g. to animate it).
    pub fn set_force_field(&mut self, id: ForceFieldId, field: ForceField) -> Result<()> {
        field.validate()?;
        let slot = self
            .water
            .fields
            .iter_mut()
            .find(|(i, _)| *i == id.0)
            .ok_or_else(|| {
                Error::not_found(format!(
                    "no force field with id {} in this simulation",
                    id.0
                ))
            })?;
        slot.1 = field;
        Ok(())
    }

    pub fn remove_force_field(&mut self, id: ForceFieldId) -> Result<()> {
        let before = self.water.fields.len();
        self.water.fields.retain(|(i, _)| *i != id.0);
        if before == self.water.fields.len() {
            return Err(Error::not_found(format!(
                "no force field with id {} in this simulation",
                id.0
            )));
        }
        Ok(())
    }

    /// Sets gravity (m/s^2).
    pub fn set_gravity(&mut self, g: impl Into<Vec3>) -> Result<()> {
        self.water.gravity = vec3("gravity", g)?;
        self.desc.gravity = self.water.gravity.into();
        Ok(())
    }

    /// The water as the foam stages see it (valid until the next mutating call).
    pub fn water(&self) -> WaterFrame<'_> {
        frame_of(&self.water, self.last_dt)
    }

    /// The foam particles after the last step.
    pub fn foam(&self) -> &FoamSet {
        &self.foam.set
    }

    /// Comparison mode (`compare_baseline`): the foam born with `foam()`, advected without the
    /// angular term.
    pub fn baseline_foam(&self) -> Option<&FoamSet> {
        self.foam.baseline.as_ref()
    }

    /// Angular velocity of each water particle (Eq. 13), aligned with `water()`; empty when the
    /// angular stage is off.
    pub fn water_angular_velocities(&self) -> &[Vec3] {
        &self.foam.angular.omega
    }

    /// Adds a foam particle by hand (surface foam, full lifespan; in comparison mode to both sets);
    /// returns its id. For hosts that seed foam themselves, and for tests of the foam kinds.
    pub fn add_foam(&mut self, x: impl Into<Vec3>, v: impl Into<Vec3>) -> Result<u64> {
        let (x, v) = (vec3("foam position", x)?, vec3("foam velocity", v)?);
        if self.foam.set.len() >= self.desc.foam.max_foam_particles as usize {
            return Err(Error::new(
                crate::ErrorKind::CapacityExceeded,
                format!(
                    "max_foam_particles = {} reached",
                    self.desc.foam.max_foam_particles
                ),
            ));
        }
        let life = self.desc.foam.lifetime;
        let id = self.foam.push(x, v, crate::foam::SURFACE, life);
        // In comparison mode its twin is born in the baseline set too.
        if self.desc.foam.compare_baseline {
            self.foam
                .push_baseline(x, v, crate::foam::SURFACE, life, id);
        }
        Ok(id)
    }

    /// The measures of the paper's claim (`foam::metrics`) for the foam and, in comparison mode,
    /// the comparison set, taken now against the last step's water and screen maps, with the
    /// current camera and the default axis (`MetricsAxis::for_domain`: the vertical line through
    /// the domain's centre). Equal to `stats().foam.metrics` when `FoamParams::metrics` is on and
    /// the camera has not changed since the step; works with it off too (measures on demand).
    pub fn foam_metrics(&self) -> (FoamMetrics, Option<FoamMetrics>) {
        let frame = self.water();
        self.foam_metrics_about(&MetricsAxis::for_frame(&frame))
    }

    /// `foam_metrics` about another axis (for the symmetry measure).
    pub fn foam_metrics_about(&self, axis: &MetricsAxis) -> (FoamMetrics, Option<FoamMetrics>) {
        let frame = self.water();
        self.foam
            .measure(&self.exec, &frame, self.camera.as_ref(), axis)
    }

    /// The screen maps of the last step (None before a camera is set).
    pub fn screen_maps(&self) -> Option<&ScreenMaps> {
        self.foam.maps.as_ref()
    }

    /// The camera the foam is found from (the host's, set every frame it moves).
    pub fn set_camera(&mut self, camera: Camera) {
        self.camera = Some(camera);
    }

    /// No camera: no new foam is found (the foam there is still advected and dissolves).
    pub fn clear_camera(&mut self) {
        self.camera = None;
    }

    pub fn camera(&self) -> Option<&Camera> {
        self.camera.as_ref()
    }

    /// Number of water particles.
    pub fn water_count(&self) -> usize {
        self.water.p.len()
    }
}

fn frame_of(w: &Flip, dt: f32) -> WaterFrame<'_> {
    let p = &w.p;
    WaterFrame {
        positions: &p.x,
        velocities: &p.v,
        forces: &p.force,
        accelerations: &p.accel,
        ids: &p.id,
        particle_mass: w.particle_mass(),
        particle_radius: w.particle_radius(),
        cell_size: w.dims.dx,
        dt,
        gravity: w.gravity,
        velocity_field: &w.grid,
        boundary: w,
        near_surface: if w.near_surface.len() == p.x.len() {
            &w.near_surface
        } else {
            &[]
        },
        domain_min: w.dims.origin,
        domain_max: w.dims.max_corner(),
    }
}
