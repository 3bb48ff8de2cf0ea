//! Keeps the particle density even: holes inside the liquid are refilled and over-full cells thinned,
//! so the volume the particles stand for does not drift and particles do not clump.

use super::grid::{Dims, Mac};
use super::particles::{CellIndex, Particles};
use super::solids::SolidsAt;
use crate::math::rng::{hash4, stream, unit3};
use crate::math::Vec3;
use crate::par::Exec;

/// What one reseeding pass did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReseedCounts {
    pub added: u32,
    pub removed: u32,
    /// Additions refused because the particle budget was full.
    pub refused: u32,
}

/// Settings of one pass.
pub struct Reseed<'a> {
    pub dims: &'a Dims,
    pub ppc: u32,
    pub seed: u64,
    pub step: u64,
    pub grid: &'a Mac,
    pub solids: &'a SolidsAt<'a>,
    pub capacity: usize,
    pub apic: bool,
}

impl Reseed<'_> {
    /// A cell under `ppc / 4` whose 26 neighbours (inside the domain) all hold at least `3 ppc / 4` is
    /// a hole in the bulk: it is refilled to `ppc`. A cell over `2 ppc` loses the excess, chosen by a
    /// hash of the particle ids. Leaves `p` unsorted when it changed anything (returns whether).
    pub fn run(
        &self,
        exec: &Exec,
        p: &mut Particles,
        idx: &CellIndex,
        next_id: &mut u64,
    ) -> (ReseedCounts, bool) {
        let d = self.dims;
        let n = d.n;
        // A hole: under a quarter full, every neighbour at least three quarters full.
        let low = (self.ppc / 4).max(1);
        let full = (3 * self.ppc).div_ceil(4);
        let high = 2 * self.ppc;
        // Per cell: number to add (positive) or remove (negative).
        let plan: Vec<Vec<(u32, i32)>> = exec.map_ranges(d.cells(), d.layer(), |r| {
            let mut out = Vec::new();
            for c in r {
                let cnt = idx.count(c);
                if cnt > high {
                    out.push((c as u32, -((cnt - high) as i32)));
                    continue;
                }
                if cnt >= low {
                    continue;
                }
                let [i, j, k] = d.ijk(c);
                let mut hole = true;
                'nb: for dk in -1i64..=1 {
                    for dj in -1i64..=1 {
                        for di in -1i64..=1 {
                            if di == 0 && dj == 0 && dk == 0 {
                                continue;
                            }
                            let (a, b, e) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
                            if a < 0
                                || b < 0
                                || e < 0
                                || a >= n[0] as i64
                                || b >= n[1] as i64
                                || e >= n[2] as i64
                            {
                                continue;
                            }
                            if idx.count(d.cell(a as usize, b as usize, e as usize)) < full {
                                hole = false;
                                break 'nb;
                            }
                        }
                    }
                }
                if hole {
                    out.push((c as u32, (self.ppc - cnt) as i32));
                }
            }
            out
        });
        let plan: Vec<(u32, i32)> = plan.into_iter().flatten().collect();
        let mut counts = ReseedCounts::default();
        if plan.is_empty() {
            return (counts, false);
        }
        let mut keep = vec![true; p.len()];
        let mut new: Vec<(Vec3, Vec3)> = Vec::new();
        let margin = 0.05 * d.dx;
        for &(c, delta) in &plan {
            let c = c as usize;
            if delta < 0 {
                let mut members: Vec<(u64, usize)> = idx
                    .range(c)
                    .map(|i| (hash4(self.seed, stream::THIN, p.id[i], 0), i))
                    .collect();
                members.sort_unstable();
                for &(_, i) in members.iter().take((-delta) as usize) {
                    keep[i] = false;
                    counts.removed += 1;
                }
            } else {
                let [i, j, k] = d.ijk(c);
                for s in 0..delta as u64 {
                    let h = hash4(self.seed, stream::RESEED, self.step, (c as u64) << 8 | s);
                    let u = unit3(h);
                    let x = d.origin
                        + Vec3::new(i as f32 + u[0], j as f32 + u[1], k as f32 + u[2]) * d.dx;
                    if self.solids.penetration(&x, margin).is_some() {
                        continue;
                    }
                    new.push((x, self.grid.sample(&x)));
                }
            }
        }
        if counts.removed > 0 {
            p.retain_mask(&keep);
        }
        for (x, v) in new {
            if p.len() >= self.capacity {
                counts.refused += 1;
                continue;
            }
            p.push_in_step(x, v, *next_id, self.apic);
            *next_id += 1;
            counts.added += 1;
        }
        (counts, counts.added > 0 || counts.removed > 0)
    }
}
