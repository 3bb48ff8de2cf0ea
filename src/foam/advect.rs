//! Advection per kind, then re-classification by the number of water neighbours (Ihmsen et al.
//! 2012: fewer than 6 spray, more than 20 bubble in a neighbourhood of about 33, else foam on the
//! surface, which keeps its label: WAVE if born in C*, else SURFACE). The count is taken within the
//! angular kernel's support (two particle radii, about 22 particles in the bulk, the bins the
//! neighbour grid is built with) and Ihmsen's thresholds are kept as fractions of a full
//! neighbourhood: spray below 18%, bubble above 60%.
//! - spray: ballistic under gravity with air drag;
//! - WAVE: carried by the water velocity field;
//! - SURFACE: carried by the water and held together by a short-range spring between foam particles
//!   (the "cloudy" surface foam of Kim & Lee 2021): pairs closer than the rest spacing push apart,
//!   pairs a little farther pull together;
//! - bubble: buoyancy and drag toward the water, v += dt (-k_b g) + k_d (u - v).

use super::{FoamSet, BUBBLE, SPRAY, SURFACE};
use crate::desc::FoamParams;
use crate::frame::WaterFrame;
use crate::math::Vec3;
use crate::neighbors::NeighborGrid;
use crate::par::{Exec, CHUNK};

/// Neighbour radius for the kinds: two water particle radii.
fn neighbor_radius(frame: &WaterFrame) -> f32 {
    2.0 * frame.particle_radius
}

/// Ihmsen's 6 and 20 of about 33: (spray below, bubble above) as counts within `neighbor_radius`
/// of a full neighbourhood there (its sphere over one particle's volume: 21.8).
pub fn kind_thresholds(frame: &WaterFrame) -> (u32, u32) {
    let full =
        4.0 / 3.0 * std::f32::consts::PI * neighbor_radius(frame).powi(3) / frame.particle_volume();
    (
        (6.0 / 33.5 * full).round() as u32,
        (20.0 / 33.5 * full).round() as u32,
    )
}

/// Rest spacing of surface foam (m).
pub fn foam_spacing(frame: &WaterFrame) -> f32 {
    0.5 * frame.particle_radius
}

pub fn advect(
    exec: &Exec,
    f: &mut FoamSet,
    frame: &WaterFrame,
    _grid: &NeighborGrid,
    p: &FoamParams,
    dt: f32,
) {
    if f.is_empty() {
        return;
    }
    let g = frame.gravity;
    let vel = frame.velocity_field;
    let kinds = &f.kind;
    exec.chunks_mut2(&mut f.x, &mut f.v, CHUNK, |s, xc, vc| {
        for (o, (x, v)) in xc.iter_mut().zip(vc.iter_mut()).enumerate() {
            match kinds[s + o] {
                SPRAY => {
                    // Exact solution of dv/dt = g - k v over the step.
                    let k = p.spray_drag;
                    let kdt = k * dt;
                    let e = (-kdt).exp();
                    // (1 - e^-kdt) / k, with its series for small k dt.
                    let f = if kdt > 1e-4 {
                        (1.0 - e) / k
                    } else {
                        dt * (1.0 - 0.5 * kdt)
                    };
                    let dv = *v - if k > 0.0 { g / k } else { Vec3::zeros() };
                    if k > 0.0 {
                        *x += g / k * dt + dv * f;
                        *v = g / k + dv * e;
                    } else {
                        *x += *v * dt + g * (0.5 * dt * dt);
                        *v += g * dt;
                    }
                }
                BUBBLE => {
                    let u = vel.sample(x);
                    *v += -g * (p.bubble_buoyancy * dt) + (u - *v) * p.bubble_drag;
                    *x += *v * dt;
                }
                _ => {
                    // RK2 through the water's velocity field.
                    let u = vel.sample(x);
                    let mid = *x + u * (0.5 * dt);
                    *v = vel.sample(&mid);
                    *x += *v * dt;
                }
            }
        }
    });
}

/// After the angular transfer: the surface-foam spring, then solids and walls.
pub fn finish(exec: &Exec, f: &mut FoamSet, frame: &WaterFrame, p: &FoamParams) {
    cohesion(exec, f, frame, p);
    exec.chunks_mut2(&mut f.x, &mut f.v, CHUNK, |_, xc, vc| {
        frame.boundary.keep_inside(xc, vc)
    });
}

/// One Jacobi pass of the surface-foam spring (positions only).
fn cohesion(exec: &Exec, f: &mut FoamSet, frame: &WaterFrame, p: &FoamParams) {
    if p.cohesion <= 0.0 {
        return;
    }
    let r0 = foam_spacing(frame);
    let reach = 2.0 * r0;
    let reach2 = reach * reach * (1.0 + 1e-4);
    let surf: Vec<u32> = (0..f.len() as u32)
        .filter(|&i| f.kind[i as usize] == SURFACE)
        .collect();
    if surf.is_empty() {
        return;
    }
    let pts: Vec<Vec3> = surf.iter().map(|&i| f.x[i as usize]).collect();
    let (lo, hi) = pts
        .iter()
        .fold((pts[0], pts[0]), |(a, b), p| (a.inf(p), b.sup(p)));
    let grid = NeighborGrid::build(exec, &pts, reach, lo, hi + Vec3::repeat(1e-6));
    let mut moved = pts.clone();
    let pr = &pts;
    exec.chunks_mut(&mut moved, CHUNK, |s, c| {
        for (o, y) in c.iter_mut().enumerate() {
            let i = s + o;
            let xi = pr[i];
            let mut d = Vec3::zeros();
            let mut n = 0u32;
            grid.for_each_candidate(&xi, reach, |j| {
                let j = j as usize;
                if j == i {
                    return;
                }
                let r = pr[j] - xi;
                // Most candidates are beyond reach: skip them before the square root (the margin
                // keeps every pair the exact test below would take).
                let l2 = r.norm_squared();
                if l2 > reach2 {
                    return;
                }
                let l = l2.sqrt();
                if l > 1e-12 && l < reach {
                    n += 1;
                    // Closer than r0: push apart (half the overlap each); between r0 and 2 r0: a
                    // weak pull, zero at both ends, so the patch holds without collapsing.
                    let w = if l < r0 {
                        0.5 * (l - r0)
                    } else {
                        0.2 * (l - r0) * (reach - l) / r0
                    };
                    d += r * (w / l);
                }
            });
            let d = if n > 0 { d / (n as f32).sqrt() } else { d };
            *y = xi + (d * p.cohesion).cap_magnitude(0.5 * r0);
        }
    });
    for (k, &i) in surf.iter().enumerate() {
        f.x[i as usize] = moved[k];
    }
}

/// Re-classifies every particle by its number of water neighbours.
pub fn classify(exec: &Exec, f: &mut FoamSet, frame: &WaterFrame, grid: &NeighborGrid) {
    let r = neighbor_radius(frame);
    let (spray, bubble) = kind_thresholds(frame);
    let (x, label) = (&f.x, &f.label);
    exec.chunks_mut(&mut f.kind, CHUNK, |s, c| {
        for (o, k) in c.iter_mut().enumerate() {
            let n = grid.count_within(&x[s + o], r);
            *k = if n < spray {
                SPRAY
            } else if n > bubble {
                BUBBLE
            } else {
                label[s + o]
            };
        }
    });
}
