//! The PLY particle exports, read back with the independent reader in `common/ply.rs`.

#[path = "common/ply.rs"]
mod ply;

use spume::foam::{FoamSet, BUBBLE, SPRAY, SURFACE, WAVE};
use spume::io::ply::{write_foam_ply, write_ply, write_water_ply, Column};
use spume::math::Vec3;
use spume::ErrorKind;
use std::path::{Path, PathBuf};

/// A fresh, empty directory for one test.
fn dir(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("ply")
        .join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The files in `d`, sorted.
fn listing(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn column(v: &[Vec3], k: usize) -> Vec<f32> {
    v.iter().map(|p| p[k]).collect()
}

const BIG: u64 = 1 << 32;
const WATER_IDS: [u64; 5] = [0, 7, BIG + 5, u64::MAX, 0xdead_beef_1234_5678];

fn water(n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<f32>) {
    let x = (0..n)
        .map(|i| Vec3::new(0.1 + i as f32, -0.25 * i as f32, 1e-7 * (i + 3) as f32))
        .collect();
    let v = (0..n)
        .map(|i| Vec3::new(-3.5 - i as f32, 1e6 + i as f32, 0.3 * (i + 1) as f32))
        .collect();
    let w = (0..n).map(|i| 2.75 * i as f32 + 0.125).collect();
    (x, v, w)
}

fn foam() -> FoamSet {
    let kinds = [SPRAY, WAVE, SURFACE, BUBBLE, BUBBLE, SPRAY];
    let n = kinds.len();
    FoamSet {
        x: (0..n)
            .map(|i| Vec3::new(i as f32 * 0.5, 1.0 / (i + 1) as f32, -(i as f32)))
            .collect(),
        v: (0..n)
            .map(|i| Vec3::new(10.0 + i as f32, -1e-3 * i as f32, 0.7 - i as f32))
            .collect(),
        life: (0..n).map(|i| 4.0 - 0.33 * i as f32).collect(),
        kind: kinds.to_vec(),
        label: vec![WAVE; n],
        angular_speed: (0..n).map(|i| 12.5 * (i + 2) as f32).collect(),
        id: vec![3, BIG, BIG + 1, u64::MAX - 2, 42, (9 << 32) + 9],
        spin: vec![Vec3::zeros(); n],
    }
}

#[test]
fn water_round_trips_exactly() {
    let d = dir("water");
    let path = d.join("water.ply");
    let (x, v, w) = water(WATER_IDS.len());
    write_water_ply(&path, &x, &v, &w, &WATER_IDS).unwrap();

    let p = ply::read(&path).unwrap();
    assert_eq!(p.count, 5);
    assert_eq!(p.names(), ply::WATER_PROPS);
    let types: Vec<&str> = p.props.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(
        types,
        ["float", "float", "float", "float", "float", "float", "float", "uint"]
    );
    assert_eq!(p.record_size(), 32);
    assert!(!p.comments.is_empty());
    assert!(p
        .header
        .starts_with("ply\nformat binary_little_endian 1.0\ncomment "));
    for k in 0..3 {
        assert_eq!(bits(&p.f32s(ply::WATER_PROPS[k])), bits(&column(&x, k)));
        assert_eq!(bits(&p.f32s(ply::WATER_PROPS[3 + k])), bits(&column(&v, k)));
    }
    assert_eq!(bits(&p.f32s("angular_speed")), bits(&w));
    let low: Vec<i64> = WATER_IDS
        .iter()
        .map(|&id| (id & 0xffff_ffff) as i64)
        .collect();
    assert_eq!(p.i64s("id"), low);
    assert_eq!(p.i64s("id")[2], 5, "id 2^32 + 5 keeps its low 32 bits");
    assert_eq!(listing(&d), ["water.ply"]);
}

#[test]
fn water_without_angular_speeds_writes_zeros() {
    let d = dir("water_zero_w");
    let path = d.join("w.ply");
    let (x, v, _) = water(3);
    write_water_ply(&path, &x, &v, &[], &[1, 2, 3]).unwrap();
    let p = ply::read(&path).unwrap();
    assert!(p.has("angular_speed"));
    assert_eq!(bits(&p.f32s("angular_speed")), bits(&[0.0; 3]));
    assert_eq!(p.i64s("id"), [1, 2, 3]);
}

#[test]
fn foam_round_trips_exactly() {
    let d = dir("foam");
    let path = d.join("foam.ply");
    let f = foam();
    write_foam_ply(&path, &f).unwrap();

    let p = ply::read(&path).unwrap();
    assert_eq!(p.count, f.len());
    assert_eq!(p.names(), ply::FOAM_PROPS);
    assert_eq!(p.type_of("kind"), Some("uchar"));
    assert_eq!(p.type_of("id"), Some("uint"));
    assert_eq!(p.type_of("life"), Some("float"));
    assert_eq!(p.record_size(), 9 * 4 + 1);
    for k in 0..3 {
        assert_eq!(bits(&p.f32s(ply::FOAM_PROPS[k])), bits(&column(&f.x, k)));
        assert_eq!(
            bits(&p.f32s(ply::FOAM_PROPS[3 + k])),
            bits(&column(&f.v, k))
        );
    }
    assert_eq!(bits(&p.f32s("life")), bits(&f.life));
    assert_eq!(p.i64s("kind"), [0, 1, 2, 3, 3, 0]);
    assert_eq!(bits(&p.f32s("angular_speed")), bits(&f.angular_speed));
    let low: Vec<i64> = f.id.iter().map(|&id| id as u32 as i64).collect();
    assert_eq!(p.i64s("id"), low);
    assert_eq!(&p.i64s("id")[1..3], [0, 1]);
    assert!(!p.has("label"));
    assert_eq!(listing(&d), ["foam.ply"]);
}

#[test]
fn mismatched_lengths_are_refused_before_writing() {
    let d = dir("mismatch");
    let path = d.join("bad.ply");
    let (x, v, w) = water(4);

    let e = write_water_ply(&path, &x, &v[..3], &w, &[0; 4]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("vx vy vz"), "{}", e.message);
    assert!(
        e.message.contains('3') && e.message.contains('4'),
        "{}",
        e.message
    );

    let e = write_water_ply(&path, &x, &v, &w[..2], &[0; 4]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("angular_speed"), "{}", e.message);

    let e = write_water_ply(&path, &x, &v, &w, &[0; 5]).unwrap_err();
    assert!(e.message.contains("`id` has 5"), "{}", e.message);

    let mut f = foam();
    f.life.pop();
    let e = write_foam_ply(&path, &f).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("life"), "{}", e.message);

    let mut f = foam();
    f.kind[2] = 4;
    let e = write_foam_ply(&path, &f).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);

    let e = write_ply(&path, "", &[]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    let e = write_ply(&path, "", &[Column::F32("a b", &[1.0])]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    let e = write_ply(
        &path,
        "",
        &[Column::F32("a", &[1.0]), Column::U8("a", &[1])],
    )
    .unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);

    assert!(listing(&d).is_empty(), "{:?}", listing(&d));
}

#[test]
fn a_refused_write_keeps_the_old_file() {
    let d = dir("refused_keeps");
    let path = d.join("w.ply");
    let (x, v, w) = water(2);
    write_water_ply(&path, &x, &v, &w, &[8, 9]).unwrap();
    let before = std::fs::read(&path).unwrap();
    assert!(write_water_ply(&path, &x, &v[..1], &w, &[8, 9]).is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert_eq!(listing(&d), ["w.ply"]);
}

#[test]
fn empty_sets_write_valid_files() {
    let d = dir("empty");
    write_water_ply(&d.join("w.ply"), &[], &[], &[], &[]).unwrap();
    write_foam_ply(&d.join("f.ply"), &FoamSet::default()).unwrap();
    let w = ply::read(d.join("w.ply")).unwrap();
    let f = ply::read(d.join("f.ply")).unwrap();
    assert_eq!((w.count, f.count), (0, 0));
    assert_eq!(w.names(), ply::WATER_PROPS);
    assert_eq!(f.names(), ply::FOAM_PROPS);
    assert!(w.header.contains("\nelement vertex 0\n"));
    assert_eq!(
        std::fs::metadata(d.join("f.ply")).unwrap().len() as usize,
        f.header.len()
    );
    assert_eq!(listing(&d), ["f.ply", "w.ply"]);
}

#[test]
fn writing_over_a_file_replaces_it() {
    let d = dir("replace");
    let path = d.join("foam.ply");
    std::fs::write(&path, vec![0xabu8; 100_000]).unwrap();
    // A stale temporary from an interrupted run is overwritten, then renamed away.
    std::fs::write(d.join("foam.ply.tmp"), b"stale").unwrap();
    let f = foam();
    write_foam_ply(&path, &f).unwrap();
    assert_eq!(ply::read(&path).unwrap().count, f.len());

    let mut g = foam();
    g.retain_mask(&[false, true, false, false, true, false]);
    write_foam_ply(&path, &g).unwrap();
    let p = ply::read(&path).unwrap();
    assert_eq!(p.count, 2);
    assert_eq!(p.i64s("kind"), [1, 3]);
    assert_eq!(p.i64s("id"), [0, 42]);
    assert_eq!(listing(&d), ["foam.ply"]);
}

#[test]
fn io_errors_leave_no_temporary() {
    let d = dir("io_error");
    let (x, v, w) = water(3);
    // Missing directory: the temporary cannot be created.
    let e = write_water_ply(&d.join("no/such/dir/w.ply"), &x, &v, &w, &[1, 2, 3]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Io);
    // The target is a non-empty directory: the rename fails after the temporary is written.
    let target = d.join("w.ply");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep"), b"x").unwrap();
    let e = write_water_ply(&target, &x, &v, &w, &[1, 2, 3]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Io, "{}", e.message);
    assert_eq!(listing(&d), ["w.ply"]);
    assert!(target.join("keep").exists());
}

#[test]
fn low_level_writer_packs_columns_in_order() {
    let d = dir("low_level");
    let path = d.join("c.ply");
    let n = 70_001; // more than one encoding chunk
    let a: Vec<f32> = (0..n).map(|i| i as f32 * 0.5 - 7.0).collect();
    let b: Vec<u8> = (0..n).map(|i| (i * 7 % 256) as u8).collect();
    let c: Vec<u32> = (0..n)
        .map(|i| (i as u32).wrapping_mul(2_654_435_761))
        .collect();
    let p3: Vec<Vec3> = (0..n)
        .map(|i| Vec3::new(i as f32, -(i as f32), 0.25))
        .collect();
    write_ply(
        &path,
        "first line\n\nsecond line\r\n",
        &[
            Column::U8("b", &b),
            Column::Vec3("px", "py", "pz", &p3),
            Column::F32("a", &a),
            Column::U32("c", &c),
        ],
    )
    .unwrap();
    let p = ply::read(&path).unwrap();
    assert_eq!(p.comments, ["first line", "second line"]);
    assert_eq!(p.names(), ["b", "px", "py", "pz", "a", "c"]);
    assert_eq!(p.count, n);
    let want_b: Vec<i64> = b.iter().map(|&x| x as i64).collect();
    let want_c: Vec<i64> = c.iter().map(|&x| x as i64).collect();
    assert_eq!(p.i64s("b"), want_b);
    assert_eq!(p.i64s("c"), want_c);
    assert_eq!(bits(&p.f32s("a")), bits(&a));
    assert_eq!(bits(&p.f32s("py")), bits(&column(&p3, 1)));
    assert_eq!(bits(&p.f32s("pz")), bits(&column(&p3, 2)));
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes.len(), p.header.len() + n * 21);
    // First record, by hand: b, px, py, pz, a, c.
    let r = &bytes[p.header.len()..p.header.len() + 21];
    assert_eq!(r[0], 0);
    assert_eq!(r[1..5], 0.0f32.to_le_bytes());
    assert_eq!(r[5..9], (-0.0f32).to_le_bytes());
    assert_eq!(r[9..13], 0.25f32.to_le_bytes());
    assert_eq!(r[13..17], (-7.0f32).to_le_bytes());
    assert_eq!(r[17..21], [0u8; 4]);
}

#[test]
fn reader_rejects_malformed_files() {
    let good = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty uchar k\nend_header\n\x05";
    assert_eq!(ply::parse(good).unwrap().i64s("k"), [5]);
    let mut long = good.to_vec();
    long.push(0);
    assert!(ply::parse(&long).is_err(), "trailing byte");
    assert!(ply::parse(&good[..good.len() - 1]).is_err(), "missing byte");
    let ascii = String::from_utf8_lossy(good).replace("binary_little_endian", "ascii");
    assert!(ply::parse(ascii.as_bytes()).is_err());
    let list = String::from_utf8_lossy(good).replace("uchar k", "list uchar int k");
    assert!(ply::parse(list.as_bytes()).is_err());
    let int64 = String::from_utf8_lossy(good).replace("uchar k", "int64 k");
    assert!(ply::parse(int64.as_bytes()).is_err());
}
