//! The paper's first 2D validation (Sec. 5.1, Fig. 5, "rotating blob"): about 1000 particles in a
//! 2D Gaussian, started in rigid rotation v_p(0) = (x_0 - x_p) x omega_0 = omega_0 x (x_p - x_0),
//! omega_0 = (0, 0, 10) rad/s, no gravity, run for 2 s with and without the angular momentum of
//! Sec. 3.2 (Eq. 11-13). What is measured is the total angular momentum of the particles' motion,
//! L(t) = sum_p m (x_p - x_cm) x v_p, with v_p the velocity each step actually moves the particle by.
//! Used by the `fig5_blob` example and the `fig5_blob` test.
//!
//! # The base fluid
//! A small 2D weakly compressible SPH written for this experiment (the FLIP core is 3D and
//! grid-based; the paper's 2D tests are particle fluids):
//! - Wendland C2 kernel of support `h` = `support` rest spacings (4: about 50 neighbours at rest
//!   density, and the Gaussian stays in contact out to about 2 sigma);
//! - rest density = the Gaussian's peak density (nothing is compressed at the start), pressure
//!   c^2 (rho - rho0) clamped at 0 (no tension: clamped SPH has no tensile instability);
//! - cohesion: a central pair attraction with the shape of Akinci et al. 2013 (repulsive inside h/2,
//!   attractive outside), so the core holds together against its own centrifugal force (at
//!   `cohesion` = 30 m/s^2 or without it the whole blob is flung apart within ~0.3 s and stops
//!   interacting, and then even the base keeps ~98% of L: free particles conserve it);
//! - laminar viscosity of Morris et al. 1997: a pair force along v_p - v_np, not along
//!   x_p - x_np. Pressure and cohesion are central pair forces and conserve angular momentum
//!   exactly (with symplectic Euler too: the drift is along v); the viscous pair force is not
//!   central, and its torque is what a particle fluid loses: particles have no volume to take it up
//!   (the paper's Sec. 3.2 opening). At this resolution (the support is a quarter of the core's
//!   radius) it damps even rigid rotation, near the free surface;
//! - symplectic Euler, fixed dt.
//!
//! What happens: the Gaussian's outer third (sparse and in weak contact; beyond ~2.5 sigma the
//! spacing exceeds the support) is flung off by the centrifugal force and moves ballistically,
//! keeping its L exactly in both runs: at 2 s it carries about two thirds of L0. The rest contracts into a rotating drop, whose rotation the base damps
//! (it keeps ~23% of its share) and the method keeps (~98%). The `fig5_blob` example prints the
//! split.
//!
//! # Reading of "positions are updated with the angular velocity"
//! Fig. 5a: "all particles move with angular velocity omega_p = omega_0 ... continue to rotate while
//! maintaining their initial rotation momentum"; Sec. 5.1 end: "the position of water particles was
//! updated using angular velocity"; Sec. 1: "the angular velocity must be properly integrated into
//! the linear momentum". The reading used here, each step:
//! 1. Eq. 11 in the library's one reading (`angular::torque`, see `angular.rs`): tau_p =
//!    sum_np 1/2 (x_np - x_p) x f_{p <- np}, the lever from p to the neighbour and f_{p <- np} the
//!    SPH pair force the neighbour applies to p (the kernel is already in the pair force; 1/2
//!    shares each pair's torque between its two particles). This is exactly the angular momentum
//!    the pair forces take out of the particles' motion: summed over particles, sum_p tau_p =
//!    -dL/dt of the base step (central forces contribute nothing). Written with the force p
//!    applies to np, f_{np <- p} = -f_{p <- np}, it is the printed (x_p - x_np) x f_np. (With the
//!    other order, lever x_p - x_np on f_{p <- np}, it adds to the loss: L/L0 = 0.67 at 2 s against
//!    the base's 0.73.)
//! 2. Eq. 12: L_p += tau_p dt.
//! 3. Eq. 13: omega_p = L_p / I_p, with I_p the moment of inertia of p's kernel neighbourhood about
//!    its weighted centre, I_p = sum_q m w_qp |x_q - xbar_p|^2, w_qp = W(x_q - x_p) / sum W (poly6).
//!    This is the volume the paper's I_p = k m_p stands for (for a full neighbourhood
//!    I_p ~ m h^2 / 5; the paper's k = 1/30 is in its own length units, and I = m h^2 / 30 here
//!    overstates omega six times and makes angular momentum: L/L0 = 2.6). Where I_p is below
//!    `INERTIA_FLOOR` m h^2 (a particle with at most a close pair of neighbours) omega_p = 0 and
//!    its L_p stays stored: it cannot be expressed as motion.
//! 4. Transfer into the linear motion (Eq. 15's omega_p x (x_f - x_p) W_pf, with the water
//!    neighbours in the place of the foam): each neighbourhood turns rigidly about its centre,
//!    dv_q = beta sum_p w_qp omega_p x (x_q - xbar_p), beta = min(transfer_rate dt, 1), and gives up
//!    what it transfers, L_p -= beta L_p. Because xbar_p is the weighted centre, this adds exactly
//!    beta sum L_p to L (about any point) and no linear momentum.
//! 5. The positions move with the resulting velocity.
//!
//! Left out, with the reasons:
//! - Eq. 15's relative term -omega_pf: for water, omega_{p,np} (Eq. 14) is the base fluid's own
//!   relative rotation, already counted in L; subtracting it smooths the tangential relative
//!   velocity (XSPH-like) and the omega term cancels over a symmetric neighbourhood. Eq. 15 applied
//!   to the water this way, with omega_np = omega_0 held, gives 0.746 at 2 s against the base's
//!   0.734: no effect worth the name (an earlier attempt measured 0.69 with it vs 0.76 without).
//! - Moving positions by the spin velocity without putting it into v and without taking it from
//!   the store (a literal "positions updated with omega"): the store is never emptied and the drift
//!   torques the motion, L/L0 = 2.5 at 2 s.
//! - L_p(0) = I_p omega_0: "omega_p = omega_0" holds at the start through the velocity itself
//!   (Eq. 14 gives omega_{p,np} = omega_0 for every pair of a rigid rotation); L_p starts at 0
//!   and holds only rotation the motion has lost, so nothing is counted twice.
//!
//! Consequence, stated plainly: with this reading L plus the stored sum_p L_p is conserved up to
//! rounding, so L(t)/L0 = 1 - sum_p L_p / L0; the measured shortfall is the spin still stored (in
//! transit at `transfer_rate`, or stranded on particles without neighbours). The experiment checks
//! the bookkeeping and how much spin is held back, not a prediction that could come out either
//! way; `BlobRun::spin_ratio` and `BlobRun::stranded_ratio` report the stored part. With
//! `transfer_rate` infinite L/L0 = 1.0000 throughout.
//!
//! # Neighbour search
//! A sorted cell list (2D cell keys, sorted once a step) feeding per-step neighbour lists, not
//! `NeighborGrid`: the thrown-off tail reaches ~8 m while the cells are ~3 cm, and that grid's
//! dense cell array over the bounding box is capped by enlarging its cells, which made queries in
//! the dense core O(N) (30-110 s for a pair of runs in trials, against 4 s now).

use crate::angular::{kernel_q2, torque};
use crate::math::rng::{hash4, unit};
use crate::math::Vec3;
use crate::par::Exec;

/// Chunk length of the per-particle loops (about 8 chunks for 1000 particles).
const CHUNK: usize = 128;
/// Below this neighbourhood inertia (in m h^2; a full one is ~0.2) a particle's spin is not
/// expressed as motion.
pub const INERTIA_FLOOR: f32 = 0.01;

/// Settings of the rotating-blob experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlobParams {
    /// Number of particles.
    pub particles: usize,
    /// Standard deviation of the Gaussian along each axis (m).
    pub sigma: f32,
    /// Initial angular velocity omega_0 about z (rad/s).
    pub omega0: f32,
    /// Kernel support in rest spacings (the rest spacing is that of the Gaussian's peak density).
    pub support: f32,
    /// Speed of sound of the weakly compressible base (m/s).
    pub sound_speed: f32,
    /// Kinematic viscosity of the base (m^2/s).
    pub viscosity: f32,
    /// Peak pair attraction of the cohesion (m/s^2 per neighbour).
    pub cohesion: f32,
    /// Rate at which stored spin is handed to the motion (1/s); infinite = all of it every step.
    pub transfer_rate: f32,
    /// Time step (s).
    pub dt: f32,
    /// Simulated time (s).
    pub duration: f32,
    /// Seed of the Gaussian sample.
    pub seed: u64,
}

impl Default for BlobParams {
    fn default() -> Self {
        BlobParams {
            particles: 1000,
            sigma: 0.1,
            omega0: 10.0,
            support: 4.0,
            // 10 m/s: about 4 times the fastest speed in the held core (2.7 m/s). A soft base: the
            // cohesion compresses the held core to ~26% above rest density (41% at its centre).
            // At 20 m/s (dt halved, twice the run time) the core is ~4 times less compressed and
            // the figures are alike: method at least 0.978, base 0.804 at 2 s.
            sound_speed: 10.0,
            // The size of the usual artificial viscosity: Monaghan's alpha = 0.2 at this
            // resolution and sound speed (nu = alpha h c / 8, h = half the 3.2 cm support).
            viscosity: 4e-3,
            // Holds the core together; at 30 the whole blob is flung apart (measured); at 60 the
            // method keeps at least 0.977 and the base 0.837 at 2 s, at 200 0.956 and 0.685.
            cohesion: 100.0,
            // The paper's alpha = 10 (Eq. 15), as a rate: a per-step factor above 1 would hand
            // over more than is stored.
            transfer_rate: 10.0,
            // 0.4 h / c.
            dt: 1.25e-3,
            duration: 2.0,
            seed: 5,
        }
    }
}

impl BlobParams {
    /// Rest spacing: that of the Gaussian's peak number density N / (2 pi sigma^2).
    pub fn rest_spacing(&self) -> f32 {
        self.sigma * (std::f32::consts::TAU / self.particles as f32).sqrt()
    }
    /// Particle mass; the rest density (mass per area) is 1.
    pub fn mass(&self) -> f32 {
        self.rest_spacing().powi(2)
    }
    /// Kernel support (m).
    pub fn kernel_support(&self) -> f32 {
        self.support * self.rest_spacing()
    }
}

/// What one run measured.
#[derive(Clone, Debug, Default)]
pub struct BlobRun {
    /// Time of each record (s): every step from 0 to `duration`.
    pub times: Vec<f32>,
    /// L(t) / L0, L about the centre of mass with the velocity the step moved the particles by.
    pub l_ratio: Vec<f64>,
    /// Spin stored on the particles and not (yet) in the motion, sum_p L_p / L0 (0 for the base).
    pub spin_ratio: Vec<f64>,
    /// L at t = 0 as measured (the first step's velocity).
    pub l0: f64,
    /// omega_0 sum_p m |x_p - x_0|^2 of the sample: the analytic L of v = omega_0 x r.
    pub l0_sample: f64,
    /// omega_0 N m 2 sigma^2: the expectation of `l0_sample` over Gaussian samples.
    pub l0_gaussian: f64,
    /// Positions at t = 0 and at the end (z = 0).
    pub initial_positions: Vec<Vec3>,
    pub positions: Vec<Vec3>,
    /// Velocities of the last step.
    pub velocities: Vec<Vec3>,
    /// omega_p (z) of each particle at the end (0 for the base and where it is not expressed).
    pub spin: Vec<f32>,
    /// Spin left at the end on particles whose neighbourhood is too small to express it, / L0.
    pub stranded_ratio: f64,
    /// Particle mass.
    pub mass: f32,
}

impl BlobRun {
    /// Index of the record nearest to time `t`.
    fn index_at(&self, t: f32) -> usize {
        self.times
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs()))
            .map_or(0, |(i, _)| i)
    }

    /// L / L0 at the record nearest to time `t`.
    pub fn ratio_at(&self, t: f32) -> f64 {
        let i = self.index_at(t);
        self.l_ratio.get(i).copied().unwrap_or(f64::NAN)
    }

    /// Stored spin / L0 at the record nearest to time `t`.
    pub fn spin_at(&self, t: f32) -> f64 {
        let i = self.index_at(t);
        self.spin_ratio.get(i).copied().unwrap_or(f64::NAN)
    }

    /// Angular speed of each particle about the centre of mass at the end, ((x - c) x v) / |x - c|^2.
    pub fn angular_speeds(&self) -> Vec<f32> {
        let c = centre(&self.positions);
        self.positions
            .iter()
            .zip(&self.velocities)
            .map(|(x, v)| {
                let r = x - c;
                cross2(&r, v) / r.norm_squared().max(1e-12)
            })
            .collect()
    }
}

/// z component of a x b for vectors in the plane.
#[inline]
fn cross2(a: &Vec3, b: &Vec3) -> f32 {
    a.x * b.y - a.y * b.x
}

/// omega x r for omega = (0, 0, w).
#[inline]
fn turn(w: f32, r: &Vec3) -> Vec3 {
    Vec3::new(-w * r.y, w * r.x, 0.0)
}

fn centre(x: &[Vec3]) -> Vec3 {
    x.iter().sum::<Vec3>() / x.len().max(1) as f32
}

/// The Gaussian sample, centred on its centre of mass: radius by stratified inverse sampling of
/// the Rayleigh distribution (stratum i of N, jittered within it), angle uniform, both from the
/// counter-based hash of `seed`. Stratifying the radius keeps sum |x|^2 within ~0.2% of its
/// expectation 2 N sigma^2 while the positions stay random.
pub fn gaussian_blob(p: &BlobParams) -> Vec<Vec3> {
    let n = p.particles;
    let mut x: Vec<Vec3> = (0..n as u64)
        .map(|i| {
            let u = (i as f32 + unit(hash4(p.seed, 51, i, 0))) / n as f32;
            let th = std::f32::consts::TAU * unit(hash4(p.seed, 52, i, 0));
            let r = p.sigma * (-2.0 * (1.0 - u).max(1e-12).ln()).sqrt();
            Vec3::new(r * th.cos(), r * th.sin(), 0.0)
        })
        .collect();
    let c = centre(&x);
    x.iter_mut().for_each(|v| *v -= c);
    x
}

/// Wendland C2 in 2D with support h: (W, dW/dr).
#[inline]
fn wendland(r: f32, h: f32) -> (f32, f32) {
    let q = r / h;
    if q >= 1.0 {
        return (0.0, 0.0);
    }
    let a = 7.0 / (std::f32::consts::PI * h * h);
    let t = 1.0 - q;
    let t3 = t * t * t;
    (a * t3 * t * (1.0 + 4.0 * q), -20.0 * a * q * t3 / h)
}

/// Akinci et al. 2013 cohesion shape on q = r / h, scaled to [-1, 1] (-1 at 0, 1 at q = 1/2).
#[inline]
fn cohesion_shape(q: f32) -> f32 {
    if q >= 1.0 {
        return 0.0;
    }
    let s = (1.0 - q).powi(3) * q.powi(3) * 64.0;
    if q > 0.5 {
        s
    } else {
        2.0 * s - 1.0
    }
}

/// Total angular momentum about the centre of mass (f64 sums).
fn angular_momentum(x: &[Vec3], v: &[Vec3], m: f32) -> f64 {
    let n = x.len().max(1) as f64;
    let (cx, cy) = x.iter().fold((0.0f64, 0.0f64), |(a, b), p| {
        (a + p.x as f64, b + p.y as f64)
    });
    let (cx, cy) = (cx / n, cy / n);
    x.iter()
        .zip(v)
        .map(|(p, v)| (p.x as f64 - cx) * v.y as f64 - (p.y as f64 - cy) * v.x as f64)
        .sum::<f64>()
        * m as f64
}

/// Points sorted by 2D cell (row-major keys), for neighbour queries within one cell size.
struct CellList {
    inv_h: f32,
    keys: Vec<u64>,
    order: Vec<u32>,
}

impl CellList {
    const OFF: i64 = 1 << 30;

    fn key(ix: i64, iy: i64) -> u64 {
        (((iy + Self::OFF) as u64) << 32) | (ix + Self::OFF) as u64
    }

    fn cell(&self, p: &Vec3) -> (i64, i64) {
        (
            (p.x * self.inv_h).floor() as i64,
            (p.y * self.inv_h).floor() as i64,
        )
    }

    fn build(x: &[Vec3], h: f32) -> Self {
        let mut cl = CellList {
            inv_h: 1.0 / h,
            keys: Vec::new(),
            order: Vec::new(),
        };
        let mut pairs: Vec<(u64, u32)> = x
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let (a, b) = cl.cell(p);
                (Self::key(a, b), i as u32)
            })
            .collect();
        pairs.sort_unstable();
        cl.keys = pairs.iter().map(|k| k.0).collect();
        cl.order = pairs.iter().map(|k| k.1).collect();
        cl
    }

    /// Calls `f(j)` for every point in the 3 x 3 cells around `p`, in a fixed order.
    #[inline]
    fn for_each_candidate(&self, p: &Vec3, mut f: impl FnMut(usize)) {
        let (cx, cy) = self.cell(p);
        for dy in -1..=1 {
            let lo = Self::key(cx - 1, cy + dy);
            let hi = Self::key(cx + 1, cy + dy);
            let s = self.keys.partition_point(|&k| k < lo);
            let e = s + self.keys[s..].partition_point(|&k| k <= hi);
            for &j in &self.order[s..e] {
                f(j as usize);
            }
        }
    }
}

/// Each particle's neighbours within the support (excluding itself) with their distances, in a
/// fixed order: built once a step, read by every pass.
struct Neighbors {
    start: Vec<usize>,
    list: Vec<(u32, f32)>,
}

impl Neighbors {
    fn build(exec: &Exec, x: &[Vec3], h: f32) -> Self {
        let grid = CellList::build(x, h);
        let parts = exec.map_ranges(x.len(), CHUNK, |range| {
            let mut counts = Vec::with_capacity(range.len());
            let mut list = Vec::new();
            for i in range {
                let before = list.len();
                grid.for_each_candidate(&x[i], |j| {
                    let d = (x[j] - x[i]).norm();
                    if j != i && d < h {
                        list.push((j as u32, d));
                    }
                });
                counts.push(list.len() - before);
            }
            (counts, list)
        });
        let mut start = Vec::with_capacity(x.len() + 1);
        start.push(0);
        let mut list = Vec::new();
        for (counts, l) in parts {
            for c in counts {
                start.push(start[start.len() - 1] + c);
            }
            list.extend(l);
        }
        Neighbors { start, list }
    }

    #[inline]
    fn of(&self, i: usize) -> &[(u32, f32)] {
        &self.list[self.start[i]..self.start[i + 1]]
    }
}

/// Runs the experiment for `params.duration`; `with_method` false is the base fluid alone.
/// Results are identical for any worker count.
pub fn run_blob(exec: &Exec, params: BlobParams, with_method: bool) -> BlobRun {
    let p = params;
    let n = p.particles;
    let h = p.kernel_support();
    let m = p.mass();
    let rho0 = 1.0f32;
    let c2 = p.sound_speed * p.sound_speed;
    let (nu, kappa) = (p.viscosity, p.cohesion);
    let dt = p.dt;
    let steps = (p.duration / dt).round() as usize;
    let beta = (p.transfer_rate * dt).clamp(0.0, 1.0);
    let inv_h2 = 1.0 / (h * h);
    let eta2 = 0.01 * h * h;

    let mut x = gaussian_blob(&p);
    let mut v: Vec<Vec3> = x.iter().map(|r| turn(p.omega0, r)).collect();
    let mut out = BlobRun {
        mass: m,
        initial_positions: x.clone(),
        ..Default::default()
    };
    out.l0_sample =
        p.omega0 as f64 * m as f64 * x.iter().map(|r| r.norm_squared() as f64).sum::<f64>();
    out.l0_gaussian = p.omega0 as f64 * m as f64 * n as f64 * 2.0 * (p.sigma as f64).powi(2);

    let mut rho = vec![0.0f32; n];
    let mut press = vec![0.0f32; n];
    let mut force = vec![Vec3::zeros(); n];
    let mut tau = vec![0.0f32; n];
    let mut spin_l = vec![0.0f32; n];
    // Per particle's neighbourhood: (sum of weights, weighted centre, omega).
    let mut body = vec![(0.0f32, Vec3::zeros(), 0.0f32); n];
    let mut dv = vec![Vec3::zeros(); n];

    out.l0 = angular_momentum(&x, &v, m);
    out.times.push(0.0);
    out.l_ratio.push(1.0);
    out.spin_ratio.push(0.0);

    for s in 0..steps {
        let nbr = Neighbors::build(exec, &x, h);
        let (xs, nb) = (&x, &nbr);
        let w_self = wendland(0.0, h).0;
        // Density.
        exec.chunks_mut(&mut rho, CHUNK, |st, c| {
            for (o, r) in c.iter_mut().enumerate() {
                let sum: f32 = nb.of(st + o).iter().map(|&(_, d)| wendland(d, h).0).sum();
                *r = m * (w_self + sum);
            }
        });
        for (pr, r) in press.iter_mut().zip(&rho) {
            *pr = (c2 * (r - rho0)).max(0.0);
        }
        // Pair forces (pressure, cohesion, viscosity) and Eq. 11.
        {
            let (rr, pp, vs) = (&rho, &press, &v);
            exec.chunks_mut2(&mut force, &mut tau, CHUNK, |st, fc, tc| {
                for o in 0..fc.len() {
                    let i = st + o;
                    let (mut fsum, mut tsum) = (Vec3::zeros(), 0.0f32);
                    for &(j, d) in nb.of(i) {
                        let j = j as usize;
                        if d <= 0.0 {
                            continue;
                        }
                        let r = xs[i] - xs[j];
                        let dw = wendland(d, h).1;
                        // Every factor is symmetric in (i, j), times r or v_i - v_j: the pair
                        // force is antisymmetric bit for bit.
                        let pres = -m * m * (pp[i] / (rr[i] * rr[i]) + pp[j] / (rr[j] * rr[j]));
                        let coh = -kappa * m * cohesion_shape(d / h);
                        let central = r * ((pres * dw + coh) / d);
                        // Morris et al. 1997: m^2 (mu_i + mu_j) / (rho_i rho_j), mu = rho nu.
                        let visc = m * m * nu * (rr[i] + rr[j]) / (rr[i] * rr[j]) * (d * dw)
                            / (d * d + eta2);
                        let f_ij = central + (vs[i] - vs[j]) * visc;
                        fsum += f_ij;
                        // Eq. 11 in the library's one reading (`angular::torque`): lever
                        // x_np - x_p, f the pair force np applies to p, shared half and half.
                        tsum += 0.5 * torque(&(xs[j] - xs[i]), &f_ij).z;
                    }
                    fc[o] = fsum;
                    tc[o] = tsum;
                }
            });
        }
        for (vi, f) in v.iter_mut().zip(&force) {
            *vi += f * (dt / m);
        }
        if with_method {
            // Eq. 12.
            for (l, t) in spin_l.iter_mut().zip(&tau) {
                *l += t * dt;
            }
            // Eq. 13 with the neighbourhood's inertia about its weighted centre.
            let ls = &spin_l;
            exec.chunks_mut(&mut body, CHUNK, |st, c| {
                for (o, b) in c.iter_mut().enumerate() {
                    let i = st + o;
                    // The particle itself: weight 1 at d = 0.
                    let (mut sw, mut sd, mut sd2) = (1.0f32, Vec3::zeros(), 0.0f32);
                    for &(j, d) in nb.of(i) {
                        let r = xs[j as usize] - xs[i];
                        let w = kernel_q2(d * d * inv_h2);
                        sw += w;
                        sd += r * w;
                        sd2 += d * d * w;
                    }
                    // sum w |r - rbar|^2 / sum w = <|r|^2> - |rbar|^2, r relative to x_i (no
                    // cancellation between large numbers).
                    let rbar = sd / sw;
                    let inertia = m * (sd2 / sw - rbar.norm_squared()).max(0.0);
                    let om = if inertia > INERTIA_FLOOR * m * h * h {
                        ls[i] / inertia
                    } else {
                        0.0
                    };
                    *b = (sw, xs[i] + rbar, om);
                }
            });
            // Each neighbourhood turns rigidly about its centre (Eq. 15's omega_p x (x_f - x_p) W);
            // the neighbourhoods a particle belongs to are those of its own neighbours and itself.
            let bs = &body;
            exec.chunks_mut(&mut dv, CHUNK, |st, c| {
                for (o, dvi) in c.iter_mut().enumerate() {
                    let i = st + o;
                    let (sw, xbar, om) = bs[i];
                    let mut sum = turn(om, &(xs[i] - xbar)) / sw;
                    for &(j, d) in nb.of(i) {
                        let (sw, xbar, om) = bs[j as usize];
                        if om != 0.0 {
                            let w = kernel_q2(d * d * inv_h2);
                            sum += turn(om, &(xs[i] - xbar)) * (w / sw);
                        }
                    }
                    *dvi = sum * beta;
                }
            });
            for (vi, d) in v.iter_mut().zip(&dv) {
                *vi += d;
            }
            // What was handed over leaves the store.
            for (l, b) in spin_l.iter_mut().zip(&body) {
                if b.2 != 0.0 {
                    *l -= beta * *l;
                }
            }
        }
        // Drift, then record with the velocity the particles were just moved by (the drift is
        // along v, so L is the same before and after it).
        for (xi, vi) in x.iter_mut().zip(&v) {
            *xi += vi * dt;
        }
        out.times.push((s + 1) as f32 * dt);
        out.l_ratio.push(angular_momentum(&x, &v, m) / out.l0);
        out.spin_ratio
            .push(spin_l.iter().map(|&a| a as f64).sum::<f64>() / out.l0);
    }
    out.positions = x;
    out.velocities = v;
    out.spin = body.iter().map(|b| b.2).collect();
    out.stranded_ratio = spin_l
        .iter()
        .zip(&body)
        .filter(|(_, b)| b.2 == 0.0)
        .map(|(l, _)| *l as f64)
        .sum::<f64>()
        / out.l0;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cohesion_shape_and_kernel() {
        assert_eq!(cohesion_shape(0.0), -1.0);
        assert!((cohesion_shape(0.5) - 1.0).abs() < 1e-6);
        assert_eq!(cohesion_shape(1.0), 0.0);
        // Wendland C2 2D integrates to 1 over the disc.
        let h = 0.1f32;
        let k = 2000;
        let integral: f32 = (0..k)
            .map(|i| {
                let r = (i as f32 + 0.5) / k as f32 * h;
                wendland(r, h).0 * std::f32::consts::TAU * r * h / k as f32
            })
            .sum();
        assert!((integral - 1.0).abs() < 1e-3, "{integral}");
    }

    #[test]
    fn base_without_viscosity_conserves_angular_momentum() {
        // Pressure and cohesion are central pair forces and symplectic Euler drifts along v: L is
        // conserved to rounding (f32 state, 200 steps: ~1e-6), and nothing is stored as spin.
        let p = BlobParams {
            viscosity: 0.0,
            duration: 0.25,
            ..Default::default()
        };
        let exec = Exec::new(1).unwrap();
        for with in [false, true] {
            let run = run_blob(&exec, p, with);
            for (&l, &s) in run.l_ratio.iter().zip(&run.spin_ratio) {
                assert!((l - 1.0).abs() < 1e-4, "L/L0 = {l} with the method {with}");
                assert!(s.abs() < 1e-4, "stored spin {s}");
            }
        }
    }

    #[test]
    fn cell_list_matches_brute_force() {
        let p = BlobParams::default();
        let x = gaussian_blob(&p);
        let h = p.kernel_support();
        let g = CellList::build(&x, h);
        for i in (0..x.len()).step_by(37) {
            let mut seen = 0;
            g.for_each_candidate(&x[i], |j| {
                if (x[j] - x[i]).norm() < h {
                    seen += 1;
                }
            });
            let brute = x.iter().filter(|q| (*q - x[i]).norm() < h).count();
            assert_eq!(seen, brute);
        }
    }
}
