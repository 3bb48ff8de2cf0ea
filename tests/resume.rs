//! `spume run --checkpoint-every K` and `--resume DIR` (issue 14, item 1): a run cut off after
//! its last checkpoint and resumed writes the same files as a run that was never stopped.

use std::path::{Path, PathBuf};
use std::process::Command;

fn spume() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spume"))
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spume-resume-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A scripted (rotating) emitter, foam from frame 1, both foam sets, every kind of output.
const RUN: [&str; 8] = [
    "run",
    "rotating-emitter",
    "--tiny",
    "--frames",
    "12",
    "--png",
    "--ply",
    "--compare",
];

fn run_ok(args: &[&str], out: Option<&Path>) -> String {
    let mut c = spume();
    c.args(args);
    if let Some(out) = out {
        c.arg("--out").arg(out);
    }
    let o = c.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{args:?}: {err}");
    err
}

/// stats.jsonl without the wall-clock timings (they differ run to run).
fn stats_without_timings(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("stats.jsonl")).unwrap();
    text.lines()
        .map(|l| {
            l.split(',')
                .filter(|f| {
                    !["wall_s", "step_ms", "water_ms", "angular_ms"]
                        .iter()
                        .any(|k| f.starts_with(&format!("\"{k}\":")))
                })
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_resumed_run_writes_what_an_uninterrupted_one_writes() {
    resumed_like_uninterrupted("same", &[], &[], "");
}

/// `--resume DIR --threads N`: a 2-worker run resumed on one worker writes the same files.
#[test]
fn a_run_resumed_on_other_workers_writes_the_same_files() {
    resumed_like_uninterrupted(
        "threads",
        &["--threads", "2"],
        &["--threads", "1"],
        "1 workers",
    );
}

/// Runs `RUN` + `run_extra` whole, and cut off during frame 12 then resumed with `resume_extra`
/// (its message must contain `says`), and compares what both wrote.
fn resumed_like_uninterrupted(tag: &str, run_extra: &[&str], resume_extra: &[&str], says: &str) {
    let (whole, cut) = (
        out_dir(&format!("whole-{tag}")),
        out_dir(&format!("cut-{tag}")),
    );
    let mut args = RUN.to_vec();
    args.extend(run_extra);
    run_ok(&args, Some(&whole));
    args.extend(["--checkpoint-every", "5"]);
    run_ok(&args, Some(&cut));
    // Cut off during frame 12, after the checkpoint at frame 10 and the files of frame 11: frame
    // 12 half written, no animation yet.
    for f in files(&cut) {
        if f.contains("_0012.") || f == "animation.png" {
            std::fs::remove_file(cut.join(&f)).unwrap();
        }
    }
    std::fs::write(cut.join("foam_0012.ply.tmp"), b"half").unwrap();
    std::fs::write(cut.join("animation.png.tmp"), b"half").unwrap();
    let mut resume = vec!["run", "--resume", cut.to_str().unwrap()];
    resume.extend(resume_extra);
    let err = run_ok(&resume, None);
    assert!(err.contains("resumed at frame 10 of 12"), "{err}");
    assert!(err.contains(says), "{err}");
    assert!(err.contains("2 frames in"), "{err}");
    // Every frame file and the animation, byte for byte; stats.jsonl but its timings.
    let names = files(&whole);
    assert!(names.contains(&"animation.png".to_string()));
    assert!(names.contains(&"compare_0012.png".to_string()));
    assert!(names.contains(&"foam_baseline_0012.ply".to_string()));
    for f in &names {
        if f == "stats.jsonl" {
            continue;
        }
        let (a, b) = (
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(cut.join(f)).unwrap_or_default(),
        );
        assert!(a == b, "{f} differs after resuming");
    }
    let s = stats_without_timings(&whole);
    assert_eq!(s.len(), 12);
    assert_eq!(stats_without_timings(&cut), s);
    // Only the checkpoint's two files and the .tmp files the resumed run replaced are extra.
    let extra: Vec<String> = files(&cut)
        .into_iter()
        .filter(|f| !names.contains(f))
        .collect();
    assert_eq!(extra, ["checkpoint.spumeckp", "resume.toml"]);
    for d in [whole, cut] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn ctrl_c_saves_a_checkpoint_at_the_frame_it_stops() {
    let dir = out_dir("ctrlc");
    let child = spume()
        .args(["run", "dam-break", "--tiny", "--frames", "100000", "--ply"])
        .args(["--checkpoint-every", "1000", "--out"])
        .arg(&dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t = std::time::Instant::now();
    let lines = || {
        std::fs::read_to_string(dir.join("stats.jsonl"))
            .map(|s| s.lines().count())
            .unwrap_or(0)
    };
    while lines() < 3 {
        assert!(t.elapsed().as_secs() < 120, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("spume run --resume"), "{err}");
    // The checkpoint is at the last frame written.
    let text = std::fs::read_to_string(dir.join("stats.jsonl")).unwrap();
    let last = text.lines().last().unwrap();
    let at = last.find("\"steps\":").unwrap() + 8;
    let steps: u64 = last[at..].split(',').next().unwrap().parse().unwrap();
    let sim = spume::Simulation::load(dir.join("checkpoint.spumeckp")).unwrap();
    assert_eq!(sim.stats().step, steps);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_errors_name_the_problem() {
    let dir = out_dir("errors");
    std::fs::create_dir_all(&dir).unwrap();
    let run = |args: &[&str]| {
        let o = spume().args(args).output().unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let d = dir.to_str().unwrap();
    let (code, err) = run(&["run", "--resume", d]);
    assert_eq!(code, Some(2));
    assert!(err.contains("resume.toml"), "{err}");
    let (code, err) = run(&["run", "dam-break", "--resume", d]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--resume"), "{err}");
    let (code, err) = run(&["run", "dam-break", "--checkpoint-every", "0"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--checkpoint-every"), "{err}");
    // Settings but no checkpoint yet; then a corrupt checkpoint.
    run_ok(
        &[
            "run",
            "dam-break",
            "--tiny",
            "--frames",
            "2",
            "--ply",
            "--checkpoint-every",
            "5",
        ],
        Some(&dir),
    );
    let (code, err) = run(&["run", "--resume", d]);
    assert_eq!(code, Some(2));
    assert!(err.contains("no checkpoint"), "{err}");
    std::fs::write(
        dir.join("checkpoint.spumeckp"),
        b"SPUMECKP and then nothing",
    )
    .unwrap();
    let (code, err) = run(&["run", "--resume", d]);
    assert_eq!(code, Some(2));
    assert!(err.contains("checkpoint.spumeckp"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
