//! Dam break against Martin & Moyce (1952), and volume conservation over a 2 s dam break.

use spume::{SimDesc, Simulation};

/// (T, Z) pairs of the experiment, from `tests/data/martin_moyce_1952.csv` (Martin & Moyce 1952,
/// Fig. 3; the file names its source).
fn martin_moyce() -> Vec<(f32, f32)> {
    let text = include_str!("data/martin_moyce_1952.csv");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('T'))
        .filter_map(|l| {
            let mut it = l.split(',');
            Some((
                it.next()?.trim().parse().ok()?,
                it.next()?.trim().parse().ok()?,
            ))
        })
        .collect()
}

fn interp(data: &[(f32, f32)], t: f32) -> f32 {
    for w in data.windows(2) {
        let ((t0, z0), (t1, z1)) = (w[0], w[1]);
        if t >= t0 && t <= t1 {
            return z0 + (z1 - z0) * (t - t0) / (t1 - t0);
        }
    }
    panic!("T = {t} outside the reference data");
}

/// Quasi-2D column of width a, height 2a, 16 cells across a, 4 cells thick.
fn column(a: f32, workers: u32) -> Simulation {
    let dx = a / 16.0;
    let mut sim = Simulation::new(SimDesc {
        domain_max: [5.5 * a, 2.25 * a, 4.0 * dx],
        cell_size: dx,
        worker_count: workers,
        ..Default::default()
    })
    .unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [a, 2.0 * a, 4.0 * dx], [0.0, 0.0, 0.0])
        .unwrap();
    sim
}

/// Surge front: the 99.9th percentile of particle x (robust to a single stray particle).
fn front(sim: &Simulation) -> f32 {
    let mut xs: Vec<f32> = sim.water().positions.iter().map(|p| p.x).collect();
    xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    xs[(xs.len() * 999) / 1000]
}

#[test]
fn surge_front_matches_martin_moyce() {
    let a = 0.2f32;
    let g = 9.81f32;
    let mut sim = column(a, 2);
    let reference = martin_moyce();
    let scale = (2.0 * g / a).sqrt();
    // The experiment's gate took time to lift; we release instantly and add 0.175 to our T,
    // as the reference CSV explains.
    let shift = 0.175;
    let dt = 1.0 / 400.0;
    let mut worst = 0.0f32;
    let mut checked = 0;
    let mut report = String::new();
    while (sim.time() as f32) * scale + shift < 3.5 {
        sim.step(dt).unwrap();
        let t_exp = sim.time() as f32 * scale + shift;
        if t_exp < 1.0 {
            continue;
        }
        let z = front(&sim) / a;
        let z_ref = interp(&reference, t_exp);
        let err = (z - z_ref).abs() / z_ref;
        worst = worst.max(err);
        checked += 1;
        if checked % 10 == 0 {
            report += &format!(
                "T {t_exp:.2}: Z {z:.3} vs {z_ref:.3} ({:.1}%)\n",
                err * 100.0
            );
        }
    }
    println!("{report}worst {:.1}%", worst * 100.0);
    assert!(checked > 50);
    // Issue tolerance: 10% over T in [1, 3.5].
    assert!(
        worst < 0.10,
        "worst relative error {:.1}%\n{report}",
        worst * 100.0
    );
}

/// Volume as particles per cell times cell volume: (raw, capped). The capped form works on blocks
/// of 2 x 2 x 2 cells and sums min(count / (8 ppc), 1) block volumes, so compression (over-full
/// blocks) shows up as lost volume; blocks average out the cell-to-cell scatter of counts.
fn volume(sim: &Simulation) -> (f64, f64) {
    let dx = sim.desc().cell_size as f64;
    let n = sim.resolution();
    let nb = [n[0].div_ceil(2), n[1].div_ceil(2), n[2].div_ceil(2)];
    let ppc = sim.desc().particles_per_cell as f64;
    let mut counts = vec![0u32; nb[0] * nb[1] * nb[2]];
    for p in sim.water().positions {
        let c = |v: f32, a: usize| ((v as f64 / dx) as usize).min(n[a] - 1) / 2;
        counts[c(p.x, 0) + nb[0] * (c(p.y, 1) + nb[1] * c(p.z, 2))] += 1;
    }
    let cv = dx * dx * dx;
    (
        counts.iter().map(|&c| c as f64 / ppc).sum::<f64>() * cv,
        counts
            .iter()
            .map(|&c| (c as f64 / (8.0 * ppc)).min(1.0))
            .sum::<f64>()
            * 8.0
            * cv,
    )
}

#[test]
fn volume_is_kept_over_a_two_second_dam_break() {
    let a = 0.2f32;
    let mut sim = column(a, 2);
    let v0 = volume(&sim);
    let mut count = sim.water_count() as i64;
    let dt = 1.0 / 200.0;
    let (mut worst, mut worst_capped) = (0.0f64, 0.0f64);
    while sim.time() < 2.0 {
        let st = sim.step(dt).unwrap().water;
        // No emitters: particles change only by reseeding, and the stats account for every one.
        count += st.reseed_added as i64 - st.reseed_removed as i64;
        assert_eq!(st.emitted + st.killed, 0);
        assert_eq!(count, sim.water_count() as i64);
        let v = volume(&sim);
        worst = worst.max(((v.0 - v0.0) / v0.0).abs());
        worst_capped = worst_capped.max(((v.1 - v0.1) / v0.1).abs());
    }
    println!(
        "worst volume change {:.2}%, capped measure {:.2}%",
        worst * 100.0,
        worst_capped * 100.0
    );
    // Issue tolerance: 2%.
    assert!(worst < 0.02, "volume drifted by {:.2}%", worst * 100.0);
    // The capped measure also counts the cell-to-cell scatter of particle counts (about 5% for
    // counts scattered by +-2 around 8), so it gets 8%: beyond that, particles are clumping.
    assert!(
        worst_capped < 0.08,
        "capped volume drifted by {:.2}%",
        worst_capped * 100.0
    );
}
