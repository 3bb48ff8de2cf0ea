//! The water's state copied before a step, so that a refused step (the numerical guard) can be
//! undone exactly. Buffers are kept between steps: taking the copy is a memcpy, not an allocation.

use super::host::HostState;
use super::particles::Particles;
use super::solids::Solid;
use super::{emitters::Emitter, Flip, Geometry};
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

fn copy_particles(dst: &mut Particles, src: &Particles) {
    // Exhaustive: a new attribute must be copied here too.
    let Particles {
        x,
        v,
        v_prev,
        force,
        accel,
        id,
        aux,
        affine,
    } = src;
    dst.x.clone_from(x);
    dst.v.clone_from(v);
    dst.v_prev.clone_from(v_prev);
    dst.force.clone_from(force);
    dst.accel.clone_from(accel);
    dst.id.clone_from(id);
    dst.aux.clone_from(aux);
    dst.affine.clone_from(affine);
}

impl Flip {
    /// Copies the state into `u` (reusing its buffers).
    pub fn save_into(&self, u: &mut WaterUndo) {
        copy_particles(&mut u.p, &self.p);
        u.near_surface.clone_from(&self.near_surface);
        for a in 0..3 {
            u.grid[a].clone_from(&self.grid.c[a]);
        }
        u.grid_valid = self.grid_valid;
        u.pressure.clone_from(&self.pressure.pressure);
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
