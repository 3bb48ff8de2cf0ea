//! Particle-to-grid and grid-to-particle transfers: FLIP/PIC blend (default 0.95 FLIP) or APIC
//! (Jiang et al. 2015, Ding et al. 2020 for MAC grids), with RK2 advection through the grid.

use super::grid::{Dims, Mac, Stencil};
use super::particles::{CellIndex, Particles};
use crate::math::Vec3;
use crate::par::{Exec, CHUNK};

/// Cells (z layers) per P2G slab. Fixed, so the summation order never depends on the worker count.
const SLAB: usize = 4;
/// Face layers each slab holds beyond its cells, on each side.
const HALO: usize = 2;

struct SlabAcc {
    /// First face layer held, per component.
    lo: [usize; 3],
    layers: [usize; 3],
    sum: [Vec<f32>; 3],
    wsum: [Vec<f32>; 3],
}

/// Scatters particle velocities onto the faces: `out` gets weighted averages, `weight` the weight sums
/// (zero where no particle reaches). Written as per-slab scatters merged in slab order.
pub fn p2g(
    exec: &Exec,
    dims: &Dims,
    p: &Particles,
    idx: &CellIndex,
    apic: bool,
    out: &mut Mac,
    weight: &mut [Vec<f32>; 3],
) {
    let nz = dims.n[2];
    let nslab = nz.div_ceil(SLAB);
    let layer_cells = dims.layer();
    let accs: Vec<SlabAcc> = exec.map_tasks(nslab, |s| {
        let k0 = s * SLAB;
        let k1 = (k0 + SLAB).min(nz);
        let mut lo = [0usize; 3];
        let mut layers = [0usize; 3];
        // Two layers of halo: a trilinear stencil reaches one layer out, and particles may sit up
        // to a quarter cell outside the cell they are sorted under (see `separate`).
        for a in 0..3 {
            let nzf = dims.face_n(a)[2];
            lo[a] = k0.saturating_sub(HALO);
            let hi = (k1 + HALO).min(nzf);
            layers[a] = hi - lo[a];
        }
        let mut sum: [Vec<f32>; 3] = [0, 1, 2].map(|a| {
            let f = dims.face_n(a);
            vec![0.0; f[0] * f[1] * layers[a]]
        });
        let mut wsum = sum.clone();
        let start = idx.start[k0 * layer_cells] as usize;
        let end = idx.start[k1 * layer_cells] as usize;
        for i in start..end {
            let x = p.x[i];
            let v = p.v[i];
            let g = dims.grid_coords(&x);
            for a in 0..3 {
                let fnn = dims.face_n(a);
                let st = Stencil::new(fnn, a, &g);
                let off = lo[a] * fnn[0] * fnn[1];
                let (sa, wa) = (&mut sum[a], &mut wsum[a]);
                if apic {
                    let c = p.affine[i][a];
                    let fc = |b: usize, t: f32| (b as f32 + t) * dims.dx;
                    // face positions relative to the particle, for the affine term
                    let base = dims.origin;
                    let mut rel0 = Vec3::zeros();
                    for d in 0..3 {
                        let shift = if d == a { 0.0 } else { 0.5 };
                        rel0[d] = base[d] + fc(st.base[d], shift) - x[d];
                    }
                    for (n, (fi, w)) in st.corners(fnn).into_iter().enumerate() {
                        let rel = rel0
                            + Vec3::new(
                                (n & 1) as f32 * dims.dx,
                                ((n >> 1) & 1) as f32 * dims.dx,
                                ((n >> 2) & 1) as f32 * dims.dx,
                            );
                        let li = fi - off;
                        sa[li] += w * (v[a] + c.dot(&rel));
                        wa[li] += w;
                    }
                } else {
                    for (fi, w) in st.corners(fnn) {
                        let li = fi - off;
                        sa[li] += w * v[a];
                        wa[li] += w;
                    }
                }
            }
        }
        SlabAcc {
            lo,
            layers,
            sum,
            wsum,
        }
    });
    for a in 0..3 {
        let f = dims.face_n(a);
        let lsize = f[0] * f[1];
        let accs = &accs;
        exec.chunks_mut2(&mut out.c[a], &mut weight[a], lsize, |s, uc, wc| {
            let l = s / lsize;
            uc.fill(0.0);
            wc.fill(0.0);
            let s_lo = (l / SLAB).saturating_sub(1);
            let s_hi = (l / SLAB + 1).min(accs.len() - 1);
            for acc in &accs[s_lo..=s_hi] {
                if l < acc.lo[a] || l >= acc.lo[a] + acc.layers[a] {
                    continue;
                }
                let o = (l - acc.lo[a]) * lsize;
                let (su, sw) = (&acc.sum[a][o..o + lsize], &acc.wsum[a][o..o + lsize]);
                for i in 0..lsize {
                    uc[i] += su[i];
                    wc[i] += sw[i];
                }
            }
            for (u, w) in uc.iter_mut().zip(wc.iter()) {
                *u = if *w > 0.0 { *u / *w } else { 0.0 };
            }
        });
    }
}

/// Grid-to-particle transfer and RK2 (midpoint) advection, fused: the first RK stage is the PIC
/// velocity sampled for the transfer. `delta` = new - old grid velocities (for FLIP).
pub fn g2p_advect(
    exec: &Exec,
    new: &Mac,
    delta: &Mac,
    flip: f32,
    apic: bool,
    dt: f32,
    p: &mut Particles,
) {
    if apic {
        let x = &mut p.x;
        exec.chunks_mut3(x, &mut p.v, &mut p.affine, CHUNK, |_, xc, vc, cc| {
            for ((x, v), c) in xc.iter_mut().zip(vc.iter_mut()).zip(cc.iter_mut()) {
                let (u, aff) = new.sample_affine(x);
                *v = u;
                *c = aff;
                let mid = *x + 0.5 * dt * u;
                *x += dt * new.sample(&mid);
            }
        });
    } else {
        exec.chunks_mut2(&mut p.x, &mut p.v, CHUNK, |_, xc, vc| {
            for (x, v) in xc.iter_mut().zip(vc.iter_mut()) {
                let (u, du) = new.sample2(delta, x);
                *v = flip * (*v + du) + (1.0 - flip) * u;
                let mid = *x + 0.5 * dt * u;
                *x += dt * new.sample(&mid);
            }
        });
    }
}
