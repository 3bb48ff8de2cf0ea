//! The paper's Fig. 5 (Sec. 5.1), rotating blob: 1000 particles in a 2D Gaussian, v(0) = omega_0 x r,
//! omega_0 = 10 rad/s, no gravity, 2 s. Total angular momentum about the centre of mass, with the
//! velocity the particles are moved by: with the method (Sec. 3.2, read as in
//! `spume::validation_fig5`) it keeps at least 90% of L0; the base particle fluid alone loses
//! clearly more.

use spume::par::Exec;
use spume::validation_fig5::{run_blob, BlobParams, BlobRun};

fn finite(run: &BlobRun) -> bool {
    run.l_ratio.iter().all(|x| x.is_finite())
        && run.spin_ratio.iter().all(|x| x.is_finite())
        && run
            .positions
            .iter()
            .chain(&run.velocities)
            .all(|p| p.iter().all(|c| c.is_finite()))
}

#[test]
fn rotating_blob_keeps_its_angular_momentum_with_the_method_and_loses_it_without() {
    let exec = Exec::new(2).unwrap();
    let p = BlobParams::default();
    let with = run_blob(&exec, p, true);
    let base = run_blob(&exec, p, false);

    for run in [&with, &base] {
        assert!(finite(run), "non-finite values");
        // One record per step from 0 to 2 s.
        assert_eq!(run.times.len(), (p.duration / p.dt).round() as usize + 1);
        assert!((run.times[run.times.len() - 1] - p.duration).abs() < 1e-4);
    }

    // L0 against the analytic value. For v = omega_0 x r, L = omega_0 sum m |r|^2 exactly; the
    // measured L0 is that sum taken in f64 from f32 positions and velocities (relative rounding
    // ~1e-7), so 1e-5 only allows rounding; a wrong sign, factor or centre fails it.
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(with.l0, with.l0_sample) < 1e-5,
        "L0 {} vs omega_0 sum m r^2 {}",
        with.l0,
        with.l0_sample
    );
    assert_eq!(with.l0, base.l0);
    // ... and against the Gaussian's expectation omega_0 N m 2 sigma^2. With the radius sampled by
    // strata the sum of r^2 about the sample's own centre has a bias of -1/N (-0.1%) and a spread of
    // 0.14% over seeds (2000 seeds of the same scheme: worst -0.74%); 1% is > 6 spreads.
    assert!(
        rel(with.l0_sample, with.l0_gaussian) < 0.01,
        "sample L0 {} vs Gaussian {}",
        with.l0_sample,
        with.l0_gaussian
    );

    let min = |r: &BlobRun| r.l_ratio.iter().copied().fold(f64::INFINITY, f64::min);
    let max = |r: &BlobRun| r.l_ratio.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (end_with, end_base) = (with.ratio_at(2.0), base.ratio_at(2.0));
    let table: String = (0..=8)
        .map(|k| {
            let t = 0.25 * k as f32;
            format!(
                "\n  t {t:4.2}  with {:.4}  base {:.4}  stored spin {:.4}",
                with.ratio_at(t),
                base.ratio_at(t),
                with.spin_at(t)
            )
        })
        .collect();

    // The figure: with the method L stays at or above 90% of L0 at every step over 2 s.
    assert!(
        min(&with) >= 0.9,
        "with the method L/L0 falls to {:.4}{table}",
        min(&with)
    );
    // ... and the method does not make angular momentum: in this reading L + stored spin is
    // conserved and the stored spin is >= 0, so L/L0 <= 1 up to rounding (f32 state over 1600
    // steps: measured ~1e-5). A method that adds rotation (for example omega from the paper's
    // I = k m with k = 1/30 in place of the neighbourhood's inertia, which gives L/L0 = 2.6) fails.
    assert!(
        max(&with) <= 1.0 + 1e-3,
        "with the method L/L0 reaches {:.4}{table}",
        max(&with)
    );
    // The bookkeeping behind it: what L lacks is exactly the spin stored on the particles
    // (Eq. 11 with the pair forces takes out of the motion exactly what it stores; the transfer
    // gives back exactly what it takes from the store). Tolerance: f32 rounding, as above.
    let books = with
        .l_ratio
        .iter()
        .zip(&with.spin_ratio)
        .map(|(l, s)| (l + s - 1.0).abs())
        .fold(0.0f64, f64::max);
    assert!(books < 1e-3, "L/L0 + stored spin departs from 1 by {books}");
    assert!(
        with.stranded_ratio.abs() < 0.01,
        "spin stranded {}",
        with.stranded_ratio
    );

    // The base loses angular momentum (viscosity is the only non-central force; without it L is
    // conserved: see the unit test in the module). "Clearly more than the base": the base ends at
    // least 0.1 of L0 below the method, several times the method's own shortfall (the spin in
    // transit, ~0.02 at 2 s). Measured: 0.734 vs 0.984 (seeds 1-4: base 0.78-0.82, method
    // 0.98-0.99).
    assert!(end_base < 0.9, "the base keeps {end_base:.4} of L0{table}");
    assert!(
        end_with - end_base >= 0.1,
        "method {end_with:.4} vs base {end_base:.4}{table}"
    );
    // The base only loses: its viscosity damps the rotation and never drives it.
    assert!(
        max(&base) <= 1.0 + 1e-3,
        "the base gains L: {:.4}",
        max(&base)
    );
    assert!(base.spin_ratio.iter().all(|&s| s == 0.0));
}

#[test]
fn rotating_blob_is_identical_for_any_worker_count() {
    let p = BlobParams {
        duration: 0.05,
        ..Default::default()
    };
    let a = run_blob(&Exec::new(1).unwrap(), p, true);
    let b = run_blob(&Exec::new(3).unwrap(), p, true);
    let bits = |r: &BlobRun| {
        r.positions
            .iter()
            .chain(&r.velocities)
            .flat_map(|v| [v.x.to_bits(), v.y.to_bits()])
            .collect::<Vec<_>>()
    };
    assert!(bits(&a) == bits(&b));
    assert_eq!(a.l_ratio, b.l_ratio);
}
