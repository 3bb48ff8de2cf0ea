//! Foam particles: spawned from the screen-space candidates (Sec. 3.1.2), advected per kind
//! (spray, wave, surface, bubble; Ihmsen et al. 2012, Kim & Lee 2021), dissolved by lifespan and
//! screen density (Sec. 3.2.3). Reads the water only through `WaterFrame`.

pub mod advect;
pub mod dissolve;
pub mod metrics;
pub mod spawn;

use crate::angular::{AngularParams, AngularStage, Transfer};
use crate::desc::FoamParams;
use crate::frame::WaterFrame;
use crate::math::camera::Camera;
use crate::math::Vec3;
use crate::neighbors::NeighborGrid;
use crate::par::Exec;
use crate::screen::{self, ScreenMaps, ScreenParams};
use metrics::{FoamMetrics, MetricsAxis};

use std::time::Instant;

/// Foam kinds as the C ABI numbers them.
pub const SPRAY: u32 = 0;
pub const WAVE: u32 = 1;
pub const SURFACE: u32 = 2;
pub const BUBBLE: u32 = 3;

/// Foam particles, structure of arrays; each step reorders them by grid cell (`sort_by_cell`), so
/// follow a particle by its `id`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FoamSet {
    pub x: Vec<crate::math::Vec3>,
    pub v: Vec<crate::math::Vec3>,
    /// Remaining lifespan (s).
    pub life: Vec<f32>,
    /// Current kind (SPRAY, WAVE, SURFACE, BUBBLE).
    pub kind: Vec<u32>,
    /// Kind of foam on the surface this particle is: WAVE (born in C*) or SURFACE.
    pub label: Vec<u32>,
    /// |omega| of the water around the particle (rad/s); 0 until the angular stage runs.
    pub angular_speed: Vec<f32>,
    /// The part of the velocity Eq. 15 has given the particle (m/s), carried from step to step.
    pub spin: Vec<crate::math::Vec3>,
    /// Stable ids, unique over the simulation's life.
    pub id: Vec<u64>,
}

impl FoamSet {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    pub fn retain_mask(&mut self, keep: &[bool]) {
        use crate::par::retain_mask as f;
        f(&mut self.x, keep);
        f(&mut self.v, keep);
        f(&mut self.life, keep);
        f(&mut self.kind, keep);
        f(&mut self.label, keep);
        f(&mut self.angular_speed, keep);
        f(&mut self.spin, keep);
        f(&mut self.id, keep);
    }

    /// Reorders the particles by the cell (of size `h` over [lo, hi], x fastest) they are in,
    /// stable, so that particles near in space are near in memory: the stages' queries of the
    /// water and its grid then reuse the cache (at 150^3 the water does not fit in it). Returns
    /// whether the order changed.
    pub fn sort_by_cell(&mut self, exec: &Exec, h: f32, lo: Vec3, hi: Vec3) -> bool {
        let perm = NeighborGrid::order(exec, &self.x, h, lo, hi);
        if perm.iter().enumerate().all(|(i, &j)| i == j as usize) {
            return false;
        }
        let FoamSet {
            x,
            v,
            life,
            kind,
            label,
            angular_speed,
            spin,
            id,
        } = self;
        use crate::par::permute_with as g;
        // One spare array per element type, reused across the fields.
        let (mut v3, mut f, mut u, mut ids) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        g(exec, x, &mut v3, &perm);
        g(exec, v, &mut v3, &perm);
        g(exec, spin, &mut v3, &perm);
        g(exec, life, &mut f, &perm);
        g(exec, angular_speed, &mut f, &perm);
        g(exec, kind, &mut u, &perm);
        g(exec, label, &mut u, &perm);
        g(exec, id, &mut ids, &perm);
        true
    }

    /// Copies `src` into `self`, reusing the buffers.
    pub fn copy_from(&mut self, src: &FoamSet) {
        // Exhaustive: a new field must be copied here too.
        let FoamSet {
            x,
            v,
            life,
            kind,
            label,
            angular_speed,
            spin,
            id,
        } = src;
        self.x.clone_from(x);
        self.v.clone_from(v);
        self.life.clone_from(life);
        self.kind.clone_from(kind);
        self.label.clone_from(label);
        self.angular_speed.clone_from(angular_speed);
        self.spin.clone_from(spin);
        self.id.clone_from(id);
    }
}

/// Milliseconds of each foam stage in the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FoamTimings {
    pub maps_ms: f32,
    pub curvature_ms: f32,
    pub candidates_ms: f32,
    pub spawn_ms: f32,
    pub advect_ms: f32,
    /// Eq. 11-15: torque, angular momentum, transfer to foam.
    pub angular_ms: f32,
    pub dissolve_ms: f32,
    /// Reordering the foam by cell (`FoamSet::sort_by_cell`).
    pub sort_ms: f32,
}

/// What the foam did in the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FoamStats {
    pub count: u32,
    pub spawned: u32,
    /// Spawns refused because one step asked for more than max_foam_particles.
    pub refused: u32,
    /// Removed to make room for births at max_foam_particles (`dissolve::make_room`).
    pub recycled: u32,
    /// Removed by lifespan.
    pub dissolved: u32,
    /// Removed by the screen-density limit.
    pub thinned: u32,
    /// Count of each kind after the step.
    pub by_kind: [u32; 4],
    pub triangles: u32,
    pub timings: FoamTimings,
    /// The measures of the paper's claim for the main set (`FoamParams::metrics`; else None).
    pub metrics: Option<FoamMetrics>,
    /// The same for the comparison set (`metrics` and `compare_baseline`; else None).
    pub baseline_metrics: Option<FoamMetrics>,
}

/// The foam of one simulation.
#[derive(Default)]
pub struct FoamStage {
    pub set: FoamSet,
    /// Comparison mode: the same births advected without the angular term (Fig. 15's red).
    pub baseline: Option<FoamSet>,
    pub angular: AngularStage,
    pub maps: Option<ScreenMaps>,
    pub stats: FoamStats,
    next_id: u64,
    steps: u64,
}

impl FoamStage {
    /// Writes the foam's state (checkpoints): sets, angular state, screen maps, counters.
    pub(crate) fn encode(&self, e: &mut crate::io::bin::Enc) {
        let set = |e: &mut crate::io::bin::Enc, s: &FoamSet| {
            e.vec3s(&s.x);
            e.vec3s(&s.v);
            e.f32s(&s.life);
            e.u32s(&s.kind);
            e.u32s(&s.label);
            e.f32s(&s.angular_speed);
            e.vec3s(&s.spin);
            e.u64s(&s.id);
        };
        set(e, &self.set);
        e.bool(self.baseline.is_some());
        if let Some(b) = &self.baseline {
            set(e, b);
        }
        e.vec3s(&self.angular.omega);
        e.u64(self.angular.watermark());
        e.bool(self.maps.is_some());
        if let Some(m) = &self.maps {
            e.u64(m.nx as u64);
            e.u64(m.ny as u64);
            e.f32(m.spacing);
            e.f32s(&m.depth);
            e.f32s(&m.accel);
            e.u32s(&m.owner);
            e.f32s(&m.curvature);
            e.bytes(&m.candidates);
        }
        e.u64(self.next_id);
        e.u64(self.steps);
    }

    /// Reads what `encode` wrote.
    pub(crate) fn decode(d: &mut crate::io::bin::Dec) -> crate::Result<FoamStage> {
        fn set(d: &mut crate::io::bin::Dec) -> crate::Result<FoamSet> {
            let s = FoamSet {
                x: d.vec3s("foam positions")?,
                v: d.vec3s("foam velocities")?,
                life: d.f32s("foam lifespans")?,
                kind: d.u32s("foam kinds")?,
                label: d.u32s("foam labels")?,
                angular_speed: d.f32s("foam angular speeds")?,
                spin: d.vec3s("foam spin")?,
                id: d.u64s("foam ids")?,
            };
            let n = s.x.len();
            let lens = [
                s.v.len(),
                s.life.len(),
                s.kind.len(),
                s.label.len(),
                s.angular_speed.len(),
                s.spin.len(),
                s.id.len(),
            ];
            if lens.iter().any(|&l| l != n) || s.kind.iter().any(|&k| k > BUBBLE) {
                return Err(crate::Error::invalid(
                    "checkpoint is corrupt: foam arrays differ in length or hold an unknown kind",
                ));
            }
            // A label is what the surface makes of a particle (Sec. 3.1.2): WAVE or SURFACE.
            if s.label.iter().any(|&l| l != WAVE && l != SURFACE) {
                return Err(crate::Error::invalid(
                    "checkpoint is corrupt: a foam label is neither WAVE nor SURFACE",
                ));
            }
            if !crate::io::bin::all_unique(&s.id) {
                return Err(crate::Error::invalid(
                    "checkpoint is corrupt: a foam particle id repeats",
                ));
            }
            Ok(s)
        }
        let mut f = FoamStage {
            set: set(d)?,
            ..Default::default()
        };
        if d.bool("comparison set flag")? {
            f.baseline = Some(set(d)?);
        }
        f.angular.omega = d.vec3s("angular velocities")?;
        f.angular.set_watermark(d.u64("angular watermark")?);
        if d.bool("screen maps flag")? {
            let m = ScreenMaps {
                nx: d.u64("map width")? as usize,
                ny: d.u64("map height")? as usize,
                spacing: d.f32("map spacing")?,
                depth: d.f32s("depth map")?,
                accel: d.f32s("acceleration map")?,
                owner: d.u32s("owner map")?,
                curvature: d.f32s("curvature map")?,
                candidates: d.bytes("candidate map")?,
            };
            let n = m.nx.checked_mul(m.ny);
            let lens = [
                m.depth.len(),
                m.accel.len(),
                m.owner.len(),
                m.curvature.len(),
                m.candidates.len(),
            ];
            if n.is_none() || lens.iter().any(|&l| Some(l) != n) {
                return Err(crate::Error::invalid(
                    "checkpoint is corrupt: the screen maps do not match their size",
                ));
            }
            if m.candidates.iter().any(|&c| c > 2) {
                return Err(crate::Error::invalid(
                    "checkpoint is corrupt: the candidate map holds a class other than 0, 1, 2",
                ));
            }
            f.maps = Some(m);
        }
        f.next_id = d.u64("next foam id")?;
        let below = |s: &FoamSet| s.id.iter().all(|&i| i < f.next_id);
        if !below(&f.set) || !f.baseline.as_ref().is_none_or(below) {
            return Err(crate::Error::invalid(
                "checkpoint is corrupt: a foam particle id is not below the next id",
            ));
        }
        f.steps = d.u64("foam step count")?;
        Ok(f)
    }

    /// Saves the whole state into `dst`, reusing its buffers (the numerical guard's undo copy;
    /// undone by swapping the two). The foam sets are copied; what the next foam step rewrites
    /// whole before reading it is moved instead: the screen maps (made anew each step) and omega
    /// (resized and set for every water particle, or cleared). Only a step may follow.
    pub fn save_into(&mut self, dst: &mut FoamStage) {
        dst.set.copy_from(&self.set);
        match (&mut dst.baseline, &self.baseline) {
            (Some(d), Some(s)) => d.copy_from(s),
            (d, s) => d.clone_from(s),
        }
        std::mem::swap(&mut dst.angular.omega, &mut self.angular.omega);
        dst.angular.set_watermark(self.angular.watermark());
        dst.maps = self.maps.take();
        dst.stats = self.stats;
        dst.next_id = self.next_id;
        dst.steps = self.steps;
    }

    /// Appends one particle to the comparison set (with the id of its twin in the main set).
    pub fn push_baseline(
        &mut self,
        x: crate::math::Vec3,
        v: crate::math::Vec3,
        label: u32,
        life: f32,
        id: u64,
    ) {
        push_into(
            self.baseline.get_or_insert_with(FoamSet::default),
            x,
            v,
            label,
            life,
            id,
        );
    }

    /// Appends one particle; returns its id.
    pub fn push(
        &mut self,
        x: crate::math::Vec3,
        v: crate::math::Vec3,
        label: u32,
        life: f32,
    ) -> u64 {
        let id = self.next_id;
        self.set.x.push(x);
        self.set.v.push(v);
        self.set.life.push(life);
        self.set.kind.push(label);
        self.set.label.push(label);
        self.set.angular_speed.push(0.0);
        self.set.spin.push(crate::math::Vec3::zeros());
        self.set.id.push(id);
        self.next_id += 1;
        id
    }

    /// Both sets measured against `frame` with this step's screen maps (`foam::metrics`); the
    /// second is None outside comparison mode.
    pub fn measure(
        &self,
        exec: &Exec,
        frame: &WaterFrame,
        camera: Option<&Camera>,
        axis: &MetricsAxis,
    ) -> (FoamMetrics, Option<FoamMetrics>) {
        let m = |s: &FoamSet| {
            metrics::measure_with(Some(exec), s, frame, camera, self.maps.as_ref(), axis)
        };
        (m(&self.set), self.baseline.as_ref().map(m))
    }

    /// Runs the foam for the water frame of the step just taken.
    /// `l` is the angular momentum carried with each water particle (Eq. 12).
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        exec: &Exec,
        frame: &WaterFrame,
        l: &mut [crate::math::Vec3],
        camera: Option<&Camera>,
        p: &FoamParams,
        seed: u64,
        dt: f32,
    ) {
        let ms = |t: Instant| t.elapsed().as_secs_f32() * 1e3;
        let mut st = FoamStats::default();
        let mut tm = FoamTimings::default();
        let t0 = Instant::now();
        // Both sets in the water grid's cell order (the queries below then walk the water in
        // order instead of at random: 2x at 150^3).
        self.set
            .sort_by_cell(exec, frame.cell_size, frame.domain_min, frame.domain_max);
        if let Some(b) = self.baseline.as_mut() {
            b.sort_by_cell(exec, frame.cell_size, frame.domain_min, frame.domain_max);
        }
        tm.sort_ms = ms(t0);
        let t0 = Instant::now();
        // Water indexed only around the foam (three cells: the kinds' count within one cell, the
        // angular sums within one support of water within one cell of foam).
        let mut near: Vec<&[crate::math::Vec3]> = vec![&self.set.x];
        if let Some(b) = &self.baseline {
            near.push(&b.x);
        }
        // Bins of one kernel support (Eq. 11, 15): a support-radius query then visits 27 bins of
        // about 5 water particles instead of 27 grid cells of 8.
        let ap = AngularParams {
            alpha: p.alpha,
            inertia_k: p.inertia_k,
            support: p.support,
            velocity_limit: p.velocity_limit,
        };
        let support = AngularStage::support(frame, &ap);
        let grid = NeighborGrid::build_near(
            exec,
            frame.positions,
            support.min(frame.cell_size),
            frame.domain_min,
            frame.domain_max,
            Some((&near, 3.0 * frame.cell_size)),
        );
        // Kinds from the water around each particle now, then each kind moves its own way.
        advect::classify(exec, &mut self.set, frame, &grid);
        advect::advect(exec, &mut self.set, frame, &grid, p, dt);
        tm.advect_ms = ms(t0);
        let angular_on = p.angular_momentum || p.compare_baseline;
        let t0 = Instant::now();
        if angular_on {
            let agrid = &grid;
            let mut foam_pts: Vec<&[crate::math::Vec3]> = vec![&self.set.x];
            if let Some(b) = &self.baseline {
                foam_pts.push(&b.x);
            }
            self.angular
                .update(exec, frame, agrid, l, &foam_pts, &ap, dt);
            let f = &mut self.set;
            let apply: Vec<Transfer> = f
                .kind
                .iter()
                .map(|&k| match k {
                    _ if !p.angular_momentum => Transfer::None,
                    SPRAY | BUBBLE => Transfer::None,
                    _ => Transfer::Surface,
                })
                .collect();
            self.angular.transfer(
                exec,
                frame,
                agrid,
                &ap,
                &f.x,
                &mut f.v,
                &mut f.spin,
                &apply,
                &mut f.angular_speed,
                dt,
            );
            for (x, d) in f.x.iter_mut().zip(&f.spin) {
                *x += d * dt;
            }
        } else {
            self.angular.omega.clear();
        }
        tm.angular_ms = ms(t0);
        let t0 = Instant::now();
        advect::finish(exec, &mut self.set, frame, p);
        // The comparison set: born with the main set, advected without the angular term.
        if p.compare_baseline {
            let b = self.baseline.get_or_insert_with(FoamSet::default);
            advect::classify(exec, b, frame, &grid);
            advect::advect(exec, b, frame, &grid, p, dt);
            advect::finish(exec, b, frame, p);
            // Its water's angular speed too (for colouring), with no velocity change.
            let none = vec![Transfer::None; b.len()];
            self.angular.transfer(
                exec,
                frame,
                &grid,
                &ap,
                &b.x,
                &mut b.v,
                &mut b.spin,
                &none,
                &mut b.angular_speed,
                dt,
            );
        } else {
            self.baseline = None;
        }
        tm.advect_ms += ms(t0);

        self.maps = None;
        if let Some(cam) = camera {
            let sp = ScreenParams {
                spacing: p.projective_spacing,
                gamma: p.gamma,
                beta: p.beta,
                curvature_iterations: p.curvature_iterations,
                curvature_length: curvature_length(frame),
                radius: frame.particle_radius,
            };
            let t0 = Instant::now();
            let mut m = screen::maps::splat(exec, frame, cam, sp.spacing, sp.radius);
            tm.maps_ms = ms(t0);
            let t0 = Instant::now();
            m.curvature = screen::curvature::curvature_flow(
                exec,
                &mut m,
                cam,
                sp.curvature_iterations,
                sp.radius,
            );
            tm.curvature_ms = ms(t0);
            let t0 = Instant::now();
            m.candidates = screen::candidates::classify(&m, &sp);
            let tris = screen::candidates::triangulate(&m, &sp);
            st.triangles = tris.len() as u32;
            tm.candidates_ms = ms(t0);
            let t0 = Instant::now();
            // At the budget a birth takes the place of the particle nearest its end: a step can
            // bring at most the whole budget.
            let max = p.max_foam_particles as usize;
            let (born, over) = spawn::spawn(exec, frame, cam, &m, &tris, p, seed, self.steps, dt);
            st.refused = u32::try_from(over).unwrap_or(u32::MAX);
            st.recycled = dissolve::make_room(&mut self.set, born.len(), max);
            if let Some(b) = self.baseline.as_mut() {
                dissolve::make_room(b, born.len(), max);
            }
            for b in born {
                let id = self.push(b.x, b.v, b.label, p.lifetime);
                if p.compare_baseline {
                    self.push_baseline(b.x, b.v, b.label, p.lifetime, id);
                }
                st.spawned += 1;
            }
            tm.spawn_ms = ms(t0);
            self.maps = Some(m);
        }
        let t0 = Instant::now();
        let (dissolved, thinned) =
            dissolve::dissolve(&mut self.set, camera, self.maps.as_ref(), p, seed, dt);
        st.dissolved = dissolved;
        st.thinned = thinned;
        if let Some(base) = self.baseline.as_mut() {
            dissolve::dissolve(base, camera, self.maps.as_ref(), p, seed, dt);
        }
        tm.dissolve_ms = ms(t0);
        st.count = self.set.len() as u32;
        for &k in &self.set.kind {
            st.by_kind[k as usize] += 1;
        }
        st.timings = tm;
        self.stats = st;
        self.steps += 1;
    }
}

fn push_into(
    s: &mut FoamSet,
    x: crate::math::Vec3,
    v: crate::math::Vec3,
    label: u32,
    life: f32,
    id: u64,
) {
    s.x.push(x);
    s.v.push(v);
    s.life.push(life);
    s.kind.push(label);
    s.label.push(label);
    s.angular_speed.push(0.0);
    s.spin.push(crate::math::Vec3::zeros());
    s.id.push(id);
}

/// Length that makes curvature dimensionless: a hundredth of the domain's largest extent, so
/// beta = 0.1 selects radii of curvature below a tenth of the domain at any size and resolution.
pub fn curvature_length(frame: &WaterFrame) -> f32 {
    (frame.domain_max - frame.domain_min).max() / 100.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorting_by_cell_orders_the_particles_and_keeps_each_whole() {
        let exec = Exec::new(2).unwrap();
        let mut f = FoamSet::default();
        for i in 0..5000u64 {
            let u = crate::math::rng::unit3(crate::math::rng::hash4(3, 0, i, 0));
            let x = Vec3::new(u[0], 0.5 * u[1], u[2]);
            f.x.push(x);
            // Every attribute derived from the position, so a particle torn apart shows.
            f.v.push(x * 2.0);
            f.life.push(x.x + 1.0);
            f.kind.push((i % 4) as u32);
            f.label.push((i % 4) as u32);
            f.angular_speed.push(x.y);
            f.spin.push(x * -1.0);
            f.id.push(1000 + i);
        }
        let before = f.clone();
        let (lo, hi, h) = (Vec3::zeros(), Vec3::new(1.0, 0.5, 1.0), 0.05);
        assert!(f.sort_by_cell(&exec, h, lo, hi));
        let grid = NeighborGrid::build(&exec, &f.x, h, lo, hi);
        let cells: Vec<usize> = f.x.iter().map(|x| grid.cell_index(x)).collect();
        assert!(cells.windows(2).all(|w| w[0] <= w[1]), "not in cell order");
        for i in 0..f.len() {
            let j = (f.id[i] - 1000) as usize;
            assert_eq!(
                (f.x[i], f.v[i], f.life[i], f.kind[i], f.label[i]),
                (
                    before.x[j],
                    before.v[j],
                    before.life[j],
                    before.kind[j],
                    before.label[j]
                )
            );
            assert_eq!(
                (f.angular_speed[i], f.spin[i]),
                (before.angular_speed[j], before.spin[j])
            );
        }
        // Stable: within a cell the earlier particle stays first.
        for i in 1..f.len() {
            if cells[i] == cells[i - 1] {
                assert!(f.id[i] > f.id[i - 1]);
            }
        }
        let sorted = f.clone();
        assert!(
            !f.sort_by_cell(&exec, h, lo, hi),
            "a sorted set is left as it is"
        );
        assert_eq!(f, sorted);
    }

    /// A label or a screen-map class that the stages cannot make is refused by the decoder
    /// (a label becomes the kind of a particle neither spray nor bubble: an unknown label would
    /// be handed to the host as an unknown kind).
    #[test]
    fn decoding_refuses_unknown_labels_and_candidate_classes() {
        let make = || {
            let mut f = FoamStage::default();
            f.push(Vec3::new(0.1, 0.2, 0.3), Vec3::zeros(), WAVE, 1.0);
            f.push(Vec3::new(0.2, 0.2, 0.3), Vec3::zeros(), SURFACE, 1.0);
            f.maps = Some(ScreenMaps {
                nx: 2,
                ny: 1,
                spacing: 1.0,
                depth: vec![1.0; 2],
                accel: vec![0.0; 2],
                owner: vec![0; 2],
                curvature: vec![0.0; 2],
                candidates: vec![0, 2],
            });
            f
        };
        let decode = |f: &FoamStage| {
            let mut e = crate::io::bin::Enc(Vec::new());
            f.encode(&mut e);
            FoamStage::decode(&mut crate::io::bin::Dec::new(&e.0)).map(|_| ())
        };
        assert!(decode(&make()).is_ok());
        let mut g = make();
        g.set.label[1] = BUBBLE;
        let e = decode(&g).unwrap_err();
        assert!(e.message.contains("label"), "{}", e.message);
        let mut g = make();
        g.maps.as_mut().unwrap().candidates[0] = 3;
        let e = decode(&g).unwrap_err();
        assert!(e.message.contains("candidate map"), "{}", e.message);
    }
}
