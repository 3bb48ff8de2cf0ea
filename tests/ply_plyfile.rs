//! Water caches written by another tool: Python's `plyfile` package (tests/data/plyfile_cache.py)
//! writes three dialects, and `read_water_ply` must read back exactly the values it stored.
//!
//! A missing python3, numpy or plyfile is a failure with the command to install them, not a pass.

use spume::io::ply::{cache_frames, read_water_ply};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const INSTALL: &str = "python3 -m pip install numpy plyfile";

fn show(out: &Output) -> String {
    format!(
        "exit status: {}\n--- stdout ---\n{}\n--- stderr ---\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Runs the script once per test process; returns the directory it wrote.
fn written() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ply_plyfile");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let check = Command::new("python3")
        .args(["-c", "import numpy, plyfile"])
        .output()
        .unwrap_or_else(|e| panic!("python3 not found ({e}): install Python 3, then `{INSTALL}`"));
    assert!(
        check.status.success(),
        "numpy or plyfile is missing for python3: run `{INSTALL}`\n{}",
        show(&check)
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/plyfile_cache.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(&dir)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 ({e}): install Python 3, then `{INSTALL}`"));
    assert!(
        out.status.success(),
        "{} failed:\n{}",
        script.display(),
        show(&out)
    );
    dir
}

/// What the script stored for one file: rows of `x y z vx vy vz` as f64, and ids if any.
struct Expected {
    rows: Vec<[f64; 6]>,
    ids: Option<Vec<u64>>,
}

fn expected(path: &Path) -> Expected {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let n: usize = lines.next().unwrap().parse().unwrap();
    let mut rows = Vec::new();
    let mut ids = Vec::new();
    for line in lines {
        let v: Vec<&str> = line.split(' ').collect();
        assert!(v.len() == 6 || v.len() == 7, "{line}");
        let mut row = [0.0; 6];
        for (r, s) in row.iter_mut().zip(&v) {
            *r = s.parse().unwrap();
        }
        rows.push(row);
        if let Some(id) = v.get(6) {
            ids.push(id.parse().unwrap());
        }
    }
    assert_eq!(rows.len(), n);
    assert!(ids.is_empty() || ids.len() == n);
    Expected {
        ids: (!ids.is_empty()).then_some(ids),
        rows,
    }
}

/// Reads `name.ply` and compares every value, bit for bit after rounding the stored value to f32.
fn check(dir: &Path, name: &str, n: usize, has_ids: bool) {
    let ply = dir.join(format!("{name}.ply"));
    let want = expected(&dir.join(format!("{name}.expected.txt")));
    let got = read_water_ply(&ply).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(got.positions.len(), n, "{name}");
    assert_eq!(want.rows.len(), n, "{name}");
    assert_eq!(got.velocities.len(), n, "{name}");
    for (k, row) in want.rows.iter().enumerate() {
        let p = got.positions[k];
        let v = got.velocities[k];
        let got_row = [p.x, p.y, p.z, v.x, v.y, v.z];
        for c in 0..6 {
            assert_eq!(
                got_row[c].to_bits(),
                (row[c] as f32).to_bits(),
                "{name}: vertex {k} component {c}: read {}, plyfile stored {}",
                got_row[c],
                row[c]
            );
        }
    }
    assert_eq!(got.ids.is_some(), has_ids, "{name}");
    assert_eq!(got.ids, want.ids, "{name}");
}

#[test]
fn plyfile_caches_read_back_exactly() {
    let dir = written();
    // binary_little_endian float32 `vx vy vz`, int32 `id`, an unused uchar, faces after.
    check(&dir, "le_float32", 5000, true);
    // ascii float64 `velocity_x ..`, faces (a list property) before the vertices.
    check(&dir, "ascii_float64", 300, false);
    // binary_big_endian, float64 positions, float32 `v_x ..`, uint16 `pid` first, faces before.
    check(&dir, "be_float64", 1000, true);

    // Spot checks that do not go through the expected files.
    let le = read_water_ply(&dir.join("le_float32.ply")).unwrap();
    assert_eq!(le.ids.as_ref().unwrap()[0], (1 << 31) - 1);
    let ascii = read_water_ply(&dir.join("ascii_float64.ply")).unwrap();
    assert_eq!(ascii.positions[0].x, 0.1f32);
    assert_eq!(ascii.positions[0].y.to_bits(), (-0.0f32).to_bits());
    let be = read_water_ply(&dir.join("be_float64.ply")).unwrap();
    let pids: Vec<u64> = (0..1000).map(|i| i * 65).collect();
    assert_eq!(be.ids, Some(pids));

    // The script's output directory holds three sequences of one file each: a pattern is needed.
    assert!(cache_frames(&dir).is_err());
    assert_eq!(
        cache_frames(&dir.join("le_float#.ply")).unwrap(),
        [dir.join("le_float32.ply")]
    );
}
