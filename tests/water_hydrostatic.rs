//! Water at rest in a tank stays at rest (issue: hydrostatic tank).

use spume::{SimDesc, Simulation};

#[test]
fn hydrostatic_tank_stays_at_rest() {
    // 16 x 16 x 16 cells of 1/32 m, water 0.25 m deep (8 cells).
    let h = 0.25f32;
    let dx = 1.0 / 32.0;
    let mut sim = Simulation::new(SimDesc {
        domain_max: [0.5, 0.5, 0.5],
        cell_size: dx,
        worker_count: 2,
        ..Default::default()
    })
    .unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.5, h, 0.5], [0.0, 0.0, 0.0])
        .unwrap();
    let surface = |sim: &Simulation| -> f32 {
        // Mean height of the top 5% of particles: the free surface, robust to a single outlier.
        let mut ys: Vec<f32> = sim.water().positions.iter().map(|p| p.y).collect();
        ys.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let top = &ys[ys.len() * 95 / 100..];
        top.iter().sum::<f32>() / top.len() as f32
    };
    let s0 = surface(&sim);
    let mut max_speed = 0.0f32;
    let dt: f32 = 1.0 / 60.0;
    let steps = (2.0 / dt).round() as usize;
    for _ in 0..steps {
        let st = sim.step(dt).unwrap();
        assert!(st.water.pressure_converged);
        max_speed = st.water.max_speed;
    }
    let s1 = surface(&sim);
    let limit = 0.01 * (9.81 * h).sqrt();
    // Issue thresholds: speed below 1% of sqrt(g H) after 2 s, surface moves under 0.2 cells.
    assert!(
        max_speed < limit,
        "max speed {max_speed} m/s after 2 s, limit {limit}"
    );
    assert!(
        (s1 - s0).abs() < 0.2 * dx,
        "surface moved {} cells",
        (s1 - s0).abs() / dx
    );
}
