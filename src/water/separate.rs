//! Particle separation: in cells a quarter over the target density, neighbours closer than the rest spacing are pushed apart
//! (a Jacobi pass of position-based separation, mirrored at the domain walls), which keeps FLIP
//! particles from clumping. Surface cells are left alone so the free surface does not inflate.
//! Velocities are not changed.

use super::grid::Dims;
use super::particles::{CellIndex, Particles};
use crate::math::Vec3;
use crate::par::{par_copy, Exec, CHUNK};

/// Neighbours a particle is pushed from, per particle of target density (`ppc`): 64 is 8 times
/// the target in each of the 8 cells looked at, far above what FLIP keeps (the cap binds only in a
/// pile, and keeps a step linear in the particles).
pub const NEIGHBOUR_CAP: usize = 64;

/// One separation pass on cell-sorted particles (which then need sorting again). `old` is a
/// scratch buffer for the positions before the pass (its contents are overwritten).
pub fn separate(
    exec: &Exec,
    dims: &Dims,
    p: &mut Particles,
    idx: &CellIndex,
    ppc: u32,
    relax: f32,
    old: &mut Vec<Vec3>,
) {
    let n = dims.n;
    let dx = dims.dx;
    let r0 = dx / (ppc as f32).cbrt();
    par_copy(exec, old, &p.x);
    let (lo, hi) = (dims.origin, dims.max_corner());
    let wall = 1e-3 * dx;
    let xo = &*old;
    let count = |i: i64, j: i64, k: i64| -> u32 {
        if i < 0 || j < 0 || k < 0 || i >= n[0] as i64 || j >= n[1] as i64 || k >= n[2] as i64 {
            u32::MAX // walls count as full
        } else {
            idx.count(dims.cell(i as usize, j as usize, k as usize))
        }
    };
    exec.chunks_mut(&mut p.x, CHUNK, |s, xc| {
        for (o, x) in xc.iter_mut().enumerate() {
            let i = s + o;
            let xi = xo[i];
            // The cell the sort put it in (`idx` is of these positions).
            let [ci, cj, ck] = dims.cell_of(&xi);
            let c = dims.cell(ci, cj, ck);
            let (a, b, e) = (ci as i64, cj as i64, ck as i64);
            // Only cells more than a quarter over the target density are spread (counts a particle
            // or two off are noise; the reseeding keeps the density elsewhere).
            if idx.count(c) <= ppc + ppc / 4
                || count(a - 1, b, e) == 0
                || count(a + 1, b, e) == 0
                || count(a, b - 1, e) == 0
                || count(a, b + 1, e) == 0
                || count(a, b, e - 1) == 0
                || count(a, b, e + 1) == 0
            {
                continue;
            }
            let g = dims.grid_coords(&xi);
            // The 2 x 2 x 2 cells that a ball of radius r0 = dx / ppc^(1/3) <= dx / 2 can reach.
            let side = |v: f32, ci: usize, na: usize| -> (usize, usize) {
                if v - (ci as f32) < 0.5 {
                    (ci.saturating_sub(1), ci)
                } else {
                    (ci, (ci + 1).min(na - 1))
                }
            };
            let (i0, i1) = side(g.x, ci, n[0]);
            let (j0, j1) = side(g.y, cj, n[1]);
            let (k0, k1) = side(g.z, ck, n[2]);
            let mut d = Vec3::zeros();
            // At most `NEIGHBOUR_CAP` neighbours a target density each (in cell order): a pile of
            // many thousands in a cell would make the pass quadratic.
            let mut left = NEIGHBOUR_CAP * ppc as usize;
            'cells: for kk in k0..=k1 {
                for jj in j0..=j1 {
                    for ii in i0..=i1 {
                        for jdx in idx.range(dims.cell(ii, jj, kk)) {
                            if jdx == i {
                                continue;
                            }
                            if left == 0 {
                                break 'cells;
                            }
                            left -= 1;
                            let r = xi - xo[jdx];
                            let l2 = r.norm_squared();
                            if l2 < r0 * r0 && l2 > 1e-20 {
                                let l = l2.sqrt();
                                d += r * (0.5 * (r0 - l) / l);
                            }
                        }
                    }
                }
            }
            // Mirror images across the domain walls: particles do not pile up against a wall.
            for ax in 0..3 {
                let dl = xi[ax] - lo[ax];
                if dl < 0.5 * r0 {
                    d[ax] += 0.5 * r0 - dl;
                }
                let dh = hi[ax] - xi[ax];
                if dh < 0.5 * r0 {
                    d[ax] -= 0.5 * r0 - dh;
                }
            }
            // At most a quarter cell per pass; inside the domain.
            let mut y = xi + (d * relax).cap_magnitude(0.25 * dx);
            for ax in 0..3 {
                y[ax] = y[ax].clamp(lo[ax] + wall, hi[ax] - wall);
            }
            *x = y;
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::water::particles::sort_by_cell;

    /// In a pile, a particle is pushed only by the first `NEIGHBOUR_CAP` x ppc neighbours in cell
    /// order: 600 just to its +x come first and push it to -x; 1000 just to its -x come after and
    /// would push it to +x, past the cap. Without the cap it moves to +x.
    #[test]
    fn a_pile_pushes_a_particle_from_its_first_neighbours_only() {
        let exec = Exec::new(1).unwrap();
        let dims = Dims::new([4, 4, 4], 1.0, Vec3::zeros());
        let ppc = 8;
        let mut p = Particles::default();
        let at = Vec3::new(1.5, 1.5, 1.5);
        let mut id = 0;
        let mut push = |p: &mut Particles, x: Vec3| {
            p.push(x, Vec3::zeros(), id, false);
            id += 1;
        };
        push(&mut p, at);
        for _ in 0..600 {
            push(&mut p, at + Vec3::new(0.2, 0.0, 0.0));
        }
        for _ in 0..1000 {
            push(&mut p, at - Vec3::new(0.2, 0.0, 0.0));
        }
        // One particle in each face neighbour's centre (a cell next to an empty one is skipped).
        for a in 0..3 {
            for s in [-1.0f32, 1.0] {
                let mut x = at;
                x[a] += s;
                push(&mut p, x);
            }
        }
        assert!(600 > NEIGHBOUR_CAP * ppc as usize);
        let idx = sort_by_cell(&exec, &dims, &mut p);
        separate(&exec, &dims, &mut p, &idx, ppc, 1.0, &mut Vec::new());
        let me = p.id.iter().position(|&i| i == 0).unwrap();
        // The push is capped at a quarter cell: 1.25 with the cap, 1.75 without.
        assert!(
            (p.x[me].x - 1.25).abs() < 1e-5,
            "moved to x = {} from 1.5",
            p.x[me].x
        );
    }
}
