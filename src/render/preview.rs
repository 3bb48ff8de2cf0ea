//! Preview renderer of the paper's Sec. 4: every particle alpha-blended into a 3 x 3 pixel patch
//! (Eq. 16), back to front. Water (0.8, 0.5, 0.3), foam white, alpha 0.07.

use crate::error::{Error, Result};
use crate::foam::FoamSet;
use crate::math::camera::{Camera, ClipDepth};
use crate::math::Vec3;
use std::path::Path;
use std::str::FromStr;

/// Water particle colour (Sec. 4).
pub const WATER_COLOR: [f32; 3] = [0.8, 0.5, 0.3];
/// Foam particle colour (Sec. 4).
pub const FOAM_COLOR: [f32; 3] = [1.0, 1.0, 1.0];
/// c_a of Eq. 16.
pub const SPLAT_ALPHA: f32 = 0.07;
/// Fig. 15: foam advected without the angular term, in red.
pub const BASELINE_COLOR: [f32; 3] = [1.0, 0.0, 0.0];

/// How foam particles are coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorMode {
    /// Foam white (Fig. 10-13).
    Plain,
    /// Foam coloured by its angular speed (Fig. 14).
    AngularSpeed,
    /// Foam white, the baseline set red (Fig. 15).
    Comparison,
}

impl ColorMode {
    /// The name `from_str` accepts.
    pub fn name(self) -> &'static str {
        match self {
            ColorMode::Plain => "plain",
            ColorMode::AngularSpeed => "angular",
            ColorMode::Comparison => "comparison",
        }
    }
}

impl FromStr for ColorMode {
    type Err = Error;

    /// "plain", "angular" or "comparison" (ASCII case ignored).
    fn from_str(s: &str) -> Result<ColorMode> {
        let t = s.trim();
        [
            ColorMode::Plain,
            ColorMode::AngularSpeed,
            ColorMode::Comparison,
        ]
        .into_iter()
        .find(|m| m.name().eq_ignore_ascii_case(t))
        .ok_or_else(|| {
            Error::invalid(format!(
                "unknown colour mode {s:?}: choose one of plain, angular, comparison"
            ))
        })
    }
}

/// Linear RGB image, row-major, row 0 at the top, 3 floats per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<f32>,
}

impl Image {
    /// An image filled with `background`.
    pub fn new(width: u32, height: u32, background: [f32; 3]) -> Image {
        let n = width as usize * height as usize;
        let mut rgb = Vec::with_capacity(n * 3);
        for _ in 0..n {
            rgb.extend_from_slice(&background);
        }
        Image { width, height, rgb }
    }

    /// Colour at column `x`, row `y` (panics outside the image).
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) is outside the {} x {} image",
            self.width,
            self.height
        );
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// 8-bit RGB, each channel clamped to [0, 1] and rounded (NaN gives 0).
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.rgb
            .iter()
            .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
            .collect()
    }

    /// Writes the image as an 8-bit RGB PNG.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        super::write_rgb_png(path, self.width, self.height, &self.to_rgb8())
    }

    /// `left`, a black gap of `gap` columns, then `right` (Fig. 10-13 (a) | (b)); the shorter image
    /// is padded below with black.
    pub fn side_by_side(left: &Image, right: &Image, gap: u32) -> Image {
        let width = left.width + gap + right.width;
        let height = left.height.max(right.height);
        let mut out = Image::new(width, height, [0.0; 3]);
        for (src, x0) in [(left, 0), (right, left.width + gap)] {
            let row = src.width as usize * 3;
            for y in 0..src.height as usize {
                let d = (y * width as usize + x0 as usize) * 3;
                out.rgb[d..d + row].copy_from_slice(&src.rgb[y * row..(y + 1) * row]);
            }
        }
        out
    }
}

/// One particle to draw.
#[derive(Clone, Copy, Debug)]
pub struct Splat {
    pub x: Vec3,
    pub color: [f32; 3],
}

/// Eq. 16: splats back to front onto `image`, each blending `alpha` (clamped to [0, 1]) of its
/// colour into the 3 x 3 pixels around its projection. Equal depths draw in slice order; points
/// that are not finite, behind the camera or outside near..far are skipped. `image` should have
/// the camera's viewport size (pixels outside the image are clipped). At most u32::MAX splats.
pub fn splat(image: &mut Image, camera: &Camera, splats: &[Splat], alpha: f32) {
    draw(
        image,
        camera,
        splats.len(),
        |i| splats[i].x,
        |i| splats[i].color,
        alpha,
    );
}

/// Angular speed colour (Fig. 14): blue for none, through green to red at `scale` and above.
pub fn angular_color(speed: f32, scale: f32) -> [f32; 3] {
    let t = speed / scale;
    let c = super::heat(if t.is_nan() { 0.0 } else { t });
    [
        c[0] as f32 / 255.0,
        c[1] as f32 / 255.0,
        c[2] as f32 / 255.0,
    ]
}

/// What `render_frame` draws and how.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameStyle {
    pub mode: ColorMode,
    pub background: [f32; 3],
    /// c_a of Eq. 16.
    pub alpha: f32,
    pub draw_water: bool,
    /// Angular speed (rad/s) drawn red in `AngularSpeed` mode.
    pub angular_scale: f32,
}

impl Default for FrameStyle {
    fn default() -> Self {
        FrameStyle {
            mode: ColorMode::Plain,
            background: [0.0; 3],
            alpha: SPLAT_ALPHA,
            draw_water: true,
            angular_scale: 20.0,
        }
    }
}

/// Renders one frame at the camera's viewport: water splats (WATER_COLOR) then foam, all sorted
/// together back to front. Plain: foam white. AngularSpeed: foam coloured by `foam.angular_speed`
/// with `angular_color`. Comparison: `foam` white and `baseline` (if Some) red (BASELINE_COLOR).
pub fn render_frame(
    camera: &Camera,
    water: &[Vec3],
    foam: &FoamSet,
    baseline: Option<&FoamSet>,
    style: &FrameStyle,
) -> Image {
    let [w, h] = camera.viewport();
    let mut image = Image::new(w, h, style.background);
    let water: &[Vec3] = if style.draw_water { water } else { &[] };
    let empty = FoamSet::default();
    let baseline = match (style.mode, baseline) {
        (ColorMode::Comparison, Some(b)) => b,
        _ => &empty,
    };
    let (nw, nf) = (water.len(), foam.x.len());
    let pos = |i: usize| {
        if i < nw {
            water[i]
        } else if i < nw + nf {
            foam.x[i - nw]
        } else {
            baseline.x[i - nw - nf]
        }
    };
    let color = |i: usize| {
        if i < nw {
            WATER_COLOR
        } else if i < nw + nf {
            match style.mode {
                ColorMode::AngularSpeed => angular_color(
                    foam.angular_speed.get(i - nw).copied().unwrap_or(0.0),
                    style.angular_scale,
                ),
                ColorMode::Plain | ColorMode::Comparison => FOAM_COLOR,
            }
        } else {
            BASELINE_COLOR
        }
    };
    draw(
        &mut image,
        camera,
        nw + nf + baseline.x.len(),
        pos,
        color,
        style.alpha,
    );
    image
}

/// A particle that passed the camera tests: its depth, input index and centre pixel.
struct Key {
    depth: f32,
    index: u32,
    px: i32,
    py: i32,
}

/// Whether the clip-space depth of `x` is within the camera's near..far range.
fn in_depth_range(camera: &Camera, x: &Vec3) -> bool {
    let c = camera.clip(x);
    let w = if camera.is_perspective() { c.w } else { 1.0 };
    if w.is_nan() || w <= 0.0 {
        return false;
    }
    let z = c.z / w;
    match camera.desc.clip_depth {
        ClipDepth::NegOneToOne => (-1.0..=1.0).contains(&z),
        ClipDepth::ZeroToOne | ClipDepth::OneToZero => (0.0..=1.0).contains(&z),
    }
}

/// Eq. 16 over particles `0..n` given by position and colour.
fn draw(
    image: &mut Image,
    camera: &Camera,
    n: usize,
    pos: impl Fn(usize) -> Vec3,
    color: impl Fn(usize) -> [f32; 3],
    alpha: f32,
) {
    let a = if alpha.is_nan() {
        0.0
    } else {
        alpha.clamp(0.0, 1.0)
    };
    let (w, h) = (image.width as i64, image.height as i64);
    assert!(
        u32::try_from(n).is_ok(),
        "at most {} particles per call",
        u32::MAX
    );
    let mut keys: Vec<Key> = Vec::with_capacity(n);
    for index in 0..n {
        let x = pos(index);
        if !x.iter().all(|v| v.is_finite()) || !in_depth_range(camera, &x) {
            continue;
        }
        let Some(s) = camera.project(&x) else {
            continue;
        };
        let (fx, fy) = (s.x.floor(), s.y.floor());
        // The 3 x 3 patch touches the image only for centres in -1..=w, -1..=h (NaN fails).
        if fx >= -1.0 && fx <= w as f32 && fy >= -1.0 && fy <= h as f32 && s.z.is_finite() {
            keys.push(Key {
                depth: s.z,
                index: index as u32,
                px: fx as i32,
                py: fy as i32,
            });
        }
    }
    // Farthest first; (depth, index) is unique, so the unstable sort is deterministic.
    keys.sort_unstable_by(|p, q| q.depth.total_cmp(&p.depth).then(p.index.cmp(&q.index)));
    let keep = 1.0 - a;
    for k in &keys {
        let c = color(k.index as usize);
        let ac = [a * c[0], a * c[1], a * c[2]];
        let (px, py) = (k.px as i64, k.py as i64);
        for y in (py - 1).max(0)..=(py + 1).min(h - 1) {
            let row = y as usize * image.width as usize;
            for x in (px - 1).max(0)..=(px + 1).min(w - 1) {
                let i = (row + x as usize) * 3;
                let p = &mut image.rgb[i..i + 3];
                for ch in 0..3 {
                    p[ch] = ac[ch] + keep * p[ch];
                }
            }
        }
    }
}
