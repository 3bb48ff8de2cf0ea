//! Foam from screen space (the paper's Sec. 3.1) against what a user must be able to rely on.

use spume::math::camera::{Camera, CameraDesc, ClipDepth};
use spume::math::{Matrix4, Vec3};
use spume::{MatrixLayout, Simulation};

const DX: f32 = 1.0 / 32.0;

mod common;
use common::{desc, front_camera};

fn dam_break(workers: u32, dx: f32) -> Simulation {
    common::dam_break(desc(workers, dx))
}

/// Steps and returns the (id, position) of every foam particle born in each step.
fn run(sim: &mut Simulation, steps: usize, dt: f32) -> Vec<(u64, Vec3)> {
    let mut born = Vec::new();
    let mut next = 0u64;
    for _ in 0..steps {
        sim.step(dt).unwrap();
        let f = sim.foam();
        for (i, &id) in f.id.iter().enumerate() {
            if id >= next {
                born.push((id, f.x[i]));
            }
        }
        next = f.id.iter().copied().max().map_or(next, |m| m + 1).max(next);
    }
    born
}

#[test]
fn still_water_spawns_no_foam() {
    let mut sim = Simulation::new(desc(2, DX)).unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [1.0, 0.2, 0.25], [0.0; 3])
        .unwrap();
    sim.set_camera(Camera::new(front_camera()).unwrap());
    let mut spawned = 0;
    for _ in 0..300 {
        spawned += sim.step(1.0 / 60.0).unwrap().foam.spawned;
    }
    // The most common complaint about whitewater tools: foam in calm water. None at all.
    assert_eq!(spawned, 0, "still water spawned {spawned} foam particles");
    assert!(sim.screen_maps().is_some(), "the camera saw the water");
}

#[test]
fn dam_break_foam_is_born_where_the_camera_sees_water() {
    let mut sim = dam_break(2, DX);
    let cam = Camera::new(front_camera()).unwrap();
    let mut born_total = 0;
    let mut at_far_wall = 0;
    let mut next_id = 0u64;
    for _ in 0..120 {
        sim.step(1.0 / 120.0).unwrap();
        let w = sim.water();
        let f = sim.foam();
        for (i, &id) in f.id.iter().enumerate() {
            if id < next_id {
                continue;
            }
            let x = f.x[i];
            born_total += 1;
            assert!(
                cam.sees(&x),
                "foam born outside the view frustum at {:?}",
                x.as_slice()
            );
            let near = w
                .positions
                .iter()
                .map(|p| (p - x).norm())
                .fold(f32::INFINITY, f32::min);
            assert!(
                near < 2.0 * DX,
                "foam born {near} m from the nearest water particle"
            );
            if x.x > 0.8 {
                at_far_wall += 1;
            }
        }
        next_id =
            f.id.iter()
                .copied()
                .max()
                .map_or(next_id, |m| m + 1)
                .max(next_id);
    }
    println!("born {born_total}, near the far wall {at_far_wall}");
    assert!(
        born_total > 100,
        "a dam break seen by the camera made only {born_total} foam particles"
    );
    // The surge reaches the far wall (x = 1) by t ~ 0.5 s and splashes up it.
    assert!(
        at_far_wall > 10,
        "only {at_far_wall} foam particles born at the far wall"
    );
}

#[test]
fn camera_decides_where_foam_is_born() {
    // Looking away from the water: nothing.
    let mut sim = dam_break(2, DX);
    let away = common::camera_desc([0.5, 0.3, 1.6], [0.5, 0.3, 3.0], 0.8, [400, 300]);
    sim.set_camera(Camera::new(away).unwrap());
    let mut spawned = 0;
    for _ in 0..60 {
        spawned += sim.step(1.0 / 120.0).unwrap().foam.spawned;
    }
    assert_eq!(spawned, 0);
    // A camera that sees only the left half vs only the right half of the box.
    let mean_x = |target_x: f32| {
        let mut sim = dam_break(2, DX);
        let cam = common::camera_desc(
            [target_x, 0.3, 0.9],
            [target_x, 0.1, 0.125],
            0.5,
            [400, 300],
        );
        sim.set_camera(Camera::new(cam).unwrap());
        let born = run(&mut sim, 90, 1.0 / 120.0);
        assert!(
            !born.is_empty(),
            "camera at x = {target_x} saw no foam born"
        );
        born.iter().map(|(_, x)| x.x).sum::<f32>() / born.len() as f32
    };
    let (left, right) = (mean_x(0.3), mean_x(0.8));
    println!("mean x of foam born: camera left {left}, camera right {right}");
    assert!(
        right > left + 0.2,
        "moving the camera did not move the foam ({left} vs {right})"
    );
}

/// The same physical camera in another convention: view, projection and flags.
fn convention(kind: usize) -> CameraDesc {
    let gl = front_camera();
    let view = Matrix4::from_column_slice(&gl.view);
    let proj = Matrix4::from_column_slice(&gl.projection);
    // Depth remap from GL clip z to [0,1] (D3D) or [1,0] (reversed).
    let remap = |a: f32, b: f32| {
        let mut m = Matrix4::identity();
        m[(2, 2)] = a;
        m[(2, 3)] = b;
        m
    };
    let (v, p, clip, ydown) = match kind {
        0 => (view, proj, ClipDepth::NegOneToOne, false),
        1 => {
            // Left-handed view (looking down +z) and a D3D projection: flip z in both.
            let flip = Matrix4::new_nonuniform_scaling(&Vec3::new(1.0, 1.0, -1.0));
            (
                flip * view,
                remap(0.5, 0.5) * proj * flip,
                ClipDepth::ZeroToOne,
                false,
            )
        }
        2 => {
            let yflip = Matrix4::new_nonuniform_scaling(&Vec3::new(1.0, -1.0, 1.0));
            (
                view,
                yflip * remap(0.5, 0.5) * proj,
                ClipDepth::ZeroToOne,
                true,
            )
        }
        3 => (view, remap(-0.5, 0.5) * proj, ClipDepth::OneToZero, false),
        _ => (
            view.transpose(),
            proj.transpose(),
            ClipDepth::NegOneToOne,
            false,
        ),
    };
    let mut d = gl;
    d.view.copy_from_slice(v.as_slice());
    d.projection.copy_from_slice(p.as_slice());
    d.clip_depth = clip;
    d.ndc_y_down = ydown;
    d.layout = if kind == 4 {
        MatrixLayout::Transposed
    } else {
        MatrixLayout::Default
    };
    d
}

#[test]
fn five_conventions_give_identical_foam() {
    let mut reference: Option<Vec<(u64, Vec3)>> = None;
    for kind in 0..5 {
        let mut sim = Simulation::new(desc(2, DX)).unwrap();
        sim.add_fluid_box([0.0, 0.0, 0.0], [0.3, 0.4, 0.25], [0.0; 3])
            .unwrap();
        sim.set_camera(Camera::new(convention(kind)).unwrap());
        for _ in 0..60 {
            sim.step(1.0 / 120.0).unwrap();
        }
        let f = sim.foam();
        let got: Vec<(u64, Vec3)> = f.id.iter().copied().zip(f.x.iter().copied()).collect();
        match &reference {
            None => {
                assert!(
                    got.len() > 10,
                    "the OpenGL camera saw only {} foam",
                    got.len()
                );
                reference = Some(got);
            }
            Some(r) => {
                assert_eq!(r.len(), got.len(), "convention {kind}: foam count differs");
                for ((ia, xa), (ib, xb)) in r.iter().zip(&got) {
                    assert_eq!(ia, ib, "convention {kind}: ids differ");
                    // The tolerance: 1e-5 of the cell size.
                    assert!(
                        (xa - xb).norm() < 1e-5 * DX,
                        "convention {kind}: positions differ by {}",
                        (xa - xb).norm()
                    );
                }
            }
        }
    }
}

#[test]
fn foam_count_does_not_depend_on_the_time_step() {
    let count = |dt: f32| {
        let mut sim = dam_break(2, DX);
        let steps = (1.0 / dt).round() as usize;
        let mut n = 0u64;
        for _ in 0..steps {
            n += sim.step(dt).unwrap().foam.spawned as u64;
        }
        n
    };
    let (coarse, fine) = (count(1.0 / 120.0), count(1.0 / 480.0));
    println!("foam spawned over 1 s: dt 1/120 -> {coarse}, dt 1/480 -> {fine}");
    let ratio = coarse as f64 / fine.max(1) as f64;
    // The tolerance: within 25%.
    assert!(
        (0.75..=1.25).contains(&ratio),
        "dt 1/120: {coarse}, dt 1/480: {fine}"
    );
}

/// Normalised 16 x 12 histogram of where foam is born on screen.
fn spawn_map(born: &[(u64, Vec3)]) -> Vec<f64> {
    let cam = Camera::new(front_camera()).unwrap();
    let mut h = vec![0.0f64; 16 * 12];
    for (_, x) in born {
        if let Some(s) = cam.project(x) {
            let (i, j) = ((s.x / 25.0) as usize, (s.y / 25.0) as usize);
            if i < 16 && j < 12 {
                h[i + 16 * j] += 1.0;
            }
        }
    }
    let t: f64 = h.iter().sum();
    h.iter().map(|v| v / t.max(1.0)).collect()
}

#[test]
fn thresholds_do_not_depend_on_the_grid_resolution() {
    let mut coarse = dam_break(2, DX);
    let mut fine = dam_break(2, DX / 2.0);
    let (bc, bf) = (
        run(&mut coarse, 60, 1.0 / 120.0),
        run(&mut fine, 60, 1.0 / 120.0),
    );
    let (hc, hf) = (spawn_map(&bc), spawn_map(&bf));
    let overlap: f64 = hc.iter().zip(&hf).map(|(a, b)| a.min(*b)).sum();
    // Foam is born per water particle (Table 2 counts foam against water): compare the births per
    // water particle, which must not depend on the resolution (8 times the particles at 1/64 m).
    let (wc, wf) = (coarse.water_count() as f64, fine.water_count() as f64);
    let (rc, rf) = (bc.len() as f64 / wc, bf.len() as f64 / wf);
    println!(
        "born per water particle: 1/32 m -> {rc:.4} ({} of {wc}), 1/64 m -> {rf:.4} ({} of {wf}); spawn-map overlap {overlap:.2}",
        bc.len(),
        bf.len()
    );
    let ratio = rc / rf.max(1e-12);
    // The issue: within a factor 2, same regions (half of the spawn mass in common bins).
    assert!(
        (0.5..=2.0).contains(&ratio),
        "births per water particle {rc} vs {rf}"
    );
    assert!(overlap > 0.5, "spawn maps overlap only {overlap:.2}");
}

#[test]
fn foam_buffers_are_identical_for_one_and_two_workers() {
    let mut a = dam_break(1, DX);
    let mut b = dam_break(2, DX);
    for _ in 0..60 {
        a.step(1.0 / 120.0).unwrap();
        b.step(1.0 / 120.0).unwrap();
    }
    let (fa, fb) = (a.foam(), b.foam());
    assert!(fa.len() > 10);
    assert_eq!(fa.id, fb.id);
    let bits = |v: &[Vec3]| {
        v.iter()
            .flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
            .collect::<Vec<_>>()
    };
    assert!(bits(&fa.x) == bits(&fb.x), "foam positions differ");
    assert!(bits(&fa.v) == bits(&fb.v), "foam velocities differ");
    assert_eq!(fa.kind, fb.kind);
}

#[test]
fn skipping_deep_particles_leaves_the_maps_unchanged() {
    // The water flags the particles within a few cells of air, walls and solids; the maps splat only
    // those. The deep ones are always behind them: the maps must be bit-identical either way.
    let mut sim = dam_break(2, DX);
    let cam = Camera::new(front_camera()).unwrap();
    let exec = spume::par::Exec::new(2).unwrap();
    let mut skipped_any = 0;
    for step in 0..60 {
        sim.step(1.0 / 120.0).unwrap();
        if step % 10 != 9 {
            continue;
        }
        let hinted = sim.water();
        let skipped = hinted.near_surface.iter().filter(|s| !**s).count();
        let mut all = hinted;
        all.near_surface = &[];
        let (a, b) = (
            spume::screen::maps::splat(&exec, &hinted, &cam, 2.0, hinted.particle_radius),
            spume::screen::maps::splat(&exec, &all, &cam, 2.0, all.particle_radius),
        );
        println!("step {step}: skipped {skipped} of {}", hinted.len());
        skipped_any += skipped;
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert!(
            bits(&a.depth) == bits(&b.depth),
            "step {step}: depth map differs"
        );
        assert!(
            bits(&a.accel) == bits(&b.accel),
            "step {step}: acceleration map differs"
        );
    }
    assert!(skipped_any > 0, "no particle was ever deep enough to skip");
}

/// `max_foam_particles` is a hard budget, and a step costs no more than it when the Weber number
/// asks for far more: with a spawn rate of 1e30 a step wants ~1e30 births (before the fix, a loop
/// of u64::MAX iterations and a vector of them). The foam stays at the budget, the rest is counted
/// as refused.
#[test]
fn the_foam_budget_holds_against_any_spawn_rate() {
    let mut d = desc(2, 1.0 / 16.0);
    d.foam.spawn_rate = 1e30;
    d.foam.max_foam_particles = 300;
    let mut sim = common::dam_break(d);
    let (mut refused, mut full) = (0u64, false);
    for _ in 0..40 {
        let st = sim.step(1.0 / 120.0).unwrap().foam;
        assert!(st.count <= 300, "{} foam over a budget of 300", st.count);
        assert_eq!(sim.foam().x.len(), st.count as usize);
        refused += st.refused as u64;
        full |= st.count == 300;
    }
    assert!(full, "the budget was never reached");
    assert!(refused > 1_000_000, "only {refused} births refused");
}

/// `weber_length`: 0 means the cell size (bit for bit the same foam as that length given), and a
/// longer length raises the Weber number, so more foam is born from the same water.
#[test]
fn the_weber_length_sets_the_weber_number() {
    let run = |l: f32| {
        let mut d = desc(2, DX);
        d.foam.weber_length = l;
        let mut sim = common::dam_break(d);
        let mut spawned = 0u64;
        for _ in 0..60 {
            spawned += sim.step(1.0 / 120.0).unwrap().foam.spawned as u64;
        }
        (spawned, sim.state_hash())
    };
    let (cell, h_cell) = run(0.0);
    let (same, h_same) = run(DX);
    let (longer, _) = run(4.0 * DX);
    assert_eq!((cell, h_cell), (same, h_same), "0 is not the cell size");
    assert!(cell > 100, "only {cell} foam born");
    // Between Ihmsen's clamps the potential is linear in We, so 4 l gives up to 4x; where the
    // dam break's front is fast it is clamped at weber_max already (1.47x measured): ask 1.2x.
    assert!(
        longer as f64 > 1.2 * cell as f64,
        "{longer} foam with 4 cells' length vs {cell} with one"
    );
}
