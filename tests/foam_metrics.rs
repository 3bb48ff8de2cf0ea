//! `foam::metrics` on a real step: a small dam break (32 x 16 x 8 cells) seen by a camera, in
//! comparison mode with the measures on. They are filled, finite where foam exists, the same for
//! one and two workers and when measured on demand, and measuring changes no particle.

mod common;

use spume::foam::metrics::{FoamMetrics, MetricsAxis};
use spume::foam::FoamSet;
use spume::Simulation;

const STEPS: usize = 50;
const DT: f32 = 1.0 / 120.0;

fn run(workers: u32, metrics: bool) -> Simulation {
    let mut d = common::desc(workers, 1.0 / 32.0);
    d.foam.compare_baseline = true;
    d.foam.metrics = metrics;
    let mut sim = common::dam_break(d);
    for _ in 0..STEPS {
        let st = sim.step(DT).unwrap();
        assert_eq!(
            st.foam.metrics.is_some(),
            metrics,
            "measured only when asked"
        );
        assert_eq!(st.foam.baseline_metrics.is_some(), metrics);
    }
    sim
}

/// Every bit of a foam set (so NaN-free equality is not assumed).
fn bits(s: &FoamSet) -> Vec<u64> {
    let mut out = Vec::new();
    for i in 0..s.len() {
        out.extend(
            s.x[i]
                .iter()
                .chain(s.v[i].iter())
                .map(|c| c.to_bits() as u64),
        );
        out.push(s.life[i].to_bits() as u64);
        out.push(s.angular_speed[i].to_bits() as u64);
        out.extend([s.kind[i] as u64, s.label[i] as u64, s.id[i]]);
    }
    out
}

/// Every bit of the measures (NaN compares equal to the same NaN).
fn mbits(m: &FoamMetrics) -> Vec<u32> {
    let mut out = vec![m.count, m.visible, m.clark_evans_points];
    out.extend(m.by_kind);
    out.extend(m.sectors);
    out.extend(
        [
            m.water_area_px,
            m.clark_evans_r,
            m.slip_rms,
            m.spread,
            m.sector_ratio,
        ]
        .map(f32::to_bits),
    );
    out
}

fn check_filled(m: &FoamMetrics, set: &FoamSet, what: &str) {
    assert_eq!(m.count as usize, set.len(), "{what}: count");
    let mut kinds = [0u32; 4];
    for &k in &set.kind {
        kinds[k as usize] += 1;
    }
    assert_eq!(m.by_kind, kinds, "{what}: by_kind");
    assert!(m.count > 50, "{what}: foam exists ({})", m.count);
    assert!(
        m.visible > 1 && m.visible <= m.count - m.by_kind[3],
        "{what}: visible {}",
        m.visible
    );
    assert!(m.clark_evans_points >= 2 && m.clark_evans_points <= m.visible);
    assert!(m.water_area_px > 0.0 && m.water_area_px <= 400.0 * 300.0);
    // R of any pattern lies in [0, 2.15] (the hexagonal lattice); no edge correction can lift a
    // clumped or random one far above that.
    assert!(
        m.clark_evans_r.is_finite() && m.clark_evans_r > 0.0 && m.clark_evans_r < 2.5,
        "{what}: R = {}",
        m.clark_evans_r
    );
    // Foam in a 1 m tank moving at a few m/s at most.
    assert!(m.slip_rms.is_finite() && m.slip_rms >= 0.0 && m.slip_rms < 10.0);
    assert!(m.spread.is_finite() && m.spread > 0.0 && m.spread < 1.2);
    let near: u32 = m.sectors.iter().sum();
    assert!(near <= m.count - m.by_kind[3]);
    if near > 0 {
        assert!(m.sector_ratio >= 1.0, "{what}: ratio {}", m.sector_ratio);
    } else {
        assert!(m.sector_ratio.is_nan());
    }
    println!(
        "{what}: {} foam, {} visible, R {:.3}, slip {:.3} m/s, spread {:.3} m, sectors {:?}",
        m.count, m.visible, m.clark_evans_r, m.slip_rms, m.spread, m.sectors
    );
}

#[test]
fn measures_are_filled_deterministic_and_change_nothing() {
    let on1 = run(1, true);
    let on2 = run(2, true);
    let off = run(1, false);
    let st = on1.stats().foam;
    let (m, b) = (st.metrics.unwrap(), st.baseline_metrics.unwrap());
    check_filled(&m, on1.foam(), "with the method");
    check_filled(&b, on1.baseline_foam().unwrap(), "baseline");
    // Measuring changes nothing: the foam of both sets is bit-identical with the measures off.
    assert_eq!(bits(on1.foam()), bits(off.foam()), "main set");
    assert_eq!(
        bits(on1.baseline_foam().unwrap()),
        bits(off.baseline_foam().unwrap()),
        "comparison set"
    );
    // One worker or two: the same foam and the same measures, bit for bit.
    assert_eq!(bits(on1.foam()), bits(on2.foam()));
    let st2 = on2.stats().foam;
    assert_eq!(mbits(&m), mbits(&st2.metrics.unwrap()), "1 vs 2 workers");
    assert_eq!(mbits(&b), mbits(&st2.baseline_metrics.unwrap()));
    // On demand after the step: the stored measures, with the measures on or off.
    for sim in [&on1, &on2, &off] {
        let (dm, db) = sim.foam_metrics();
        assert_eq!(mbits(&dm), mbits(&m), "on demand");
        assert_eq!(mbits(&db.unwrap()), mbits(&b));
    }
    // Another axis: everything but the sectors is unchanged; an infinite radius about the
    // default axis counts every non-bubble particle.
    let frame = on1.water();
    let mut ax = MetricsAxis::for_frame(&frame);
    ax.radius = f32::INFINITY;
    let (wide, _) = on1.foam_metrics_about(&ax);
    assert_eq!(wide.sectors.iter().sum::<u32>(), m.count - m.by_kind[3]);
    assert_eq!(
        (wide.clark_evans_r, wide.slip_rms),
        (m.clark_evans_r, m.slip_rms)
    );
}

#[test]
fn a_scene_file_turns_the_measures_on() {
    let text = "name = \"m\"\n[sim]\ndomain_max = [0.5, 0.5, 0.5]\nresolution = 16\n\
                [camera]\neye = [0.25, 0.4, 1.2]\ntarget = [0.25, 0.1, 0.25]\nviewport = [80, 60]\n\
                [foam]\nmetrics = true\n[[water]]\nmin = [0, 0, 0]\nmax = [0.2, 0.3, 0.5]\n";
    let scene = spume::scene::Scene::parse(text, "m.toml", None).unwrap();
    let mut sim = scene.build(None).unwrap().sim;
    assert!(sim.desc().foam.metrics);
    let st = sim.step(DT).unwrap();
    assert!(st.foam.metrics.is_some() && st.foam.baseline_metrics.is_none());
    let off = spume::scene::Scene::parse(&text.replace("true", "false"), "m.toml", None).unwrap();
    assert!(!off.build(None).unwrap().sim.desc().foam.metrics);
}
