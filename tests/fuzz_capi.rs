//! Fuzzing the C API on stable Rust (issue 14, item 3): proptest generates byte strings that
//! `tests/fuzz/harness.rs` decodes into sequences of C API calls with valid and hostile arguments
//! and checks call by call (see there for the invariants). Failing inputs are shrunk; their seeds
//! go to `tests/fuzz/capi.proptest-regressions` and the shrunk bytes to `tests/fuzz/corpus/`,
//! which every run replays; timed runs also replay the corpus of the coverage-guided target
//! (`fuzz/corpus/capi/`) before their random cases.
//!
//! ```text
//! cargo test --test fuzz_capi                                     # 100 cases, fixed seed
//! SPUME_FUZZ_SECONDS=300 cargo test --test fuzz_capi -- --nocapture   # CI: 5 minutes, new seed
//! SPUME_FUZZ_SECONDS=3600 nice -n 10 cargo test --test fuzz_capi -- --nocapture   # an hour
//! SPUME_FUZZ_SEED=1234 ...            # replay a run's seed (printed at its start)
//! PROPTEST_CASES=500 ...              # cases per batch (default 100)
//! SPUME_FUZZ_REPLAY=file SPUME_FUZZ_TRACE=1 cargo test --test fuzz_capi committed -- --nocapture
//! SPUME_FUZZ_HANG_SECONDS=120 ...     # one input running longer fails the run (default 120)
//! ```
//!
//! A hang is a failure too: an input that runs past `SPUME_FUZZ_HANG_SECONDS` is written to
//! `tests/fuzz/corpus/hang-*` and the process exits with status 1 (it cannot be shrunk).

#[path = "fuzz/harness.rs"]
mod harness;

use proptest::collection::vec;
use proptest::prelude::any;
use proptest::test_runner::{
    Config, FileFailurePersistence, RngAlgorithm, TestCaseError, TestError, TestRng, TestRunner,
};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const REGRESSIONS: &str = "tests/fuzz/capi.proptest-regressions";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn env_num<T: std::str::FromStr>(name: &str) -> Option<T> {
    std::env::var(name).ok().map(|v| {
        v.trim()
            .parse()
            .unwrap_or_else(|_| panic!("{name} = {v:?} is not a number"))
    })
}

/// Ends the process, the input saved, when one input runs too long: a hang would otherwise spend
/// CI's whole time and name nothing.
#[derive(Clone)]
struct Watchdog {
    current: Arc<Mutex<Option<Watched>>>,
}

/// The input running: since when, its name, its bytes.
type Watched = (Instant, String, Vec<u8>);

impl Watchdog {
    fn start() -> Watchdog {
        let limit = Duration::from_secs_f64(env_num("SPUME_FUZZ_HANG_SECONDS").unwrap_or(120.0));
        let w = Watchdog {
            current: Arc::new(Mutex::new(None)),
        };
        let current = w.current.clone();
        std::thread::spawn(move || loop {
            std::thread::sleep(Duration::from_millis(500));
            let g = current.lock().unwrap_or_else(|e| e.into_inner());
            let Some((t, what, data)) = &*g else {
                continue;
            };
            if t.elapsed() > limit {
                let saved = save_input("hang", data).map_or_else(
                    |e| format!("could not be saved: {e}"),
                    |name| format!("written to {name}: commit it with the fix"),
                );
                eprintln!(
                    "fuzz_capi: {what} has run for {:.0} s (SPUME_FUZZ_HANG_SECONDS {:.0}): a hang; the input is {saved}",
                    t.elapsed().as_secs_f64(),
                    limit.as_secs_f64()
                );
                eprintln!("{}", hex_line("hanging", data));
                std::process::exit(1);
            }
        });
        w
    }

    /// Runs `f`, watched, as the input `data` (`what` names it in the report).
    fn watch<R>(&self, what: impl FnOnce() -> String, data: &[u8], f: impl FnOnce() -> R) -> R {
        *self.current.lock().unwrap_or_else(|e| e.into_inner()) =
            Some((Instant::now(), what(), data.to_vec()));
        let r = f();
        *self.current.lock().unwrap_or_else(|e| e.into_inner()) = None;
        r
    }
}

/// The input as one line that a CI log keeps (`xxd -r -p` turns the hex back into the file).
fn hex_line(what: &str, data: &[u8]) -> String {
    let hex: String = data.iter().map(|b| format!("{b:02x}")).collect();
    format!("fuzz_capi: {what} input ({} bytes, hex): {hex}", data.len())
}

/// Writes `data` to `tests/fuzz/corpus/{kind}-{hash}`, returning that path (from the root).
fn save_input(kind: &str, data: &[u8]) -> std::io::Result<String> {
    let name = format!("tests/fuzz/corpus/{kind}-{:016x}", fnv(data));
    let path = root().join(&name);
    std::fs::create_dir_all(path.parent().unwrap())?;
    std::fs::write(path, data)?;
    Ok(name)
}

/// Committed inputs in `dirs` (sorted).
fn corpus_files(dirs: &[&str]) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in dirs {
        let Ok(rd) = std::fs::read_dir(root().join(dir)) else {
            continue;
        };
        for e in rd.flatten() {
            if e.path().is_file() {
                files.push(e.path());
            }
        }
    }
    files.sort();
    files
}

/// Runs the inputs of `files` (until `budget` is spent, if given); a failing one is named.
fn replay(files: &[PathBuf], budget: Option<f64>, dog: &Watchdog) -> (harness::Tally, usize) {
    let t0 = Instant::now();
    let mut total = harness::Tally::default();
    let mut n = 0;
    for f in files {
        if budget.is_some_and(|b| t0.elapsed().as_secs_f64() > b) {
            break;
        }
        n += 1;
        let data = std::fs::read(f).unwrap();
        let t = dog
            .watch(
                || f.display().to_string(),
                &data,
                || std::panic::catch_unwind(|| harness::run(&data)),
            )
            .unwrap_or_else(|_| panic!("{} fails (see the panic above)", f.display()));
        total.add(&t);
    }
    (total, n)
}

/// The shrunk failures (`tests/fuzz/corpus/`), or SPUME_FUZZ_REPLAY=file alone (a libFuzzer
/// artifact, say; SPUME_FUZZ_TRACE=1 prints each call with its status and time).
#[test]
fn committed_failures_replay_clean() {
    let files = match std::env::var_os("SPUME_FUZZ_REPLAY") {
        Some(f) => vec![PathBuf::from(f)],
        None => corpus_files(&["tests/fuzz/corpus"]),
    };
    let t0 = Instant::now();
    let (t, _) = replay(&files, None, &Watchdog::start());
    println!(
        "replay: {} inputs, {} C calls ({} OK), {} simulations, {} steps in {:.1} s",
        files.len(),
        t.calls,
        t.ok,
        t.created,
        t.steps,
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn c_api_survives_random_call_sequences() {
    let seconds: Option<f64> = env_num("SPUME_FUZZ_SECONDS");
    let seed: u64 = env_num("SPUME_FUZZ_SEED").unwrap_or_else(|| match seconds {
        // Timed runs explore: a new seed each time (printed, so that a run can be replayed).
        Some(_) => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as u64,
        None => 0x5eed_f00d,
    });
    let batch: u32 = env_num("PROPTEST_CASES").unwrap_or(100);
    println!(
        "fuzz_capi: seed {seed}, {batch} cases per batch, {}",
        seconds.map_or("one batch".to_string(), |s| format!("for {s} s"))
    );
    let t0 = Instant::now();
    let dog = Watchdog::start();
    let total = RefCell::new(harness::Tally::default());
    if seconds.is_some() {
        // Timed runs first replay the coverage-guided corpus (fuzz/corpus/capi: thousands of
        // inputs, too many for the default run), for at most a third of their time.
        let files = corpus_files(&["fuzz/corpus/capi"]);
        let (t, n) = replay(&files, seconds.map(|s| s / 3.0), &dog);
        println!(
            "fuzz_capi: replayed {n} of {} corpus inputs ({} C calls) in {:.0} s",
            files.len(),
            t.calls,
            t0.elapsed().as_secs_f64()
        );
    }
    let execs = RefCell::new(0u64);
    let mut batches = 0u64;
    loop {
        let config = Config {
            cases: batch,
            failure_persistence: Some(Box::new(FileFailurePersistence::Direct(REGRESSIONS))),
            max_shrink_iters: 1024,
            max_shrink_time: 120_000,
            ..Config::default()
        };
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&seed.to_le_bytes());
        key[8..16].copy_from_slice(&batches.to_le_bytes());
        let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &key);
        let mut runner = TestRunner::new_with_rng(config, rng);
        let r = runner.run(&vec(any::<u8>(), 0..700), |data| {
            let n = {
                let mut e = execs.borrow_mut();
                *e += 1;
                *e
            };
            let what = || format!("case {n} of seed {seed}");
            let t = dog.watch(what, &data, || harness::run(&data));
            // Determinism: every fourth case runs twice and must end with the same hashes.
            if n % 4 == 0 {
                let again = dog.watch(what, &data, || harness::run(&data));
                if again.final_hashes != t.final_hashes {
                    return Err(TestCaseError::fail(format!(
                        "the same calls gave different state hashes: {:x?} then {:x?}",
                        t.final_hashes, again.final_hashes
                    )));
                }
            }
            total.borrow_mut().add(&t);
            Ok(())
        });
        batches += 1;
        if let Err(e) = r {
            // The reason only: the input goes to its file and to one hex line, not to a list of
            // hundreds of lines after it.
            let why = match &e {
                TestError::Fail(why, data) => {
                    let name = save_input("fail", data).unwrap();
                    eprintln!("shrunk input written to {name}: commit it with the fix");
                    eprintln!("{}", hex_line("failing", data));
                    format!("test failed: {why}")
                }
                TestError::Abort(why) => format!("aborted: {why}"),
            };
            panic!("fuzz_capi (seed {seed}, batch {}): {why}", batches - 1);
        }
        if seconds.is_none_or(|s| t0.elapsed().as_secs_f64() >= s) {
            break;
        }
    }
    let t = total.borrow();
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "fuzz_capi: {} cases ({} batches) in {:.0} s: {} C calls ({:.0}/s), {} OK; {} simulations, {} steps",
        execs.borrow(),
        batches,
        secs,
        t.calls,
        t.calls as f64 / secs,
        t.ok,
        t.created,
        t.steps
    );
    let names = [
        "OK",
        "NULL_ARGUMENT",
        "INVALID_ARGUMENT",
        "ABI_MISMATCH",
        "NOT_FOUND",
        "CAPACITY_EXCEEDED",
        "BUFFER_TOO_SMALL",
        "IO",
        "PANICKED",
        "POISONED",
        "NUMERICAL",
        "other",
    ];
    let by: Vec<String> = names
        .iter()
        .zip(t.by_status)
        .filter(|(_, n)| *n > 0)
        .map(|(s, n)| format!("{s} {n}"))
        .collect();
    println!("fuzz_capi: statuses: {}", by.join(", "));
    let calls: Vec<String> = t
        .by_call
        .iter()
        .map(|(k, (n, ok))| format!("{k} {ok}/{n}"))
        .collect();
    println!("fuzz_capi: OK / made per call: {}", calls.join(", "));
}

fn fnv(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}
