//! Cell-sorted particle index shared by every stage that needs neighbours (foam kinds, cohesion,
//! the angular momentum sums): a stable counting sort of point indices into cells of a given size,
//! so queries visit neighbours in a fixed order (deterministic for any worker count).

use crate::math::Vec3;
use crate::par::Exec;
use multiversion::multiversion;

/// Width of the blocks in which neighbourhood sums run over a slot range (`runs`): each
/// lane keeps its own partial sums, summed at the end, so the order is fixed and the block
/// vectorises (8 f32: two SSE registers, one AVX).
pub const LANES: usize = 8;

/// Points binned into cubic cells of size `h` over a box.
#[derive(Clone, Debug, Default)]
pub struct NeighborGrid {
    origin: Vec3,
    h: f32,
    inv_h: f32,
    n: [usize; 3],
    start: Vec<u32>,
    /// Point indices, sorted by cell (stable).
    pub items: Vec<u32>,
    /// The points' coordinates in slot order, one array per axis (`gather`'s padding): a run of
    /// candidates is then contiguous in memory.
    pub pos: [Vec<f32>; 3],
}

impl NeighborGrid {
    /// Bins `points` into cells of size `h` covering [lo, hi] (points outside are clamped in).
    /// Cells are enlarged when there would be many more cells than points (queries stay exact).
    pub fn build(exec: &Exec, points: &[Vec3], h: f32, lo: Vec3, hi: Vec3) -> Self {
        Self::build_near(exec, points, h, lo, hi, None)
    }

    /// Like `build`, but only the points in cells within `radius` of one of `near` are indexed:
    /// queries within `radius` - (one cell) of those points see every neighbour. Cells are
    /// enlarged only past 8 per point plus 2 per point of `near`.
    pub fn build_near(
        exec: &Exec,
        points: &[Vec3],
        h: f32,
        lo: Vec3,
        hi: Vec3,
        near: Option<(&[&[Vec3]], f32)>,
    ) -> Self {
        let mut g = Self::bin(exec, points, h, lo, hi, near);
        g.pos = g.gather_xyz(exec, points);
        g
    }

    /// The points' indices sorted by cell (stable; `build`'s `items`), without the positions
    /// the queries read: for reordering a set by cell.
    pub fn order(exec: &Exec, points: &[Vec3], h: f32, lo: Vec3, hi: Vec3) -> Vec<u32> {
        Self::bin(exec, points, h, lo, hi, None).items
    }

    /// The index alone (`pos` left empty).
    fn bin(
        exec: &Exec,
        points: &[Vec3],
        h: f32,
        lo: Vec3,
        hi: Vec3,
        near: Option<(&[&[Vec3]], f32)>,
    ) -> Self {
        let ext = hi - lo;
        // A cell size of 0 (a foam spacing that underflowed: a host particle_radius of 1e-45 m)
        // never grew in the loop below (found by tests/fuzz_capi.rs, a hang): use the extent's.
        let mut h = if h > 0.0 && h.is_finite() {
            h
        } else {
            let e = ext.max() / 4096.0;
            if e > 0.0 && e.is_finite() {
                e
            } else {
                1.0
            }
        };
        let cells = |h: f32| {
            (0..3)
                .map(|a| (ext[a] / h).ceil().max(1.0) as f64)
                .product::<f64>()
        };
        // Bins are paid per cell (zeroed, summed, marked each build: about 8 bytes) and queries
        // per candidate ((cell / h)^3 of them): a grid queried by many more points than it holds
        // (water around a large foam set) keeps its cells up to 8 per point and 2 per query.
        let queries: usize = near.map_or(0, |(sets, _)| sets.iter().map(|s| s.len()).sum());
        while cells(h) > (8 * points.len() + 2 * queries + 4096) as f64 {
            h *= 1.5;
        }
        let n = [0, 1, 2].map(|a| ((ext[a] / h).ceil() as usize).clamp(1, 1 << 12));
        let cells = n[0] * n[1] * n[2];
        let mut g = NeighborGrid {
            origin: lo,
            h,
            inv_h: 1.0 / h,
            n,
            // Made by the counting sort below.
            start: Vec::new(),
            items: Vec::new(),
            pos: Default::default(),
        };
        let active = near.map(|(sets, r)| {
            let mut m = exec.collect_vec(cells, |_| false);
            for pts in sets {
                g.mark(exec, &mut m, pts, r);
            }
            m
        });
        let keys: Vec<u32> = {
            let gr = &g;
            let act = active.as_deref();
            exec.collect_vec(points.len(), |i| {
                let cell = gr.cell_of(&points[i]);
                match act {
                    Some(a) if !a[cell] => u32::MAX,
                    _ => cell as u32,
                }
            })
        };
        exec.counting_sort(&keys, cells, &mut g.start, Some(&mut g.items));
        g
    }

    /// Cells a window of `radius` reaches either side, at least 1; a window wider than the grid
    /// covers all of it (which also keeps `i + reach` from overflowing).
    #[inline(always)]
    fn reach(&self, radius: f32) -> usize {
        let widest = self.n.iter().copied().max().unwrap_or(1);
        ((radius * self.inv_h).ceil().max(1.0) as usize).min(widest)
    }

    /// Flags the cells within `reach` cells (a cube) of a cell holding one of `pts`: the cells that
    /// hold points, then a separable dilation along x, y and z, each pass a gather over the
    /// window of `reach` cells either side (cut into z layers over the workers; booleans, so the
    /// result is the same for any worker count).
    fn mark(&self, exec: &Exec, m: &mut [bool], pts: &[Vec3], radius: f32) {
        let reach = self.reach(radius);
        let mut seed = exec.collect_vec(m.len(), |_| false);
        for p in pts {
            seed[self.cell_of(p)] = true;
        }
        let [nx, ny, nz] = self.n;
        let layer = nx * ny;
        let mut next = exec.collect_vec(m.len(), |_| false);
        // x: along each row, a running count of seeds in the window [i - reach, i + reach].
        exec.chunks_mut(&mut next, layer, |s, c| {
            for (r, row) in c.chunks_mut(nx).enumerate() {
                let src = &seed[s + r * nx..s + (r + 1) * nx];
                let mut count = src[..reach.min(nx)].iter().filter(|&&b| b).count();
                for (i, out) in row.iter_mut().enumerate() {
                    if i + reach < nx && src[i + reach] {
                        count += 1;
                    }
                    if i > reach && src[i - reach - 1] {
                        count -= 1;
                    }
                    *out = count > 0;
                }
            }
        });
        std::mem::swap(&mut seed, &mut next);
        // y: within each layer, row j is the OR of rows j - reach ..= j + reach.
        exec.chunks_mut(&mut next, layer, |s, c| {
            let src = &seed[s..s + layer];
            for (j, row) in c.chunks_mut(nx).enumerate() {
                row.fill(false);
                for jj in j.saturating_sub(reach)..(j + reach + 1).min(ny) {
                    for (o, &b) in row.iter_mut().zip(&src[jj * nx..(jj + 1) * nx]) {
                        *o |= b;
                    }
                }
            }
        });
        std::mem::swap(&mut seed, &mut next);
        // z: layer k is the OR of layers k - reach ..= k + reach.
        let src = &seed;
        exec.chunks_mut(m, layer, |s, c| {
            let k = s / layer;
            for kk in k.saturating_sub(reach)..(k + reach + 1).min(nz) {
                for (o, &b) in c.iter_mut().zip(&src[kk * layer..(kk + 1) * layer]) {
                    *o |= b;
                }
            }
        });
    }

    #[inline(always)]
    fn coords(&self, p: &Vec3) -> [usize; 3] {
        let g = (p - self.origin) * self.inv_h;
        [0, 1, 2].map(|a| (g[a].max(0.0) as usize).min(self.n[a] - 1))
    }

    #[inline]
    fn cell_of(&self, p: &Vec3) -> usize {
        let [i, j, k] = self.coords(p);
        i + self.n[0] * (j + self.n[1] * k)
    }

    /// Cell size.
    pub fn cell_size(&self) -> f32 {
        self.h
    }

    /// Index of the cell holding `p`.
    #[inline]
    pub fn cell_index(&self, p: &Vec3) -> usize {
        self.cell_of(p)
    }

    /// Flags every cell within `radius` of any of `pts` (for working only where something is).
    pub fn cells_near(&self, exec: &Exec, pts: &[Vec3], radius: f32) -> Vec<bool> {
        let mut m = exec.collect_vec(self.start.len() - 1, |_| false);
        self.mark(exec, &mut m, pts, radius);
        m
    }

    /// Calls `f(index)` for every point in the cells within `radius` of `p` (radius <= cell size
    /// visits the 27 surrounding cells), in a fixed order. Distances are the caller's to test.
    #[inline]
    pub fn for_each_candidate(&self, p: &Vec3, radius: f32, mut f: impl FnMut(u32)) {
        self.for_each_run(p, radius, |s, e| {
            for &it in &self.items[s..e] {
                f(it);
            }
        });
    }

    /// Calls `f(s, e)` for each of `runs(p, radius)`.
    #[inline]
    pub fn for_each_run(&self, p: &Vec3, radius: f32, mut f: impl FnMut(usize, usize)) {
        for (s, e) in self.runs(p, radius) {
            f(s, e);
        }
    }

    /// The rows of cells within `radius` of `p` as slot ranges `(s, e)`: the candidates are
    /// `items[s..e]`, contiguous (a row's cells are consecutive), in `for_each_candidate`'s order.
    /// An iterator rather than a callback, so that a kernel compiled for AVX2 (`crate::simd`)
    /// keeps the loop body (and its lanes, in registers) inside itself.
    #[inline(always)]
    pub fn runs(&self, p: &Vec3, radius: f32) -> Runs<'_> {
        let reach = self.reach(radius);
        let [i, j, k] = self.coords(p);
        let (j0, j1) = (j.saturating_sub(reach), (j + reach + 1).min(self.n[1]));
        let (k0, k1) = (k.saturating_sub(reach), (k + reach + 1).min(self.n[2]));
        Runs {
            start: &self.start,
            n: [self.n[0], self.n[1]],
            x: (i.saturating_sub(reach), (i + reach + 1).min(self.n[0])),
            j: (j0, j0, j1),
            k: (k0, if j0 < j1 { k1 } else { k0 }),
        }
    }

    /// `f(point index)` in slot order (`out[q] = f(items[q])`), padded with `LANES` defaults so
    /// that a run's last block of `LANES` reads stays in bounds (those lanes are masked out).
    pub fn gather_by<T: Copy + Default + Send>(
        &self,
        exec: &Exec,
        f: impl Fn(usize) -> T + Sync,
    ) -> Vec<T> {
        let items = &self.items;
        exec.collect_vec(items.len() + LANES, |q| {
            items.get(q).map_or(T::default(), |&j| f(j as usize))
        })
    }

    /// Coordinates in slot order, one array per axis (`gather_by`'s padding).
    pub fn gather_xyz(&self, exec: &Exec, v: &[Vec3]) -> [Vec<f32>; 3] {
        [0, 1, 2].map(|a| self.gather_by(exec, |j| v[j][a]))
    }

    /// Number of indexed points within `radius` of `p` (an integer: the same in any order).
    pub fn count_within(&self, p: &Vec3, radius: f32) -> u32 {
        if crate::simd::baseline() {
            return count_within_body(self, p, radius);
        }
        count_within_wide(self, p, radius)
    }
}

/// `NeighborGrid::count_within`, compiled for AVX2 too (`crate::simd`).
#[multiversion(targets("x86_64+avx2+fma"))]
fn count_within_wide(g: &NeighborGrid, p: &Vec3, radius: f32) -> u32 {
    count_within_body(g, p, radius)
}

#[inline(always)]
fn count_within_body(g: &NeighborGrid, p: &Vec3, radius: f32) -> u32 {
    let r2 = radius * radius;
    let [px, py, pz] = [0, 1, 2].map(|a| &g.pos[a][..]);
    let mut n = [0u32; LANES];
    // In blocks of LANES with a comparison, not a branch: most candidates are out of range.
    for (s, e) in g.runs(p, radius) {
        for q in (s..e).step_by(LANES) {
            let b = |v: &[f32]| -> [f32; LANES] { v[q..q + LANES].try_into().unwrap() };
            let (bx, by, bz) = (b(px), b(py), b(pz));
            let m = e - q;
            for k in 0..LANES {
                let (dx, dy, dz) = (bx[k] - p.x, by[k] - p.y, bz[k] - p.z);
                n[k] += (k < m && dx * dx + dy * dy + dz * dz <= r2) as u32;
            }
        }
    }
    n.iter().sum()
}

/// Slot ranges of the rows of cells in a window (`NeighborGrid::runs`): z rows outer, y inner.
pub struct Runs<'a> {
    start: &'a [u32],
    n: [usize; 2],
    /// The window's x range of cells.
    x: (usize, usize),
    /// (first, current, end) y.
    j: (usize, usize, usize),
    /// (current, end) z.
    k: (usize, usize),
}

impl Iterator for Runs<'_> {
    type Item = (usize, usize);
    #[inline(always)]
    fn next(&mut self) -> Option<(usize, usize)> {
        while self.k.0 < self.k.1 {
            let row = self.n[0] * (self.j.1 + self.n[1] * self.k.0);
            self.j.1 += 1;
            if self.j.1 == self.j.2 {
                (self.j.1, self.k.0) = (self.j.0, self.k.0 + 1);
            }
            let (s, e) = (
                self.start[row + self.x.0] as usize,
                self.start[row + self.x.1] as usize,
            );
            if s < e {
                return Some((s, e));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cell size of 0 or NaN (an underflowed spacing) still builds a grid, and every point
    /// is found (the build hung on 0).
    #[test]
    fn a_zero_or_nan_cell_size_builds() {
        let pts: Vec<Vec3> = (0..20)
            .map(|i| Vec3::new(0.01 * i as f32, 0.0, 0.0))
            .collect();
        for h in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            let g = NeighborGrid::build(
                &Exec::new(1).unwrap(),
                &pts,
                h,
                Vec3::zeros(),
                Vec3::repeat(1.0),
            );
            let mut seen = Vec::new();
            g.for_each_candidate(&pts[5], 0.0, |j| seen.push(j));
            assert!(seen.contains(&5), "h {h}: {seen:?}");
            assert_eq!(g.items.len(), pts.len());
        }
    }

    #[test]
    fn marked_cells_are_those_within_reach_of_a_point() {
        let pts: Vec<Vec3> = (0..50u64)
            .map(|i| {
                let u = crate::math::rng::unit3(crate::math::rng::hash4(9, 0, i, 0));
                Vec3::new(u[0], 0.5 * u[1], u[2])
            })
            .collect();
        let g = NeighborGrid::build(
            &Exec::new(1).unwrap(),
            &pts,
            0.05,
            Vec3::zeros(),
            Vec3::new(1.0, 0.5, 1.0),
        );
        for r in [0.01f32, 0.05, 0.12] {
            let m = g.cells_near(&Exec::new(2).unwrap(), &pts, r);
            let reach = (r * g.inv_h).ceil().max(1.0) as i64;
            let mut brute = vec![false; m.len()];
            for p in &pts {
                let [i, j, k] = g.coords(p).map(|c| c as i64);
                for kk in (k - reach).max(0)..=(k + reach).min(g.n[2] as i64 - 1) {
                    for jj in (j - reach).max(0)..=(j + reach).min(g.n[1] as i64 - 1) {
                        for ii in (i - reach).max(0)..=(i + reach).min(g.n[0] as i64 - 1) {
                            brute[(ii + g.n[0] as i64 * (jj + g.n[1] as i64 * kk)) as usize] = true;
                        }
                    }
                }
            }
            assert_eq!(m, brute, "radius {r}");
        }
    }

    /// A radius wider than the grid (a host's water far outside a tiny grid, found by the fuzzer)
    /// marks every cell and visits every point, with no overflow in the window's bounds.
    #[test]
    fn a_radius_beyond_the_grid_covers_all_of_it() {
        let pts = [Vec3::new(0.1, 0.1, 0.1), Vec3::new(0.9, 0.4, 0.9)];
        let g = NeighborGrid::build(
            &Exec::new(1).unwrap(),
            &pts,
            0.25,
            Vec3::zeros(),
            Vec3::new(1.0, 0.5, 1.0),
        );
        for r in [10.0f32, 1e30, f32::INFINITY] {
            let m = g.cells_near(&Exec::new(2).unwrap(), &pts[..1], r);
            assert!(m.iter().all(|&b| b), "radius {r}");
            let mut seen = 0;
            g.for_each_candidate(&pts[0], r, |_| seen += 1);
            assert_eq!(seen, 2, "radius {r}");
        }
    }

    /// Water that drains to a few points in a big domain while a large foam set queries it (the
    /// paper-size u-corridor: 593 k water, 1.5 M foam, 173^3 bins) keeps bins of the asked size:
    /// bins 1.5 times larger made every query visit 3.4 times the candidates.
    #[test]
    fn a_grid_queried_by_many_points_keeps_its_cells() {
        let exec = Exec::new(1).unwrap();
        let few: Vec<Vec3> = (0..2000u64)
            .map(|i| Vec3::from(crate::math::rng::unit3(crate::math::rng::hash4(3, 0, i, 0))))
            .collect();
        let many: Vec<Vec3> = (0..60000u64)
            .map(|i| Vec3::from(crate::math::rng::unit3(crate::math::rng::hash4(4, 0, i, 0))))
            .collect();
        // 50^3 = 125 k bins: more than 8 per water point (16 k), fewer than that plus 2 per foam
        // point (136 k).
        let (h, lo, hi) = (0.02f32, Vec3::zeros(), Vec3::repeat(1.0));
        let alone = NeighborGrid::build(&exec, &few, h, lo, hi);
        assert!(alone.cell_size() > h, "{}", alone.cell_size());
        let sets: Vec<&[Vec3]> = vec![&many];
        let queried = NeighborGrid::build_near(&exec, &few, h, lo, hi, Some((&sets, 0.1)));
        assert_eq!(queried.cell_size(), h);
    }

    #[test]
    fn counts_match_brute_force() {
        let pts: Vec<Vec3> = (0..2000u64)
            .map(|i| {
                let u = crate::math::rng::unit3(crate::math::rng::hash4(5, 0, i, 0));
                Vec3::new(u[0], u[1], u[2])
            })
            .collect();
        let g = NeighborGrid::build(
            &Exec::new(2).unwrap(),
            &pts,
            0.1,
            Vec3::zeros(),
            Vec3::repeat(1.0),
        );
        for q in pts.iter().step_by(37) {
            let brute = pts
                .iter()
                .filter(|p| (*p - q).norm_squared() <= 0.01)
                .count() as u32;
            assert_eq!(g.count_within(q, 0.1), brute);
            // The AVX2 build (`crate::simd`) against the baseline one, compiled here.
            assert_eq!(count_within_wide(&g, q, 0.1), count_within_body(&g, q, 0.1));
        }
    }

    /// `runs` visits the rows of cells of the window the nested loop over z, then y, visits, in
    /// that order, empty rows left out: for every cell of small grids (a single cell per axis
    /// included) and windows reaching past the grid.
    #[test]
    fn runs_are_the_rows_of_the_window_in_order() {
        let exec = Exec::new(1).unwrap();
        for (seed, dims) in [[1usize, 1, 1], [3, 1, 2], [4, 3, 2], [2, 5, 3]]
            .iter()
            .enumerate()
        {
            // Points in some cells only, so that some rows are empty.
            let pts: Vec<Vec3> = (0..40u64)
                .map(|i| {
                    let u = crate::math::rng::unit3(crate::math::rng::hash4(9, seed as u64, i, 0));
                    Vec3::new(
                        u[0] * dims[0] as f32,
                        u[1] * dims[1] as f32,
                        u[2] * dims[2] as f32,
                    )
                })
                .collect();
            let hi = Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32);
            let g = NeighborGrid::build(&exec, &pts, 1.0, Vec3::zeros(), hi);
            assert_eq!(g.n, *dims);
            for radius in [0.5f32, 1.0, 2.0, 9.0] {
                let reach = g.reach(radius);
                for p in &pts {
                    let [i, j, k] = g.coords(p);
                    let mut want = Vec::new();
                    for kk in k.saturating_sub(reach)..(k + reach + 1).min(g.n[2]) {
                        for jj in j.saturating_sub(reach)..(j + reach + 1).min(g.n[1]) {
                            let row = g.n[0] * (jj + g.n[1] * kk);
                            let (a, b) = (i.saturating_sub(reach), (i + reach + 1).min(g.n[0]));
                            let (s, e) = (g.start[row + a] as usize, g.start[row + b] as usize);
                            if s < e {
                                want.push((s, e));
                            }
                        }
                    }
                    assert!(!want.is_empty());
                    assert_eq!(
                        g.runs(p, radius).collect::<Vec<_>>(),
                        want,
                        "{dims:?} {radius}"
                    );
                }
            }
        }
    }
}
