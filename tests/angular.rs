//! Angular momentum (the paper's Sec. 3.2): water untouched, stable at alpha = 10 and 100, and a
//! measurable effect on foam in a stirred tank.

use spume::math::camera::{look_at, Camera};
use spume::math::{Isometry3, UnitQuaternion, Vec3};
use spume::{EmitterDesc, EmitterShape, SimDesc, Simulation};

fn dam_break(angular: bool) -> Simulation {
    let mut d = SimDesc {
        domain_max: [1.0, 0.5, 0.25],
        cell_size: 1.0 / 32.0,
        worker_count: 2,
        ..Default::default()
    };
    d.foam.angular_momentum = angular;
    let mut sim = Simulation::new(d).unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.3, 0.4, 0.25], [0.0; 3])
        .unwrap();
    let cam = look_at(
        Vec3::new(0.5, 0.45, 1.6),
        Vec3::new(0.5, 0.15, 0.125),
        Vec3::y(),
        0.8,
        0.05,
        10.0,
        [400, 300],
    )
    .unwrap();
    sim.set_camera(Camera::new(cam).unwrap());
    sim
}

#[test]
fn the_method_never_changes_the_water() {
    let (mut on, mut off) = (dam_break(true), dam_break(false));
    for _ in 0..80 {
        on.step(1.0 / 120.0).unwrap();
        off.step(1.0 / 120.0).unwrap();
    }
    assert!(!on.foam().is_empty() && !on.water_angular_velocities().is_empty());
    let bits = |s: &Simulation| {
        let w = s.water();
        let b = |v: &[Vec3]| {
            v.iter()
                .flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
                .collect::<Vec<_>>()
        };
        (b(w.positions), b(w.velocities), w.ids.to_vec())
    };
    assert!(
        bits(&on) == bits(&off),
        "water differs with the angular term on"
    );
    // ... while the foam does differ.
    assert!(on.foam().x != off.foam().x);
}

/// Small rotating-emitter scene (the paper's Fig. 10): returns the worst ratio of a foam particle's
/// speed to the local water speed plus 0.1 m/s, and whether everything stayed finite.
fn rotating_emitter(alpha: f32, steps: usize) -> (f32, bool, usize) {
    let mut d = SimDesc {
        domain_max: [0.5, 0.5, 0.5],
        cell_size: 1.0 / 24.0,
        worker_count: 2,
        ..Default::default()
    };
    d.foam.alpha = alpha;
    let mut sim = Simulation::new(d).unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.5, 0.15, 0.5], [0.0; 3])
        .unwrap();
    let e = sim
        .add_emitter(EmitterDesc {
            shape: EmitterShape::Cylinder {
                radius: 0.03,
                half_height: 0.02,
            },
            transform: Isometry3::translation(0.25, 0.4, 0.25),
            velocity: Vec3::new(1.5, -1.0, 0.0),
            rate: 0.0015,
            enabled: true,
        })
        .unwrap();
    let cam = look_at(
        Vec3::new(0.25, 0.6, 1.1),
        Vec3::new(0.25, 0.15, 0.25),
        Vec3::y(),
        0.9,
        0.05,
        10.0,
        [320, 240],
    )
    .unwrap();
    sim.set_camera(Camera::new(cam).unwrap());
    let (mut worst, mut finite, mut most) = (0.0f32, true, 0);
    for i in 0..steps {
        let a = 4.0 * (i + 1) as f32 / 60.0;
        let t = Isometry3::from_parts(
            Vec3::new(0.25, 0.4, 0.25).into(),
            UnitQuaternion::from_axis_angle(&Vec3::y_axis(), a),
        );
        sim.set_emitter_transform(e, t).unwrap();
        sim.step(1.0 / 60.0).unwrap();
        let f = sim.foam();
        most = most.max(f.len());
        let w = sim.water();
        for k in 0..f.len() {
            finite &= f.x[k].iter().chain(f.v[k].iter()).all(|c| c.is_finite());
            finite &= f.angular_speed[k].is_finite();
            if f.kind[k] == spume::foam::SPRAY {
                continue;
            }
            let u = w.velocity_field.sample(&f.x[k]).norm();
            worst = worst.max(f.v[k].norm() / (u + 0.1));
        }
        finite &= sim
            .water_angular_velocities()
            .iter()
            .all(|o| o.iter().all(|c| c.is_finite()));
    }
    (worst, finite, most)
}

#[test]
fn stable_at_the_papers_alpha_and_at_ten_times_it() {
    let (base, _, _) = rotating_emitter(0.0, 500);
    println!(
        "alpha 0: worst |v_f| / (|u| + 0.1 m/s) = {base:.2} (bubbles rising on their buoyancy)"
    );
    for alpha in [10.0, 100.0] {
        let (worst, finite, most) = rotating_emitter(alpha, 500);
        println!("alpha {alpha}: up to {most} foam, worst |v_f| / (|u| + 0.1 m/s) = {worst:.2}");
        assert!(finite, "alpha {alpha}: NaN or infinity");
        assert!(most > 50, "alpha {alpha}: the scene made only {most} foam");
        // Eq. 15's change is capped at velocity_limit (1) times the water speed at the foam each
        // step; bubbles, whose velocity persists, keep 1 / k_d = 1.25 of it: the angular term may
        // add at most 3 water speeds to the baseline's worst, whatever alpha is.
        assert!(
            worst < base + 3.0,
            "alpha {alpha}: foam at {worst:.2} times the water speed"
        );
    }
}
