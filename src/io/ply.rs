//! Particle exports as binary little-endian PLY point clouds (one `vertex` element, no faces),
//! readable by Blender's 4.x importer and Houdini.
//!
//! Files are written to `<path>.tmp` and renamed over `path` once complete, so an interrupted
//! write leaves the old file (or none) and at most a stale `.tmp`.
//!
//! The reader of water caches (PLY point clouds from spume, Houdini, Blender or a FLIP solver) is
//! here too: [`read_water_ply`] and [`cache_frames`].

use crate::error::{Error, ErrorKind, Result};
use crate::foam::FoamSet;
use crate::math::Vec3;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

pub use super::ply_read::{cache_frames, read_water_ply, WaterPoints, ID_NAMES, VELOCITY_NAMES};

/// Bytes of records encoded per write.
const CHUNK_BYTES: usize = 256 * 1024;

/// Writes the water particles; `angular_speeds` may be empty (written as 0) or one per particle.
///
/// Columns: `x y z vx vy vz angular_speed` (float, m, m/s, rad/s: |omega_p| of Eq. 13) and `id`
/// (uint): PLY has no 64-bit integer, so only the low 32 bits of each id are written.
pub fn write_water_ply(
    path: &Path,
    positions: &[Vec3],
    velocities: &[Vec3],
    angular_speeds: &[f32],
    ids: &[u64],
) -> Result<()> {
    let n = positions.len();
    let zeros;
    let angular_speeds = if angular_speeds.is_empty() {
        zeros = vec![0.0f32; n];
        &zeros[..]
    } else {
        angular_speeds
    };
    let ids = low_bits(ids);
    write_ply(
        path,
        "spume water particles; id = low 32 bits of the particle id",
        &[
            Column::Vec3("x", "y", "z", positions),
            Column::Vec3("vx", "vy", "vz", velocities),
            Column::F32("angular_speed", angular_speeds),
            Column::U32("id", &ids),
        ],
    )
}

/// Writes the foam particles.
///
/// Columns: `x y z vx vy vz` (float), `life` (float, remaining lifespan s), `kind` (uchar: 0 spray,
/// 1 wave, 2 surface, 3 bubble), `angular_speed` (float, rad/s), `id` (uint, low 32 bits).
pub fn write_foam_ply(path: &Path, foam: &FoamSet) -> Result<()> {
    let kinds = foam
        .kind
        .iter()
        .map(|&k| match u8::try_from(k) {
            Ok(k) if k <= 3 => Ok(k),
            _ => Err(Error::invalid(format!(
                "foam kind {k} is not 0 (spray), 1 (wave), 2 (surface) or 3 (bubble); nothing written to {}",
                path.display()
            ))),
        })
        .collect::<Result<Vec<u8>>>()?;
    let ids = low_bits(&foam.id);
    write_ply(
        path,
        "spume foam particles; kind 0 spray, 1 wave, 2 surface, 3 bubble; id = low 32 bits of the particle id",
        &[
            Column::Vec3("x", "y", "z", &foam.x),
            Column::Vec3("vx", "vy", "vz", &foam.v),
            Column::F32("life", &foam.life),
            Column::U8("kind", &kinds),
            Column::F32("angular_speed", &foam.angular_speed),
            Column::U32("id", &ids),
        ],
    )
}

/// The lower-level writer both use: named float/uchar/uint columns of equal length.
#[derive(Clone, Copy, Debug)]
pub enum Column<'a> {
    /// One `float` property.
    F32(&'static str, &'a [f32]),
    /// Three `float` properties, one per component.
    Vec3(&'static str, &'static str, &'static str, &'a [Vec3]),
    /// One `uchar` property.
    U8(&'static str, &'a [u8]),
    /// One `uint` property.
    U32(&'static str, &'a [u32]),
}

impl Column<'_> {
    fn len(&self) -> usize {
        match self {
            Column::F32(_, v) => v.len(),
            Column::Vec3(_, _, _, v) => v.len(),
            Column::U8(_, v) => v.len(),
            Column::U32(_, v) => v.len(),
        }
    }

    /// (PLY type, name) of each property, in record order.
    fn props(&self) -> Vec<(&'static str, &'static str)> {
        match *self {
            Column::F32(a, _) => vec![("float", a)],
            Column::Vec3(a, b, c, _) => vec![("float", a), ("float", b), ("float", c)],
            Column::U8(a, _) => vec![("uchar", a)],
            Column::U32(a, _) => vec![("uint", a)],
        }
    }

    fn label(&self) -> String {
        let names: Vec<&str> = self.props().iter().map(|p| p.1).collect();
        format!("`{}`", names.join(" "))
    }

    fn record_bytes(&self) -> usize {
        match self {
            Column::F32(..) | Column::U32(..) => 4,
            Column::Vec3(..) => 12,
            Column::U8(..) => 1,
        }
    }

    /// Encodes values `start..start + m` at byte `off` of each `rs`-byte record of `chunk`.
    fn encode(&self, chunk: &mut [u8], rs: usize, off: usize, start: usize) {
        let m = chunk.len() / rs;
        let recs = chunk.chunks_exact_mut(rs);
        match self {
            Column::F32(_, v) => {
                for (r, x) in recs.zip(&v[start..start + m]) {
                    r[off..off + 4].copy_from_slice(&x.to_le_bytes());
                }
            }
            Column::Vec3(_, _, _, v) => {
                for (r, p) in recs.zip(&v[start..start + m]) {
                    let r = &mut r[off..off + 12];
                    r[0..4].copy_from_slice(&p.x.to_le_bytes());
                    r[4..8].copy_from_slice(&p.y.to_le_bytes());
                    r[8..12].copy_from_slice(&p.z.to_le_bytes());
                }
            }
            Column::U8(_, v) => {
                for (r, x) in recs.zip(&v[start..start + m]) {
                    r[off] = *x;
                }
            }
            Column::U32(_, v) => {
                for (r, x) in recs.zip(&v[start..start + m]) {
                    r[off..off + 4].copy_from_slice(&x.to_le_bytes());
                }
            }
        }
    }
}

/// Writes `columns` as one `vertex` element; each non-blank line of `comment` becomes a `comment`
/// line. Lengths and names are checked before any file is created.
pub fn write_ply(path: &Path, comment: &str, columns: &[Column]) -> Result<()> {
    let header = header(path, comment, columns)?;
    super::write_atomic(path, |tmp| {
        write_body(tmp, &header, columns).map_err(|e| {
            Error::new(
                ErrorKind::Io,
                format!("cannot write {}: {e}", tmp.display()),
            )
        })
    })
}

/// Validates the columns and builds the ASCII header.
fn header(path: &Path, comment: &str, columns: &[Column]) -> Result<String> {
    let first = columns.first().ok_or_else(|| {
        Error::invalid(format!(
            "a PLY file needs at least one column; nothing written to {}",
            path.display()
        ))
    })?;
    let n = first.len();
    for c in columns {
        if c.len() != n {
            return Err(Error::invalid(format!(
                "column {} has {} values but column {} has {n}; nothing written to {}",
                c.label(),
                c.len(),
                first.label(),
                path.display()
            )));
        }
    }
    let mut h = String::from("ply\nformat binary_little_endian 1.0\n");
    for line in comment.split(['\n', '\r']).filter(|l| !l.trim().is_empty()) {
        h.push_str("comment ");
        h.push_str(line.trim());
        h.push('\n');
    }
    h.push_str(&format!("element vertex {n}\n"));
    let mut seen: Vec<&str> = Vec::new();
    for (ty, name) in columns.iter().flat_map(|c| c.props()) {
        if name.is_empty() || !name.bytes().all(|b| b.is_ascii_graphic()) {
            return Err(Error::invalid(format!(
                "PLY property name {name:?} must be non-empty printable ASCII without spaces"
            )));
        }
        if seen.contains(&name) {
            return Err(Error::invalid(format!(
                "PLY property name {name:?} is used twice"
            )));
        }
        seen.push(name);
        h.push_str(&format!("property {ty} {name}\n"));
    }
    h.push_str("end_header\n");
    Ok(h)
}

fn write_body(tmp: &Path, header: &str, columns: &[Column]) -> std::io::Result<()> {
    let n = columns.first().map_or(0, |c| c.len());
    let rs: usize = columns.iter().map(|c| c.record_bytes()).sum();
    let per_chunk = (CHUNK_BYTES / rs).clamp(1, n.max(1));
    let mut buf = vec![0u8; per_chunk * rs];
    let mut w = BufWriter::new(File::create(tmp)?);
    w.write_all(header.as_bytes())?;
    let mut start = 0;
    while start < n {
        let m = per_chunk.min(n - start);
        let chunk = &mut buf[..m * rs];
        let mut off = 0;
        for c in columns {
            c.encode(chunk, rs, off, start);
            off += c.record_bytes();
        }
        w.write_all(chunk)?;
        start += m;
    }
    w.into_inner().map_err(|e| e.into_error())?;
    Ok(())
}

/// The low 32 bits of each id (PLY has no 64-bit integer type).
fn low_bits(ids: &[u64]) -> Vec<u32> {
    ids.iter().map(|&id| id as u32).collect()
}
