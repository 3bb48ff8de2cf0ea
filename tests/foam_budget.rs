//! The foam budget (`max_foam_particles`): a hard cap, and once it is reached births take the
//! places of the foam nearest its end, so that foam keeps being born where the camera sees
//! crests instead of the set freezing with whatever it held when the budget was reached.

use spume::scene::Scene;

/// The dam-break preset at its tiny size (16 cells across, 160 x 120 view) with a budget of
/// `max` (its foam grows to about 3 k in 20 frames without one), in comparison mode.
fn dam_break(max: u32) -> spume::scene::Built {
    let text = format!(
        "{}\n[foam]\nmax_foam_particles = {max}\n",
        Scene::preset("dam-break").unwrap().source()
    );
    Scene::parse(&text, "dam-break with a budget", None)
        .unwrap()
        .build_with(Some("tiny"), Some(2), true)
        .unwrap()
}

#[test]
fn at_the_budget_births_replace_old_foam_and_the_budget_holds() {
    const MAX: usize = 800;
    let mut b = dam_break(MAX as u32);
    let (steps, dt) = b.run.steps_per_frame();
    // The id below which every particle was born before the budget was reached.
    let mut before_budget: Option<u64> = None;
    let (mut spawned_after, mut recycled) = (0u64, 0u64);
    for _ in 0..40 * steps {
        let st = *b.sim.step(dt).unwrap();
        let (f, base) = (b.sim.foam(), b.sim.baseline_foam().unwrap());
        assert!(
            f.len() <= MAX && base.len() <= MAX,
            "{} and {} foam",
            f.len(),
            base.len()
        );
        assert_eq!(st.foam.count as usize, f.len());
        if before_budget.is_some() {
            spawned_after += st.foam.spawned as u64;
            recycled += st.foam.recycled as u64;
            // A birth at the budget takes one place: the count stays at it.
            assert_eq!(f.len(), MAX);
        } else if f.len() == MAX {
            before_budget = Some(f.id.iter().max().unwrap() + 1);
        }
        assert_eq!(
            st.foam.refused, 0,
            "no step here asks for more than the budget"
        );
    }
    let first_new = before_budget.expect("the budget was never reached: the test proves nothing");
    assert!(spawned_after > 0 && recycled > 0, "no births at the budget");
    // Lifespans drain in a few seconds: the 1 s after the budget must have renewed most of the
    // foam. Without recycling no particle born after the budget would be here at all.
    let f = b.sim.foam();
    let new = f.id.iter().filter(|&&id| id >= first_new).count();
    assert!(
        new * 2 > f.len(),
        "{new} of {} foam particles born after the budget",
        f.len()
    );
    // The comparison set is born with the main one and keeps its own budget the same way.
    let base = b.sim.baseline_foam().unwrap();
    assert!(base.id.iter().filter(|&&id| id >= first_new).count() * 2 > base.len());
}
