//! Velocity extrapolation from faces that hold liquid velocity into the rest (air, solids), layer by
//! layer: each new face takes the mean of its already-known neighbours (Jacobi order: deterministic).

use super::grid::{Dims, Mac};
use crate::par::Exec;

/// Extends `u` from faces with `valid != 0` over `layers` layers; `valid` grows accordingly.
pub fn extrapolate(exec: &Exec, dims: &Dims, u: &mut Mac, valid: &mut [Vec<u8>; 3], layers: usize) {
    for a in 0..3 {
        let f = dims.face_n(a);
        let lsize = f[0] * f[1];
        for _ in 0..layers {
            let (old_u, old_v) = (u.c[a].clone(), valid[a].clone());
            let (ou, ov) = (&old_u, &old_v);
            exec.chunks_mut2(&mut u.c[a], &mut valid[a], lsize, |s, uc, vc| {
                let k = s / lsize;
                for (o, (uf, vf)) in uc.iter_mut().zip(vc.iter_mut()).enumerate() {
                    if *vf != 0 {
                        continue;
                    }
                    let (i, j) = (o % f[0], o / f[0]);
                    let idx = s + o;
                    let mut sum = 0.0f32;
                    let mut cnt = 0u32;
                    let mut take = |ni: usize| {
                        if ov[ni] != 0 {
                            sum += ou[ni];
                            cnt += 1;
                        }
                    };
                    if i > 0 {
                        take(idx - 1);
                    }
                    if i + 1 < f[0] {
                        take(idx + 1);
                    }
                    if j > 0 {
                        take(idx - f[0]);
                    }
                    if j + 1 < f[1] {
                        take(idx + f[0]);
                    }
                    if k > 0 {
                        take(idx - lsize);
                    }
                    if k + 1 < f[2] {
                        take(idx + lsize);
                    }
                    if cnt > 0 {
                        *uf = sum / cnt as f32;
                        *vf = 1;
                    }
                }
            });
            // Stop early when everything is known.
            if valid[a].iter().all(|v| *v != 0) {
                break;
            }
        }
    }
}
