//! Foam stages at a large foam count: a preset at a size, N foam particles seeded in random order
//! on its water's surface, then K steps timed per stage.
//! `cargo run --release --example foam_scale -- tornado paper 2000000 6 [workers]`, or a run's
//! checkpoint as it is: `... -- DIR/checkpoint.spumeckp DT STEPS [workers]`.
use spume::math::rng::{hash4, unit3};
use spume::scene::Scene;

fn main() -> Result<(), spume::Error> {
    let a: Vec<String> = std::env::args().collect();
    let arg = |i: usize| a.get(i).map(|s| s.as_str());
    let num = |i: usize, d: f64| arg(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let preset = arg(1).unwrap_or("tornado");
    if preset.ends_with(".spumeckp") {
        // A run's checkpoint as it is: DT STEPS [workers].
        let mut sim = spume::Simulation::load(preset)?;
        if let Some(w) = arg(4).and_then(|s| s.parse().ok()) {
            sim.set_worker_count(w)?;
        }
        return time_steps(&mut sim, num(3, 6.0) as usize, num(2, 1.0 / 180.0) as f32);
    }
    let size = arg(2).unwrap_or("paper");
    let n = num(3, 1e6) as usize;
    let steps = num(4, 6.0) as usize;
    let workers: Option<u32> = arg(5).and_then(|s| s.parse().ok());
    let mut b = Scene::preset(preset)?.build_with(Some(size), workers, false)?;
    let sim = &mut b.sim;
    let (_, dt) = b.run.steps_per_frame();
    sim.step(dt)?;
    let w = sim.water();
    let top = w.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    let layer: Vec<spume::math::Vec3> = w
        .positions
        .iter()
        .filter(|p| p.y > top - 2.0 * w.cell_size)
        .copied()
        .collect();
    let r = w.particle_radius;
    let pts: Vec<[f32; 3]> = (0..n as u64)
        .map(|i| {
            let h = hash4(7, 1, i, 0);
            let p = layer[(h % layer.len() as u64) as usize];
            let u = unit3(hash4(7, 2, i, 0));
            [
                p.x + r * (u[0] - 0.5),
                p.y + r * u[1],
                p.z + r * (u[2] - 0.5),
            ]
        })
        .collect();
    for p in pts {
        sim.add_foam(p, [0.0; 3])?;
    }
    println!(
        "{preset} {size}: {} water, {} foam, {} workers",
        sim.water_count(),
        sim.foam().len(),
        sim.worker_count()
    );
    time_steps(sim, steps, dt)
}

fn time_steps(sim: &mut spume::Simulation, steps: usize, dt: f32) -> Result<(), spume::Error> {
    for i in 0..steps {
        let t = std::time::Instant::now();
        let s = *sim.step(dt)?;
        let f = s.foam.timings;
        println!(
            "step {i}: {:.0} ms; water {:.0}, sort {:.0}, advect {:.0}, angular {:.0}, maps {:.0}, spawn {:.0}, dissolve {:.0}; foam {}",
            t.elapsed().as_secs_f64() * 1e3,
            s.water.timings.total_ms,
            f.sort_ms,
            f.advect_ms,
            f.angular_ms,
            f.maps_ms,
            f.spawn_ms,
            f.dissolve_ms,
            s.foam.count
        );
    }
    Ok(())
}
