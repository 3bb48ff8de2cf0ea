//! Divergence after projection, determinism across worker counts, and rejected input.

use spume::math::{Isometry3, UnitQuaternion, Vec3};
use spume::{
    EmitterDesc, EmitterShape, ErrorKind, ForceField, MatrixLayout, SimDesc, Simulation, Vortex,
};

fn dam_break(workers: u32) -> Simulation {
    let mut sim = Simulation::new(SimDesc {
        domain_max: [1.0, 0.5, 0.25],
        cell_size: 1.0 / 32.0,
        worker_count: workers,
        seed: 7,
        ..Default::default()
    })
    .unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.3, 0.4, 0.25], [0.0, 0.0, 0.0])
        .unwrap();
    sim
}

#[test]
fn projection_leaves_no_divergence() {
    let mut sim = dam_break(2);
    let id = sim
        .add_solid_box([0.55, 0.0, 0.05], [0.65, 0.12, 0.2])
        .unwrap();
    let mut worst = 0.0f64;
    for i in 0..120 {
        let rot = UnitQuaternion::from_axis_angle(&Vec3::y_axis(), 0.01 * i as f32);
        let pivot = Vec3::new(0.6, 0.0, 0.125);
        let t = Isometry3::from_parts((pivot - rot * pivot).into(), rot);
        sim.set_solid_transform(id, t).unwrap();
        let st = sim.step(1.0 / 120.0).unwrap().water;
        assert!(
            st.pressure_converged,
            "step {i}: PCG did not converge ({:e})",
            st.pressure_residual
        );
        worst = worst.max(st.divergence);
    }
    println!("worst max|div u| dx / max|u| = {worst:e}");
    // Issue threshold; the solve's 1e-6 relative residual puts it near 1e-7.
    assert!(worst < 1e-4, "relative divergence {worst:e}");
}

fn snapshot(sim: &Simulation) -> (Vec<[u32; 3]>, Vec<[u32; 3]>, Vec<u64>) {
    let w = sim.water();
    let bits = |v: &[Vec3]| {
        v.iter()
            .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
            .collect()
    };
    (bits(w.positions), bits(w.velocities), w.ids.to_vec())
}

fn busy_scene(workers: u32) -> Simulation {
    let mut sim = dam_break(workers);
    sim.add_solid_sphere([0.7, 0.1, 0.125], 0.08).unwrap();
    sim.add_emitter(EmitterDesc {
        shape: EmitterShape::Cylinder {
            radius: 0.04,
            half_height: 0.02,
        },
        transform: Isometry3::translation(0.8, 0.4, 0.125),
        velocity: Vec3::new(-1.0, -0.5, 0.0),
        rate: 0.002,
        enabled: true,
    })
    .unwrap();
    sim.add_force_field(ForceField::Vortex(Vortex {
        center: Vec3::new(0.5, 0.0, 0.125),
        radius: 0.2,
        swirl: 3.0,
        ..Default::default()
    }))
    .unwrap();
    sim
}

#[test]
fn one_and_two_workers_give_identical_particles() {
    let mut a = busy_scene(1);
    let mut b = busy_scene(2);
    assert_eq!(a.worker_count(), 1);
    assert_eq!(b.worker_count(), 2);
    for _ in 0..50 {
        a.step(1.0 / 100.0).unwrap();
        b.step(1.0 / 100.0).unwrap();
    }
    let (sa, sb) = (snapshot(&a), snapshot(&b));
    assert!(a.stats().water.emitted > 0 || a.water_count() > 0);
    assert_eq!(sa.2, sb.2, "ids differ");
    assert!(sa.0 == sb.0, "positions differ");
    assert!(sa.1 == sb.1, "velocities differ");
}

#[test]
fn bad_input_is_rejected_and_changes_nothing() {
    let mut sim = busy_scene(2);
    let mut twin = busy_scene(2);
    for _ in 0..5 {
        sim.step(0.01).unwrap();
        twin.step(0.01).unwrap();
    }
    let before = snapshot(&sim);
    let t0 = sim.time();
    let expect = |r: spume::Result<()>, kind: ErrorKind, words: &str| {
        let e = r.expect_err("bad input was accepted");
        assert_eq!(e.kind, kind, "{e}");
        assert!(
            e.message.contains(words),
            "message '{}' should mention '{words}'",
            e.message
        );
    };
    let step = |sim: &mut Simulation, dt: f32| sim.step(dt).map(|_| ());
    expect(
        step(&mut sim, f32::NAN),
        ErrorKind::InvalidArgument,
        "finite",
    );
    expect(
        step(&mut sim, f32::INFINITY),
        ErrorKind::InvalidArgument,
        "finite",
    );
    expect(step(&mut sim, 0.0), ErrorKind::InvalidArgument, "> 0");
    expect(step(&mut sim, -0.01), ErrorKind::InvalidArgument, "> 0");
    expect(step(&mut sim, 1.0), ErrorKind::InvalidArgument, "max_dt");
    expect(
        sim.add_fluid_box([0.5, 0.0, 0.0], [0.2, 0.3, 0.2], [0.0; 3])
            .map(|_| ()),
        ErrorKind::InvalidArgument,
        "inverted",
    );
    expect(
        sim.add_solid_box([0.0, 0.3, 0.0], [0.1, 0.2, 0.1])
            .map(|_| ()),
        ErrorKind::InvalidArgument,
        "inverted",
    );
    expect(
        sim.add_fluid_box([0.0, 0.0, 0.0], [0.2, f32::NAN, 0.2], [0.0; 3])
            .map(|_| ()),
        ErrorKind::InvalidArgument,
        "finite",
    );
    // A degenerate mesh (all triangles collinear) and an open mesh (a tetrahedron missing a face).
    let tet = [
        [0.1, 0.1, 0.1],
        [0.3, 0.1, 0.1],
        [0.1, 0.3, 0.1],
        [0.1, 0.1, 0.2],
    ];
    let line = [
        [0.1, 0.1, 0.1],
        [0.2, 0.1, 0.1],
        [0.3, 0.1, 0.1],
        [0.4, 0.1, 0.1],
    ];
    let closed: [u32; 12] = [0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2];
    expect(
        sim.add_solid_mesh(&line, &closed).map(|_| ()),
        ErrorKind::InvalidArgument,
        "degenerate",
    );
    expect(
        sim.add_solid_mesh(&tet, &closed[..9]).map(|_| ()),
        ErrorKind::InvalidArgument,
        "open",
    );
    expect(
        sim.add_solid_mesh(&tet, &[0, 1, 9]).map(|_| ()),
        ErrorKind::InvalidArgument,
        "",
    );
    // NaN in a transform, a scaled transform, an unknown id.
    let good = sim.add_solid_mesh(&tet, &closed).unwrap();
    twin.add_solid_mesh(&tet, &closed).unwrap();
    let mut m = [0.0f32; 16];
    m[0] = 1.0;
    m[5] = 1.0;
    m[10] = 1.0;
    m[15] = 1.0;
    m[13] = f32::NAN;
    expect(
        sim.set_solid_transform_matrix(good, &m, MatrixLayout::Default),
        ErrorKind::InvalidArgument,
        "NaN",
    );
    m[13] = 0.0;
    m[0] = 3.0;
    expect(
        sim.set_solid_transform_matrix(good, &m, MatrixLayout::Default),
        ErrorKind::InvalidArgument,
        "rigid",
    );
    m[0] = 1.0;
    expect(
        sim.set_solid_transform_matrix(spume::SolidId(9999), &m, MatrixLayout::Default),
        ErrorKind::NotFound,
        "9999",
    );
    // Nothing changed: same particles, same time, and the next steps match a twin never given bad input.
    assert!(snapshot(&sim) == before);
    assert_eq!(sim.time(), t0);
    for _ in 0..5 {
        sim.step(0.01).unwrap();
        twin.step(0.01).unwrap();
    }
    assert!(
        snapshot(&sim) == snapshot(&twin),
        "a rejected call changed the simulation"
    );
}
