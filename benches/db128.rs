//! DB128: the dam break the peers are timed on (../shared/reference/peer_benchmarks.md), built from
//! the `db128` preset (scenes/db128.toml): domain 2 x 1 x 1 m, 128 x 64 x 64 cells, water x in
//! [0, 0.5], y in [0, 0.75], 8 particles per cell, dt = 0.005 s, an 800 x 600 camera, 60 steps.
//! Prints medians over steps 5-59 per stage.
//!
//! `cargo bench --bench db128 [-- --steps N --workers N --foam 0]`

use spume::scene::Scene;
use spume::stats::{median, peak_rss_mb, stage_medians};
use std::time::Instant;

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() -> Result<(), spume::Error> {
    let steps = (arg("--steps", 60.0) as usize).max(10);
    let foam = arg("--foam", 1.0) != 0.0;
    let workers = arg("--workers", 2.0) as u32;
    let t = Instant::now();
    let built = Scene::preset("db128")?.build_with(None, Some(workers), false)?;
    let (mut sim, dt) = (built.sim, built.run.dt);
    if !foam {
        // Without a camera no foam is found: the water alone.
        sim.clear_camera();
    }
    println!(
        "DB128: grid {:?}, {} particles, {} workers, seeding {:.2} s",
        sim.resolution(),
        sim.water_count(),
        sim.worker_count(),
        t.elapsed().as_secs_f64()
    );
    let (mut rows, mut walls) = (Vec::new(), Vec::new());
    for _ in 0..steps {
        let t = Instant::now();
        rows.push(*sim.step(dt)?);
        walls.push(t.elapsed().as_secs_f64());
    }
    let timed = &rows[5..];
    println!("median s/step          {:.4}", median(walls[5..].to_vec()));
    for (name, ms) in stage_medians(timed) {
        println!("{name:<24}{:.4}", ms / 1e3);
    }
    let med = |f: fn(&spume::StepStats) -> f64| median(timed.iter().map(f).collect());
    println!(
        "pressure iterations     median {:.0}",
        med(|s| s.water.pressure_iterations as f64)
    );
    println!(
        "substeps                median {:.0}",
        med(|s| s.water.substeps as f64)
    );
    let last = rows.last().copied().unwrap_or_default();
    println!(
        "foam particles at end   {} (camera {})",
        last.foam.count,
        if foam { "800 x 600" } else { "off" }
    );
    println!("particles at the end   {}", last.water.particles);
    let rss = peak_rss_mb();
    println!("peak RSS               {rss:.0} MB");
    // The memory goal is 64 bytes a water particle plus 16 a cell.
    println!(
        "peak RSS per particle  {:.0} bytes (goal {:.0}: 64 + 16 a cell)",
        rss * 1e6 / last.water.particles.max(1) as f64,
        64.0 + 16.0 * (sim.resolution().iter().product::<usize>() as f64)
            / last.water.particles.max(1) as f64
    );
    Ok(())
}
