//! `spume foam`: foam added to a water cache on disk. The cache is spume's own water (a 32^3
//! dam break written by `spume run --ply`), then the same frames rewritten by Python's `plyfile`
//! in another dialect (ASCII, double, `velocity_x` names, int ids, frames numbered without
//! padding): the foam must come out the same from both, and broken caches get clear errors.
//!
//! A missing python3, numpy or plyfile is a failure with the command to install them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const INSTALL: &str = "python3 -m pip install numpy plyfile";

fn spume() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spume"))
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("foam_cache")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn show(o: &Output) -> String {
    format!(
        "exit {}\n--- stdout ---\n{}\n--- stderr ---\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A dam break at 32^3 with a 320 x 240 camera, 12 frames at 30 fps.
const SCENE: &str = r#"
name = "cache-dam-break"
[sim]
domain_max = [1.0, 0.5, 0.5]
resolution = 32
[run]
dt = 0.006
fps = 30
frames = 12
[camera]
eye = [0.5, 0.55, 1.6]
target = [0.5, 0.12, 0.25]
fov_y = 45
viewport = [320, 240]
[[water]]
min = [0.0, 0.0, 0.0]
max = [0.3, 0.4, 0.5]
"#;

/// The last stats line's `"foam":` count.
fn last_foam(out: &Path) -> u64 {
    let text = std::fs::read_to_string(out.join("stats.jsonl")).unwrap();
    let line = text.lines().last().expect("stats.jsonl has lines");
    let at = line.find("\"foam\":").unwrap() + 7;
    let rest = &line[at..];
    rest[..rest.find([',', '}']).unwrap()].parse().unwrap()
}

fn foam_on(cache: &str, scene: &Path, out: &Path) -> Output {
    spume()
        .args([
            "foam",
            cache,
            "--fps",
            "30",
            "--threads",
            "2",
            "--png",
            "--ply",
        ])
        .arg("--scene")
        .arg(scene)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn foam_on_a_cache_in_two_dialects() {
    let base = dir("dialects");
    let scene = base.join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let own = base.join("own");
    let o = spume()
        .args(["run"])
        .arg(&scene)
        .args(["--size", "base", "--ply", "--threads", "2", "--out"])
        .arg(&own)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", show(&o));
    let own_foam = last_foam(&own);

    let conv = base.join("plyfile");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/plyfile_convert.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(&own)
        .arg(&conv)
        .output()
        .unwrap_or_else(|e| panic!("python3 not found ({e}): install Python 3, then `{INSTALL}`"));
    assert!(
        o.status.success(),
        "the plyfile converter failed (missing numpy or plyfile? `{INSTALL}`)\n{}",
        show(&o)
    );
    assert!(std::fs::read_to_string(conv.join("fluid.9.ply"))
        .unwrap()
        .starts_with("ply\nformat ascii 1.0"));

    let a = base.join("foam_own");
    let o = foam_on(&format!("{}/water_####.ply", own.display()), &scene, &a);
    assert!(o.status.success(), "{}", show(&o));
    let b = base.join("foam_plyfile");
    let o = foam_on(conv.to_str().unwrap(), &scene, &b);
    assert!(o.status.success(), "{}", show(&o));
    let (fa, fb) = (last_foam(&a), last_foam(&b));
    println!("foam after 12 frames: spume run {own_foam}, spume foam on its cache {fa}, on the plyfile cache {fb}");
    // The same water in both dialects (float32 values widened to double: exact), the same ids,
    // the same camera: the same foam, to the particle.
    assert_eq!(fa, fb);
    // One foam step per cache frame against the run's 6 substeps, and the grid velocity from
    // the particles (not the projected field): the same foam within 25%.
    assert!(own_foam > 100, "too little foam to compare: {own_foam}");
    let rel = (fa as f64 - own_foam as f64).abs() / own_foam as f64;
    assert!(rel < 0.25, "spume foam {fa} vs spume run {own_foam}");
    for f in [1, 12] {
        assert!(a.join(format!("foam_{f:04}.ply")).is_file());
        assert!(a.join(format!("frame_{f:04}.png")).is_file());
    }
    assert!(a.join("animation.png").is_file());
    // The host's water is not written back.
    assert!(!a.join("water_0001.ply").exists());
}

#[test]
fn broken_caches_get_errors_that_name_the_file() {
    let base = dir("broken");
    let write = |name: &str, text: &str| std::fs::write(base.join(name), text).unwrap();
    let frame = |n: usize| {
        let mut s = format!("ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nproperty float vx\nproperty float vy\nproperty float vz\nend_header\n");
        for i in 0..n {
            s += &format!("{} 0.1 0.2 0 0 0\n", 0.01 * i as f32);
        }
        s
    };
    write("w_1.ply", &frame(50));
    write("w_2.ply", &frame(50)[..150]);
    let cam = ["--eye", "0.5,0.5,2", "--target", "0.5,0.1,0.2"];
    let run = |pattern: &str, extra: &[&str]| {
        spume()
            .args(["foam", pattern, "--fps", "30", "--threads", "1"])
            .args(extra)
            .arg("--out")
            .arg(base.join("out"))
            .output()
            .unwrap()
    };
    let pat = format!("{}/w_#.ply", base.display());
    let o = run(&pat, &cam);
    assert_eq!(o.status.code(), Some(2), "{}", show(&o));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("w_2.ply"), "{e}");

    write(
        "novel_1.ply",
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n",
    );
    let o = run(&format!("{}/novel_#.ply", base.display()), &cam);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("novel_1.ply") && e.contains("velocity"), "{e}");

    let o = run(&pat, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("camera"));
    let o = run(&format!("{}/nothing_#.ply", base.display()), &cam);
    assert_eq!(o.status.code(), Some(2));
    let o = spume()
        .args(["foam", &pat, "--eye", "0,0,1", "--target", "0,0,0"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("--fps"));
}
