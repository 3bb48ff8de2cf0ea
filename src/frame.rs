//! WaterFrame: the read-only view of the water that every foam stage takes. It depends on nothing
//! in `water/`, so the foam side can run on water the host simulates itself.

use crate::math::Vec3;

/// A velocity field that can be sampled anywhere (the FLIP grid, or a host's own).
pub trait VelocityField: Sync {
    fn sample(&self, p: &Vec3) -> Vec3;
}

/// Solids and domain walls, for keeping secondary particles out of them.
pub trait Boundary: Sync {
    /// Moves points out of solids and inside the domain; velocity into a surface is removed.
    fn keep_inside(&self, x: &mut [Vec3], v: &mut [Vec3]);
}

/// The water at the end of a step.
#[derive(Clone, Copy)]
pub struct WaterFrame<'a> {
    pub positions: &'a [Vec3],
    pub velocities: &'a [Vec3],
    /// Non-gravitational force m (v(t+dt) - v(t)) / dt - m g (N).
    pub forces: &'a [Vec3],
    /// |v(t+dt) - v(t)| / dt (m/s^2), Sec. 3.1.1.
    pub accelerations: &'a [f32],
    /// Stable ids, unique over the simulation's life.
    pub ids: &'a [u64],
    /// Mass of one water particle (kg).
    pub particle_mass: f32,
    /// Radius of one water particle (m).
    pub particle_radius: f32,
    /// Grid cell size (m).
    pub cell_size: f32,
    /// The step that produced this frame (s).
    pub dt: f32,
    pub gravity: Vec3,
    pub velocity_field: &'a dyn VelocityField,
    pub boundary: &'a dyn Boundary,
    /// Per particle: may be seen by a camera outside the water (near air, a wall or a solid).
    /// Empty = unknown: every particle is splatted.
    pub near_surface: &'a [bool],
    /// The simulated box (m).
    pub domain_min: Vec3,
    pub domain_max: Vec3,
}

impl WaterFrame<'_> {
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
    /// Volume one water particle stands for (m^3): the cube whose half-diagonal is its radius
    /// (the solver's radius is half the diagonal of a particle's share of a cell).
    pub fn particle_volume(&self) -> f32 {
        (2.0 * self.particle_radius / 3f32.sqrt()).powi(3)
    }
}
