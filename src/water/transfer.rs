//! Particle-to-grid and grid-to-particle transfers: FLIP/PIC blend (default 0.95 FLIP) or APIC
//! (Jiang et al. 2015, Ding et al. 2020 for MAC grids), with RK2 advection through the grid.

use super::grid::{Dims, Mac};
use super::particles::{CellIndex, Particles};
use crate::math::Vec3;
use crate::par::{Exec, CHUNK};

/// Cells (z layers) per P2G slab. Fixed, so the summation order never depends on the worker count.
const SLAB: usize = 4;
/// Face layers each slab holds beyond its cells, on each side.
const HALO: usize = 2;

/// Scatters particle velocities onto the faces: `out` gets weighted averages, `weight` the weight sums
/// (zero where no particle reaches). Slabs of `SLAB` cell layers scatter straight into the face
/// arrays in two phases, even slabs then odd ones: the face layers one slab reaches (its cells and
/// `HALO` layers each side) never overlap those of another slab of its phase, so each face
/// receives its particles in a fixed order (slab by slab, particles in sorted order) for any
/// worker count.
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
    let lsizes = [0, 1, 2].map(|a| {
        let f = dims.face_n(a);
        f[0] * f[1]
    });
    for a in 0..3 {
        let ls = lsizes[a];
        exec.chunks_mut2(&mut out.c[a], &mut weight[a], ls, |_, u, w| {
            u.fill(0.0);
            w.fill(0.0);
        });
    }
    // One slab's scatter into its pieces of the arrays (first face layer `lo[a]` of each).
    let scatter = |s: usize, lo: [usize; 3], sum: [&mut [f32]; 3], wsum: [&mut [f32]; 3]| {
        let k0 = s * SLAB;
        let k1 = (k0 + SLAB).min(nz);
        let start = idx.start[k0 * layer_cells] as usize;
        let end = idx.start[k1 * layer_cells] as usize;
        for i in start..end {
            let x = p.x[i];
            let v = p.v[i];
            let sts = dims.stencils(&dims.grid_coords(&x));
            for a in 0..3 {
                let fnn = dims.face_n(a);
                let st = sts[a];
                let off = lo[a] * lsizes[a];
                let (sa, wa) = (&mut *sum[a], &mut *wsum[a]);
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
    };
    for phase in 0..2 {
        // The pieces of one phase: slab s (s % 2 == phase) holds face layers
        // [s SLAB - HALO, (s + 1) SLAB + HALO), clipped to the array.
        type Piece<'a> = (usize, [usize; 3], [&'a mut [f32]; 3], [&'a mut [f32]; 3]);
        let mut pieces: Vec<Piece> = Vec::new();
        let mut rest: [(&mut [f32], &mut [f32], usize); 3] = {
            let [u0, u1, u2] = &mut out.c;
            let [w0, w1, w2] = weight;
            [
                (u0.as_mut_slice(), w0.as_mut_slice(), 0),
                (u1.as_mut_slice(), w1.as_mut_slice(), 0),
                (u2.as_mut_slice(), w2.as_mut_slice(), 0),
            ]
        };
        for s in (phase..nslab).step_by(2) {
            let mut lo = [0usize; 3];
            let mut us: [&mut [f32]; 3] = [&mut [], &mut [], &mut []];
            let mut ws: [&mut [f32]; 3] = [&mut [], &mut [], &mut []];
            for a in 0..3 {
                let nzf = dims.face_n(a)[2];
                let ls = lsizes[a];
                let l0 = (s * SLAB).saturating_sub(HALO);
                let l1 = ((s + 1) * SLAB + HALO).min(nzf);
                let (u, w, at) = std::mem::take(&mut rest[a]);
                // Skip to l0 (layers no slab of this phase reaches), then take [l0, l1).
                let (_, u) = u.split_at_mut((l0 - at) * ls);
                let (_, w) = w.split_at_mut((l0 - at) * ls);
                let (ua, u) = u.split_at_mut((l1 - l0) * ls);
                let (wa, w) = w.split_at_mut((l1 - l0) * ls);
                rest[a] = (u, w, l1);
                lo[a] = l0;
                us[a] = ua;
                ws[a] = wa;
            }
            pieces.push((s, lo, us, ws));
        }
        exec.for_each_item(pieces, |(s, lo, us, ws)| scatter(s, lo, us, ws));
    }
    for a in 0..3 {
        let ls = lsizes[a];
        let wa = &weight[a];
        exec.chunks_mut(&mut out.c[a], ls, |s, uc| {
            let len = uc.len();
            for (u, w) in uc.iter_mut().zip(&wa[s..s + len]) {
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
