//! A dam break: a water column collapses in a box; prints per-step stats.
//!
//! `cargo run --release --example dam_break -- [steps] [cells_per_metre]`

use spume::{SimDesc, Simulation};

fn main() -> Result<(), spume::Error> {
    let args: Vec<String> = std::env::args().collect();
    let steps: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100);
    let res: f32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(32.0);
    let mut sim = Simulation::new(SimDesc {
        domain_min: [0.0, 0.0, 0.0],
        domain_max: [2.0, 1.0, 1.0],
        cell_size: 1.0 / res,
        ..Default::default()
    })?;
    let n = sim.add_fluid_box([0.0, 0.0, 0.0], [0.5, 0.75, 1.0], [0.0, 0.0, 0.0])?;
    println!(
        "dam break: grid {:?}, {} particles, {} workers",
        sim.resolution(),
        n,
        sim.worker_count()
    );
    println!("step  time(s)  particles  substeps  cfl   p_iters  residual  max_speed  ms");
    for _ in 0..steps {
        let s = *sim.step(0.005)?;
        let w = s.water;
        println!(
            "{:4}  {:6.3}  {:9}  {:8}  {:4.2}  {:7}  {:8.1e}  {:9.3}  {:.1}",
            s.step,
            s.time,
            w.particles,
            w.substeps,
            w.cfl,
            w.pressure_iterations,
            w.pressure_residual,
            w.max_speed,
            w.timings.total_ms
        );
    }
    Ok(())
}
