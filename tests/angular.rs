#![allow(clippy::needless_range_loop)] // index loops over several arrays at once
//! Angular momentum (the paper's Sec. 3.2): water untouched, stable at alpha = 10 and 100, and a
//! measurable effect on foam in a stirred tank.

use spume::math::{Isometry3, UnitQuaternion, Vec3};
use spume::{EmitterDesc, EmitterShape, SimDesc, Simulation};

mod common;

fn dam_break(angular: bool) -> Simulation {
    let mut d = common::desc(2, 1.0 / 32.0);
    d.foam.angular_momentum = angular;
    common::dam_break(d)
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
    // The default cap, set here so that the bound below does not move with the default.
    d.foam.velocity_limit = 10.0;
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
    sim.set_camera(common::camera(
        [0.25, 0.6, 1.1],
        [0.25, 0.15, 0.25],
        0.9,
        [320, 240],
    ));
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
        // Eq. 15's change is capped at velocity_limit (10) times the water speed where it is
        // made, but the ratio is taken against the water where the foam is after the step (plus
        // 0.1 m/s), so the cap gives no strict bound on it. The bound is empirical: measured 17
        // at alpha 10 and 37 at alpha 100 with the cap, 28 and 77 without it; 40 above the
        // baseline's worst lies between the capped and uncapped alpha 100, so a cap that stops
        // working fails here (at alpha 100).
        assert!(
            worst < base + 40.0,
            "alpha {alpha}: foam at {worst:.2} times the water speed"
        );
    }
}

#[test]
fn wave_experiment_disperses_foam_that_still_follows_the_wave() {
    // The paper's Fig. 9 (Sec. 5.1): 100 water particles moved by Eq. 17, random angular velocity
    // held fixed, 5000 foam particles on the same initial distribution, with and without Eq. 15.
    let exec = spume::par::Exec::new(2).unwrap();
    let wave = spume::validation::Wave {
        v0: 0.2,
        y0: 0.1,
        lambda0: 1.0,
        f0: 0.5,
    };
    let run = |alpha: f32| {
        spume::validation::run_wave(&exec, wave, 100, 5000, 2.0, 20.0, alpha, 200, 0.01, 9)
    };
    let (with, without) = (run(10.0), run(0.0));
    let (sw, so) = (
        *with.spread.last().unwrap(),
        *without.spread.last().unwrap(),
    );
    let (ow, oo) = (
        *with.off_wave.last().unwrap(),
        *without.off_wave.last().unwrap(),
    );
    println!("after 2 s: spread from the nearest water particle {sw:.4} m with, {so:.4} m without");
    println!(
        "           mean |y_f - wave| {ow:.4} m with, {oo:.4} m without (wave amplitude 0.1 m)"
    );
    // Clearly different dispersion: at least 20% apart.
    assert!(
        sw > 1.2 * so || sw < so / 1.2,
        "spread {sw} with vs {so} without"
    );
    // ... and the foam still follows the wave: on average within half the wave's amplitude of it.
    assert!(ow < 0.05, "foam left the wave: mean |y_f - wave| = {ow}");
}

/// One stirred tank (`seed` of the water's jitter): the foam's mean rotation along the water's
/// angular velocity over the last second, with the method and without (comparison mode).
fn stirred_tank(seed: u64) -> (f64, f64) {
    let mut d = SimDesc {
        domain_max: [0.5, 0.5, 0.5],
        cell_size: 1.0 / 32.0,
        worker_count: 2,
        seed,
        ..Default::default()
    };
    d.foam.compare_baseline = true;
    let mut sim = Simulation::new(d).unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.5, 0.25, 0.5], [0.0; 3])
        .unwrap();
    let c = Vec3::new(0.25, 0.0, 0.25);
    let paddle = sim
        .add_solid_box([-0.12, 0.05, -0.02], [0.12, 0.4, 0.02])
        .unwrap();
    sim.place_solid(paddle, Isometry3::translation(c.x, c.y, c.z))
        .unwrap();
    sim.set_camera(common::camera(
        [0.25, 1.0, 0.8],
        [0.25, 0.2, 0.25],
        0.9,
        [320, 240],
    ));
    // Vorticity-aligned motion: the foam's rotation about its water neighbours (Eq. 14's omega_pf)
    // along the direction of their angular velocity, kernel-weighted, averaged over the foam.
    let aligned = |sim: &Simulation, x: &[Vec3], v: &[Vec3], kinds: &[u32]| -> Option<f64> {
        let w = sim.water();
        let om = sim.water_angular_velocities();
        let h = 2.0 * w.particle_radius;
        let (mut s, mut n) = (0.0f64, 0usize);
        for i in 0..x.len() {
            if kinds[i] == spume::foam::SPRAY {
                continue;
            }
            let (mut a, mut ws) = (0.0f32, 0.0f32);
            for j in 0..w.len() {
                let d = x[i] - w.positions[j];
                let q2 = d.norm_squared() / (h * h);
                if q2 >= 1.0 || om[j].norm() < 1e-6 {
                    continue;
                }
                let k = (1.0 - q2).powi(3);
                let w_pf =
                    d.cross(&(v[i] - w.velocities[j])) / d.norm_squared().max((0.1 * h).powi(2));
                a += w_pf.dot(&om[j].normalize()) * k;
                ws += k;
            }
            if ws > 0.0 {
                s += (a / ws) as f64;
                n += 1;
            }
        }
        (n > 0).then(|| s / n as f64)
    };
    let omega = 4.0;
    let (mut with_sum, mut without_sum, mut frames) = (0.0f64, 0.0f64, 0usize);
    for i in 1..=120 {
        let rot = UnitQuaternion::from_axis_angle(&Vec3::y_axis(), omega * i as f32 / 60.0);
        sim.set_solid_transform(paddle, Isometry3::from_parts(c.into(), rot))
            .unwrap();
        sim.step(1.0 / 60.0).unwrap();
        if i > 60 && i % 10 == 0 {
            let f = sim.foam();
            let b = sim.baseline_foam().expect("comparison mode on");
            if let (Some(a), Some(bb)) = (
                aligned(&sim, &f.x, &f.v, &f.kind),
                aligned(&sim, &b.x, &b.v, &b.kind),
            ) {
                with_sum += a;
                without_sum += bb;
                frames += 1;
            }
        }
    }
    assert!(
        frames >= 4,
        "seed {seed}: too few frames with foam ({frames})"
    );
    (with_sum / frames as f64, without_sum / frames as f64)
}

#[test]
fn stirred_tank_foam_turns_with_the_waters_rotation() {
    // One tank's measure spreads widely with the water's seed (16 seeds: with - without has an sd
    // of 0.6 rad/s, and 3 of 16 came out lower with the method), so the claim is the mean of 12.
    let runs: Vec<(f64, f64)> = (0..12).map(stirred_tank).collect();
    let n = runs.len() as f64;
    let with = runs.iter().map(|r| r.0).sum::<f64>() / n;
    let without = runs.iter().map(|r| r.1).sum::<f64>() / n;
    println!(
        "foam rotation along the water's angular velocity, per seed (with / without): {runs:.2?}"
    );
    println!("mean of {n} seeds: {with:.3} rad/s with the method, {without:.3} without");
    // Measurably more: Eq. 15 turns the foam with the water's omega; without it the foam only follows
    // the velocity field. Demand a clear margin: 0.1 rad/s and 50% more.
    assert!(
        with > without + 0.1 && with > 1.5 * without.max(0.0),
        "with {with} vs without {without}"
    );
}

#[test]
fn comparison_sets_are_born_identical_then_differ() {
    // The paper's Fig. 15: one simulation carries two foam sets, spawned together (same ids,
    // positions and velocities at birth) and advected with and without Eq. 15.
    let mut d = common::desc(2, 1.0 / 32.0);
    d.foam.compare_baseline = true;
    let mut sim = common::dam_break(d);
    let mut seen = std::collections::HashSet::new();
    let (mut born, mut max_apart) = (0usize, 0.0f32);
    for _ in 0..60 {
        sim.step(1.0 / 120.0).unwrap();
        let (f, b) = (sim.foam(), sim.baseline_foam().expect("comparison mode on"));
        let at: std::collections::HashMap<u64, usize> =
            b.id.iter().enumerate().map(|(i, id)| (*id, i)).collect();
        for i in 0..f.len() {
            let Some(&j) = at.get(&f.id[i]) else { continue };
            if seen.insert(f.id[i]) {
                // Born this step: exactly the same state in both sets.
                assert_eq!(f.x[i], b.x[j], "born at the same place");
                assert_eq!(f.v[i], b.v[j], "born with the same velocity");
                assert_eq!(f.kind[i], b.kind[j]);
                born += 1;
            } else {
                max_apart = max_apart.max((f.x[i] - b.x[j]).norm());
            }
        }
    }
    assert!(born > 100, "foam was born ({born})");
    // Then they part: by more than a tenth of a cell (3 mm) within half a second.
    assert!(
        max_apart > 0.1 / 32.0,
        "the two sets stayed together ({max_apart} m)"
    );
    println!("{born} foam particles born in both sets; they part by up to {max_apart:.4} m");
}

/// A square tank of water turning as a rigid body at omega0 about +y, foam laid on its surface by
/// hand (no camera, so nothing is spawned), comparison mode: with the method, the foam must turn
/// with the water about the axis, at the water's own rate, and no foam may turn against it.
#[test]
fn rigid_tank_turns_the_foam_with_the_water() {
    let (l, depth, omega0) = (1.0f32, 0.15f32, 2.0f32);
    let dx = 1.0 / 32.0;
    let mut d = SimDesc {
        domain_max: [l, 0.4, l],
        cell_size: dx,
        worker_count: 2,
        ..Default::default()
    };
    d.foam.compare_baseline = true;
    let mut sim = Simulation::new(d).unwrap();
    let axis = Vec3::new(0.5 * l, 0.0, 0.5 * l);
    // Rigid rotation v = omega0 y x (x - axis), one column of cells at a time (exact to half a
    // cell; the first projection makes it divergence-free).
    let n = (l / dx).round() as usize;
    for i in 0..n {
        for k in 0..n {
            let (x0, z0) = (i as f32 * dx, k as f32 * dx);
            let r = Vec3::new(x0 + 0.5 * dx, 0.0, z0 + 0.5 * dx) - axis;
            let v = Vec3::y().cross(&r) * omega0;
            sim.add_fluid_box([x0, 0.0, z0], [x0 + dx, depth, z0 + dx], v)
                .unwrap();
        }
    }
    let dt = 1.0 / 60.0;
    for _ in 0..12 {
        sim.step(dt).unwrap();
    }
    // Foam on the surface in a ring 0.1..0.35 m from the axis, moving with the water there.
    for s in 0..600u64 {
        let u = spume::math::rng::unit3(spume::math::rng::hash4(3, s, 0, 0));
        let (rad, th) = (0.1 + 0.25 * u[0], std::f32::consts::TAU * u[1]);
        let r = Vec3::new(rad * th.cos(), 0.0, rad * th.sin());
        let x = axis + r + Vec3::new(0.0, depth, 0.0);
        sim.add_foam(x, Vec3::y().cross(&r) * omega0).unwrap();
    }
    // Angle about the axis (counter-clockwise about +y), and whether a point is in the ring.
    let angle = |x: &Vec3| (-(x.z - axis.z)).atan2(x.x - axis.x);
    let in_ring = |x: &Vec3| {
        let r = ((x.x - axis.x).powi(2) + (x.z - axis.z).powi(2)).sqrt();
        (0.1..0.35).contains(&r)
    };
    let snapshot = |f: &spume::foam::FoamSet| -> std::collections::HashMap<u64, f32> {
        (0..f.len())
            .filter(|&i| f.kind[i] != spume::foam::SPRAY && in_ring(&f.x[i]))
            .map(|i| (f.id[i], angle(&f.x[i])))
            .collect()
    };
    // Each 10 steps (1/6 s, a third of a radian): the angle every foam particle turned, as a rate.
    let window = 10;
    let turned = |before: &std::collections::HashMap<u64, f32>, f: &spume::foam::FoamSet| {
        let mut rates = Vec::new();
        for (id, a1) in snapshot(f) {
            if let Some(a0) = before.get(&id) {
                let mut da = a1 - a0;
                if da > std::f32::consts::PI {
                    da -= std::f32::consts::TAU;
                } else if da < -std::f32::consts::PI {
                    da += std::f32::consts::TAU;
                }
                rates.push(da / (window as f32 * dt));
            }
        }
        rates
    };
    let (mut with, mut base) = (Vec::new(), Vec::new());
    let mut water = Vec::new();
    for _ in 0..6 {
        let b0 = snapshot(&sim.foam().clone());
        let c0 = snapshot(sim.baseline_foam().expect("comparison mode"));
        let wf = sim.water();
        let w0: Vec<(u64, f32)> = (0..wf.len())
            .filter(|&i| in_ring(&wf.positions[i]) && wf.positions[i].y > depth - 2.0 * dx)
            .map(|i| (wf.ids[i], angle(&wf.positions[i])))
            .collect();
        let w0: std::collections::HashMap<u64, f32> = w0.into_iter().collect();
        for _ in 0..window {
            sim.step(dt).unwrap();
        }
        with.extend(turned(&b0, sim.foam()));
        base.extend(turned(&c0, sim.baseline_foam().unwrap()));
        // The water near the surface in the same ring, by id.
        let wf = sim.water();
        for i in 0..wf.len() {
            if let Some(a0) = w0.get(&wf.ids[i]) {
                let mut da = angle(&wf.positions[i]) - a0;
                if da > std::f32::consts::PI {
                    da -= std::f32::consts::TAU;
                } else if da < -std::f32::consts::PI {
                    da += std::f32::consts::TAU;
                }
                water.push(da / (window as f32 * dt));
            }
        }
    }
    let mean = |v: &[f32]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len().max(1) as f64;
    let against = |v: &[f32]| v.iter().filter(|&&x| x < 0.0).count();
    let (mw, mb, mwater) = (mean(&with), mean(&base), mean(&water));
    println!(
        "turning rate about the axis: foam {mw:.3} rad/s with the method, {mb:.3} without, surface water {mwater:.3}; turning against: {} of {} with, {} of {} without, {} of {} water",
        against(&with), with.len(), against(&base), base.len(), against(&water), water.len()
    );
    assert!(
        with.len() > 6 * 300,
        "too little foam left on the surface: {}",
        with.len()
    );
    // The water keeps most of its rotation over the second (FLIP, square walls): at least 0.8 omega0.
    assert!(mwater > 0.8 * omega0 as f64, "water {mwater}");
    // With the water, at its rate: within 15% (the foam samples the surface, the water the top two
    // cells), as the baseline that only follows the velocity field does.
    assert!(
        (mw / mwater - 1.0).abs() < 0.15,
        "with {mw} vs water {mwater}"
    );
    assert!(
        (mb / mwater - 1.0).abs() < 0.15,
        "baseline {mb} vs water {mwater}"
    );
    // Never against it: no more of the foam turns the other way than of the baseline's, foam that
    // only follows the velocity field (a few percent of both do, near the walls' secondary flows;
    // one point of slack for sampling).
    let frac = |v: &[f32]| against(v) as f64 / v.len().max(1) as f64;
    assert!(
        frac(&with) <= frac(&base) + 0.01,
        "{} of {} turning against with the method, {} of {} without",
        against(&with),
        with.len(),
        against(&base),
        base.len()
    );
}
