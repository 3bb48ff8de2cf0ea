//! The `spume` command line as a new user meets it: `--help`/`-h` on the command and on every
//! subcommand, `--version`, misspelt flags answered with the near one, usage errors with exit
//! code 2. Only `bench --json` runs a simulation (DB128 at its tiny size, 10 steps).

use std::process::{Command, Output};

fn spume(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spume"))
        .args(args)
        .output()
        .unwrap()
}

fn show(o: &Output) -> String {
    format!(
        "exit {}\n--- stdout ---\n{}\n--- stderr ---\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Runs `args`, expects exit 0, returns stdout.
fn help_of(args: &[&str]) -> String {
    let o = spume(args);
    assert_eq!(o.status.code(), Some(0), "spume {args:?}: {}", show(&o));
    String::from_utf8(o.stdout).unwrap()
}

/// Runs `args`, expects a usage error (exit 2), returns stderr.
fn usage_error(args: &[&str]) -> String {
    let o = spume(args);
    assert_eq!(o.status.code(), Some(2), "spume {args:?}: {}", show(&o));
    assert!(o.stdout.is_empty(), "spume {args:?}: {}", show(&o));
    String::from_utf8(o.stderr).unwrap()
}

const COMMANDS: [&str; 4] = ["run", "scenes", "bench", "foam"];

#[test]
fn help_lists_every_command_on_one_line() {
    for flag in ["--help", "-h"] {
        let h = help_of(&[flag]);
        for cmd in COMMANDS {
            assert!(
                h.lines()
                    .any(|l| l.trim_start().starts_with(cmd) && l.len() > cmd.len() + 4),
                "spume {flag}: no line for {cmd}\n{h}"
            );
        }
        assert!(h.contains("spume <command> --help"), "{h}");
        assert!(h.contains("--version"), "{h}");
    }
    // Without arguments: the same help, exit 0.
    assert_eq!(help_of(&[]), help_of(&["--help"]));
}

#[test]
fn every_subcommand_has_help_with_its_options() {
    let options: [(&str, &[&str]); 4] = [
        (
            "run",
            &[
                "--preview",
                "--paper",
                "--tiny",
                "--size",
                "--frames",
                "--fps",
                "--out",
                "--png",
                "--ply",
                "--maps",
                "--compare",
                "--color",
                "--threads",
                "--viewport",
                "--no-animation",
                "--checkpoint-every",
                "--resume",
            ],
        ),
        ("scenes", &["--help"]),
        (
            "bench",
            &[
                "--steps",
                "--preset",
                "--size",
                "--threads",
                "--host-water",
                "--particles",
                "--viewport",
            ],
        ),
        (
            "foam",
            &[
                "--fps",
                "--scene",
                "--eye",
                "--target",
                "--fov",
                "--viewport",
                "--cell-size",
                "--radius",
                "--frames",
                "--out",
                "--png",
                "--ply",
                "--compare",
                "--color",
                "--threads",
                "--no-animation",
            ],
        ),
    ];
    for (cmd, opts) in options {
        let short = help_of(&[cmd, "-h"]);
        let long = help_of(&[cmd, "--help"]);
        // `spume help <command>` is `spume <command> --help`.
        assert_eq!(help_of(&["help", cmd]), long, "spume help {cmd}");
        for h in [&short, &long] {
            assert!(h.contains(&format!("Usage: spume {cmd}")), "{cmd}:\n{h}");
            for o in opts {
                assert!(h.contains(o), "spume {cmd} help lacks {o}:\n{h}");
            }
        }
    }
    // --help carries the long description of what each command does.
    let run = help_of(&["run", "--help"]);
    for s in ["out/<scene>", "stats.jsonl", "animation.png", "Ctrl-C"] {
        assert!(run.contains(s), "run --help lacks {s}:\n{run}");
    }
    let foam = help_of(&["foam", "--help"]);
    for s in ["%04d", "velocity", "[camera]", "out/foam-<cache name>"] {
        assert!(foam.contains(s), "foam --help lacks {s}:\n{foam}");
    }
    let bench = help_of(&["bench", "--help"]);
    for s in ["bench --host-water", "Eq. 17", "400x300", "[default: 60]"] {
        assert!(bench.contains(s), "bench --help lacks {s}:\n{bench}");
    }
}

#[test]
fn version_is_the_crate_version() {
    let want = format!("spume {}\n", env!("CARGO_PKG_VERSION"));
    for flag in ["--version", "-V"] {
        assert_eq!(help_of(&[flag]), want, "spume {flag}");
    }
}

#[test]
fn a_misspelt_flag_suggests_the_near_one() {
    for (args, bad, near) in [
        (
            &["run", "tornado", "--framez", "3"][..],
            "--framez",
            "--frames",
        ),
        (&["bench", "--host-watr"][..], "--host-watr", "--host-water"),
        (
            &["foam", "c", "--fps", "30", "--scen", "s.toml"][..],
            "--scen",
            "--scene",
        ),
    ] {
        let e = usage_error(args);
        assert!(e.contains(&format!("unexpected argument '{bad}'")), "{e}");
        assert!(
            e.contains(&format!("a similar argument exists: '{near}'")),
            "{e}"
        );
    }
    let e = usage_error(&["bnech"]);
    assert!(e.contains("'bnech'") && e.contains("'bench'"), "{e}");
}

#[test]
fn usage_errors_exit_2_and_name_the_flag() {
    // One size at most.
    let e = usage_error(&["run", "tornado", "--tiny", "--paper"]);
    assert!(e.contains("--tiny") && e.contains("--paper"), "{e}");
    let e = usage_error(&["run", "tornado", "--preview", "--size", "base"]);
    assert!(e.contains("--preview") && e.contains("--size"), "{e}");
    // Values are checked where they are read.
    for (args, flag) in [
        (&["run", "tornado", "--frames", "x"][..], "--frames"),
        (&["run", "tornado", "--threads", "-"][..], "--threads"),
        (&["run", "tornado", "--viewport", "200"][..], "--viewport"),
        (&["run", "tornado", "--color", "red"][..], "--color"),
        (&["bench", "--steps", "many"][..], "--steps"),
        (&["foam", "c", "--fps", "30", "--eye", "1,2"][..], "--eye"),
    ] {
        let e = usage_error(args);
        assert!(e.contains(flag), "spume {args:?}: {e}");
    }
    // A scene or a cache is required; --fps for foam too.
    assert!(usage_error(&["run"]).contains("<PRESET|SCENE.toml>"));
    let e = usage_error(&["foam", "c", "--eye", "0,0,1", "--target", "0,0,0"]);
    assert!(e.contains("--fps"), "{e}");
    // --eye and --target go together; --particles and --viewport are --host-water's.
    assert!(usage_error(&["foam", "c", "--fps", "30", "--eye", "-1,0,2"]).contains("--target"));
    assert!(usage_error(&["bench", "--particles", "5000"]).contains("--host-water"));
    assert!(usage_error(&["bench", "--host-water", "--preset", "tornado"]).contains("--preset"));
    assert!(usage_error(&["scenes", "extra"]).contains("'extra'"));
    // Errors found after parsing keep the `spume:` prefix and exit 2.
    let e = usage_error(&["run", "no-such-scene"]);
    assert!(
        e.starts_with("spume: ") && e.contains("no-such-scene"),
        "{e}"
    );
    let e = usage_error(&["foam", "c", "--fps", "30"]);
    assert!(e.starts_with("spume: ") && e.contains("camera"), "{e}");
    let e = usage_error(&[
        "foam", "c", "--fps", "-3", "--eye", "0,0,1", "--target", "0,0,0",
    ]);
    assert!(e.starts_with("spume: --fps must be in (0, 10000]"), "{e}");
}

#[test]
fn colour_modes_ignore_case_and_flags_may_repeat() {
    // Accepted by the parser; the run then stops at the missing scene (exit 2, its own message).
    let e = usage_error(&[
        "run",
        "no-such-scene",
        "--color",
        "ANGULAR",
        "--tiny",
        "--tiny",
        "--frames",
        "1",
        "--frames=2",
    ]);
    assert!(
        e.starts_with("spume: ") && e.contains("no-such-scene"),
        "{e}"
    );
}

#[test]
fn bench_json_prints_one_object_per_configuration() {
    let o = spume(&[
        "bench",
        "--preset",
        "db128",
        "--tiny",
        "--steps",
        "10",
        "--threads",
        "1,2",
        "--preconditioner",
        "multigrid,mic0",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let runs = json_lines(&out);
    // workers x preconditioner, in that order.
    assert_eq!(runs.len(), 4, "{out}");
    let want = [(1, "multigrid"), (1, "mic0"), (2, "multigrid"), (2, "mic0")];
    for (r, (workers, pre)) in runs.iter().zip(want) {
        assert_eq!(r["preset"], "db128", "{r}");
        assert_eq!(r["size"], "tiny", "{r}");
        assert_eq!(r["grid"], serde_json::json!([16, 8, 8]), "{r}");
        assert_eq!(r["workers"], workers, "{r}");
        assert_eq!(r["preconditioner"], pre, "{r}");
        assert_eq!(
            (r["steps"].as_u64(), r["timed_steps"].as_u64()),
            (Some(10), Some(5))
        );
        assert!(r["median_s_per_step"].as_f64().unwrap() > 0.0, "{r}");
        let stages = r["stages_s"].as_object().unwrap();
        for key in [
            "water_step",
            "p2g",
            "pressure",
            "advection",
            "foam_maps",
            "angular",
        ] {
            assert!(stages[key].as_f64().unwrap() >= 0.0, "{key}: {r}");
        }
        assert!(r["pressure_iterations"].as_f64().unwrap() >= 1.0, "{r}");
        assert!(r["particles"].as_u64().unwrap() > 500, "{r}");
        assert!(r["foam"].is_u64(), "{r}");
        assert!(
            r["peak_rss_mb"].is_number() || r["peak_rss_mb"].is_null(),
            "{r}"
        );
    }
    // Deterministic: the worker count changes nothing but the times.
    for (a, b) in [(0, 2), (1, 3)] {
        for key in [
            "pressure_iterations",
            "pressure_iterations_max",
            "particles",
            "foam",
        ] {
            assert_eq!(runs[a][key], runs[b][key], "{key}");
        }
    }
}

#[test]
fn bench_alternate_runs_the_configurations_side_by_side() {
    // --alternate: one simulation per configuration (workers x vector unit), a step of each in
    // turn. The results depend on neither, so all four end with the same particles and foam.
    let o = spume(&[
        "bench",
        "--preset",
        "db128",
        "--tiny",
        "--steps",
        "10",
        "--threads",
        "1,2",
        "--vector-unit",
        "baseline,auto",
        "--alternate",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let runs = json_lines(&out);
    assert_eq!(runs.len(), 4, "{out}");
    let unit = |r: &serde_json::Value| r["vector_unit"].as_str().unwrap().to_string();
    for (r, workers) in runs.iter().zip([1, 1, 2, 2]) {
        assert_eq!(r["workers"], workers, "{r}");
        assert_eq!(
            (r["steps"].as_u64(), r["timed_steps"].as_u64()),
            (Some(10), Some(5)),
            "{r}"
        );
    }
    assert_eq!(unit(&runs[0]), "baseline", "{out}");
    assert!(
        ["avx2+fma", "baseline"].contains(&unit(&runs[1]).as_str()),
        "{out}"
    );
    for r in &runs[1..] {
        for key in ["particles", "foam", "pressure_iterations", "peak_rss_mb"] {
            assert_eq!(r[key], runs[0][key], "{key}: {out}");
        }
    }
    // Host water times one build at a time: refused, with the reason.
    let o = spume(&[
        "bench",
        "--host-water",
        "--steps",
        "10",
        "--vector-unit",
        "baseline,auto",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", show(&o));
    assert!(show(&o).contains("one --vector-unit"), "{}", show(&o));
}

#[test]
fn bench_preset_only_times_the_preset_alone_at_its_own_size() {
    // `realtime` defines no preview size: the default must fall back to its base, not fail; and
    // --preset-only must leave DB128 out.
    let o = spume(&[
        "bench",
        "--preset",
        "realtime",
        "--preset-only",
        "--tiny",
        "--steps",
        "10",
        "--threads",
        "1",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let runs = json_lines(&out);
    assert_eq!(runs.len(), 1, "{out}");
    assert_eq!(runs[0]["preset"], "realtime", "{out}");
    assert_eq!(runs[0]["size"], "tiny", "{out}");
    assert!(usage_error(&["bench", "--host-water", "--preset-only"]).contains("--preset-only"));
}

/// One JSON value per line of `out` (`bench --json`).
fn json_lines(out: &str) -> Vec<serde_json::Value> {
    out.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}
