//! The paper's whole Sec. 5.2 claim on its scenes, at a size you choose (default preview), after
//! 2 s (the tornado: its whole 4 s run) in comparison mode: livelier (more slip), less clumped (higher Clark-Evans R), as much foam
//! (within 10%) and as many bubbles (within 5 points), and for the tornado more symmetric foam
//! about the axis. Prints both sets' figures and exits 1 when any part of the claim fails.
//!
//! cargo run --release --example paper_claim [-- SIZE [PRESET ...]]

use spume::validation_claim::{compare, MeanMetrics};

/// A table row: its name and the measure it shows.
type Row = (&'static str, fn(&MeanMetrics) -> f64);

fn main() {
    let mut args = std::env::args().skip(1);
    let size = args.next().unwrap_or_else(|| "preview".into());
    let mut presets: Vec<String> = args.collect();
    if presets.is_empty() {
        presets = ["rotating-emitter", "two-boxes", "tornado"]
            .map(String::from)
            .to_vec();
    }
    let mut failed = Vec::new();
    for p in &presets {
        // A preset's name or a scene file's path: a copy of the tornado's counts as the tornado.
        let tornado = std::path::Path::new(p).file_stem() == Some("tornado".as_ref());
        // The tornado's vortex ramps up over 3 s: its whole run (4 s), the others 2 s.
        let frames = if tornado { 120 } else { 60 };
        let c = match compare(p, &size, frames, None) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("{p}: {e}");
                std::process::exit(2);
            }
        };
        let (w, b) = (c.with, c.baseline);
        println!("{p} ({size}, {} s, {} water):", frames / 30, c.water);
        println!("  {:<28} {:>12} {:>12}", "", "with", "baseline");
        let rows: [Row; 6] = [
            ("foam", |m| m.count),
            ("bubble fraction", |m| m.bubble_fraction),
            ("Clark-Evans R", |m| m.clark_evans_r),
            ("slip RMS (m/s)", |m| m.slip_rms),
            ("spread (m)", |m| m.spread),
            ("sector max / min", |m| m.sector_ratio),
        ];
        for (name, f) in rows {
            println!("  {name:<28} {:>12.3} {:>12.3}", f(&w), f(&b));
        }
        let mut check = |ok: bool, what: &str| {
            println!("  {} {what}", if ok { "holds: " } else { "FAILS: " });
            if !ok {
                failed.push(format!("{p}: {what}"));
            }
        };
        check(
            (w.count / b.count - 1.0).abs() < 0.10,
            "foam counts within 10%",
        );
        check(
            (w.bubble_fraction - b.bubble_fraction).abs() < 0.05,
            "bubbles within 5 points",
        );
        check(w.slip_rms > b.slip_rms, "livelier: more slip");
        check(w.clark_evans_r > b.clark_evans_r, "less clumped: higher R");
        if tornado {
            check(
                w.sector_ratio < b.sector_ratio,
                "more symmetric about the axis",
            );
        }
    }
    if failed.is_empty() {
        println!("the claim holds on every scene");
    } else {
        println!("the claim fails: {}", failed.join("; "));
        std::process::exit(1);
    }
}
