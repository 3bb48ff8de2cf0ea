//! The measures of the paper's claim (Sec. 5.2) for one foam set: with the angular-momentum method
//! the foam moves more freely relative to the water (slip), is less clumped (Clark-Evans ratio of
//! what the camera sees), spreads further, and follows a tornado symmetrically (Fig. 13: counts in
//! eight sectors about its axis). Read-only: measuring never changes the foam or the water.
//!
//! Which foam each measure takes:
//! - `visible`, `clark_evans_r`, `sectors`: the foam that is seen, SPRAY, WAVE and SURFACE (bubbles
//!   are under the water);
//! - `slip_rms`: the foam the water carries, WAVE, SURFACE and BUBBLE (spray flies on its own);
//! - `spread`, `by_kind`, `count`: every foam particle.
//!
//! Results are bit-identical for any worker count: per-particle work is cut into chunks of a fixed
//! size and the chunks' sums (f64) are added in chunk order.

use super::{FoamSet, BUBBLE, SPRAY};
use crate::frame::WaterFrame;
use crate::math::camera::Camera;
use crate::math::Vec3;
use crate::par::{Exec, CHUNK};
use crate::screen::ScreenMaps;
use std::ops::Range;

/// The line the symmetry measure (`FoamMetrics::sectors`) turns about, and how far from it foam
/// counts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricsAxis {
    /// A point on the axis (m).
    pub center: Vec3,
    /// Direction of the axis (any length; a zero vector means +y).
    pub axis: Vec3,
    /// Only foam within this distance of the axis counts (m); +inf counts all.
    pub radius: f32,
}

impl MetricsAxis {
    /// The vertical line through the centre of the box `min..max`: "vertical" is against
    /// `gravity` (+y when gravity is zero); the radius is a quarter of the box's smaller
    /// horizontal extent (along the two coordinate axes other than the one nearest the vertical),
    /// so the far corners of the box do not decide the symmetry. For the tornado preset (a 1 m
    /// cube, vortex on the centre line, core radius 0.2 m) that is the 0.25 m about the funnel.
    pub fn for_domain(min: Vec3, max: Vec3, gravity: Vec3) -> MetricsAxis {
        let axis = if gravity.norm() > 0.0 {
            -gravity.normalize()
        } else {
            Vec3::y()
        };
        let up = axis.iamax();
        let ext = max - min;
        let horizontal = (0..3)
            .filter(|&a| a != up)
            .map(|a| ext[a])
            .fold(f32::INFINITY, f32::min);
        MetricsAxis {
            center: (min + max) * 0.5,
            axis,
            radius: 0.25 * horizontal,
        }
    }

    /// `for_domain` with the frame's box and gravity: the default of every measuring call.
    pub fn for_frame(frame: &WaterFrame) -> MetricsAxis {
        MetricsAxis::for_domain(frame.domain_min, frame.domain_max, frame.gravity)
    }

    /// Unit axis a, and the unit vector e1 where sector 0 starts (the coordinate axis least
    /// aligned with a, made perpendicular: +x for a vertical axis); e2 = a x e1.
    fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let a = if self.axis.norm() > 0.0 && self.axis.iter().all(|c| c.is_finite()) {
            self.axis.normalize()
        } else {
            Vec3::y()
        };
        let t = Vec3::ith(a.iamin(), 1.0);
        let e1 = (t - a * a.dot(&t)).normalize();
        (a, e1, a.cross(&e1))
    }
}

/// The measures of one foam set after a step. Undefined measures are NaN (see each field); a
/// `Default` value is all zeros and means "not measured".
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FoamMetrics {
    /// Foam particles measured (every kind).
    pub count: u32,
    /// Count of each kind: SPRAY = 0, WAVE = 1, SURFACE = 2, BUBBLE = 3.
    pub by_kind: [u32; 4],
    /// Foam that is not a bubble and is inside the camera's view frustum (`Camera::sees`):
    /// in the viewport, between near and far. 0 without a camera.
    pub visible: u32,
    /// Visible foam that projects onto a screen-map node that sees water (finite depth): the
    /// points `clark_evans_r` is computed from.
    pub clark_evans_points: u32,
    /// Screen area covered by water (pixels^2): nodes of the depth map with a finite depth, times
    /// the map spacing squared. 0 without a camera or maps.
    pub water_area_px: f32,
    /// Clark-Evans ratio R = mean nearest-neighbour distance / (0.5 / sqrt(N / A)) of the
    /// `clark_evans_points` in screen space (pixels), N their count, A = `water_area_px`. R = 1
    /// for a random (Poisson) pattern, < 1 clumped, 2 for a square lattice, up to 2.15 for a
    /// hexagonal one. No edge correction (a pattern filling a small window reads a little above
    /// its true R). NaN with fewer than 2 points, no water area, or no camera or maps.
    pub clark_evans_r: f32,
    /// RMS over WAVE, SURFACE and BUBBLE foam of |v_f - u(x_f)|, u the water's velocity field
    /// (m/s): how freely the foam moves relative to the water. NaN when there is no such foam.
    pub slip_rms: f32,
    /// RMS distance of every foam particle from their centroid (m). NaN when there is no foam.
    pub spread: f32,
    /// Non-bubble foam within `MetricsAxis::radius` of the axis, counted in 8 equal angular
    /// sectors about it: sector k covers angles [k, k + 1) * 45 degrees from e1 (+x for a
    /// vertical axis), counter-clockwise seen from the axis' tip.
    pub sectors: [u32; 8],
    /// max / min of `sectors`: 1 for foam spread evenly round the axis. +inf when some sector is
    /// empty and another is not; NaN when all are empty.
    pub sector_ratio: f32,
}

/// Partial sums of one chunk of foam particles.
#[derive(Default)]
struct Part {
    by_kind: [u32; 4],
    visible: u32,
    points: Vec<[f32; 2]>,
    slip2: f64,
    slip_n: u32,
    sum_x: [f64; 3],
    sum_x2: f64,
    sectors: [u32; 8],
}

/// `f` over consecutive chunks of `CHUNK` indices of `0..n`, in chunk order, on `exec` or here.
fn ranges<R: Send>(
    exec: Option<&Exec>,
    n: usize,
    f: impl Fn(Range<usize>) -> R + Sync + Send,
) -> Vec<R> {
    match exec {
        Some(e) => e.map_ranges(n, CHUNK, f),
        None => {
            let count = n.div_ceil(CHUNK);
            (0..count)
                .map(|i| f(i * CHUNK..((i + 1) * CHUNK).min(n)))
                .collect()
        }
    }
}

/// Measures one foam set against the water frame of the same step, serially. `camera` and `maps`
/// (the screen maps of that step, made with that camera) are needed for `visible` and
/// `clark_evans_r`; without them those are 0 and NaN.
pub fn measure(
    set: &FoamSet,
    frame: &WaterFrame,
    camera: Option<&Camera>,
    maps: Option<&ScreenMaps>,
    axis: &MetricsAxis,
) -> FoamMetrics {
    measure_with(None, set, frame, camera, maps, axis)
}

/// `measure` on the worker threads of `exec` (when given); bit-identical to the serial one.
pub fn measure_with(
    exec: Option<&Exec>,
    set: &FoamSet,
    frame: &WaterFrame,
    camera: Option<&Camera>,
    maps: Option<&ScreenMaps>,
    axis: &MetricsAxis,
) -> FoamMetrics {
    let n = set.len();
    let (a, e1, e2) = axis.basis();
    let sector = std::f32::consts::TAU / 8.0;
    // A map node per pixel position: (i, j) at pixels (i h, j h); water where depth is finite.
    let on_water = |s: &Vec3| -> bool {
        let Some(m) = maps else { return false };
        if m.spacing.is_nan() || m.spacing <= 0.0 {
            return false;
        }
        let (i, j) = (
            (s.x / m.spacing + 0.5).floor(),
            (s.y / m.spacing + 0.5).floor(),
        );
        if !(i >= 0.0 && j >= 0.0 && (i as usize) < m.nx && (j as usize) < m.ny) {
            return false;
        }
        m.depth
            .get(m.index(i as usize, j as usize))
            .is_some_and(|d| d.is_finite())
    };
    let parts = ranges(exec, n, |r| {
        let mut p = Part::default();
        for i in r {
            let x = set.x[i];
            let k = set.kind[i];
            p.by_kind[(k as usize).min(3)] += 1;
            for c in 0..3 {
                p.sum_x[c] += x[c] as f64;
            }
            p.sum_x2 += x.cast::<f64>().norm_squared();
            if k != SPRAY {
                let d = (set.v[i] - frame.velocity_field.sample(&x)).cast::<f64>();
                p.slip2 += d.norm_squared();
                p.slip_n += 1;
            }
            if k == BUBBLE {
                continue;
            }
            if let Some(cam) = camera {
                if cam.sees(&x) {
                    p.visible += 1;
                    if let Some(s) = cam.project(&x) {
                        if s.x.is_finite() && s.y.is_finite() && on_water(&s) {
                            p.points.push([s.x, s.y]);
                        }
                    }
                }
            }
            let d = x - axis.center;
            let r = d - a * a.dot(&d);
            if r.norm() <= axis.radius {
                let ang = r
                    .dot(&e2)
                    .atan2(r.dot(&e1))
                    .rem_euclid(std::f32::consts::TAU);
                p.sectors[((ang / sector) as usize).min(7)] += 1;
            }
        }
        p
    });
    let mut m = FoamMetrics {
        count: n as u32,
        ..Default::default()
    };
    let (mut slip2, mut slip_n, mut sx, mut sx2) = (0.0f64, 0u32, [0.0f64; 3], 0.0f64);
    let mut points = Vec::new();
    for p in parts {
        for k in 0..4 {
            m.by_kind[k] += p.by_kind[k];
        }
        for k in 0..8 {
            m.sectors[k] += p.sectors[k];
        }
        m.visible += p.visible;
        points.extend_from_slice(&p.points);
        slip2 += p.slip2;
        slip_n += p.slip_n;
        for c in 0..3 {
            sx[c] += p.sum_x[c];
        }
        sx2 += p.sum_x2;
    }
    m.slip_rms = if slip_n > 0 {
        (slip2 / slip_n as f64).sqrt() as f32
    } else {
        f32::NAN
    };
    m.spread = if n > 0 {
        let nn = n as f64;
        let c2 = (sx[0] * sx[0] + sx[1] * sx[1] + sx[2] * sx[2]) / (nn * nn);
        (sx2 / nn - c2).max(0.0).sqrt() as f32
    } else {
        f32::NAN
    };
    m.sector_ratio = sector_ratio(&m.sectors);
    m.clark_evans_points = points.len() as u32;
    m.water_area_px = maps.map_or(0.0, water_area_px) as f32;
    m.clark_evans_r = if camera.is_some() && maps.is_some() {
        clark_evans_with(exec, &points, m.water_area_px as f64)
    } else {
        f32::NAN
    };
    m
}

/// max / min of the sector counts: NaN when all are 0, +inf when only some are.
pub fn sector_ratio(sectors: &[u32]) -> f32 {
    let max = sectors.iter().copied().max().unwrap_or(0);
    let min = sectors.iter().copied().min().unwrap_or(0);
    match (max, min) {
        (0, _) => f32::NAN,
        (_, 0) => f32::INFINITY,
        _ => max as f32 / min as f32,
    }
}

/// Screen area covered by water (pixels^2): depth-map nodes with a finite depth (the splat marks
/// nodes that see no water with +inf) times spacing^2.
pub fn water_area_px(maps: &ScreenMaps) -> f64 {
    let nodes = maps.depth.iter().filter(|d| d.is_finite()).count();
    nodes as f64 * (maps.spacing as f64).powi(2)
}

/// Clark-Evans ratio of 2D points in a window of `area` (same units squared), serially. NaN with
/// fewer than 2 points or a non-positive area.
pub fn clark_evans(points: &[[f32; 2]], area: f64) -> f32 {
    clark_evans_with(None, points, area)
}

fn clark_evans_with(exec: Option<&Exec>, points: &[[f32; 2]], area: f64) -> f32 {
    let n = points.len();
    if n < 2 || !(area > 0.0 && area.is_finite()) {
        return f32::NAN;
    }
    let mean = mean_nearest_neighbour(exec, points);
    (mean / (0.5 / (n as f64 / area).sqrt())) as f32
}

/// Mean distance from each point to its nearest other point, through a uniform bin grid of about
/// one point per bin (exact: rings of bins are searched until no closer point can remain).
/// NaN with fewer than 2 points.
pub fn mean_nearest_neighbour(exec: Option<&Exec>, points: &[[f32; 2]]) -> f64 {
    let n = points.len();
    if n < 2 {
        return f64::NAN;
    }
    let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
    for p in points {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let (wx, wy) = ((hi[0] - lo[0]) as f64, (hi[1] - lo[1]) as f64);
    // About one point per bin; points on a line get about one bin each along it.
    let mut cell = (wx * wy / n as f64).sqrt().max(wx.max(wy) / n as f64);
    if !(cell > 0.0 && cell.is_finite()) {
        cell = 1.0;
    }
    let gx = (wx / cell).floor() as usize + 1;
    let gy = (wy / cell).floor() as usize + 1;
    let bin_of = |p: &[f32; 2]| {
        let i = (((p[0] as f64 - lo[0] as f64) / cell) as usize).min(gx - 1);
        let j = (((p[1] as f64 - lo[1] as f64) / cell) as usize).min(gy - 1);
        (i, j)
    };
    // Counting sort by bin, stable (point order within a bin).
    let mut start = vec![0u32; gx * gy + 1];
    for p in points {
        let (i, j) = bin_of(p);
        start[i + gx * j + 1] += 1;
    }
    for b in 0..gx * gy {
        start[b + 1] += start[b];
    }
    let mut fill = start.clone();
    let mut order = vec![0u32; n];
    for (k, p) in points.iter().enumerate() {
        let (i, j) = bin_of(p);
        let b = i + gx * j;
        order[fill[b] as usize] = k as u32;
        fill[b] += 1;
    }
    let nearest = |k: usize| -> f64 {
        let p = points[k];
        let (ci, cj) = bin_of(&p);
        let mut best = f64::INFINITY;
        let visit = |i: usize, j: usize, best: &mut f64| {
            let b = i + gx * j;
            for &o in &order[start[b] as usize..start[b + 1] as usize] {
                if o as usize == k {
                    continue;
                }
                let q = points[o as usize];
                let (dx, dy) = ((q[0] - p[0]) as f64, (q[1] - p[1]) as f64);
                *best = best.min(dx * dx + dy * dy);
            }
        };
        let rings = gx.max(gy);
        for ring in 0..=rings {
            let (i0, i1) = (ci as isize - ring as isize, ci as isize + ring as isize);
            let (j0, j1) = (cj as isize - ring as isize, cj as isize + ring as isize);
            for j in j0.max(0)..=j1.min(gy as isize - 1) {
                if j == j0 || j == j1 {
                    for i in i0.max(0)..=i1.min(gx as isize - 1) {
                        visit(i as usize, j as usize, &mut best);
                    }
                } else {
                    // Inside rows of the ring only its two end bins are new.
                    if i0 >= 0 {
                        visit(i0 as usize, j as usize, &mut best);
                    }
                    if i1 < gx as isize {
                        visit(i1 as usize, j as usize, &mut best);
                    }
                }
            }
            // Any point in a farther ring is at least `ring` bins away.
            if best.is_finite() && best.sqrt() <= ring as f64 * cell {
                break;
            }
        }
        best.sqrt()
    };
    let sums = ranges(exec, n, |r| r.map(nearest).sum::<f64>());
    sums.into_iter().sum::<f64>() / n as f64
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::foam::{SURFACE, WAVE};
    use crate::frame::{Boundary, VelocityField};
    use crate::math::camera::{CameraDesc, ClipDepth};
    use crate::math::motion::MatrixLayout;
    use crate::math::rng::{hash4, unit};

    /// Solid-body rotation about the y axis at 2 rad/s.
    struct Spin;
    impl VelocityField for Spin {
        fn sample(&self, p: &Vec3) -> Vec3 {
            Vec3::new(2.0 * p.z, 0.0, -2.0 * p.x)
        }
    }
    struct Open;
    impl Boundary for Open {
        fn keep_inside(&self, _x: &mut [Vec3], _v: &mut [Vec3]) {}
    }

    pub(crate) fn frame() -> WaterFrame<'static> {
        WaterFrame {
            positions: &[],
            velocities: &[],
            forces: &[],
            accelerations: &[],
            ids: &[],
            particle_mass: 1.0,
            particle_radius: 0.01,
            cell_size: 0.02,
            dt: 0.01,
            gravity: Vec3::new(0.0, -9.81, 0.0),
            velocity_field: &Spin,
            boundary: &Open,
            near_surface: &[],
            domain_min: Vec3::new(-1.0, -1.0, -1.0),
            domain_max: Vec3::new(1.0, 1.0, 1.0),
        }
    }

    fn set_of(x: &[Vec3], v: &[Vec3], kind: &[u32]) -> FoamSet {
        let n = x.len();
        FoamSet {
            x: x.to_vec(),
            v: v.to_vec(),
            life: vec![1.0; n],
            kind: kind.to_vec(),
            label: kind.to_vec(),
            angular_speed: vec![0.0; n],
            spin: vec![Vec3::zeros(); n],
            id: (0..n as u64).collect(),
        }
    }

    /// Orthographic camera at the origin looking down -z at the unit square x, y in [0, 1]:
    /// pixel = (W x, H (1 - y)).
    pub(crate) fn ortho(px: u32) -> Camera {
        let (n, f) = (0.1f32, 10.0f32);
        #[rustfmt::skip]
        let projection = [
            2.0, 0.0, 0.0, 0.0,
            0.0, 2.0, 0.0, 0.0,
            0.0, 0.0, -2.0 / (f - n), 0.0,
            -1.0, -1.0, -(f + n) / (f - n), 1.0,
        ];
        #[rustfmt::skip]
        let view = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        Camera::new(CameraDesc {
            view,
            projection,
            layout: MatrixLayout::Default,
            clip_depth: ClipDepth::NegOneToOne,
            ndc_y_down: false,
            viewport: [px, px],
        })
        .unwrap()
    }

    /// Maps of `px` x `px` pixels at spacing 2, water at every node but the left `dry` columns.
    fn maps(px: u32, dry: usize) -> ScreenMaps {
        let n = (px / 2) as usize;
        let mut depth = vec![1.0f32; n * n];
        for j in 0..n {
            for i in 0..dry {
                depth[i + n * j] = f32::INFINITY;
            }
        }
        ScreenMaps {
            nx: n,
            ny: n,
            spacing: 2.0,
            depth,
            ..Default::default()
        }
    }

    #[test]
    fn square_lattice_is_two() {
        // n x n points at spacing s in the n s x n s window they tile: every nearest neighbour is
        // at s and the Poisson expectation is 0.5 s, so R = 2 exactly; 1e-5 is f32 rounding.
        for n in [2usize, 7, 40] {
            let s = 3.0f32;
            let pts: Vec<[f32; 2]> = (0..n * n)
                .map(|k| [((k % n) as f32 + 0.5) * s, ((k / n) as f32 + 0.5) * s])
                .collect();
            let area = (n as f64 * s as f64).powi(2);
            let r = clark_evans(&pts, area);
            assert!((r - 2.0).abs() < 1e-5, "n = {n}: R = {r}");
        }
    }

    #[test]
    fn uniform_random_points_are_one() {
        // N uniform points in the unit square. Without edge correction Donnelly (1978) gives
        // E[r] = 0.5 sqrt(A/N) + (0.0514 + 0.041/sqrt(N)) P/N and
        // Var[r] = 0.0703 A/N^2 + 0.037 P sqrt(A/N^5) (P the perimeter); the classic standard
        // error of r is 0.26136/sqrt(N^2/A). We accept R within 4 of Donnelly's standard errors
        // of his expectation (about +0.02 above 1 at N = 400), and within 0.15 of 1 outright.
        let exec = Exec::new(2).unwrap();
        for (seed, n) in [(1u64, 400usize), (2, 1000), (3, 300)] {
            let pts: Vec<[f32; 2]> = (0..n as u64)
                .map(|i| [unit(hash4(seed, 9, i, 0)), unit(hash4(seed, 9, i, 1))])
                .collect();
            let (a, p, nf) = (1.0f64, 4.0f64, n as f64);
            let er = 0.5 * (a / nf).sqrt() + (0.0514 + 0.041 / nf.sqrt()) * p / nf;
            let sd = (0.0703 * a / (nf * nf) + 0.037 * p * (a / nf.powi(5)).sqrt()).sqrt();
            let expect = er / (0.5 * (a / nf).sqrt());
            let tol = 4.0 * sd / (0.5 * (a / nf).sqrt());
            let r = clark_evans(&pts, a);
            println!("N = {n}: R = {r:.4}, expected {expect:.4} +- {tol:.4}");
            assert!(
                (r as f64 - expect).abs() < tol && (r - 1.0).abs() < 0.15,
                "N = {n}: R = {r}, expected {expect:.3} +- {tol:.3}"
            );
            // The bin search is exact: brute force agrees, and so do two workers.
            let brute: f64 = (0..n)
                .map(|i| {
                    (0..n)
                        .filter(|&j| j != i)
                        .map(|j| {
                            let (dx, dy) = (
                                (pts[j][0] - pts[i][0]) as f64,
                                (pts[j][1] - pts[i][1]) as f64,
                            );
                            dx * dx + dy * dy
                        })
                        .fold(f64::INFINITY, f64::min)
                        .sqrt()
                })
                .sum::<f64>()
                / nf;
            let bins = mean_nearest_neighbour(None, &pts);
            assert!((bins - brute).abs() < 1e-12, "{bins} vs {brute}");
            assert_eq!(
                mean_nearest_neighbour(Some(&exec), &pts).to_bits(),
                bins.to_bits()
            );
        }
    }

    #[test]
    fn tight_clusters_are_well_below_one() {
        // 40 clusters of 10 points within 0.002 of their centre in the unit square: the nearest
        // neighbour is about 1e-3 against 0.025 for 400 random points, R about 0.05; < 0.3 is
        // far from the random 1 +- 0.03.
        let pts: Vec<[f32; 2]> = (0..400u64)
            .map(|i| {
                let c = i / 10;
                let cx = 0.05 + 0.9 * unit(hash4(5, 1, c, 0));
                let cy = 0.05 + 0.9 * unit(hash4(5, 1, c, 1));
                [
                    cx + 0.002 * (unit(hash4(5, 2, i, 0)) - 0.5),
                    cy + 0.002 * (unit(hash4(5, 2, i, 1)) - 0.5),
                ]
            })
            .collect();
        let r = clark_evans(&pts, 1.0);
        println!("clusters: R = {r:.4}");
        assert!(r < 0.3, "R = {r}");
    }

    #[test]
    fn clark_evans_edge_cases() {
        assert!(clark_evans(&[], 1.0).is_nan());
        assert!(clark_evans(&[[0.0, 0.0]], 1.0).is_nan());
        assert!(clark_evans(&[[0.0, 0.0], [1.0, 0.0]], 0.0).is_nan());
        // Coincident points: nearest neighbour 0, R = 0; collinear points: spacing 1, N = 5 in
        // area 25 gives the expected 0.5 / sqrt(0.2) = 1.118, R = 0.894 (1e-5: f32 rounding).
        assert_eq!(clark_evans(&[[2.0, 2.0]; 3], 1.0), 0.0);
        let line: Vec<[f32; 2]> = (0..5).map(|i| [i as f32, 0.0]).collect();
        let r = clark_evans(&line, 25.0);
        assert!((r - (1.0 / (0.5 / 0.2f32.sqrt()))).abs() < 1e-5, "{r}");
    }

    #[test]
    fn measure_through_a_camera_and_maps() {
        // A 20 x 20 lattice on the unit square at z = -1 seen by the orthographic camera of 200 px:
        // pixel spacing 10, area 200^2, R = 2 (1e-4: f32 rounding of the projection). Bubbles
        // and foam behind the camera are not visible; without maps R is NaN.
        let cam = ortho(200);
        let mut x: Vec<Vec3> = (0..400)
            .map(|k| {
                Vec3::new(
                    ((k % 20) as f32 + 0.5) / 20.0,
                    ((k / 20) as f32 + 0.5) / 20.0,
                    -1.0,
                )
            })
            .collect();
        let mut kind = vec![SURFACE; 400];
        x.push(Vec3::new(0.5, 0.5, 1.0)); // behind the camera
        kind.push(WAVE);
        x.push(Vec3::new(0.51, 0.5, -1.0)); // a bubble
        kind.push(BUBBLE);
        let v: Vec<Vec3> = x.iter().map(|p| Spin.sample(p)).collect();
        let set = set_of(&x, &v, &kind);
        let f = frame();
        let ax = MetricsAxis::for_frame(&f);
        let wet = maps(200, 0);
        let m = measure(&set, &f, Some(&cam), Some(&wet), &ax);
        assert_eq!(m.count, 402);
        assert_eq!(m.by_kind, [0, 1, 400, 1]);
        assert_eq!(m.visible, 400);
        assert_eq!(m.clark_evans_points, 400);
        assert_eq!(m.water_area_px, 40000.0);
        assert!((m.clark_evans_r - 2.0).abs() < 1e-4, "{}", m.clark_evans_r);
        // The left quarter dry: those 100 points leave the window and so does its area;
        // the lattice still reads R = 2.
        let m = measure(&set, &f, Some(&cam), Some(&maps(200, 25)), &ax);
        assert_eq!(m.clark_evans_points, 300);
        assert!((m.clark_evans_r - 2.0).abs() < 1e-4, "{}", m.clark_evans_r);
        let m = measure(&set, &f, Some(&cam), None, &ax);
        assert_eq!(m.visible, 400);
        assert!(m.clark_evans_r.is_nan() && m.water_area_px == 0.0);
        let m = measure(&set, &f, None, None, &ax);
        assert_eq!(m.visible, 0);
        assert!(m.clark_evans_r.is_nan());
        // Serial and on two workers, bit for bit.
        let exec = Exec::new(2).unwrap();
        let a = measure_with(Some(&exec), &set, &f, Some(&cam), Some(&wet), &ax);
        let b = measure(&set, &f, Some(&cam), Some(&wet), &ax);
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }

    #[test]
    fn slip_is_the_velocity_offset() {
        // Foam moving with the analytic field: slip 0 exactly (the same f32 arithmetic). Offset
        // by (0.3, 0, -0.4): slip 0.5 m/s (1e-6: f32 rounding). Spray is not carried and does not
        // count, however fast.
        let f = frame();
        let ax = MetricsAxis::for_frame(&f);
        let x: Vec<Vec3> = (0..50u64)
            .map(|i| {
                let u = crate::math::rng::unit3(hash4(3, 4, i, 0));
                Vec3::new(u[0] - 0.5, u[1] - 0.5, u[2] - 0.5)
            })
            .collect();
        let mut kind: Vec<u32> = (0..50).map(|i| [WAVE, SURFACE, BUBBLE][i % 3]).collect();
        kind[7] = SPRAY;
        let mut v: Vec<Vec3> = x.iter().map(|p| Spin.sample(p)).collect();
        v[7] += Vec3::new(50.0, 0.0, 0.0);
        let m = measure(&set_of(&x, &v, &kind), &f, None, None, &ax);
        assert_eq!(m.slip_rms, 0.0);
        let off = Vec3::new(0.3, 0.0, -0.4);
        let v2: Vec<Vec3> = v.iter().map(|w| w + off).collect();
        let m = measure(&set_of(&x, &v2, &kind), &f, None, None, &ax);
        assert!((m.slip_rms - 0.5).abs() < 1e-6, "{}", m.slip_rms);
        // Only spray: no carried foam, slip undefined.
        let m = measure(&set_of(&x[..1], &v[..1], &[SPRAY]), &f, None, None, &ax);
        assert!(m.slip_rms.is_nan());
    }

    #[test]
    fn spread_of_a_ring_is_its_radius() {
        // 64 points on a circle of radius 0.3 about (0.1, 0.2, 0): the centroid is the centre and
        // every point is 0.3 from it (1e-6: f32 positions, f64 sums). No foam: NaN.
        let f = frame();
        let ax = MetricsAxis::for_frame(&f);
        let x: Vec<Vec3> = (0..64)
            .map(|k| {
                let t = k as f32 / 64.0 * std::f32::consts::TAU;
                Vec3::new(0.1 + 0.3 * t.cos(), 0.2, 0.3 * t.sin())
            })
            .collect();
        let v = vec![Vec3::zeros(); 64];
        let m = measure(&set_of(&x, &v, &[SURFACE; 64]), &f, None, None, &ax);
        assert!((m.spread - 0.3).abs() < 1e-6, "{}", m.spread);
        let m = measure(&FoamSet::default(), &f, None, None, &ax);
        assert!(m.spread.is_nan() && m.slip_rms.is_nan() && m.sector_ratio.is_nan());
        assert_eq!(m.count, 0);
    }

    #[test]
    fn sectors_of_a_ring_and_a_half_ring() {
        // The default axis of the 2 m cube: the y axis, radius 0.5. A ring of 80 points at
        // radius 0.3, at angles off the sector edges: 10 a sector, ratio 1 exactly. With e1 = +x
        // and e2 = y x x = -z, angles in (0, 180) degrees have z < 0, so the half ring z < 0
        // fills sectors 0-3 and leaves 4-7 empty: ratio +inf.
        // Foam beyond the radius and bubbles do not count.
        let f = frame();
        let ax = MetricsAxis::for_frame(&f);
        assert_eq!(ax.center, Vec3::zeros());
        assert!((ax.radius - 0.5).abs() < 1e-6 && (ax.axis - Vec3::y()).norm() < 1e-6);
        let ring: Vec<Vec3> = (0..80)
            .map(|k| {
                let t = (k as f32 + 0.5) / 80.0 * std::f32::consts::TAU;
                Vec3::new(0.3 * t.cos(), 0.1 * (k % 3) as f32, -0.3 * t.sin())
            })
            .collect();
        let mut x = ring.clone();
        let mut kind = vec![SURFACE; 80];
        x.push(Vec3::new(0.9, 0.0, 0.0)); // beyond the radius
        kind.push(SPRAY);
        x.push(Vec3::new(0.0, 0.0, -0.2)); // a bubble
        kind.push(BUBBLE);
        let v = vec![Vec3::zeros(); x.len()];
        let m = measure(&set_of(&x, &v, &kind), &f, None, None, &ax);
        assert_eq!(m.sectors, [10; 8]);
        assert_eq!(m.sector_ratio, 1.0);
        let half: Vec<Vec3> = ring.iter().copied().filter(|p| p.z < 0.0).collect();
        let v = vec![Vec3::zeros(); half.len()];
        let m = measure(
            &set_of(&half, &v, &vec![WAVE; half.len()]),
            &f,
            None,
            None,
            &ax,
        );
        assert_eq!(m.sectors, [10, 10, 10, 10, 0, 0, 0, 0]);
        assert_eq!(m.sector_ratio, f32::INFINITY);
        assert!(sector_ratio(&[0; 8]).is_nan());
        assert_eq!(sector_ratio(&[2, 4, 4, 4, 4, 4, 4, 3]), 2.0);
    }
}
