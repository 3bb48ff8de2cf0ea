//! Scene pieces against physics: free fall, CFL substepping, emitters and kill regions, the vortex
//! field, APIC at rest.

use spume::math::{Isometry3, Vec3};
use spume::{EmitterDesc, EmitterShape, ForceField, SimDesc, Simulation, Transfer, Vortex};

fn desc(max: [f32; 3]) -> SimDesc {
    SimDesc {
        domain_max: max,
        cell_size: 1.0 / 32.0,
        worker_count: 2,
        ..Default::default()
    }
}

#[test]
fn free_fall_has_gravity_acceleration_and_no_other_force() {
    let mut sim = Simulation::new(desc([0.5, 1.0, 0.5])).unwrap();
    sim.add_fluid_box([0.2, 0.7, 0.2], [0.3, 0.8, 0.3], [0.0; 3])
        .unwrap();
    let dt = 0.01;
    for _ in 0..4 {
        sim.step(dt).unwrap();
    }
    // Velocities by id before the last step (a step may reorder the particles).
    let before: std::collections::HashMap<u64, Vec3> = {
        let w = sim.water();
        w.ids
            .iter()
            .copied()
            .zip(w.velocities.iter().copied())
            .collect()
    };
    sim.step(dt).unwrap();
    let w = sim.water();
    let g = 9.81f32;
    for i in 0..w.len() {
        // A free blob: pressure is zero at the free surface all round, so the only force is gravity.
        // 2% of m g allows the solver's 1e-6 residual and float rounding many times over.
        let f = w.forces[i].norm() / (w.particle_mass * g);
        assert!(f < 0.02, "particle {i}: non-gravitational force {f} m g");
        assert!(
            (w.accelerations[i] - g).abs() < 0.02 * g,
            "acceleration {}",
            w.accelerations[i]
        );
        // v(t+dt) - v(t) over the last step is g dt.
        let dv = w.velocities[i] - before[&w.ids[i]]; // no births in a free blob's step
        assert!((dv.y + g * dt).abs() < 0.02 * g * dt, "dv {dv:?}");
    }
}

/// Water an emitter makes during a step moved at the emitter's velocity since the step began
/// (v(t) = its emission velocity), so a jet in free space feels no force: an emitted particle
/// counted as at rest before would have a force of m v / dt (120 m/s^2 a kilogram here).
#[test]
fn water_born_during_a_step_has_no_force_from_its_birth() {
    let mut d = desc([1.0, 0.5, 0.5]);
    d.gravity = [0.0; 3];
    let mut sim = Simulation::new(d).unwrap();
    let speed = 2.0f32;
    sim.add_emitter(EmitterDesc {
        shape: EmitterShape::Sphere { radius: 0.06 },
        transform: Isometry3::translation(0.3, 0.25, 0.25),
        velocity: Vec3::new(speed, 0.0, 0.0),
        rate: 0.05,
        enabled: true,
    })
    .unwrap();
    let dt = 1.0 / 60.0;
    let st = sim.step(dt).unwrap().water;
    assert!(st.emitted > 100, "{} emitted", st.emitted);
    let w = sim.water();
    // A uniformly moving blob has no divergence: the pressure barely acts. A tenth of m v / dt
    // leaves room for the blob's edge and the solver's tolerance.
    let worst = w.forces.iter().map(|f| f.norm()).fold(0.0f32, f32::max) / w.particle_mass;
    assert!(worst < 0.1 * speed / dt, "largest force {worst} N/kg");
}

#[test]
fn substeps_follow_the_cfl_number_up_to_the_limit() {
    let mut d = desc([1.0, 0.5, 0.5]);
    d.gravity = [0.0; 3];
    d.max_cfl = 1.0;
    let mut sim = Simulation::new(d.clone()).unwrap();
    sim.add_fluid_box([0.1, 0.1, 0.1], [0.3, 0.3, 0.3], [5.0, 0.0, 0.0])
        .unwrap();
    // 5 m/s * 0.02 s / (1/32 m) = CFL 3.2 -> 4 substeps at CFL 0.8
    let st = sim.step(0.02).unwrap().water;
    assert_eq!(st.substeps, 4);
    assert!(!st.cfl_limited);
    assert!((st.cfl - 0.8).abs() < 0.01, "cfl {}", st.cfl);

    d.max_substeps = 2;
    let mut sim = Simulation::new(d).unwrap();
    sim.add_fluid_box([0.1, 0.1, 0.1], [0.3, 0.3, 0.3], [5.0, 0.0, 0.0])
        .unwrap();
    let st = sim.step(0.02).unwrap().water;
    assert_eq!(st.substeps, 2);
    assert!(st.cfl_limited);
    assert!((st.cfl - 1.6).abs() < 0.01, "ran at cfl {}", st.cfl);
}

#[test]
fn emitters_deliver_their_rate_and_kill_regions_remove_water() {
    let mut d = desc([1.0, 1.0, 0.5]);
    d.gravity = [0.0; 3];
    let mut sim = Simulation::new(d).unwrap();
    let rate = 0.002; // m^3/s
    let e = sim
        .add_emitter(EmitterDesc {
            shape: EmitterShape::Sphere { radius: 0.05 },
            transform: Isometry3::translation(0.3, 0.5, 0.25),
            velocity: Vec3::new(1.0, 0.0, 0.0),
            rate,
            enabled: true,
        })
        .unwrap();
    let kill = sim.add_kill_box([0.8, 0.0, 0.0], [1.0, 1.0, 0.5]).unwrap();
    let dt = 0.01;
    let mut emitted = 0u64;
    let mut killed = 0u64;
    for _ in 0..50 {
        let st = sim.step(dt).unwrap().water;
        emitted += st.emitted as u64;
        killed += st.killed as u64;
        for p in sim.water().positions {
            assert!(p.x < 0.8, "a particle stayed in the kill region");
        }
    }
    let pv = (1.0f64 / 32.0).powi(3) / 8.0;
    let want = rate as f64 * 0.5 / pv;
    // Exact up to one particle of carried fraction.
    assert!(
        (emitted as f64 - want).abs() <= 1.0,
        "emitted {emitted}, rate gives {want}"
    );
    assert!(
        killed > 0,
        "water moving at 1 m/s for 0.5 s reached the kill region"
    );
    assert_eq!(sim.water_count() as u64, emitted - killed);
    // Off means off.
    sim.set_emitter_enabled(e, false).unwrap();
    assert_eq!(sim.step(dt).unwrap().water.emitted, 0);
    sim.remove_kill_region(kill).unwrap();
    assert!(sim.remove_kill_region(kill).is_err());
}

#[test]
fn vortex_spins_the_water_its_way() {
    let spin = |swirl: f32| -> f32 {
        let mut sim = Simulation::new(desc([0.5, 0.5, 0.5])).unwrap();
        sim.add_fluid_box([0.0, 0.0, 0.0], [0.5, 0.25, 0.5], [0.0; 3])
            .unwrap();
        sim.add_force_field(ForceField::Vortex(Vortex {
            center: Vec3::new(0.25, 0.0, 0.25),
            axis: Vec3::y(),
            radius: 0.15,
            swirl,
            inward: 0.0,
            lift: 0.0,
            ramp_start: 0.0,
            ramp_duration: 0.5,
        }))
        .unwrap();
        for _ in 0..60 {
            sim.step(1.0 / 60.0).unwrap();
        }
        // Mean angular momentum per unit mass about the axis: sum of (r x v)_y / n.
        let w = sim.water();
        let c = Vec3::new(0.25, 0.0, 0.25);
        let l: f32 = w
            .positions
            .iter()
            .zip(w.velocities)
            .map(|(x, v)| (x - c).cross(v).y)
            .sum();
        l / w.len() as f32
    };
    let (ccw, cw) = (spin(2.0), spin(-2.0));
    println!("mean r x v about the axis: swirl +2 -> {ccw}, swirl -2 -> {cw}");
    // Counter-clockwise about +y is positive (r x v)_y. The field pushes for 1 s with a ramp, so the
    // core (radius 0.15 m) reaches tenths of m/s; demand a clear 1e-3 m^2/s either way.
    assert!(ccw > 1e-3 && cw < -1e-3);
}

#[test]
fn apic_tank_stays_at_rest() {
    let mut d = desc([0.5, 0.5, 0.5]);
    d.transfer = Transfer::Apic;
    let mut sim = Simulation::new(d).unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.5, 0.25, 0.5], [0.0; 3])
        .unwrap();
    let mut speed = 0.0;
    for _ in 0..60 {
        speed = sim.step(1.0 / 60.0).unwrap().water.max_speed;
    }
    // Same threshold as the FLIP tank: 1% of sqrt(g H).
    assert!(
        speed < 0.01 * (9.81f32 * 0.25).sqrt(),
        "APIC tank moves at {speed} m/s"
    );
}
