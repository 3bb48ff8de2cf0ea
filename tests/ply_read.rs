//! The water cache reader (`spume::io::ply::read_water_ply`, `cache_frames`): spume's own files,
//! hand-written ASCII and big-endian files, every error, and frame listing.

use spume::io::ply::{cache_frames, read_water_ply, write_water_ply, WaterPoints};
use spume::math::Vec3;
use spume::{Error, ErrorKind};
use std::path::{Path, PathBuf};

/// A fresh, empty directory for one test.
fn dir(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("ply_read")
        .join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `header` lines joined with `eol`, then `end_header`, then `body`.
fn ply_bytes(header: &[&str], eol: &str, body: &[u8]) -> Vec<u8> {
    let mut v = Vec::new();
    for line in header {
        v.extend_from_slice(line.as_bytes());
        v.extend_from_slice(eol.as_bytes());
    }
    v.extend_from_slice(b"end_header");
    v.extend_from_slice(eol.as_bytes());
    v.extend_from_slice(body);
    v
}

fn write(d: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn bits(v: &[Vec3]) -> Vec<[u32; 3]> {
    v.iter()
        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect()
}

/// The error for `path`, checked to name the file and to be of `kind`.
fn err(path: &Path, kind: ErrorKind) -> Error {
    let e = match read_water_ply(path) {
        Ok(w) => panic!("{} read without error: {w:?}", path.display()),
        Err(e) => e,
    };
    assert_eq!(e.kind, kind, "{}", e.message);
    let name = path.file_name().unwrap().to_str().unwrap();
    assert!(e.message.contains(name), "no file name in: {}", e.message);
    e
}

/// The error message for a file of `bytes`, checked to name the file and contain each of `want`.
fn err_with(d: &Path, name: &str, bytes: &[u8], want: &[&str]) -> String {
    let p = write(d, name, bytes);
    let e = err(&p, ErrorKind::InvalidArgument);
    for w in want {
        assert!(e.message.contains(w), "{name}: {w:?} not in: {}", e.message);
    }
    e.message
}

fn water(n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<u64>) {
    let x = (0..n)
        .map(|i| Vec3::new(0.1 + i as f32, -0.25 * i as f32, 1e-7 * (i + 3) as f32))
        .collect();
    let v = (0..n)
        .map(|i| Vec3::new(-3.5 - i as f32, 1e6 + i as f32, 0.3 * (i + 1) as f32))
        .collect();
    let ids = (0..n as u64).map(|i| i * 2_654_435_761).collect();
    (x, v, ids)
}

#[test]
fn spume_water_files_round_trip() {
    let d = dir("round_trip");
    // More than one read chunk (32-byte records, 256 KiB chunks), and an odd count.
    for n in [0, 1, 5, 100_003] {
        let path = d.join(format!("water_{n}.ply"));
        let (x, v, ids) = water(n);
        write_water_ply(&path, &x, &v, &[], &ids).unwrap();
        let w = read_water_ply(&path).unwrap();
        assert_eq!(w.positions.len(), n);
        assert_eq!(bits(&w.positions), bits(&x));
        assert_eq!(bits(&w.velocities), bits(&v));
        let low: Vec<u64> = ids.iter().map(|&i| i & 0xffff_ffff).collect();
        assert_eq!(w.ids.as_deref(), Some(&low[..]));
    }
    // Ids at and above 2^32 keep their low 32 bits (the writer's documented loss).
    let path = d.join("big_ids.ply");
    let (x, v, _) = water(3);
    write_water_ply(&path, &x, &v, &[1.0, 2.0, 3.0], &[u64::MAX, 1 << 32, 7]).unwrap();
    assert_eq!(
        read_water_ply(&path).unwrap().ids,
        Some(vec![0xffff_ffff, 0, 7])
    );
}

#[test]
fn ascii_doubles_with_velocity_x_names_and_a_face_after() {
    let d = dir("ascii");
    let header = [
        "ply",
        "format ascii 1.0",
        "comment exported by hand",
        "obj_info a cache",
        "element vertex 3",
        "property double x",
        "property double y",
        "property double z",
        "property uchar red",
        "property float64 velocity_x",
        "property float64 velocity_y",
        "property float64 velocity_z",
        "element face 2",
        "property list uchar int vertex_indices",
    ];
    let body = "0.1 -2.5e-3 1e2 255 1 2 3\n\
                \n\
                -0 3 0.30000000000000004 0 -1.5 +2 .5\n\
                \t7   8  9 12 10 11 12   \n\
                3 0 1 2\n\
                4 0 1 2 2\n";
    let p = write(&d, "ascii.ply", &ply_bytes(&header, "\n", body.as_bytes()));
    let w = read_water_ply(&p).unwrap();
    assert_eq!(
        w.positions,
        [
            Vec3::new(0.1, -2.5e-3, 100.0),
            Vec3::new(-0.0, 3.0, 0.3),
            Vec3::new(7.0, 8.0, 9.0)
        ]
    );
    assert_eq!(
        w.velocities,
        [
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(-1.5, 2.0, 0.5),
            Vec3::new(10.0, 11.0, 12.0)
        ]
    );
    assert_eq!(w.ids, None);
    // Doubles are rounded to the nearest f32.
    assert_eq!(w.positions[1].z.to_bits(), 0.3f32.to_bits());
    assert_eq!(w.positions[1].x.to_bits(), (-0.0f32).to_bits());

    // The same with \r\n line ends everywhere, an int id, and the face element first.
    let header = [
        "ply",
        "format ascii 1.0",
        "element face 1",
        "property list uchar uint vertex_indices",
        "element vertex 2",
        "property float x",
        "property float y",
        "property float z",
        "property list uchar float uv",
        "property double velocity_x",
        "property double velocity_y",
        "property double velocity_z",
        "property int id",
    ];
    let body = "3 0 1 2\r\n1 2 3 2 0.5 0.25 4 5 6 42\r\n-1 -2 -3 0 -4 -5 -6 0\r\n";
    let p = write(&d, "crlf.ply", &ply_bytes(&header, "\r\n", body.as_bytes()));
    let w = read_water_ply(&p).unwrap();
    assert_eq!(
        w.positions,
        [Vec3::new(1.0, 2.0, 3.0), Vec3::new(-1.0, -2.0, -3.0)]
    );
    assert_eq!(
        w.velocities,
        [Vec3::new(4.0, 5.0, 6.0), Vec3::new(-4.0, -5.0, -6.0)]
    );
    assert_eq!(w.ids, Some(vec![42, 0]));
}

/// Pushes `v` big-endian, byte by byte from its bits.
fn be(out: &mut Vec<u8>, bits: u64, bytes: usize) {
    for i in (0..bytes).rev() {
        out.push((bits >> (8 * i)) as u8);
    }
}

#[test]
fn big_endian_with_a_list_face_before_the_vertices() {
    let d = dir("big_endian");
    let header = [
        "ply",
        "format binary_big_endian 1.0",
        "comment faces first, with lists; mixed vertex types",
        "element face 3",
        "property uchar flags",
        "property list uchar int vertex_indices",
        "property list ushort float weights",
        "element vertex 2",
        "property double x",
        "property float y",
        "property short z",
        "property uint8 alpha",
        "property float vx",
        "property int32 vy",
        "property float64 vz",
        "property ushort pid",
        "element edge 1",
        "property int vertex1",
        "property int vertex2",
    ];
    let mut body = Vec::new();
    // face 0: flags 9, 3 indices, 2 weights
    body.push(9);
    body.push(3);
    for i in [0u32, 1, 0xffff_fffe] {
        be(&mut body, i.into(), 4);
    }
    be(&mut body, 2, 2);
    be(&mut body, 0.5f32.to_bits().into(), 4);
    be(&mut body, 1.5f32.to_bits().into(), 4);
    // face 1: empty lists
    body.extend_from_slice(&[0, 0, 0, 0]);
    // face 2: 1 index (255 would be a lie about the file's length if it were read as a count)
    body.extend_from_slice(&[255, 1, 0, 0, 0, 255, 0, 0]);
    // vertex 0, partly as literal bytes: x = 1.0 (double), y = -2.0 (float), z = -3 (short)
    body.extend_from_slice(&[0x3f, 0xf0, 0, 0, 0, 0, 0, 0]);
    body.extend_from_slice(&[0xc0, 0, 0, 0]);
    body.extend_from_slice(&[0xff, 0xfd]);
    body.push(200);
    be(&mut body, 0.25f32.to_bits().into(), 4);
    be(&mut body, (-70_000i32) as u32 as u64, 4);
    be(&mut body, 1e-3f64.to_bits(), 8);
    body.extend_from_slice(&[0xbe, 0xef]);
    // vertex 1
    be(&mut body, 123.456f64.to_bits(), 8);
    be(&mut body, 7.5f32.to_bits().into(), 4);
    be(&mut body, 32_767, 2);
    body.push(0);
    be(&mut body, (-0.125f32).to_bits().into(), 4);
    be(&mut body, 5, 4);
    be(&mut body, (-1e-3f64).to_bits(), 8);
    be(&mut body, 1, 2);
    // edge, after the vertices
    be(&mut body, 0, 4);
    be(&mut body, 1, 4);
    let p = write(&d, "be.ply", &ply_bytes(&header, "\n", &body));
    let w = read_water_ply(&p).unwrap();
    assert_eq!(
        w.positions,
        [
            Vec3::new(1.0, -2.0, -3.0),
            Vec3::new(123.456f64 as f32, 7.5, 32_767.0)
        ]
    );
    assert_eq!(
        w.velocities,
        [
            Vec3::new(0.25, -70_000.0, 1e-3f64 as f32),
            Vec3::new(-0.125, 5.0, -1e-3f64 as f32)
        ]
    );
    assert_eq!(w.ids, Some(vec![0xbeef, 1]));

    // The same records little-endian, with \r\n header lines: the body starts after the \r\n.
    let le_header: Vec<String> = header
        .iter()
        .map(|l| l.replace("binary_big_endian", "binary_little_endian"))
        .collect();
    let le_header: Vec<&str> = le_header.iter().map(String::as_str).collect();
    let mut le_body = Vec::new();
    le_body.extend_from_slice(&[9, 3]);
    for i in [0u32, 1, 0xffff_fffe] {
        le_body.extend_from_slice(&i.to_le_bytes());
    }
    le_body.extend_from_slice(&2u16.to_le_bytes());
    le_body.extend_from_slice(&0.5f32.to_le_bytes());
    le_body.extend_from_slice(&1.5f32.to_le_bytes());
    le_body.extend_from_slice(&[0, 0, 0, 0]);
    le_body.extend_from_slice(&[255, 1, 0, 0, 0, 255, 0, 0]);
    for (x, y, z, vx, vy, vz, pid) in [
        (
            1.0f64, -2.0f32, -3i16, 0.25f32, -70_000i32, 1e-3f64, 0xbeefu16,
        ),
        (123.456, 7.5, 32_767, -0.125, 5, -1e-3, 1),
    ] {
        le_body.extend_from_slice(&x.to_le_bytes());
        le_body.extend_from_slice(&y.to_le_bytes());
        le_body.extend_from_slice(&z.to_le_bytes());
        le_body.push(7);
        le_body.extend_from_slice(&vx.to_le_bytes());
        le_body.extend_from_slice(&vy.to_le_bytes());
        le_body.extend_from_slice(&vz.to_le_bytes());
        le_body.extend_from_slice(&pid.to_le_bytes());
    }
    let p = write(&d, "le_crlf.ply", &ply_bytes(&le_header, "\r\n", &le_body));
    assert_eq!(read_water_ply(&p).unwrap(), w);
}

#[test]
fn vertices_with_list_properties_are_read_record_by_record() {
    let d = dir("vertex_lists");
    for (format, big) in [("binary_little_endian", false), ("binary_big_endian", true)] {
        let format_line = format!("format {format} 1.0");
        let header = [
            "ply",
            format_line.as_str(),
            "element vertex 3",
            "property float x",
            "property list uchar short neighbours",
            "property float y",
            "property float z",
            "property float v_x",
            "property float v_y",
            "property float v_z",
            "property list int double extra",
            "property uint particle_id",
        ];
        let f = |x: f32| {
            if big {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            }
        };
        let mut body = Vec::new();
        for k in 0..3u32 {
            body.extend_from_slice(&f(k as f32));
            body.push(k as u8); // k shorts
            body.extend(std::iter::repeat_n(0xab, 2 * k as usize));
            for c in 1..6 {
                body.extend_from_slice(&f((10 * k + c) as f32));
            }
            let n = if big {
                (2 * k).to_be_bytes()
            } else {
                (2 * k).to_le_bytes()
            };
            body.extend_from_slice(&n);
            body.extend(std::iter::repeat_n(0xcd, 16 * k as usize));
            let id = 1000 + k;
            body.extend_from_slice(&if big {
                id.to_be_bytes()
            } else {
                id.to_le_bytes()
            });
        }
        let p = write(
            &d,
            &format!("{format}.ply"),
            &ply_bytes(&header, "\n", &body),
        );
        let w = read_water_ply(&p).unwrap();
        for k in 0..3 {
            let b = 10.0 * k as f32;
            assert_eq!(w.positions[k], Vec3::new(k as f32, b + 1.0, b + 2.0));
            assert_eq!(w.velocities[k], Vec3::new(b + 3.0, b + 4.0, b + 5.0));
        }
        assert_eq!(w.ids, Some(vec![1000, 1001, 1002]));
        // Cut inside the last record's list.
        let cut = write(
            &d,
            &format!("{format}_cut.ply"),
            &ply_bytes(&header, "\n", &body[..body.len() - 10]),
        );
        let e = err(&cut, ErrorKind::InvalidArgument);
        assert!(e.message.contains("vertex 2 of 3"), "{}", e.message);
    }
}

#[test]
fn every_velocity_and_id_spelling_is_accepted() {
    let d = dir("names");
    let sets = [
        ["vx", "vy", "vz"],
        ["velocity_x", "velocity_y", "velocity_z"],
        ["v_x", "v_y", "v_z"],
        ["velx", "vely", "velz"],
    ];
    for (i, set) in sets.iter().enumerate() {
        for (id_name, id_ty) in [
            ("id", "uchar"),
            ("pid", "int16"),
            ("particle_id", "uint"),
            ("", ""),
        ] {
            let mut header = vec![
                "ply".to_string(),
                "format ascii 1.0".into(),
                "element vertex 1".into(),
            ];
            // Velocity before the position: order does not matter.
            for n in set {
                header.push(format!("property float {n}"));
            }
            for n in ["x", "y", "z"] {
                header.push(format!("property float {n}"));
            }
            let mut line = "4 5 6 1 2 3".to_string();
            if !id_name.is_empty() {
                header.push(format!("property {id_ty} {id_name}"));
                line.push_str(" 77");
            }
            let header: Vec<&str> = header.iter().map(String::as_str).collect();
            let name = format!("set{i}_{id_name}.ply");
            let p = write(
                &d,
                &name,
                &ply_bytes(&header, "\n", format!("{line}\n").as_bytes()),
            );
            let w = read_water_ply(&p).unwrap();
            assert_eq!(w.positions, [Vec3::new(1.0, 2.0, 3.0)], "{name}");
            assert_eq!(w.velocities, [Vec3::new(4.0, 5.0, 6.0)], "{name}");
            assert_eq!(w.ids, (!id_name.is_empty()).then(|| vec![77]), "{name}");
        }
    }
    // With two spellings present, the first of the list wins.
    let header = [
        "ply",
        "format ascii 1.0",
        "element vertex 1",
        "property float x",
        "property float y",
        "property float z",
        "property float velocity_x",
        "property float velocity_y",
        "property float velocity_z",
        "property float vx",
        "property float vy",
        "property float vz",
    ];
    let p = write(
        &d,
        "both.ply",
        &ply_bytes(&header, "\n", b"0 0 0 1 1 1 2 2 2\n"),
    );
    assert_eq!(
        read_water_ply(&p).unwrap().velocities,
        [Vec3::new(2.0, 2.0, 2.0)]
    );
}

const GOOD: [&str; 9] = [
    "ply",
    "format binary_little_endian 1.0",
    "element vertex 2",
    "property float x",
    "property float y",
    "property float z",
    "property float vx",
    "property float vy",
    "property float vz",
];

fn good_body() -> Vec<u8> {
    (0..12).flat_map(|i| (i as f32).to_le_bytes()).collect()
}

fn with(lines: &[(usize, &str)]) -> Vec<String> {
    let mut h: Vec<String> = GOOD.iter().map(|s| s.to_string()).collect();
    for &(i, l) in lines.iter().rev() {
        if i < h.len() && !l.is_empty() {
            h[i] = l.to_string();
        } else if l.is_empty() {
            h.remove(i);
        }
    }
    h
}

fn bytes_of(h: &[String], body: &[u8]) -> Vec<u8> {
    let h: Vec<&str> = h.iter().map(String::as_str).collect();
    ply_bytes(&h, "\n", body)
}

#[test]
fn the_good_file_reads() {
    let d = dir("good");
    let p = write(&d, "good.ply", &bytes_of(&with(&[]), &good_body()));
    let w = read_water_ply(&p).unwrap();
    assert_eq!(
        w.positions,
        [Vec3::new(0.0, 1.0, 2.0), Vec3::new(6.0, 7.0, 8.0)]
    );
    assert_eq!(
        w.velocities,
        [Vec3::new(3.0, 4.0, 5.0), Vec3::new(9.0, 10.0, 11.0)]
    );
}

#[test]
fn header_errors_name_the_file_and_the_problem() {
    let d = dir("header_errors");
    let body = good_body();
    err_with(&d, "empty.ply", b"", &["not a PLY file"]);
    err_with(
        &d,
        "text.ply",
        b"hello world\n",
        &["not a PLY file", "`ply`"],
    );
    err_with(
        &d,
        "plyx.ply",
        b"plyx\nformat ascii 1.0\n",
        &["not a PLY file"],
    );
    err_with(
        &d,
        "binary.ply",
        &[0u8, 159, 146, 150, 1, 2, 3],
        &["not a PLY file"],
    );
    err_with(
        &d,
        "format.ply",
        &bytes_of(&with(&[(1, "format binary_middle_endian 1.0")]), &body),
        &["unknown format `binary_middle_endian`", "header line 2"],
    );
    err_with(
        &d,
        "version.ply",
        &bytes_of(&with(&[(1, "format ascii 2.0")]), &body),
        &["version 2.0"],
    );
    err_with(
        &d,
        "no_format.ply",
        &bytes_of(&with(&[(1, "")]), &body),
        &["no `format` line"],
    );
    err_with(
        &d,
        "type.ply",
        &bytes_of(&with(&[(4, "property int64 y")]), &body),
        &["unknown type `int64`", "header line 5", "float64"],
    );
    err_with(
        &d,
        "list_type.ply",
        &bytes_of(&with(&[(4, "property list uchar half y")]), &body),
        &["unknown type `half`", "header line 5"],
    );
    for (i, line) in [
        (2, "element vertex"),
        (2, "element vertex -2"),
        (2, "element vertex 2.5"),
        (3, "property float"),
        (3, "property list uchar x"),
        (3, "property list float float x"),
        (3, "property float x extra"),
        (4, "property float x"),
        (5, "vertex 1 2 3"),
        (1, "format ascii"),
    ] {
        err_with(
            &d,
            &format!("malformed_{i}.ply"),
            &bytes_of(&with(&[(i, line)]), &body),
            &[&format!("header line {} malformed", i + 1)],
        );
    }
    let mut h = with(&[]);
    h.insert(2, "property float w".into());
    err_with(
        &d,
        "orphan.ply",
        &bytes_of(&h, &body),
        &["header line 3 malformed", "before any element"],
    );
    let mut h = with(&[]);
    h.push("element vertex 1".into());
    err_with(
        &d,
        "two_vertex.ply",
        &bytes_of(&h, &body),
        &["header line 10 malformed"],
    );
    let mut missing = GOOD.join("\n").into_bytes();
    missing.extend_from_slice(b"\n");
    err_with(&d, "missing_end.ply", &missing, &["missing end_header"]);
    // Without end_header, a binary body is read as header lines.
    missing.extend_from_slice(&body);
    err_with(
        &d,
        "missing_end_body.ply",
        &missing,
        &["header line 10 malformed"],
    );
    let mut long = b"ply\nformat ascii 1.0\ncomment ".to_vec();
    long.extend(std::iter::repeat_n(b'a', 100_000));
    err_with(
        &d,
        "long_line.ply",
        &long,
        &["header line 3", "missing end_header"],
    );
    err_with(
        &d,
        "no_vertex.ply",
        &ply_bytes(
            &[
                "ply",
                "format ascii 1.0",
                "element face 1",
                "property list uchar int vertex_indices",
            ],
            "\n",
            b"3 0 1 2\n",
        ),
        &["no vertex element", "face"],
    );
    err_with(
        &d,
        "no_y.ply",
        &bytes_of(&with(&[(4, "property float yy")]), &body),
        &["no `y` property", "x yy z vx vy vz"],
    );
    let m = err_with(
        &d,
        "no_velocity.ply",
        &bytes_of(
            &with(&[
                (6, "property float nx"),
                (7, "property float ny"),
                (8, "property float vz"),
            ]),
            &body,
        ),
        &[
            "no velocity",
            "x y z nx ny vz",
            "vx vy vz",
            "velocity_x velocity_y velocity_z",
            "v_x v_y v_z",
            "velx vely velz",
        ],
    );
    assert!(m.contains("foam needs"), "{m}");
    err_with(
        &d,
        "list_x.ply",
        &bytes_of(&with(&[(3, "property list uchar float x")]), &body),
        &["`x` is a list"],
    );
    let mut h = with(&[]);
    h.push("property float id".into());
    err_with(
        &d,
        "float_id.ply",
        &bytes_of(&h, &body),
        &["`id` is float", "integer"],
    );
    // A header that is valid except for \r\n handling still reads.
    let h: Vec<String> = with(&[]);
    let h: Vec<&str> = h.iter().map(String::as_str).collect();
    let p = write(&d, "crlf_ok.ply", &ply_bytes(&h, "\r\n", &body));
    assert_eq!(read_water_ply(&p).unwrap().positions.len(), 2);
}

#[test]
fn body_errors_name_the_file_and_the_vertex() {
    let d = dir("body_errors");
    let body = good_body();
    let m = err_with(
        &d,
        "short.ply",
        &bytes_of(&with(&[]), &body[..30]),
        &["truncated at vertex 1 of 2", "48 bytes"],
    );
    assert!(m.contains("30"), "{m}");
    err_with(
        &d,
        "no_body.ply",
        &bytes_of(&with(&[]), &[]),
        &["truncated at vertex 0 of 2"],
    );
    // A lying count: no 100 GB buffer, an error at once.
    err_with(
        &d,
        "lying_count.ply",
        &bytes_of(&with(&[(2, "element vertex 4000000000")]), &body),
        &["truncated at vertex 2 of 4000000000"],
    );
    err_with(
        &d,
        "lying_count_max.ply",
        &bytes_of(&with(&[(2, "element vertex 18446744073709551615")]), &body),
        &["truncated at vertex 2 of 18446744073709551615"],
    );
    // Elements before the vertices that the file is too short for.
    let mut h = with(&[]);
    h.insert(2, "element face 1000000000000".into());
    h.insert(3, "property int a".into());
    err_with(
        &d,
        "lying_face.ply",
        &bytes_of(&h, &body),
        &["truncated", "element `face`"],
    );
    let mut h = with(&[]);
    h.insert(2, "element face 1".into());
    h.insert(3, "property list int int vertex_indices".into());
    let mut b = 1_000_000_000i32.to_le_bytes().to_vec();
    b.extend_from_slice(&body);
    err_with(
        &d,
        "lying_list.ply",
        &bytes_of(&h, &b),
        &["truncated in element `face` at item 0 of 1"],
    );
    let mut b = (-5i32).to_le_bytes().to_vec();
    b.extend_from_slice(&body);
    err_with(
        &d,
        "negative_list.ply",
        &bytes_of(&h, &b),
        &["negative list length -5"],
    );
    // Non-finite values, and doubles too large for f32.
    let mut b = body.clone();
    b[40..44].copy_from_slice(&f32::NAN.to_le_bytes());
    err_with(
        &d,
        "nan.ply",
        &bytes_of(&with(&[]), &b),
        &["non-finite value at vertex 1 of 2", "vy = NaN"],
    );
    let mut b = body.clone();
    b[0..4].copy_from_slice(&f32::NEG_INFINITY.to_le_bytes());
    err_with(
        &d,
        "inf.ply",
        &bytes_of(&with(&[]), &b),
        &["non-finite value at vertex 0", "x = -inf"],
    );
    let mut b = 1e300f64.to_le_bytes().to_vec();
    b.extend_from_slice(&body[4..24]);
    err_with(
        &d,
        "huge_double.ply",
        &bytes_of(
            &with(&[(2, "element vertex 1"), (3, "property double x")]),
            &b,
        ),
        &["non-finite value at vertex 0 of 1", "x = inf"],
    );
    // Negative ids.
    let mut h = with(&[(2, "element vertex 1")]);
    h.push("property short id".into());
    let mut b = body[..24].to_vec();
    b.extend_from_slice(&(-1i16).to_le_bytes());
    err_with(
        &d,
        "negative_id.ply",
        &bytes_of(&h, &b),
        &["negative particle id -1 at vertex 0"],
    );
    // A missing file is an Io error naming it.
    let e = err(&d.join("nothing_here.ply"), ErrorKind::Io);
    assert!(e.message.contains("cannot read"), "{}", e.message);
    // A directory is not a file.
    std::fs::create_dir_all(d.join("a_dir.ply")).unwrap();
    assert!(read_water_ply(&d.join("a_dir.ply")).is_err());
}

#[test]
fn ascii_body_errors_give_the_line() {
    let d = dir("ascii_errors");
    let h = with(&[(1, "format ascii 1.0"), (2, "element vertex 2")]);
    // The header is 10 lines: the vertices start at line 11.
    let ok = "0 1 2 3 4 5\n6 7 8 9 10 11\n";
    let p = write(&d, "ok.ply", &bytes_of(&h, ok.as_bytes()));
    assert_eq!(
        read_water_ply(&p).unwrap().positions[1],
        Vec3::new(6.0, 7.0, 8.0)
    );
    err_with(
        &d,
        "nan_word.ply",
        &bytes_of(&h, b"0 1 2 3 4 5\n6 7 eight 9 10 11\n"),
        &["line 12", "`eight` is not a number", "`z`", "vertex 1"],
    );
    err_with(
        &d,
        "after_blank.ply",
        &bytes_of(&h, b"0 1 2 3 4 5\n\n  \n6 7 8 9 1O 11\n"),
        &["line 14", "`1O` is not a number", "`vy`"],
    );
    err_with(
        &d,
        "ascii_nan.ply",
        &bytes_of(&h, b"0 1 2 3 4 5\n6 7 8 nan 10 11\n"),
        &["non-finite value at vertex 1 of 2", "vx = NaN"],
    );
    err_with(
        &d,
        "few.ply",
        &bytes_of(&h, b"0 1 2 3 4\n6 7 8 9 10 11\n"),
        &["line 11", "vertex 0 ends after 5 values", "`vz`"],
    );
    err_with(
        &d,
        "many.ply",
        &bytes_of(&h, b"0 1 2 3 4 5 6\n6 7 8 9 10 11\n"),
        &["line 11", "vertex 0 has more values"],
    );
    err_with(
        &d,
        "ascii_short.ply",
        &bytes_of(&h, b"0 1 2 3 4 5\n"),
        &["truncated at vertex 1 of 2"],
    );
    let mut hl = h.clone();
    hl.insert(2, "element face 5".into());
    hl.insert(3, "property list uchar int vertex_indices".into());
    err_with(
        &d,
        "ascii_face_short.ply",
        &bytes_of(&hl, b"3 0 1 2\n"),
        &["truncated in element `face` at item 1 of 5"],
    );
    let mut hi = h.clone();
    hi.push("property uchar id".into()); // one more header line: the vertices start at line 12

    err_with(
        &d,
        "ascii_id_range.ply",
        &bytes_of(&hi, b"0 1 2 3 4 5 256\n6 7 8 9 10 11 0\n"),
        &["line 12", "`256` is out of range for uchar", "`id`"],
    );
    err_with(
        &d,
        "ascii_id_float.ply",
        &bytes_of(&hi, b"0 1 2 3 4 5 2.5\n6 7 8 9 10 11 0\n"),
        &["`2.5` is not an integer"],
    );
    // A lying count in ASCII: an error, not a huge reservation.
    let hl = with(&[
        (1, "format ascii 1.0"),
        (2, "element vertex 18446744073709551615"),
    ]);
    err_with(
        &d,
        "ascii_lying.ply",
        &bytes_of(&hl, ok.as_bytes()),
        &["truncated at vertex 2 of"],
    );
}

/// Creates empty files `names` in `d`.
fn touch(d: &Path, names: &[&str]) {
    for n in names {
        std::fs::write(d.join(n), b"").unwrap();
    }
}

fn names(frames: &[PathBuf]) -> Vec<String> {
    frames
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn cache_frames_sort_numerically() {
    let d = dir("frames");
    touch(
        &d,
        &[
            "water_10.ply",
            "water_9.ply",
            "water_100.ply",
            "water_0011.ply",
            "water_1.ply",
            "water_12.ply.tmp",
            "water_x.ply",
            "foam_5.ply",
            "notes.txt",
        ],
    );
    let want = [
        "water_1.ply",
        "water_9.ply",
        "water_10.ply",
        "water_0011.ply",
        "water_100.ply",
    ];
    let hash = cache_frames(&d.join("water_####.ply")).unwrap();
    assert_eq!(names(&hash), want);
    assert!(hash.iter().all(|p| p.parent() == Some(&d)));
    assert_eq!(names(&cache_frames(&d.join("water_#.ply")).unwrap()), want);
    assert_eq!(
        names(&cache_frames(&d.join("water_%04d.ply")).unwrap()),
        want
    );
    assert_eq!(names(&cache_frames(&d.join("water_%d.ply")).unwrap()), want);
    assert_eq!(
        names(&cache_frames(&d.join("foam_%04d.ply")).unwrap()),
        ["foam_5.ply"]
    );

    // A directory of one sequence, padded, past 9999 (lexical order would put 10000 first).
    let s = dir("frames_dir");
    touch(
        &s,
        &[
            "f_10000.ply",
            "f_0002.ply",
            "f_9999.ply",
            "f_0010.PLY",
            "readme.txt",
            "f_0003.ply.tmp",
        ],
    );
    std::fs::create_dir(s.join("sub_0001.ply")).unwrap();
    assert_eq!(
        names(&cache_frames(&s).unwrap()),
        ["f_0002.ply", "f_0010.PLY", "f_9999.ply", "f_10000.ply"]
    );
    // A single file is a cache of one frame.
    assert_eq!(
        cache_frames(&s.join("f_9999.ply")).unwrap(),
        [s.join("f_9999.ply")]
    );
    // Digits elsewhere in the name: the last run is the frame.
    let v = dir("frames_v2");
    touch(&v, &["sim2_v3_frame12.ply", "sim2_v3_frame3.ply"]);
    assert_eq!(
        names(&cache_frames(&v).unwrap()),
        ["sim2_v3_frame3.ply", "sim2_v3_frame12.ply"]
    );
}

#[test]
fn cache_frame_errors_are_clear() {
    let d = dir("frame_errors");
    touch(
        &d,
        &[
            "water_0001.ply",
            "water_0002.ply",
            "foam_0001.ply",
            "foam_0002.ply",
            "w_7.ply",
            "w_007.ply",
        ],
    );
    let e = cache_frames(&d.join("nothing_####.ply")).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NotFound);
    assert!(e.message.contains("nothing_####.ply"), "{}", e.message);
    let e = cache_frames(&d.join("missing_dir").join("w_####.ply")).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NotFound);
    assert!(e.message.contains("missing_dir"), "{}", e.message);
    let e = cache_frames(&d.join("no_such_file.ply")).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NotFound);
    assert!(e.message.contains("no_such_file.ply"), "{}", e.message);
    // Two sequences in one directory: ask for a pattern.
    let e = cache_frames(&d).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    for w in [
        "3 sequences",
        "water_#.ply (2 files)",
        "foam_#.ply (2 files)",
        "foam_####.ply",
    ] {
        assert!(e.message.contains(w), "{w:?} not in {}", e.message);
    }
    // Two files of one frame.
    let e = cache_frames(&d.join("w_###.ply")).unwrap_err();
    assert!(
        e.message.contains("w_007.ply") && e.message.contains("w_7.ply"),
        "{}",
        e.message
    );
    assert!(e.message.contains("frame 7"), "{}", e.message);
    let e = cache_frames(&d.join("w_##_##.ply")).unwrap_err();
    assert!(
        e.message.contains("more than one frame field"),
        "{}",
        e.message
    );
    let e = cache_frames(&d.join("w_%s.ply")).unwrap_err();
    assert!(e.message.contains("%04d"), "{}", e.message);
    let empty = dir("frame_errors_empty");
    touch(&empty, &["a.txt"]);
    let e = cache_frames(&empty).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NotFound);
    assert!(e.message.contains("no .ply files"), "{}", e.message);
}

#[test]
fn a_cache_of_frames_reads_in_order() {
    let d = dir("cache");
    for frame in [1usize, 2, 10] {
        let (x, v, ids) = water(frame);
        write_water_ply(&d.join(format!("water_{frame:04}.ply")), &x, &v, &[], &ids).unwrap();
    }
    let frames = cache_frames(&d.join("water_%04d.ply")).unwrap();
    let counts: Vec<usize> = frames
        .iter()
        .map(|p| read_water_ply(p).map(|w: WaterPoints| w.positions.len()))
        .collect::<spume::Result<_>>()
        .unwrap();
    assert_eq!(counts, [1, 2, 10]);
}
