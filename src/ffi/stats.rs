//! What a simulation is (SpumeSimInfo) and what its last step did (SpumeStats).

use super::status::*;
use super::versioned::{versioned, write_versioned, Versioned};
use super::{finish, req, req_mut, with_sim, SpumeSim};

/// What a simulation is, after create: the grid the desc gave (the domain rounded up to whole
/// cells) and the size of a water particle. Set struct_size = sizeof(SpumeSimInfo) first.
#[repr(C)]
#[derive(Clone, Copy, Default)]
pub struct SpumeSimInfo {
    /// sizeof(SpumeSimInfo) as the caller compiled it (SPUME_SIM_INFO_INIT).
    pub struct_size: usize,
    /// Cells along x, y, z.
    pub resolution: [u32; 3],
    /// Lower corner of the domain (m).
    pub domain_min: [f32; 3],
    /// Upper corner after rounding up to whole cells (m).
    pub domain_max: [f32; 3],
    /// Grid cell size (m).
    pub cell_size: f32,
    /// Radius (m) and mass (kg) of one water particle.
    pub particle_radius: f32,
    /// Mass of one water particle (kg).
    pub particle_mass: f32,
    /// Worker threads in use (1 = the caller's thread only).
    pub worker_count: u32,
}

/// What the last step did. Set struct_size = sizeof(SpumeStats) (SPUME_STATS_INIT) before
/// spume_sim_get_stats.
#[repr(C)]
#[derive(Clone, Copy, Default)]
pub struct SpumeStats {
    /// sizeof(SpumeStats) as the caller compiled it (SPUME_STATS_INIT).
    pub struct_size: usize,
    /// Steps taken so far.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Water particles after the step.
    pub water_count: u32,
    /// Foam particles after the step.
    pub foam_count: u32,
    /// Foam particles born in the last step.
    pub foam_spawned: u32,
    /// Foam particles dissolved in the last step.
    pub foam_dissolved: u32,
    /// Substeps the step took.
    pub substeps: u32,
    /// Largest CFL number a substep ran at.
    pub cfl: f32,
    /// 1 when max_substeps was not enough for max_cfl.
    pub cfl_limited: u32,
    /// PCG iterations, summed over substeps.
    pub pressure_iterations: u32,
    /// Worst final relative residual of the pressure solves.
    pub pressure_residual: f64,
    /// 1 when every pressure solve reached pressure_tolerance.
    pub pressure_converged: u32,
    /// Water particles emitted, killed, added and removed by reseeding in the last step.
    pub water_emitted: u32,
    /// Water removed by kill regions.
    pub water_killed: u32,
    /// Water added by reseeding.
    pub water_reseeded: u32,
    /// Water removed by thinning over-full cells.
    pub water_thinned: u32,
    /// Water particles not created because max_water_particles was reached.
    pub water_refused: u32,
    /// Largest water speed (m/s).
    pub max_speed: f32,
    /// Milliseconds of the last step, in all (water and foam) and per stage.
    pub ms_total: f32,
    /// Counting sort of the water by cell.
    pub ms_sort: f32,
    /// Particle-to-grid transfer.
    pub ms_transfer: f32,
    /// Forces, level set, pressure solve.
    pub ms_pressure: f32,
    /// Velocity extrapolation.
    pub ms_extrapolate: f32,
    /// Grid-to-particle transfer and advection.
    pub ms_advect: f32,
    /// Solid geometry on the grid.
    pub ms_solids: f32,
    /// Emitters, kill regions, reseeding, separation.
    pub ms_sources: f32,
    /// Foam stages: screen maps (Eq. 1-5), curvature flow (Eq. 9), candidates and marching squares
    /// (Eq. 6, 10), spawning (Eq. 7-8), advection, dissolution.
    pub ms_maps: f32,
    /// Curvature flow (Eq. 9).
    pub ms_curvature: f32,
    /// Candidates and marching squares (Eq. 6, 10).
    pub ms_candidates: f32,
    /// Spawning (Eq. 7-8).
    pub ms_spawn: f32,
    /// Foam advection per kind (with the reordering of the foam by cell before it).
    pub ms_foam_advect: f32,
    /// Dissolution.
    pub ms_dissolve: f32,
    /// Foam spawns refused because one step asked for more than max_foam_particles (at the
    /// budget births replace older foam: foam_recycled).
    pub foam_refused: u32,
    /// Foam particles of each SPUME_FOAM_KIND_* after the step.
    pub foam_by_kind: [u32; 4],
    /// The water's share of ms_total, and the angular stage's (Eq. 11-15).
    pub ms_water: f32,
    /// The angular stage (Eq. 11-15).
    pub ms_angular: f32,
    /// 1 when the last step measured the foam (desc.metrics = 1); then the foam_* measures below
    /// are set, else they are 0. A measure that is undefined is NaN (test with isnan): the
    /// Clark-Evans ratio without a camera or with fewer than 2 visible particles over water, the
    /// slip without water-carried foam, the spread without foam, the sector ratio with no foam
    /// near the axis; the sector ratio is +inf when some sector is empty and another is not.
    pub metrics_valid: u32,
    /// Foam that is not a bubble and is inside the camera's view.
    pub foam_visible: u32,
    /// Clark-Evans ratio of the visible foam over water in screen space (pixels): mean
    /// nearest-neighbour distance / (0.5 / sqrt(N / A)), A the screen area the water covers.
    /// 1 = random, < 1 clumped, 2 = square lattice.
    pub foam_clark_evans_r: f32,
    /// RMS speed of wave, surface and bubble foam relative to the water's velocity field (m/s).
    pub foam_slip_rms: f32,
    /// RMS distance of the foam from its centroid (m).
    pub foam_spread: f32,
    /// max / min of foam_sectors.
    pub foam_sector_ratio: f32,
    /// Non-bubble foam within a quarter of the domain's smaller horizontal extent of the vertical
    /// line through the domain's centre, in 8 sectors of 45 degrees counter-clockwise from +x
    /// (seen from above, gravity along -y).
    pub foam_sectors: [u32; 8],
    /// 1 when the comparison set was measured too (metrics and compare_baseline); then the
    /// baseline_* fields are set like the foam_* ones, else they are 0.
    pub baseline_metrics_valid: u32,
    /// Particles of the comparison set.
    pub baseline_count: u32,
    /// Comparison-set particles of each SPUME_FOAM_KIND_*.
    pub baseline_by_kind: [u32; 4],
    /// As foam_visible, for the comparison set.
    pub baseline_visible: u32,
    /// As foam_clark_evans_r, for the comparison set.
    pub baseline_clark_evans_r: f32,
    /// As foam_slip_rms, for the comparison set.
    pub baseline_slip_rms: f32,
    /// As foam_spread, for the comparison set.
    pub baseline_spread: f32,
    /// As foam_sector_ratio, for the comparison set.
    pub baseline_sector_ratio: f32,
    /// As foam_sectors, for the comparison set.
    pub baseline_sectors: [u32; 8],
    /// Foam removed to make room for births at max_foam_particles: those with the least
    /// lifespan left, oldest first (not counted in foam_dissolved).
    pub foam_recycled: u32,
}

versioned!(SpumeStats, SpumeStats::default();
    struct_size, step, time, water_count, foam_count, foam_spawned, foam_dissolved, substeps, cfl,
    cfl_limited, pressure_iterations, pressure_residual, pressure_converged, water_emitted,
    water_killed, water_reseeded, water_thinned, water_refused, max_speed, ms_total, ms_sort,
    ms_transfer, ms_pressure, ms_extrapolate, ms_advect, ms_solids, ms_sources, ms_maps,
    ms_curvature, ms_candidates, ms_spawn, ms_foam_advect, ms_dissolve, foam_refused, foam_by_kind,
    ms_water, ms_angular, metrics_valid, foam_visible, foam_clark_evans_r, foam_slip_rms,
    foam_spread, foam_sector_ratio, foam_sectors, baseline_metrics_valid, baseline_count,
    baseline_by_kind, baseline_visible, baseline_clark_evans_r, baseline_slip_rms, baseline_spread,
    baseline_sector_ratio, baseline_sectors, foam_recycled);
versioned!(SpumeSimInfo, SpumeSimInfo::default();
    struct_size, resolution, domain_min, domain_max, cell_size, particle_radius, particle_mass,
    worker_count);

/// Fills out with what the simulation is (see SpumeSimInfo). out->struct_size must be set.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_get_info(
    sim: *const SpumeSim,
    out: *mut SpumeSimInfo,
) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let size = *req(out as *const usize, "out")?;
        let w = s.sim.water();
        let v = SpumeSimInfo {
            struct_size: size,
            resolution: s.sim.resolution().map(|v| v as u32),
            domain_min: s.sim.desc().domain_min,
            domain_max: s.sim.domain_max(),
            cell_size: w.cell_size,
            particle_radius: w.particle_radius,
            particle_mass: w.particle_mass,
            worker_count: s.sim.worker_count() as u32,
        };
        write_versioned(out, &v, "info")
    });
    finish(sim, r)
}

/// Statistics of the last step. out->struct_size must be set (SPUME_STATS_INIT).
#[no_mangle]
pub unsafe extern "C" fn spume_sim_get_stats(
    sim: *const SpumeSim,
    out: *mut SpumeStats,
) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let size = *req(out as *const usize, "out")?;
        let st = s.sim.stats();
        let w = &st.water;
        let t = &w.timings;
        let mut v = SpumeStats {
            struct_size: size,
            step: st.step,
            time: st.time,
            water_count: s.sim.water_count() as u32,
            foam_count: st.foam.count,
            foam_spawned: st.foam.spawned,
            foam_dissolved: st.foam.dissolved + st.foam.thinned,
            substeps: w.substeps,
            cfl: w.cfl,
            cfl_limited: w.cfl_limited as u32,
            pressure_iterations: w.pressure_iterations,
            pressure_residual: w.pressure_residual,
            pressure_converged: w.pressure_converged as u32,
            water_emitted: w.emitted,
            water_killed: w.killed,
            water_reseeded: w.reseed_added,
            water_thinned: w.reseed_removed,
            water_refused: w.refused,
            max_speed: w.max_speed,
            ms_total: st.total_ms,
            ms_sort: t.sort_ms,
            ms_transfer: t.p2g_ms,
            ms_pressure: t.pressure_ms,
            ms_extrapolate: t.extrapolate_ms,
            ms_advect: t.advect_ms,
            ms_solids: t.solids_ms,
            ms_sources: t.sources_ms,
            ms_maps: st.foam.timings.maps_ms,
            ms_curvature: st.foam.timings.curvature_ms,
            ms_candidates: st.foam.timings.candidates_ms,
            ms_spawn: st.foam.timings.spawn_ms,
            ms_foam_advect: st.foam.timings.advect_ms + st.foam.timings.sort_ms,
            ms_dissolve: st.foam.timings.dissolve_ms,
            foam_refused: st.foam.refused,
            foam_recycled: st.foam.recycled,
            foam_by_kind: st.foam.by_kind,
            ms_water: t.total_ms,
            ms_angular: st.foam.timings.angular_ms,
            ..Default::default()
        };
        if let Some(m) = &st.foam.metrics {
            v.metrics_valid = 1;
            v.foam_visible = m.visible;
            v.foam_clark_evans_r = m.clark_evans_r;
            v.foam_slip_rms = m.slip_rms;
            v.foam_spread = m.spread;
            v.foam_sector_ratio = m.sector_ratio;
            v.foam_sectors = m.sectors;
        }
        if let Some(m) = &st.foam.baseline_metrics {
            v.baseline_metrics_valid = 1;
            v.baseline_count = m.count;
            v.baseline_by_kind = m.by_kind;
            v.baseline_visible = m.visible;
            v.baseline_clark_evans_r = m.clark_evans_r;
            v.baseline_slip_rms = m.slip_rms;
            v.baseline_spread = m.spread;
            v.baseline_sector_ratio = m.sector_ratio;
            v.baseline_sectors = m.sectors;
        }
        write_versioned(out, &v, "stats")
    });
    finish(sim, r)
}

/// A hash of everything the simulation is: every water and foam particle attribute, the grid
/// velocity, the screen maps, the solids, emitters, kill regions, force fields, camera and gravity,
/// time and step count (not the timings of SpumeStats, nor the buffers' generation). A refused
/// call (any status but SPUME_OK) leaves it unchanged; the same calls give the same hash on every
/// run and for any worker_count, and a checkpoint loaded (spume_sim_load) has the hash of the
/// simulation saved. For tests and determinism checks: it may change between library versions.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_state_hash(
    sim: *const SpumeSim,
    out_hash: *mut u64,
) -> SpumeStatus {
    let r = with_sim(sim, |s| {
        let o = req_mut(out_hash, "out_hash")?;
        *o = s.sim.state_hash();
        Ok(())
    });
    finish(sim, r)
}
