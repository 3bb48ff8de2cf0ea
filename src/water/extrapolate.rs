//! Velocity extrapolation from faces that hold liquid velocity into the rest (air, solids), layer by
//! layer: each new face takes the mean of its already-known neighbours (Jacobi order: deterministic).
//! Each layer visits only its frontier (the unknown faces next to known ones), not the whole grid.

use super::grid::{Dims, Mac};
use crate::par::Exec;

/// The 6 neighbours of face `idx` (at i, j, k) in a face array of size `f`, in a fixed order.
#[inline]
fn neighbours(f: [usize; 3], idx: usize) -> impl Iterator<Item = usize> {
    let lsize = f[0] * f[1];
    let (i, j, k) = (idx % f[0], (idx / f[0]) % f[1], idx / lsize);
    [
        (i > 0).then(|| idx - 1),
        (i + 1 < f[0]).then(|| idx + 1),
        (j > 0).then(|| idx - f[0]),
        (j + 1 < f[1]).then(|| idx + f[0]),
        (k > 0).then(|| idx - lsize),
        (k + 1 < f[2]).then(|| idx + lsize),
    ]
    .into_iter()
    .flatten()
}

/// Extends `u` from faces with `valid != 0` over `layers` layers; `valid` grows accordingly.
pub fn extrapolate(exec: &Exec, dims: &Dims, u: &mut Mac, valid: &mut [Vec<u8>; 3], layers: usize) {
    for a in 0..3 {
        let f = dims.face_n(a);
        let lsize = f[0] * f[1];
        let (ua, va) = (&mut u.c[a], &mut valid[a]);
        // First frontier: unknown faces with a known neighbour (a scan per z layer, in order).
        let mut frontier: Vec<u32> = {
            let vr = &*va;
            exec.map_ranges(vr.len(), lsize, |r| {
                r.filter(|&idx| vr[idx] == 0 && neighbours(f, idx).any(|n| vr[n] != 0))
                    .map(|idx| idx as u32)
                    .collect::<Vec<u32>>()
            })
            .concat()
        };
        let mut listed = vec![false; va.len()];
        for _ in 0..layers {
            if frontier.is_empty() {
                break;
            }
            // Jacobi: every value from the known faces as they were before this layer.
            let vals: Vec<f32> = {
                let (ur, vr) = (&*ua, &*va);
                let fr = &frontier;
                exec.map_ranges(fr.len(), 4096, |r| {
                    fr[r]
                        .iter()
                        .map(|&idx| {
                            let (mut sum, mut cnt) = (0.0f32, 0u32);
                            for n in neighbours(f, idx as usize) {
                                if vr[n] != 0 {
                                    sum += ur[n];
                                    cnt += 1;
                                }
                            }
                            sum / cnt.max(1) as f32
                        })
                        .collect::<Vec<f32>>()
                })
                .concat()
            };
            for (&idx, &v) in frontier.iter().zip(&vals) {
                ua[idx as usize] = v;
                va[idx as usize] = 1;
            }
            // Next frontier: unknown neighbours of the faces just filled, in ascending order.
            let mut next = Vec::new();
            for &idx in &frontier {
                for n in neighbours(f, idx as usize) {
                    if va[n] == 0 && !listed[n] {
                        listed[n] = true;
                        next.push(n as u32);
                    }
                }
            }
            next.sort_unstable();
            frontier = next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The straightforward version: every layer scans the whole grid.
    fn reference(dims: &Dims, u: &mut Mac, valid: &mut [Vec<u8>; 3], layers: usize) {
        for a in 0..3 {
            let f = dims.face_n(a);
            for _ in 0..layers {
                let (ou, ov) = (u.c[a].clone(), valid[a].clone());
                for idx in 0..ov.len() {
                    if ov[idx] != 0 {
                        continue;
                    }
                    let (mut sum, mut cnt) = (0.0f32, 0u32);
                    for n in neighbours(f, idx) {
                        if ov[n] != 0 {
                            sum += ou[n];
                            cnt += 1;
                        }
                    }
                    if cnt > 0 {
                        u.c[a][idx] = sum / cnt as f32;
                        valid[a][idx] = 1;
                    }
                }
            }
        }
    }

    #[test]
    fn frontier_extrapolation_matches_the_full_scan() {
        // The small grid in one chunk; the larger one's frontiers span several (4096 faces).
        for n in [[12, 9, 7], [40, 30, 24]] {
            for workers in [1, 2] {
                matches_the_full_scan(n, workers);
            }
        }
    }

    fn matches_the_full_scan(n: [usize; 3], workers: u32) {
        let dims = Dims::new(n, 0.1, crate::math::Vec3::zeros());
        let mut u = Mac::new(dims);
        let mut valid: [Vec<u8>; 3] = [0, 1, 2].map(|a| vec![0u8; dims.faces(a)]);
        for a in 0..3 {
            for (idx, (v, m)) in u.c[a].iter_mut().zip(valid[a].iter_mut()).enumerate() {
                let h = crate::math::rng::hash4(3, a as u64, idx as u64, 0);
                if h % 7 == 0 {
                    *m = 1;
                    *v = crate::math::rng::unit(h) * 2.0 - 1.0;
                }
            }
        }
        let (mut u2, mut v2) = (u.clone(), valid.clone());
        reference(&dims, &mut u, &mut valid, 3);
        extrapolate(&Exec::new(workers).unwrap(), &dims, &mut u2, &mut v2, 3);
        for a in 0..3 {
            assert_eq!(valid[a], v2[a]);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert!(bits(&u.c[a]) == bits(&u2.c[a]), "component {a} differs");
        }
    }
}
