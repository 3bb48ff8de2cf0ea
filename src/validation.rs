//! The paper's 2D validation of the angular transfer (Sec. 5.1, Fig. 9): water particles moved by the
//! wave function of Eq. 17, each holding a random angular velocity, and foam on the same initial
//! distribution advected with and without Eq. 15. Used by the `fig9_wave` example and a test.

use crate::angular::{AngularParams, AngularStage, Transfer};
use crate::frame::{Boundary, VelocityField, WaterFrame};
use crate::math::rng::{hash4, unit, unit3};
use crate::math::Vec3;
use crate::neighbors::NeighborGrid;
use crate::par::Exec;

/// Eq. 17: (x_i0 + v0 t, y0 sin(2 pi x / lambda0) cos(2 pi f0 t)).
#[derive(Clone, Copy, Debug)]
pub struct Wave {
    pub v0: f32,
    pub y0: f32,
    pub lambda0: f32,
    pub f0: f32,
}

impl Wave {
    pub fn height(&self, x: f32, t: f32) -> f32 {
        let tau = std::f32::consts::TAU;
        self.y0 * (tau * x / self.lambda0).sin() * (tau * self.f0 * t).cos()
    }
    /// Position and velocity of the water particle that started at x0.
    pub fn particle(&self, x0: f32, t: f32) -> (Vec3, Vec3) {
        let tau = std::f32::consts::TAU;
        let x = x0 + self.v0 * t;
        let (k, w) = (tau / self.lambda0, tau * self.f0);
        let y = self.y0 * (k * x).sin() * (w * t).cos();
        let vy = self.y0
            * (k * self.v0 * (k * x).cos() * (w * t).cos() - w * (k * x).sin() * (w * t).sin());
        (Vec3::new(x, y, 0.0), Vec3::new(self.v0, vy, 0.0))
    }
}

/// Eq. 17 lifted to 3D, as water a host hands over (`WaterSource::Host`): a tank `size` = (L, H, W)
/// of water whose surface is eta(x, z, t) = y0 sin(2 pi x / lambda0 + phi(z)) cos(2 pi f0 t), with
/// the crest bent along z by phi(z) = bend sin(2 pi z / W). Each particle keeps its lattice place
/// (x0, s, z0): x = x0 + v0 t (wrapped into [0, L)), y = s (H + eta). Used by the host-water bench
/// and the Python host example (which computes the same in numpy).
#[derive(Clone, Copy, Debug)]
pub struct WaveTank {
    pub size: [f32; 3],
    pub wave: Wave,
    pub bend: f32,
}

impl WaveTank {
    /// The tank of `spume bench --host-water` and the Python host example: 2 x 0.25 x 1 m, a 1 m/s
    /// wave of 0.5 m wavelength, 6 cm amplitude, at 1 Hz.
    pub fn demo() -> WaveTank {
        WaveTank {
            size: [2.0, 0.25, 1.0],
            wave: Wave {
                v0: 1.0,
                y0: 0.06,
                lambda0: 0.5,
                f0: 1.0,
            },
            bend: 1.0,
        }
    }

    /// `n` particles (about: a whole lattice) at time `t`, with stable ids 0..n.
    pub fn particles(&self, n: usize, t: f32) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
        let [l, h, w] = self.size;
        let c = (n as f32 / (l * h * w)).cbrt();
        let (nx, ny, nz) = [l, h, w].map(|e| ((e * c).round() as usize).max(1)).into();
        let tau = std::f32::consts::TAU;
        let (k, om) = (tau / self.wave.lambda0, tau * self.wave.f0);
        let (y0, v0) = (self.wave.y0, self.wave.v0);
        let mut x = Vec::with_capacity(nx * ny * nz);
        let mut v = Vec::with_capacity(nx * ny * nz);
        for iz in 0..nz {
            for iy in 0..ny {
                for ix in 0..nx {
                    let (a, b, e) = (
                        (ix as f32 + 0.5) / nx as f32,
                        (iy as f32 + 0.5) / ny as f32,
                        (iz as f32 + 0.5) / nz as f32,
                    );
                    let (x0, z0) = (a * l, e * w);
                    let px = (x0 + v0 * t).rem_euclid(l);
                    let ph = k * px + self.bend * (tau * z0 / w).sin();
                    let eta = y0 * ph.sin() * (om * t).cos();
                    let deta =
                        y0 * (k * v0 * ph.cos() * (om * t).cos() - om * ph.sin() * (om * t).sin());
                    x.push([px, b * (h + eta), z0]);
                    v.push([v0, b * deta, 0.0]);
                }
            }
        }
        (x, v)
    }
}

/// Water velocity at a point: the kernel-weighted mean of the water particles (the foam's v_f*).
struct Sph<'a> {
    x: &'a [Vec3],
    v: &'a [Vec3],
    grid: &'a NeighborGrid,
    h: f32,
}

impl VelocityField for Sph<'_> {
    fn sample(&self, p: &Vec3) -> Vec3 {
        let (mut s, mut w) = (Vec3::zeros(), 0.0f32);
        self.grid.for_each_candidate(p, self.h, |j| {
            let q2 = (self.x[j as usize] - p).norm_squared() / (self.h * self.h);
            let k = crate::angular::kernel_q2(q2);
            s += self.v[j as usize] * k;
            w += k;
        });
        if w > 0.0 {
            s / w
        } else {
            Vec3::new(self.v.first().map_or(0.0, |v| v.x), 0.0, 0.0)
        }
    }
}

struct Open;
impl Boundary for Open {
    fn keep_inside(&self, _x: &mut [Vec3], _v: &mut [Vec3]) {}
}

/// What one run measured.
#[derive(Clone, Debug)]
pub struct WaveRun {
    /// Mean distance from each foam particle to its nearest water particle, per recorded frame.
    pub spread: Vec<f32>,
    /// Mean |y_f - wave(x_f)| over the foam, per recorded frame.
    pub off_wave: Vec<f32>,
    /// Foam positions at the end.
    pub foam: Vec<Vec3>,
    pub water: Vec<Vec3>,
}

/// Runs the experiment: `n_water` water particles along [0, length), `n_foam` foam particles on the
/// same initial distribution, for `steps` steps of `dt`; `alpha` = 0 is the run without the method.
#[allow(clippy::too_many_arguments)]
pub fn run_wave(
    exec: &Exec,
    wave: Wave,
    n_water: usize,
    n_foam: usize,
    length: f32,
    omega_max: f32,
    alpha: f32,
    steps: usize,
    dt: f32,
    seed: u64,
) -> WaveRun {
    let spacing = length / n_water as f32;
    let x0: Vec<f32> = (0..n_water).map(|i| (i as f32 + 0.5) * spacing).collect();
    let radius = 0.5 * spacing;
    let params = AngularParams {
        alpha,
        inertia_k: 1.0 / 30.0,
        support: 4.0,
        // The library's cap, as the 3D stage has it.
        velocity_limit: crate::desc::FoamParams::default().velocity_limit,
    };
    let h = params.support * radius;
    // Random angular velocity about z, held fixed (the paper's "maintained" momentum).
    let mut stage = AngularStage::default();
    stage.omega = (0..n_water)
        .map(|i| {
            Vec3::new(
                0.0,
                0.0,
                (2.0 * unit(hash4(seed, 21, i as u64, 0)) - 1.0) * omega_max,
            )
        })
        .collect();
    // Foam on the initial water distribution: around a random water particle, within its radius.
    let mut xf: Vec<Vec3> = (0..n_foam)
        .map(|k| {
            let u = unit3(hash4(seed, 22, k as u64, 0));
            let i = ((u[0] * n_water as f32) as usize).min(n_water - 1);
            let (p, _) = wave.particle(x0[i], 0.0);
            p + Vec3::new(
                (2.0 * u[1] - 1.0) * radius,
                (2.0 * u[2] - 1.0) * radius,
                0.0,
            )
        })
        .collect();
    // Eq. 15's part of each foam velocity, carried (alpha as a rate, as in the 3D stage).
    let mut spin = vec![Vec3::zeros(); n_foam];
    let mut out = WaveRun {
        spread: Vec::new(),
        off_wave: Vec::new(),
        foam: Vec::new(),
        water: Vec::new(),
    };
    let ids: Vec<u64> = (0..n_water as u64).collect();
    let zero = vec![Vec3::zeros(); n_water];
    let acc = vec![0.0f32; n_water];
    for s in 0..steps {
        let t = s as f32 * dt;
        let (xw, vw): (Vec<Vec3>, Vec<Vec3>) = x0.iter().map(|&a| wave.particle(a, t)).unzip();
        let lo = Vec3::new(-length, -4.0 * wave.y0 - 1.0, -1.0);
        let hi = Vec3::new(
            3.0 * length + wave.v0.abs() * dt * steps as f32,
            4.0 * wave.y0 + 1.0,
            1.0,
        );
        let grid = NeighborGrid::build(exec, &xw, h, lo, hi);
        let field = Sph {
            x: &xw,
            v: &vw,
            grid: &grid,
            h,
        };
        let frame = WaterFrame {
            positions: &xw,
            velocities: &vw,
            forces: &zero,
            accelerations: &acc,
            ids: &ids,
            particle_mass: 1.0,
            particle_radius: radius,
            cell_size: spacing,
            dt,
            gravity: Vec3::zeros(),
            velocity_field: &field,
            boundary: &Open,
            near_surface: &[],
            domain_min: lo,
            domain_max: hi,
        };
        // v_f* from the water, then Eq. 14-15, then the position update.
        let mut vf: Vec<Vec3> = xf.iter().map(|x| field.sample(x)).collect();
        let apply = vec![
            if alpha > 0.0 {
                Transfer::Full
            } else {
                Transfer::None
            };
            xf.len()
        ];
        let mut speed = vec![0.0f32; xf.len()];
        stage.transfer(
            exec, &frame, &grid, &params, &xf, &mut vf, &mut spin, &apply, &mut speed, dt,
        );
        for (x, v) in xf.iter_mut().zip(&vf) {
            *x += v * dt;
            x.z = 0.0;
        }
        let t1 = t + dt;
        let (xw1, _): (Vec<Vec3>, Vec<Vec3>) = x0.iter().map(|&a| wave.particle(a, t1)).unzip();
        let near = |p: &Vec3| {
            xw1.iter()
                .map(|w| (w - p).norm())
                .fold(f32::INFINITY, f32::min)
        };
        out.spread
            .push(xf.iter().map(near).sum::<f32>() / n_foam as f32);
        out.off_wave.push(
            xf.iter()
                .map(|p| (p.y - wave.height(p.x, t1)).abs())
                .sum::<f32>()
                / n_foam as f32,
        );
        if s + 1 == steps {
            out.water = xw1;
        }
    }
    out.foam = xf;
    out
}
