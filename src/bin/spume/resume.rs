//! `spume run --checkpoint-every K` and `--resume DIR`: the run's settings in DIR/resume.toml,
//! its state in DIR/checkpoint.spumeckp (every K frames), and what a resumed run picks up.

use serde::{Deserialize, Serialize};
use spume::render::animation::Animation;
use spume::render::preview::Image;
use std::path::{Path, PathBuf};

pub const CHECKPOINT: &str = "checkpoint.spumeckp";
pub const SETTINGS: &str = "resume.toml";

/// Everything a resumed run needs besides the simulation (written at the start of a run).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    pub scene: String,
    pub frames: u32,
    pub fps: f32,
    pub steps_per_frame: u32,
    pub dt: f32,
    pub png: bool,
    pub ply: bool,
    pub maps: bool,
    pub water_ply: bool,
    pub color: String,
    pub animation: bool,
    pub compare: bool,
    pub checkpoint_every: u32,
}

impl Settings {
    pub fn write(&self, dir: &Path) -> Result<(), String> {
        let text = toml::to_string(self).map_err(|e| format!("cannot write {SETTINGS}: {e}"))?;
        let text = format!(
            "# written by `spume run --checkpoint-every`; read by `spume run --resume {}`\n{text}",
            dir.display()
        );
        spume::io::write_atomic(&dir.join(SETTINGS), |p| {
            std::fs::write(p, text).map_err(|e| {
                spume::Error::new(
                    spume::ErrorKind::Io,
                    format!("cannot write {}: {e}", p.display()),
                )
            })
        })
        .map_err(|e| e.message)
    }

    pub fn read(dir: &Path) -> Result<Settings, String> {
        let path = dir.join(SETTINGS);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            format!(
                "--resume: cannot read {}: {e} (was {} run with --checkpoint-every?)",
                path.display(),
                dir.display()
            )
        })?;
        let s: Settings =
            toml::from_str(&text).map_err(|e| format!("{}: {}", path.display(), e.message()))?;
        if s.steps_per_frame == 0 || s.checkpoint_every == 0 || s.frames == 0 {
            return Err(format!(
                "{}: frames, steps_per_frame and checkpoint_every must be >= 1",
                path.display()
            ));
        }
        Ok(s)
    }
}

/// Where the checkpoint of a run in `dir` is.
pub fn checkpoint_path(dir: &Path) -> PathBuf {
    dir.join(CHECKPOINT)
}

/// Keeps the first `frames` lines of stats.jsonl (a run may have gone past its checkpoint).
pub fn trim_stats(dir: &Path, frames: u32) -> Result<(), String> {
    let path = dir.join("stats.jsonl");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("--resume: cannot read {}: {e}", path.display()))?;
    let lines: Vec<&str> = text.lines().take(frames as usize).collect();
    if lines.len() < frames as usize {
        return Err(format!(
            "--resume: {} has {} lines, the checkpoint is at frame {frames}",
            path.display(),
            lines.len()
        ));
    }
    let mut kept = lines.join("\n");
    if !kept.is_empty() {
        kept.push('\n');
    }
    std::fs::write(&path, kept).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Adds the frames already written (`name_0001.png` ..) to a fresh animation.
pub fn replay_frames(
    anim: &mut Animation,
    dir: &Path,
    name: &str,
    frames: u32,
) -> Result<(), String> {
    for frame in 1..=frames {
        let path = dir.join(format!("{name}_{frame:04}.png"));
        let img = read_rgb_png(&path).map_err(|e| format!("--resume: {}: {e}", path.display()))?;
        anim.add(&img).map_err(|e| e.message)?;
    }
    Ok(())
}

/// An 8-bit RGB PNG as an image (exact: `to_rgb8` gives the same bytes back).
fn read_rgb_png(path: &Path) -> Result<Image, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut r = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|e| e.to_string())?;
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).map_err(|e| e.to_string())?;
    if info.color_type != png::ColorType::Rgb || info.bit_depth != png::BitDepth::Eight {
        return Err("not an 8-bit RGB PNG as spume writes them".into());
    }
    buf.truncate(info.buffer_size());
    Ok(Image {
        width: info.width,
        height: info.height,
        rgb: buf.iter().map(|&b| b as f32 / 255.0).collect(),
    })
}
