//! Image writing: the screen maps as false-colour PNGs (the paper's Fig. 1 and Fig. 4: blue low,
//! red high; black where no water is seen), the preview renderer and its APNG animations.

pub mod animation;
pub mod preview;

use crate::error::{Error, ErrorKind, Result};
use crate::screen::{MapKind, ScreenMaps};
use std::path::Path;

/// Blue -> cyan -> green -> yellow -> red for t in [0, 1].
pub fn heat(t: f32) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0) * 4.0;
    let (r, g, b) = match t as u32 {
        0 => (0.0, t, 1.0),
        1 => (0.0, 1.0, 2.0 - t),
        2 => (t - 2.0, 1.0, 0.0),
        _ => (1.0, (4.0 - t).max(0.0), 0.0),
    };
    [(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8]
}

/// Writes RGB8 pixels (row 0 at the top) as a PNG.
pub fn write_rgb_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    let io = |e: std::io::Error| {
        Error::new(
            ErrorKind::Io,
            format!("cannot write {}: {e}", path.display()),
        )
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(|e| {
        Error::new(
            ErrorKind::Io,
            format!("cannot write {}: {e}", path.display()),
        )
    })?;
    w.write_image_data(rgb).map_err(|e| {
        Error::new(
            ErrorKind::Io,
            format!("cannot write {}: {e}", path.display()),
        )
    })
}

/// Writes one screen map as a false-colour PNG; values are scaled between their 2nd and 98th
/// percentiles over the nodes that see water (candidates: none, C, C* as black, blue, red).
pub fn write_map_png(maps: &ScreenMaps, kind: MapKind, path: &Path) -> Result<()> {
    let v = maps.view(kind);
    let seen: Vec<f32> = v
        .iter()
        .zip(&maps.depth)
        .filter(|(x, z)| z.is_finite() && x.is_finite())
        .map(|(x, _)| *x)
        .collect();
    let mut sorted = seen.clone();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let q = |f: f32| {
        sorted
            .get(((sorted.len() as f32 - 1.0) * f) as usize)
            .copied()
            .unwrap_or(0.0)
    };
    let (lo, hi) = (q(0.02), q(0.98));
    let mut rgb = Vec::with_capacity(v.len() * 3);
    for (x, z) in v.iter().zip(&maps.depth) {
        let px = if !z.is_finite() {
            [0, 0, 0]
        } else if kind == MapKind::Candidates {
            match *x as u32 {
                0 => [40, 40, 40],
                1 => [40, 90, 255],
                _ => [255, 40, 40],
            }
        } else {
            heat((x - lo) / (hi - lo).max(1e-30))
        };
        rgb.extend_from_slice(&px);
    }
    write_rgb_png(path, maps.nx as u32, maps.ny as u32, &rgb)
}
