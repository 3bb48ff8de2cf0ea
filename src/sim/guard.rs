//! The numerical guard: a step that leaves a non-finite value, or a water speed above
//! `SPEED_BOUND` cells per step (`SPEED_BOUND * cell_size / dt`), is undone and refused with
//! `ErrorKind::Numerical`. The state is copied before every step into buffers kept between steps.
//! Also the state hash, to check that a refused call changed nothing.

use super::{Simulation, StepStats};
use crate::error::{Error, Result};
use crate::foam::{FoamSet, FoamStage};
use crate::math::Vec3;
use crate::par::{Exec, CHUNK};
use crate::water::undo::WaterUndo;

/// Largest water speed a step may leave, in cells per step (the grid's CFL speed cell_size / dt):
/// 100 is about 6 times what `max_substeps` = 8 at `max_cfl` = 2 resolves.
pub const SPEED_BOUND: f32 = 100.0;

/// The state before the step being taken.
#[derive(Default)]
pub(super) struct Undo {
    water: WaterUndo,
    foam: FoamStage,
    stats: StepStats,
    last_dt: f32,
}

/// The first bad particle of a set: `(index, what)`.
fn first_bad(
    exec: &Exec,
    x: &[Vec3],
    v: &[Vec3],
    bound: Option<f32>,
) -> Option<(usize, &'static str)> {
    let b2 = bound.map(|b| b * b);
    exec.map_ranges(x.len(), CHUNK, |r| {
        r.into_iter().find_map(|i| {
            let (xi, vi) = (&x[i], &v[i]);
            if !xi.iter().all(|c| c.is_finite()) {
                Some((i, "position"))
            } else if !vi.iter().all(|c| c.is_finite()) {
                Some((i, "velocity"))
            } else if b2.is_some_and(|b2| vi.norm_squared() > b2) {
                Some((i, "speed"))
            } else {
                None
            }
        })
    })
    .into_iter()
    .flatten()
    .next()
}

/// The first non-finite vector of `v`.
fn first_non_finite(exec: &Exec, v: &[Vec3]) -> Option<usize> {
    exec.map_ranges(v.len(), CHUNK, |r| {
        r.into_iter().find(|&i| !v[i].iter().all(|c| c.is_finite()))
    })
    .into_iter()
    .flatten()
    .next()
}

fn fmt3(v: &Vec3) -> String {
    format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2])
}

impl Simulation {
    /// Copies the state before a step.
    pub(super) fn save_for_undo(&mut self) {
        let u = &mut self.undo;
        self.water.save_into(&self.exec, &mut u.water);
        self.foam.save_into(&mut u.foam);
        u.stats = self.stats;
        u.last_dt = self.last_dt;
    }

    /// Puts the state back as it was before the step.
    pub(super) fn undo_step(&mut self) {
        let u = &mut self.undo;
        self.water.restore_from(&mut u.water);
        std::mem::swap(&mut self.foam, &mut u.foam);
        self.stats = u.stats;
        self.last_dt = u.last_dt;
    }

    fn refuse(&self, dt: f32, what: String) -> Error {
        Error::numerical(format!(
            "step refused (dt = {dt} s, step {}): {what}; the step was undone and the simulation is as before it: step with a smaller dt, or look at what drives the water there (force fields, gravity, a solid that jumped: put it there with place_solid)",
            self.water.steps + 1
        ))
    }

    /// The water after the water step: finite, and no faster than the bound (spume's own water).
    pub(super) fn check_water(&self, dt: f32) -> Result<()> {
        let w = &self.water;
        let dx = w.dims.dx;
        let bound = (!w.is_host_fed()).then_some(SPEED_BOUND * dx / dt);
        let p = &w.p;
        if let Some((i, what)) = first_bad(&self.exec, &p.x, &p.v, bound) {
            let (x, v) = (p.x[i], p.v[i]);
            let msg = if what == "position" {
                format!(
                    "water particle {i} (id {}) has a non-finite position {} (velocity {})",
                    p.id[i],
                    fmt3(&x),
                    fmt3(&v)
                )
            } else {
                let c = w.dims.cell_of(&x);
                let at = format!(
                    "(id {}) at {} m, cell ({}, {}, {}),",
                    p.id[i],
                    fmt3(&x),
                    c[0],
                    c[1],
                    c[2]
                );
                if what == "speed" {
                    format!(
                        "water particle {i} {at} has speed {:.4e} m/s, above the guard's bound {SPEED_BOUND} * cell_size / dt = {:.4e} m/s",
                        v.norm(),
                        bound.unwrap_or(f32::INFINITY)
                    )
                } else {
                    format!(
                        "water particle {i} {at} has a non-finite velocity {}",
                        fmt3(&v)
                    )
                }
            };
            return Err(self.refuse(dt, msg));
        }
        for a in 0..3 {
            let g = &w.grid.c[a];
            let bad = self
                .exec
                .map_ranges(g.len(), CHUNK, |r| {
                    r.into_iter().find(|&f| !g[f].is_finite())
                })
                .into_iter()
                .flatten()
                .next();
            if let Some(f) = bad {
                let n = w.dims.face_n(a);
                let ijk = [f % n[0], (f / n[0]) % n[1], f / (n[0] * n[1])];
                return Err(self.refuse(
                    dt,
                    format!(
                        "the grid velocity's {} component at face ({}, {}, {}) is {}",
                        ["x", "y", "z"][a],
                        ijk[0],
                        ijk[1],
                        ijk[2],
                        g[f]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The foam and the angular momentum after the foam step.
    pub(super) fn check_foam(&self, dt: f32) -> Result<()> {
        let w = &self.water;
        let bound = (!w.is_host_fed()).then_some(SPEED_BOUND * w.dims.dx / dt);
        let sets = std::iter::once(("foam", &self.foam.set))
            .chain(self.foam.baseline.as_ref().map(|b| ("comparison foam", b)));
        for (name, s) in sets {
            if let Some((i, what)) = first_bad(&self.exec, &s.x, &s.v, bound) {
                let (x, v) = (s.x[i], s.v[i]);
                let msg = match what {
                    "speed" => format!(
                        "{name} particle {i} (id {}) at {} m has speed {:.4e} m/s, above the guard's bound {SPEED_BOUND} * cell_size / dt = {:.4e} m/s",
                        s.id[i],
                        fmt3(&x),
                        v.norm(),
                        bound.unwrap_or(f32::INFINITY)
                    ),
                    _ => format!(
                        "{name} particle {i} (id {}) has a non-finite {what}: position {}, velocity {}",
                        s.id[i],
                        fmt3(&x),
                        fmt3(&v)
                    ),
                };
                return Err(self.refuse(dt, msg));
            }
        }
        let p = &w.p;
        for (name, v) in [
            ("angular momentum L", &p.aux),
            ("angular velocity omega", &self.foam.angular.omega),
        ] {
            if let Some(i) = first_non_finite(&self.exec, v) {
                let at =
                    p.x.get(i)
                        .map_or(String::new(), |x| format!(" at {} m", fmt3(x)));
                return Err(self.refuse(
                    dt,
                    format!(
                        "the {name} of water particle {i}{at} is not finite: {}",
                        fmt3(&v[i])
                    ),
                ));
            }
        }
        Ok(())
    }

    /// A hash of the simulation's state: every water and foam particle attribute, the grid
    /// velocity, the screen maps, the solids' and emitters' motion, time and step count (not the
    /// timings), and the scene's settings (camera, emitters, kill regions, force fields, scripted
    /// motions, the next ids, the guard switch, the host's pending frame). Equal hashes before and
    /// after a refused call show it changed nothing (`tests/fuzz_capi.rs` checks every call).
    pub fn state_hash(&self) -> u64 {
        let mut h = Hasher(0x243f_6a88_85a3_08d3);
        let w = &self.water;
        let p = &w.p;
        h.u64(self.next_object as u64);
        h.u64(self.guard_on as u64);
        h.debug(&self.camera);
        h.debug(&self.tracks);
        h.debug(&w.kills);
        h.debug(&w.fields);
        for e in &w.emitters {
            h.debug(&e.desc);
        }
        h.u64(w.solids.len() as u64);
        w.hash_host(&mut |word| h.u64(word));
        h.u64(w.time.to_bits());
        h.u64(w.steps);
        h.f32(&[self.last_dt]);
        h.vec3(&p.x);
        h.vec3(&p.v);
        h.vec3(&p.force);
        h.f32(&p.accel);
        h.u64s(&p.id);
        h.vec3(&p.aux);
        h.u64(p.affine.len() as u64);
        for a in &p.affine {
            h.vec3(a);
        }
        h.u64(w.near_surface.len() as u64);
        for &b in &w.near_surface {
            h.u64(b as u64);
        }
        for c in &w.grid.c {
            h.f32(c);
        }
        h.vec3(&[w.gravity]);
        for s in &w.solids {
            h.u64(s.id as u64);
            for m in [&s.motion.prev, &s.motion.target] {
                h.f32(m.translation.vector.as_slice());
                h.f32(m.rotation.coords.as_slice());
            }
        }
        for e in &w.emitters {
            h.u64(e.id as u64);
            h.u64(e.emitted);
            h.u64(e.carry.to_bits());
            h.u64(e.desc.enabled as u64);
            for m in [&e.motion.prev, &e.motion.target] {
                h.f32(m.translation.vector.as_slice());
                h.f32(m.rotation.coords.as_slice());
            }
        }
        let f = &self.foam;
        h.foam(&f.set);
        if let Some(b) = &f.baseline {
            h.foam(b);
        }
        h.vec3(&f.angular.omega);
        if let Some(m) = &f.maps {
            h.u64(m.nx as u64);
            h.u64(m.ny as u64);
            h.f32(&m.depth);
            h.f32(&m.accel);
            h.f32(&m.curvature);
            for &o in &m.owner {
                h.u64(o as u64);
            }
            for &c in &m.candidates {
                h.u64(c as u64);
            }
        }
        h.0
    }
}

/// A word-at-a-time mixing hash (FxHash's step with a final avalanche per word).
struct Hasher(u64);

impl Hasher {
    fn u64(&mut self, w: u64) {
        self.0 = (self.0.rotate_left(5) ^ w).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    /// Small settings (cameras, force fields, ...): their Debug text, which prints every f32 so
    /// that it reads back bit for bit.
    fn debug(&mut self, v: &impl std::fmt::Debug) {
        let s = format!("{v:?}");
        self.u64(s.len() as u64);
        for c in s.as_bytes().chunks(8) {
            let mut w = [0u8; 8];
            w[..c.len()].copy_from_slice(c);
            self.u64(u64::from_le_bytes(w));
        }
    }
    fn u64s(&mut self, ws: &[u64]) {
        self.u64(ws.len() as u64);
        for &w in ws {
            self.u64(w);
        }
    }
    fn f32(&mut self, v: &[f32]) {
        self.u64(v.len() as u64);
        for &c in v {
            self.u64(c.to_bits() as u64);
        }
    }
    fn vec3(&mut self, v: &[Vec3]) {
        self.u64(v.len() as u64);
        for p in v {
            for &c in p.iter() {
                self.u64(c.to_bits() as u64);
            }
        }
    }
    fn foam(&mut self, s: &FoamSet) {
        self.vec3(&s.x);
        self.vec3(&s.v);
        self.f32(&s.life);
        self.f32(&s.angular_speed);
        self.vec3(&s.spin);
        self.u64s(&s.id);
        for (&k, &l) in s.kind.iter().zip(&s.label) {
            self.u64(((k as u64) << 32) | l as u64);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{ErrorKind, SimDesc, Simulation};

    fn tank() -> Simulation {
        let mut sim = Simulation::new(SimDesc {
            domain_max: [0.5, 0.5, 0.5],
            cell_size: 1.0 / 16.0,
            worker_count: 1,
            ..Default::default()
        })
        .unwrap();
        sim.add_fluid_box([0.0, 0.0, 0.0], [0.5, 0.2, 0.5], [0.0; 3])
            .unwrap();
        sim.step(0.01).unwrap();
        sim
    }

    #[test]
    fn a_nan_velocity_is_refused_with_its_particle_and_undone() {
        let mut sim = tank();
        sim.water.p.v[7].y = f32::NAN;
        let before = sim.state_hash();
        let e = sim.step(0.01).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Numerical);
        assert!(e.message.contains("non-finite"), "{}", e.message);
        assert_eq!(sim.state_hash(), before);
        assert!(sim.water.p.v[7].y.is_nan());
        // Repaired, it steps again.
        sim.water.p.v[7].y = 0.0;
        sim.step(0.01).unwrap();
    }

    #[test]
    fn a_nan_foam_particle_is_refused_and_undone() {
        let mut sim = tank();
        sim.add_foam([0.25, 0.3, 0.25], [0.0; 3]).unwrap();
        sim.foam.set.x[0].x = f32::NAN;
        let before = sim.state_hash();
        let e = sim.step(0.01).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Numerical);
        assert!(e.message.contains("foam particle 0"), "{}", e.message);
        assert_eq!(sim.state_hash(), before);
        assert!(sim.foam.set.x[0].x.is_nan());
    }
}
