//! Foam kinds and dissolution against physics: ballistic spray, rising bubbles, surface foam that
//! holds its patch, lifespans that follow the water's motion.

use spume::math::Vec3;
use spume::{SimDesc, Simulation};

fn sim(max: [f32; 3], dx: f32) -> Simulation {
    Simulation::new(SimDesc {
        domain_max: max,
        cell_size: dx,
        worker_count: 2,
        ..Default::default()
    })
    .unwrap()
}

#[test]
fn spray_flies_ballistically_with_air_drag() {
    let mut s = sim([2.0, 2.0, 0.5], 1.0 / 16.0);
    let (x0, v0) = (Vec3::new(0.2, 0.5, 0.25), Vec3::new(1.0, 2.0, 0.0));
    s.add_foam(x0, v0).unwrap();
    let dt = 1.0f32 / 240.0;
    let steps = 120;
    for _ in 0..steps {
        s.step(dt).unwrap();
    }
    let f = s.foam();
    assert_eq!(
        f.kind[0],
        spume::foam::SPRAY,
        "a particle with no water around is spray"
    );
    // Linear drag k: v(t) = vt + (v0 - vt) e^(-kt), vt = g / k.
    let (k, g, t) = (
        s.desc().foam.spray_drag,
        Vec3::new(0.0, -9.81, 0.0),
        dt * steps as f32,
    );
    let vt = g / k;
    let e = (-k * t).exp();
    let want = x0 + vt * t + (v0 - vt) * ((1.0 - e) / k);
    let moved = (want - x0).norm();
    // Spray is integrated exactly for linear drag: only float rounding remains (1e-4 of the flight).
    assert!(
        (f.x[0] - want).norm() < 1e-4 * moved,
        "at {:?}, ballistic {:?}",
        f.x[0].as_slice(),
        want.as_slice()
    );
}

fn still_tank() -> Simulation {
    let mut s = sim([0.5, 0.5, 0.5], 1.0 / 32.0);
    s.add_fluid_box([0.0, 0.0, 0.0], [0.5, 0.25, 0.5], [0.0; 3])
        .unwrap();
    for _ in 0..10 {
        s.step(1.0 / 60.0).unwrap();
    }
    s
}

#[test]
fn bubbles_rise_through_still_water() {
    let mut s = still_tank();
    let x0 = Vec3::new(0.25, 0.08, 0.25);
    s.add_foam(x0, Vec3::zeros()).unwrap();
    s.step(1.0 / 60.0).unwrap();
    assert_eq!(
        s.foam().kind[0],
        spume::foam::BUBBLE,
        "deep under water a foam particle is a bubble"
    );
    for _ in 0..10 {
        s.step(1.0 / 60.0).unwrap();
    }
    let y = s.foam().x[0].y;
    // Buoyancy k_b g = 19.6 m/s^2 against drag 0.8 of the relative velocity per step: it rises
    // centimetres in 1/6 s.
    assert!(y > x0.y + 0.02, "bubble rose from {} to {y}", x0.y);
    assert!(y < 0.3, "bubble left the water");
}

#[test]
fn surface_foam_holds_its_patch_without_clumping() {
    let mut s = still_tank();
    let r0 = 0.5 * s.water().particle_radius;
    let c = Vec3::new(0.25, 0.245, 0.25);
    for i in 0..6 {
        for k in 0..6 {
            s.add_foam(
                c + Vec3::new((i as f32 - 2.5) * r0, 0.0, (k as f32 - 2.5) * r0),
                Vec3::zeros(),
            )
            .unwrap();
        }
    }
    let spread = |s: &Simulation| {
        let f = s.foam();
        let m = f.x.iter().sum::<Vec3>() / f.len() as f32;
        let r = f.x.iter().map(|x| (x - m).norm()).fold(0.0f32, f32::max);
        let mut dmin = f32::INFINITY;
        for a in 0..f.len() {
            for b in a + 1..f.len() {
                dmin = dmin.min((f.x[a] - f.x[b]).norm());
            }
        }
        (m, r, dmin)
    };
    let (m0, r_start, _) = spread(&s);
    for _ in 0..120 {
        s.step(1.0 / 60.0).unwrap();
    }
    assert_eq!(
        s.foam().len(),
        36,
        "foam on still water lives its 3 s lifespan"
    );
    let (m1, r1, dmin) = spread(&s);
    let dx = 1.0 / 32.0;
    println!(
        "patch: drift {} m, radius {} -> {}, closest pair {} (r0 {r0})",
        (m1 - m0).norm(),
        r_start,
        r1,
        dmin
    );
    // No drift: the centroid stays within half a cell. No scatter: the patch radius grows by less
    // than a cell. No clumping: no pair closer than half the rest spacing.
    assert!((m1 - m0).norm() < 0.5 * dx);
    assert!(r1 < r_start + dx);
    assert!(
        dmin > 0.5 * r0,
        "foam clumped: closest pair {dmin}, rest spacing {r0}"
    );
}

#[test]
fn foam_dissolves_on_still_water_and_lives_longer_on_moving_water() {
    let life = spume::FoamParams::default().lifetime;
    // Still water: gone within its lifespan (plus one step).
    let mut s = still_tank();
    s.add_foam([0.25, 0.245, 0.25], [0.0; 3]).unwrap();
    let dt = 1.0 / 60.0;
    let mut t = 0.0;
    while !s.foam().is_empty() && t < 2.0 * life {
        s.step(dt).unwrap();
        t += dt;
    }
    assert!(s.foam().is_empty(), "foam on still water outlived {t} s");
    assert!(
        t <= life + dt + 1e-4,
        "foam on still water lasted {t} s, lifespan {life} s"
    );

    // Moving water (a slug at 1 m/s, no gravity): alive well past the lifespan.
    let mut d = SimDesc {
        domain_max: [6.0, 0.25, 0.25],
        cell_size: 1.0 / 16.0,
        worker_count: 2,
        ..Default::default()
    };
    d.gravity = [0.0; 3];
    let mut m = Simulation::new(d).unwrap();
    m.add_fluid_box([0.1, 0.0, 0.0], [0.6, 0.25, 0.25], [1.0, 0.0, 0.0])
        .unwrap();
    m.add_foam([0.35, 0.2, 0.125], [1.0, 0.0, 0.0]).unwrap();
    let mut t = 0.0;
    while t < life + 0.5 {
        m.step(dt).unwrap();
        t += dt;
    }
    assert_eq!(
        m.foam().len(),
        1,
        "foam on water moving at 1 m/s dissolved before {t} s"
    );
}

#[test]
fn outflow_takes_the_foam_with_the_water() {
    // A kill box removes water entering it; foam there goes too, foam elsewhere stays.
    let mut s = sim([1.0, 0.5, 0.5], 1.0 / 16.0);
    s.add_kill_box([0.0, 0.0, 0.0], [0.2, 0.5, 0.5]).unwrap();
    let gone = s.add_foam([0.1, 0.3, 0.25], [0.0; 3]).unwrap();
    let kept = s.add_foam([0.6, 0.3, 0.25], [0.0; 3]).unwrap();
    s.step(1.0 / 120.0).unwrap();
    let ids = &s.foam().id;
    assert!(!ids.contains(&gone), "foam in the outflow is removed");
    assert!(ids.contains(&kept), "foam outside stays");
    assert_eq!(s.stats().foam.count as usize, s.foam().len());
    let kinds: u32 = s.stats().foam.by_kind.iter().sum();
    assert_eq!(
        kinds as usize,
        s.foam().len(),
        "by_kind counts what is left"
    );
}
