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
use crate::neighbors::{NeighborGrid, LANES};
use crate::par::{Exec, CHUNK, FINE_CHUNK};
use multiversion::multiversion;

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
    exec.chunks_mut2(&mut f.x, &mut f.v, FINE_CHUNK, |s, xc, vc| {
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
    exec.chunks_mut(&mut moved, FINE_CHUNK, |s, c| {
        for (o, y) in c.iter_mut().enumerate() {
            let i = s + o;
            let xi = pr[i];
            let (d, n) = spring(&grid, &xi, r0);
            let d = if n > 0 { d / (n as f32).sqrt() } else { d };
            *y = xi + (d * p.cohesion).cap_magnitude(0.5 * r0);
        }
    });
    for (k, &i) in surf.iter().enumerate() {
        f.x[i as usize] = moved[k];
    }
}

/// The spring's pull on a point at `xi` from the points of `grid` within 2 r0 (itself, at
/// distance 0, excluded), and how many there are. Closer than r0: push apart (half the overlap each);
/// between r0 and 2 r0: a weak pull, zero at both ends, so the patch holds without collapsing.
/// Summed over the grid's runs in lanes (`neighbors::LANES`), the pairs beyond reach weighted 0,
/// until `SPRING_NEIGHBOURS` are found (in slot order, to the end of a block of lanes).
/// Compiled for AVX2 too (`crate::simd`): the same operations in the same order, the same bits.
#[multiversion(targets("x86_64+avx2+fma"))]
fn spring_wide(grid: &NeighborGrid, xi: &Vec3, r0: f32) -> (Vec3, u32) {
    spring_body(grid, xi, r0)
}

fn spring(grid: &NeighborGrid, xi: &Vec3, r0: f32) -> (Vec3, u32) {
    if crate::simd::baseline() {
        return spring_body(grid, xi, r0);
    }
    spring_wide(grid, xi, r0)
}

#[inline(always)]
fn spring_body(grid: &NeighborGrid, xi: &Vec3, r0: f32) -> (Vec3, u32) {
    let reach = 2.0 * r0;
    let [px, py, pz] = [0, 1, 2].map(|a| &grid.pos[a][..]);
    let mut a = [[0.0f32; LANES]; 3];
    let mut seen = 0u32;
    for (s, e) in grid.runs(xi, reach) {
        if seen >= SPRING_NEIGHBOURS {
            break;
        }
        // Local lanes (kept in registers), added once a run.
        let (mut la, mut lc) = ([[0.0f32; LANES]; 3], [0u32; LANES]);
        for q in (s..e).step_by(LANES) {
            let b = |v: &[f32]| -> [f32; LANES] { v[q..q + LANES].try_into().unwrap() };
            let (bx, by, bz) = (b(px), b(py), b(pz));
            let m = e - q;
            for k in 0..LANES {
                let (rx, ry, rz) = (bx[k] - xi.x, by[k] - xi.y, bz[k] - xi.z);
                let l = (rx * rx + ry * ry + rz * rz).sqrt();
                let take = k < m && l > 1e-12 && l < reach;
                let w = if l < r0 {
                    0.5 * (l - r0)
                } else {
                    0.2 * (l - r0) * (reach - l) / r0
                };
                // A product, not a branch (l is kept off 0, so w / l stays finite).
                let c = w / l.max(1e-12) * (take as u32 as f32);
                la[0][k] += rx * c;
                la[1][k] += ry * c;
                la[2][k] += rz * c;
                lc[k] += take as u32;
            }
            if seen + lc.iter().sum::<u32>() >= SPRING_NEIGHBOURS {
                break;
            }
        }
        for k in 0..LANES {
            (a[0][k], a[1][k], a[2][k]) =
                (a[0][k] + la[0][k], a[1][k] + la[1][k], a[2][k] + la[2][k]);
        }
        seen += lc.iter().sum::<u32>();
    }
    let [dx, dy, dz] = a.map(|v| v.iter().sum::<f32>());
    (Vec3::new(dx, dy, dz), seen)
}

/// Neighbours the spring takes at most: about twice a full sphere of 2 r0 at the rest spacing
/// r0 (33). Foam is passive and can pile up far above that (a fuzzed attractor gathered 99 k
/// surface foam particles in a 6 cm box: every spring sum visited all of them, 10 s a call);
/// the spring is then saturated anyway (its sum over sqrt(n), capped at r0 / 2).
const SPRING_NEIGHBOURS: u32 = 64;

/// Re-classifies every particle by its number of water neighbours.
pub fn classify(exec: &Exec, f: &mut FoamSet, frame: &WaterFrame, grid: &NeighborGrid) {
    let r = neighbor_radius(frame);
    let (spray, bubble) = kind_thresholds(frame);
    let (x, label) = (&f.x, &f.label);
    exec.chunks_mut(&mut f.kind, FINE_CHUNK, |s, c| {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rng::{hash4, unit3};

    /// The spring in lanes against the same sum over every pair in f64 (random points, some
    /// closer than r0, some between r0 and 2 r0): the counts equal, the pulls within 1e-5 r0
    /// (a pair pulls by at most r0 / 2; f32 sums of about 30 terms in another order); a dropped
    /// or doubled pair is an error of order r0.
    #[test]
    fn the_spring_matches_the_sum_over_all_pairs() {
        let exec = Exec::new(2).unwrap();
        let r0 = 0.01f32;
        let pts: Vec<Vec3> = (0..4000u64)
            .map(|i| {
                let q = unit3(hash4(11, i, 0, 0));
                Vec3::new(q[0], q[1], q[2]) * 0.2
            })
            .collect();
        let grid = NeighborGrid::build(&exec, &pts, 2.0 * r0, Vec3::zeros(), Vec3::repeat(0.2));
        let (r0d, reach) = (r0 as f64, 2.0 * r0 as f64);
        let mut seen = 0;
        for i in (0..pts.len()).step_by(7) {
            let (d, n) = spring(&grid, &pts[i], r0);
            // The AVX2 build (on a CPU that has it, `crate::simd`) against the baseline one,
            // compiled here: the same bits.
            let (dw, nw) = spring_wide(&grid, &pts[i], r0);
            let (db, nb) = spring_body(&grid, &pts[i], r0);
            assert_eq!(
                (dw.map(f32::to_bits), nw),
                (db.map(f32::to_bits), nb),
                "point {i}"
            );
            let (mut want, mut wn) = (nalgebra::Vector3::<f64>::zeros(), 0u32);
            for (j, p) in pts.iter().enumerate() {
                let r = (p - pts[i]).cast::<f64>();
                let l = r.norm();
                if j != i && l > 1e-12 && l < reach {
                    wn += 1;
                    let w = if l < r0d {
                        0.5 * (l - r0d)
                    } else {
                        0.2 * (l - r0d) * (reach - l) / r0d
                    };
                    want += r * (w / l);
                }
            }
            assert_eq!(n, wn, "point {i}");
            assert!(
                (d.cast::<f64>() - want).amax() < 1e-5 * r0d,
                "point {i}: {d:?} vs {want:?}"
            );
            seen += (wn > 0) as u32;
        }
        assert!(seen > 400, "{seen} points with neighbours");
    }

    /// Foam piled far above its rest density (20 000 points within 2 r0 of each other): each
    /// spring sum stops at SPRING_NEIGHBOURS (to the end of a block of lanes) and stays finite.
    #[test]
    fn the_spring_takes_a_bounded_number_of_neighbours() {
        let exec = Exec::new(1).unwrap();
        let r0 = 0.01f32;
        let pts: Vec<Vec3> = (0..20_000u64)
            .map(|i| {
                let q = unit3(hash4(12, i, 0, 0));
                Vec3::new(q[0], q[1], q[2]) * r0
            })
            .collect();
        let grid = NeighborGrid::build(&exec, &pts, 2.0 * r0, Vec3::zeros(), Vec3::repeat(r0));
        for p in pts.iter().step_by(997) {
            let (d, n) = spring(&grid, p, r0);
            let cap = SPRING_NEIGHBOURS as usize;
            assert!((cap..cap + LANES).contains(&(n as usize)), "{n} neighbours");
            assert!(d.iter().all(|c| c.is_finite()), "{d:?}");
        }
    }
}
