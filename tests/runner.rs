//! The `spume` command: every preset at the test-only tiny size for 20 frames, writing what it
//! promises; PLY files parse with the right counts and attributes; comparison mode; the APNG
//! animation; Ctrl-C.

#[path = "common/ply.rs"]
mod ply;

use std::path::{Path, PathBuf};
use std::process::Command;

fn spume() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spume"))
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spume-runner-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// One JSON number field of a stats line (the file is ours; a full JSON parser is not needed).
fn field(line: &str, name: &str) -> f64 {
    let key = format!("\"{name}\":");
    let at = line
        .find(&key)
        .unwrap_or_else(|| panic!("no {name} in {line}"))
        + key.len();
    let rest = &line[at..];
    let end = rest.find([',', '}']).unwrap();
    rest[..end].parse().unwrap()
}

/// The text of a line from the JSON object `key` on (its fields are then found first).
fn object<'a>(line: &'a str, key: &str) -> &'a str {
    let at = line
        .find(&format!("\"{key}\":{{"))
        .unwrap_or_else(|| panic!("no {key} object in {line}"));
    &line[at..]
}

/// No `.tmp` file left anywhere under `dir`.
fn assert_no_tmp(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()) {
        let p = e.path();
        if p.is_dir() {
            assert_no_tmp(&p);
        } else {
            assert!(
                !p.to_string_lossy().ends_with(".tmp"),
                "left behind: {}",
                p.display()
            );
        }
    }
}

/// RGB8 pixels of a PNG.
fn png_rgb(path: &Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The acTL frame count of an APNG and the RGB8 pixels of each of its frames.
fn apng_frames(path: &Path) -> (u32, Vec<Vec<u8>>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    // acTL is a chunk of its own before the image data.
    let at = bytes
        .windows(4)
        .position(|w| w == b"acTL")
        .expect("acTL chunk");
    assert!(at < bytes.windows(4).position(|w| w == b"IDAT").unwrap());
    let count = u32::from_be_bytes(bytes[at + 4..at + 8].try_into().unwrap());
    let mut r = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    assert_eq!(r.info().animation_control.unwrap().num_frames, count);
    let mut frames = Vec::new();
    let mut buf = vec![0; r.output_buffer_size()];
    while frames.len() < count as usize {
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        frames.push(buf[..info.buffer_size()].to_vec());
    }
    (count, frames)
}

fn stats(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("stats.jsonl"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

#[test]
fn every_preset_runs_20_tiny_frames_and_writes_what_it_promises() {
    let list = spume().arg("scenes").output().unwrap();
    assert!(list.status.success());
    let names: Vec<String> = String::from_utf8(list.stdout)
        .unwrap()
        .lines()
        .take_while(|l| !l.is_empty())
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect();
    assert_eq!(names.len(), spume::scene::presets::LIST.len());
    for name in &names {
        let dir = out_dir(name);
        let st = spume()
            .args([
                "run", name, "--tiny", "--frames", "20", "--png", "--ply", "--maps",
            ])
            .arg("--out")
            .arg(&dir)
            .args(["--threads", "2"])
            .status()
            .unwrap();
        assert!(st.success(), "{name}: exit {st}");
        let lines = stats(&dir);
        assert_eq!(lines.len(), 20, "{name}: one stats line per frame");
        for f in 1..=20u32 {
            for file in [
                format!("frame_{f:04}.png"),
                format!("maps/depth_{f:04}.png"),
                format!("maps/candidates_{f:04}.png"),
            ] {
                assert!(dir.join(&file).is_file(), "{name}: {file}");
            }
            let line = &lines[f as usize - 1];
            assert_eq!(field(line, "frame") as u32, f);
            let w = ply::read(dir.join(format!("water_{f:04}.ply"))).unwrap();
            let fo = ply::read(dir.join(format!("foam_{f:04}.ply"))).unwrap();
            assert_eq!(w.names(), ply::WATER_PROPS, "{name}");
            assert_eq!(fo.names(), ply::FOAM_PROPS, "{name}");
            assert_eq!(w.count as f64, field(line, "water"), "{name} frame {f}");
            assert_eq!(fo.count as f64, field(line, "foam"), "{name} frame {f}");
            // The foam's measures, of the same foam; no comparison set, no baseline measures.
            let m = object(line, "metrics");
            assert_eq!(fo.count as f64, field(m, "count"), "{name} frame {f}");
            for key in [
                "by_kind",
                "visible",
                "clark_evans_r",
                "slip_rms",
                "spread",
                "sectors",
            ] {
                assert!(m.contains(&format!("\"{key}\":")), "{name}: metrics.{key}");
            }
            assert!(
                m.contains("\"sector_ratio\":"),
                "{name}: metrics.sector_ratio"
            );
            assert!(!line.contains("metrics_baseline"), "{name}: no --compare");
            assert!(w.count > 0, "{name}: water exported");
            // Every position is finite and inside the scene's domain (with a cell of slack).
            for v in w
                .vec3s("x", "y", "z")
                .iter()
                .chain(fo.vec3s("x", "y", "z").iter())
            {
                assert!(
                    v.iter().all(|c| c.is_finite() && *c > -0.1 && *c < 2.1),
                    "{name}: {v:?}"
                );
            }
            assert!(fo.i64s("kind").iter().all(|k| (0..4).contains(k)));
        }
        // The PNG is the scene camera's size.
        let png = std::fs::read(dir.join("frame_0020.png")).unwrap();
        let (w, h) = (
            u32::from_be_bytes(png[16..20].try_into().unwrap()),
            u32::from_be_bytes(png[20..24].try_into().unwrap()),
        );
        assert_eq!((w, h), (160, 120), "{name}: the tiny size's viewport");
        assert!(dir.join("scene.toml").is_file());
        assert_no_tmp(&dir);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn compare_writes_both_foam_sets_and_the_side_by_side() {
    let dir = out_dir("compare");
    let o = spume()
        .args(["run", "dam-break", "--tiny", "--frames", "6", "--compare"])
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success());
    let lines = stats(&dir);
    let last = lines.last().unwrap();
    let b = ply::read(dir.join("foam_baseline_0006.ply")).unwrap();
    assert_eq!(b.count as f64, field(last, "foam_baseline"));
    // Both sets measured, each of its own foam, and the side-by-side table at the end.
    assert_eq!(field(object(last, "metrics"), "count"), field(last, "foam"));
    let mb = object(last, "metrics_baseline");
    assert_eq!(field(mb, "count"), b.count as f64);
    assert!(
        field(mb, "visible") > 0.0,
        "the camera sees the baseline foam"
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("with the method | baseline") && err.contains("Clark-Evans R"),
        "{err}"
    );
    assert!(b.count > 0, "the dam break makes foam by frame 6");
    let (w, h, rgb) = png_rgb(&dir.join("compare_0006.png"));
    assert_eq!(w, 2 * 160 + 4, "with | gap | without");
    // The two halves show the same water and different foam: they differ, but not everywhere.
    let half = |x0: u32| -> Vec<u8> {
        (0..h)
            .flat_map(|y| {
                let row = (y * w + x0) as usize * 3;
                rgb[row..row + 160 * 3].to_vec()
            })
            .collect()
    };
    let (a, b) = (half(0), half(164));
    let differ = a.iter().zip(&b).filter(|(p, q)| p != q).count();
    assert!(differ > 0, "with and without the method look the same");
    assert!(differ < a.len() / 2, "the halves should share their water");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_get_a_clear_error() {
    let o = spume().args(["run", "no-such-scene"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("tornado") && e.contains("no-such-scene"), "{e}");
    let o = spume()
        .args(["run", "tornado", "--frames", "x"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let o = spume()
        .args(["run", "tornado", "--bogus"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("--bogus"));
}

#[test]
fn ctrl_c_finishes_the_frame_and_leaves_complete_files() {
    let dir = out_dir("ctrlc");
    let mut child = spume()
        .args([
            "run",
            "dam-break",
            "--tiny",
            "--frames",
            "100000",
            "--ply",
            "--png",
        ])
        .arg("--out")
        .arg(&dir)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait for a few frames, then interrupt as a terminal would.
    let t = std::time::Instant::now();
    while !dir.join("stats.jsonl").exists() || stats(&dir).len() < 3 {
        assert!(t.elapsed().as_secs() < 120, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let st = child.wait().unwrap();
    assert_eq!(st.code(), Some(130), "interrupted runs exit with 130");
    let n = stats(&dir).len();
    assert!((3..100000).contains(&n));
    for f in 1..=n {
        ply::read(dir.join(format!("water_{f:04}.ply"))).unwrap();
        ply::read(dir.join(format!("foam_{f:04}.ply"))).unwrap();
    }
    assert!(!dir.join(format!("water_{:04}.ply", n + 1)).exists());
    // The animation announced 100000 frames; it now says (and holds) the n written.
    let (count, frames) = apng_frames(&dir.join("animation.png"));
    assert_eq!((count, frames.len()), (n as u32, n));
    assert_no_tmp(&dir);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_scene_output_table_chooses_what_is_written() {
    let dir = out_dir("output-table");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("s.toml");
    let target = dir.join("frames");
    std::fs::write(
        &scene,
        format!(
            "name = \"s\"\n[sim]\ndomain_max = [0.5, 0.5, 0.5]\nresolution = 16\n[run]\nframes = 2\n\
             [camera]\neye = [0.25, 0.4, 1.2]\ntarget = [0.25, 0.1, 0.25]\nviewport = [80, 60]\n\
             [output]\ndir = \"{}\"\npng = false\nply = true\n[[water]]\nmin = [0, 0, 0]\nmax = [0.2, 0.2, 0.5]\n",
            target.display()
        ),
    )
    .unwrap();
    let st = spume().arg("run").arg(&scene).status().unwrap();
    assert!(st.success());
    assert!(target.join("water_0002.ply").is_file());
    assert!(!target.join("frame_0002.png").exists(), "png = false");
    // A flag overrides the table: --png alone writes images and no particles.
    let _ = std::fs::remove_dir_all(&target);
    let st = spume()
        .arg("run")
        .arg(&scene)
        .arg("--png")
        .status()
        .unwrap();
    assert!(st.success());
    assert!(target.join("frame_0002.png").is_file());
    assert!(!target.join("water_0002.ply").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn png_runs_write_an_animation_of_every_frame() {
    // Plain: the APNG's frames are the frame PNGs.
    let dir = out_dir("animation");
    let st = spume()
        .args(["run", "dam-break", "--tiny", "--frames", "3", "--png"])
        .arg("--out")
        .arg(&dir)
        .status()
        .unwrap();
    assert!(st.success());
    let (count, frames) = apng_frames(&dir.join("animation.png"));
    assert_eq!((count, frames.len()), (3, 3));
    for (f, rgb) in frames.iter().enumerate() {
        let (w, h, want) = png_rgb(&dir.join(format!("frame_{:04}.png", f + 1)));
        assert_eq!((w, h), (160, 120));
        assert!(*rgb == want, "animation frame {} differs", f + 1);
    }
    assert_no_tmp(&dir);
    let _ = std::fs::remove_dir_all(&dir);

    // --compare: the side-by-side.
    let dir = out_dir("animation-compare");
    let st = spume()
        .args(["run", "dam-break", "--tiny", "--frames", "2", "--compare"])
        .arg("--out")
        .arg(&dir)
        .status()
        .unwrap();
    assert!(st.success());
    let (count, frames) = apng_frames(&dir.join("animation.png"));
    assert_eq!(count, 2);
    let (w, _, want) = png_rgb(&dir.join("compare_0002.png"));
    assert_eq!(w, 2 * 160 + 4);
    assert!(frames[1] == want, "the second frame is compare_0002.png");
    let _ = std::fs::remove_dir_all(&dir);

    // --no-animation, and --viewport sizes the frames (and the camera) as asked.
    let dir = out_dir("no-animation");
    let st = spume()
        .args(["run", "dam-break", "--tiny", "--frames", "1", "--png"])
        .args(["--no-animation", "--viewport", "200x150", "--out"])
        .arg(&dir)
        .status()
        .unwrap();
    assert!(st.success());
    assert!(!dir.join("animation.png").exists());
    let (w, h, _) = png_rgb(&dir.join("frame_0001.png"));
    assert_eq!((w, h), (200, 150));
    let _ = std::fs::remove_dir_all(&dir);
    for bad in ["200", "0x10", "ax3"] {
        let o = spume()
            .args(["run", "dam-break", "--tiny", "--viewport", bad])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("--viewport"));
    }
}
