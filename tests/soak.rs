//! `spume soak` (issue 14, item 5): a short run passes and prints its figures; the help says what
//! it checks; the report's checks fail on growth and errors.

use spume::soak::{Range, SoakReport};
use std::process::Command;

fn spume(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_spume"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_short_soak_passes_and_prints_memory_counts_and_errors() {
    // 1000 steps: the warm-up (half the run) ends well after the foam has filled its steady
    // count (about step 240). With 300 it ended at step 150, mid-fill, and the growth after it put
    // RSS 5.01% up in a local CI run; 600 gave +0.8 to +3.4% (a few pages of 9 MB), 1000 +0.9
    // to +1.7% over six runs.
    let o = spume(&["soak", "--steps", "1000"]);
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    // The binary counts its heap (a NaN here would mean the leak check fell back to RSS).
    assert!(!out.contains("NaN"), "{out}");
    for want in [
        "heap after step 500",
        "RSS after step 500",
        "at the end",
        "water: ",
        "foam: ",
        "errors: 0",
        "ok",
    ] {
        assert!(out.contains(want), "no `{want}` in:\n{out}");
    }
}

#[test]
fn soak_help_and_bad_steps() {
    let o = spume(&["soak", "--help"]);
    let h = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    for want in ["--steps", "[default: 20000]", "--threads", "5%", "kill box"] {
        assert!(h.contains(want), "soak --help lacks {want}:\n{h}");
    }
    let top = String::from_utf8_lossy(&spume(&["--help"]).stdout).into_owned();
    assert!(top.lines().any(|l| l.trim_start().starts_with("soak ")));
    assert_eq!(spume(&["soak", "--steps", "5"]).status.code(), Some(2));
    assert_eq!(spume(&["soak", "--stpes", "50"]).status.code(), Some(2));
}

#[test]
fn the_report_fails_on_growth_budgets_and_errors() {
    let r = |a: u32, b: u32| Range { min: a, max: b };
    let good = SoakReport {
        steps: 20_000,
        warmup: 2000,
        rss_warm_mb: 100.0,
        rss_mid_mb: 103.0,
        rss_end_mb: 107.0,
        heap_warm_mb: 20.0,
        heap_end_mb: 20.9,
        water: r(2000, 3000),
        foam: r(0, 3500),
        water_halves: [r(2200, 2300), r(2200, 2310)],
        foam_halves: [r(3100, 3500), r(3100, 3450)],
        refused: 0,
        errors: 0,
        first_error: None,
        seconds: 1.0,
    };
    // RSS 7% up from the warm-up passes where the heap is counted and flat (allocator arenas).
    assert!(good.failures().is_empty(), "{:?}", good.failures());
    let mut bad = good.clone();
    bad.heap_end_mb = 21.2;
    assert!(bad.failures()[0].contains("live heap grew 6.0%"));
    let mut bad = good.clone();
    bad.rss_end_mb = 109.5;
    assert!(bad.failures()[0].contains("still growing: 6.3%"));
    // Without a heap count, RSS from the warm-up decides.
    let mut bad = good.clone();
    (bad.heap_warm_mb, bad.heap_end_mb) = (f64::NAN, f64::NAN);
    assert!(bad.failures()[0].contains("resident memory grew 7.0%"));
    bad.rss_end_mb = 104.0;
    assert!(bad.failures().is_empty());
    let mut bad = good.clone();
    bad.foam_halves[1].max = 4000;
    assert!(bad.failures()[0].contains("foam count is still growing"));
    let mut bad = good.clone();
    bad.refused = 3;
    bad.errors = 1;
    bad.first_error = Some("step refused".into());
    assert_eq!(bad.failures().len(), 2);
    let mut bad = good.clone();
    bad.rss_end_mb = f64::NAN;
    assert_eq!(bad.failures().len(), 1);
    let mut bad = good;
    bad.heap_end_mb = f64::NAN;
    assert_eq!(bad.failures().len(), 1);
}
