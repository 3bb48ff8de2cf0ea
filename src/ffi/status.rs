//! Status codes, versions, the last error and logging.

use super::{cstring, SpumeSim};
use crate::error::{Error, ErrorKind};
use std::cell::RefCell;
use std::ffi::{c_char, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Status of every call: `SPUME_OK` (0) or an error code; `spume_last_error` has the message.
pub type SpumeStatus = u32;
/// Success.
pub const SPUME_OK: SpumeStatus = 0;
/// A required pointer was NULL.
pub const SPUME_ERR_NULL_ARGUMENT: SpumeStatus = 1;
/// A value was out of range, not finite, an unknown enum, or inconsistent.
pub const SPUME_ERR_INVALID_ARGUMENT: SpumeStatus = 2;
/// abi_version or struct_size does not match this library (use the *_INIT macros).
pub const SPUME_ERR_ABI_MISMATCH: SpumeStatus = 3;
/// An id that names nothing in this simulation.
pub const SPUME_ERR_NOT_FOUND: SpumeStatus = 4;
/// A budget (max_water_particles, memory) would be exceeded.
pub const SPUME_ERR_CAPACITY_EXCEEDED: SpumeStatus = 5;
/// The caller's buffer is too small; the needed count was written where the call says.
pub const SPUME_ERR_BUFFER_TOO_SMALL: SpumeStatus = 6;
/// Reading or writing a file failed.
pub const SPUME_ERR_IO: SpumeStatus = 7;
/// The library panicked (a bug): the handle is poisoned; destroy it.
pub const SPUME_ERR_PANICKED: SpumeStatus = 8;
/// An earlier call panicked; only spume_sim_destroy and spume_last_error still work.
pub const SPUME_ERR_POISONED: SpumeStatus = 9;
/// A step produced a non-finite value or a speed above 100 cell_size / dt: it was undone (the
/// simulation is as before the call) and the message says what and where; step with a smaller dt.
pub const SPUME_ERR_NUMERICAL: SpumeStatus = 10;

/// Version of the ABI this header describes; spume_abi_version() returns the library's.
pub const SPUME_ABI_VERSION: u32 = 2;

/// Log callback: called on the calling thread, inside the call that logs; `message` is valid only
/// during the callback.
pub type SpumeLogFn =
    Option<unsafe extern "C" fn(user_data: *mut c_void, level: u32, message: *const c_char)>;

thread_local! {
    static THREAD_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// Why a call failed.
pub(super) struct Fail {
    pub(super) status: SpumeStatus,
    pub(super) message: String,
}

pub(super) type Call<T> = Result<T, Fail>;

pub(super) fn fail(status: SpumeStatus, message: impl Into<String>) -> Fail {
    Fail {
        status,
        message: message.into(),
    }
}

impl From<Error> for Fail {
    fn from(e: Error) -> Self {
        let status = match e.kind {
            ErrorKind::InvalidArgument => SPUME_ERR_INVALID_ARGUMENT,
            ErrorKind::NotFound => SPUME_ERR_NOT_FOUND,
            ErrorKind::CapacityExceeded => SPUME_ERR_CAPACITY_EXCEEDED,
            ErrorKind::Io => SPUME_ERR_IO,
            ErrorKind::Numerical => SPUME_ERR_NUMERICAL,
        };
        fail(status, e.message)
    }
}

pub(super) fn set_thread_error(msg: &str) {
    THREAD_ERROR.with(|e| *e.borrow_mut() = cstring(msg));
}

impl SpumeSim {
    pub(super) fn set_error(&self, msg: &str) {
        *self.last_error.borrow_mut() = cstring(msg);
    }
    pub(super) fn emit_log(&self, level: u32, msg: &str) {
        if let Some(cb) = self.log {
            let c = cstring(msg);
            // SAFETY: the host gave this callback and user pointer in the desc for exactly this use.
            unsafe { cb(self.log_user, level, c.as_ptr()) };
        }
    }
}

/// The ABI version of the library (compare with SPUME_ABI_VERSION of the header you built with).
#[no_mangle]
pub extern "C" fn spume_abi_version() -> u32 {
    SPUME_ABI_VERSION
}

/// The library version, e.g. "0.1.0" (static, never free it).
#[no_mangle]
pub extern "C" fn spume_version_string() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}

/// The name of a status, e.g. "SPUME_ERR_NULL_ARGUMENT" (static); unknown codes give
/// "SPUME_STATUS_UNKNOWN".
#[no_mangle]
pub extern "C" fn spume_status_name(status: SpumeStatus) -> *const c_char {
    let s: &'static str = match status {
        SPUME_OK => "SPUME_OK\0",
        SPUME_ERR_NULL_ARGUMENT => "SPUME_ERR_NULL_ARGUMENT\0",
        SPUME_ERR_INVALID_ARGUMENT => "SPUME_ERR_INVALID_ARGUMENT\0",
        SPUME_ERR_ABI_MISMATCH => "SPUME_ERR_ABI_MISMATCH\0",
        SPUME_ERR_NOT_FOUND => "SPUME_ERR_NOT_FOUND\0",
        SPUME_ERR_CAPACITY_EXCEEDED => "SPUME_ERR_CAPACITY_EXCEEDED\0",
        SPUME_ERR_BUFFER_TOO_SMALL => "SPUME_ERR_BUFFER_TOO_SMALL\0",
        SPUME_ERR_IO => "SPUME_ERR_IO\0",
        SPUME_ERR_PANICKED => "SPUME_ERR_PANICKED\0",
        SPUME_ERR_POISONED => "SPUME_ERR_POISONED\0",
        SPUME_ERR_NUMERICAL => "SPUME_ERR_NUMERICAL\0",
        _ => "SPUME_STATUS_UNKNOWN\0",
    };
    s.as_ptr() as *const c_char
}

/// Copies the last error message into buf (always NUL-terminated when buf_len > 0) and returns the
/// buffer size the whole message needs, NUL included. sim NULL: this thread's last error from a
/// call that had no handle (spume_sim_create, the camera and *_init calls).
#[no_mangle]
pub unsafe extern "C" fn spume_last_error(
    sim: *const SpumeSim,
    buf: *mut c_char,
    buf_len: usize,
) -> usize {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let msg = if sim.is_null() {
            THREAD_ERROR.with(|e| e.borrow().clone())
        } else {
            // SAFETY: a live handle, per the contract.
            unsafe { &*sim }.last_error.borrow().clone()
        };
        let bytes = msg.as_bytes();
        if !buf.is_null() && buf_len > 0 {
            let n = bytes.len().min(buf_len - 1);
            // SAFETY: the caller gives buf_len writable bytes at buf.
            unsafe {
                std::ptr::copy_nonoverlapping(bytes.as_ptr(), buf as *mut u8, n);
                *buf.add(n) = 0;
            }
        }
        bytes.len() + 1
    }));
    r.unwrap_or(0)
}
