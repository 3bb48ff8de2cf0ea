//! The water's state copied before a step, so that a refused step (the numerical guard) can be
//! undone exactly. Buffers are kept between steps: taking the copy is a memcpy, not an allocation.

use super::host::HostState;
use super::particles::Particles;
use super::solids::Solid;
use super::{emitters::Emitter, Flip, Geometry};
use crate::math::Vec3;
use crate::par::{par_copy, Exec};
use std::sync::Arc;

/// Everything a step changes that a later step or a reader sees (scratch buffers excluded).
#[derive(Default)]
pub struct WaterUndo {
    p: Particles,
    near_surface: Vec<bool>,
    grid: [Vec<f32>; 3],
    grid_valid: bool,
    pressure: Vec<f32>,
    geometry: Option<Arc<Geometry>>,
    solids: Vec<Solid>,
    emitters: Vec<Emitter>,
    next_id: u64,
    time: f64,
    steps: u64,
    host: Option<HostState>,
    host_radius: f32,
}

/// Copies `src` into `dst`. `outputs`: force and accel are moved to `dst` instead (by swapping)
/// and left in `src` as buffers of the right length with stale contents: the water step
/// overwrites both for every particle (force with v(t) at its start, both at its end) before
/// anything reads them.
fn copy_particles(exec: &Exec, dst: &mut Particles, src: &mut Particles, outputs: bool) {
    // Exhaustive: a new attribute must be copied here too.
    let Particles {
        x,
        v,
        force,
        accel,
        id,
        aux,
        affine,
    } = src;
    par_copy(exec, &mut dst.x, x);
    par_copy(exec, &mut dst.v, v);
    par_copy(exec, &mut dst.id, id);
    par_copy(exec, &mut dst.aux, aux);
    par_copy(exec, &mut dst.affine, affine);
    let n = x.len();
    if outputs {
        std::mem::swap(&mut dst.force, force);
        std::mem::swap(&mut dst.accel, accel);
        force.resize(n, Vec3::zeros());
        accel.resize(n, 0.0);
    } else {
        par_copy(exec, &mut dst.force, force);
        par_copy(exec, &mut dst.accel, accel);
    }
}

impl Flip {
    /// Copies the state into `u` (reusing its buffers); the step's outputs are moved, not copied
    /// (see `copy_particles`): only a step may follow, or `restore_from`.
    pub fn save_into(&mut self, exec: &Exec, u: &mut WaterUndo) {
        let outputs = !self.is_host_fed();
        copy_particles(exec, &mut u.p, &mut self.p, outputs);
        u.near_surface.clone_from(&self.near_surface);
        for a in 0..3 {
            par_copy(exec, &mut u.grid[a], &self.grid.c[a]);
        }
        u.grid_valid = self.grid_valid;
        par_copy(exec, &mut u.pressure, &self.pressure.pressure);
        u.geometry.clone_from(&self.geometry);
        u.solids.clone_from(&self.solids);
        u.emitters.clone_from(&self.emitters);
        u.next_id = self.next_id;
        u.time = self.time;
        u.steps = self.steps;
        u.host.clone_from(&self.host);
        u.host_radius = self.host_radius;
    }

    /// Puts back the state saved in `u` (by swapping buffers: `u` is left with the refused one).
    pub fn restore_from(&mut self, u: &mut WaterUndo) {
        std::mem::swap(&mut self.p, &mut u.p);
        std::mem::swap(&mut self.near_surface, &mut u.near_surface);
        for a in 0..3 {
            std::mem::swap(&mut self.grid.c[a], &mut u.grid[a]);
        }
        self.grid_valid = u.grid_valid;
        std::mem::swap(&mut self.pressure.pressure, &mut u.pressure);
        self.geometry.clone_from(&u.geometry);
        std::mem::swap(&mut self.solids, &mut u.solids);
        std::mem::swap(&mut self.emitters, &mut u.emitters);
        self.next_id = u.next_id;
        self.time = u.time;
        self.steps = u.steps;
        std::mem::swap(&mut self.host, &mut u.host);
        self.host_radius = u.host_radius;
    }
}
