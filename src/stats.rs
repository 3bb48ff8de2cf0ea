//! Step statistics for benchmarks and the `spume` command: per-stage medians, peak memory.

use crate::sim::StepStats;

/// Median of a list (NaN when empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// A stage's name and its milliseconds in one step.
pub type Stage = (&'static str, fn(&StepStats) -> f32);

/// The stages of one step, in the order they run (indented: parts of the water step).
pub const STAGES: [Stage; 17] = [
    ("water step", |s| s.water.timings.total_ms),
    ("  sort", |s| s.water.timings.sort_ms),
    ("  transfer (P2G)", |s| s.water.timings.p2g_ms),
    ("  pressure", |s| s.water.timings.pressure_ms),
    ("  extrapolation", |s| s.water.timings.extrapolate_ms),
    ("  advection (G2P+RK2)", |s| s.water.timings.advect_ms),
    ("  solids", |s| s.water.timings.solids_ms),
    ("  sources/reseed/sep.", |s| s.water.timings.sources_ms),
    ("foam: maps (Eq. 1-5)", |s| s.foam.timings.maps_ms),
    ("foam: curvature (Eq. 9)", |s| s.foam.timings.curvature_ms),
    ("foam: candidates", |s| s.foam.timings.candidates_ms),
    ("foam: spawn", |s| s.foam.timings.spawn_ms),
    ("foam: sort by cell", |s| s.foam.timings.sort_ms),
    ("foam: advection", |s| s.foam.timings.advect_ms),
    ("foam: dissolution", |s| s.foam.timings.dissolve_ms),
    ("angular (Eq. 11-15)", |s| s.foam.timings.angular_ms),
    ("numerical guard", |s| s.guard_ms),
];

/// The stages' names in `spume bench --json`, in the order of `STAGES`.
pub const STAGE_KEYS: [&str; 17] = [
    "water_step",
    "sort",
    "p2g",
    "pressure",
    "extrapolation",
    "advection",
    "solids",
    "sources",
    "foam_maps",
    "foam_curvature",
    "foam_candidates",
    "foam_spawn",
    "foam_sort",
    "foam_advection",
    "foam_dissolution",
    "angular",
    "guard",
];

/// Median milliseconds of every stage over `steps`.
pub fn stage_medians(steps: &[StepStats]) -> Vec<(&'static str, f64)> {
    STAGES
        .iter()
        .map(|(name, f)| (*name, median(steps.iter().map(|s| f(s) as f64).collect())))
        .collect()
}

/// Peak resident memory of this process (MB), from /proc (NaN where unavailable).
pub fn peak_rss_mb() -> f64 {
    proc_status_mb("VmHWM:")
}

/// Resident memory of this process now (MB), from /proc (NaN where unavailable).
pub fn rss_mb() -> f64 {
    proc_status_mb("VmRSS:")
}

fn proc_status_mb(key: &str) -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with(key))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}
