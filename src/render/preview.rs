//! Preview renderer of the paper's Sec. 4: every particle alpha-blended into a 3 x 3 pixel patch
//! (Eq. 16), back to front. Water (0.8, 0.5, 0.3), foam white, alpha 0.07; `render_frame` draws
//! the foam over the water, dimmed only by the water more than `surface_depth` in front of it.

use crate::error::{Error, Result};
use crate::foam::FoamSet;
use crate::math::camera::{Camera, ClipDepth};
use crate::math::motion::MatrixLayout;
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
    let a = clamp01(alpha);
    for k in sorted_keys(image, camera, splats.len(), |i| splats[i].x) {
        let c = splats[k.index as usize].color;
        blend_patch(image, &k, |_| (c, a));
    }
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
    /// Water splats of a pixel less than this far (m) in front of a foam splat do not hide it.
    /// Default `DEFAULT_SURFACE_DEPTH`; callers set 2 water particle radii.
    pub surface_depth: f32,
}

/// Default `surface_depth` (m): 2 particle radii at 64 cells in a 1 m cube, 8 particles a cell.
pub const DEFAULT_SURFACE_DEPTH: f32 = 0.0135;

impl Default for FrameStyle {
    fn default() -> Self {
        FrameStyle {
            mode: ColorMode::Plain,
            background: [0.0; 3],
            alpha: SPLAT_ALPHA,
            draw_water: true,
            angular_scale: 20.0,
            surface_depth: DEFAULT_SURFACE_DEPTH,
        }
    }
}

impl FrameStyle {
    /// Alpha of a foam splat's pixel drawn over the water, `m` water splats of that pixel being
    /// more than `surface_depth` in front of it: a (1 - a)^m, what Eq. 16 lets through them.
    pub fn foam_alpha(&self, m: u32) -> f32 {
        let a = clamp01(self.alpha);
        a * (1.0 - a).powi(m.min(i32::MAX as u32) as i32)
    }
}

/// Renders one frame at the camera's viewport with Eq. 16 in two passes, so foam on the surface
/// is not buried under the water's splats at nearly its depth. 1: the water (WATER_COLOR) back
/// to front, counting at each pixel a foam splat covers the water splats more than
/// `surface_depth` in front of it (m). 2: the foam back to front over the water, each pixel with
/// alpha `FrameStyle::foam_alpha(m)`: foam on the surface (m = 0) in full, bubbles deeper down
/// as dim as the water in front makes them. Plain: foam white. AngularSpeed: foam coloured by
/// `foam.angular_speed` with `angular_color`. Comparison: `foam` white and `baseline` (if Some)
/// red (BASELINE_COLOR), sorted together.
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
    let nf = foam.x.len();
    let pos = |i: usize| {
        if i < nf {
            foam.x[i]
        } else {
            baseline.x[i - nf]
        }
    };
    let fk = sorted_keys(&image, camera, nf + baseline.x.len(), pos);
    let t = if style.surface_depth.is_nan() {
        0.0
    } else {
        style.surface_depth.max(0.0)
    };
    let mut cover = Coverage::new(&image, &fk, t);
    let a = clamp01(style.alpha);
    for k in sorted_keys(&image, camera, water.len(), |i| water[i]) {
        blend_patch(&mut image, &k, |i| {
            cover.water_at(i, k.depth);
            (WATER_COLOR, a)
        });
    }
    let m = cover.counts();
    let color = |i: usize| {
        if i >= nf {
            BASELINE_COLOR
        } else if style.mode == ColorMode::AngularSpeed {
            angular_color(
                foam.angular_speed.get(i).copied().unwrap_or(0.0),
                style.angular_scale,
            )
        } else {
            FOAM_COLOR
        }
    };
    let mut e = 0;
    for k in &fk {
        let c = color(k.index as usize);
        blend_patch(&mut image, k, |_| {
            e += 1;
            (c, style.foam_alpha(m[e - 1]))
        });
    }
    image
}

/// For every (foam splat, pixel) pair, in the order `blend_patch` visits them: how many water
/// splats at that pixel are nearer than the foam's depth less `t`. Memory grows with the foam
/// (9 entries a splat), not with the water.
struct Coverage {
    /// Per pixel: its first entry in `by_pixel` (u32::MAX: no foam there), entries end at the
    /// next pixel with foam.
    start: Vec<u32>,
    end: Vec<u32>,
    /// Entries grouped by pixel, each group sorted by threshold: (threshold, entry).
    by_pixel: Vec<(f32, u32)>,
    /// Difference array over `by_pixel`: a water splat adds 1 from its first deeper threshold.
    diff: Vec<u32>,
}

impl Coverage {
    fn new(image: &Image, fk: &[Key], t: f32) -> Coverage {
        let n = image.width as usize * image.height as usize;
        let mut count = vec![0u32; n];
        let mut entries: Vec<(u32, f32)> = Vec::with_capacity(fk.len() * 9);
        for k in fk {
            for_patch(image, k, |i| {
                count[i] += 1;
                entries.push((i as u32, k.depth - t));
            });
        }
        let (mut start, mut end) = (vec![u32::MAX; n], vec![0u32; n]);
        let mut at = 0u32;
        for i in 0..n {
            if count[i] > 0 {
                start[i] = at;
                at += count[i];
                end[i] = start[i];
            }
        }
        let mut by_pixel = vec![(0.0f32, 0u32); entries.len()];
        for (e, &(i, th)) in entries.iter().enumerate() {
            let i = i as usize;
            by_pixel[end[i] as usize] = (th, e as u32);
            end[i] += 1;
        }
        for i in 0..n {
            if start[i] != u32::MAX {
                by_pixel[start[i] as usize..end[i] as usize]
                    .sort_unstable_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
            }
        }
        Coverage {
            start,
            end,
            diff: vec![0; by_pixel.len() + 1],
            by_pixel,
        }
    }

    /// A water splat at `depth` covers pixel `i`.
    fn water_at(&mut self, i: usize, depth: f32) {
        if self.start[i] == u32::MAX {
            return;
        }
        let (s, e) = (self.start[i] as usize, self.end[i] as usize);
        let first = s + self.by_pixel[s..e].partition_point(|p| p.0 <= depth);
        if first < e {
            self.diff[first] = self.diff[first].wrapping_add(1);
            self.diff[e] = self.diff[e].wrapping_sub(1);
        }
    }

    /// The count per entry, in entry order.
    fn counts(&self) -> Vec<u32> {
        let mut out = vec![0u32; self.by_pixel.len()];
        let mut run = 0u32;
        for (j, &(_, e)) in self.by_pixel.iter().enumerate() {
            // Groups are contiguous and each group's diff sums to 0, so one running sum works.
            run = run.wrapping_add(self.diff[j]);
            out[e as usize] = run;
        }
        out
    }
}

/// The same camera at another viewport (e.g. `spume run --viewport`): the vertical view kept and
/// the projection's x row scaled by old / new aspect ratio, so pixels stay square and the same
/// aspect at twice the size sees the same picture at twice the resolution.
pub fn with_viewport(camera: &Camera, viewport: [u32; 2]) -> Result<Camera> {
    let mut d = camera.desc;
    let aspect = |v: [u32; 2]| v[0] as f64 / v[1] as f64;
    if viewport[0] > 0 && viewport[1] > 0 && viewport != d.viewport {
        let k = aspect(d.viewport) / aspect(viewport);
        let row0 = match d.layout {
            MatrixLayout::Default => [0, 4, 8, 12],
            MatrixLayout::Transposed => [0, 1, 2, 3],
        };
        for i in row0 {
            d.projection[i] = (d.projection[i] as f64 * k) as f32;
        }
    }
    d.viewport = viewport;
    Camera::new(d)
}

fn clamp01(v: f32) -> f32 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 1.0)
    }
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

/// Particles `0..n` that touch `image`, farthest first (equal depths in index order).
fn sorted_keys(image: &Image, camera: &Camera, n: usize, pos: impl Fn(usize) -> Vec3) -> Vec<Key> {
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
    keys
}

/// Calls `f` with the index of each pixel of the 3 x 3 patch around `k` inside the image, row by
/// row.
fn for_patch(image: &Image, k: &Key, mut f: impl FnMut(usize)) {
    let (w, h) = (image.width as i64, image.height as i64);
    let (px, py) = (k.px as i64, k.py as i64);
    for y in (py - 1).max(0)..=(py + 1).min(h - 1) {
        let row = y as usize * image.width as usize;
        for x in (px - 1).max(0)..=(px + 1).min(w - 1) {
            f(row + x as usize);
        }
    }
}

/// Eq. 16 over the 3 x 3 pixels around `k` (clipped to the image): p <- a c + (1 - a) p, with
/// (c, a) from `shade(pixel index)`, in `for_patch` order.
fn blend_patch(image: &mut Image, k: &Key, mut shade: impl FnMut(usize) -> ([f32; 3], f32)) {
    let (w, h) = (image.width as i64, image.height as i64);
    let (px, py) = (k.px as i64, k.py as i64);
    for y in (py - 1).max(0)..=(py + 1).min(h - 1) {
        let row = y as usize * image.width as usize;
        for x in (px - 1).max(0)..=(px + 1).min(w - 1) {
            let i = row + x as usize;
            let (c, a) = shade(i);
            let p = &mut image.rgb[i * 3..i * 3 + 3];
            for ch in 0..3 {
                p[ch] = a * c[ch] + (1.0 - a) * p[ch];
            }
        }
    }
}
