//! Water particles, structure of arrays, sorted by grid cell every substep for locality.

use super::grid::Dims;
use crate::math::Vec3;
use crate::par::{Exec, CHUNK};
use std::sync::atomic::{AtomicBool, Ordering};

/// Every attribute of the water particles, one array each, all of one length.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    /// Non-gravitational force over the last step (N). During a step it holds the velocity at
    /// the step's start, v(t), from which the step's end computes the force (`set_step_forces`).
    pub force: Vec<Vec3>,
    /// |v(t+dt) - v(t)| / dt over the last step.
    pub accel: Vec<f32>,
    pub id: Vec<u64>,
    /// A vector carried with each particle for other stages (the angular momentum of Sec. 3.2);
    /// the water never reads it. New particles get zero.
    pub aux: Vec<Vec3>,
    /// APIC affine vectors (one per velocity component); empty unless APIC is on.
    pub affine: Vec<[Vec3; 3]>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends one particle with no force over the last step (between steps).
    pub fn push(&mut self, x: Vec3, v: Vec3, id: u64, apic: bool) {
        self.push_with(x, v, Vec3::zeros(), id, apic);
    }

    /// Appends one particle during a step: v(t) = v (its force slot holds v(t) until the step's
    /// end), as if it had moved at v since the step began.
    pub fn push_in_step(&mut self, x: Vec3, v: Vec3, id: u64, apic: bool) {
        self.push_with(x, v, v, id, apic);
    }

    fn push_with(&mut self, x: Vec3, v: Vec3, force: Vec3, id: u64, apic: bool) {
        self.x.push(x);
        self.v.push(v);
        self.force.push(force);
        self.accel.push(0.0);
        self.id.push(id);
        self.aux.push(Vec3::zeros());
        if apic {
            self.affine.push([Vec3::zeros(); 3]);
        }
    }

    /// The step's outputs from v(t) (in `force`, see there) and v(t + dt): |dv| / dt (Sec.
    /// 3.1.1) and the non-gravitational force m (dv / dt - g); with `given` (the host's
    /// non-gravitational accelerations), |a + g| and m a instead.
    pub fn set_step_forces(
        &mut self,
        exec: &Exec,
        dt: f32,
        m: f32,
        g: Vec3,
        given: Option<&[Vec3]>,
    ) {
        let v = &self.v;
        exec.chunks_mut2(&mut self.accel, &mut self.force, CHUNK, |s, ac, fc| {
            for (o, (a, f)) in ac.iter_mut().zip(fc.iter_mut()).enumerate() {
                let i = s + o;
                (*a, *f) = match given {
                    Some(acc) => ((acc[i] + g).norm(), acc[i] * m),
                    None => {
                        // `f` holds v(t) here.
                        let dv = (v[i] - *f) / dt;
                        (dv.norm(), (dv - g) * m)
                    }
                };
            }
        });
    }

    /// Keeps the particles whose `keep` flag is set, in order.
    pub fn retain_mask(&mut self, keep: &[bool]) {
        use crate::par::retain_mask as f;
        f(&mut self.x, keep);
        f(&mut self.v, keep);
        f(&mut self.force, keep);
        f(&mut self.accel, keep);
        f(&mut self.id, keep);
        f(&mut self.aux, keep);
        f(&mut self.affine, keep);
    }

    /// Reorders the attributes: new[i] = old[perm[i]]. `force` is carried (during a step it holds
    /// v(t)); `accel` is an output of the step, recomputed for every particle at its end, so it is
    /// left as it is (its length does not change).
    pub fn permute(&mut self, exec: &Exec, perm: &[u32]) {
        self.permute_with(exec, perm, &mut SortScratch::default());
    }

    /// `permute`, gathering into `scratch`'s buffers and swapping them in (no allocation once
    /// the buffers have grown; the old order is left in `scratch`).
    pub fn permute_with(&mut self, exec: &Exec, perm: &[u32], scratch: &mut SortScratch) {
        use crate::par::permute_with as g;
        let sp = &mut scratch.v3;
        g(exec, &mut self.x, sp, perm);
        g(exec, &mut self.v, sp, perm);
        g(exec, &mut self.force, sp, perm);
        g(exec, &mut self.aux, sp, perm);
        g(exec, &mut self.id, &mut scratch.ids, perm);
        if !self.affine.is_empty() {
            g(exec, &mut self.affine, &mut Vec::new(), perm);
        }
    }
}

/// Buffers the counting sort reuses from one sort to the next (keys, permutation, one spare
/// array per attribute type): no allocation and no page faults per sort once grown.
#[derive(Debug, Default)]
pub struct SortScratch {
    keys: Vec<u32>,
    perm: Vec<u32>,
    v3: Vec<Vec3>,
    ids: Vec<u64>,
}

impl SortScratch {
    /// The spare position-sized buffer (contents stale between sorts), for a pass that needs a
    /// copy of the positions between two sorts.
    pub fn spare_positions(&mut self) -> &mut Vec<Vec3> {
        &mut self.v3
    }
}

/// Particles of each cell: particles `start[c]..start[c + 1]` (after sorting) lie in cell `c`.
#[derive(Clone, Debug, Default)]
pub struct CellIndex {
    pub start: Vec<u32>,
}

impl CellIndex {
    #[inline]
    pub fn count(&self, c: usize) -> u32 {
        self.start[c + 1] - self.start[c]
    }
    #[inline]
    pub fn range(&self, c: usize) -> std::ops::Range<usize> {
        self.start[c] as usize..self.start[c + 1] as usize
    }
}

/// Stable counting sort of the particles by cell; returns the cell index.
pub fn sort_by_cell(exec: &Exec, dims: &Dims, p: &mut Particles) -> CellIndex {
    sort_by_cell_with(exec, dims, p, &mut SortScratch::default()).0
}

/// `sort_by_cell`, also giving the permutation applied (new[i] = old[perm[i]]); None when the
/// particles were sorted already.
pub fn sort_by_cell_perm(
    exec: &Exec,
    dims: &Dims,
    p: &mut Particles,
) -> (CellIndex, Option<Vec<u32>>) {
    let mut scratch = SortScratch::default();
    let (idx, applied) = sort_by_cell_with(exec, dims, p, &mut scratch);
    (idx, applied.then_some(scratch.perm))
}

/// `sort_by_cell` with reused buffers; true when a permutation was applied (then in
/// `scratch.perm`).
pub fn sort_by_cell_with(
    exec: &Exec,
    dims: &Dims,
    p: &mut Particles,
    scratch: &mut SortScratch,
) -> (CellIndex, bool) {
    let n = p.len();
    let ncell = dims.cells();
    let mut keys = std::mem::take(&mut scratch.keys);
    keys.resize(n, 0);
    {
        let x = &p.x;
        exec.chunks_mut(&mut keys, CHUNK, |s, c| {
            let len = c.len();
            for (k, xi) in c.iter_mut().zip(&x[s..s + len]) {
                *k = dims.cell_index_of(xi) as u32;
            }
        });
    }
    let sorted = exec
        .map_ranges(n, CHUNK, |r| {
            keys[r.start.saturating_sub(1)..r.end]
                .windows(2)
                .all(|w| w[0] <= w[1])
        })
        .into_iter()
        .all(|s| s);
    let mut start = Vec::new();
    if sorted {
        exec.counting_sort(&keys, ncell, &mut start, None);
    } else {
        let mut perm = std::mem::take(&mut scratch.perm);
        exec.counting_sort(&keys, ncell, &mut start, Some(&mut perm));
        p.permute_with(exec, &perm, scratch);
        scratch.perm = perm;
    }
    scratch.keys = keys;
    (CellIndex { start }, !sorted)
}

/// Which cells hold at least one of `x`, over the workers: each chunk of particles marks its
/// cells (relaxed stores of `true`, so the result is an OR: the same for any worker count).
pub fn occupied_cells(exec: &Exec, dims: &Dims, x: &[Vec3]) -> Vec<bool> {
    let occ: Vec<AtomicBool> = exec.collect_vec(dims.cells(), |_| AtomicBool::new(false));
    exec.map_ranges(x.len(), CHUNK, |r| {
        for xi in &x[r] {
            occ[dims.cell_index_of(xi)].store(true, Ordering::Relaxed);
        }
    });
    occ.into_iter().map(AtomicBool::into_inner).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn occupied_cells_are_those_a_particle_is_in() {
        // 20 000 points (5 chunks of `CHUNK`) in the left half of a 32^3 grid: about 70% of
        // those 16 384 cells hold one.
        let dims = Dims::new([32, 32, 32], 1.0 / 32.0, Vec3::zeros());
        let x: Vec<Vec3> = (0..20_000u64)
            .map(|i| {
                let u = crate::math::rng::unit3(crate::math::rng::hash4(3, 4, i, 0));
                Vec3::new(0.5 * u[0], u[1], u[2])
            })
            .collect();
        let mut want = vec![false; dims.cells()];
        for xi in &x {
            want[dims.cell_index_of(xi)] = true;
        }
        let held = want.iter().filter(|&&b| b).count();
        assert!(held > 8000 && held < 16_384, "{held}");
        for workers in [1, 2, 3] {
            let got = occupied_cells(&Exec::new(workers).unwrap(), &dims, &x);
            assert!(got == want, "{workers} workers");
        }
    }

    #[test]
    fn sort_groups_by_cell_and_keeps_attributes_together() {
        let dims = Dims::new([4, 4, 4], 0.25, Vec3::zeros());
        let mut p = Particles::default();
        for i in 0..500u64 {
            let h = crate::math::rng::hash4(1, 2, i, 0);
            let u = crate::math::rng::unit3(h);
            p.push(
                Vec3::new(u[0], u[1], u[2]),
                Vec3::new(i as f32, 0.0, 0.0),
                i,
                false,
            );
        }
        let idx = sort_by_cell(&Exec::new(2).unwrap(), &dims, &mut p);
        for c in 0..dims.cells() {
            for i in idx.range(c) {
                assert_eq!(dims.cell_index_of(&p.x[i]), c);
                assert_eq!(p.v[i].x as u64, p.id[i]);
            }
        }
        assert_eq!(idx.start[dims.cells()] as usize, p.len());
    }
}
