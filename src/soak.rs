//! The soak run (`spume soak`): a small scene with a turning paddle, an emitter, a kill box and a
//! camera, stepped many times while resident memory and particle counts are watched.

use crate::error::Result;
use crate::math::camera::{look_at, Camera};
use crate::math::{Isometry3, Vec3};
use crate::sim::{SolidId, StepStats};
use crate::{EmitterDesc, EmitterShape, SimDesc, Simulation};

/// Time step of the soak (s).
pub const DT: f32 = 1.0 / 60.0;
/// Allowed growth of memory: the live heap from the warm-up mark to the end (a leak), resident
/// memory over the second half after warm-up (still growing); resident memory from the warm-up
/// mark when the heap is not counted. Resident memory from the warm-up mark also moves with the
/// allocator: 8.8 -> 9.3 MB (+5.6%) from step 2000 to 20 000 at 2 workers, flat from step 6000,
/// while the live heap went 2186 -> 2174 KB.
pub const RSS_GROWTH: f64 = 0.05;
/// Allowed growth of the largest particle counts from the first to the second half after
/// warm-up (10% and 50 particles).
pub const COUNT_GROWTH: (f64, u32) = (0.10, 50);

/// The soak scene: a 1 x 0.5 x 0.5 m tank (cell 1/16 m) with 0.2 m of water, a paddle turning
/// at 2 rad/s in the middle, an emitter pouring in at one end and a kill box over the other end
/// above 0.2 m (an overflow), seen by a 160 x 120 camera.
pub struct SoakScene {
    pub sim: Simulation,
    paddle: SolidId,
    step: u64,
}

impl SoakScene {
    pub fn new(workers: u32) -> Result<SoakScene> {
        let mut sim = Simulation::new(SimDesc {
            domain_max: [1.0, 0.5, 0.5],
            cell_size: 1.0 / 16.0,
            worker_count: workers,
            seed: 5,
            ..Default::default()
        })?;
        sim.add_fluid_box([0.0, 0.0, 0.0], [1.0, 0.2, 0.5], [0.0, 0.0, 0.0])?;
        let paddle = sim.add_solid_box([-0.15, 0.0, -0.03], [0.15, 0.3, 0.03])?;
        sim.place_solid(paddle, Self::paddle_at(0.0))?;
        sim.add_emitter(EmitterDesc {
            shape: EmitterShape::Sphere { radius: 0.06 },
            transform: Isometry3::translation(0.12, 0.4, 0.25),
            velocity: Vec3::new(0.8, -0.5, 0.0),
            rate: 0.004,
            ..Default::default()
        })?;
        sim.add_kill_box([0.85, 0.2, 0.0], [1.0, 0.5, 0.5])?;
        let cam = look_at(
            [0.5, 0.7, 1.5].into(),
            [0.5, 0.1, 0.25].into(),
            Vec3::y(),
            50f32.to_radians(),
            0.05,
            10.0,
            [160, 120],
        )
        .and_then(Camera::new)?;
        sim.set_camera(cam);
        Ok(SoakScene {
            sim,
            paddle,
            step: 0,
        })
    }

    fn paddle_at(t: f32) -> Isometry3<f32> {
        Isometry3::new([0.5, 0.0, 0.25].into(), [0.0, 2.0 * t, 0.0].into())
    }

    /// One step of `DT`, the paddle swept to where it is at the step's end.
    pub fn step(&mut self) -> Result<StepStats> {
        let t = (self.step + 1) as f32 * DT;
        self.sim
            .set_solid_transform(self.paddle, Self::paddle_at(t))?;
        let st = *self.sim.step(DT)?;
        self.step += 1;
        Ok(st)
    }
}

/// Smallest and largest of a count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Range {
    pub min: u32,
    pub max: u32,
}

impl Range {
    fn new() -> Range {
        Range {
            min: u32::MAX,
            max: 0,
        }
    }
    fn add(&mut self, v: u32) {
        self.min = self.min.min(v);
        self.max = self.max.max(v);
    }
}

/// What a soak run saw.
#[derive(Clone, Debug, PartialEq)]
pub struct SoakReport {
    pub steps: u64,
    /// The step after which the baseline memory is read (min(2000, steps / 2)).
    pub warmup: u64,
    /// Resident memory (MB) after the warm-up step, halfway from it to the end, and at the end.
    pub rss_warm_mb: f64,
    pub rss_mid_mb: f64,
    pub rss_end_mb: f64,
    /// Live heap (MB) after the warm-up step and at the end; NaN where the program's allocator
    /// does not count it (`spume::ffi::heap::CountingAlloc`, installed by the `spume` binary).
    pub heap_warm_mb: f64,
    pub heap_end_mb: f64,
    /// Counts over the whole run, and over the halves after warm-up.
    pub water: Range,
    pub foam: Range,
    pub water_halves: [Range; 2],
    pub foam_halves: [Range; 2],
    /// Particles not created because a budget was reached (water and foam), or removed to make
    /// room for foam births at the foam budget.
    pub refused: u64,
    /// Steps that returned an error, with the first message.
    pub errors: u64,
    pub first_error: Option<String>,
    pub seconds: f64,
}

impl SoakReport {
    /// Relative growth of resident memory from the warm-up mark to the end.
    pub fn rss_growth(&self) -> f64 {
        self.rss_end_mb / self.rss_warm_mb - 1.0
    }

    /// The step halfway from the warm-up mark to the end (the halves of counts and of RSS).
    pub fn mid(&self) -> u64 {
        self.warmup + (self.steps - self.warmup) / 2
    }

    /// Relative growth of resident memory over the second half after warm-up.
    pub fn rss_late_growth(&self) -> f64 {
        self.rss_end_mb / self.rss_mid_mb - 1.0
    }

    /// Relative growth of the live heap from the warm-up mark to the end (NaN: not counted).
    pub fn heap_growth(&self) -> f64 {
        self.heap_end_mb / self.heap_warm_mb - 1.0
    }

    /// Why the run fails, if it does: memory growth, counts still growing or hitting a budget,
    /// errors.
    pub fn failures(&self) -> Vec<String> {
        let mut f = Vec::new();
        // What grew, from which step, its two figures (MB) and their precision; None: within.
        let check = |what: &str, from: u64, a: f64, b: f64, prec: usize| {
            let g = b / a - 1.0;
            (g.is_nan() || g > RSS_GROWTH).then(|| {
                format!(
                    "{what} {:.1}% from step {from} to the end ({a:.prec$} -> {b:.prec$} MB; at most {:.0}%)",
                    100.0 * g,
                    100.0 * RSS_GROWTH
                )
            })
        };
        let counted = !(self.heap_warm_mb.is_nan() && self.heap_end_mb.is_nan());
        f.extend(if counted {
            check(
                "the live heap grew",
                self.warmup,
                self.heap_warm_mb,
                self.heap_end_mb,
                3,
            )
            .map(|m| m + ": a leak")
        } else {
            check(
                "resident memory grew",
                self.warmup,
                self.rss_warm_mb,
                self.rss_end_mb,
                1,
            )
        });
        f.extend(check(
            "resident memory is still growing:",
            self.mid(),
            self.rss_mid_mb,
            self.rss_end_mb,
            1,
        ));
        for (name, h) in [("water", self.water_halves), ("foam", self.foam_halves)] {
            let cap = (h[0].max as f64 * (1.0 + COUNT_GROWTH.0)) as u32 + COUNT_GROWTH.1;
            if h[1].max > cap {
                f.push(format!(
                    "the {name} count is still growing: at most {} in the first half after warm-up, {} in the second (at most {cap})",
                    h[0].max, h[1].max
                ));
            }
        }
        if self.refused > 0 {
            f.push(format!(
                "{} particles were refused or recycled at a budget (max_water_particles or max_foam_particles): the counts are not bounded by the scene",
                self.refused
            ));
        }
        if self.errors > 0 {
            f.push(format!(
                "{} steps failed; the first: {}",
                self.errors,
                self.first_error.as_deref().unwrap_or("")
            ));
        }
        f
    }
}

/// The live heap (MB), NaN where it is not counted.
fn heap_mb() -> f64 {
    crate::ffi::heap::live_bytes().map_or(f64::NAN, |b| b as f64 / (1024.0 * 1024.0))
}

/// Runs the soak for `steps` steps; `progress` is called after every step.
pub fn run(
    steps: u64,
    workers: u32,
    mut progress: impl FnMut(u64, &StepStats),
) -> Result<SoakReport> {
    let t0 = std::time::Instant::now();
    let mut scene = SoakScene::new(workers)?;
    let warmup = steps.min(2000).min(steps / 2).max(1);
    let mut r = SoakReport {
        steps,
        warmup,
        rss_warm_mb: f64::NAN,
        rss_mid_mb: f64::NAN,
        rss_end_mb: f64::NAN,
        heap_warm_mb: f64::NAN,
        heap_end_mb: f64::NAN,
        water: Range::new(),
        foam: Range::new(),
        water_halves: [Range::new(); 2],
        foam_halves: [Range::new(); 2],
        refused: 0,
        errors: 0,
        first_error: None,
        seconds: 0.0,
    };
    let mid = r.mid();
    for i in 1..=steps {
        match scene.step() {
            Ok(st) => {
                let (w, f) = (st.water.particles, st.foam.count);
                r.water.add(w);
                r.foam.add(f);
                if i > warmup {
                    let h = (i > mid) as usize;
                    r.water_halves[h].add(w);
                    r.foam_halves[h].add(f);
                }
                r.refused += (st.water.refused + st.foam.refused + st.foam.recycled) as u64;
                progress(i, &st);
            }
            Err(e) => {
                r.errors += 1;
                r.first_error.get_or_insert(e.message);
                // The step was undone: go on with the next (the paddle moves on).
                scene.step += 1;
            }
        }
        if i == warmup {
            r.rss_warm_mb = crate::stats::rss_mb();
            r.heap_warm_mb = heap_mb();
        }
        if i == mid {
            r.rss_mid_mb = crate::stats::rss_mb();
        }
    }
    r.rss_end_mb = crate::stats::rss_mb();
    r.heap_end_mb = heap_mb();
    r.seconds = t0.elapsed().as_secs_f64();
    Ok(r)
}
