//! A small, strict reader of binary little-endian PLY point clouds, for checking written files.
//! Independent of spume. Include with `#[path = "common/ply.rs"] mod ply;`.
#![allow(dead_code)] // each test crate uses some of these

use std::path::Path;

/// One `element vertex` of fixed-size scalar properties.
#[derive(Clone, Debug)]
pub struct Ply {
    pub count: usize,
    pub comments: Vec<String>,
    /// (type, name) in record order.
    pub props: Vec<(String, String)>,
    /// The header, up to and including `end_header\n`.
    pub header: String,
    body: Vec<u8>,
    /// Byte offset of each property in a record.
    offsets: Vec<usize>,
    record: usize,
}

/// Size in bytes of a PLY scalar type, or None if it is not one.
pub fn type_size(ty: &str) -> Option<usize> {
    Some(match ty {
        "char" | "uchar" => 1,
        "short" | "ushort" => 2,
        "int" | "uint" | "float" => 4,
        "double" => 8,
        _ => return None,
    })
}

/// Reads and checks a file; see [`parse`].
pub fn read(path: impl AsRef<Path>) -> Result<Ply, String> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Parses a whole file: the header strictly, then exactly `count` records and nothing more.
pub fn parse(bytes: &[u8]) -> Result<Ply, String> {
    const END: &[u8] = b"\nend_header\n";
    let end = bytes
        .windows(END.len())
        .position(|w| w == END)
        .ok_or("no `end_header` line")?
        + END.len();
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| "header is not UTF-8")?;
    if !header.is_ascii() || header.contains('\r') {
        return Err("header must be ASCII with \\n line ends".into());
    }
    let mut lines = header.strip_suffix('\n').unwrap().split('\n');
    if lines.next() != Some("ply") {
        return Err("first line is not `ply`".into());
    }
    if lines.next() != Some("format binary_little_endian 1.0") {
        return Err("second line is not `format binary_little_endian 1.0`".into());
    }
    let mut count = None;
    let mut comments = Vec::new();
    let mut props: Vec<(String, String)> = Vec::new();
    let mut ended = false;
    for line in lines {
        if ended {
            return Err(format!("line {line:?} after end_header"));
        }
        let words: Vec<&str> = line.split(' ').collect();
        match words[0] {
            "comment" => {
                if count.is_some() {
                    return Err("comment after the element line".into());
                }
                comments.push(
                    line.strip_prefix("comment")
                        .unwrap()
                        .trim_start()
                        .to_string(),
                );
            }
            "element" => {
                if count.is_some() {
                    return Err("more than one element".into());
                }
                match words[..] {
                    ["element", "vertex", n] => {
                        count = Some(n.parse::<usize>().map_err(|_| format!("bad count {n:?}"))?)
                    }
                    _ => return Err(format!("expected `element vertex N`, got {line:?}")),
                }
            }
            "property" => {
                if count.is_none() {
                    return Err("property before the element line".into());
                }
                let [_, ty, name] = words[..] else {
                    return Err(format!("expected `property TYPE NAME`, got {line:?}"));
                };
                if type_size(ty).is_none() {
                    return Err(format!("unknown property type {ty:?}"));
                }
                if name.is_empty() || props.iter().any(|p| p.1 == name) {
                    return Err(format!("empty or repeated property name {name:?}"));
                }
                props.push((ty.to_string(), name.to_string()));
            }
            "end_header" if words.len() == 1 => ended = true,
            _ => return Err(format!("unexpected header line {line:?}")),
        }
    }
    let count = count.ok_or("no `element vertex N` line")?;
    if props.is_empty() {
        return Err("no properties".into());
    }
    let mut offsets = Vec::with_capacity(props.len());
    let mut record = 0;
    for (ty, _) in &props {
        offsets.push(record);
        record += type_size(ty).unwrap();
    }
    let body = &bytes[end..];
    let expected = count
        .checked_mul(record)
        .ok_or("count * record size overflows")?;
    if body.len() != expected {
        return Err(format!(
            "body has {} bytes, expected {count} records of {record} bytes = {expected}",
            body.len()
        ));
    }
    Ok(Ply {
        count,
        comments,
        props,
        header: header.to_string(),
        body: body.to_vec(),
        offsets,
        record,
    })
}

impl Ply {
    pub fn has(&self, name: &str) -> bool {
        self.index(name).is_some()
    }

    /// Property names in record order.
    pub fn names(&self) -> Vec<&str> {
        self.props.iter().map(|p| p.1.as_str()).collect()
    }

    /// The PLY type of a property.
    pub fn type_of(&self, name: &str) -> Option<&str> {
        self.index(name).map(|i| self.props[i].0.as_str())
    }

    /// Bytes of one record.
    pub fn record_size(&self) -> usize {
        self.record
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.props.iter().position(|p| p.1 == name)
    }

    /// Values of a property as f64 (exact for every PLY scalar type). Panics if it is missing.
    pub fn f64s(&self, name: &str) -> Vec<f64> {
        let i = self
            .index(name)
            .unwrap_or_else(|| panic!("no property {name:?} in {:?}", self.names()));
        let (ty, off) = (self.props[i].0.as_str(), self.offsets[i]);
        let size = type_size(ty).unwrap();
        self.body
            .chunks_exact(self.record)
            .map(|r| {
                let b = &r[off..off + size];
                match ty {
                    "char" => b[0] as i8 as f64,
                    "uchar" => b[0] as f64,
                    "short" => i16::from_le_bytes([b[0], b[1]]) as f64,
                    "ushort" => u16::from_le_bytes([b[0], b[1]]) as f64,
                    "int" => i32::from_le_bytes(b.try_into().unwrap()) as f64,
                    "uint" => u32::from_le_bytes(b.try_into().unwrap()) as f64,
                    "float" => f32::from_le_bytes(b.try_into().unwrap()) as f64,
                    "double" => f64::from_le_bytes(b.try_into().unwrap()),
                    _ => unreachable!(),
                }
            })
            .collect()
    }

    /// Values of a property converted to f32 (exact for float, char, short; rounded for
    /// large int/uint and for double). Panics if it is missing.
    pub fn f32s(&self, name: &str) -> Vec<f32> {
        self.f64s(name).into_iter().map(|v| v as f32).collect()
    }

    /// Values of an integer property. Panics if it is missing or floating point.
    pub fn i64s(&self, name: &str) -> Vec<i64> {
        let ty = self.type_of(name).unwrap_or("missing");
        assert!(
            !matches!(ty, "float" | "double" | "missing"),
            "property {name:?} is {ty}, not an integer"
        );
        self.f64s(name).into_iter().map(|v| v as i64).collect()
    }

    /// `[x, y, z]` per record from three float-convertible properties.
    pub fn vec3s(&self, x: &str, y: &str, z: &str) -> Vec<[f32; 3]> {
        let (x, y, z) = (self.f32s(x), self.f32s(y), self.f32s(z));
        (0..self.count).map(|i| [x[i], y[i], z[i]]).collect()
    }
}

/// The attributes spume's exports promise, in order (README "Particle exports").
#[allow(dead_code)]
pub const WATER_PROPS: [&str; 8] = ["x", "y", "z", "vx", "vy", "vz", "angular_speed", "id"];
#[allow(dead_code)]
pub const FOAM_PROPS: [&str; 10] = [
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "life",
    "kind",
    "angular_speed",
    "id",
];
