//! Reading water caches: PLY point clouds written by spume, Houdini, Blender or a FLIP solver.
//!
//! [`read_water_ply`] reads the `vertex` element of one PLY 1.0 file (ascii, binary little- or
//! big-endian, any scalar type, other elements and list properties skipped); [`cache_frames`] lists
//! the frames of a cache in frame order. Errors name the file and what is wrong; a broken file is
//! an error, never a panic, and no buffer is sized from a header count the file is too short to
//! hold.

use crate::error::{Error, ErrorKind, Result};
use crate::math::Vec3;
use std::cmp::Ordering;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// One frame of a water cache.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WaterPoints {
    /// Particle positions (`x y z`).
    pub positions: Vec<Vec3>,
    /// Particle velocities, one per position.
    pub velocities: Vec<Vec3>,
    /// Stable particle ids (`id`, `pid` or `particle_id`), when the file has them.
    pub ids: Option<Vec<u64>>,
}

/// The velocity property names accepted, in order of preference (spume writes `vx vy vz`; the
/// others are spellings common in exports from DCC tools and FLIP solvers).
pub const VELOCITY_NAMES: [[&str; 3]; 4] = [
    ["vx", "vy", "vz"],
    ["velocity_x", "velocity_y", "velocity_z"],
    ["v_x", "v_y", "v_z"],
    ["velx", "vely", "velz"],
];

/// The id property names accepted, in order of preference; the property must be an integer type.
pub const ID_NAMES: [&str; 3] = ["id", "pid", "particle_id"];

/// Bytes of binary records read per call.
const CHUNK_BYTES: usize = 256 * 1024;
/// Longest header line, and longest header, accepted.
const MAX_HEADER_LINE: u64 = 64 * 1024;
const MAX_HEADER: u64 = 4 * 1024 * 1024;
/// Longest ASCII body line accepted.
const MAX_ASCII_LINE: u64 = 16 * 1024 * 1024;

const TYPE_NAMES: &str = "char uchar short ushort int uint float double \
     (or int8 uint8 int16 uint16 int32 uint32 float32 float64)";

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Ty::I8 => "char",
            Ty::U8 => "uchar",
            Ty::I16 => "short",
            Ty::U16 => "ushort",
            Ty::I32 => "int",
            Ty::U32 => "uint",
            Ty::F32 => "float",
            Ty::F64 => "double",
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Ty::F32 | Ty::F64)
    }

    /// The range of an integer type.
    fn range(self) -> (i64, i64) {
        match self {
            Ty::I8 => (i8::MIN.into(), i8::MAX.into()),
            Ty::U8 => (0, u8::MAX.into()),
            Ty::I16 => (i16::MIN.into(), i16::MAX.into()),
            Ty::U16 => (0, u16::MAX.into()),
            Ty::I32 => (i32::MIN.into(), i32::MAX.into()),
            Ty::U32 => (0, u32::MAX.into()),
            Ty::F32 | Ty::F64 => (i64::MIN, i64::MAX),
        }
    }
}

/// `N` bytes from the start of `b`, in little-endian order.
#[inline]
fn le<const N: usize>(b: &[u8], big: bool) -> [u8; N] {
    let mut a = [0u8; N];
    a.copy_from_slice(&b[..N]);
    if big {
        a.reverse();
    }
    a
}

/// A binary value as f32 (doubles rounded to nearest, integers converted).
#[inline]
fn bin_f32(ty: Ty, b: &[u8], big: bool) -> f32 {
    match ty {
        Ty::F32 => f32::from_le_bytes(le(b, big)),
        Ty::F64 => f64::from_le_bytes(le(b, big)) as f32,
        _ => bin_int(ty, b, big) as f32,
    }
}

/// A binary integer value (`ty` is an integer type).
#[inline]
fn bin_int(ty: Ty, b: &[u8], big: bool) -> i64 {
    match ty {
        Ty::I8 => i8::from_le_bytes(le(b, big)).into(),
        Ty::U8 => b[0].into(),
        Ty::I16 => i16::from_le_bytes(le(b, big)).into(),
        Ty::U16 => u16::from_le_bytes(le(b, big)).into(),
        Ty::I32 => i32::from_le_bytes(le(b, big)).into(),
        Ty::U32 => u32::from_le_bytes(le(b, big)).into(),
        Ty::F32 => f32::from_le_bytes(le(b, big)) as i64,
        Ty::F64 => f64::from_le_bytes(le(b, big)) as i64,
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Scalar(Ty),
    List { count: Ty, item: Ty },
}

#[derive(Clone, Debug)]
struct Prop {
    name: String,
    kind: Kind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Prop>,
}

impl Element {
    /// Bytes of one binary record, if it has no list property.
    fn fixed_size(&self) -> Option<u64> {
        self.props.iter().try_fold(0u64, |s, p| match p.kind {
            Kind::Scalar(t) => Some(s + t.size() as u64),
            Kind::List { .. } => None,
        })
    }

    /// The fewest bytes one binary record can take (a list takes at least its count).
    fn min_size(&self) -> u64 {
        self.props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(t) | Kind::List { count: t, .. } => t.size() as u64,
            })
            .sum()
    }

    fn prop_names(&self) -> String {
        let names: Vec<&str> = self.props.iter().map(|p| p.name.as_str()).collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(" ")
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    Binary { big: bool },
}

struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Bytes up to and including the `end_header` line.
    len: u64,
    /// Lines up to and including the `end_header` line.
    lines: usize,
}

/// The file name in messages.
fn shown(path: &Path) -> String {
    path.display().to_string()
}

/// An error about the contents of `path`.
fn bad(path: &Path, msg: impl std::fmt::Display) -> Error {
    Error::invalid(format!("{}: {msg}", shown(path)))
}

fn io_err(path: &Path, e: std::io::Error) -> Error {
    Error::new(
        ErrorKind::Io,
        format!("cannot read PLY file {}: {e}", shown(path)),
    )
}

/// Reads one line (up to `max` bytes, `\n` included) into `buf`; returns the bytes read (0 at the
/// end of the file), or `max + 1` or more if the line is longer.
fn read_line(r: &mut impl BufRead, buf: &mut Vec<u8>, max: u64) -> std::io::Result<u64> {
    buf.clear();
    let n = r.take(max + 1).read_until(b'\n', buf)?;
    Ok(n as u64)
}

/// `line` without its `\n` or `\r\n`.
fn trim_eol(line: &[u8]) -> &[u8] {
    let line = line.strip_suffix(b"\n").unwrap_or(line);
    line.strip_suffix(b"\r").unwrap_or(line)
}

fn parse_header(path: &Path, r: &mut impl BufRead) -> Result<Header> {
    let mut buf = Vec::new();
    let mut len = 0u64;
    let first = read_line(r, &mut buf, MAX_HEADER_LINE).map_err(|e| io_err(path, e))?;
    if trim_eol(&buf).trim_ascii_end() != b"ply" || first > MAX_HEADER_LINE {
        return Err(bad(
            path,
            "not a PLY file: it does not begin with the line `ply`",
        ));
    }
    len += first;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut line_no = 1usize;
    loop {
        line_no += 1;
        let n = read_line(r, &mut buf, MAX_HEADER_LINE).map_err(|e| io_err(path, e))?;
        if n == 0 {
            return Err(bad(
                path,
                format!(
                    "missing end_header: the file ends after {} header lines",
                    line_no - 1
                ),
            ));
        }
        if n > MAX_HEADER_LINE {
            return Err(bad(
                path,
                format!(
                    "header line {line_no} is longer than {} KiB: missing end_header?",
                    MAX_HEADER_LINE / 1024
                ),
            ));
        }
        len += n;
        if len > MAX_HEADER {
            return Err(bad(
                path,
                format!(
                    "header longer than {} MiB at line {line_no}: missing end_header?",
                    MAX_HEADER / (1024 * 1024)
                ),
            ));
        }
        let text = String::from_utf8_lossy(trim_eol(&buf));
        let tokens: Vec<&str> = text.split_ascii_whitespace().collect();
        let malformed = |why: &str| {
            // At most 80 characters of the line, control characters escaped.
            let line: String = text
                .trim()
                .chars()
                .take(80)
                .flat_map(char::escape_debug)
                .collect();
            bad(
                path,
                format!("header line {line_no} malformed: `{line}`: {why}"),
            )
        };
        match tokens.as_slice() {
            [] => {}
            ["comment" | "obj_info", ..] => {}
            ["end_header"] => break,
            ["format", f, version] => {
                if format.is_some() {
                    return Err(malformed("a second format line"));
                }
                if !elements.is_empty() {
                    return Err(malformed("the format line must come before the elements"));
                }
                let f = match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::Binary { big: false },
                    "binary_big_endian" => Format::Binary { big: true },
                    other => {
                        return Err(bad(
                            path,
                            format!(
                                "unknown format `{other}` at header line {line_no}; accepted: \
                                 ascii, binary_little_endian, binary_big_endian"
                            ),
                        ))
                    }
                };
                if *version != "1.0" && *version != "1" {
                    return Err(bad(
                        path,
                        format!("PLY version {version} at header line {line_no}: only 1.0 is read"),
                    ));
                }
                format = Some(f);
            }
            ["format", ..] => return Err(malformed("expected `format <encoding> 1.0`")),
            ["element", name, count] => {
                let count: u64 = count
                    .parse()
                    .map_err(|_| malformed("the count is not a non-negative integer"))?;
                if elements.iter().any(|e| e.name == *name) {
                    return Err(malformed("a second element of this name"));
                }
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            ["element", ..] => return Err(malformed("expected `element <name> <count>`")),
            ["property", rest @ ..] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| malformed("a property before any element"))?;
                let ty = |s: &str| {
                    Ty::parse(s).ok_or_else(|| {
                        bad(
                            path,
                            format!(
                                "unknown type `{s}` at header line {line_no}; accepted: {TYPE_NAMES}"
                            ),
                        )
                    })
                };
                let (kind, name) = match rest {
                    ["list", count, item, name] => {
                        let count = ty(count)?;
                        if !count.is_int() {
                            return Err(malformed("a list count must have an integer type"));
                        }
                        (
                            Kind::List {
                                count,
                                item: ty(item)?,
                            },
                            name,
                        )
                    }
                    ["list", ..] => {
                        return Err(malformed(
                            "expected `property list <count type> <item type> <name>`",
                        ))
                    }
                    [t, name] => (Kind::Scalar(ty(t)?), name),
                    _ => return Err(malformed("expected `property <type> <name>`")),
                };
                if el.props.iter().any(|p| p.name == *name) {
                    return Err(malformed("a second property of this name in the element"));
                }
                el.props.push(Prop {
                    name: name.to_string(),
                    kind,
                });
            }
            _ => {
                return Err(malformed(
                    "expected format, element, property, comment, obj_info or end_header",
                ))
            }
        }
    }
    let format = format.ok_or_else(|| bad(path, "no `format` line in the header"))?;
    Ok(Header {
        format,
        elements,
        len,
        lines: line_no,
    })
}

/// Where a vertex property's value goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    /// Component 0..3 of the position, 3..6 of the velocity.
    Comp(usize),
    Id,
    Unused,
}

/// The vertex properties read, in record order.
struct Layout {
    targets: Vec<Target>,
    /// Names of the six components, for messages.
    names: [String; 6],
    has_id: bool,
}

fn layout(path: &Path, v: &Element) -> Result<Layout> {
    let find = |name: &str| v.props.iter().position(|p| p.name == name);
    let scalar = |i: usize| -> Result<Ty> {
        match v.props[i].kind {
            Kind::Scalar(t) => Ok(t),
            Kind::List { .. } => Err(bad(
                path,
                format!(
                    "vertex property `{}` is a list; it must be a scalar",
                    v.props[i].name
                ),
            )),
        }
    };
    let mut targets = vec![Target::Unused; v.props.len()];
    let mut names: [String; 6] = Default::default();
    for (k, name) in ["x", "y", "z"].into_iter().enumerate() {
        let i = find(name).ok_or_else(|| {
            bad(
                path,
                format!(
                    "the vertex element has no `{name}` property (its properties: {})",
                    v.prop_names()
                ),
            )
        })?;
        scalar(i)?;
        targets[i] = Target::Comp(k);
        names[k] = name.to_string();
    }
    let vel = VELOCITY_NAMES
        .iter()
        .find_map(|set| {
            let idx = [find(set[0])?, find(set[1])?, find(set[2])?];
            Some((set, idx))
        })
        .ok_or_else(|| {
            let accepted: Vec<String> = VELOCITY_NAMES.iter().map(|s| s.join(" ")).collect();
            bad(
                path,
                format!(
                    "no velocity (foam needs the water's velocity): the vertex properties are \
                     `{}`; accepted velocity names: {}",
                    v.prop_names(),
                    accepted.join(", ")
                ),
            )
        })?;
    for k in 0..3 {
        scalar(vel.1[k])?;
        targets[vel.1[k]] = Target::Comp(3 + k);
        names[3 + k] = vel.0[k].to_string();
    }
    let mut has_id = false;
    if let Some(i) = ID_NAMES.iter().find_map(|n| find(n)) {
        let t = scalar(i)?;
        if !t.is_int() {
            return Err(bad(
                path,
                format!(
                    "vertex property `{}` is {}; particle ids must have an integer type",
                    v.props[i].name,
                    t.name()
                ),
            ));
        }
        targets[i] = Target::Id;
        has_id = true;
    }
    Ok(Layout {
        targets,
        names,
        has_id,
    })
}

/// Collects the vertices, checking each.
struct Sink<'a> {
    path: &'a Path,
    layout: &'a Layout,
    count: u64,
    out: WaterPoints,
    ids: Vec<u64>,
}

impl<'a> Sink<'a> {
    fn new(path: &'a Path, layout: &'a Layout, count: u64, reserve: usize) -> Self {
        let reserve = reserve.min(usize::try_from(count).unwrap_or(usize::MAX));
        Sink {
            path,
            layout,
            count,
            out: WaterPoints {
                positions: Vec::with_capacity(reserve),
                velocities: Vec::with_capacity(reserve),
                ids: None,
            },
            ids: Vec::with_capacity(if layout.has_id { reserve } else { 0 }),
        }
    }

    fn push(&mut self, c: &[f32; 6], id: i64) -> Result<()> {
        let k = self.out.positions.len();
        if let Some(j) = c.iter().position(|x| !x.is_finite()) {
            return Err(bad(
                self.path,
                format!(
                    "non-finite value at vertex {k} of {}: {} = {} (positions and velocities \
                     must be finite as f32)",
                    self.count, self.layout.names[j], c[j]
                ),
            ));
        }
        if self.layout.has_id {
            let id = u64::try_from(id).map_err(|_| {
                bad(
                    self.path,
                    format!("negative particle id {id} at vertex {k}"),
                )
            })?;
            self.ids.push(id);
        }
        self.out.positions.push(Vec3::new(c[0], c[1], c[2]));
        self.out.velocities.push(Vec3::new(c[3], c[4], c[5]));
        Ok(())
    }

    fn done(mut self) -> WaterPoints {
        if self.layout.has_id {
            self.out.ids = Some(self.ids);
        }
        self.out
    }
}

/// Reads the `vertex` element of a PLY file: positions from `x y z`, velocities from one of
/// [`VELOCITY_NAMES`], ids from one of [`ID_NAMES`] if present.
///
/// Reads PLY 1.0 in `ascii`, `binary_little_endian` and `binary_big_endian`, with any of the
/// standard scalar types (and their `int8`..`float64` aliases), converted to `f32` (ids to `u64`).
/// Other elements and properties, list properties included, are skipped; elements after the
/// vertices are not read at all. ASCII files hold one element item per line (blank lines are
/// skipped). Ids must be an integer type and not negative.
///
/// Errors name the file and the header line, body line or vertex: `InvalidArgument` for contents
/// that are not a readable water cache (not PLY, unknown format or type, malformed header line,
/// no `end_header`, no vertex element, no position or velocity, truncated, not a number,
/// non-finite as f32), `Io` when the file cannot be opened or read.
pub fn read_water_ply(path: &Path) -> Result<WaterPoints> {
    let file = File::open(path).map_err(|e| io_err(path, e))?;
    let file_len = file.metadata().map_err(|e| io_err(path, e))?.len();
    let mut r = BufReader::with_capacity(CHUNK_BYTES, file);
    let header = parse_header(path, &mut r)?;
    let vi = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| {
            let names: Vec<&str> = header.elements.iter().map(|e| e.name.as_str()).collect();
            bad(
                path,
                format!(
                    "no vertex element (elements: {})",
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                ),
            )
        })?;
    let layout = layout(path, &header.elements[vi])?;
    let mut body = Body {
        path,
        r,
        pos: header.len,
        file_len,
    };
    match header.format {
        Format::Binary { big } => {
            for el in &header.elements[..vi] {
                body.skip_binary(el, big)?;
            }
            body.read_binary_vertices(&header.elements[vi], &layout, big)
        }
        Format::Ascii => {
            let mut lines = AsciiLines {
                body,
                line: Vec::new(),
                line_no: header.lines,
            };
            for el in &header.elements[..vi] {
                lines.skip(el)?;
            }
            lines.read_vertices(&header.elements[vi], &layout)
        }
    }
}

/// The file after the header, read forward once.
struct Body<'a> {
    path: &'a Path,
    r: BufReader<File>,
    /// Bytes consumed from the start of the file.
    pos: u64,
    file_len: u64,
}

impl Body<'_> {
    fn left(&self) -> u64 {
        self.file_len.saturating_sub(self.pos)
    }

    /// Skips `n` bytes, or fails with `truncated()` if the file is shorter.
    fn skip(&mut self, n: u64, truncated: impl FnOnce(&Self) -> Error) -> Result<()> {
        if n > self.left() {
            return Err(truncated(self));
        }
        // n <= the file's length, which fits in an i64.
        self.r
            .seek_relative(n as i64)
            .map_err(|e| io_err(self.path, e))?;
        self.pos += n;
        Ok(())
    }

    /// Reads exactly `buf.len()` bytes, or fails with `truncated()` at the end of the file.
    fn read(&mut self, buf: &mut [u8], truncated: impl FnOnce(&Self) -> Error) -> Result<()> {
        if buf.len() as u64 > self.left() {
            return Err(truncated(self));
        }
        match self.r.read_exact(buf) {
            Ok(()) => {
                self.pos += buf.len() as u64;
                Ok(())
            }
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => Err(truncated(self)),
            Err(e) => Err(io_err(self.path, e)),
        }
    }

    fn truncated_in(&self, el: &Element, item: u64) -> Error {
        bad(
            self.path,
            format!(
                "file truncated in element `{}` at item {item} of {} (byte {} of {})",
                el.name, el.count, self.pos, self.file_len
            ),
        )
    }

    /// Skips a binary element that comes before the vertices.
    fn skip_binary(&mut self, el: &Element, big: bool) -> Result<()> {
        if let Some(size) = el.fixed_size() {
            let need = el.count.saturating_mul(size);
            return self.skip(need, |b| {
                bad(
                    b.path,
                    format!(
                        "file truncated: element `{}` needs {need} bytes ({} items of {size}) \
                         from byte {}, the file has {} left",
                        el.name,
                        el.count,
                        b.pos,
                        b.left()
                    ),
                )
            });
        }
        for item in 0..el.count {
            self.skip_binary_item(el, item, big)?;
        }
        Ok(())
    }

    /// Skips one record with list properties.
    fn skip_binary_item(&mut self, el: &Element, item: u64, big: bool) -> Result<()> {
        let mut pending = 0u64;
        let mut b = [0u8; 8];
        for p in &el.props {
            match p.kind {
                Kind::Scalar(t) => pending += t.size() as u64,
                Kind::List { count, item: it } => {
                    self.skip(pending, |s| s.truncated_in(el, item))?;
                    let b = &mut b[..count.size()];
                    self.read(b, |s| s.truncated_in(el, item))?;
                    let n = bin_int(count, b, big);
                    let n = u64::try_from(n).map_err(|_| {
                        bad(
                            self.path,
                            format!(
                                "negative list length {n} in property `{}` of element `{}` \
                                 item {item}",
                                p.name, el.name
                            ),
                        )
                    })?;
                    pending = n.saturating_mul(it.size() as u64);
                }
            }
        }
        self.skip(pending, |s| s.truncated_in(el, item))
    }

    fn read_binary_vertices(
        mut self,
        el: &Element,
        layout: &Layout,
        big: bool,
    ) -> Result<WaterPoints> {
        let n = el.count;
        // Each vertex takes at least min_size bytes: never reserve more than the file can hold.
        let fits = self.left() / el.min_size().max(1);
        let mut sink = Sink::new(self.path, layout, n, fits.min(n) as usize);
        let truncated = |s: &Self, k: u64| {
            bad(
                s.path,
                format!(
                    "file truncated at vertex {k} of {n} (byte {} of {})",
                    s.pos, s.file_len
                ),
            )
        };
        let Some(rec) = el.fixed_size() else {
            // Vertices with list properties: one record at a time.
            let mut b = [0u8; 8];
            for k in 0..n {
                let mut c = [0f32; 6];
                let mut id = 0i64;
                for (p, &t) in el.props.iter().zip(&layout.targets) {
                    match p.kind {
                        Kind::Scalar(ty) => {
                            let b = &mut b[..ty.size()];
                            self.read(b, |s| truncated(s, k))?;
                            match t {
                                Target::Comp(j) => c[j] = bin_f32(ty, b, big),
                                Target::Id => id = bin_int(ty, b, big),
                                Target::Unused => {}
                            }
                        }
                        Kind::List { count, item } => {
                            let b = &mut b[..count.size()];
                            self.read(b, |s| truncated(s, k))?;
                            let len = bin_int(count, b, big);
                            let len = u64::try_from(len).map_err(|_| {
                                bad(
                                    self.path,
                                    format!(
                                        "negative list length {len} in property `{}` of \
                                         vertex {k}",
                                        p.name
                                    ),
                                )
                            })?;
                            self.skip(len.saturating_mul(item.size() as u64), |s| truncated(s, k))?;
                        }
                    }
                }
                sink.push(&c, id)?;
            }
            return Ok(sink.done());
        };
        let need = n.saturating_mul(rec);
        if need > self.left() {
            return Err(bad(
                self.path,
                format!(
                    "file truncated at vertex {} of {n}: {n} vertices of {rec} bytes need {need} \
                     bytes from byte {}, the file has {} left",
                    self.left() / rec,
                    self.pos,
                    self.left()
                ),
            ));
        }
        // (offset in the record, type, target) of the properties read.
        let mut slots = Vec::new();
        let mut off = 0usize;
        for (p, &t) in el.props.iter().zip(&layout.targets) {
            if let Kind::Scalar(ty) = p.kind {
                if t != Target::Unused {
                    slots.push((off, ty, t));
                }
                off += ty.size();
            }
        }
        let rec = rec as usize;
        let per_chunk = (CHUNK_BYTES / rec).max(1).min(n as usize);
        let mut buf = vec![0u8; per_chunk * rec];
        let mut k = 0u64;
        while k < n {
            let m = per_chunk.min((n - k) as usize);
            let chunk = &mut buf[..m * rec];
            self.read(chunk, |s| truncated(s, k))?;
            for r in chunk.chunks_exact(rec) {
                let mut c = [0f32; 6];
                let mut id = 0i64;
                for &(off, ty, t) in &slots {
                    let b = &r[off..];
                    match t {
                        Target::Comp(j) => c[j] = bin_f32(ty, b, big),
                        Target::Id => id = bin_int(ty, b, big),
                        Target::Unused => {}
                    }
                }
                sink.push(&c, id)?;
            }
            k += m as u64;
        }
        Ok(sink.done())
    }
}

/// The ASCII body, one element item per line (blank lines are skipped).
struct AsciiLines<'a> {
    body: Body<'a>,
    line: Vec<u8>,
    /// The number of the line in `line`, counted from the top of the file.
    line_no: usize,
}

impl AsciiLines<'_> {
    /// Reads the next non-blank line into `self.line`; false at the end of the file.
    fn next(&mut self) -> Result<bool> {
        loop {
            let n = read_line(&mut self.body.r, &mut self.line, MAX_ASCII_LINE)
                .map_err(|e| io_err(self.body.path, e))?;
            if n == 0 {
                return Ok(false);
            }
            self.line_no += 1;
            if n > MAX_ASCII_LINE {
                return Err(bad(
                    self.body.path,
                    format!(
                        "line {} is longer than {} MiB",
                        self.line_no,
                        MAX_ASCII_LINE / (1024 * 1024)
                    ),
                ));
            }
            self.body.pos += n;
            if !self.line.iter().all(u8::is_ascii_whitespace) {
                return Ok(true);
            }
        }
    }

    fn skip(&mut self, el: &Element) -> Result<()> {
        for item in 0..el.count {
            if !self.next()? {
                return Err(bad(
                    self.body.path,
                    format!(
                        "file truncated in element `{}` at item {item} of {} (after line {})",
                        el.name, el.count, self.line_no
                    ),
                ));
            }
        }
        Ok(())
    }

    fn read_vertices(mut self, el: &Element, layout: &Layout) -> Result<WaterPoints> {
        let n = el.count;
        let path = self.body.path;
        // Each vertex line holds at least one character and a separator per property.
        let fits = self.body.left() / (2 * el.props.len().max(1) as u64);
        let mut sink = Sink::new(path, layout, n, fits.min(n) as usize);
        for k in 0..n {
            if !self.next()? {
                return Err(bad(
                    path,
                    format!(
                        "file truncated at vertex {k} of {n} (the file ends after line {})",
                        self.line_no
                    ),
                ));
            }
            let line_no = self.line_no;
            let mut tokens = self
                .line
                .split(u8::is_ascii_whitespace)
                .filter(|t| !t.is_empty());
            let mut c = [0f32; 6];
            let mut id = 0i64;
            let mut got = 0usize;
            let mut next = |ty: Ty, what: &dyn Fn() -> String| -> Result<Num> {
                let tok = tokens.next().ok_or_else(|| {
                    bad(
                        path,
                        format!(
                            "line {line_no}: vertex {k} ends after {got} values, before {}",
                            what()
                        ),
                    )
                })?;
                got += 1;
                parse_num(tok, ty).map_err(|why| {
                    bad(
                        path,
                        format!(
                            "line {line_no}: `{}` {why} ({} of vertex {k})",
                            String::from_utf8_lossy(tok),
                            what()
                        ),
                    )
                })
            };
            for (p, &t) in el.props.iter().zip(&layout.targets) {
                let what = || format!("property `{}`", p.name);
                match p.kind {
                    Kind::Scalar(ty) => match (next(ty, &what)?, t) {
                        (v, Target::Comp(j)) => c[j] = v.as_f32(),
                        (Num::Int(v), Target::Id) => id = v,
                        _ => {}
                    },
                    Kind::List { count, item } => {
                        let len = match next(count, &what)? {
                            Num::Int(v) if v >= 0 => v,
                            _ => {
                                return Err(bad(
                                    path,
                                    format!(
                                        "line {line_no}: negative list length in property `{}` \
                                         of vertex {k}",
                                        p.name
                                    ),
                                ))
                            }
                        };
                        for _ in 0..len {
                            next(item, &what)?;
                        }
                    }
                }
            }
            if tokens.next().is_some() {
                return Err(bad(
                    path,
                    format!(
                        "line {line_no}: vertex {k} has more values than the header's properties \
                         ({})",
                        el.prop_names()
                    ),
                ));
            }
            sink.push(&c, id)?;
        }
        Ok(sink.done())
    }
}

/// An ASCII value of a property's type.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Num {
    Int(i64),
    Float(f64),
}

impl Num {
    fn as_f32(self) -> f32 {
        match self {
            Num::Int(v) => v as f32,
            Num::Float(v) => v as f32,
        }
    }
}

/// Parses an ASCII token as a value of type `ty`; the error says why it is not one.
fn parse_num(tok: &[u8], ty: Ty) -> std::result::Result<Num, String> {
    let s = std::str::from_utf8(tok).map_err(|_| "is not a number".to_string())?;
    if ty.is_int() {
        let v: i64 = s.parse().map_err(|_| {
            if s.parse::<f64>().is_ok() {
                format!("is not an integer (the property is {})", ty.name())
            } else {
                "is not a number".to_string()
            }
        })?;
        let (lo, hi) = ty.range();
        if v < lo || v > hi {
            return Err(format!("is out of range for {}", ty.name()));
        }
        Ok(Num::Int(v))
    } else {
        s.parse::<f64>()
            .map(Num::Float)
            .map_err(|_| "is not a number".to_string())
    }
}

// ---- Frames of a cache ------------------------------------------------------------------------

/// A file name pattern: `prefix`, a run of digits (the frame number), `suffix`.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Pattern {
    prefix: String,
    suffix: String,
}

/// The frame field of a file name: a `#` run or a `%d`, `%4d`, `%04d` printf field (`%%` is a
/// literal `%`). None if there is none.
fn parse_pattern(name: &str) -> std::result::Result<Option<Pattern>, String> {
    let mut prefix = String::new();
    let mut suffix = String::new();
    let mut fields = 0;
    let mut chars = name.chars().peekable();
    while let Some(ch) = chars.next() {
        let out = if fields == 0 {
            &mut prefix
        } else {
            &mut suffix
        };
        match ch {
            '#' => {
                while chars.peek() == Some(&'#') {
                    chars.next();
                }
                fields += 1;
            }
            '%' if chars.peek() == Some(&'%') => {
                chars.next();
                out.push('%');
            }
            '%' => {
                let mut spec = String::from('%');
                while let Some(&d) = chars.peek().filter(|c| c.is_ascii_digit()) {
                    spec.push(d);
                    chars.next();
                }
                if chars.next() != Some('d') {
                    return Err(format!(
                        "`{spec}` in `{name}` is not a frame field: use %d, %4d or %04d (or #### \
                         or %% for a percent sign)"
                    ));
                }
                fields += 1;
            }
            c => out.push(c),
        }
        if fields > 1 {
            return Err(format!(
                "`{name}` has more than one frame field (# run or %d)"
            ));
        }
    }
    Ok((fields == 1).then_some(Pattern { prefix, suffix }))
}

impl Pattern {
    /// The frame digits of `name`, if it matches.
    fn frame<'n>(&self, name: &'n str) -> Option<&'n str> {
        let digits = name
            .strip_prefix(self.prefix.as_str())?
            .strip_suffix(self.suffix.as_str())?;
        (!digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())).then_some(digits)
    }

    fn shown(&self) -> String {
        format!("{}#{}", self.prefix, self.suffix)
    }
}

/// Compares frame numbers given as digit strings, numerically (any length).
fn cmp_frames(a: &str, b: &str) -> Ordering {
    let a = a.trim_start_matches('0');
    let b = b.trim_start_matches('0');
    a.len().cmp(&b.len()).then_with(|| a.cmp(b))
}

/// Sorts (frame digits, path) by frame; two files of one frame are an error.
fn sort_frames(mut frames: Vec<(String, PathBuf)>) -> Result<Vec<PathBuf>> {
    frames.sort_by(|a, b| cmp_frames(&a.0, &b.0).then_with(|| a.1.cmp(&b.1)));
    for w in frames.windows(2) {
        if cmp_frames(&w[0].0, &w[1].0) == Ordering::Equal {
            return Err(Error::invalid(format!(
                "{} and {} are both frame {}",
                w[0].1.display(),
                w[1].1.display(),
                w[0].0.trim_start_matches('0').parse::<u64>().unwrap_or(0)
            )));
        }
    }
    Ok(frames.into_iter().map(|f| f.1).collect())
}

/// The files of a directory: (name, path) of each regular file.
fn list_dir(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let listed = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let entries = std::fs::read_dir(listed).map_err(|e| {
        let kind = if e.kind() == std::io::ErrorKind::NotFound {
            ErrorKind::NotFound
        } else {
            ErrorKind::Io
        };
        Error::new(
            kind,
            format!("cannot list the cache directory {}: {e}", listed.display()),
        )
    })?;
    let mut files = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| {
            Error::new(
                ErrorKind::Io,
                format!("cannot list the cache directory {}: {e}", listed.display()),
            )
        })?;
        let path = dir.join(entry.file_name());
        if path.is_file() {
            files.push((entry.file_name().to_string_lossy().into_owned(), path));
        }
    }
    Ok(files)
}

/// The frames of a water cache, in frame order.
///
/// `spec` is one of:
/// - a directory: every `*.ply` file in it (the extension in any case), which must form one
///   sequence (`water_0001.ply`, `water_0002.ply`, ...: one prefix and suffix around the frame
///   number, the last run of digits in the name); a directory holding two sequences (say
///   `water_*.ply` and `foam_*.ply`) is an error that asks for a pattern;
/// - a pattern whose file name has one `#` run (`cache/water_####.ply`) or one printf field
///   (`%d`, `%4d`, `%04d`; `%%` is a literal `%`), which matches any number of digits;
/// - one existing file: a cache of one frame.
///
/// Frames are sorted by their number, numerically (`frame_9` before `frame_10`); two files with
/// one frame number (`f_7.ply`, `f_007.ply`) are an error. Nothing matching is a `NotFound`
/// error naming the spec.
///
/// ```no_run
/// use spume::io::ply::{cache_frames, read_water_ply};
/// # fn main() -> spume::Result<()> {
/// for frame in cache_frames("houdini/water_####.ply".as_ref())? {
///     let water = read_water_ply(&frame)?;
///     println!("{}: {} particles", frame.display(), water.positions.len());
/// }
/// # Ok(())
/// # }
/// ```
pub fn cache_frames(spec: &Path) -> Result<Vec<PathBuf>> {
    if spec.is_dir() {
        return dir_frames(spec);
    }
    let name = spec.file_name().map(|n| n.to_string_lossy().into_owned());
    let pattern = match &name {
        Some(name) => {
            parse_pattern(name).map_err(|e| Error::invalid(format!("{}: {e}", spec.display())))?
        }
        None => None,
    };
    let Some(pattern) = pattern else {
        if spec.is_file() {
            return Ok(vec![spec.to_path_buf()]);
        }
        return Err(Error::not_found(format!(
            "no water cache at {}: it is not a directory, a file, or a pattern with a frame \
             field (such as water_####.ply or water_%04d.ply)",
            spec.display()
        )));
    };
    let dir = spec.parent().unwrap_or(Path::new(""));
    let frames: Vec<(String, PathBuf)> = list_dir(dir)?
        .into_iter()
        .filter_map(|(name, path)| Some((pattern.frame(&name)?.to_string(), path)))
        .collect();
    if frames.is_empty() {
        return Err(Error::not_found(format!(
            "no file matches the water cache pattern {} (looked for {} in {})",
            spec.display(),
            pattern.shown(),
            if dir.as_os_str().is_empty() {
                Path::new(".").display()
            } else {
                dir.display()
            }
        )));
    }
    sort_frames(frames)
}

/// The single sequence of `*.ply` files in `dir`.
fn dir_frames(dir: &Path) -> Result<Vec<PathBuf>> {
    // One group per (prefix, suffix) around the last run of digits; a name without digits is a
    // group of its own (its whole name as the suffix, an empty frame number).
    struct Group {
        key: Pattern,
        numbered: bool,
        files: Vec<(String, PathBuf)>,
    }
    let mut groups: Vec<Group> = Vec::new();
    for (name, path) in list_dir(dir)? {
        let Some(dot) = name.rfind('.') else { continue };
        if !name[dot + 1..].eq_ignore_ascii_case("ply") {
            continue;
        }
        let stem = &name[..dot];
        let end = stem
            .rfind(|c: char| c.is_ascii_digit())
            .map_or(0, |i| i + 1);
        let start = stem[..end]
            .rfind(|c: char| !c.is_ascii_digit())
            .map_or(0, |i| i + 1);
        // The extension in lower case: `f_0009.PLY` and `f_0010.ply` are one sequence.
        let key = Pattern {
            prefix: stem[..start].to_string(),
            suffix: format!("{}.ply", &stem[end..]),
        };
        let frame = stem[start..end].to_string();
        match groups.iter_mut().find(|g| g.key == key) {
            Some(g) => g.files.push((frame, path)),
            None => groups.push(Group {
                key,
                numbered: end > start,
                files: vec![(frame, path)],
            }),
        }
    }
    let shown = |g: &Group| {
        if g.numbered {
            format!("{} ({} files)", g.key.shown(), g.files.len())
        } else {
            g.key.suffix.clone()
        }
    };
    match groups.len() {
        0 => Err(Error::not_found(format!(
            "the water cache directory {} has no .ply files",
            dir.display()
        ))),
        1 => sort_frames(groups.remove(0).files),
        _ => {
            groups.sort_by(|a, b| {
                (b.numbered, b.files.len())
                    .cmp(&(a.numbered, a.files.len()))
                    .then_with(|| a.key.shown().cmp(&b.key.shown()))
            });
            let list: Vec<String> = groups.iter().take(6).map(shown).collect();
            let first = &groups[0].key;
            Err(Error::invalid(format!(
                "the water cache directory {} holds {} sequences of .ply files: {}{}; give a \
                 pattern such as {}",
                dir.display(),
                groups.len(),
                list.join(", "),
                if groups.len() > 6 { ", ..." } else { "" },
                dir.join(format!("{}####{}", first.prefix, first.suffix))
                    .display()
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pat(prefix: &str, suffix: &str) -> Option<Pattern> {
        Some(Pattern {
            prefix: prefix.into(),
            suffix: suffix.into(),
        })
    }

    #[test]
    fn patterns_have_one_frame_field() {
        assert_eq!(parse_pattern("water_####.ply"), Ok(pat("water_", ".ply")));
        assert_eq!(parse_pattern("water_#.ply"), Ok(pat("water_", ".ply")));
        assert_eq!(parse_pattern("w%04d.ply"), Ok(pat("w", ".ply")));
        assert_eq!(parse_pattern("w%4d.ply"), Ok(pat("w", ".ply")));
        assert_eq!(parse_pattern("%d_w.ply"), Ok(pat("", "_w.ply")));
        assert_eq!(parse_pattern("50%%_#.ply"), Ok(pat("50%_", ".ply")));
        assert_eq!(parse_pattern("water.ply"), Ok(None));
        assert_eq!(parse_pattern("100%%.ply"), Ok(None));
        assert!(parse_pattern("a_##_b_##.ply").is_err());
        assert!(parse_pattern("a_#_%04d.ply").is_err());
        assert!(parse_pattern("a_%s.ply").unwrap_err().contains("%04d"));
        assert!(parse_pattern("a_%04.ply").is_err());
        assert!(parse_pattern("a_%").is_err());
    }

    #[test]
    fn patterns_match_digits_only() {
        let p = pat("water_", ".ply").unwrap();
        assert_eq!(p.frame("water_0001.ply"), Some("0001"));
        assert_eq!(p.frame("water_12345.ply"), Some("12345"));
        assert_eq!(p.frame("water_7.ply"), Some("7"));
        assert_eq!(p.frame("water_.ply"), None);
        assert_eq!(p.frame("water_00a1.ply"), None);
        assert_eq!(p.frame("water_0001.ply.tmp"), None);
        assert_eq!(p.frame("foam_0001.ply"), None);
        assert_eq!(p.frame("water_-1.ply"), None);
    }

    #[test]
    fn frames_compare_as_numbers() {
        assert_eq!(cmp_frames("9", "10"), Ordering::Less);
        assert_eq!(cmp_frames("0009", "10"), Ordering::Less);
        assert_eq!(cmp_frames("010", "10"), Ordering::Equal);
        assert_eq!(cmp_frames("0", "000"), Ordering::Equal);
        assert_eq!(cmp_frames("100", "99"), Ordering::Greater);
        // Longer than u64: still compared exactly.
        assert_eq!(
            cmp_frames("123456789012345678901234", "123456789012345678901235"),
            Ordering::Less
        );
    }

    #[test]
    fn types_and_aliases() {
        for (a, b, size) in [
            ("char", "int8", 1),
            ("uchar", "uint8", 1),
            ("short", "int16", 2),
            ("ushort", "uint16", 2),
            ("int", "int32", 4),
            ("uint", "uint32", 4),
            ("float", "float32", 4),
            ("double", "float64", 8),
        ] {
            let t = Ty::parse(a).unwrap();
            assert_eq!(Ty::parse(b), Some(t));
            assert_eq!(t.size(), size);
            assert_eq!(t.name(), a);
        }
        assert_eq!(Ty::parse("int64"), None);
        assert_eq!(Ty::parse("Float"), None);
    }

    #[test]
    fn binary_values_decode_in_both_byte_orders() {
        let cases: [(Ty, Vec<u8>, f32); 8] = [
            (Ty::I8, vec![0xfe], -2.0),
            (Ty::U8, vec![0xfe], 254.0),
            (Ty::I16, (-300i16).to_le_bytes().to_vec(), -300.0),
            (Ty::U16, 60_000u16.to_le_bytes().to_vec(), 60_000.0),
            (Ty::I32, (-70_000i32).to_le_bytes().to_vec(), -70_000.0),
            (Ty::U32, 4_000_000_000u32.to_le_bytes().to_vec(), 4e9),
            (Ty::F32, 1.5f32.to_le_bytes().to_vec(), 1.5),
            (Ty::F64, 0.1f64.to_le_bytes().to_vec(), 0.1f64 as f32),
        ];
        for (ty, le_bytes, want) in cases {
            let mut be_bytes = le_bytes.clone();
            be_bytes.reverse();
            assert_eq!(bin_f32(ty, &le_bytes, false), want, "{ty:?} LE");
            assert_eq!(bin_f32(ty, &be_bytes, true), want, "{ty:?} BE");
        }
        assert_eq!(
            bin_int(Ty::U32, &u32::MAX.to_be_bytes(), true),
            4_294_967_295
        );
        assert_eq!(bin_int(Ty::I16, &(-2i16).to_be_bytes(), true), -2);
    }

    #[test]
    fn ascii_numbers_are_checked_against_their_type() {
        assert_eq!(parse_num(b"-1.5e3", Ty::F64), Ok(Num::Float(-1500.0)));
        assert_eq!(parse_num(b"7", Ty::F32), Ok(Num::Float(7.0)));
        assert_eq!(parse_num(b"+7", Ty::I32), Ok(Num::Int(7)));
        assert_eq!(parse_num(b"255", Ty::U8), Ok(Num::Int(255)));
        assert!(parse_num(b"256", Ty::U8)
            .unwrap_err()
            .contains("out of range"));
        assert!(parse_num(b"-1", Ty::U32)
            .unwrap_err()
            .contains("out of range"));
        assert!(parse_num(b"1.5", Ty::I32)
            .unwrap_err()
            .contains("not an integer"));
        assert!(parse_num(b"abc", Ty::F32)
            .unwrap_err()
            .contains("not a number"));
        assert!(parse_num(b"1,5", Ty::F32)
            .unwrap_err()
            .contains("not a number"));
        assert!(parse_num(b"\xff", Ty::F32).is_err());
    }
}
