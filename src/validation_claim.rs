//! The paper's Sec. 5.2 comparison on one of its scenes: a preset run in comparison mode (both foam
//! sets born identically; only Eq. 11-15 differ) and the measures of `foam::metrics` for both sets,
//! averaged over the run's last second. Used by the `paper_claim` example and the claim tests.

use crate::error::Result;
use crate::foam::metrics::FoamMetrics;
use crate::scene::Scene;

/// Means of the measures over the sampled frames.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeanMetrics {
    pub samples: u32,
    pub count: f64,
    /// Bubbles among the foam.
    pub bubble_fraction: f64,
    pub clark_evans_r: f64,
    pub slip_rms: f64,
    pub spread: f64,
    pub sector_ratio: f64,
}

impl MeanMetrics {
    fn add(&mut self, m: &FoamMetrics) {
        let n = self.samples as f64;
        let mix = |a: f64, x: f64| (a * n + x) / (n + 1.0);
        self.count = mix(self.count, m.count as f64);
        let bubbles = m.by_kind[crate::foam::BUBBLE as usize] as f64 / (m.count as f64).max(1.0);
        self.bubble_fraction = mix(self.bubble_fraction, bubbles);
        self.clark_evans_r = mix(self.clark_evans_r, m.clark_evans_r as f64);
        self.slip_rms = mix(self.slip_rms, m.slip_rms as f64);
        self.spread = mix(self.spread, m.spread as f64);
        self.sector_ratio = mix(self.sector_ratio, m.sector_ratio as f64);
        self.samples += 1;
    }
}

/// Both sets' means: (with the method, the baseline), and the water count at the end.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Comparison {
    pub with: MeanMetrics,
    pub baseline: MeanMetrics,
    pub water: usize,
}

/// Runs `preset` at `size` for `frames` frames of its own fps, in comparison mode, and averages the
/// measures over the last second of frames (every third frame).
pub fn compare(preset: &str, size: &str, frames: u32, workers: Option<u32>) -> Result<Comparison> {
    let built = Scene::load(preset)?.build_with(Some(size), workers, true)?;
    let mut sim = built.sim;
    let (steps, dt) = built.run.steps_per_frame();
    let last = (built.run.fps.round() as u32).max(1);
    let mut out = Comparison::default();
    for frame in 1..=frames {
        for _ in 0..steps {
            sim.step(dt)?;
        }
        if frame + last > frames && (frames - frame) % 3 == 0 {
            let (m, b) = sim.foam_metrics();
            out.with.add(&m);
            if let Some(b) = b {
                out.baseline.add(&b);
            }
        }
    }
    out.water = sim.water_count();
    Ok(out)
}
