//! Angular momentum of water particles and its transfer to foam (the paper's Sec. 3.2).
//!
//! - Eq. 11: torque from neighbours' forces, tau_p = sum_np (x_np - x_p) x f_np W(p, np);
//! - Eq. 12: L_p(n+1) = L_p(n) + tau_p dt, carried with the particle;
//! - Eq. 13: omega_p = L_p / I_p, I_p = k m_p r_p^2 (r_p the particle's radius);
//! - Eq. 14: omega_pf = ((x_f - x_p) x (v_f - v_p)) / |x_f - x_p|^2;
//! - Eq. 15: v_f(n+1) = v_f* + alpha sum_p (omega_p - omega_pf) x (x_f - x_p) W_pf.
//!
//! One reading of Eq. 11 for the whole library (this 3D stage and the 2D Fig. 5 validation):
//! `torque(r, f) = r x f` with r = x_np - x_p, the lever from the particle's centre to the point
//! where the force acts, as Sec. 3.2.1 defines tau = r x f one sentence before Eq. 11 (the printed
//! x_p - x_np contradicts that sentence). f_np is the force acting at the neighbour: here, on a FLIP
//! grid with no pair forces, the neighbour's non-gravitational force minus the neighbourhood's
//! mean; in Fig. 5's SPH, the pair force that np applies to p. Either way a particle spins the way
//! the forces around it turn the water (tested against an analytic rigid angular acceleration).
//!
//! Choices, each for a stated reason:
//! - W is the poly6 kernel shape of Mueller et al. 2003 (smooth, compact, no square root) with support
//!   `h` (default 2 particle radii: about 20 neighbours at 8 particles a cell), normalised so the
//!   weights of a neighbourhood sum to 1: alpha and k then do not depend on how many particles a
//!   neighbourhood holds (resolution, surface).
//! - Eq. 11-13 run for the water particles in the grid cells within one support of a foam particle
//!   (where omega is used, Eq. 15); elsewhere L is held as it is, riding with the particle.
//!   This keeps the cost proportional to the foam, not to the whole water body.
//! - Subtracting the neighbourhood's weighted mean force: a uniform force (the pressure that holds
//!   still water up, one-sided at the surface and at walls) then gives no torque at all, and what
//!   remains is the curl of the force field: tau_p / m = M curl a, M the weighted mean of |r|^2 / 3.
//! - I_p = k m_p r_p^2: the paper's I = k m is in its own length units; the particle's own radius
//!   (a sphere's inertia is 2/5 m r^2) makes omega an angular velocity (1/s) at any scale. With
//!   the torque's levers over the kernel support h = 2 r_p, k = 1/30 gives d omega / dt of about
//!   20 times curl a / 2, the rotation of the fluid, exaggerated, as the paper intends.
//! - alpha is a rate (1/s), as Fig. 5 reads it, and the velocity Eq. 15 gives the foam (`spin`) is
//!   carried from step to step: each step relaxes the foam's relative rotation toward omega_p.
//!   Its change of velocity is capped at `velocity_limit` (10) times the local water speed, a
//!   guard on the tail of omega's noise: a cap that binds often (1 or 3) gives the vortex field
//!   divergence, and gathered the foam.
//! - Foam on the surface (wave and surface foam, `Transfer::Surface`): Eq. 15's sum as printed,
//!   over the water particles p (unnormalised), with the spin about the vertical (omega_p . up)
//!   and the lever in the horizontal plane: sum_p W_pf (omega_p . up) up x (x_f - x_p). Each term
//!   is a vortex about the vertical through x_p whose speed depends only on the distance, so the
//!   sum has no divergence in the horizontal plane: it stirs the foam without gathering it. The
//!   spin about horizontal axes (the rolling), whose lever on surface foam is the depth, moves
//!   the foam along the surface at a speed that varies across the kernel: a compressible field
//!   whose sinks gathered the foam (a lower Clark-Evans R in every reading that kept it), and its
//!   vertical part pushed surface foam under, into bubbles.
//! - The neighbourhood sums of Eq. 11 and of the surface Eq. 15 run over the neighbour grid's
//!   contiguous runs of candidates (positions in slot order), in blocks of lanes with W = 0 off
//!   the kernel instead of a branch: the same sums in a fixed order, for any worker count.
//! - Foam without a surface (the 2D Fig. 9 validation, `Transfer::Full`): Eq. 14-15 about the foam's
//!   kernel neighbourhood (its weighted centre x_p and mean omega_p, as Fig. 5 turns each
//!   neighbourhood about its centre), with the foam's velocity relative to the water's field at
//!   the foam.

use crate::frame::WaterFrame;
use crate::math::Vec3;
use crate::neighbors::{NeighborGrid, LANES};
use crate::par::{Exec, CHUNK, FINE_CHUNK};
use multiversion::multiversion;

/// Settings of the angular stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngularParams {
    /// Angular momentum transfer alpha (Eq. 15).
    pub alpha: f32,
    /// Inertia weight k (Eq. 13).
    pub inertia_k: f32,
    /// Kernel support in water particle radii.
    pub support: f32,
    /// Largest |delta v| of Eq. 15 as a multiple of the local water speed; 0 = no cap.
    pub velocity_limit: f32,
}

/// Lanes of Eq. 11's sums: ten sums of 4 f32 fit the 16 SSE registers (8 lanes spill them).
const UPDATE_LANES: usize = 4;
const _: () = assert!(UPDATE_LANES <= LANES);

/// Eq. 11's term: the torque about a particle of a force `f` acting at lever `r` = x_np - x_p.
#[inline]
pub fn torque(r: &Vec3, f: &Vec3) -> Vec3 {
    r.cross(f)
}

/// How Eq. 15 applies to one foam particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transfer {
    /// Not applied (spray; the comparison set).
    None,
    /// The whole velocity change, about the foam's neighbourhood (the 2D Fig. 9 validation, which
    /// has no surface).
    Full,
    /// Surface foam (wave, surface): the spin about the vertical, in the horizontal plane.
    Surface,
}

/// The smooth SPH kernel shape of Mueller et al. 2003 ("poly6"), (1 - q^2)^3 on q = r / h
/// (1 at 0, 0 with zero slope at 1), taken on q^2 = r^2 / h^2: no square root in the sums.
#[inline]
pub fn kernel_q2(q2: f32) -> f32 {
    if q2 >= 1.0 {
        0.0
    } else {
        let t = 1.0 - q2;
        t * t * t
    }
}

/// Angular state of the water: omega per particle after the last step (aligned with the frame).
#[derive(Clone, Debug, Default)]
pub struct AngularStage {
    pub omega: Vec<Vec3>,
    /// Particles with an id at or above this are new since the last step.
    watermark: u64,
}

impl AngularStage {
    /// The id watermark (checkpoints).
    pub(crate) fn watermark(&self) -> u64 {
        self.watermark
    }
    pub(crate) fn set_watermark(&mut self, w: u64) {
        self.watermark = w;
    }

    /// Copies `src` into `self`, reusing the buffer.
    pub fn copy_from(&mut self, src: &AngularStage) {
        self.omega.clone_from(&src.omega);
        self.watermark = src.watermark;
    }

    /// Support radius (m) for a frame.
    pub fn support(frame: &WaterFrame, p: &AngularParams) -> f32 {
        p.support * frame.particle_radius
    }

    /// Eq. 11-13: integrates the torque into each particle's L (carried in `l`, one per water
    /// particle) and updates omega. New particles get L interpolated from their old neighbours.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        exec: &Exec,
        frame: &WaterFrame,
        grid: &NeighborGrid,
        l: &mut [Vec3],
        foam: &[&[Vec3]],
        p: &AngularParams,
        dt: f32,
    ) {
        let h = Self::support(frame, p);
        let inv_h2 = 1.0 / (h * h);
        let mut near = vec![false; 0];
        for pts in foam {
            let m = grid.cells_near(exec, pts, h);
            if near.is_empty() {
                near = m;
            } else {
                exec.chunks_mut(&mut near, CHUNK, |s, c| {
                    c.iter_mut().zip(&m[s..]).for_each(|(a, b)| *a |= b)
                });
            }
        }
        let active = |x: &Vec3| !near.is_empty() && near[grid.cell_index(x)];
        let x = frame.positions;
        let f = frame.forces;
        let ids = frame.ids;
        let mark = self.watermark;
        // New particles: L from the old neighbours (weighted mean), before the torque.
        let has_new = mark > 0
            && exec
                .map_ranges(ids.len(), CHUNK, |r| ids[r].iter().any(|&id| id >= mark))
                .contains(&true);
        if has_new {
            // Only new particles change and only old ones are read: the new values are found
            // first, then written (no copy of L).
            let lr = &*l;
            let new_l: Vec<Vec<(usize, Vec3)>> = exec.map_ranges(ids.len(), CHUNK, |r| {
                r.filter(|&i| ids[i] >= mark && active(&x[i]))
                    .map(|i| {
                        let (mut sum, mut wsum) = (Vec3::zeros(), 0.0f32);
                        grid.for_each_candidate(&x[i], h, |j| {
                            let j = j as usize;
                            if ids[j] >= mark {
                                return;
                            }
                            let w = kernel_q2((x[j] - x[i]).norm_squared() * inv_h2);
                            sum += lr[j] * w;
                            wsum += w;
                        });
                        let li = if wsum > 0.0 {
                            sum / wsum
                        } else {
                            Vec3::zeros()
                        };
                        (i, li)
                    })
                    .collect()
            });
            for (i, li) in new_l.into_iter().flatten() {
                l[i] = li;
            }
        }
        // Eq. 11 and Eq. 12, over the water in the grid's slot order (positions and forces
        // gathered once), the sums kept per lane (`neighbors::LANES`): sum W, sum W f, sum W r and
        // sum W r x f, W = 0 off the kernel and for the particle itself.
        let [fx, fy, fz] = grid.gather_xyz(exec, f);
        let ids_in_slots = grid.gather_by(exec, |j| j as u32);
        let slots = TorqueSlots {
            grid,
            f: [&fx, &fy, &fz],
            ids: &ids_in_slots,
        };
        exec.chunks_mut(l, FINE_CHUNK, |s, c| {
            for (o, li) in c.iter_mut().enumerate() {
                let i = s + o;
                if !active(&x[i]) {
                    continue;
                }
                let xi = x[i];
                let [wsum, f0, f1, f2, r0, r1, r2, t0, t1, t2] =
                    torque_sums(&slots, &xi, i as u32, h, inv_h2);
                if wsum > 0.0 {
                    // sum W r x (f - f_mean) = sum W r x f - (sum W r) x f_mean
                    let fmean = Vec3::new(f0, f1, f2) / wsum;
                    let (rw, acc) = (Vec3::new(r0, r1, r2), Vec3::new(t0, t1, t2));
                    *li += (acc - rw.cross(&fmean)) / wsum * dt;
                }
            }
        });
        // Eq. 13, I_p = k m_p r_p^2.
        let r = frame.particle_radius;
        let inv_i = 1.0 / (p.inertia_k * frame.particle_mass * r * r);
        self.omega.resize(x.len(), Vec3::zeros());
        exec.chunks_mut(&mut self.omega, CHUNK, |s, c| {
            for (o, w) in c.iter_mut().enumerate() {
                *w = l[s + o] * inv_i;
            }
        });
        let top = exec.map_ranges(ids.len(), CHUNK, |r| ids[r].iter().copied().max());
        self.watermark = top
            .into_iter()
            .flatten()
            .max()
            .map_or(mark, |m| m + 1)
            .max(mark);
    }

    /// Eq. 14-15 on foam velocities `v` (v_f*, after the per-kind advection), as `apply` says for
    /// each particle, and the angular speed of each foam particle's water neighbourhood.
    /// `spin` is the part of the velocity Eq. 15 has given each particle, carried from step to
    /// step: alpha is a rate (1/s), and each step moves `spin` by alpha dt (at most 1) of Eq. 15's
    /// sum evaluated with v_f = v_f* + spin; `v` then gets the new `spin` added. Not applied:
    /// `spin` is set to zero.
    #[allow(clippy::too_many_arguments)]
    pub fn transfer(
        &self,
        exec: &Exec,
        frame: &WaterFrame,
        grid: &NeighborGrid,
        p: &AngularParams,
        xf: &[Vec3],
        v: &mut [Vec3],
        spin: &mut [Vec3],
        apply: &[Transfer],
        speed: &mut [f32],
        dt: f32,
    ) {
        let h = Self::support(frame, p);
        let inv_h2 = 1.0 / (h * h);
        let (xw, om) = (frame.positions, &self.omega);
        let min_d2 = (0.1 * h) * (0.1 * h);
        let rate = (p.alpha * dt).clamp(0.0, 1.0);
        // The vertical: against gravity (+y without it).
        let g = frame.gravity.norm();
        let up = if g > 0.0 {
            -frame.gravity / g
        } else {
            Vec3::y()
        };
        // The water in the grid's slot order, with |omega| and omega . up per particle (each is
        // read by about 20 foam neighbourhoods).
        let on = grid.gather_by(exec, |j| om[j].norm());
        let ou = grid.gather_by(exec, |j| om[j].dot(&up));
        let slots = VortexSlots {
            grid,
            speed: &on,
            up: &ou,
        };
        exec.chunks_mut3(spin, v, speed, FINE_CHUNK, |s, dc, vc, sc| {
            for o in 0..dc.len() {
                let i = s + o;
                let x = xf[i];
                let vf = vc[o] + dc[o];
                // The foam's water neighbourhood: its angular speed, and what the particle's
                // transfer needs (Full: weighted centre and omega; Surface: the vortex sum
                // sum_p W_pf (omega_p . up) (x_f - x_p)).
                let (mut wsum, mut spd) = (0.0f32, 0.0f32);
                let (mut xc, mut wc, mut vort) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
                let (surface, full) = (apply[i] == Transfer::Surface, apply[i] == Transfer::Full);
                if full {
                    grid.for_each_candidate(&x, h, |j| {
                        let j = j as usize;
                        let w = kernel_q2((x - xw[j]).norm_squared() * inv_h2);
                        if w > 0.0 {
                            wsum += w;
                            spd += om[j].norm() * w;
                            xc += xw[j] * w;
                            wc += om[j] * w;
                        }
                    });
                } else {
                    let [w0, s0, v0, v1, v2] = vortex_sums(&slots, &x, h, inv_h2);
                    (wsum, spd) = (w0, s0);
                    if surface {
                        vort = Vec3::new(v0, v1, v2);
                    }
                }
                sc[o] = if wsum > 0.0 { spd / wsum } else { 0.0 };
                if apply[i] == Transfer::None || wsum <= 0.0 {
                    dc[o] = Vec3::zeros();
                    continue;
                }
                let u_f = frame.velocity_field.sample(&x);
                let d = if surface {
                    // Eq. 15 about the vertical: the water's vortices, sum_p W_pf (omega_p . up)
                    // up x (x_f - x_p), less the foam's own horizontal slip (Eq. 14's omega_pf
                    // term, the rotation the foam already has), alpha as a rate; horizontal.
                    let slip = dc[o] - up * up.dot(&dc[o]);
                    let d = dc[o] + (up.cross(&vort) - slip) * rate;
                    d - up * up.dot(&d)
                } else {
                    // Eq. 14 about the neighbourhood's centre, the foam's velocity relative to
                    // the water's at the foam (the field that carries it), |r|^2 kept above
                    // (0.1 h)^2; Eq. 15, alpha as a rate.
                    let (xc, wp) = (xc / wsum, wc / wsum);
                    let r = x - xc;
                    let w_pf = r.cross(&(vf - u_f)) / r.norm_squared().max(min_d2);
                    dc[o] + (wp - w_pf).cross(&r) * rate
                };
                // Capped relative to the water's speed at the foam, if asked (0: no cap).
                let d = if p.velocity_limit > 0.0 {
                    d.cap_magnitude(p.velocity_limit * u_f.norm())
                } else {
                    d
                };
                dc[o] = if d.iter().all(|c| c.is_finite()) {
                    d
                } else {
                    Vec3::zeros()
                };
                vc[o] += dc[o];
            }
        });
    }
}

/// The water in the neighbour grid's slot order, as Eq. 11's sums read it: positions (the
/// grid's), forces per axis and the particles' indices (to leave a particle out of its own sum).
struct TorqueSlots<'a> {
    grid: &'a NeighborGrid,
    f: [&'a [f32]; 3],
    ids: &'a [u32],
}

/// Eq. 11's sums for particle `me` at `xi`: [sum W, sum W f, sum W r, sum W r x f] (1 + 3 x 3),
/// W = 0 off the kernel and for `me`, in lanes of `UPDATE_LANES` over the grid's runs. Compiled
/// for AVX2 too (`crate::simd`): the same operations in the same order, the same bits.
#[multiversion(targets("x86_64+avx2+fma"))]
fn torque_sums_wide(s: &TorqueSlots, xi: &Vec3, me: u32, h: f32, inv_h2: f32) -> [f32; 10] {
    torque_sums_body(s, xi, me, h, inv_h2)
}

fn torque_sums(s: &TorqueSlots, xi: &Vec3, me: u32, h: f32, inv_h2: f32) -> [f32; 10] {
    if crate::simd::baseline() {
        return torque_sums_body(s, xi, me, h, inv_h2);
    }
    torque_sums_wide(s, xi, me, h, inv_h2)
}

#[inline(always)]
fn torque_sums_body(s: &TorqueSlots, xi: &Vec3, me: u32, h: f32, inv_h2: f32) -> [f32; 10] {
    let [px, py, pz] = [0, 1, 2].map(|a| &s.grid.pos[a][..]);
    let [fx, fy, fz] = s.f;
    let mut a = [[0.0f32; UPDATE_LANES]; 10];
    for (s0, e) in s.grid.runs(xi, h) {
        // Local lanes (kept in registers), added to `a` once a run.
        let mut l = [[0.0f32; UPDATE_LANES]; 10];
        for q in (s0..e).step_by(UPDATE_LANES) {
            let b =
                |v: &[f32]| -> [f32; UPDATE_LANES] { v[q..q + UPDATE_LANES].try_into().unwrap() };
            let (bx, by, bz) = (b(px), b(py), b(pz));
            let (gx, gy, gz) = (b(fx), b(fy), b(fz));
            let id: [u32; UPDATE_LANES] = s.ids[q..q + UPDATE_LANES].try_into().unwrap();
            let n = e - q;
            for k in 0..UPDATE_LANES {
                let (rx, ry, rz) = (bx[k] - xi.x, by[k] - xi.y, bz[k] - xi.z);
                let t = (1.0 - (rx * rx + ry * ry + rz * rz) * inv_h2).max(0.0);
                // A product, not a branch: the lanes stay one vector operation.
                let w = t * t * t * ((k < n && id[k] != me) as u32 as f32);
                let (wx, wy, wz) = (gx[k] * w, gy[k] * w, gz[k] * w);
                l[0][k] += w;
                l[1][k] += wx;
                l[2][k] += wy;
                l[3][k] += wz;
                l[4][k] += rx * w;
                l[5][k] += ry * w;
                l[6][k] += rz * w;
                // torque(r, f) W = r x (W f)
                l[7][k] += ry * wz - rz * wy;
                l[8][k] += rz * wx - rx * wz;
                l[9][k] += rx * wy - ry * wx;
            }
        }
        for (a, l) in a.iter_mut().zip(&l) {
            for k in 0..UPDATE_LANES {
                a[k] += l[k];
            }
        }
    }
    a.map(|v| v.iter().sum::<f32>())
}

/// The water in slot order as the surface Eq. 15 reads it: positions (the grid's), |omega| and
/// omega . up.
struct VortexSlots<'a> {
    grid: &'a NeighborGrid,
    speed: &'a [f32],
    up: &'a [f32],
}

/// The surface Eq. 15's sums for foam at `x`: [sum W, sum W |omega|, sum W (omega . up) (x - x_p)],
/// W = 0 off the kernel, in lanes of `LANES` over the grid's runs (and for AVX2, as `torque_sums`).
#[multiversion(targets("x86_64+avx2+fma"))]
fn vortex_sums_wide(s: &VortexSlots, x: &Vec3, h: f32, inv_h2: f32) -> [f32; 5] {
    vortex_sums_body(s, x, h, inv_h2)
}

fn vortex_sums(s: &VortexSlots, x: &Vec3, h: f32, inv_h2: f32) -> [f32; 5] {
    if crate::simd::baseline() {
        return vortex_sums_body(s, x, h, inv_h2);
    }
    vortex_sums_wide(s, x, h, inv_h2)
}

#[inline(always)]
fn vortex_sums_body(s: &VortexSlots, x: &Vec3, h: f32, inv_h2: f32) -> [f32; 5] {
    let [px, py, pz] = [0, 1, 2].map(|a| &s.grid.pos[a][..]);
    let mut a = [[0.0f32; LANES]; 5];
    for (s0, e) in s.grid.runs(x, h) {
        // Local lanes (kept in registers), added to `a` once a run.
        let mut l = [[0.0f32; LANES]; 5];
        for q in (s0..e).step_by(LANES) {
            let b = |v: &[f32]| -> [f32; LANES] { v[q..q + LANES].try_into().unwrap() };
            let (bx, by, bz, bn, bu) = (b(px), b(py), b(pz), b(s.speed), b(s.up));
            let n = e - q;
            for k in 0..LANES {
                let (rx, ry, rz) = (x.x - bx[k], x.y - by[k], x.z - bz[k]);
                let t = (1.0 - (rx * rx + ry * ry + rz * rz) * inv_h2).max(0.0);
                let w = t * t * t * ((k < n) as u32 as f32);
                let wu = bu[k] * w;
                l[0][k] += w;
                l[1][k] += bn[k] * w;
                l[2][k] += rx * wu;
                l[3][k] += ry * wu;
                l[4][k] += rz * wu;
            }
        }
        for (a, l) in a.iter_mut().zip(&l) {
            for k in 0..LANES {
                a[k] += l[k];
            }
        }
    }
    a.map(|v| v.iter().sum::<f32>())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Boundary, VelocityField};
    use crate::math::rng::{hash4, unit3};

    struct Still;
    impl VelocityField for Still {
        fn sample(&self, _: &Vec3) -> Vec3 {
            Vec3::zeros()
        }
    }
    impl Boundary for Still {
        fn keep_inside(&self, _: &mut [Vec3], _: &mut [Vec3]) {}
    }

    /// Eq. 11-13 against an analytic case: a rigid angular acceleration a = eps x (x - c) (curl
    /// 2 eps, the force field that spins water up as a rigid body). Each particle must spin up
    /// along +eps (the water's own sense; the printed lever x_p - x_np gives -eps), by
    /// omega = (2/3) <|r|^2> / (k r_p^2) eps dt, <|r|^2> = 0.2727 h^2 the poly6-weighted mean of
    /// a full neighbourhood (int r^4 W / int r^2 W over the unit ball), r_p the particle radius.
    /// n^3 points at spacing s, each moved by up to jitter s / 2 along each axis.
    fn lattice(n: usize, s: f32, jitter: f32) -> Vec<Vec3> {
        let mut x = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let q = unit3(hash4(7, i as u64, j as u64, k as u64));
                    let d = Vec3::new(q[0] - 0.5, q[1] - 0.5, q[2] - 0.5) * (jitter * s);
                    x.push(Vec3::new(i as f32, j as f32, k as f32) * s + d);
                }
            }
        }
        x
    }

    #[test]
    fn torque_spins_particles_with_a_rigid_angular_acceleration() {
        let exec = Exec::new(1).unwrap();
        let s = 0.05f32;
        let n = 20usize;
        let x = lattice(n, s, 0.3);
        let c = Vec3::repeat(0.5 * s * (n - 1) as f32);
        let eps = Vec3::new(0.0, 2.0, 0.0);
        let m = 0.1f32;
        let f: Vec<Vec3> = x.iter().map(|p| eps.cross(&(p - c)) * m).collect();
        let zeros = vec![Vec3::zeros(); x.len()];
        let acc = vec![0.0f32; x.len()];
        let ids: Vec<u64> = (0..x.len() as u64).collect();
        // Particle radius as the solver defines it at one particle a cell of size s.
        let radius = 0.5 * 3f32.sqrt() * s;
        let (lo, hi) = (Vec3::repeat(-s), Vec3::repeat(s * n as f32));
        let frame = frame(
            &x,
            &f,
            &zeros,
            &acc,
            &ids,
            (m, radius, s),
            Vec3::zeros(),
            &Still,
            (lo, hi),
        );
        let p = AngularParams {
            alpha: 10.0,
            inertia_k: 1.0 / 30.0,
            // A well-resolved kernel (about 170 neighbours), where the lattice sum approaches the
            // integral: at the default 2 radii (about 22) a particle's empty centre raises
            // <|r|^2> by 40%.
            support: 4.0,
            velocity_limit: 1.0,
        };
        let h = AngularStage::support(&frame, &p);
        let grid = NeighborGrid::build(&exec, &x, h, lo, hi);
        let mut l = vec![Vec3::zeros(); x.len()];
        let mut stage = AngularStage::default();
        let foam: Vec<&[Vec3]> = vec![&x];
        stage.update(&exec, &frame, &grid, &mut l, &foam, &p, frame.dt);
        let expect = 2.0 / 3.0 * 0.2727 * (h / radius).powi(2) / p.inertia_k * eps.y * frame.dt;
        let inner: Vec<usize> = (0..x.len())
            .filter(|&i| (x[i] - c).amax() < c.x - 1.5 * h)
            .collect();
        assert!(inner.len() > 300, "{} interior particles", inner.len());
        let mean = inner.iter().map(|&i| stage.omega[i]).sum::<Vec3>() / inner.len() as f32;
        let along = inner.iter().filter(|&&i| stage.omega[i].y > 0.0).count();
        println!(
            "omega {mean:?}, expected ({expect}) along y; {along}/{} along +eps",
            inner.len()
        );
        // The lattice sum of |r|^2 W differs from the integral by a few percent and the jitter
        // scatters single particles: 10% on the mean, 95% of particles along +eps.
        assert!((mean.y / expect - 1.0).abs() < 0.10, "{mean:?} vs {expect}");
        assert!(mean.x.abs() < 0.05 * expect && mean.z.abs() < 0.05 * expect);
        assert!(
            along * 100 >= 95 * inner.len(),
            "{along} of {}",
            inner.len()
        );
    }

    /// Particles new since the last step (ids at or above the watermark) take L as the weighted
    /// mean of their old neighbours' (Eq. 12 carried over a reseeding); old particles keep theirs,
    /// and a new one never reads another new one (zero forces: no torque). Old L is a linear
    /// field a + b x, so the mean of a neighbourhood around a new particle at its centre is the
    /// field there to within the weights' asymmetry; new particles start at L = 0, so reading one
    /// would pull the mean toward 0 by 1/20 or more.
    #[test]
    fn new_particles_take_their_old_neighbours_mean_l() {
        for workers in [1, 2] {
            let exec = Exec::new(workers).unwrap();
            let s = 0.05f32;
            // 17^3 = 4913 old particles: more than one chunk (`CHUNK`).
            let n = 17usize;
            let xo = lattice(n, s, 0.0);
            let old = xo.len();
            let zeros = vec![Vec3::zeros(); old + 3];
            let acc = vec![0.0f32; old + 3];
            let field = |p: &Vec3| Vec3::new(1.0 + p.x, 2.0, 3.0 - p.z);
            let (lo, hi) = (Vec3::repeat(-s), Vec3::repeat(s * n as f32));
            let radius = 0.5 * 3f32.sqrt() * s;
            let p = AngularParams {
                alpha: 10.0,
                inertia_k: 1.0 / 30.0,
                support: 2.0,
                velocity_limit: 1.0,
            };
            let mut stage = AngularStage::default();
            // The first update sees only the old particles and sets the watermark past them.
            let ids: Vec<u64> = (0..old as u64).collect();
            let fr = frame(
                &xo,
                &zeros[..old],
                &zeros[..old],
                &acc[..old],
                &ids,
                (0.1, radius, s),
                Vec3::zeros(),
                &Still,
                (lo, hi),
            );
            let h = AngularStage::support(&fr, &p);
            let grid = NeighborGrid::build(&exec, &xo, h, lo, hi);
            let mut l: Vec<Vec3> = xo.iter().map(field).collect();
            let foam: Vec<&[Vec3]> = vec![&xo];
            stage.update(&exec, &fr, &grid, &mut l, &foam, &p, fr.dt);
            let before = l.clone();
            // New particles (L = 0) at cell centres, in both chunks: two side by side (within
            // each other's kernel) at slots 100 and 101, one at slot 4500.
            let mid = Vec3::repeat(4.5 * s);
            let born = [
                (100, mid, old as u64),
                (101, mid + Vec3::new(s, 0.0, 0.0), old as u64 + 1),
                (4500, Vec3::repeat(12.5 * s), old as u64 + 2),
            ];
            let (mut x, mut ids) = (xo.clone(), ids.clone());
            for &(at, xn, id) in &born {
                x.insert(at, xn);
                ids.insert(at, id);
                l.insert(at, Vec3::zeros());
            }
            let fr = frame(
                &x,
                &zeros,
                &zeros,
                &acc,
                &ids,
                (0.1, radius, s),
                Vec3::zeros(),
                &Still,
                (lo, hi),
            );
            let grid = NeighborGrid::build(&exec, &x, h, lo, hi);
            stage.update(&exec, &fr, &grid, &mut l, &foam, &p, fr.dt);
            let kept: Vec<Vec3> = (0..x.len())
                .filter(|&i| ids[i] < old as u64)
                .map(|i| l[i])
                .collect();
            assert!(kept == before, "old particles' L changed");
            for &(at, xn, _) in &born {
                let want = field(&xn);
                // The lattice around a cell centre is symmetric: the mean is the field there
                // (f32 sums of about 8 terms: 1e-5).
                assert!(
                    (l[at] - want).norm() < 1e-4 * want.norm(),
                    "{at}: {:?} vs {want:?}",
                    l[at]
                );
            }
        }
    }

    /// A frame of points `x` with forces `f`, at rest, ids 0.., in [lo, hi].
    #[allow(clippy::too_many_arguments)]
    fn frame<'a>(
        x: &'a [Vec3],
        f: &'a [Vec3],
        zeros: &'a [Vec3],
        acc: &'a [f32],
        ids: &'a [u64],
        (mass, radius, cell): (f32, f32, f32),
        gravity: Vec3,
        velocity_field: &'a dyn VelocityField,
        (lo, hi): (Vec3, Vec3),
    ) -> WaterFrame<'a> {
        WaterFrame {
            positions: x,
            velocities: zeros,
            forces: f,
            accelerations: acc,
            ids,
            particle_mass: mass,
            particle_radius: radius,
            cell_size: cell,
            dt: 0.01,
            gravity,
            velocity_field,
            boundary: &Still,
            near_surface: &[],
            domain_min: lo,
            domain_max: hi,
        }
    }

    struct Wind;
    impl VelocityField for Wind {
        fn sample(&self, _: &Vec3) -> Vec3 {
            Vec3::new(1e3, 0.0, 0.0)
        }
    }

    /// Eq. 11's sums and Eq. 15's surface sums, taken in lanes over the grid's runs, against the
    /// same sums over every pair in f64 (random points, forces and spins). Lane order changes
    /// only the rounding of f32 sums of about 15 terms: 1e-4 of the largest value; a dropped or
    /// doubled candidate (a run's tail, the particle itself) is an error of order 1.
    #[test]
    fn lane_sums_match_the_sums_over_all_pairs() {
        let exec = Exec::new(2).unwrap();
        let r3 = |seed: u64, i: u64| {
            let q = unit3(hash4(seed, i, 0, 0));
            Vec3::new(q[0], q[1], q[2])
        };
        let n = 3000u64;
        let x: Vec<Vec3> = (0..n).map(|i| r3(1, i) * 0.3).collect();
        let f: Vec<Vec3> = (0..n).map(|i| r3(2, i) * 2.0 - Vec3::repeat(1.0)).collect();
        let om: Vec<Vec3> = (0..n)
            .map(|i| r3(3, i) * 20.0 - Vec3::repeat(10.0))
            .collect();
        let xf: Vec<Vec3> = (0..500).map(|i| r3(4, i) * 0.3).collect();
        let zeros = vec![Vec3::zeros(); x.len()];
        let acc = vec![0.0f32; x.len()];
        let ids: Vec<u64> = (0..n).collect();
        let (lo, hi) = (Vec3::zeros(), Vec3::repeat(0.3));
        let frame = frame(
            &x,
            &f,
            &zeros,
            &acc,
            &ids,
            (0.01, 0.01, 0.02),
            Vec3::new(0.0, -9.81, 0.0),
            &Wind,
            (lo, hi),
        );
        let p = AngularParams {
            alpha: 10.0,
            inertia_k: 1.0 / 30.0,
            support: 3.0,
            velocity_limit: 1.0,
        };
        let h = AngularStage::support(&frame, &p) as f64;
        let grid = NeighborGrid::build(&exec, &x, h as f32, lo, hi);
        let w64 = |a: &Vec3, b: &Vec3| {
            let d2 = (a - b).cast::<f64>().norm_squared() / (h * h);
            if d2 < 1.0 {
                (1.0 - d2).powi(3)
            } else {
                0.0
            }
        };
        // Eq. 11-12.
        let mut l = vec![Vec3::zeros(); x.len()];
        let mut stage = AngularStage::default();
        let foam: Vec<&[Vec3]> = vec![&x];
        stage.update(&exec, &frame, &grid, &mut l, &foam, &p, frame.dt);
        let mut want = vec![nalgebra::Vector3::<f64>::zeros(); x.len()];
        for i in 0..x.len() {
            let (mut ws, mut fs, mut rw, mut tq) = (0.0, want[i], want[i], want[i]);
            for j in 0..x.len() {
                let w = w64(&x[j], &x[i]);
                if j == i || w == 0.0 {
                    continue;
                }
                let (r, fj) = ((x[j] - x[i]).cast::<f64>(), f[j].cast::<f64>());
                ws += w;
                fs += fj * w;
                rw += r * w;
                tq += r.cross(&fj) * w;
            }
            if ws > 0.0 {
                want[i] = (tq - rw.cross(&(fs / ws))) / ws * frame.dt as f64;
            }
        }
        let scale = want.iter().map(|v| v.amax()).fold(0.0, f64::max);
        assert!(scale > 0.0);
        for i in 0..x.len() {
            let e = (l[i].cast::<f64>() - want[i]).amax();
            assert!(
                e < 1e-4 * scale,
                "particle {i}: {:?} vs {:?}",
                l[i],
                want[i]
            );
        }
        // Eq. 15 on surface foam, the cap far away (the water at 1000 m/s): the spin is
        // rate up x sum_p W (x_f - x_p) (omega_p . up), and the speed the mean |omega_p|.
        stage.omega = om.clone();
        let m = xf.len();
        let (mut v, mut spin, mut speed) =
            (vec![Vec3::zeros(); m], vec![Vec3::zeros(); m], vec![0.0; m]);
        let apply = vec![Transfer::Surface; m];
        stage.transfer(
            &exec, &frame, &grid, &p, &xf, &mut v, &mut spin, &apply, &mut speed, frame.dt,
        );
        let up = nalgebra::Vector3::<f64>::y();
        let rate = (p.alpha * frame.dt) as f64;
        let mut checked = 0;
        for k in 0..m {
            let (mut ws, mut sp, mut vort) = (0.0, 0.0, nalgebra::Vector3::<f64>::zeros());
            for j in 0..x.len() {
                let w = w64(&xf[k], &x[j]);
                if w > 0.0 {
                    let o = om[j].cast::<f64>();
                    ws += w;
                    sp += o.norm() * w;
                    vort += (xf[k] - x[j]).cast::<f64>() * (o.dot(&up) * w);
                }
            }
            if ws == 0.0 {
                assert_eq!(spin[k], Vec3::zeros());
                continue;
            }
            checked += 1;
            let ds = up.cross(&vort) * rate;
            assert!(
                (speed[k] as f64 - sp / ws).abs() < 1e-4 * 10.0,
                "foam {k}: speed {} vs {}",
                speed[k],
                sp / ws
            );
            assert!(
                (spin[k].cast::<f64>() - ds).amax() < 1e-4 * (ds.amax() + 1e-3),
                "foam {k}: {:?} vs {ds:?}",
                spin[k]
            );
        }
        assert!(checked > 400, "{checked} foam particles with water around");
    }

    /// On a CPU with AVX2 + FMA (`crate::simd`) the sums run their AVX2 build; the `_body`
    /// calls here are compiled for baseline x86-64. The same bits: no tolerance.
    #[test]
    fn the_avx2_build_of_the_sums_gives_the_baseline_bits() {
        let exec = Exec::new(2).unwrap();
        let r3 = |seed: u64, i: u64| {
            let q = unit3(hash4(seed, i, 0, 0));
            Vec3::new(q[0], q[1], q[2])
        };
        let n = 3000u64;
        let x: Vec<Vec3> = (0..n).map(|i| r3(5, i) * 0.3).collect();
        let f: Vec<Vec3> = (0..n).map(|i| r3(6, i) * 2.0 - Vec3::repeat(1.0)).collect();
        let om: Vec<Vec3> = (0..n)
            .map(|i| r3(7, i) * 20.0 - Vec3::repeat(10.0))
            .collect();
        let h = 0.03f32;
        let inv_h2 = 1.0 / (h * h);
        let grid = NeighborGrid::build(&exec, &x, h, Vec3::zeros(), Vec3::repeat(0.3));
        let [fx, fy, fz] = grid.gather_xyz(&exec, &f);
        let ids = grid.gather_by(&exec, |j| j as u32);
        let t = TorqueSlots {
            grid: &grid,
            f: [&fx, &fy, &fz],
            ids: &ids,
        };
        let on = grid.gather_by(&exec, |j| om[j].norm());
        let ou = grid.gather_by(&exec, |j| om[j].y);
        let v = VortexSlots {
            grid: &grid,
            speed: &on,
            up: &ou,
        };
        let bits = |a: &[f32]| a.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let mut with_neighbours = 0;
        for i in 0..n as usize {
            let a = torque_sums_wide(&t, &x[i], i as u32, h, inv_h2);
            let b = torque_sums_body(&t, &x[i], i as u32, h, inv_h2);
            assert_eq!(bits(&a), bits(&b), "Eq. 11 at particle {i}: {a:?} vs {b:?}");
            let xf = r3(8, i as u64) * 0.3;
            let (a, b) = (
                vortex_sums_wide(&v, &xf, h, inv_h2),
                vortex_sums_body(&v, &xf, h, inv_h2),
            );
            assert_eq!(bits(&a), bits(&b), "Eq. 15 at foam {i}: {a:?} vs {b:?}");
            with_neighbours += (a[0] > 0.0) as u32;
        }
        assert!(with_neighbours > 1000, "{with_neighbours} with neighbours");
    }

    #[test]
    fn kernel_is_smooth_and_compact() {
        assert_eq!(kernel_q2(0.0), 1.0);
        assert_eq!(kernel_q2(1.0), 0.0);
        // (1 - 0.25)^3 at q = 0.5
        assert!((kernel_q2(0.25) - 0.421875).abs() < 1e-6);
        let mut prev = 1.0;
        for i in 1..=100 {
            let k = kernel_q2((i as f32 / 100.0).powi(2));
            assert!(k <= prev);
            prev = k;
        }
        // zero slope at the edge: the last step is tiny
        assert!(kernel_q2(0.99f32.powi(2)) < 1e-5);
    }
}
