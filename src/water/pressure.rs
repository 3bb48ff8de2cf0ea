//! Pressure projection: free surface by the ghost-fluid method (Gibou et al. 2002; Enright et al.
//! 2003), solids by open face fractions (Batty et al. 2007), solved by PCG with a multigrid
//! V-cycle as preconditioner (McAdams et al. 2010, `multigrid.rs`) or MIC(0) (Bridson, "Fluid
//! Simulation for Computer Graphics", ch. 5).

use super::grid::{Dims, Mac};
use super::multigrid::{fine_kinds, FineSystem, Multigrid};
use crate::desc::PressurePreconditioner;
use crate::par::Exec;

const NONE: u32 = u32::MAX;
/// Smallest ghost-fluid interface fraction (limits the conditioning of near-surface rows).
const THETA_MIN: f32 = 0.02;
const MIC_TAU: f64 = 0.97;
const MIC_SIGMA: f64 = 0.25;
const VCHUNK: usize = 8192;

/// What the solve reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveStats {
    pub iterations: u32,
    /// Final max-norm residual relative to the max-norm of the right-hand side.
    pub residual: f64,
    pub converged: bool,
    pub unknowns: u32,
}

/// Inputs of one projection.
pub struct Projection<'a> {
    pub dims: &'a Dims,
    /// Cells holding liquid.
    pub fluid: &'a [bool],
    /// Liquid signed distance at cell centres (negative inside), for the ghost-fluid interface.
    pub liquid_phi: &'a [f32],
    /// Open fraction of each face (1 = no solid, 0 = closed; domain walls 0).
    pub open: &'a [Vec<f32>; 3],
    /// Solid velocity on the covered part of each face.
    pub solid_vel: &'a Mac,
    pub dt: f32,
    pub density: f32,
    pub tolerance: f64,
    pub max_iterations: u32,
    pub preconditioner: PressurePreconditioner,
}

/// Reusable buffers and the last pressure (Pa, per cell), kept for warm starts.
#[derive(Default)]
pub struct PressureSolver {
    pub pressure: Vec<f32>,
    cells: Vec<u32>,
    diag: Vec<f64>,
    precon: Vec<f64>,
    /// off[a] * precon(nb[a]) (the lower neighbours), for the forward sweep.
    lcoef: Vec<[f64; 3]>,
    /// off[a + 3] * precon(row), for the backward sweep.
    ucoef: Vec<[f64; 3]>,
    /// The matrix rows: neighbours -x -y -z +x +y +z (the row itself when missing, with a zero
    /// coefficient; a present one's is -w, w > 0) and their coefficients (face fractions: exact
    /// in f32).
    nb: Vec<[u32; 6]>,
    off: Vec<[f32; 6]>,
    mg: Multigrid,
    /// Dense cell -> unknown (NONE outside the liquid).
    compact: Vec<u32>,
}

/// Numbers the liquid cells (`cells`: unknown -> cell, `compact`: cell -> unknown or NONE) in
/// lexicographic order, or red (i + j + k even) then black, each lexicographic, when `colours`;
/// returns the red count (0 without colours). Each run of rows lists its cells, the lists are
/// joined in order and each run numbers its cells from its lists' places: the serial numbering,
/// over the workers.
pub(super) fn number_unknowns(
    exec: &Exec,
    n: [usize; 3],
    fluid: impl Fn(usize) -> bool + Sync,
    colours: bool,
    cells: &mut Vec<u32>,
    compact: &mut Vec<u32>,
) -> usize {
    let [nx, ny, nz] = n;
    let per = VCHUNK.div_ceil(nx);
    let lists: Vec<[Vec<u32>; 2]> = exec.map_ranges(ny * nz, per, |rows| {
        let mut l = [Vec::new(), Vec::new()];
        for r in rows {
            let (row, parity) = (r * nx, (r % ny + r / ny) & 1);
            for i in 0..nx {
                if fluid(row + i) {
                    let colour = if colours { (i + parity) & 1 } else { 0 };
                    l[colour].push((row + i) as u32);
                }
            }
        }
        l
    });
    cells.clear();
    for colour in 0..2 {
        for l in &lists {
            cells.extend_from_slice(&l[colour]);
        }
    }
    let nred: usize = lists.iter().map(|l| l[0].len()).sum();
    let (mut red, mut black) = (0, nred);
    let first: Vec<[usize; 2]> = lists
        .iter()
        .map(|l| {
            let f = [red, black];
            (red, black) = (red + l[0].len(), black + l[1].len());
            f
        })
        .collect();
    compact.resize(nx * ny * nz, NONE);
    exec.chunks_mut(compact, per * nx, |s, cc| {
        let run = s / (per * nx);
        cc.fill(NONE);
        for colour in 0..2 {
            for (o, &c) in lists[run][colour].iter().enumerate() {
                cc[c as usize - s] = (first[run][colour] + o) as u32;
            }
        }
    });
    if colours {
        nred
    } else {
        0
    }
}

#[inline]
fn theta(phi_in: f32, phi_out: f32) -> f32 {
    if phi_in < 0.0 && phi_out >= 0.0 {
        (phi_in / (phi_in - phi_out)).clamp(THETA_MIN, 1.0)
    } else if phi_in >= 0.0 {
        THETA_MIN
    } else {
        1.0
    }
}

/// Net outflow (dx times divergence) of cell (i,j,k), counting the solid's velocity on covered parts.
#[inline]
pub fn outflow(
    dims: &Dims,
    u: &Mac,
    open: &[Vec<f32>; 3],
    us: &Mac,
    i: usize,
    j: usize,
    k: usize,
) -> f64 {
    let mut d = 0.0f64;
    for a in 0..3 {
        let f = dims.face_n(a);
        let mut ijk = [i, j, k];
        let lo = ijk[0] + f[0] * (ijk[1] + f[1] * ijk[2]);
        ijk[a] += 1;
        let hi = ijk[0] + f[0] * (ijk[1] + f[1] * ijk[2]);
        let fv = |fi: usize| {
            let w = open[a][fi] as f64;
            w * u.c[a][fi] as f64 + (1.0 - w) * us.c[a][fi] as f64
        };
        d += fv(hi) - fv(lo);
    }
    d
}

impl PressureSolver {
    /// Projects `u` to be divergence free in the liquid; returns solve stats. `valid` gets 1 on
    /// every face the projection set (faces touching liquid), 0 elsewhere.
    pub fn project(
        &mut self,
        exec: &Exec,
        pr: &Projection,
        u: &mut Mac,
        valid: &mut [Vec<u8>; 3],
    ) -> SolveStats {
        let dims = pr.dims;
        let ncell = dims.cells();
        if self.pressure.len() != ncell {
            self.pressure = vec![0.0; ncell];
        }
        // Compact unknowns in lexicographic order (MIC(0)), or red (i + j + k even) then black,
        // each lexicographic (multigrid: each colour is updated from the other alone).
        let mg = pr.preconditioner == PressurePreconditioner::Multigrid;
        let mut numbering = std::mem::take(&mut self.compact);
        let fluid = |c: usize| pr.fluid[c];
        let nred = number_unknowns(exec, dims.n, fluid, mg, &mut self.cells, &mut numbering);
        let compact = &numbering;
        let n = self.cells.len();
        let strides = [1usize, dims.n[0], dims.layer()];
        // Matrix rows.
        self.diag.resize(n, 0.0);
        self.nb.resize(n, [0; 6]);
        self.off.resize(n, [0.0; 6]);
        let mut b = vec![0.0f64; n];
        let (cells, compact) = (&self.cells, &compact);
        // The two faces of cell ijk along axis a (low, high).
        let faces = |ijk: [usize; 3], a: usize| {
            let f = dims.face_n(a);
            let fl = ijk[0] + f[0] * (ijk[1] + f[1] * ijk[2]);
            (fl, fl + [1, f[0], f[0] * f[1]][a])
        };
        // Diagonal and neighbours (a liquid neighbour couples through -w of the shared face, an
        // air one adds the ghost-fluid term), then the right-hand side, each over the workers.
        exec.chunks_mut3(
            &mut self.diag,
            &mut self.nb,
            &mut self.off,
            VCHUNK,
            |s, dc, nc, oc| {
                for (o, ((diag, nb), off)) in dc.iter_mut().zip(nc).zip(oc).enumerate() {
                    let q = s + o;
                    let c = cells[q] as usize;
                    let ijk = dims.ijk(c);
                    *diag = 0.0;
                    *nb = [q as u32; 6];
                    *off = [0.0; 6];
                    for a in 0..3 {
                        let (fl, fh) = faces(ijk, a);
                        let w = pr.open[a][fl];
                        if w > 0.0 && ijk[a] > 0 {
                            let nc = c - strides[a];
                            if compact[nc] != NONE {
                                *diag += w as f64;
                                (nb[a], off[a]) = (compact[nc], -w);
                            } else {
                                *diag += (w / theta(pr.liquid_phi[c], pr.liquid_phi[nc])) as f64;
                            }
                        }
                        let w = pr.open[a][fh];
                        if w > 0.0 && ijk[a] + 1 < dims.n[a] {
                            let nc = c + strides[a];
                            if compact[nc] != NONE {
                                *diag += w as f64;
                                (nb[a + 3], off[a + 3]) = (compact[nc], -w);
                            } else {
                                *diag += (w / theta(pr.liquid_phi[c], pr.liquid_phi[nc])) as f64;
                            }
                        }
                    }
                }
            },
        );
        let diag = &self.diag;
        exec.chunks_mut(&mut b, VCHUNK, |s, bc| {
            for (o, bq) in bc.iter_mut().enumerate() {
                let q = s + o;
                let ijk = dims.ijk(cells[q] as usize);
                *bq = if diag[q] > 0.0 {
                    -outflow(dims, u, pr.open, pr.solid_vel, ijk[0], ijk[1], ijk[2])
                } else {
                    0.0
                };
            }
        });
        let mut mgrid = std::mem::take(&mut self.mg);
        if mg {
            mgrid.build(
                exec,
                FineSystem {
                    n: dims.n,
                    nred,
                    cells: &self.cells,
                    compact,
                    diag: &self.diag,
                    nb: &self.nb,
                    off: &self.off,
                    kind: fine_kinds(exec, dims.n, compact, pr.open),
                },
            );
        } else {
            self.build_mic();
        }

        // Warm start from the last pressure, in solve units x = p dt / (rho dx).
        let to_x = (pr.dt / (pr.density * dims.dx)) as f64;
        let mut x = vec![0.0f64; n];
        {
            let (cells, diag, pressure) = (&self.cells, &self.diag, &self.pressure);
            exec.chunks_mut(&mut x, VCHUNK, |s, xc| {
                for (o, v) in xc.iter_mut().enumerate() {
                    let q = s + o;
                    if diag[q] > 0.0 {
                        *v = pressure[cells[q] as usize] as f64 * to_x;
                    }
                }
            });
        }
        let stats = if mg {
            let mut pre = |r: &[f64], z: &mut [f64]| mgrid.apply(exec, r, z);
            self.pcg(exec, &b, &mut x, pr.tolerance, pr.max_iterations, &mut pre)
        } else {
            let mut pre = |r: &[f64], z: &mut [f64]| {
                self.apply_precon(r, z);
                exec.map_ranges(r.len(), VCHUNK, |q| q.map(|i| z[i] * r[i]).sum::<f64>())
                    .into_iter()
                    .sum()
            };
            self.pcg(exec, &b, &mut x, pr.tolerance, pr.max_iterations, &mut pre)
        };
        self.mg = mgrid;

        // Pressure for the next warm start.
        {
            let x = &x;
            exec.chunks_mut(&mut self.pressure, VCHUNK, |s, pc| {
                for (o, p) in pc.iter_mut().enumerate() {
                    let q = compact[s + o];
                    *p = if q == NONE {
                        0.0
                    } else {
                        (x[q as usize] / to_x) as f32
                    };
                }
            });
        }

        // Velocity update on faces touching liquid.
        let xf = |c: usize| -> f64 {
            let q = compact[c];
            if q == NONE {
                0.0
            } else {
                x[q as usize]
            }
        };
        for a in 0..3 {
            let f = dims.face_n(a);
            let lsize = f[0] * f[1];
            let (open, us) = (&pr.open[a], &pr.solid_vel.c[a]);
            let xf = &xf;
            // One z layer of faces a chunk, walked row by row (no division per face).
            exec.chunks_mut2(&mut u.c[a], &mut valid[a], lsize, |s, uc, vc| {
                let k = s / lsize;
                let rows = uc.chunks_mut(f[0]).zip(vc.chunks_mut(f[0]));
                for (j, (ur, vr)) in rows.enumerate() {
                    for (i, (uf, vf)) in ur.iter_mut().zip(vr.iter_mut()).enumerate() {
                        let mut ijk = [i, j, k];
                        *vf = 0;
                        if ijk[a] == 0 || ijk[a] == dims.n[a] {
                            // Domain wall: closed, at rest.
                            let inside = ijk[a].min(dims.n[a] - 1);
                            ijk[a] = inside;
                            let c = dims.cell(ijk[0], ijk[1], ijk[2]);
                            if pr.fluid[c] {
                                *uf = 0.0;
                                *vf = 1;
                            }
                            continue;
                        }
                        let ch = dims.cell(ijk[0], ijk[1], ijk[2]);
                        ijk[a] -= 1;
                        let cl = dims.cell(ijk[0], ijk[1], ijk[2]);
                        let (fl, fh) = (pr.fluid[cl], pr.fluid[ch]);
                        if !fl && !fh {
                            continue;
                        }
                        let fi = s + j * f[0] + i;
                        let w = open[fi];
                        *vf = 1;
                        if w <= 0.0 {
                            *uf = us[fi];
                            continue;
                        }
                        let grad = if fl && fh {
                            xf(ch) - xf(cl)
                        } else if fl {
                            let t = theta(pr.liquid_phi[cl], pr.liquid_phi[ch]) as f64;
                            -xf(cl) / t
                        } else {
                            let t = theta(pr.liquid_phi[ch], pr.liquid_phi[cl]) as f64;
                            xf(ch) / t
                        };
                        *uf = (*uf as f64 - grad) as f32;
                    }
                }
            });
        }
        self.compact = numbering;
        stats
    }

    fn build_mic(&mut self) {
        let n = self.cells.len();
        self.precon.resize(n, 0.0);
        for q in 0..n {
            let d = self.diag[q];
            if d <= 0.0 {
                self.precon[q] = 0.0;
                continue;
            }
            let mut e = d;
            for a in 0..3 {
                let al = self.off[q][a] as f64;
                if al == 0.0 {
                    continue;
                }
                let l = self.nb[q][a] as usize;
                let pc = self.precon[l];
                e -= (al * pc) * (al * pc);
                let up = |b: usize| self.off[l][3 + (a + b) % 3] as f64;
                let others = up(1) + up(2);
                e -= MIC_TAU * al * others * pc * pc;
            }
            if e < MIC_SIGMA * d {
                e = d;
            }
            self.precon[q] = 1.0 / e.sqrt();
        }
        self.lcoef.resize(n, [0.0; 3]);
        self.ucoef.resize(n, [0.0; 3]);
        for q in 0..n {
            for a in 0..3 {
                let l = self.nb[q][a] as usize;
                // A missing neighbour (itself, coefficient 0) gives 0.
                self.lcoef[q][a] = self.off[q][a] as f64 * self.precon[l];
                self.ucoef[q][a] = self.off[q][a + 3] as f64 * self.precon[q];
            }
        }
    }

    /// z = M^-1 r (MIC(0): forward then backward substitution, sequential).
    fn apply_precon(&self, r: &[f64], z: &mut [f64]) {
        let n = r.len();
        let (nb, lc, uc, pc) = (&self.nb, &self.lcoef, &self.ucoef, &self.precon);
        // Missing neighbours are the row itself with a zero coefficient.
        for q in 0..n {
            let mut t = r[q];
            let (l, c) = (&nb[q], &lc[q]);
            for a in 0..3 {
                t -= c[a] * z[l[a] as usize];
            }
            z[q] = t * pc[q];
        }
        for q in (0..n).rev() {
            let mut t = z[q];
            let (h, c) = (&nb[q], &uc[q]);
            for a in 0..3 {
                t -= c[a] * z[h[a + 3] as usize];
            }
            z[q] = t * pc[q];
        }
    }

    /// t = A s; returns s . t (summed per chunk, chunks in order).
    fn matvec(&self, exec: &Exec, s: &[f64], t: &mut [f64]) -> f64 {
        let (nb, off, diag) = (&self.nb, &self.off, &self.diag);
        exec.map_chunks_mut(t, VCHUNK, |st, tc| {
            let mut dot = 0.0f64;
            for (o, tv) in tc.iter_mut().enumerate() {
                let q = st + o;
                let (n, a) = (&nb[q], &off[q]);
                let mut acc = diag[q] * s[q];
                for k in 0..6 {
                    acc += a[k] as f64 * s[n[k] as usize];
                }
                *tv = acc;
                dot += s[q] * acc;
            }
            dot
        })
        .into_iter()
        .sum()
    }

    fn pcg(
        &self,
        exec: &Exec,
        b: &[f64],
        x: &mut [f64],
        tol: f64,
        max_iter: u32,
        // z = M^-1 r; returns z . r.
        precon: &mut dyn FnMut(&[f64], &mut [f64]) -> f64,
    ) -> SolveStats {
        let n = b.len();
        let maxabs = |a: &[f64]| {
            exec.map_ranges(n, VCHUNK, |r| {
                a[r].iter().fold(0.0f64, |m, v| m.max(v.abs()))
            })
            .into_iter()
            .fold(0.0f64, f64::max)
        };
        let bnorm = maxabs(b);
        let mut stats = SolveStats {
            unknowns: n as u32,
            ..Default::default()
        };
        if n == 0 || bnorm == 0.0 {
            x.iter_mut().for_each(|v| *v = 0.0);
            stats.converged = true;
            return stats;
        }
        let mut r = vec![0.0f64; n];
        self.matvec(exec, x, &mut r);
        for i in 0..n {
            r[i] = if self.diag[i] > 0.0 { b[i] - r[i] } else { 0.0 };
        }
        let mut rn = maxabs(&r) / bnorm;
        if rn <= tol {
            stats.residual = rn;
            stats.converged = true;
            return stats;
        }
        let mut z = vec![0.0f64; n];
        let mut sigma = precon(&r, &mut z);
        let mut s = z.clone();
        let mut t = vec![0.0f64; n];
        for it in 1..=max_iter {
            let st = self.matvec(exec, &s, &mut t);
            if st == 0.0 || !st.is_finite() {
                break;
            }
            let alpha = sigma / st;
            let (sr, tr) = (&s, &t);
            // x += alpha s, r -= alpha t, and the max-norm of r, in one pass.
            rn = exec
                .map_chunks_mut2(x, &mut r, VCHUNK, |o, xc, rc| {
                    let mut m = 0.0f64;
                    for i in 0..xc.len() {
                        xc[i] += alpha * sr[o + i];
                        rc[i] -= alpha * tr[o + i];
                        m = m.max(rc[i].abs());
                    }
                    m
                })
                .into_iter()
                .fold(0.0f64, f64::max)
                / bnorm;
            stats.iterations = it;
            if rn <= tol {
                stats.converged = true;
                break;
            }
            let sigma_new = precon(&r, &mut z);
            let beta = sigma_new / sigma;
            let zr = &z;
            exec.chunks_mut(&mut s, VCHUNK, |o, sc| {
                for i in 0..sc.len() {
                    sc[i] = zr[o + i] + beta * sc[i];
                }
            });
            sigma = sigma_new;
        }
        stats.residual = rn;
        stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rng::{hash4, unit};
    use crate::math::Vec3;

    /// A dam-break state on an n[0] x n[1] x n[2] grid: a column, a floor pool, a falling blob,
    /// a solid block (one face half open), a noisy velocity with a gravity impulse.
    struct State {
        dims: Dims,
        fluid: Vec<bool>,
        phi: Vec<f32>,
        open: [Vec<f32>; 3],
        solid_vel: Mac,
        u: Mac,
    }

    fn state(n: [usize; 3]) -> State {
        let dims = Dims::new(n, 1.0 / n[1] as f32, Vec3::zeros());
        let f = |v: usize, s: f32| v as f32 * s;
        let solid = |i: usize, j: usize, k: usize| {
            i >= n[0] * 5 / 8 && i < n[0] * 3 / 4 && j < n[1] / 4 && k >= n[2] / 4 && k < n[2] / 2
        };
        let sdf = |i: usize, j: usize, k: usize| -> f32 {
            let p = [i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5];
            let column = (p[0] - f(n[0], 0.3)).max(p[1] - f(n[1], 0.7));
            let floor = p[1] - f(n[1], 0.12);
            let c = [f(n[0], 0.7), f(n[1], 0.6), f(n[2], 0.5)];
            let r = f(n[1], 0.12);
            let blob =
                ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt() - r;
            column.min(floor).min(blob)
        };
        let cells = dims.cells();
        let mut fluid = vec![false; cells];
        let mut phi = vec![0.0f32; cells];
        for c in 0..cells {
            let [i, j, k] = dims.ijk(c);
            phi[c] = sdf(i, j, k) * dims.dx;
            fluid[c] = phi[c] < 0.0 && !solid(i, j, k);
        }
        let mut open = [0, 1, 2].map(|a| vec![1.0f32; dims.faces(a)]);
        let mut u = Mac::new(dims);
        for a in 0..3 {
            let fnn = dims.face_n(a);
            for k in 0..fnn[2] {
                for j in 0..fnn[1] {
                    for i in 0..fnn[0] {
                        let fi = i + fnn[0] * (j + fnn[1] * k);
                        let ijk = [i, j, k];
                        let mut lo = ijk;
                        let wall = ijk[a] == 0 || ijk[a] == n[a];
                        if !wall {
                            lo[a] -= 1;
                        }
                        if wall || solid(i, j, k) && ijk[a] < n[a] || solid(lo[0], lo[1], lo[2]) {
                            open[a][fi] = 0.0;
                        }
                        let h = hash4(7, a as u64, fi as u64, 1);
                        let p = [i as f32, j as f32, k as f32].map(|v| v * dims.dx);
                        u.c[a][fi] = (3.0 * p[(a + 1) % 3]).sin() * (2.0 * p[(a + 2) % 3]).cos()
                            + 0.2 * (unit(h) - 0.5)
                            - if a == 1 { 0.05 } else { 0.0 };
                    }
                }
            }
        }
        // One face of the block half open.
        let (i, j, k) = (n[0] * 5 / 8, n[1] / 8, n[2] * 3 / 8);
        open[0][i + (n[0] + 1) * (j + n[1] * k)] = 0.5;
        State {
            dims,
            fluid,
            phi,
            open,
            solid_vel: Mac::new(dims),
            u,
        }
    }

    /// Projects `s.u` (a copy) with `pre`; returns the stats, the relative divergence
    /// (max |div u| dx / max |u| over liquid cells) and the pressure.
    fn project(
        s: &State,
        pre: PressurePreconditioner,
        workers: u32,
    ) -> (SolveStats, f64, Vec<f32>, Mac) {
        let exec = Exec::new(workers).unwrap();
        let mut solver = PressureSolver::default();
        let mut u = Mac {
            dims: s.dims,
            c: s.u.c.clone(),
        };
        let mut valid = [0, 1, 2].map(|a| vec![0u8; s.dims.faces(a)]);
        let pr = Projection {
            dims: &s.dims,
            fluid: &s.fluid,
            liquid_phi: &s.phi,
            open: &s.open,
            solid_vel: &s.solid_vel,
            dt: 0.01,
            density: 1000.0,
            tolerance: 1e-6,
            max_iterations: 1000,
            preconditioner: pre,
        };
        let st = solver.project(&exec, &pr, &mut u, &mut valid);
        let (mut dmax, mut umax) = (0.0f64, 0.0f64);
        for c in 0..s.dims.cells() {
            if s.fluid[c] {
                let [i, j, k] = s.dims.ijk(c);
                dmax = dmax.max(outflow(&s.dims, &u, &s.open, &s.solid_vel, i, j, k).abs());
            }
        }
        for a in 0..3 {
            umax = u.c[a].iter().fold(umax, |m, v| m.max(v.abs() as f64));
        }
        (st, dmax / umax, solver.pressure.clone(), u)
    }

    /// The numbering over the workers is the serial one: lexicographic, or red then black, each
    /// lexicographic; on a grid cut into several runs of rows.
    #[test]
    fn unknowns_are_numbered_as_one_serial_pass_numbers_them() {
        let n = [37usize, 29, 23];
        let fluid: Vec<bool> = (0..n[0] * n[1] * n[2])
            .map(|c| unit(hash4(3, c as u64, 0, 0)) < 0.6)
            .collect();
        for colours in [false, true] {
            let (mut want, mut nred) = (Vec::new(), 0);
            for parity in 0..2 {
                for (c, &f) in fluid.iter().enumerate() {
                    let (i, j, k) = (c % n[0], c / n[0] % n[1], c / (n[0] * n[1]));
                    if f && (!colours && parity == 0 || colours && (i + j + k) % 2 == parity) {
                        want.push(c as u32);
                    }
                }
                if colours && parity == 0 {
                    nred = want.len();
                }
            }
            for workers in [1, 2, 3] {
                let exec = Exec::new(workers).unwrap();
                // Stale buffers, as a solver reuses them.
                let (mut cells, mut compact) = (vec![7u32; 5], vec![3u32; 11]);
                let r = number_unknowns(&exec, n, |c| fluid[c], colours, &mut cells, &mut compact);
                assert_eq!(
                    (r, &cells),
                    (nred, &want),
                    "colours {colours}, {workers} workers"
                );
                let mut inverse = vec![NONE; fluid.len()];
                for (q, &c) in want.iter().enumerate() {
                    inverse[c as usize] = q as u32;
                }
                assert_eq!(compact, inverse, "colours {colours}, {workers} workers");
            }
        }
    }

    #[test]
    fn multigrid_projects_like_mic0() {
        let s = state([64, 32, 32]);
        let (sm, dm, pm, _) = project(&s, PressurePreconditioner::Mic0, 2);
        let (sg, dg, pg, _) = project(&s, PressurePreconditioner::Multigrid, 2);
        println!(
            "MIC(0): {} iterations, div {dm:e}; multigrid: {} iterations, div {dg:e}",
            sm.iterations, sg.iterations
        );
        assert!(sm.converged && sg.converged, "{sm:?} {sg:?}");
        assert!(dm < 1e-4 && dg < 1e-4, "divergence {dm:e} {dg:e}");
        assert!((dm - dg).abs() < 1e-4);
        // The same pressure, to the solve's tolerance.
        let pmax = pm.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        let diff = pm
            .iter()
            .zip(&pg)
            .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
        assert!(diff < 1e-3 * pmax, "pressure differs by {diff} of {pmax}");
        assert!(sg.iterations < sm.iterations);
    }

    #[test]
    fn multigrid_iterations_barely_grow_with_the_grid() {
        let mut its = Vec::new();
        for n in [32usize, 64, 128] {
            let (st, div, _, _) = project(&state([n, n, n]), PressurePreconditioner::Multigrid, 2);
            println!(
                "{n}^3: {} unknowns, {} iterations, div {div:e}",
                st.unknowns, st.iterations
            );
            assert!(st.converged && div < 1e-4);
            its.push(st.iterations);
        }
        assert!(its[2] <= 20, "{its:?}");
        assert!(
            its[2] as f64 <= 1.5 * its[1] as f64,
            "64^3 -> 128^3: {its:?}"
        );
    }

    #[test]
    fn multigrid_is_identical_for_one_and_two_workers() {
        let s = state([48, 24, 20]);
        let (s1, _, p1, u1) = project(&s, PressurePreconditioner::Multigrid, 1);
        let (s2, _, p2, u2) = project(&s, PressurePreconditioner::Multigrid, 2);
        assert_eq!(s1, s2);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&p1), bits(&p2));
        for a in 0..3 {
            assert_eq!(bits(&u1.c[a]), bits(&u2.c[a]));
        }
    }
}
