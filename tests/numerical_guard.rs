//! The numerical guard: a step that blows up (a huge force field, a teleporting solid) is refused
//! with `ErrorKind::Numerical`, the state is bit-identical to before the call, and the simulation
//! stays usable (a smaller dt, or placing the solid, then works).

use spume::math::camera::{look_at, Camera};
use spume::math::{Isometry3, Vec3};
use spume::{
    Attractor, EmitterDesc, EmitterShape, ErrorKind, ForceField, SimDesc, Simulation, SPEED_BOUND,
};

/// A small dam break with a solid, an emitter and a camera (so foam and angular momentum run).
fn scene() -> Simulation {
    let mut sim = Simulation::new(SimDesc {
        domain_max: [1.0, 0.5, 0.5],
        cell_size: 1.0 / 32.0,
        worker_count: 2,
        seed: 3,
        ..Default::default()
    })
    .unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.35, 0.35, 0.5], [0.0, 0.0, 0.0])
        .unwrap();
    sim.add_solid_sphere([0.7, 0.08, 0.25], 0.08).unwrap();
    sim.add_emitter(EmitterDesc {
        shape: EmitterShape::Sphere { radius: 0.04 },
        transform: Isometry3::translation(0.8, 0.4, 0.25),
        velocity: Vec3::new(-1.0, 0.0, 0.0),
        rate: 0.005,
        ..Default::default()
    })
    .unwrap();
    let cam = look_at(
        [0.5, 0.6, 1.6].into(),
        [0.5, 0.15, 0.25].into(),
        Vec3::y(),
        50f32.to_radians(),
        0.05,
        10.0,
        [160, 120],
    )
    .and_then(Camera::new)
    .unwrap();
    sim.set_camera(cam);
    sim
}

type Snapshot = (
    u64,
    Vec<[u32; 3]>,
    Vec<[u32; 3]>,
    Vec<u64>,
    Vec<[u32; 3]>,
    u64,
    u64,
);

fn snapshot(sim: &Simulation) -> Snapshot {
    let bits = |v: &[Vec3]| -> Vec<[u32; 3]> {
        v.iter()
            .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
            .collect()
    };
    let w = sim.water();
    (
        sim.state_hash(),
        bits(w.positions),
        bits(w.velocities),
        w.ids.to_vec(),
        bits(&sim.foam().x),
        sim.stats().step,
        sim.time().to_bits(),
    )
}

#[test]
fn huge_force_field_is_refused_undone_and_a_smaller_dt_works() {
    let mut sim = scene();
    let mut twin = scene();
    for _ in 0..20 {
        sim.step(1.0 / 60.0).unwrap();
        twin.step(1.0 / 60.0).unwrap();
    }
    assert!(!sim.foam().is_empty(), "the scene should have foam by now");
    let field = ForceField::Attractor(Attractor {
        center: Vec3::new(0.5, 0.1, 0.25),
        strength: 1e6,
        radius: 2.0,
    });
    sim.add_force_field(field).unwrap();
    twin.add_force_field(field).unwrap();
    let before = snapshot(&sim);
    let stats_before = *sim.stats();
    let e = sim.step(1.0 / 60.0).unwrap_err();
    println!("{}", e.message);
    assert_eq!(e.kind, ErrorKind::Numerical);
    for want in [
        "water particle",
        "speed",
        "m/s",
        "cell (",
        "id ",
        "undone",
        "smaller dt",
    ] {
        assert!(
            e.message.contains(want),
            "message lacks `{want}`: {}",
            e.message
        );
    }
    assert!(
        snapshot(&sim) == before,
        "the refused step changed the state"
    );
    assert_eq!(*sim.stats(), stats_before);
    // Refused again, still unchanged (the undo buffers are reused).
    assert_eq!(sim.step(1.0 / 60.0).unwrap_err().kind, ErrorKind::Numerical);
    assert!(snapshot(&sim) == before);
    // A smaller dt works, and gives what a twin that never tried the big step gives.
    let dt = 1e-4;
    for _ in 0..3 {
        sim.step(dt).unwrap();
        twin.step(dt).unwrap();
    }
    assert_eq!(sim.state_hash(), twin.state_hash());
    assert!(snapshot(&sim) == snapshot(&twin));
    // With the guard off the big step is taken, blow-up and all.
    sim.set_numerical_guard(false);
    let st = sim.step(1.0 / 60.0).unwrap();
    assert!(st.water.max_speed > SPEED_BOUND / 32.0 * 60.0);
    assert_eq!(st.guard_ms, 0.0);
}

#[test]
fn teleporting_solid_is_refused_and_placing_it_works() {
    // 256 cells along x: the solid jumps 224 cells in one step, twice the bound of 100.
    let mut sim = Simulation::new(SimDesc {
        domain_max: [8.0, 0.5, 0.25],
        cell_size: 1.0 / 32.0,
        worker_count: 2,
        ..Default::default()
    })
    .unwrap();
    sim.add_fluid_box([6.5, 0.0, 0.0], [8.0, 0.3, 0.25], [0.0, 0.0, 0.0])
        .unwrap();
    let paddle = sim
        .add_solid_box([-0.1, 0.0, -0.2], [0.1, 0.25, 0.2])
        .unwrap();
    let start = Isometry3::translation(0.2, 0.0, 0.125);
    let jump = Isometry3::translation(7.2, 0.0, 0.125);
    sim.place_solid(paddle, start).unwrap();
    for _ in 0..5 {
        sim.step(1.0 / 60.0).unwrap();
    }
    sim.set_solid_transform(paddle, jump).unwrap();
    let before = snapshot(&sim);
    let e = sim.step(1.0 / 60.0).unwrap_err();
    println!("{}", e.message);
    assert_eq!(e.kind, ErrorKind::Numerical);
    assert!(e.message.contains("speed") && e.message.contains("place_solid"));
    assert!(
        snapshot(&sim) == before,
        "the refused step changed the state"
    );
    assert_eq!(sim.solid_transform(paddle).unwrap(), jump);
    // Put there without sweeping: the step works.
    sim.place_solid(paddle, jump).unwrap();
    for _ in 0..5 {
        let st = sim.step(1.0 / 60.0).unwrap();
        assert!(st.water.max_speed < SPEED_BOUND * (1.0 / 32.0) * 60.0);
    }
}

#[test]
fn normal_scenes_are_never_refused() {
    // The bound leaves room at game time steps, even with the jets where this dam break hits the
    // sphere (15-50 m/s from a 3 m/s front; at dt = 1/30 they reach 85 cells per step).
    for dt in [1.0 / 120.0, 1.0 / 60.0] {
        let mut sim = scene();
        let mut worst = 0.0f32;
        for _ in 0..(1.0 / dt) as usize {
            let st = sim.step(dt).unwrap();
            worst = worst.max(st.water.max_speed * dt / (1.0 / 32.0));
        }
        println!("dt {dt:.4}: fastest water {worst:.1} cells per step (bound {SPEED_BOUND})");
        assert!(worst < SPEED_BOUND / 2.0);
    }
}

/// The guard keeps a finite state finite; it does not mend one that blew up while it was off
/// (a fuzz case: water at -3.4e38 m/s stepped unguarded). Turned back on, it refuses every step
/// from that state, unchanged, rather than hand the NaN on as a good step.
#[test]
fn a_state_that_blew_up_unguarded_is_refused_once_the_guard_is_back() {
    let mut sim = Simulation::new(SimDesc {
        domain_max: [0.5, 0.25, 0.25],
        cell_size: 1.0 / 16.0,
        ..Default::default()
    })
    .unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.25, 0.2, 0.25], [0.0, 0.0, -f32::MAX])
        .unwrap();
    sim.set_numerical_guard(false);
    sim.step(1.0 / 120.0).unwrap();
    let blown = |s: &Simulation| s.water().velocities.iter().any(|v| !v.x.is_finite());
    assert!(blown(&sim), "the unguarded step should have made NaN");
    sim.set_numerical_guard(true);
    let before = snapshot(&sim);
    for _ in 0..2 {
        let e = sim.step(1.0 / 120.0).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Numerical, "{}", e.message);
        assert!(
            snapshot(&sim) == before,
            "the refused step changed the state"
        );
    }
}
