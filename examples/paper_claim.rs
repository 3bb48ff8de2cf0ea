//! The paper's whole Sec. 5.2 claim on its scenes, at a size you choose (default preview), after
//! 2 s in comparison mode: livelier (more slip), less clumped (higher Clark-Evans R), as much foam
//! (within 10%) and as many bubbles (within 5 points), and for the tornado more symmetric foam
//! about the axis. Prints both sets' figures and exits 1 when any part of the claim fails.
//!
//! cargo run --release --example paper_claim [-- SIZE [PRESET ...]]

use spume::validation_claim::compare;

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
        let c = match compare(p, &size, 60, None) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("{p}: {e}");
                std::process::exit(2);
            }
        };
        let (w, b) = (c.with, c.baseline);
        println!("{p} ({size}, 2 s, {} water):", c.water);
        println!("  {:<28} {:>12} {:>12}", "", "with", "baseline");
        println!("  {:<28} {:>12.0} {:>12.0}", "foam", w.count, b.count);
        println!(
            "  {:<28} {:>12.3} {:>12.3}",
            "bubble fraction", w.bubble_fraction, b.bubble_fraction
        );
        println!(
            "  {:<28} {:>12.3} {:>12.3}",
            "Clark-Evans R", w.clark_evans_r, b.clark_evans_r
        );
        println!(
            "  {:<28} {:>12.3} {:>12.3}",
            "slip RMS (m/s)", w.slip_rms, b.slip_rms
        );
        println!(
            "  {:<28} {:>12.3} {:>12.3}",
            "spread (m)", w.spread, b.spread
        );
        println!(
            "  {:<28} {:>12.2} {:>12.2}",
            "sector max / min", w.sector_ratio, b.sector_ratio
        );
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
        if p == "tornado" {
            check(
                w.sector_ratio < b.sector_ratio,
                "more symmetric about the axis",
            );
        } else {
            check(w.clark_evans_r > b.clark_evans_r, "less clumped: higher R");
        }
    }
    if failed.is_empty() {
        println!("the claim holds on every scene");
    } else {
        println!("the claim fails: {}", failed.join("; "));
        std::process::exit(1);
    }
}
