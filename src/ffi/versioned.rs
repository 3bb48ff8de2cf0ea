//! Versioned structs: they start with `size_t struct_size` and grow only by appending fields.

use super::status::{fail, Call, SPUME_ABI_VERSION, SPUME_ERR_ABI_MISMATCH};
use super::{req, req_mut};

/// A C struct that starts with `size_t struct_size` and only ever grows by appending fields.
pub(super) trait Versioned: Copy {
    /// Start offset of every field, in order.
    fn offsets() -> Vec<usize>;
    /// Default value of every field.
    fn defaults() -> Self;
    /// The smallest struct_size accepted: the size of the struct as first published with ABI 1
    /// (today's: fields appended later will be optional, taking their defaults when missing).
    fn min_size() -> usize {
        std::mem::size_of::<Self>()
    }
}

macro_rules! versioned {
    ($t:ty, $defaults:expr; $($f:ident),+ $(,)?) => {
        impl Versioned for $t {
            fn offsets() -> Vec<usize> {
                vec![$(std::mem::offset_of!($t, $f)),+]
            }
            fn defaults() -> Self {
                $defaults
            }
        }
    };
    // A struct that has grown since it was first published: `min` is its first size.
    ($t:ty, $defaults:expr, min_size = $min:expr; $($f:ident),+ $(,)?) => {
        impl Versioned for $t {
            fn offsets() -> Vec<usize> {
                vec![$(std::mem::offset_of!($t, $f)),+]
            }
            fn defaults() -> Self {
                $defaults
            }
            fn min_size() -> usize {
                $min
            }
        }
    };
}
pub(super) use versioned;

/// Bytes of a caller's struct of `size` bytes that hold whole fields of ours: min(size, ours),
/// rounded down to the start of the first field that does not fit. None below `min_size`.
fn versioned_len<T: Versioned>(size: usize) -> Option<usize> {
    let own = std::mem::size_of::<T>();
    if size >= own {
        return Some(own);
    }
    if size < T::min_size() {
        return None;
    }
    // A field is whole when the next one starts at or before `size`.
    Some(
        T::offsets()
            .into_iter()
            .skip(1)
            .take_while(|&o| o <= size)
            .last()
            .unwrap_or(0),
    )
}

/// Reads a caller's versioned struct: the library reads min(struct_size, its own size) bytes
/// (whole fields only) and defaults the rest, so callers built against an older header keep
/// working when fields are appended; a newer caller's extra fields are ignored.
pub(super) fn read_versioned<T: Versioned>(p: *const T, what: &str) -> Call<T> {
    let size = *req(p as *const usize, what)?;
    let n = versioned_len::<T>(size).ok_or_else(|| {
        fail(
            SPUME_ERR_ABI_MISMATCH,
            format!(
                "{what}.struct_size is {size}, smaller than any published size ({}): initialise it with its SPUME_*_INIT macro",
                T::min_size()
            ),
        )
    })?;
    let mut v = T::defaults();
    // SAFETY: non-null; the caller's struct holds struct_size >= n readable bytes, and the first n
    // bytes of T are whole plain-data fields (any bit pattern is a value).
    unsafe { std::ptr::copy_nonoverlapping(p as *const u8, &mut v as *mut T as *mut u8, n) };
    Ok(v)
}

/// Writes an output struct into a caller's struct of struct_size bytes: whole fields only, never
/// past the caller's size. `value.struct_size` is the caller's.
pub(super) fn write_versioned<T: Versioned>(out: *mut T, value: &T, what: &str) -> Call<()> {
    let size = *req(out as *const usize, what)?;
    let n = versioned_len::<T>(size).ok_or_else(|| {
        fail(
            SPUME_ERR_ABI_MISMATCH,
            format!("{what}.struct_size is {size}: set it to sizeof the struct first"),
        )
    })?;
    // SAFETY: out is non-null (checked above) and holds struct_size >= n writable bytes.
    unsafe { std::ptr::copy_nonoverlapping(value as *const T as *const u8, out as *mut u8, n) };
    Ok(())
}

/// Writes defaults into a caller's versioned struct of `size` bytes (whole fields only).
pub(super) fn init_versioned<T: Versioned>(
    p: *mut T,
    abi_version: u32,
    size: usize,
    what: &str,
) -> Call<()> {
    req_mut(p, what)?;
    if abi_version != SPUME_ABI_VERSION {
        return Err(fail(
            SPUME_ERR_ABI_MISMATCH,
            format!(
                "header ABI version {abi_version} does not match the library's {SPUME_ABI_VERSION}: rebuild against this library's spume.h"
            ),
        ));
    }
    let n = versioned_len::<T>(size).ok_or_else(|| {
        fail(
            SPUME_ERR_ABI_MISMATCH,
            format!(
                "{what} size {size} is too small for its leading fields: pass sizeof the struct"
            ),
        )
    })?;
    let mut v = T::defaults();
    // SAFETY: struct_size is the first field of every versioned struct.
    unsafe { *(&mut v as *mut T as *mut usize) = size };
    // SAFETY: p is non-null and holds `size` >= n writable bytes.
    unsafe { std::ptr::copy_nonoverlapping(&v as *const T as *const u8, p as *mut u8, n) };
    Ok(())
}
