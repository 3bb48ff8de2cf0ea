//! Multigrid preconditioner of the pressure PCG (McAdams, Sifakis & Teran 2010, "A parallel
//! multigrid Poisson solver for fluids simulation on large grids"): one V-cycle per application,
//! red-black Gauss-Seidel smoothing (red then black before the coarse correction, black then red
//! after it, so the operator is symmetric), fluid/air/solid cell types coarsened (air wins, then
//! fluid), coarse levels the 7-point Laplacian rediscretised at 2h, trilinear prolongation and
//! its transpose (halved) as restriction.
//!
//! Every unknown is updated from the other colour only, and every transfer is a gather in a fixed
//! order: the result is bit-identical for any worker count. The V-cycle runs in f32.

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
    pub lo: &'a [[u32; 3]],
    pub hi: &'a [[u32; 3]],
    pub alo: &'a [[f64; 3]],
    pub ahi: &'a [[f64; 3]],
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
    off: Vec<[f32; 6]>,
    invd: Vec<f32>,
    diag: Vec<f32>,
    /// 1 / (sum of the trilinear weights of the coarser level's non-solid cells), per unknown.
    norm: Vec<f32>,
    /// Per unknown: its parent on the coarser level (dense index) and, per axis a, bit a = the
    /// second tap is at +1 (else -1), bit 3 + a = the second tap is inside the coarse grid.
    parent: Vec<u32>,
    taps: Vec<u8>,
    b: Vec<f32>,
    x: Vec<f32>,
    res: Vec<f32>,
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
    lv.off.resize(len, [0.0; 6]);
    lv.invd.resize(len, 0.0);
    let (lo, hi, alo, ahi, diag) = (f.lo, f.hi, f.alo, f.ahi, f.diag);
    let (nb, off, invd) = (&mut lv.nb, &mut lv.off, &mut lv.invd);
    exec.chunks_mut3(nb, off, invd, CH, |s, nbc, offc, dc| {
        for o in 0..nbc.len() {
            let q = s + o;
            let red = q < nred;
            let ghost = if red { nblack } else { nred } as u32;
            let local = |v: u32| {
                if v == NONE {
                    ghost
                } else if red {
                    v - nred as u32
                } else {
                    v
                }
            };
            for a in 0..3 {
                nbc[o][a] = local(lo[q][a]);
                nbc[o][a + 3] = local(hi[q][a]);
                offc[o][a] = alo[q][a] as f32;
                offc[o][a + 3] = ahi[q][a] as f32;
            }
            dc[o] = if diag[q] > 0.0 {
                (1.0 / diag[q]) as f32
            } else {
                0.0
            };
        }
    });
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
    lv.res.clear();
    lv.res.resize(lv.len + 2, 0.0);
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
    chunks(exec, &mut c.kind, |s, kc| {
        for (o, kv) in kc.iter_mut().enumerate() {
            let [i, j, k] = ijk(&n, s + o);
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
    // Unknowns: red then black, each in lexicographic order.
    c.cells.clear();
    for parity in 0..2 {
        for cc in 0..cells {
            let [i, j, k] = ijk(&n, cc);
            if c.kind[cc] == FLUID && (i + j + k) & 1 == parity {
                c.cells.push(cc as u32);
            }
        }
        if parity == 0 {
            c.nred = c.cells.len();
        }
    }
    c.len = c.cells.len();
    c.map.clear();
    c.map.resize(cells, c.nred as u32);
    for (q, &cc) in c.cells.iter().enumerate() {
        c.map[cc as usize] = (q + (q >= c.nred) as usize) as u32;
    }
    let (nred, len) = (c.nred, c.len);
    let nblack = len - nred;
    c.nb.resize(len, [0; 6]);
    c.off.resize(len, [0.0; 6]);
    c.invd.resize(len, 0.0);
    let (kind, map, ccells) = (&c.kind, &c.map, &c.cells);
    let strides = [1usize, n[0], n[0] * n[1]];
    exec.chunks_mut3(
        &mut c.nb,
        &mut c.off,
        &mut c.invd,
        CH,
        |s, nbc, offc, dc| {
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
                        offc[o][slot] = 0.0;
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
                                offc[o][slot] = -1.0;
                                d += 1.0;
                            }
                            AIR => d += 1.0,
                            _ => {}
                        }
                    }
                }
                dc[o] = if d > 0.0 { 1.0 / d } else { 0.0 };
            }
        },
    );
    alloc_vectors(c);
}

/// `f.norm`, `f.parent`, `f.taps`: each fine unknown's coarse cells and their normalisation.
fn normalise(exec: &Exec, f: &mut Level, c: &Level) {
    f.norm.resize(f.len, 0.0);
    f.parent.resize(f.len, 0);
    f.taps.resize(f.len, 0);
    let (fcells, fnn, cn, ck) = (&f.cells, f.n, c.n, &c.kind);
    let cs = [1, cn[0], cn[0] * cn[1]];
    exec.chunks_mut3(
        &mut f.norm,
        &mut f.parent,
        &mut f.taps,
        CH,
        |s, nc, pc, tc| {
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
                pc[o] = parent as u32;
                tc[o] = bits;
            }
        },
    );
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
    let (nb, off, invd, b) = (&lv.nb, &lv.off, &lv.invd, &lv.b);
    chunks(exec, me, |s, c| {
        for (o, v) in c.iter_mut().enumerate() {
            let q = base + s + o;
            let (n, a) = (&nb[q], &off[q]);
            let mut t = b[q];
            for k in 0..6 {
                t -= a[k] * other[n[k] as usize];
            }
            *v = t * invd[q];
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

/// res = (b - A x) * norm at red unknowns (black residuals are zero right after a black update,
/// and are never read).
fn red_residual(exec: &Exec, lv: &mut Level) {
    let nred = lv.nred;
    let (xr, xb) = lv.x.split_at(nred + 1);
    let (nb, off, diag, b, norm) = (&lv.nb, &lv.off, &lv.diag, &lv.b, &lv.norm);
    chunks(exec, &mut lv.res[..nred], |s, c| {
        for (o, v) in c.iter_mut().enumerate() {
            let q = s + o;
            let (n, a) = (&nb[q], &off[q]);
            let mut t = b[q] - diag[q] * xr[q];
            for k in 0..6 {
                t -= a[k] * xb[n[k] as usize];
            }
            *v = t * norm[q];
        }
    });
}

/// c.b = R f.res: the transpose of the prolongation, halved (the 2h stencil is 4x the h one).
fn restrict(exec: &Exec, f: &Level, c: &mut Level) {
    let (cn, fnn, ccells, fmap, fres) = (c.n, f.n, &c.cells, &f.map, &f.res);
    chunks(exec, &mut c.b, |s, bc| {
        for (o, v) in bc.iter_mut().enumerate() {
            let p = ijk(&cn, ccells[s + o] as usize);
            // Fine cells 2p - 1 ..= 2p + 2 along each axis, clipped to the grid.
            let lo = p.map(|v| (2 * v).saturating_sub(1));
            let hi = [0, 1, 2].map(|a| (2 * p[a] + 3).min(fnn[a]));
            let mut t = 0.0f32;
            for z in lo[2]..hi[2] {
                let wz = W4[z + 1 - 2 * p[2]];
                for y in lo[1]..hi[1] {
                    let wyz = W4[y + 1 - 2 * p[1]] * wz;
                    let row = fnn[0] * (y + fnn[1] * z);
                    // Only red fine unknowns carry a residual (x + y + z even); others read 0.
                    let x0 = lo[0] + ((lo[0] + y + z) & 1);
                    for x in (x0..hi[0]).step_by(2) {
                        t += W4[x + 1 - 2 * p[0]] * wyz * fres[fmap[row + x] as usize];
                    }
                }
            }
            *v = 0.5 * t;
        }
    });
}

/// f.x += P c.x: trilinear, normalised over the coarse cells that are not solid.
fn prolong(exec: &Exec, f: &mut Level, c: &Level) {
    let (fnorm, fpar, ftaps, cmap, cx) = (&f.norm, &f.parent, &f.taps, &c.map, &c.x);
    let cs = [1, c.n[0], c.n[0] * c.n[1]];
    let (fred, flen) = (f.nred, f.len);
    chunks(exec, &mut f.x, |s, xc| {
        for (o, v) in xc.iter_mut().enumerate() {
            let pos = s + o;
            // Skip the two ghosts (after the red and the black unknowns).
            if pos == fred || pos == flen + 1 {
                continue;
            }
            let q = pos - (pos > fred) as usize;
            let (parent, bits) = (fpar[q] as usize, ftaps[q]);
            // Second tap per axis: +-1 cell with weight 1/4, or the parent with weight 0.
            let mut d = [0usize; 3];
            let mut w = [0.0f32; 3];
            for a in 0..3 {
                if bits >> (3 + a) & 1 == 1 {
                    w[a] = 0.25;
                    d[a] = if bits >> a & 1 == 1 {
                        cs[a]
                    } else {
                        cs[a].wrapping_neg()
                    };
                }
            }
            let at = |dx: usize, dy: usize, dz: usize| {
                cx[cmap[parent.wrapping_add(dx).wrapping_add(dy).wrapping_add(dz)] as usize]
            };
            let z0 = 0.75 * (0.75 * at(0, 0, 0) + w[0] * at(d[0], 0, 0))
                + w[1] * (0.75 * at(0, d[1], 0) + w[0] * at(d[0], d[1], 0));
            let z1 = 0.75 * (0.75 * at(0, 0, d[2]) + w[0] * at(d[0], 0, d[2]))
                + w[1] * (0.75 * at(0, d[1], d[2]) + w[0] * at(d[0], d[1], d[2]));
            *v += (0.75 * z0 + w[2] * z1) * fnorm[q];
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
        red_residual(exec, lv);
    }
    {
        let (f, c) = levels.split_at_mut(l + 1);
        restrict(exec, &f[l], &mut c[0]);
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
    chunks(exec, &mut kind, |s, kc| {
        for (o, kv) in kc.iter_mut().enumerate() {
            let c = s + o;
            if compact[c] != NONE {
                *kv = FLUID;
                continue;
            }
            let p = ijk(&n, c);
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
