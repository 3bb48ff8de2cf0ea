//! Scene files: errors name file, line and field; unknown fields are refused; presets build;
//! scripted motion moves solids; the C API loads a file.

use spume::scene::{presets, Scene};
use std::path::PathBuf;

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("spume-scenes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn err_of(name: &str, text: &str) -> String {
    err_at_size(name, text, None)
}

fn err_at_size(name: &str, text: &str, size: Option<&str>) -> String {
    let p = write(name, text);
    let e = Scene::from_file(&p)
        .and_then(|s| s.build(size).map(|_| ()))
        .expect_err("the scene must be refused");
    println!("{}", e.message);
    assert!(
        e.message.contains(&p.display().to_string()),
        "error names the file: {}",
        e.message
    );
    e.message
}

const BASE: &str = "[sim]\ndomain_max = [0.5, 0.5, 0.5]\nresolution = 16\n";

#[test]
fn a_malformed_value_names_file_line_and_field() {
    let m = err_of(
        "bad_type.toml",
        &format!(
            "{BASE}\n[[solid]]\ntype = \"sphere\"\ncenter = [0.2, 0.2, 0.2]\nradius = \"big\"\n"
        ),
    );
    // The bad value is on line 8 of the file.
    assert!(m.contains(":8:"), "{m}");
    assert!(m.contains("solid[0].radius"), "{m}");
}

#[test]
fn a_syntax_error_names_the_line() {
    let m = err_of("syntax.toml", &format!("{BASE}[foam]\nalpha = \n"));
    assert!(m.contains(":5:"), "{m}");
}

#[test]
fn an_unknown_field_is_refused() {
    let m = err_of("unknown.toml", &format!("{BASE}\n[foam]\nalpah = 10.0\n"));
    assert!(m.contains(":6:"), "{m}");
    assert!(m.contains("alpah"), "{m}");
    // A field of another solid type is refused too, not ignored.
    let m = err_of(
        "wrong_kind.toml",
        &format!("{BASE}\n[[solid]]\ntype = \"box\"\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\nradius = 2\n"),
    );
    assert!(m.contains("solid[0].radius"), "{m}");
    assert!(m.contains(":9:"), "{m}");
}

#[test]
fn an_invalid_value_found_when_building_names_its_line() {
    // An inverted box: parsed fine, refused when built, located at its table.
    let m = err_of(
        "inverted.toml",
        &format!("{BASE}\n[[water]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.2, 0.2, 0.2]\n\n[[water]]\nmin = [0.3, 0.0, 0.0]\nmax = [0.1, 0.2, 0.2]\n"),
    );
    assert!(m.contains("water[1]"), "{m}");
    assert!(m.contains(":9:"), "{m}");
    let m = err_of("alpha.toml", &format!("{BASE}\n[foam]\nalpha = -1.0\n"));
    assert!(m.contains("foam.alpha") && m.contains(":6:"), "{m}");
}

#[test]
fn an_unknown_size_lists_the_defined_ones() {
    let s = Scene::preset("tornado").unwrap();
    let e = s.build(Some("huge")).err().expect("no such size");
    assert!(
        e.message.contains("preview") && e.message.contains("paper"),
        "{}",
        e.message
    );
}

#[test]
fn every_preset_builds_at_tiny_size_with_water_and_a_camera() {
    for p in presets::LIST {
        let s = Scene::preset(p.name).unwrap();
        let b = s
            .build(Some("tiny"))
            .unwrap_or_else(|e| panic!("{}: {}", p.name, e.message));
        assert!(b.sim.water_count() > 0, "{} has water", p.name);
        assert!(b.camera.is_some(), "{} has a camera", p.name);
        assert_eq!(b.sim.resolution().iter().max(), Some(&16), "{}", p.name);
    }
}

#[test]
fn the_scene_files_on_disk_are_the_presets() {
    // The copies in scenes/ load from disk (the mesh from its relative path) like the built-ins.
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for p in presets::LIST {
        let path = dir.join(format!("{}.toml", p.name));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), p.source);
        let a = Scene::from_file(&path)
            .unwrap()
            .build(Some("tiny"))
            .unwrap();
        let b = Scene::preset(p.name).unwrap().build(Some("tiny")).unwrap();
        assert_eq!(a.sim.water_count(), b.sim.water_count(), "{}", p.name);
    }
}

#[test]
fn a_spinning_solid_turns_at_its_rate() {
    // Paddle 0 of two-boxes spans x in [0.12, 0.48] at z = 0.5 and turns at 300 deg/s about its
    // centre (0.3, 0.5): after 0.3 s (90 degrees) it lies along z, so a point near its old end is
    // free and one on the z line through its centre is inside.
    let mut b = Scene::preset("two-boxes")
        .unwrap()
        .build(Some("tiny"))
        .unwrap();
    let (end, side) = ([0.45, 0.1, 0.5], [0.3, 0.1, 0.65]);
    assert!(b.sim.inside_solid(end) && !b.sim.inside_solid(side));
    for _ in 0..30 {
        b.sim.step(0.01).unwrap();
    }
    assert!((b.sim.time() - 0.3).abs() < 1e-4);
    assert!(!b.sim.inside_solid(end) && b.sim.inside_solid(side));
}

#[test]
fn the_two_paddles_turn_in_opposite_senses() {
    // After 0.15 s (45 degrees): a turn of +45 degrees about +y takes x to (cos 45, 0, -sin 45),
    // so paddle 0 (+300 deg/s, centre (0.3, 0.5)) reaches to -z on its +x side, paddle 1
    // (-300 deg/s, centre (0.7, 0.5)) to +z; the mirrored points are free.
    let mut b = Scene::preset("two-boxes")
        .unwrap()
        .build(Some("tiny"))
        .unwrap();
    for _ in 0..30 {
        b.sim.step(0.005).unwrap();
    }
    let r = 0.12 * std::f32::consts::FRAC_1_SQRT_2;
    assert!(b.sim.inside_solid([0.3 + r, 0.1, 0.5 - r]));
    assert!(!b.sim.inside_solid([0.3 + r, 0.1, 0.5 + r]));
    assert!(b.sim.inside_solid([0.7 + r, 0.1, 0.5 + r]));
    assert!(!b.sim.inside_solid([0.7 + r, 0.1, 0.5 - r]));
}

#[test]
fn bad_values_anywhere_are_refused_with_their_field() {
    let cases: [(&str, &str, &str); 8] = [
        ("size_dt", "[run]\ndt = 0.006\n[size.big]\ndt = 0.5\n", "size.big.dt"),
        ("frames0", "[run]\nframes = 0\n", "run.frames"),
        ("fps_tiny", "[run]\nfps = 1e-9\n", "run.fps"),
        (
            "cam_mixed",
            "[camera]\neye = [1, 1, 1]\ntarget = [0, 0, 0]\nlayout = \"transposed\"\n",
            "camera.layout",
        ),
        (
            "cam_near_far",
            "[camera]\neye = [1, 1, 1]\ntarget = [0, 0, 0]\nnear = 1.0\nfar = 1.0000001\n",
            "camera",
        ),
        (
            "zero_axis",
            "[[solid]]\ntype = \"box\"\nmin = [0.1, 0.1, 0.1]\nmax = [0.2, 0.2, 0.2]\nspin = { axis = [0, 0, 0], degrees_per_second = 10 }\n",
            "solid[0].spin",
        ),
        (
            "empty_keys",
            "[[solid]]\ntype = \"box\"\nmin = [0.1, 0.1, 0.1]\nmax = [0.2, 0.2, 0.2]\nkeys = []\n",
            "solid[0].keys",
        ),
        (
            "axis_no_degrees",
            "[[solid]]\ntype = \"box\"\nmin = [0.1, 0.1, 0.1]\nmax = [0.2, 0.2, 0.2]\nkeys = [{ time = 0, axis = [0, 1, 0] }]\n",
            "solid[0].keys[0].axis",
        ),
    ];
    for (name, body, field) in cases {
        let file = format!("{name}.toml");
        let size = body.contains("[size.big]").then_some("big");
        let m = err_at_size(&file, &format!("{BASE}{body}"), size);
        assert!(m.contains(&format!("field `{field}`")), "{name}: {m}");
        // Each names a line of the file (the field's, or its table's).
        assert!(m.contains(&format!("{file}:")), "{name}: {m}");
    }
    // A broken OBJ names the scene field and the OBJ line.
    write("broken.obj", "v 0 0 0\nf 1 2 3\n");
    let m = err_of(
        "broken_mesh.toml",
        &format!("{BASE}\n[[solid]]\ntype = \"mesh\"\npath = \"broken.obj\"\n"),
    );
    assert!(
        m.contains("solid[0].path") && m.contains("broken.obj:2:"),
        "{m}"
    );
}

#[test]
fn an_obj_mesh_is_loaded_relative_to_the_scene_file() {
    let mesh = "v 0.1 0.1 0.1\nv 0.3 0.1 0.1\nv 0.1 0.3 0.1\nv 0.1 0.1 0.3\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    write("tet.obj", mesh);
    let p = write(
        "mesh.toml",
        &format!("{BASE}\n[[solid]]\ntype = \"mesh\"\npath = \"tet.obj\"\n"),
    );
    let b = Scene::from_file(&p).unwrap().build(None).unwrap();
    assert!(b.sim.inside_solid([0.14, 0.14, 0.14]));
    assert!(!b.sim.inside_solid([0.3, 0.3, 0.3]));
    let p = write(
        "nomesh.toml",
        &format!("{BASE}\n[[solid]]\ntype = \"mesh\"\npath = \"missing.obj\"\n"),
    );
    let e = Scene::from_file(&p).unwrap().build(None).err().unwrap();
    assert!(
        e.message.contains("missing.obj") && e.message.contains("solid[0].path"),
        "{}",
        e.message
    );
}

#[test]
fn the_c_api_creates_from_a_scene_file() {
    use spume::ffi::*;
    use std::ffi::CString;
    let good = write(
        "c_good.toml",
        &format!("{BASE}\n[[water]]\nmin = [0, 0, 0]\nmax = [0.2, 0.2, 0.2]\n"),
    );
    let bad = write(
        "c_bad.toml",
        &format!("{BASE}\n[[water]]\nmim = [0, 0, 0]\n"),
    );
    let (g, b) = (
        CString::new(good.to_str().unwrap()).unwrap(),
        CString::new(bad.to_str().unwrap()).unwrap(),
    );
    let mut sim: *mut SpumeSim = std::ptr::null_mut();
    // SAFETY: valid NUL-terminated strings and out pointer.
    let st = unsafe { spume_sim_create_from_scene_file(b.as_ptr(), std::ptr::null(), &mut sim) };
    assert_eq!(st, SPUME_ERR_INVALID_ARGUMENT);
    assert!(sim.is_null());
    let mut buf = vec![0 as std::ffi::c_char; 1024];
    // SAFETY: buffer and its length.
    unsafe { spume_last_error(std::ptr::null(), buf.as_mut_ptr(), buf.len()) };
    // SAFETY: spume_last_error NUL-terminates.
    let msg = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .to_string();
    assert!(msg.contains("mim") && msg.contains(":6:"), "{msg}");
    // SAFETY: as above.
    let st = unsafe { spume_sim_create_from_scene_file(g.as_ptr(), std::ptr::null(), &mut sim) };
    assert_eq!(st, SPUME_OK);
    assert!(!sim.is_null());
    // A log callback set after create hears about a rejected call.
    extern "C" fn count(user: *mut std::ffi::c_void, _level: u32, _msg: *const std::ffi::c_char) {
        // SAFETY: the test passes a pointer to a live AtomicU32.
        unsafe { &*(user as *const std::sync::atomic::AtomicU32) }
            .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    }
    let calls = std::sync::atomic::AtomicU32::new(0);
    // SAFETY: a live handle; `calls` outlives it.
    let st = unsafe {
        spume_sim_set_log_callback(
            sim,
            Some(count),
            &calls as *const _ as *mut std::ffi::c_void,
        )
    };
    assert_eq!(st, SPUME_OK);
    // SAFETY: a live handle.
    assert_eq!(
        unsafe { spume_sim_step(sim, -1.0) },
        SPUME_ERR_INVALID_ARGUMENT
    );
    assert_eq!(calls.load(std::sync::atomic::Ordering::SeqCst), 1);
    // SAFETY: a live handle.
    assert_eq!(unsafe { spume_sim_step(sim, 0.005) }, SPUME_OK);
    // SAFETY: destroyed once.
    unsafe { spume_sim_destroy(sim) };
}

#[test]
fn keyframes_move_the_centre_and_turn_about_it() {
    // A 0.2 x 0.04 x 0.04 bar centred at (0.25, 0.25, 0.25) along x; at t = 1 s its centre is
    // 0.1 m further along z and it has turned 90 degrees about y (now along z).
    let p = write(
        "keys.toml",
        &format!("{BASE}\n[[solid]]\ntype = \"box\"\nmin = [0.15, 0.23, 0.23]\nmax = [0.35, 0.27, 0.27]\nkeys = [{{ time = 0 }}, {{ time = 1, position = [0, 0, 0.1], axis = [0, 1, 0], degrees = 90 }}]\n"),
    );
    let mut b = Scene::from_file(&p).unwrap().build(None).unwrap();
    assert!(b.sim.inside_solid([0.33, 0.25, 0.25]));
    // Half way: the centre half way (z 0.30) and turned 45 degrees about it, so the bar reaches
    // along (cos 45, 0, -sin 45) and not along (cos 45, 0, +sin 45).
    for _ in 0..10 {
        b.sim.step(0.05).unwrap();
    }
    let r = 0.08 * std::f32::consts::FRAC_1_SQRT_2;
    assert!(b.sim.inside_solid([0.25 + r, 0.25, 0.30 - r]));
    assert!(!b.sim.inside_solid([0.25 + r, 0.25, 0.30 + r]));
    assert!(
        b.sim.inside_solid([0.25, 0.25, 0.30]),
        "the centre moved half way"
    );
    for _ in 0..10 {
        b.sim.step(0.05).unwrap();
    }
    assert!(
        !b.sim.inside_solid([0.33, 0.25, 0.25]),
        "the old end is free"
    );
    assert!(
        b.sim.inside_solid([0.25, 0.25, 0.43]),
        "the bar now runs along z about its new centre"
    );
    assert!(b.sim.inside_solid([0.25, 0.25, 0.27]));
    // Held after the last key.
    for _ in 0..10 {
        b.sim.step(0.05).unwrap();
    }
    assert!(b.sim.inside_solid([0.25, 0.25, 0.43]));
}

#[test]
fn the_pressure_preconditioner_is_a_sim_key() {
    let m = err_of(
        "precon.toml",
        &format!("{BASE}pressure_preconditioner = \"jacobi\"\n"),
    );
    assert!(m.contains(":4:"), "{m}");
    assert!(m.contains("sim.pressure_preconditioner"), "{m}");
    assert!(m.contains("\"multigrid\" or \"mic0\""), "{m}");
    for (name, want) in [
        ("mic0", spume::PressurePreconditioner::Mic0),
        ("multigrid", spume::PressurePreconditioner::Multigrid),
    ] {
        let p = write(
            &format!("precon_{name}.toml"),
            &format!("{BASE}pressure_preconditioner = \"{name}\"\n"),
        );
        let built = Scene::from_file(&p).unwrap().build(None).unwrap();
        assert_eq!(built.sim.desc().pressure_preconditioner, want);
    }
    // The default.
    let p = write("precon_default.toml", BASE);
    let built = Scene::from_file(&p).unwrap().build(None).unwrap();
    assert_eq!(
        built.sim.desc().pressure_preconditioner,
        spume::PressurePreconditioner::Multigrid
    );
}

#[cfg(unix)]
#[test]
fn endless_scene_and_mesh_files_are_refused() {
    // read_to_string of /dev/zero never ends (it reads until memory runs out): capped reads.
    let Err(e) = Scene::from_file("/dev/zero") else {
        panic!("/dev/zero read as a scene")
    };
    assert!(e.to_string().contains("larger than 16 MiB"), "{e}");
    let mesh = write(
        "endless_mesh.toml",
        &format!("{BASE}\n[[solid]]\ntype = \"mesh\"\npath = \"/dev/zero\"\n"),
    );
    let Err(e) = Scene::from_file(&mesh).and_then(|s| s.build(None).map(|_| ())) else {
        panic!("/dev/zero read as a mesh")
    };
    assert!(e.to_string().contains("larger than 256 MiB"), "{e}");
}
