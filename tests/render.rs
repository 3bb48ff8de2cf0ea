//! The preview renderer (Sec. 4, Eq. 16): where a particle lands, what colour Eq. 16 gives, the
//! back-to-front order, foam composited over the water by its depth behind the water's front, the
//! viewport override, the APNG writer and the small image helpers.

use spume::ffi::{
    spume_camera_desc_init, spume_camera_look_at, spume_camera_project, SpumeCameraDesc,
    SPUME_ABI_VERSION, SPUME_OK,
};
use spume::foam::{FoamSet, SURFACE};
use spume::math::camera::{look_at, Camera, CameraDesc};
use spume::math::Vec3;
use spume::render::animation::Animation;
use spume::render::preview::{
    angular_color, render_frame, splat, with_viewport, ColorMode, FrameStyle, Image, Splat,
    BASELINE_COLOR, FOAM_COLOR, SPLAT_ALPHA, WATER_COLOR,
};

const A: f32 = SPLAT_ALPHA;
const W: u32 = 64;
const H: u32 = 48;
const EYE: [f32; 3] = [0.2, 0.3, 3.0];
const TARGET: [f32; 3] = [0.0, 0.0, 0.0];
const FOV: f32 = 0.9;
const NEAR: f32 = 0.1;
const FAR: f32 = 10.0;

fn desc() -> CameraDesc {
    desc_at([W, H])
}

/// The test camera at another viewport.
fn desc_at(viewport: [u32; 2]) -> CameraDesc {
    look_at(
        Vec3::from(EYE),
        Vec3::from(TARGET),
        Vec3::y(),
        FOV,
        NEAR,
        FAR,
        viewport,
    )
    .unwrap()
}

fn camera() -> Camera {
    Camera::new(desc()).unwrap()
}

/// The same camera through the C API, as a C host would build it.
fn c_camera() -> SpumeCameraDesc {
    let mut c = std::mem::MaybeUninit::<SpumeCameraDesc>::zeroed();
    // SAFETY: c is a writable SpumeCameraDesc of the size passed; eye, target and up point at
    // three floats each.
    unsafe {
        let p = c.as_mut_ptr();
        let size = std::mem::size_of::<SpumeCameraDesc>();
        assert_eq!(spume_camera_desc_init(p, SPUME_ABI_VERSION, size), SPUME_OK);
        let up = [0.0f32, 1.0, 0.0];
        let s = spume_camera_look_at(
            p,
            EYE.as_ptr(),
            TARGET.as_ptr(),
            up.as_ptr(),
            FOV,
            NEAR,
            FAR,
            W,
            H,
        );
        assert_eq!(s, SPUME_OK);
        c.assume_init()
    }
}

/// spume_camera_project of a world point.
fn c_project(cam: &SpumeCameraDesc, x: Vec3) -> [f32; 3] {
    let world = [x.x, x.y, x.z];
    let mut out = [f32::NAN; 3];
    // SAFETY: cam is an initialised desc; world and out hold three floats.
    let s = unsafe { spume_camera_project(cam, world.as_ptr(), out.as_mut_ptr()) };
    assert_eq!(s, SPUME_OK);
    out
}

fn foam(points: &[Vec3], speeds: &[f32]) -> FoamSet {
    let n = points.len();
    FoamSet {
        x: points.to_vec(),
        v: vec![Vec3::zeros(); n],
        life: vec![1.0; n],
        kind: vec![SURFACE; n],
        label: vec![SURFACE; n],
        angular_speed: speeds.to_vec(),
        id: (0..n as u64).collect(),
        spin: vec![Vec3::zeros(); n],
    }
}

fn foam_only() -> FrameStyle {
    FrameStyle {
        draw_water: false,
        ..FrameStyle::default()
    }
}

fn close(a: [f32; 3], b: [f32; 3], tol: f32) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol)
}

fn scale(c: [f32; 3], s: f32) -> [f32; 3] {
    [c[0] * s, c[1] * s, c[2] * s]
}

/// Checks every pixel: `inside(x, y)` gives the expected colour there, `None` for untouched.
fn check_image(img: &Image, bg: [f32; 3], expect: impl Fn(i64, i64) -> Option<[f32; 3]>) {
    for y in 0..img.height {
        for x in 0..img.width {
            let want = expect(x as i64, y as i64).unwrap_or(bg);
            let got = img.pixel(x, y);
            assert!(
                close(got, want, 1e-6),
                "pixel ({x}, {y}) is {got:?}, want {want:?}"
            );
        }
    }
}

/// 3 x 3 patch membership around the centre pixel (cx, cy).
fn in_patch(x: i64, y: i64, cx: i64, cy: i64) -> bool {
    (x - cx).abs() <= 1 && (y - cy).abs() <= 1
}

/// A world point that projects to the middle of pixel (px, py) at `depth`.
fn at_pixel(cam: &Camera, px: f32, py: f32, depth: f32) -> Vec3 {
    cam.unproject(&Vec3::new(px + 0.5, py + 0.5, depth))
}

#[test]
fn c_look_at_matches_rust_look_at() {
    let c = c_camera();
    let d = desc();
    assert_eq!(c.view, d.view);
    assert_eq!(c.projection, d.projection);
    assert_eq!([c.viewport_width, c.viewport_height], [W, H]);
}

#[test]
fn one_foam_particle_lands_where_spume_camera_project_says() {
    let cam = camera();
    let p = Vec3::new(0.13, -0.07, 0.2);
    let s = c_project(&c_camera(), p);
    let r = cam.project(&p).unwrap();
    assert!(close(s, r.into(), 1e-5), "C {s:?} vs Rust {r}");
    let (cx, cy) = (s[0].floor() as i64, s[1].floor() as i64);
    // Well inside, so the whole patch is drawn (and the test is not about clipping).
    assert!((2..W as i64 - 2).contains(&cx) && (2..H as i64 - 2).contains(&cy));

    let img = render_frame(&cam, &[], &foam(&[p], &[0.0]), None, &foam_only());
    assert_eq!((img.width, img.height), (W, H));
    // Eq. 16 on black: p = a * 1 + (1 - a) * 0 = a in each channel, only in the 3 x 3 patch.
    check_image(&img, [0.0; 3], |x, y| {
        in_patch(x, y, cx, cy).then_some([A; 3])
    });
    assert!((img.pixel(cx as u32, cy as u32)[0] - 0.07).abs() < 1e-6);
}

#[test]
fn n_overlapping_splats_follow_the_closed_form() {
    let cam = camera();
    let p = at_pixel(&cam, 20.0, 30.0, 2.5);
    const N: i32 = 5;
    let mut img = Image::new(W, H, [0.0; 3]);
    let splats = vec![
        Splat {
            x: p,
            color: FOAM_COLOR
        };
        N as usize
    ];
    splat(&mut img, &cam, &splats, A);
    // Eq. 16 with c = 1 from p_0 = 0: p_k = a + (1 - a) p_(k-1), so 1 - p_k = (1 - a)(1 - p_(k-1))
    // and 1 - p_N = (1 - a)^N: p_N = 1 - (1 - a)^N (0.3043 for a = 0.07, N = 5).
    let want = 1.0 - (1.0 - A as f64).powi(N);
    let want = want as f32;
    check_image(&img, [0.0; 3], |x, y| {
        in_patch(x, y, 20, 30).then_some([want; 3])
    });
    // A single splat would give a; the closed form is clearly different from it.
    assert!(want > 4.0 * A);
}

#[test]
fn water_particle_once_on_black_is_alpha_times_water_colour() {
    let cam = camera();
    let p = at_pixel(&cam, 40.0, 10.0, 3.0);
    let img = render_frame(
        &cam,
        &[p],
        &FoamSet::default(),
        None,
        &FrameStyle::default(),
    );
    let want = [0.07 * 0.8, 0.07 * 0.5, 0.07 * 0.3];
    assert!(close(scale(WATER_COLOR, A), want, 1e-7));
    check_image(&img, [0.0; 3], |x, y| {
        in_patch(x, y, 40, 10).then_some(want)
    });
    // Without water drawing the frame stays black.
    let none = render_frame(&cam, &[p], &FoamSet::default(), None, &foam_only());
    check_image(&none, [0.0; 3], |_, _| None);
}

#[test]
fn back_to_front_whatever_the_input_order() {
    let cam = camera();
    let far = at_pixel(&cam, 30.0, 20.0, 5.0);
    let near = at_pixel(&cam, 30.0, 20.0, 1.5);
    for q in [far, near] {
        let s = cam.project(&q).unwrap();
        assert_eq!((s.x.floor(), s.y.floor()), (30.0, 20.0));
    }
    let white = Splat {
        x: far,
        color: FOAM_COLOR,
    };
    let red = Splat {
        x: near,
        color: [1.0, 0.0, 0.0],
    };
    // Far white first: a * white, then near red over it: a * red + (1 - a) * a * white.
    // Front to back would give green and blue a, not (1 - a) a.
    let want = [A + (1.0 - A) * A, (1.0 - A) * A, (1.0 - A) * A];
    for order in [[white, red], [red, white]] {
        let mut img = Image::new(W, H, [0.0; 3]);
        splat(&mut img, &cam, &order, A);
        check_image(&img, [0.0; 3], |x, y| {
            in_patch(x, y, 30, 20).then_some(want)
        });
    }
}

#[test]
fn equal_depths_draw_in_input_order() {
    let cam = camera();
    let p = at_pixel(&cam, 10.0, 10.0, 2.0);
    let c1 = [0.0, 1.0, 0.0];
    let c2 = [0.0, 0.0, 1.0];
    let mut img = Image::new(W, H, [0.0; 3]);
    splat(
        &mut img,
        &cam,
        &[Splat { x: p, color: c1 }, Splat { x: p, color: c2 }],
        A,
    );
    // c1 first, c2 on top.
    let want = [0.0, (1.0 - A) * A, A];
    check_image(&img, [0.0; 3], |x, y| {
        in_patch(x, y, 10, 10).then_some(want)
    });
}

#[test]
fn foam_far_behind_water_is_drawn_after_it_faded_and_comparison_draws_the_baseline_red() {
    let cam = camera();
    let water_near = at_pixel(&cam, 32.0, 24.0, 1.0);
    let foam_far = at_pixel(&cam, 32.0, 24.0, 6.0);
    let baseline_at = at_pixel(&cam, 8.0, 8.0, 3.0);
    let f = foam(&[foam_far], &[0.0]);
    let b = foam(&[baseline_at], &[0.0]);
    let style = FrameStyle {
        mode: ColorMode::Comparison,
        surface_depth: 1.0,
        ..FrameStyle::default()
    };
    let img = render_frame(&cam, &[water_near], &f, Some(&b), &style);
    // The water first (though nearer), then the foam over it with the alpha Eq. 16 lets through
    // the one water splat more than surface_depth in front: a (1 - a).
    let af = A * (1.0 - A);
    assert!((style.foam_alpha(1) - af).abs() < 1e-9);
    let mix = [
        af + (1.0 - af) * A * 0.8,
        af + (1.0 - af) * A * 0.5,
        af + (1.0 - af) * A * 0.3,
    ];
    check_image(&img, [0.0; 3], |x, y| {
        if in_patch(x, y, 32, 24) {
            Some(mix)
        } else if in_patch(x, y, 8, 8) {
            Some(scale(BASELINE_COLOR, A))
        } else {
            None
        }
    });
    // Plain mode ignores the baseline.
    let plain = render_frame(&cam, &[], &f, Some(&b), &foam_only());
    check_image(&plain, [0.0; 3], |x, y| {
        in_patch(x, y, 32, 24).then_some([A; 3])
    });
}

/// A 2 cm thick layer of water on pixel (30, 20): 20 particles 1 mm apart from depth 2 m.
fn water_layer(cam: &Camera) -> Vec<Vec3> {
    (0..20)
        .map(|j| at_pixel(cam, 30.0, 20.0, 2.0 + 0.001 * j as f32))
        .collect()
}

#[test]
fn foam_just_behind_the_water_front_is_drawn_over_the_water() {
    let cam = camera();
    let water = water_layer(&cam);
    // 1 cm behind the front: within the default surface_depth (1.35 cm), with 10 water particles
    // in front of it.
    let style = FrameStyle::default();
    assert!(0.01 < style.surface_depth);
    let f = at_pixel(&cam, 30.0, 20.0, 2.01);
    let wet = render_frame(&cam, &water, &FoamSet::default(), None, &style);
    let img = render_frame(&cam, &water, &foam(&[f], &[0.0]), None, &style);
    let (w, p) = (wet.pixel(30, 20), img.pixel(30, 20));
    // Drawn in full over the water: p = a + (1 - a) water in every channel.
    for c in 0..3 {
        assert!(
            (p[c] - (A + (1.0 - A) * w[c])).abs() < 1e-6,
            "{p:?} over {w:?}"
        );
    }
    // Whiter than the water alone by at least 0.045 in blue (a (1 - 0.23) = 0.054 here).
    assert!(p[2] - w[2] >= 0.045, "{p:?} vs {w:?}");
    // One sort of water and foam together buries it under the 10 splats in front (about 0.029).
    let mut all: Vec<Splat> = water
        .iter()
        .map(|&x| Splat {
            x,
            color: WATER_COLOR,
        })
        .collect();
    all.push(Splat {
        x: f,
        color: FOAM_COLOR,
    });
    let mut sorted = Image::new(W, H, [0.0; 3]);
    splat(&mut sorted, &cam, &all, A);
    assert!(sorted.pixel(30, 20)[2] - w[2] < 0.035);
    // Spray in front of the water is drawn in full too.
    let spray = at_pixel(&cam, 30.0, 20.0, 1.5);
    let img = render_frame(&cam, &water, &foam(&[spray], &[0.0]), None, &style);
    assert!((img.pixel(30, 20)[2] - (A + (1.0 - A) * w[2])).abs() < 1e-6);
}

#[test]
fn foam_deep_behind_many_water_layers_is_faded() {
    let cam = camera();
    let style = FrameStyle::default();
    let t = style.surface_depth;
    // 40 layers 5 mm apart from 2 m: the front is at 2 m.
    let layers = |j: i32| 0.005 * j as f32;
    let water: Vec<Vec3> = (0..40)
        .map(|j| at_pixel(&cam, 30.0, 20.0, 2.0 + layers(j)))
        .collect();
    let wet = render_frame(&cam, &water, &FoamSet::default(), None, &style);
    let w = wet.pixel(30, 20)[2];
    let gain = |behind: f32| {
        let f = at_pixel(&cam, 30.0, 20.0, 2.0 + behind);
        let img = render_frame(&cam, &water, &foam(&[f], &[0.0]), None, &style);
        img.pixel(30, 20)[2] - w
    };
    // m = the layers more than t in front of the foam; its alpha over the water is a (1 - a)^m.
    let m = |behind: f32| (0..40).filter(|&j| layers(j) < behind - t).count() as i32;
    assert_eq!((m(0.5 * t), m(2.0 * t), m(0.2)), (0, 3, 38));
    let (surface, two, deep) = (gain(0.5 * t), gain(2.0 * t), gain(0.2));
    let want = |m: i32| A * (1.0 - A).powi(m) * (1.0 - w);
    assert!((surface - want(0)).abs() < 1e-5, "{surface}");
    assert!((two - want(3)).abs() < 1e-5, "{two}");
    assert!((deep - want(38)).abs() < 1e-5, "{deep}");
    // 20 cm down (38 layers in front) it is under a tenth of the surface foam's gain.
    assert!(deep < 0.1 * surface, "{deep} vs {surface}");
    // And a deep bubble where no water is drawn in front is not faded.
    let alone = render_frame(
        &cam,
        &[],
        &foam(&[at_pixel(&cam, 30.0, 20.0, 2.2)], &[0.0]),
        None,
        &style,
    );
    assert!((alone.pixel(30, 20)[2] - A).abs() < 1e-6);
}

#[test]
fn foam_alpha_follows_the_documented_rule() {
    let s = FrameStyle::default();
    assert_eq!(s.foam_alpha(0), A);
    assert!((s.foam_alpha(1) - A * (1.0 - A)).abs() < 1e-9);
    assert!((s.foam_alpha(5) - A * (1.0 - A).powi(5)).abs() < 1e-9);
    assert!(s.foam_alpha(u32::MAX) < 1e-30);
    let none = FrameStyle {
        alpha: f32::NAN,
        ..s
    };
    assert_eq!(none.foam_alpha(0), 0.0);
}

#[test]
fn render_frame_does_not_depend_on_input_order() {
    let cam = camera();
    let mut water: Vec<Vec3> = (0..30)
        .map(|j| at_pixel(&cam, 20.0 + (j % 5) as f32, 20.0, 2.0 + 0.003 * j as f32))
        .collect();
    let mut pts: Vec<Vec3> = (0..12)
        .map(|j| at_pixel(&cam, 19.0 + (j % 7) as f32, 21.0, 1.99 + 0.01 * j as f32))
        .collect();
    let mut speeds: Vec<f32> = (0..12).map(|j| j as f32).collect();
    let style = FrameStyle {
        mode: ColorMode::AngularSpeed,
        angular_scale: 11.0,
        ..FrameStyle::default()
    };
    let a = render_frame(&cam, &water, &foam(&pts, &speeds), None, &style);
    water.reverse();
    pts.reverse();
    speeds.reverse();
    let b = render_frame(&cam, &water, &foam(&pts, &speeds), None, &style);
    assert_eq!(a, b);
    assert!(a.rgb.iter().any(|&v| v > 0.0));
}

#[test]
fn with_viewport_keeps_the_view_and_scales_the_pixels() {
    let cam = camera();
    let p = Vec3::new(0.13, -0.07, 0.2);
    let s = cam.project(&p).unwrap();
    // Twice the size, same aspect: the same picture at twice the pixels.
    let big = with_viewport(&cam, [2 * W, 2 * H]).unwrap();
    assert_eq!(big.viewport(), [2 * W, 2 * H]);
    let b = big.project(&p).unwrap();
    assert!((b.x - 2.0 * s.x).abs() < 1e-3 && (b.y - 2.0 * s.y).abs() < 1e-3);
    assert!((b.z - s.z).abs() < 1e-5);
    // Another aspect: as if the look-at camera had been built at that viewport.
    let wide = with_viewport(&cam, [100, 40]).unwrap();
    let direct = Camera::new(desc_at([100, 40])).unwrap();
    for q in [p, Vec3::new(-0.4, 0.3, -0.5), Vec3::zeros()] {
        let (u, v) = (wide.project(&q).unwrap(), direct.project(&q).unwrap());
        assert!((u - v).norm() < 1e-3, "{u} vs {v}");
    }
    assert!(with_viewport(&cam, [0, 10]).is_err());
}

#[test]
fn an_animation_stopped_early_says_how_many_frames_it_has() {
    let dir = std::env::temp_dir().join(format!("spume_render_anim_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("a.png");
    // Announced 5 at 30 fps, 3 added (a run stopped by Ctrl-C).
    let mut a = Animation::new(&path, 5, 30.0).unwrap();
    let greys = [0.2f32, 0.5, 0.8];
    for g in greys {
        a.add(&Image::new(4, 3, [g; 3])).unwrap();
    }
    assert!(a.add(&Image::new(5, 3, [0.0; 3])).is_err(), "another size");
    assert!(!path.exists(), "written through a .tmp until finish");
    assert_eq!(a.finish().unwrap(), 3);
    assert!(!dir.join("a.png.tmp").exists());
    let mut r = png::Decoder::new(std::fs::File::open(&path).unwrap())
        .read_info()
        .unwrap();
    let actl = r.info().animation_control.unwrap();
    assert_eq!((actl.num_frames, actl.num_plays), (3, 0));
    let mut buf = vec![0; r.output_buffer_size()];
    for g in greys {
        r.next_frame(&mut buf).unwrap();
        let fc = r.info().frame_control.unwrap();
        assert_eq!((fc.delay_num, fc.delay_den), (1, 30));
        assert_eq!(buf[0], (g * 255.0).round() as u8);
    }
    assert!(r.next_frame(&mut buf).is_err(), "only 3 frames");
    // Dropped without finish (an error in the run): no file, no .tmp.
    let other = dir.join("b.png");
    let mut b = Animation::new(&other, 2, 30.0).unwrap();
    b.add(&Image::new(4, 3, [0.0; 3])).unwrap();
    drop(b);
    assert!(!other.exists() && !dir.join("b.png.tmp").exists());
    assert!(Animation::new(&other, 0, 30.0).is_err());
    assert!(Animation::new(&other, 2, 0.0).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn angular_mode_colours_foam_by_its_speed() {
    assert_eq!(angular_color(0.0, 20.0), [0.0, 0.0, 1.0]);
    assert_eq!(angular_color(10.0, 20.0), [0.0, 1.0, 0.0]);
    assert_eq!(angular_color(20.0, 20.0), [1.0, 0.0, 0.0]);
    assert_eq!(angular_color(1e9, 20.0), [1.0, 0.0, 0.0]);
    assert_eq!(angular_color(f32::NAN, 20.0), [0.0, 0.0, 1.0]);
    let cam = camera();
    let slow = at_pixel(&cam, 10.0, 10.0, 2.0);
    let fast = at_pixel(&cam, 50.0, 30.0, 2.0);
    let style = FrameStyle {
        mode: ColorMode::AngularSpeed,
        draw_water: false,
        angular_scale: 4.0,
        ..FrameStyle::default()
    };
    let img = render_frame(&cam, &[], &foam(&[slow, fast], &[0.0, 4.0]), None, &style);
    check_image(&img, [0.0; 3], |x, y| {
        if in_patch(x, y, 10, 10) {
            Some([0.0, 0.0, A])
        } else if in_patch(x, y, 50, 30) {
            Some([A, 0.0, 0.0])
        } else {
            None
        }
    });
}

#[test]
fn background_is_blended_under_the_splat() {
    let cam = camera();
    let bg = [0.2, 0.4, 0.6];
    let p = at_pixel(&cam, 5.0, 40.0, 2.0);
    let style = FrameStyle {
        background: bg,
        ..foam_only()
    };
    let img = render_frame(&cam, &[], &foam(&[p], &[0.0]), None, &style);
    let want = [
        A + (1.0 - A) * 0.2,
        A + (1.0 - A) * 0.4,
        A + (1.0 - A) * 0.6,
    ];
    check_image(&img, bg, |x, y| in_patch(x, y, 5, 40).then_some(want));
}

#[test]
fn a_centre_just_off_screen_still_draws_its_edge_pixels() {
    let cam = camera();
    // Centre pixel column -1: only column 0 of the patch is on screen.
    let left = at_pixel(&cam, -1.0, 12.0, 2.0);
    assert!(!cam.sees(&left));
    // Centre pixel row H: only row H - 1 is on screen.
    let below = at_pixel(&cam, 33.0, H as f32, 2.0);
    // Centre two pixels off: nothing on screen.
    let gone = at_pixel(&cam, W as f32 + 1.0, 5.0, 2.0);
    let mut img = Image::new(W, H, [0.0; 3]);
    let white = |x| Splat {
        x,
        color: FOAM_COLOR,
    };
    splat(&mut img, &cam, &[white(left), white(below), white(gone)], A);
    check_image(&img, [0.0; 3], |x, y| {
        (in_patch(x, y, -1, 12) || in_patch(x, y, 33, H as i64)).then_some([A; 3])
    });
}

#[test]
fn behind_beyond_and_non_finite_particles_draw_nothing() {
    let cam = camera();
    let eye = Vec3::from(EYE);
    let ahead = at_pixel(&cam, 20.0, 20.0, 2.0);
    let behind = eye - (ahead - eye);
    assert!(cam.project(&behind).is_none());
    let too_far = at_pixel(&cam, 20.0, 20.0, FAR * 1.5);
    let too_near = at_pixel(&cam, 20.0, 20.0, NEAR * 0.5);
    let bad = [
        Vec3::new(f32::NAN, 0.0, 0.0),
        Vec3::new(0.0, f32::INFINITY, 0.0),
        Vec3::new(0.0, 0.0, f32::NEG_INFINITY),
    ];
    let mut points = vec![behind, too_far, too_near];
    points.extend_from_slice(&bad);
    let speeds = vec![0.0; points.len()];
    let img = render_frame(&cam, &points, &foam(&points, &speeds), None, &foam_only());
    check_image(&img, [0.0; 3], |_, _| None);

    // Mixed with one visible particle, only that one is drawn.
    points.insert(3, ahead);
    let mut img = Image::new(W, H, [0.0; 3]);
    let splats: Vec<Splat> = points
        .iter()
        .map(|&x| Splat {
            x,
            color: FOAM_COLOR,
        })
        .collect();
    splat(&mut img, &cam, &splats, A);
    check_image(&img, [0.0; 3], |x, y| {
        in_patch(x, y, 20, 20).then_some([A; 3])
    });
}

#[test]
fn side_by_side_places_both_and_pads_black() {
    let left = Image::new(3, 2, [0.1, 0.2, 0.3]);
    let right = Image::new(4, 5, [0.9, 0.8, 0.7]);
    let both = Image::side_by_side(&left, &right, 2);
    assert_eq!((both.width, both.height), (3 + 2 + 4, 5));
    assert_eq!(both.rgb.len(), 9 * 5 * 3);
    check_image(&both, [0.0; 3], |x, y| {
        if x < 3 && y < 2 {
            Some([0.1, 0.2, 0.3])
        } else if x >= 5 {
            Some([0.9, 0.8, 0.7])
        } else {
            None
        }
    });
    let swapped = Image::side_by_side(&right, &left, 0);
    assert_eq!((swapped.width, swapped.height), (7, 5));
    assert_eq!(swapped.pixel(4, 1), [0.1, 0.2, 0.3]);
    assert_eq!(swapped.pixel(4, 2), [0.0; 3]);
}

#[test]
fn colour_mode_names_parse_and_errors_list_the_choices() {
    for m in [
        ColorMode::Plain,
        ColorMode::AngularSpeed,
        ColorMode::Comparison,
    ] {
        assert_eq!(m.name().parse::<ColorMode>().unwrap(), m);
    }
    assert_eq!(
        "angular".parse::<ColorMode>().unwrap(),
        ColorMode::AngularSpeed
    );
    assert_eq!(" Plain ".parse::<ColorMode>().unwrap(), ColorMode::Plain);
    for bad in ["", "red", "angularspeed"] {
        let e = bad.parse::<ColorMode>().unwrap_err();
        assert_eq!(e.kind, spume::ErrorKind::InvalidArgument);
        for name in ["plain", "angular", "comparison"] {
            assert!(e.message.contains(name), "{bad:?}: {}", e.message);
        }
    }
}

#[test]
fn rgb8_clamps_and_rounds_and_png_is_written() {
    let mut img = Image::new(2, 1, [0.0; 3]);
    img.rgb
        .copy_from_slice(&[-0.5, 0.5, 1.5, 0.07, f32::NAN, 1.0]);
    assert_eq!(img.to_rgb8(), vec![0, 128, 255, 18, 0, 255]);
    let path = std::env::temp_dir().join(format!("spume_render_test_{}.png", std::process::id()));
    img.write_png(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
}
