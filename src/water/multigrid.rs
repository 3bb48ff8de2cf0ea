//! Multigrid preconditioner of the pressure PCG (McAdams, Sifakis & Teran 2010, "A parallel
//! multigrid Poisson solver for fluids simulation on large grids"): one V-cycle per application,
//! red-black Gauss-Seidel smoothing (red then black before the coarse correction, black then red
//! after it, so the operator is symmetric), fluid/air/solid cell types coarsened (air wins, then
//! fluid), coarse levels the 7-point Laplacian rediscretised at 2h, trilinear prolongation and
//! its transpose (halved) as restriction.
//!
//! Every unknown is updated from the other colour only, and every transfer sums row by row in a
//! fixed order: the result is bit-identical for any worker count. The V-cycle runs in f32.

use super::pressure::number_unknowns;
use crate::par::Exec;

const NONE: u32 = u32::MAX;
/// Cell kinds on every level.
const FLUID: u8 = 0;
const AIR: u8 = 1;
const SOLID: u8 = 2;
const CH: usize = 8192;
/// Chunk of the per-unknown loops (`chunks`): small enough that a coarse level of a few thousand
/// unknowns is still cut over the workers (each unknown's value does not depend on it).
const UNIT: usize = 1024;
/// Smoothing passes (red + black) before and after the coarse correction, on the finest level
/// and on the coarser ones (which cost an eighth as much each).
const NU_FINE: usize = 1;
const NU_COARSE: usize = 2;
/// Symmetric passes at the coarsest level (red-black, then as many black-red).
const BOTTOM: usize = 12;
/// Cell-centred trilinear weights along one axis for fine offsets -1, 0, 1, 2 from 2I.
const W4: [f32; 4] = [0.25, 0.75, 0.75, 0.25];

/// The fine system as the PCG holds it: unknowns ordered red (i+j+k even) then black.
pub(super) struct FineSystem<'a> {
    pub n: [usize; 3],
    pub nred: usize,
    /// Dense cell index of each unknown.
    pub cells: &'a [u32],
    /// Dense cell -> unknown (u32::MAX outside the liquid).
    pub compact: &'a [u32],
    pub diag: &'a [f64],
    /// Neighbours -x -y -z +x +y +z (any index when missing) and their coefficients (0 when
    /// missing).
    pub nb: &'a [[u32; 6]],
    pub off: &'a [[f32; 6]],
    /// Cell kinds of the fine grid (FLUID for unknowns, AIR, SOLID).
    pub kind: Vec<u8>,
}

/// One level: unknowns red then black; `x` is laid out [red, ghost, black, ghost] so each colour
/// reads the other colour's slice (missing neighbours read its ghost, which stays 0).
#[derive(Default)]
struct Level {
    n: [usize; 3],
    nred: usize,
    len: usize,
    cells: Vec<u32>,
    /// Dense cell -> position in `x` (the red ghost, which stays 0, outside the unknowns).
    map: Vec<u32>,
    kind: Vec<u8>,
    /// Neighbour positions in the other colour's slice (its ghost when missing): -x, -y, -z, +x, +y, +z.
    nb: Vec<[u32; 6]>,
    /// Their coefficients (0 for the ghost), kept only for the rows where one is neither 0 nor
    /// -1 (`general`); every other row couples with -1 (the ghost reads 0). Coarse levels keep
    /// none (their stencil is the unit 7-point one).
    off: Vec<[f32; 6]>,
    /// Per unknown: its row is in `off` (index `general[q]`), else u32::MAX.
    general: Vec<u32>,
    invd: Vec<f32>,
    diag: Vec<f32>,
    /// 1 / (sum of the trilinear weights of the coarser level's non-solid cells), per unknown.
    norm: Vec<f32>,
    /// Per unknown: its parent's x with its own y and z, as an index into `t1` (coarse x, fine
    /// y and z) and, per axis a, bit a = the second tap is at +1 (else -1), bit 3 + a = the
    /// second tap is inside the coarse grid.
    up: Vec<u32>,
    taps: Vec<u8>,
    /// Per row (y, z) of the grid, its first red unknown (the last entry: `nred`).
    rows: Vec<u32>,
    /// The transfers' half-way grids, one axis coarsened (coarse x: `t1`) and two (`t2`).
    t1: Vec<f32>,
    t2: Vec<f32>,
    b: Vec<f32>,
    x: Vec<f32>,
}

/// Runs `f(start, chunk)` over `data` in chunks of UNIT, inline when one chunk covers it.
fn chunks<T: Send>(exec: &Exec, data: &mut [T], f: impl Fn(usize, &mut [T]) + Sync + Send) {
    if data.len() <= UNIT {
        f(0, data);
    } else {
        exec.chunks_mut(data, UNIT, f);
    }
}

fn ijk(n: &[usize; 3], c: usize) -> [usize; 3] {
    let i = c % n[0];
    let r = c / n[0];
    [i, r % n[1], r / n[1]]
}

/// The V-cycle hierarchy, rebuilt for every solve; buffers are kept.
#[derive(Default)]
pub(super) struct Multigrid {
    levels: Vec<Level>,
}

impl Multigrid {
    /// Builds the levels for `fine`.
    pub fn build(&mut self, exec: &Exec, fine: FineSystem) {
        // Old levels are reused (coarsest last popped).
        let mut spare = std::mem::take(&mut self.levels);
        spare.reverse();
        let mut levels = vec![spare.pop().unwrap_or_default()];
        fine_level(exec, &mut levels[0], fine);
        loop {
            let l = levels.len() - 1;
            let n = levels[l].n;
            let count = levels[l].len;
            if n.iter().any(|&v| v < 4) || count <= 32 {
                break;
            }
            let mut c = spare.pop().unwrap_or_default();
            coarse_level(exec, &levels[l], &mut c);
            levels.push(c);
        }
        for l in 0..levels.len() - 1 {
            let (f, c) = levels.split_at_mut(l + 1);
            normalise(exec, &mut f[l], &c[0]);
        }
        self.levels = levels;
    }
}

fn fine_level(exec: &Exec, lv: &mut Level, f: FineSystem) {
    let len = f.cells.len();
    lv.n = f.n;
    lv.nred = f.nred;
    lv.len = len;
    lv.cells.clear();
    lv.cells.extend_from_slice(f.cells);
    lv.map.resize(f.compact.len(), 0);
    let (compact, nred) = (f.compact, f.nred as u32);
    chunks(exec, &mut lv.map, |s, mc| {
        for (o, m) in mc.iter_mut().enumerate() {
            let q = compact[s + o];
            *m = if q == NONE {
                nred
            } else {
                q + (q >= nred) as u32
            };
        }
    });
    lv.kind = f.kind;
    let nred = f.nred;
    let nblack = len - nred;
    lv.nb.resize(len, [0; 6]);
    lv.invd.resize(len, 0.0);
    let (fnb, foff, diag) = (f.nb, f.off, f.diag);
    exec.chunks_mut2(&mut lv.nb, &mut lv.invd, CH, |s, nbc, dc| {
        for o in 0..nbc.len() {
            let q = s + o;
            let red = q < nred;
            let ghost = if red { nblack } else { nred } as u32;
            for k in 0..6 {
                let (v, a) = (fnb[q][k], foff[q][k]);
                nbc[o][k] = if a == 0.0 {
                    ghost
                } else if red {
                    v - nred as u32
                } else {
                    v
                };
            }
            dc[o] = if diag[q] > 0.0 {
                (1.0 / diag[q]) as f32
            } else {
                0.0
            };
        }
    });
    // The rows with a coefficient other than 0 and -1 (faces a solid cuts), in order.
    let rows: Vec<u32> = exec
        .map_ranges(len, CH, |r| {
            r.filter(|&q| foff[q].iter().any(|&a| a != 0.0 && a != -1.0))
                .map(|q| q as u32)
                .collect::<Vec<u32>>()
        })
        .concat();
    lv.off.clear();
    lv.off.extend(rows.iter().map(|&q| foff[q as usize]));
    lv.general.clear();
    if !rows.is_empty() {
        lv.general.resize(len, NONE);
        for (g, &q) in rows.iter().enumerate() {
            lv.general[q as usize] = g as u32;
        }
    }
    alloc_vectors(lv);
}

impl Multigrid {
    /// z = M^-1 r: one V-cycle from zero; returns z . r.
    pub fn apply(&mut self, exec: &Exec, r: &[f64], z: &mut [f64]) -> f64 {
        {
            let lv = &mut self.levels[0];
            chunks(exec, &mut lv.b, |s, c| {
                for (o, v) in c.iter_mut().enumerate() {
                    *v = r[s + o] as f32;
                }
            });
        }
        vcycle(exec, &mut self.levels, 0);
        let lv = &self.levels[0];
        let (nred, x) = (lv.nred, &lv.x);
        exec.map_chunks_mut(z, CH, |s, c| {
            let mut dot = 0.0f64;
            for (o, v) in c.iter_mut().enumerate() {
                let q = s + o;
                *v = x[q + (q >= nred) as usize] as f64;
                dot += *v * r[q];
            }
            dot
        })
        .into_iter()
        .sum()
    }
}

fn alloc_vectors(lv: &mut Level) {
    lv.diag.clear();
    lv.diag
        .extend(lv.invd.iter().map(|&d| if d > 0.0 { 1.0 / d } else { 0.0 }));
    lv.b.resize(lv.len, 0.0);
    lv.x.clear();
    lv.x.resize(lv.len + 2, 0.0);
}

/// Coarse level from `f`: kinds (air wins, then fluid), unknowns, 7-point stencil at 2h.
fn coarse_level(exec: &Exec, f: &Level, c: &mut Level) {
    let n = f.n.map(|v| v.div_ceil(2));
    c.n = n;
    let cells = n[0] * n[1] * n[2];
    c.kind.resize(cells, SOLID);
    let fk = &f.kind;
    let fnn = f.n;
    for_rows(exec, &mut c.kind, n, |_, [j, k], row| {
        for (i, kv) in row.iter_mut().enumerate() {
            let (mut air, mut fluid) = (false, false);
            for dz in 0..2 {
                let z = 2 * k + dz;
                if z >= fnn[2] {
                    continue;
                }
                for dy in 0..2 {
                    let y = 2 * j + dy;
                    if y >= fnn[1] {
                        continue;
                    }
                    for dx in 0..2 {
                        let x = 2 * i + dx;
                        if x >= fnn[0] {
                            continue;
                        }
                        match fk[x + fnn[0] * (y + fnn[1] * z)] {
                            AIR => air = true,
                            FLUID => fluid = true,
                            _ => {}
                        }
                    }
                }
            }
            *kv = if air {
                AIR
            } else if fluid {
                FLUID
            } else {
                SOLID
            };
        }
    });
    // Unknowns: red then black, each in lexicographic order (numbered as the fine ones are),
    // then each cell's position in x.
    let kind = &c.kind;
    let fluid = |cc: usize| kind[cc] == FLUID;
    c.nred = number_unknowns(exec, n, fluid, true, &mut c.cells, &mut c.map);
    c.len = c.cells.len();
    let nred = c.nred as u32;
    chunks(exec, &mut c.map, |_, mc| {
        for m in mc {
            *m = if *m == NONE {
                nred
            } else {
                *m + (*m >= nred) as u32
            };
        }
    });
    let (nred, len) = (c.nred, c.len);
    let nblack = len - nred;
    c.nb.resize(len, [0; 6]);
    c.off.clear();
    c.general.clear();
    c.invd.resize(len, 0.0);
    let (kind, map, ccells) = (&c.kind, &c.map, &c.cells);
    let strides = [1usize, n[0], n[0] * n[1]];
    exec.chunks_mut2(&mut c.nb, &mut c.invd, CH, |s, nbc, dc| {
        for o in 0..nbc.len() {
            let q = s + o;
            let red = q < nred;
            let ghost = if red { nblack } else { nred } as u32;
            let cc = ccells[q] as usize;
            let p = ijk(&n, cc);
            let mut d = 0.0f32;
            for a in 0..3 {
                for (side, slot) in [(0usize, a), (1, a + 3)] {
                    nbc[o][slot] = ghost;
                    let nc = if side == 0 {
                        if p[a] == 0 {
                            continue;
                        }
                        cc - strides[a]
                    } else {
                        if p[a] + 1 >= n[a] {
                            continue;
                        }
                        cc + strides[a]
                    };
                    match kind[nc] {
                        FLUID => {
                            let v = map[nc];
                            nbc[o][slot] = if red { v - nred as u32 - 1 } else { v };
                            d += 1.0;
                        }
                        AIR => d += 1.0,
                        _ => {}
                    }
                }
            }
            dc[o] = if d > 0.0 { 1.0 / d } else { 0.0 };
        }
    });
    alloc_vectors(c);
}

/// `f.norm`, `f.up`, `f.taps`, `f.rows` and the transfer grids: each fine unknown's coarse
/// cells and their normalisation.
fn normalise(exec: &Exec, f: &mut Level, c: &Level) {
    f.norm.resize(f.len, 0.0);
    f.up.resize(f.len, 0);
    f.taps.resize(f.len, 0);
    let (fcells, fnn, cn, ck) = (&f.cells, f.n, c.n, &c.kind);
    let cs = [1, cn[0], cn[0] * cn[1]];
    exec.chunks_mut3(&mut f.norm, &mut f.up, &mut f.taps, CH, |s, nc, uc, tc| {
        for o in 0..nc.len() {
            let p = ijk(&fnn, fcells[s + o] as usize);
            let mut bits = 0u8;
            let mut parent = 0;
            for a in 0..3 {
                let pa = p[a] / 2;
                parent += pa * cs[a];
                let up = p[a] % 2 == 1;
                bits |= (up as u8) << a;
                let inside = if up { pa + 1 < cn[a] } else { pa > 0 };
                bits |= (inside as u8) << (3 + a);
            }
            let mut sum = 0.0f32;
            for_taps(parent, bits, cs, |cc, w| {
                if ck[cc] != SOLID {
                    sum += w;
                }
            });
            nc[o] = if sum > 0.0 { 1.0 / sum } else { 0.0 };
            uc[o] = (p[0] / 2 + cn[0] * (p[1] + fnn[1] * p[2])) as u32;
            tc[o] = bits;
        }
    });
    // Red unknowns are in cell order: each row's are a run.
    let (nx, red) = (fnn[0], &f.cells[..f.nred]);
    f.rows = exec.collect_vec(fnn[1] * fnn[2] + 1, |r| {
        red.partition_point(|&cc| (cc as usize) < r * nx) as u32
    });
    f.t1.resize(cn[0] * fnn[1] * fnn[2], 0.0);
    f.t2.resize(cn[0] * cn[1] * fnn[2], 0.0);
}

/// The (up to) 8 coarse cells of a fine unknown with their trilinear weights.
#[inline(always)]
fn for_taps(parent: usize, bits: u8, cs: [usize; 3], mut f: impl FnMut(usize, f32)) {
    let step = |a: usize| -> Option<isize> {
        (bits >> (3 + a) & 1 == 1).then(|| if bits >> a & 1 == 1 { 1 } else { -1 } * cs[a] as isize)
    };
    let (sx, sy, sz) = (step(0), step(1), step(2));
    for (dz, wz) in [(Some(0isize), 0.75f32), (sz, 0.25)] {
        let Some(dz) = dz else { continue };
        for (dy, wy) in [(Some(0isize), 0.75f32), (sy, 0.25)] {
            let Some(dy) = dy else { continue };
            for (dx, wx) in [(Some(0isize), 0.75f32), (sx, 0.25)] {
                let Some(dx) = dx else { continue };
                f((parent as isize + dx + dy + dz) as usize, wx * wy * wz);
            }
        }
    }
}

/// A level's couplings as the sweeps read them: `general` rows with their coefficients, the
/// others -1 to every neighbour (0 to the ghost, which reads 0).
#[derive(Clone, Copy)]
struct Rows<'a> {
    general: &'a [u32],
    off: &'a [[f32; 6]],
}

impl Rows<'_> {
    /// t - sum_k a_qk other[n_k]: for a unit row t + sum_k other[n_k], the same operations
    /// (t - (-1) y = t + y exactly).
    #[inline(always)]
    fn couple(&self, mut t: f32, q: usize, n: &[u32; 6], other: &[f32]) -> f32 {
        match self.general.get(q) {
            Some(&g) if g != NONE => {
                let a = &self.off[g as usize];
                for k in 0..6 {
                    t -= a[k] * other[n[k] as usize];
                }
            }
            _ => {
                for k in 0..6 {
                    t += other[n[k] as usize];
                }
            }
        }
        t
    }
}

/// One colour's Gauss-Seidel update (red when `red`), reading the other colour.
fn sweep(exec: &Exec, lv: &mut Level, red: bool) {
    let nred = lv.nred;
    let (xr, xb) = lv.x.split_at_mut(nred + 1);
    let (me, other, base) = if red {
        (&mut xr[..nred], &*xb, 0)
    } else {
        let nb = xb.len() - 1;
        (&mut xb[..nb], &*xr, nred)
    };
    let (nb, invd, b) = (&lv.nb, &lv.invd, &lv.b);
    let rows = Rows {
        general: &lv.general,
        off: &lv.off,
    };
    chunks(exec, me, |s, c| {
        for (o, v) in c.iter_mut().enumerate() {
            let q = base + s + o;
            *v = rows.couple(b[q], q, &nb[q], other) * invd[q];
        }
    });
}

/// The first red update from x = 0: x_red = b / diag (a black update follows: it reads red only).
fn first_sweep(exec: &Exec, lv: &mut Level) {
    let nred = lv.nred;
    let (xr, xb) = lv.x.split_at_mut(nred + 1);
    xr[nred] = 0.0;
    let last = xb.len() - 1;
    xb[last] = 0.0;
    let (invd, b) = (&lv.invd, &lv.b);
    chunks(exec, &mut xr[..nred], |s, c| {
        for (o, v) in c.iter_mut().enumerate() {
            *v = b[s + o] * invd[s + o];
        }
    });
}

/// Runs `f(first cell, [j, k], row)` for each x row of a grid of `n` cells (`row_chunks`'
/// chunks): cell coordinates without a division per cell.
fn for_rows<T: Send>(
    exec: &Exec,
    data: &mut [T],
    n: [usize; 3],
    f: impl Fn(usize, [usize; 2], &mut [T]) + Sync,
) {
    let nx = n[0];
    row_chunks(exec, data, nx, |r0, c| {
        for (r, row) in c.chunks_mut(nx).enumerate() {
            let rr = r0 + r;
            f(rr * nx, [rr % n[1], rr / n[1]], row);
        }
    });
}

/// Runs `f(first row, rows)` over `data` cut into whole rows of `row` elements, about UNIT a
/// chunk, inline when one chunk covers it.
fn row_chunks<T: Send>(
    exec: &Exec,
    data: &mut [T],
    row: usize,
    f: impl Fn(usize, &mut [T]) + Sync,
) {
    let per = row * UNIT.div_ceil(row);
    if data.len() <= per {
        f(0, data);
    } else {
        exec.chunks_mut(data, per, |s, c| f(s / row, c));
    }
}

/// `out += w * src`, elementwise.
#[inline(always)]
fn axpy_row(out: &mut [f32], w: f32, src: &[f32]) {
    for (o, v) in out.iter_mut().zip(src) {
        *o += w * v;
    }
}

/// The fine rows 2p - 1 ..= 2p + 2 (clipped to `n`) that coarse row `p` gathers, with their
/// weights (`W4`).
fn taps4(p: usize, n: usize) -> impl Iterator<Item = (usize, f32)> {
    let lo = (2 * p).saturating_sub(1);
    (lo..(2 * p + 3).min(n)).map(move |y| (y, W4[y + 1 - 2 * p]))
}

/// The coarse rows fine row `y` reads: its parent y / 2 (weight 3/4) and the next one towards
/// it (1/4) when inside `cn`.
fn taps2(y: usize, cn: usize) -> [(usize, f32); 2] {
    let p = y / 2;
    let second = if y % 2 == 1 {
        (p + 1 < cn).then_some(p + 1)
    } else {
        p.checked_sub(1)
    };
    // A missing second tap reads the parent with weight 0.
    [(p, 0.75), second.map_or((p, 0.0), |q| (q, 0.25))]
}

/// c.b = R r, r = (b - A x) * norm at f's red unknowns (black residuals are zero right after a
/// black update; other cells 0): the transpose of the prolongation, halved (the 2h stencil is 4x
/// the h one), one axis at a time (x into `f.t1`, y into `f.t2`, z into `c.b`).
fn restrict(exec: &Exec, f: &mut Level, c: &mut Level) {
    let (fnn, cn) = (f.n, c.n);
    let nred = f.nred;
    let (xr, xb) = f.x.split_at(nred + 1);
    let (nb, diag, b, norm) = (&f.nb, &f.diag, &f.b, &f.norm);
    let coupled = Rows {
        general: &f.general,
        off: &f.off,
    };
    let (rows, cells) = (&f.rows, &f.cells);
    let (nx, cx) = (fnn[0], cn[0]);
    // x: each fine row's residuals into a line padded with one zero before and two after.
    row_chunks(exec, &mut f.t1, cx, |r0, tc| {
        let mut line = vec![0.0f32; 2 * cx + 3];
        for (ro, out) in tc.chunks_mut(cx).enumerate() {
            let r = r0 + ro;
            let base = r * nx;
            line.fill(0.0);
            for q in rows[r] as usize..rows[r + 1] as usize {
                let t = coupled.couple(b[q] - diag[q] * xr[q], q, &nb[q], xb);
                line[cells[q] as usize - base + 1] = t * norm[q];
            }
            for (o, w) in out.iter_mut().zip(line.windows(4).step_by(2)) {
                *o = W4[0] * w[0] + W4[1] * w[1] + W4[2] * w[2] + W4[3] * w[3];
            }
        }
    });
    // y.
    let (t1, ny) = (&f.t1, fnn[1]);
    row_chunks(exec, &mut f.t2, cx, |r0, tc| {
        for (ro, out) in tc.chunks_mut(cx).enumerate() {
            let (j, z) = ((r0 + ro) % cn[1], (r0 + ro) / cn[1]);
            out.fill(0.0);
            for (y, w) in taps4(j, ny) {
                let s = cx * (y + ny * z);
                axpy_row(out, w, &t1[s..s + cx]);
            }
        }
    });
    // z, at the coarse unknowns.
    let (t2, ccells, nz) = (&f.t2, &c.cells, fnn[2]);
    chunks(exec, &mut c.b, |s, bc| {
        for (o, v) in bc.iter_mut().enumerate() {
            let [i, j, k] = ijk(&cn, ccells[s + o] as usize);
            let mut t = 0.0f32;
            for (z, w) in taps4(k, nz) {
                t += w * t2[i + cx * (j + cn[1] * z)];
            }
            *v = 0.5 * t;
        }
    });
}

/// f.x += P c.x: trilinear, normalised over the coarse cells that are not solid; one axis at a
/// time (z into `f.t2`, y into `f.t1`, x at each fine unknown).
fn prolong(exec: &Exec, f: &mut Level, c: &Level) {
    let (fnn, cn) = (f.n, c.n);
    let (cmap, cxv, cx) = (&c.map, &c.x, cn[0]);
    // z, from the coarse unknowns (other cells read the ghost, 0).
    row_chunks(exec, &mut f.t2, cx, |r0, tc| {
        for (ro, out) in tc.chunks_mut(cx).enumerate() {
            let (j, z) = ((r0 + ro) % cn[1], (r0 + ro) / cn[1]);
            let [(p, wp), (q, wq)] = taps2(z, cn[2]);
            let (sp, sq) = (cx * (j + cn[1] * p), cx * (j + cn[1] * q));
            for (i, o) in out.iter_mut().enumerate() {
                *o = wp * cxv[cmap[sp + i] as usize] + wq * cxv[cmap[sq + i] as usize];
            }
        }
    });
    // y.
    let t2 = &f.t2;
    row_chunks(exec, &mut f.t1, cx, |r0, tc| {
        for (ro, out) in tc.chunks_mut(cx).enumerate() {
            let (y, z) = ((r0 + ro) % fnn[1], (r0 + ro) / fnn[1]);
            let [(p, wp), (q, wq)] = taps2(y, cn[1]);
            let (sp, sq) = (cx * (p + cn[1] * z), cx * (q + cn[1] * z));
            for (i, o) in out.iter_mut().enumerate() {
                *o = wp * t2[sp + i] + wq * t2[sq + i];
            }
        }
    });
    // x, at the fine unknowns.
    let (fnorm, fup, ftaps, t1) = (&f.norm, &f.up, &f.taps, &f.t1);
    let (fred, flen) = (f.nred, f.len);
    chunks(exec, &mut f.x, |s, xc| {
        for (o, v) in xc.iter_mut().enumerate() {
            let pos = s + o;
            // Skip the two ghosts (after the red and the black unknowns).
            if pos == fred || pos == flen + 1 {
                continue;
            }
            let q = pos - (pos > fred) as usize;
            let (u, bits) = (fup[q] as usize, ftaps[q]);
            // The second tap along x: +-1 coarse cell with weight 1/4, when inside.
            let second = if bits >> 3 & 1 == 1 {
                0.25 * t1[if bits & 1 == 1 { u + 1 } else { u - 1 }]
            } else {
                0.0
            };
            *v += (0.75 * t1[u] + second) * fnorm[q];
        }
    });
}

fn vcycle(exec: &Exec, levels: &mut [Level], l: usize) {
    let nu = if l == 0 { NU_FINE } else { NU_COARSE };
    if l + 1 == levels.len() {
        let lv = &mut levels[l];
        first_sweep(exec, lv);
        sweep(exec, lv, false);
        for _ in 1..BOTTOM {
            sweep(exec, lv, true);
            sweep(exec, lv, false);
        }
        for _ in 0..BOTTOM {
            sweep(exec, lv, false);
            sweep(exec, lv, true);
        }
        return;
    }
    {
        let lv = &mut levels[l];
        first_sweep(exec, lv);
        sweep(exec, lv, false);
        for _ in 1..nu {
            sweep(exec, lv, true);
            sweep(exec, lv, false);
        }
    }
    {
        let (f, c) = levels.split_at_mut(l + 1);
        restrict(exec, &mut f[l], &mut c[0]);
    }
    vcycle(exec, levels, l + 1);
    {
        let (f, c) = levels.split_at_mut(l + 1);
        prolong(exec, &mut f[l], &c[0]);
    }
    let lv = &mut levels[l];
    for _ in 0..nu {
        sweep(exec, lv, false);
        sweep(exec, lv, true);
    }
}

/// Kinds of the fine grid: unknowns FLUID; other cells AIR unless every face is closed (SOLID).
pub(super) fn fine_kinds(
    exec: &Exec,
    n: [usize; 3],
    compact: &[u32],
    open: &[Vec<f32>; 3],
) -> Vec<u8> {
    let mut kind = vec![SOLID; n[0] * n[1] * n[2]];
    for_rows(exec, &mut kind, n, |c0, [j, k], row| {
        for (i, kv) in row.iter_mut().enumerate() {
            if compact[c0 + i] != NONE {
                *kv = FLUID;
                continue;
            }
            let p = [i, j, k];
            let mut any = false;
            for a in 0..3 {
                let mut f = n;
                f[a] += 1;
                let lo = p[0] + f[0] * (p[1] + f[1] * p[2]);
                let hi = lo + [1, f[0], f[0] * f[1]][a];
                any |= open[a][lo] > 0.0 || open[a][hi] > 0.0;
            }
            *kv = if any { AIR } else { SOLID };
        }
    });
    kind
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rng::{hash4, unit};

    /// The fine level's coupling of cell `c` to its neighbour in `slot`: -1, or -0.5 (a face a
    /// solid cuts) for a fifth of them.
    fn coupling(c: usize, slot: usize) -> f32 {
        if unit(hash4(10, c as u64, slot as u64, 0)) < 0.2 {
            -0.5
        } else {
            -1.0
        }
    }

    /// A fine level on an odd-sized grid (transfers clipped at every side) with 90% of its cells
    /// liquid and the couplings of `coupling`, its coarser levels, and random x and b.
    fn two_levels(exec: &Exec, n: [usize; 3]) -> Vec<Level> {
        let cellsn = n[0] * n[1] * n[2];
        let u: Vec<f32> = (0..cellsn)
            .map(|c| unit(hash4(7, c as u64, 0, 0)))
            .collect();
        let fluid: Vec<bool> = u.iter().map(|&v| v < 0.9).collect();
        let mut cells = Vec::new();
        let mut compact = vec![NONE; cellsn];
        let mut nred = 0;
        for parity in 0..2 {
            for c in 0..cellsn {
                let [i, j, k] = ijk(&n, c);
                if fluid[c] && (i + j + k) & 1 == parity {
                    compact[c] = cells.len() as u32;
                    cells.push(c as u32);
                }
            }
            if parity == 0 {
                nred = cells.len();
            }
        }
        let strides = [1, n[0], n[0] * n[1]];
        let mut nb = vec![[0u32; 6]; cells.len()];
        let mut off = vec![[0.0f32; 6]; cells.len()];
        let mut diag = vec![0.0f64; cells.len()];
        for (q, &c) in cells.iter().enumerate() {
            let (c, p) = (c as usize, ijk(&n, c as usize));
            for a in 0..3 {
                if p[a] > 0 {
                    diag[q] += 1.0;
                    if compact[c - strides[a]] != NONE {
                        (nb[q][a], off[q][a]) = (compact[c - strides[a]], coupling(c, a));
                    }
                }
                if p[a] + 1 < n[a] {
                    diag[q] += 1.0;
                    if compact[c + strides[a]] != NONE {
                        let slot = a + 3;
                        (nb[q][slot], off[q][slot]) = (compact[c + strides[a]], coupling(c, slot));
                    }
                }
            }
        }
        // Air in 3% of the cells (an air cell makes its coarse cell air), solid in 7%.
        let kind = u
            .iter()
            .map(|&v| match v {
                v if v < 0.9 => FLUID,
                v if v < 0.93 => AIR,
                _ => SOLID,
            })
            .collect();
        let mut mg = Multigrid::default();
        mg.build(
            exec,
            FineSystem {
                n,
                nred,
                cells: &cells,
                compact: &compact,
                diag: &diag,
                nb: &nb,
                off: &off,
                kind,
            },
        );
        let mut levels = mg.levels;
        for (l, lv) in levels.iter_mut().enumerate() {
            for (q, v) in lv.b.iter_mut().enumerate() {
                *v = unit(hash4(8, l as u64, q as u64, 0)) - 0.5;
            }
            let (nred, len) = (lv.nred, lv.len);
            for (pos, v) in lv.x.iter_mut().enumerate() {
                let ghost = pos == nred || pos == len + 1;
                *v = if ghost {
                    0.0
                } else {
                    unit(hash4(9, l as u64, pos as u64, 0)) - 0.5
                };
            }
        }
        levels
    }

    /// Trilinear weight of coarse cell `c` for fine cell `f` (0 off its 8 taps).
    fn weight(f: [usize; 3], c: [usize; 3], cn: [usize; 3]) -> f32 {
        (0..3)
            .map(|a| {
                let p = f[a] / 2;
                let second = if f[a] % 2 == 1 {
                    (p + 1 < cn[a]).then_some(p + 1)
                } else {
                    p.checked_sub(1)
                };
                if c[a] == p {
                    0.75
                } else if Some(c[a]) == second {
                    0.25
                } else {
                    0.0
                }
            })
            .product()
    }

    /// The cells beside `p`, slot by slot (-x -y -z +x +y +z; None outside the grid).
    fn neighbours(n: &[usize; 3], p: [usize; 3]) -> [(usize, Option<usize>); 6] {
        let strides = [1, n[0], n[0] * n[1]];
        let c = p[0] + strides[1] * p[1] + strides[2] * p[2];
        std::array::from_fn(|slot| {
            let a = slot % 3;
            let nc = if slot < 3 {
                (p[a] > 0).then(|| c - strides[a])
            } else {
                (p[a] + 1 < n[a]).then(|| c + strides[a])
            };
            (slot, nc)
        })
    }

    /// A sweep is a Gauss-Seidel update of one colour from the other: x_q = (b_q - sum_k a_qk
    /// x_k) / d_q, with the fine system's couplings on the finest level (a fifth of them -0.5,
    /// so about 70% of its rows are not unit ones) and -1 to every liquid neighbour on the coarser
    /// ones; neighbours found from the cell kinds, summed in f64. 1e-5: a few f32 roundings of
    /// sums of order 1 (the values are in [-0.5, 0.5], d at least 1/6).
    #[test]
    fn sweeps_are_gauss_seidel_with_the_levels_couplings() {
        for workers in [1, 2] {
            let exec = Exec::new(workers).unwrap();
            for n in [[11usize, 7, 6], [40, 33, 21]] {
                let mut levels = two_levels(&exec, n);
                assert!(levels.len() >= 2 && levels[0].off.len() > levels[0].len / 2);
                for (l, lv) in levels.iter_mut().enumerate() {
                    for red in [true, false] {
                        let want: Vec<f64> = (0..lv.len)
                            .filter(|&q| (q < lv.nred) == red)
                            .map(|q| {
                                let c = lv.cells[q] as usize;
                                let mut t = lv.b[q] as f64;
                                for (slot, nc) in neighbours(&lv.n, ijk(&lv.n, c)) {
                                    let Some(nc) = nc else { continue };
                                    if lv.kind[nc] == FLUID {
                                        let a = if l == 0 { coupling(c, slot) } else { -1.0 };
                                        t -= a as f64 * lv.x[lv.map[nc] as usize] as f64;
                                    }
                                }
                                t * lv.invd[q] as f64
                            })
                            .collect();
                        sweep(&exec, lv, red);
                        let first = if red { 0 } else { lv.nred };
                        for (o, &w) in want.iter().enumerate() {
                            let got = xq(lv, first + o) as f64;
                            assert!(
                                (got - w).abs() < 1e-5,
                                "{n:?} level {l} red {red} {o}: {got} {w}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// x of unknown q of a level ([red, ghost, black, ghost]).
    fn xq(lv: &Level, q: usize) -> f32 {
        lv.x[q + (q >= lv.nred) as usize]
    }

    /// The axis-by-axis transfers give the sums of their definitions: restriction
    /// c.b_Q = 1/2 sum_F w(F, Q) r_F norm_F over red fine unknowns F (r = b - A x), prolongation
    /// x_F += norm_F sum_Q w(F, Q) x_Q over coarse unknowns Q. The definitions sum in another
    /// order, in f64: 1e-5 is a few f32 roundings of sums of order 1.
    #[test]
    fn transfers_match_their_definitions() {
        for workers in [1, 2] {
            let exec = Exec::new(workers).unwrap();
            // The last is cut into several chunks.
            for n in [[11usize, 7, 6], [16, 9, 13], [40, 33, 21]] {
                let mut levels = two_levels(&exec, n);
                let (f, c) = levels.split_at_mut(1);
                let (f, c) = (&mut f[0], &mut c[0]);
                assert!(
                    c.len > c.n.iter().product::<usize>() / 2,
                    "{n:?}: {}",
                    c.len
                );
                let fx: Vec<f32> = (0..f.len).map(|q| xq(f, q)).collect();
                let res = |q: usize| {
                    let mut t = f.b[q] as f64 - f.diag[q] as f64 * fx[q] as f64;
                    let p = ijk(&f.n, f.cells[q] as usize);
                    for (slot, nc) in neighbours(&f.n, p) {
                        let Some(nc) = nc else { continue };
                        if f.kind[nc] == FLUID {
                            let qn = f.map[nc] as usize;
                            let qn = qn - (qn > f.nred) as usize;
                            t -= coupling(f.cells[q] as usize, slot) as f64 * fx[qn] as f64;
                        }
                    }
                    t * f.norm[q] as f64
                };
                let pf: Vec<_> = f.cells.iter().map(|&v| ijk(&f.n, v as usize)).collect();
                let pc: Vec<_> = c.cells.iter().map(|&v| ijk(&c.n, v as usize)).collect();
                let rf: Vec<f64> = (0..f.nred).map(res).collect();
                let want: Vec<f64> = (0..c.len)
                    .map(|qc| {
                        0.5 * (0..f.nred)
                            .map(|q| weight(pf[q], pc[qc], c.n) as f64 * rf[q])
                            .sum::<f64>()
                    })
                    .collect();
                restrict(&exec, f, c);
                for (q, (&got, &w)) in c.b.iter().zip(&want).enumerate() {
                    assert!(
                        (got as f64 - w).abs() < 1e-5,
                        "restrict {n:?} {q}: {got} {w}"
                    );
                }
                let cx: Vec<f32> = (0..c.len).map(|q| xq(c, q)).collect();
                let want: Vec<f64> = (0..f.len)
                    .map(|q| {
                        let s: f64 = (0..c.len)
                            .map(|qc| weight(pf[q], pc[qc], c.n) as f64 * cx[qc] as f64)
                            .sum();
                        fx[q] as f64 + s * f.norm[q] as f64
                    })
                    .collect();
                prolong(&exec, f, c);
                for (q, &w) in want.iter().enumerate() {
                    let got = xq(f, q) as f64;
                    assert!((got - w).abs() < 1e-5, "prolong {n:?} {q}: {got} {w}");
                }
            }
        }
    }
}
