//! Emitters (box, sphere, cylinder sources with a velocity and a volume rate, each with its own rigid
//! motion, as the rotating emitter of the paper's Fig. 10) and kill regions (outflow).

use crate::error::{check_finite, Error, Result};
use crate::math::motion::Motion;
use crate::math::rng::{hash4, stream, unit3};
use crate::math::{Isometry3, Point3, Vec3};

/// Source shape in the emitter's local frame, centred on its origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EmitterShape {
    Box {
        half_extents: Vec3,
    },
    Sphere {
        radius: f32,
    },
    /// Axis along local y.
    Cylinder {
        radius: f32,
        half_height: f32,
    },
}

/// An emitter as the host describes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterDesc {
    pub shape: EmitterShape,
    /// World from local; set again each step to move the emitter.
    pub transform: Isometry3<f32>,
    /// Velocity of the emitted water in the emitter's local frame (m/s); the emitter's own motion
    /// is added.
    pub velocity: Vec3,
    /// Water volume emitted per second (m^3/s).
    pub rate: f32,
    pub enabled: bool,
}

impl Default for EmitterDesc {
    fn default() -> Self {
        EmitterDesc {
            shape: EmitterShape::Sphere { radius: 0.05 },
            transform: Isometry3::identity(),
            velocity: Vec3::zeros(),
            rate: 0.0,
            enabled: true,
        }
    }
}

impl EmitterDesc {
    pub fn validate(&self) -> Result<()> {
        check_finite("emitter velocity", self.velocity.as_slice())?;
        check_finite("emitter rate", &[self.rate])?;
        check_finite(
            "emitter transform",
            self.transform.translation.vector.as_slice(),
        )?;
        check_finite(
            "emitter rotation",
            self.transform.rotation.coords.as_slice(),
        )?;
        if self.rate < 0.0 {
            return Err(Error::invalid(format!(
                "emitter rate must be >= 0 m^3/s, got {}",
                self.rate
            )));
        }
        let pos = |what: &str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(format!(
                    "emitter {what} must be finite and > 0 m, got {v}"
                )))
            }
        };
        match self.shape {
            EmitterShape::Box { half_extents: h } => {
                pos("half extent x", h.x)?;
                pos("half extent y", h.y)?;
                pos("half extent z", h.z)?;
            }
            EmitterShape::Sphere { radius } => pos("radius", radius)?,
            EmitterShape::Cylinder {
                radius,
                half_height,
            } => {
                pos("radius", radius)?;
                pos("half height", half_height)?;
            }
        }
        Ok(())
    }
}

/// A live emitter.
#[derive(Clone, Debug)]
pub struct Emitter {
    pub id: u32,
    pub desc: EmitterDesc,
    pub motion: Motion,
    /// Fraction of a particle owed from earlier substeps.
    pub carry: f64,
    /// Particles emitted so far (a counter for the random numbers).
    pub emitted: u64,
}

impl EmitterShape {
    /// A point uniformly distributed in the shape from three uniforms (rejection-free).
    fn sample(&self, u: [f32; 3]) -> Vec3 {
        match *self {
            EmitterShape::Box { half_extents: h } => Vec3::new(
                (2.0 * u[0] - 1.0) * h.x,
                (2.0 * u[1] - 1.0) * h.y,
                (2.0 * u[2] - 1.0) * h.z,
            ),
            EmitterShape::Sphere { radius } => {
                let r = radius * u[0].cbrt();
                let cz = 2.0 * u[1] - 1.0;
                let s = (1.0 - cz * cz).max(0.0).sqrt();
                let ph = 2.0 * std::f32::consts::PI * u[2];
                Vec3::new(r * s * ph.cos(), r * s * ph.sin(), r * cz)
            }
            EmitterShape::Cylinder {
                radius,
                half_height,
            } => {
                let r = radius * u[0].sqrt();
                let ph = 2.0 * std::f32::consts::PI * u[1];
                Vec3::new(r * ph.cos(), (2.0 * u[2] - 1.0) * half_height, r * ph.sin())
            }
        }
    }
}

impl Emitter {
    /// New particles (position, velocity) for a substep from fraction `s0` to `s1` of a step of
    /// `dt` seconds, handed to `take` in order; `particle_volume` is the volume one particle
    /// stands for. When `take` returns false (the water budget is full) the rest of the substep's
    /// particles are not made, and their number is returned. Each particle's random stream is its
    /// index, so the particles that are made are the same either way.
    pub fn emit(
        &mut self,
        seed: u64,
        s1: f32,
        dt_sub: f32,
        dt: f32,
        particle_volume: f32,
        mut take: impl FnMut(Vec3, Vec3) -> bool,
    ) -> usize {
        if !self.desc.enabled || self.desc.rate <= 0.0 {
            return 0;
        }
        let want = self.carry + (self.desc.rate as f64 * dt_sub as f64) / particle_volume as f64;
        let n = want.floor();
        self.carry = want - n;
        let n = (n as usize).min(10_000_000);
        let t = self.motion.at(s1);
        let (lin, ang) = self.motion.velocities(dt);
        let base_v = t.rotation * self.desc.velocity;
        let first = self.emitted;
        self.emitted += n as u64;
        for k in 0..n {
            let h = hash4(seed, stream::EMIT, self.id as u64, first + k as u64);
            let local = self.desc.shape.sample(unit3(h));
            let x = (t * Point3::from(local)).coords;
            let v = base_v + lin + ang.cross(&(x - t.translation.vector));
            if !take(x, v) {
                return n - k - 1;
            }
        }
        0
    }
}

/// Particles entering this world-space box are removed (outflow).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KillRegion {
    pub id: u32,
    pub min: Vec3,
    pub max: Vec3,
}

impl KillRegion {
    #[inline]
    pub fn contains(&self, p: &Vec3) -> bool {
        p.x >= self.min.x
            && p.y >= self.min.y
            && p.z >= self.min.z
            && p.x <= self.max.x
            && p.y <= self.max.y
            && p.z <= self.max.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emits_the_rate_in_the_shape() {
        let mut e = Emitter {
            id: 1,
            desc: EmitterDesc {
                shape: EmitterShape::Cylinder {
                    radius: 0.1,
                    half_height: 0.2,
                },
                transform: Isometry3::translation(1.0, 2.0, 3.0),
                velocity: Vec3::new(0.0, -1.0, 0.0),
                rate: 0.001,
                enabled: true,
            },
            motion: Motion::fixed(Isometry3::translation(1.0, 2.0, 3.0)),
            carry: 0.0,
            emitted: 0,
        };
        let pv = 1e-6;
        let mut total = 0;
        for _ in 0..100 {
            let mut ps = Vec::new();
            e.emit(3, 1.0, 0.01, 0.01, pv, |x, v| {
                ps.push((x, v));
                true
            });
            for (x, v) in &ps {
                let l = x - Vec3::new(1.0, 2.0, 3.0);
                assert!((l.x * l.x + l.z * l.z).sqrt() <= 0.1 + 1e-5 && l.y.abs() <= 0.2 + 1e-5);
                assert_eq!(*v, Vec3::new(0.0, -1.0, 0.0));
            }
            total += ps.len();
        }
        // 0.001 m^3/s * 1 s / 1e-6 m^3 = 1000 particles, carried fractions exact to one particle
        assert!((total as i64 - 1000).abs() <= 1, "{total}");
    }

    fn jet(rate: f32) -> Emitter {
        Emitter {
            id: 1,
            desc: EmitterDesc {
                shape: EmitterShape::Sphere { radius: 0.1 },
                transform: Isometry3::identity(),
                velocity: Vec3::zeros(),
                rate,
                enabled: true,
            },
            motion: Motion::fixed(Isometry3::identity()),
            carry: 0.0,
            emitted: 0,
        }
    }

    /// A full budget stops the making (a fuzzed rate made 10 M particles a substep to drop, 16 s
    /// a step), and the particles that are made are those an unstopped emitter makes.
    #[test]
    fn a_full_budget_stops_the_making_and_keeps_the_streams() {
        let (mut a, mut b) = (jet(1e3), jet(1e3));
        let mut offered = Vec::new();
        let rest = a.emit(7, 1.0, 0.01, 0.01, 1e-6, |x, _| {
            offered.push(x);
            offered.len() < 10
        });
        // 1e3 m^3/s * 0.01 s / 1e-6 m^3: about 1e7 particles; 10 offered, the rest not made but
        // counted (and the stream index moved past them all).
        assert_eq!(offered.len(), 10);
        assert!(a.emitted >= 9_999_990, "{}", a.emitted);
        assert_eq!(offered.len() + rest, a.emitted as usize);
        let mut all = Vec::new();
        b.emit(7, 1.0, 0.01, 0.01, 1e-6, |x, _| {
            all.push(x);
            all.len() < 1000
        });
        assert_eq!(offered[..], all[..10]);
        // The next substep starts where an unstopped emitter's would.
        assert_eq!(a.emitted, b.emitted);
    }
}
