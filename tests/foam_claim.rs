//! The paper's Sec. 5.2 claim, measured on its scenes at preview size after 2 s in comparison mode
//! (`spume::validation_claim`): with the method the foam is livelier (more slip against the
//! water), while the amount of foam and of bubbles stays that of the baseline (the method moves the
//! foam, it does not sink it). The other half of the claim, less clumped (a higher Clark-Evans R)
//! and, in the tornado, more symmetric, does not hold today: the `paper_claim` example checks the
//! whole claim and exits 1 when any part fails, and the README gives its figures. These tests
//! assert what holds, and each can fail.

use spume::validation_claim::{compare, Comparison};

fn run(preset: &str) -> Comparison {
    let c = compare(preset, "preview", 60, Some(2)).unwrap();
    println!("{preset}: with the method {:?}", c.with);
    println!("{preset}: baseline        {:?}", c.baseline);
    assert_eq!(c.with.samples, 10);
    c
}

/// As much foam (counts within 10%) and as many bubbles (within 5 percentage points) as the
/// baseline: the method must not sink the surface foam.
fn stays_on_the_surface(preset: &str, c: &Comparison) {
    let (w, b) = (&c.with, &c.baseline);
    assert!(w.count > 1000.0, "{preset}: too little foam ({})", w.count);
    assert!(
        (w.count / b.count - 1.0).abs() < 0.10,
        "{preset}: foam counts {} with vs {} without",
        w.count,
        b.count
    );
    assert!(
        (w.bubble_fraction - b.bubble_fraction).abs() < 0.05,
        "{preset}: bubbles {:.3} with vs {:.3} without",
        w.bubble_fraction,
        b.bubble_fraction
    );
}

/// Livelier: more slip against the water than the baseline, which follows the velocity field.
fn livelier(preset: &str, c: &Comparison) {
    assert!(
        c.with.slip_rms > c.baseline.slip_rms,
        "{preset}: slip {} with vs {} without",
        c.with.slip_rms,
        c.baseline.slip_rms
    );
}

#[test]
fn rotating_emitter_foam_is_livelier_and_stays_on_the_surface() {
    let c = run("rotating-emitter");
    stays_on_the_surface("rotating-emitter", &c);
    livelier("rotating-emitter", &c);
}

#[test]
fn two_boxes_foam_is_livelier_and_stays_on_the_surface() {
    let c = run("two-boxes");
    stays_on_the_surface("two-boxes", &c);
    livelier("two-boxes", &c);
}

#[test]
fn tornado_foam_stays_on_the_surface() {
    let c = run("tornado");
    stays_on_the_surface("tornado", &c);
}
