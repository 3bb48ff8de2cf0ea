//! DB128: the dam break the peers are timed on (../shared/reference/peer_benchmarks.md).
//! Domain 2 x 1 x 1 m, cell 1/64 m (128 x 64 x 64), water x in [0, 0.5], y in [0, 0.75], z in [0, 1],
//! 8 particles per cell, dt = 0.005 s, 60 steps. Prints medians over steps 5-59 per stage.
//!
//! `cargo bench --bench db128 [-- --steps N --workers N --cells-per-metre N]`

use spume::math::camera::{look_at, Camera};
use spume::math::Vec3;
use spume::{SimDesc, Simulation};
use std::time::Instant;

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<f64>().ok())
            })
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() -> Result<(), spume::Error> {
    let steps = arg("--steps", 60.0) as usize;
    let foam = arg("--foam", 1.0) != 0.0;
    let workers = arg("--workers", 2.0) as u32;
    let res = arg("--cells-per-metre", 64.0) as f32;
    let mut sim = Simulation::new(SimDesc {
        domain_min: [0.0, 0.0, 0.0],
        domain_max: [2.0, 1.0, 1.0],
        cell_size: 1.0 / res,
        worker_count: workers,
        ..Default::default()
    })?;
    if foam {
        // An 800 x 600 camera in front of the tank, seeing all of it.
        let cam = look_at(
            Vec3::new(1.0, 1.1, 3.4),
            Vec3::new(1.0, 0.3, 0.5),
            Vec3::y(),
            0.8,
            0.1,
            20.0,
            [800, 600],
        )?;
        sim.set_camera(Camera::new(cam)?);
    }
    let t = Instant::now();
    let n = sim.add_fluid_box([0.0, 0.0, 0.0], [0.5, 0.75, 1.0], [0.0; 3])?;
    println!(
        "DB128: grid {:?}, {} particles, {} workers, seeding {:.2} s",
        sim.resolution(),
        n,
        sim.worker_count(),
        t.elapsed().as_secs_f64()
    );
    let mut rows = Vec::new();
    for _ in 0..steps {
        let t = Instant::now();
        let st = *sim.step(0.005)?;
        rows.push((t.elapsed().as_secs_f64(), st));
    }
    let timed: Vec<_> = rows.iter().skip(5).take(55).collect();
    let med =
        |f: &dyn Fn(&spume::StepStats) -> f64| median(timed.iter().map(|(_, s)| f(s)).collect());
    let wall = median(timed.iter().map(|(t, _)| *t).collect());
    let last = rows.last().map(|r| r.1).unwrap_or_default();
    println!("median s/step          {wall:.4}");
    type Stage = (&'static str, fn(&spume::StepStats) -> f32);
    let stages: [Stage; 15] = [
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
        ("foam: advection", |s| s.foam.timings.advect_ms),
        ("foam: dissolution", |s| s.foam.timings.dissolve_ms),
        ("angular (Eq. 11-15)", |s| s.foam.timings.angular_ms),
    ];
    for (name, f) in stages {
        println!("{name:<24}{:.4}", med(&|s| f(s) as f64 / 1e3));
    }
    println!(
        "pressure iterations     median {:.0}",
        med(&|s| s.water.pressure_iterations as f64)
    );
    println!(
        "substeps                median {:.0}",
        med(&|s| s.water.substeps as f64)
    );
    println!(
        "foam particles at end   {} (camera {})",
        last.foam.count,
        if foam { "800 x 600" } else { "off" }
    );
    println!("particles at the end   {}", last.water.particles);
    println!("peak RSS               {:.0} MB", peak_rss_mb());
    Ok(())
}
