//! The C ABI: the only place with `extern "C"`, raw pointers and `unsafe`.
//!
//! Every exported function catches panics (a panic returns `SPUME_ERR_PANICKED` and poisons the
//! handle), checks every pointer, enum, size and number, writes outputs only on success, and leaves
//! the simulation as it was when it rejects a call. The header `include/spume.h` is generated from
//! this module by cbindgen (see `build.rs`); its comments come from the doc comments here. This
//! file has the helpers every call uses; each module below is one part of the API.

#![allow(clippy::missing_safety_doc)] // the safety contract is the header's documentation

// cbindgen writes constants and functions in the order it reads them: this file, then these
// modules in this order. Keep the order (the comments stop rustfmt from sorting the list).
// Status codes, versions, the last error, logging.
mod status;
// Every enum value (SPUME_MATRIX_LAYOUT_* .. SPUME_SCREEN_MAP_*), in the header's order.
mod enums;
// Structs that start with struct_size and grow by appending fields.
mod versioned;
// The handle and its desc: create, destroy.
mod sim;
// Water, solids, emitters, kill regions, force fields, gravity.
mod scene;
// Cameras: descs, look-at, projection.
mod camera;
// Stepping.
mod step;
// Read-back: foam and water views, foam copies, screen maps.
mod buffers;
// What the simulation is and what the last step did.
mod stats;
// Unit tests.
#[cfg(test)]
mod tests;
// The heap counter of `spume soak` (no C API).
pub mod heap;

pub use self::buffers::*;
pub use self::camera::*;
pub use self::enums::*;
pub use self::scene::*;
pub use self::sim::*;
pub use self::stats::*;
pub use self::status::*;
pub use self::step::*;

use self::status::{fail, set_thread_error, Call};
use crate::math::motion::MatrixLayout;
use crate::math::Vec3;
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

fn cstring(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    let what = p
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    format!("internal error (a bug in spume, please report it): {what}; the simulation is poisoned, destroy it")
}

/// Runs `f` on a live handle: NULL and poisoned handles are refused, panics are caught and poison it.
fn with_sim<T>(sim: *const SpumeSim, f: impl FnOnce(&SpumeSim) -> Call<T>) -> Call<T> {
    if sim.is_null() {
        return Err(fail(SPUME_ERR_NULL_ARGUMENT, "sim is NULL"));
    }
    // SAFETY: the host passes a handle from spume_sim_create that it has not destroyed.
    let s = unsafe { &*sim };
    if s.poisoned.get() {
        return Err(fail(
            SPUME_ERR_POISONED,
            "the simulation is poisoned by an earlier panic: destroy it",
        ));
    }
    match catch_unwind(AssertUnwindSafe(|| f(s))) {
        Ok(r) => r,
        Err(p) => {
            s.poisoned.set(true);
            Err(fail(SPUME_ERR_PANICKED, panic_message(&*p)))
        }
    }
}

fn with_sim_mut<T>(sim: *mut SpumeSim, f: impl FnOnce(&mut SpumeSim) -> Call<T>) -> Call<T> {
    if sim.is_null() {
        return Err(fail(SPUME_ERR_NULL_ARGUMENT, "sim is NULL"));
    }
    // SAFETY: as in `with_sim`; the host uses one handle from one thread at a time.
    let s = unsafe { &mut *sim };
    if s.poisoned.get() {
        return Err(fail(
            SPUME_ERR_POISONED,
            "the simulation is poisoned by an earlier panic: destroy it",
        ));
    }
    let raw: *mut SpumeSim = s;
    // SAFETY: `raw` is the same live handle; it is not touched again until the closure is done.
    match catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *raw }))) {
        Ok(r) => r,
        Err(p) => {
            s.poisoned.set(true);
            Err(fail(SPUME_ERR_PANICKED, panic_message(&*p)))
        }
    }
}

/// Turns a call's result into a status, recording the error on the handle (or the thread).
fn finish(sim: *const SpumeSim, r: Call<()>) -> SpumeStatus {
    match r {
        Ok(()) => SPUME_OK,
        Err(e) => {
            if sim.is_null() {
                set_thread_error(&e.message);
            } else {
                // SAFETY: non-null handle from spume_sim_create (checked by the caller's contract).
                let s = unsafe { &*sim };
                s.set_error(&e.message);
                s.emit_log(SPUME_LOG_ERROR, &e.message);
            }
            e.status
        }
    }
}

/// Catches panics of calls that take no handle.
fn guard(f: impl FnOnce() -> Call<()>) -> SpumeStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => SPUME_OK,
        Ok(Err(e)) => {
            set_thread_error(&e.message);
            e.status
        }
        Err(p) => {
            set_thread_error(&panic_message(&*p));
            SPUME_ERR_PANICKED
        }
    }
}

fn req<'a, T>(p: *const T, name: &str) -> Call<&'a T> {
    if p.is_null() {
        Err(fail(SPUME_ERR_NULL_ARGUMENT, format!("{name} is NULL")))
    } else {
        // SAFETY: non-null; the header documents that it must point to a valid object.
        Ok(unsafe { &*p })
    }
}

fn req_mut<'a, T>(p: *mut T, name: &str) -> Call<&'a mut T> {
    if p.is_null() {
        Err(fail(SPUME_ERR_NULL_ARGUMENT, format!("{name} is NULL")))
    } else {
        // SAFETY: as in `req`.
        Ok(unsafe { &mut *p })
    }
}

fn vec3(p: *const f32, name: &str) -> Call<Vec3> {
    let a = req(p as *const [f32; 3], name)?;
    if a.iter().any(|v| !v.is_finite()) {
        return Err(fail(
            SPUME_ERR_INVALID_ARGUMENT,
            format!("{name} must be finite, got {a:?}"),
        ));
    }
    Ok(Vec3::from(*a))
}

fn layout(v: u32) -> Call<MatrixLayout> {
    match v {
        SPUME_MATRIX_LAYOUT_DEFAULT => Ok(MatrixLayout::Default),
        SPUME_MATRIX_LAYOUT_TRANSPOSED => Ok(MatrixLayout::Transposed),
        _ => Err(fail(
            SPUME_ERR_INVALID_ARGUMENT,
            format!("matrix_layout {v} is not a SPUME_MATRIX_LAYOUT_* value"),
        )),
    }
}

fn bool01(v: u32, name: &str) -> Call<bool> {
    match v {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(fail(
            SPUME_ERR_INVALID_ARGUMENT,
            format!("{name} must be 0 or 1, got {v}"),
        )),
    }
}

fn c_str_arg<'a>(p: *const c_char, name: &str) -> Call<&'a str> {
    if p.is_null() {
        return Err(fail(SPUME_ERR_NULL_ARGUMENT, format!("{name} is NULL")));
    }
    // SAFETY: non-null; the header documents a NUL-terminated string.
    let c = unsafe { std::ffi::CStr::from_ptr(p) };
    c.to_str()
        .map_err(|_| fail(SPUME_ERR_INVALID_ARGUMENT, format!("{name} is not UTF-8")))
}
