//! `spume soak`: the soak run of `spume::soak`, printed.

use clap::Args;
use spume::soak::{self, Range};

pub const SOAK_HELP: &str = "\
soak steps a small scene (a 1 x 0.5 x 0.5 m tank at 1/16 m cells, a paddle turning at 2 rad/s,
an emitter pouring in, a kill box as an overflow, a 160 x 120 camera; dt 1/60 s) for --steps and
prints the live heap and resident memory after step min(2000, N/2) (the warm-up) and at the end,
the water and foam counts (min and max) and any step errors. Exits 1 if the live heap grows more
than 5% from the warm-up to the end (a leak), if resident memory grows more than 5% over the
second half after the warm-up (still growing: resident memory also moves with the allocator's
arenas, a few percent from the warm-up on a 9 MB process), if the largest counts in the second
half after warm-up exceed the first half's by more than 10% (+50), if a particle budget is
reached, or if a step fails.";

#[derive(Args)]
pub struct SoakArgs {
    /// Steps to run
    #[arg(long, value_name = "N", default_value_t = 20_000)]
    steps: u64,
    /// Worker threads
    #[arg(long, value_name = "N", default_value_t = 2)]
    threads: u32,
}

fn range(r: Range) -> String {
    format!("{}..{}", r.min, r.max)
}

pub fn soak(a: SoakArgs) -> Result<i32, String> {
    if !(10..=10_000_000).contains(&a.steps) {
        return Err("--steps must be in [10, 10000000]".into());
    }
    println!(
        "soak: {} steps of {:.4} s, {} workers",
        a.steps,
        soak::DT,
        a.threads
    );
    let every = (a.steps / 10).max(1);
    let r = soak::run(a.steps, a.threads, |i, st| {
        if i % every == 0 {
            println!(
                "  step {i:>8}: {} water, {} foam, RSS {:.1} MB",
                st.water.particles,
                st.foam.count,
                spume::stats::rss_mb()
            );
        }
    })
    .map_err(|e| e.message)?;
    println!(
        "heap after step {}: {:.3} MB; at the end: {:.3} MB ({:+.2}%)",
        r.warmup,
        r.heap_warm_mb,
        r.heap_end_mb,
        100.0 * r.heap_growth()
    );
    println!(
        "RSS after step {}: {:.1} MB; at step {}: {:.1} MB; at the end: {:.1} MB ({:+.2}% from the warm-up, {:+.2}% over the second half)",
        r.warmup,
        r.rss_warm_mb,
        r.mid(),
        r.rss_mid_mb,
        r.rss_end_mb,
        100.0 * r.rss_growth(),
        100.0 * r.rss_late_growth()
    );
    println!(
        "water: {} (after warm-up: {}, then {}); foam: {} (after warm-up: {}, then {})",
        range(r.water),
        range(r.water_halves[0]),
        range(r.water_halves[1]),
        range(r.foam),
        range(r.foam_halves[0]),
        range(r.foam_halves[1])
    );
    println!(
        "errors: {}, refused at a budget: {}, {:.1} s ({:.2} ms a step)",
        r.errors,
        r.refused,
        r.seconds,
        1e3 * r.seconds / r.steps as f64
    );
    let failures = r.failures();
    for f in &failures {
        eprintln!("spume soak: {f}");
    }
    if failures.is_empty() {
        println!("ok");
        Ok(0)
    } else {
        Ok(1)
    }
}
