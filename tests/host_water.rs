//! Host-fed water (`WaterSource::Host`): spume's own FLIP runs, and each step its particles are
//! handed to a second simulation that has no FLIP, as an engine would hand over its own water.
//! The foam found on the same water must match.

use spume::math::Vec3;
use spume::scene::Scene;
use spume::{ErrorKind, SimDesc, Simulation, WaterInput, WaterSource};

/// `preset` at 32^3 (a 320 x 240 camera), built as a scene file would build it.
fn own_water(preset: &str) -> (Simulation, u32, f32) {
    let base = Scene::preset(preset).unwrap();
    let text = format!(
        "{}\n[size.host_test]\nresolution = 32\nviewport = [320, 240]\n",
        base.source()
    );
    let scene = Scene::parse(&text, preset, None).unwrap();
    let built = scene.build_with(Some("host_test"), Some(2), false).unwrap();
    let (steps, dt) = built.run.steps_per_frame();
    (built.sim, steps, dt)
}

/// A host-water twin of `own`: same description and camera, no water of its own.
fn host_twin(own: &Simulation) -> Simulation {
    let mut sim = Simulation::new(SimDesc {
        water_source: WaterSource::Host,
        ..own.desc().clone()
    })
    .unwrap();
    sim.set_camera(*own.camera().unwrap());
    sim
}

/// Hands `own`'s water to `host`.
fn feed(own: &Simulation, host: &mut Simulation, with_ids: bool) {
    let w = own.water();
    let x: Vec<[f32; 3]> = w.positions.iter().map(|p| (*p).into()).collect();
    let v: Vec<[f32; 3]> = w.velocities.iter().map(|p| (*p).into()).collect();
    let input = WaterInput {
        positions: &x,
        velocities: &v,
        ids: with_ids.then_some(w.ids),
        ..Default::default()
    };
    host.set_water_particles(&input).unwrap();
}

/// Screen tiles (8 x 6) of the foam born since `seen` (foam ids only grow).
fn newborn_tiles(sim: &Simulation, seen: u64, tiles: &mut [f64; 48]) -> u64 {
    let cam = sim.camera().unwrap();
    let [w, h] = cam.viewport();
    let f = sim.foam();
    let mut top = seen;
    for (x, &id) in f.x.iter().zip(&f.id) {
        top = top.max(id + 1);
        if id < seen {
            continue;
        }
        if let Some(s) = cam.project(x) {
            let tx = ((s.x / w as f32 * 8.0) as i64).clamp(0, 7) as usize;
            let ty = ((s.y / h as f32 * 6.0) as i64).clamp(0, 5) as usize;
            tiles[ty * 8 + tx] += 1.0;
        }
    }
    top
}

struct Twin {
    own_mean: f64,
    host_mean: f64,
    /// Histogram intersection of the newborns' screen tiles, in [0, 1].
    overlap: f64,
}

fn run_twin(preset: &str, frames: u32, with_ids: bool) -> Twin {
    let (mut own, steps, dt) = own_water(preset);
    let mut host = host_twin(&own);
    let (mut own_sum, mut host_sum, mut samples) = (0.0, 0.0, 0.0);
    let (mut own_tiles, mut host_tiles) = ([0.0f64; 48], [0.0f64; 48]);
    let (mut own_seen, mut host_seen) = (0, 0);
    for frame in 0..frames {
        for _ in 0..steps {
            own.step(dt).unwrap();
            feed(&own, &mut host, with_ids);
            host.step(dt).unwrap();
        }
        own_seen = newborn_tiles(&own, own_seen, &mut own_tiles);
        host_seen = newborn_tiles(&host, host_seen, &mut host_tiles);
        if frame >= frames / 2 {
            own_sum += own.foam().len() as f64;
            host_sum += host.foam().len() as f64;
            samples += 1.0;
        }
    }
    let (a, b) = (
        own_tiles.iter().sum::<f64>(),
        host_tiles.iter().sum::<f64>(),
    );
    let overlap = own_tiles
        .iter()
        .zip(&host_tiles)
        .map(|(p, q)| (p / a.max(1.0)).min(q / b.max(1.0)))
        .sum();
    let t = Twin {
        own_mean: own_sum / samples,
        host_mean: host_sum / samples,
        overlap,
    };
    println!(
        "{preset} ids={with_ids}: own {:.0}, host {:.0} foam (mean over the second half), newborn tiles overlap {:.2}",
        t.own_mean, t.host_mean, t.overlap
    );
    t
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.max(b)
}

// Tolerances: the host's grid is a P2G of the particles, not the FLIP's projected field, and new
// particles get other internal ids (other random draws at birth), so counts agree statistically,
// not exactly: 10% is the bound with ids. Without ids v(t) comes from the last field at the
// particle's back-traced position and L is not carried: the 25%. The newborns' screen
// histograms must overlap by 80% (the same crests foam).

/// Runs the twin and checks the mean counts within `count_tol` and the newborns' overlap above
/// `overlap_min`.
fn check_twin(preset: &str, with_ids: bool, count_tol: f64, overlap_min: f64) {
    let t = run_twin(preset, 24, with_ids);
    assert!(
        t.own_mean > 50.0,
        "too little foam to compare: {}",
        t.own_mean
    );
    let r = rel(t.own_mean, t.host_mean);
    assert!(r < count_tol, "counts {} vs {}", t.own_mean, t.host_mean);
    assert!(t.overlap > overlap_min, "overlap {}", t.overlap);
}

#[test]
fn dam_break_foam_on_host_water_matches_own_water() {
    check_twin("dam-break", true, 0.10, 0.8);
}

#[test]
fn rotating_emitter_foam_on_host_water_matches_own_water() {
    check_twin("rotating-emitter", true, 0.10, 0.8);
}

#[test]
fn without_ids_there_is_still_foam() {
    check_twin("dam-break", false, 0.25, 0.7);
}

fn host_sim() -> Simulation {
    Simulation::new(SimDesc {
        domain_max: [1.0, 0.5, 0.5],
        cell_size: 1.0 / 16.0,
        worker_count: 1,
        water_source: WaterSource::Host,
        max_water_particles: 4,
        ..Default::default()
    })
    .unwrap()
}

#[test]
fn bad_host_water_is_rejected_and_changes_nothing() {
    let mut sim = host_sim();
    let e = sim.step(0.01).unwrap_err();
    assert!(e.message.contains("no water yet"), "{}", e.message);
    let x = [[0.1, 0.1, 0.1], [0.2, 0.1, 0.1], [0.3, 0.1, 0.1]];
    let v = [[0.0; 3]; 3];
    let ids = [7u64, 8, 9];
    let good = WaterInput {
        positions: &x,
        velocities: &v,
        ids: Some(&ids),
        ..Default::default()
    };
    sim.set_water_particles(&good).unwrap();
    sim.step(0.01).unwrap();
    let before: Vec<Vec3> = sim.water().positions.to_vec();

    let mut nan = x;
    nan[1][2] = f32::NAN;
    let e = sim
        .set_water_particles(&WaterInput {
            positions: &nan,
            ..good
        })
        .unwrap_err();
    assert!(e.message.contains("water particle 1"), "{}", e.message);
    let mut out = x;
    out[2][0] = 1.5;
    let e = sim
        .set_water_particles(&WaterInput {
            positions: &out,
            ..good
        })
        .unwrap_err();
    assert!(
        e.message.contains("water particle 2") && e.message.contains("outside the domain"),
        "{}",
        e.message
    );
    let dup = [7u64, 8, 7];
    let e = sim
        .set_water_particles(&WaterInput {
            ids: Some(&dup),
            ..good
        })
        .unwrap_err();
    assert!(e.message.contains("water particle 2"), "{}", e.message);
    let five = [[0.1f32; 3]; 5];
    let e = sim
        .set_water_particles(&WaterInput {
            positions: &five,
            velocities: &five,
            ids: None,
            ..good
        })
        .unwrap_err();
    assert_eq!(e.kind, ErrorKind::CapacityExceeded);
    // None of these replaced the water: a step now holds the last good water still.
    sim.step(0.01).unwrap();
    assert_eq!(sim.water().positions, &before[..]);

    let e = sim.add_fluid_box([0.0; 3], [0.5; 3], [0.0; 3]).unwrap_err();
    assert!(e.message.contains("from the host"), "{}", e.message);
    assert!(sim.add_solid_box([0.0; 3], [0.1; 3]).is_err());

    let mut own = Simulation::new(SimDesc {
        cell_size: 1.0 / 8.0,
        worker_count: 1,
        ..Default::default()
    })
    .unwrap();
    let e = own.set_water_particles(&good).unwrap_err();
    assert!(e.message.contains("runs its own water"), "{}", e.message);
}

/// With ids, v(t) is the same particle's last velocity: a particle whose velocity changes by
/// dv over dt has acceleration |dv|/dt, whatever order the host lists its particles in.
#[test]
fn ids_follow_particles_across_reordering() {
    let mut sim = host_sim();
    let x = [[0.1, 0.2, 0.2], [0.5, 0.2, 0.2], [0.8, 0.2, 0.2]];
    let v0 = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
    sim.set_water_particles(&WaterInput {
        positions: &x,
        velocities: &v0,
        ids: Some(&[1, 2, 3]),
        ..Default::default()
    })
    .unwrap();
    sim.step(0.01).unwrap();
    // Reversed order; each velocity grows by (0.1, 0, 0).
    let xr = [x[2], x[1], x[0]];
    let vr = [[0.1, 2.0, 0.0], [1.1, 0.0, 0.0], [0.1, 0.0, 0.0]];
    sim.set_water_particles(&WaterInput {
        positions: &xr,
        velocities: &vr,
        ids: Some(&[3, 2, 1]),
        ..Default::default()
    })
    .unwrap();
    sim.step(0.01).unwrap();
    let w = sim.water();
    for a in w.accelerations {
        // |dv| / dt = 0.1 / 0.01 = 10 m/s^2 for each (f32 rounding only).
        assert!((a - 10.0).abs() < 1e-3, "acceleration {a}");
    }
}
