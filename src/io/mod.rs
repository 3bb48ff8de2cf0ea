//! File exports of the simulation state for DCC tools (Blender, Houdini), and water caches read
//! back from them.

pub mod bin;
pub mod ply;
mod ply_read;

use crate::error::{Error, ErrorKind, Result};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// `<path>.tmp`, next to `path`.
fn tmp_path(path: &Path) -> Result<PathBuf> {
    let name = path.file_name().ok_or_else(|| {
        Error::invalid(format!("{} does not name a file to write", path.display()))
    })?;
    let mut tmp = OsString::from(name);
    tmp.push(".tmp");
    Ok(path.with_file_name(tmp))
}

/// Writes a file through `<path>.tmp` and a rename, so an interrupted write leaves the old file
/// (or none), never half of one; the `.tmp` is removed when `write` or the rename fails.
pub fn write_atomic(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = tmp_path(path)?;
    let done = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|e| {
            Error::new(
                ErrorKind::Io,
                format!("cannot rename {} to {}: {e}", tmp.display(), path.display()),
            )
        })
    });
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}
