//! Unit tests of the C ABI.

use super::sim::default_sim_desc;
use super::status::Call;
use super::versioned::{read_versioned, write_versioned, Versioned};
use super::*;
use crate::math::camera::{look_at, Camera};
use crate::math::Vec3;
use std::ffi::{c_char, CStr};

fn new_sim() -> *mut SpumeSim {
    let mut d = default_sim_desc();
    d.domain_max = [0.5, 0.5, 0.5];
    d.worker_count = 1;
    let mut out = std::ptr::null_mut();
    assert_eq!(unsafe { spume_sim_create(&d, &mut out) }, SPUME_OK);
    assert!(!out.is_null());
    out
}

fn last_error(sim: *const SpumeSim) -> String {
    let mut buf = [0 as c_char; 512];
    unsafe { spume_last_error(sim, buf.as_mut_ptr(), buf.len()) };
    unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn stats_carry_the_foam_measures_when_asked() {
    let mut d = default_sim_desc();
    d.metrics = 2;
    let mut out = std::ptr::null_mut();
    assert_eq!(
        unsafe { spume_sim_create(&d, &mut out) },
        SPUME_ERR_INVALID_ARGUMENT
    );
    for metrics in [0u32, 1] {
        let mut d = default_sim_desc();
        assert_eq!(d.metrics, 0, "off by default");
        d.domain_max = [0.5, 0.25, 0.25];
        d.worker_count = 1;
        d.compare_baseline = 1;
        d.metrics = metrics;
        let mut sim = std::ptr::null_mut();
        assert_eq!(unsafe { spume_sim_create(&d, &mut sim) }, SPUME_OK);
        // SAFETY: a live handle from spume_sim_create.
        let s = unsafe { &mut *sim };
        s.sim
            .add_fluid_box([0.0; 3], [0.15, 0.2, 0.25], [0.0; 3])
            .unwrap();
        let cam = look_at(
            Vec3::new(0.25, 0.3, 1.0),
            Vec3::new(0.25, 0.1, 0.1),
            Vec3::y(),
            0.8,
            0.05,
            10.0,
            [200, 150],
        )
        .unwrap();
        s.sim.set_camera(Camera::new(cam).unwrap());
        for _ in 0..30 {
            assert_eq!(unsafe { spume_sim_step(sim, 1.0 / 120.0) }, SPUME_OK);
        }
        let mut st = SpumeStats {
            struct_size: std::mem::size_of::<SpumeStats>(),
            ..Default::default()
        };
        assert_eq!(unsafe { spume_sim_get_stats(sim, &mut st) }, SPUME_OK);
        assert_eq!(
            (st.metrics_valid, st.baseline_metrics_valid),
            (metrics, metrics)
        );
        // SAFETY: as above; no call is in flight.
        let f = unsafe { &*sim }.sim.stats().foam;
        match (f.metrics, f.baseline_metrics) {
            (Some(m), Some(b)) => {
                assert_eq!(st.foam_visible, m.visible);
                assert_eq!(st.foam_sectors, m.sectors);
                for (c, r) in [
                    (st.foam_clark_evans_r, m.clark_evans_r),
                    (st.foam_slip_rms, m.slip_rms),
                    (st.foam_spread, m.spread),
                    (st.foam_sector_ratio, m.sector_ratio),
                    (st.baseline_clark_evans_r, b.clark_evans_r),
                    (st.baseline_slip_rms, b.slip_rms),
                    (st.baseline_spread, b.spread),
                    (st.baseline_sector_ratio, b.sector_ratio),
                ] {
                    assert_eq!(c.to_bits(), r.to_bits());
                }
                assert_eq!(
                    (st.baseline_count, st.baseline_by_kind),
                    (b.count, b.by_kind)
                );
                assert_eq!(st.baseline_visible, b.visible);
                assert_eq!(st.baseline_sectors, b.sectors);
                assert!(st.foam_count > 0 && st.foam_spread.is_finite());
            }
            (None, None) => {
                assert_eq!(metrics, 0);
                assert_eq!(
                    (st.foam_visible, st.foam_spread, st.baseline_count),
                    (0, 0.0, 0)
                );
            }
            _ => panic!("both sets are measured, or neither"),
        }
        assert_eq!(st.step, 30);
        unsafe { spume_sim_destroy(sim) };
    }
}

#[test]
fn a_panic_poisons_the_handle_and_destroy_still_works() {
    let sim = new_sim();
    let r = with_sim_mut(sim, |_| -> Call<()> { panic!("boom") });
    assert_eq!(finish(sim, r), SPUME_ERR_PANICKED);
    assert!(last_error(sim).contains("boom"), "{}", last_error(sim));
    assert_eq!(unsafe { spume_sim_step(sim, 0.01) }, SPUME_ERR_POISONED);
    let mut b = std::mem::MaybeUninit::<SpumeWaterBuffer>::uninit();
    assert_eq!(
        unsafe { spume_sim_get_water_buffer(sim, b.as_mut_ptr()) },
        SPUME_ERR_POISONED
    );
    unsafe { spume_sim_destroy(sim) };
}

#[test]
fn versioned_structs_are_checked() {
    let mut d = std::mem::MaybeUninit::<SpumeSimDesc>::zeroed();
    let size = std::mem::size_of::<SpumeSimDesc>();
    let init = |d: &mut std::mem::MaybeUninit<SpumeSimDesc>, v, n| unsafe {
        spume_sim_desc_init(d.as_mut_ptr(), v, n)
    };
    assert_eq!(
        SPUME_ABI_VERSION, 2,
        "host-fed water (water_source) made ABI 2"
    );
    // A newer header, an older one (ABI 1: no water_source), a struct too small, then ours.
    assert_eq!(
        init(&mut d, SPUME_ABI_VERSION + 1, size),
        SPUME_ERR_ABI_MISMATCH
    );
    assert_eq!(
        init(&mut d, SPUME_ABI_VERSION - 1, size),
        SPUME_ERR_ABI_MISMATCH
    );
    assert_eq!(init(&mut d, SPUME_ABI_VERSION, 4), SPUME_ERR_ABI_MISMATCH);
    assert_eq!(init(&mut d, SPUME_ABI_VERSION, size), SPUME_OK);
    let mut desc = unsafe { d.assume_init() };
    assert_eq!(desc.max_substeps, 8);
    // A larger struct from a newer header is read up to our size.
    desc.struct_size = size + 64;
    let mut out = std::ptr::null_mut();
    desc.worker_count = 1;
    desc.domain_max = [0.25; 3];
    assert_eq!(unsafe { spume_sim_create(&desc, &mut out) }, SPUME_OK);
    unsafe { spume_sim_destroy(out) };
    // Smaller than the first published struct (ABI 2's ended before pressure_preconditioner).
    desc.struct_size = std::mem::offset_of!(SpumeSimDesc, pressure_preconditioner) - 8;
    assert_eq!(
        unsafe { spume_sim_create(&desc, &mut out) },
        SPUME_ERR_ABI_MISMATCH
    );
    assert!(out.is_null());
    assert!(last_error(std::ptr::null()).contains("struct_size"));
}

/// A later version of a struct: `b` appended after ABI 1 published `a`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
struct Later {
    struct_size: usize,
    a: u32,
    b: f64,
}
impl Versioned for Later {
    fn offsets() -> Vec<usize> {
        vec![
            0,
            std::mem::offset_of!(Later, a),
            std::mem::offset_of!(Later, b),
        ]
    }
    fn defaults() -> Self {
        Later {
            struct_size: 0,
            a: 1,
            b: 2.5,
        }
    }
    fn min_size() -> usize {
        std::mem::offset_of!(Later, a) + 4
    }
}

#[test]
fn an_older_smaller_struct_gets_defaults_for_the_fields_it_lacks() {
    // An old caller's struct: struct_size and a only (12 bytes of data, 16 with padding).
    #[repr(C)]
    struct Old {
        struct_size: usize,
        a: u32,
    }
    let old = Old {
        struct_size: std::mem::size_of::<Old>(),
        a: 7,
    };
    let got = read_versioned(&old as *const Old as *const Later, "later")
        .ok()
        .unwrap();
    assert_eq!((got.a, got.b), (7, 2.5), "a read, b defaulted");
    // Writing back never goes past the caller's size.
    let mut buf = [0xAAu8; 32];
    buf[..8].copy_from_slice(&std::mem::size_of::<Old>().to_ne_bytes());
    let v = Later {
        struct_size: 16,
        a: 9,
        b: 1.0,
    };
    assert!(write_versioned(buf.as_mut_ptr() as *mut Later, &v, "later").is_ok());
    assert_eq!(u32::from_ne_bytes(buf[8..12].try_into().unwrap()), 9);
    assert!(
        buf[16..].iter().all(|&x| x == 0xAA),
        "wrote past struct_size"
    );
    // Below the first published size: refused.
    let tiny = Old {
        struct_size: 8,
        a: 0,
    };
    assert!(read_versioned(&tiny as *const Old as *const Later, "later").is_err());
}

#[test]
fn create_errors_reach_the_thread_and_truncate_cleanly() {
    let mut d = default_sim_desc();
    d.cell_size = -1.0;
    let mut out = 1 as *mut SpumeSim;
    assert_eq!(
        unsafe { spume_sim_create(&d, &mut out) },
        SPUME_ERR_INVALID_ARGUMENT
    );
    assert!(out.is_null(), "out_sim must be NULL on failure");
    let full = last_error(std::ptr::null());
    assert!(full.contains("cell_size"), "{full}");
    let mut small = [1 as c_char; 8];
    let need = unsafe { spume_last_error(std::ptr::null(), small.as_mut_ptr(), small.len()) };
    assert_eq!(need, full.len() + 1);
    assert_eq!(small[7], 0);
    let got = unsafe { CStr::from_ptr(small.as_ptr()) }
        .to_string_lossy()
        .into_owned();
    assert_eq!(got, full[..7]);
    assert_eq!(
        unsafe { spume_sim_create(&d, std::ptr::null_mut()) },
        SPUME_ERR_NULL_ARGUMENT
    );
}

#[test]
fn an_abi_2_sim_desc_without_the_preconditioner_gets_multigrid() {
    // A caller built against ABI 2's first header: its struct ends before pressure_preconditioner.
    let old = std::mem::offset_of!(SpumeSimDesc, pressure_preconditioner);
    let mut d = default_sim_desc();
    d.pressure_preconditioner = SPUME_PRESSURE_PRECONDITIONER_MIC0;
    d.struct_size = old;
    let got = read_versioned(&d as *const SpumeSimDesc, "desc")
        .ok()
        .unwrap();
    assert_eq!(
        got.pressure_preconditioner,
        SPUME_PRESSURE_PRECONDITIONER_MULTIGRID
    );
    d.struct_size = std::mem::size_of::<SpumeSimDesc>();
    let got = read_versioned(&d as *const SpumeSimDesc, "desc")
        .ok()
        .unwrap();
    assert_eq!(
        got.pressure_preconditioner,
        SPUME_PRESSURE_PRECONDITIONER_MIC0
    );
    // An unknown value is refused at create.
    d.pressure_preconditioner = 7;
    let mut sim = std::ptr::null_mut();
    let st = unsafe { spume_sim_create(&d, &mut sim) };
    assert_eq!(st, SPUME_ERR_INVALID_ARGUMENT);
    assert!(sim.is_null());
}

// Findings of the C API fuzzer (tests/fuzz_capi.rs), each once a panic behind SPUME_ERR_PANICKED.

#[test]
fn fuzz_infinite_grid_is_refused_not_overflowed() {
    // (2e30 m / 1e-3 m) cells per axis saturate to usize::MAX; their product overflowed u128.
    let mut d = default_sim_desc();
    d.domain_min = [-1e30; 3];
    d.domain_max = [1e30; 3];
    d.cell_size = 1e-3;
    let mut out = std::ptr::null_mut();
    assert_eq!(
        unsafe { spume_sim_create(&d, &mut out) },
        SPUME_ERR_CAPACITY_EXCEEDED
    );
    assert!(out.is_null());
    assert!(last_error(std::ptr::null()).contains("cells"));
}

#[test]
fn fuzz_step_with_a_huge_cfl_is_refused_and_changes_nothing() {
    // Gravity 1e30 m/s^2 gives a CFL number above 2^64: the extrapolation's layer count overflowed.
    let sim = new_sim();
    let (lo, hi, v) = ([0.0f32; 3], [0.25f32, 0.2, 0.25], [0.0f32; 3]);
    assert_eq!(
        unsafe { spume_sim_add_fluid_box(sim, lo.as_ptr(), hi.as_ptr(), v.as_ptr()) },
        SPUME_OK
    );
    let g = [0.0f32, -1e30, 0.0];
    assert_eq!(unsafe { spume_sim_set_gravity(sim, g.as_ptr()) }, SPUME_OK);
    let mut before = 0u64;
    assert_eq!(unsafe { spume_sim_state_hash(sim, &mut before) }, SPUME_OK);
    assert_eq!(
        unsafe { spume_sim_step(sim, 1.0 / 60.0) },
        SPUME_ERR_NUMERICAL,
        "{}",
        last_error(sim)
    );
    let mut after = 0u64;
    assert_eq!(unsafe { spume_sim_state_hash(sim, &mut after) }, SPUME_OK);
    assert_eq!(before, after);
    // Without the guard the first step keeps speeds of ~1e28 m/s; the second starts at CFL ~1e27.
    assert_eq!(unsafe { spume_sim_set_numerical_guard(sim, 0) }, SPUME_OK);
    for _ in 0..2 {
        assert_eq!(unsafe { spume_sim_step(sim, 1.0 / 60.0) }, SPUME_OK);
    }
    unsafe { spume_sim_destroy(sim) };
}

#[test]
fn fuzz_mesh_spanning_all_of_f32_is_refused() {
    // A mesh from -f32::MAX to f32::MAX: its extent is infinite and its distance cache had 1 node
    // a side, which the next step indexed out of range.
    let sim = new_sim();
    let m = f32::MAX;
    let pos: Vec<[f32; 3]> = (0..8)
        .map(|k| [0, 1, 2].map(|a| if k & (1 << a) != 0 { m } else { -m }))
        .collect();
    let idx: [u32; 36] = [
        0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6,
        1, 3, 5, 3, 7, 5,
    ];
    let mut id = 0;
    let st = unsafe {
        spume_sim_add_solid_mesh(
            sim,
            pos.as_ptr() as *const f32,
            8,
            idx.as_ptr(),
            36,
            &mut id,
        )
    };
    assert_eq!(st, SPUME_ERR_INVALID_ARGUMENT);
    assert!(
        last_error(sim).contains("from the origin"),
        "{}",
        last_error(sim)
    );
    assert_eq!(unsafe { spume_sim_step(sim, 1.0 / 60.0) }, SPUME_OK);
    unsafe { spume_sim_destroy(sim) };
}

#[test]
fn fuzz_look_at_with_planes_closer_than_f32_epsilon_is_refused() {
    // nalgebra's perspective asserts far - near > f32::EPSILON; ours only checked 1e-5 of far.
    let mut c = std::mem::MaybeUninit::<SpumeCameraDesc>::zeroed();
    let size = std::mem::size_of::<SpumeCameraDesc>();
    assert_eq!(
        unsafe { spume_camera_desc_init(c.as_mut_ptr(), SPUME_ABI_VERSION, size) },
        SPUME_OK
    );
    let (eye, target, up) = ([0.0f32, 0.0, 1.0], [0.0f32; 3], [0.0f32, 1.0, 0.0]);
    let look = |c: *mut SpumeCameraDesc, eye: &[f32; 3], target: &[f32; 3], near, far| unsafe {
        spume_camera_look_at(
            c,
            eye.as_ptr(),
            target.as_ptr(),
            up.as_ptr(),
            1.0,
            near,
            far,
            64,
            48,
        )
    };
    assert_eq!(
        look(c.as_mut_ptr(), &eye, &target, 1e-30, 1e-10),
        SPUME_ERR_INVALID_ARGUMENT
    );
    // Points so far apart that their difference overflows: refused, not NaN matrices.
    assert_eq!(
        look(
            c.as_mut_ptr(),
            &[0.0, 0.0, -3e38],
            &[0.0, 0.0, 3e38],
            0.1,
            10.0
        ),
        SPUME_ERR_INVALID_ARGUMENT
    );
    assert_eq!(look(c.as_mut_ptr(), &eye, &target, 1e-3, 10.0), SPUME_OK);
}
