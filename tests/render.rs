//! The preview renderer (Sec. 4, Eq. 16): where a particle lands, what colour Eq. 16 gives, the
//! back-to-front order, and the small image helpers.

use spume::ffi::{
    spume_camera_desc_init, spume_camera_look_at, spume_camera_project, SpumeCameraDesc,
    SPUME_ABI_VERSION, SPUME_OK,
};
use spume::foam::{FoamSet, SURFACE};
use spume::math::camera::{look_at, Camera, CameraDesc};
use spume::math::Vec3;
use spume::render::preview::{
    angular_color, render_frame, splat, ColorMode, FrameStyle, Image, Splat, BASELINE_COLOR,
    FOAM_COLOR, SPLAT_ALPHA, WATER_COLOR,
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
    look_at(
        Vec3::from(EYE),
        Vec3::from(TARGET),
        Vec3::y(),
        FOV,
        NEAR,
        FAR,
        [W, H],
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
fn water_and_foam_sort_together_and_comparison_draws_the_baseline_red() {
    let cam = camera();
    let water_near = at_pixel(&cam, 32.0, 24.0, 1.0);
    let foam_far = at_pixel(&cam, 32.0, 24.0, 6.0);
    let baseline_at = at_pixel(&cam, 8.0, 8.0, 3.0);
    let f = foam(&[foam_far], &[0.0]);
    let b = foam(&[baseline_at], &[0.0]);
    let style = FrameStyle {
        mode: ColorMode::Comparison,
        ..FrameStyle::default()
    };
    let img = render_frame(&cam, &[water_near], &f, Some(&b), &style);
    // Foam is farther, so drawn first even though water comes first in the input.
    let mix = [
        A * 0.8 + (1.0 - A) * A,
        A * 0.5 + (1.0 - A) * A,
        A * 0.3 + (1.0 - A) * A,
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
