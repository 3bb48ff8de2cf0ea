//! The staggered MAC grid (Harlow & Welch 1965, the paper's ref. [39]): pressure at cell centres,
//! velocity component a on the faces normal to axis a.

use crate::math::Vec3;

/// Grid size and placement. Cell (i, j, k) spans origin + [i, i+1) dx (and likewise in y, z);
/// cells are stored x fastest, then y, then z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dims {
    pub n: [usize; 3],
    pub dx: f32,
    pub inv_dx: f32,
    pub origin: Vec3,
}

impl Dims {
    pub fn new(n: [usize; 3], dx: f32, origin: Vec3) -> Self {
        Dims {
            n,
            dx,
            inv_dx: 1.0 / dx,
            origin,
        }
    }
    #[inline]
    pub fn cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }
    #[inline]
    pub fn cell(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.n[0] * (j + self.n[1] * k)
    }
    /// Cells per z layer.
    #[inline]
    pub fn layer(&self) -> usize {
        self.n[0] * self.n[1]
    }
    /// (i, j, k) of a cell index.
    #[inline]
    pub fn ijk(&self, c: usize) -> [usize; 3] {
        let i = c % self.n[0];
        let r = c / self.n[0];
        [i, r % self.n[1], r / self.n[1]]
    }
    /// Size of the face array of component `axis`.
    #[inline]
    pub fn face_n(&self, axis: usize) -> [usize; 3] {
        let mut f = self.n;
        f[axis] += 1;
        f
    }
    #[inline]
    pub fn faces(&self, axis: usize) -> usize {
        let f = self.face_n(axis);
        f[0] * f[1] * f[2]
    }
    /// Grid coordinates (units of cells from the origin) of a world position.
    #[inline]
    pub fn grid_coords(&self, p: &Vec3) -> Vec3 {
        (p - self.origin) * self.inv_dx
    }
    /// Cell containing `p`, clamped into the grid.
    #[inline]
    pub fn cell_of(&self, p: &Vec3) -> [usize; 3] {
        let g = self.grid_coords(p);
        let c = |v: f32, n: usize| (v.max(0.0) as usize).min(n - 1);
        [c(g.x, self.n[0]), c(g.y, self.n[1]), c(g.z, self.n[2])]
    }
    /// Linear index of the cell containing `p`.
    #[inline]
    pub fn cell_index_of(&self, p: &Vec3) -> usize {
        let [i, j, k] = self.cell_of(p);
        self.cell(i, j, k)
    }
    /// World position of the centre of cell (i, j, k).
    #[inline]
    pub fn cell_center(&self, i: usize, j: usize, k: usize) -> Vec3 {
        self.origin + Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5) * self.dx
    }
    /// World position of the centre of face (i, j, k) of component `axis`.
    #[inline]
    pub fn face_center(&self, axis: usize, i: usize, j: usize, k: usize) -> Vec3 {
        let mut g = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5);
        g[axis] -= 0.5;
        self.origin + g * self.dx
    }
    /// The three components' stencils at grid coordinates `g`, as `Stencil::new` gives them: along
    /// each axis only two clampings occur (face-aligned for the component normal to it, centre-
    /// aligned for the other two), so each is computed once.
    #[inline]
    pub fn stencils(&self, g: &Vec3) -> [Stencil; 3] {
        let n = self.n;
        let mut face = [(0usize, 0f32); 3];
        let mut centre = [(0usize, 0f32); 3];
        for d in 0..3 {
            face[d] = clamp_axis(g[d], n[d] + 1);
            centre[d] = clamp_axis(g[d] - 0.5, n[d]);
        }
        [0, 1, 2].map(|a| {
            let pick = |d: usize| if d == a { face[d] } else { centre[d] };
            let (b0, t0) = pick(0);
            let (b1, t1) = pick(1);
            let (b2, t2) = pick(2);
            Stencil {
                base: [b0, b1, b2],
                t: [t0, t1, t2],
            }
        })
    }

    /// Upper corner of the grid.
    pub fn max_corner(&self) -> Vec3 {
        self.origin + Vec3::new(self.n[0] as f32, self.n[1] as f32, self.n[2] as f32) * self.dx
    }
}

/// Base index and fraction of coordinate `c` on an axis of `len` samples (clamped to the array).
#[inline]
fn clamp_axis(c: f32, len: usize) -> (usize, f32) {
    let hi = (len - 1) as f32;
    let c = c.clamp(0.0, hi);
    let mut i = c as usize;
    if i >= len - 1 {
        i = len - 2;
    }
    (i, c - i as f32)
}

/// Trilinear stencil on one face array: base index and fractions.
#[derive(Clone, Copy, Debug)]
pub struct Stencil {
    pub base: [usize; 3],
    pub t: [f32; 3],
}

impl Stencil {
    /// Stencil of component `axis` at grid coordinates `g`, clamped to the array.
    #[inline]
    pub fn new(fnn: [usize; 3], axis: usize, g: &Vec3) -> Self {
        let mut base = [0usize; 3];
        let mut t = [0f32; 3];
        for d in 0..3 {
            let c = if d == axis { g[d] } else { g[d] - 0.5 };
            (base[d], t[d]) = clamp_axis(c, fnn[d]);
        }
        Stencil { base, t }
    }
    /// The 8 (index, weight) pairs.
    #[inline]
    pub fn corners(&self, fnn: [usize; 3]) -> [(usize, f32); 8] {
        let sx = 1;
        let sy = fnn[0];
        let sz = fnn[0] * fnn[1];
        let b = self.base[0] + sy * self.base[1] + sz * self.base[2];
        let [tx, ty, tz] = self.t;
        let (ux, uy, uz) = (1.0 - tx, 1.0 - ty, 1.0 - tz);
        [
            (b, ux * uy * uz),
            (b + sx, tx * uy * uz),
            (b + sy, ux * ty * uz),
            (b + sx + sy, tx * ty * uz),
            (b + sz, ux * uy * tz),
            (b + sx + sz, tx * uy * tz),
            (b + sy + sz, ux * ty * tz),
            (b + sx + sy + sz, tx * ty * tz),
        ]
    }
    /// Weights and their gradients (per unit grid coordinate) for APIC.
    #[inline]
    pub fn corners_grad(&self, fnn: [usize; 3]) -> [(usize, f32, Vec3); 8] {
        let sy = fnn[0];
        let sz = fnn[0] * fnn[1];
        let b = self.base[0] + sy * self.base[1] + sz * self.base[2];
        let [tx, ty, tz] = self.t;
        let wx = [1.0 - tx, tx];
        let wy = [1.0 - ty, ty];
        let wz = [1.0 - tz, tz];
        let d = [-1.0f32, 1.0];
        let mut out = [(0usize, 0f32, Vec3::zeros()); 8];
        let mut n = 0;
        for c in 0..2 {
            for bb in 0..2 {
                for a in 0..2 {
                    out[n] = (
                        b + a + sy * bb + sz * c,
                        wx[a] * wy[bb] * wz[c],
                        Vec3::new(
                            d[a] * wy[bb] * wz[c],
                            wx[a] * d[bb] * wz[c],
                            wx[a] * wy[bb] * d[c],
                        ),
                    );
                    n += 1;
                }
            }
        }
        out
    }
}

/// Face velocities of a MAC grid.
#[derive(Clone, Debug)]
pub struct Mac {
    pub dims: Dims,
    /// Components: [u (x faces), v (y faces), w (z faces)].
    pub c: [Vec<f32>; 3],
}

impl Mac {
    pub fn new(dims: Dims) -> Self {
        Mac {
            dims,
            c: [0, 1, 2].map(|a| vec![0.0; dims.faces(a)]),
        }
    }

    /// Interpolated velocity at world position `p` (clamped to the grid).
    #[inline]
    pub fn sample(&self, p: &Vec3) -> Vec3 {
        let g = self.dims.grid_coords(p);
        let sts = self.dims.stencils(&g);
        let mut out = Vec3::zeros();
        for a in 0..3 {
            let fnn = self.dims.face_n(a);
            let data = &self.c[a];
            let mut s = 0.0;
            for (i, w) in sts[a].corners(fnn) {
                s += w * data[i];
            }
            out[a] = s;
        }
        out
    }

    /// Interpolates `self` and `other` (same dims) with one set of weights.
    #[inline]
    pub fn sample2(&self, other: &Mac, p: &Vec3) -> (Vec3, Vec3) {
        let g = self.dims.grid_coords(p);
        let sts = self.dims.stencils(&g);
        let mut a_out = Vec3::zeros();
        let mut b_out = Vec3::zeros();
        for a in 0..3 {
            let fnn = self.dims.face_n(a);
            let (da, db) = (&self.c[a], &other.c[a]);
            let (mut sa, mut sb) = (0.0, 0.0);
            for (i, w) in sts[a].corners(fnn) {
                sa += w * da[i];
                sb += w * db[i];
            }
            a_out[a] = sa;
            b_out[a] = sb;
        }
        (a_out, b_out)
    }

    /// Velocity and the APIC affine vectors c_a = sum_i grad w_ai u_ai (one per component, in 1/s).
    #[inline]
    pub fn sample_affine(&self, p: &Vec3) -> (Vec3, [Vec3; 3]) {
        let g = self.dims.grid_coords(p);
        let mut v = Vec3::zeros();
        let mut c = [Vec3::zeros(); 3];
        for a in 0..3 {
            let fnn = self.dims.face_n(a);
            let st = Stencil::new(fnn, a, &g);
            let data = &self.c[a];
            let mut s = 0.0;
            let mut gr = Vec3::zeros();
            for (i, w, dw) in st.corners_grad(fnn) {
                s += w * data[i];
                gr += dw * data[i];
            }
            v[a] = s;
            c[a] = gr * self.dims.inv_dx;
        }
        (v, c)
    }

    /// Largest |component| over all faces.
    pub fn max_abs(&self) -> f32 {
        self.c
            .iter()
            .flat_map(|c| c.iter())
            .fold(0.0f32, |m, v| m.max(v.abs()))
    }
}

impl crate::frame::VelocityField for Mac {
    fn sample(&self, p: &Vec3) -> Vec3 {
        Mac::sample(self, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_field_is_interpolated_exactly() {
        let dims = Dims::new([5, 4, 3], 0.5, Vec3::new(-1.0, 0.0, 2.0));
        let mut m = Mac::new(dims);
        // u = 2 x + y, v = z - x, w = 3
        for a in 0..3 {
            let f = dims.face_n(a);
            for k in 0..f[2] {
                for j in 0..f[1] {
                    for i in 0..f[0] {
                        let p = dims.face_center(a, i, j, k);
                        let val = [2.0 * p.x + p.y, p.z - p.x, 3.0][a];
                        m.c[a][i + f[0] * (j + f[1] * k)] = val;
                    }
                }
            }
        }
        let p = Vec3::new(0.3, 1.1, 2.9);
        let s = m.sample(&p);
        let want = Vec3::new(2.0 * p.x + p.y, p.z - p.x, 3.0);
        assert!((s - want).norm() < 1e-5, "{s} vs {want}");
        let (_, c) = m.sample_affine(&p);
        // gradients: du = (2, 1, 0), dv = (-1, 0, 1), dw = 0
        assert!((c[0] - Vec3::new(2.0, 1.0, 0.0)).norm() < 1e-4, "{}", c[0]);
        assert!((c[1] - Vec3::new(-1.0, 0.0, 1.0)).norm() < 1e-4, "{}", c[1]);
        assert!(c[2].norm() < 1e-4);
    }
}
