//! Checkpoints (issue 14, item 1): a loaded simulation steps on bit-identically; broken files
//! are refused with a message naming what is wrong.

use spume::math::camera::{look_at, Camera};
use spume::math::motion::Track;
use spume::math::{Isometry3, Vec3};
use spume::{
    EmitterDesc, EmitterShape, ErrorKind, FoamParams, ForceField, SimDesc, Simulation, Vortex,
    WaterSource,
};

/// Everything at once: solids (a sphere, a scripted box, a moving mesh), an emitter, a kill box,
/// a vortex, a camera and the comparison foam set (angular momentum on, the default).
fn busy() -> Simulation {
    let mut sim = Simulation::new(SimDesc {
        domain_max: [1.0, 0.5, 0.5],
        cell_size: 1.0 / 24.0,
        worker_count: 2,
        seed: 9,
        foam: FoamParams {
            compare_baseline: true,
            ..Default::default()
        },
        ..Default::default()
    })
    .unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.35, 0.3, 0.5], [0.0; 3])
        .unwrap();
    sim.add_solid_sphere([0.7, 0.06, 0.25], 0.06).unwrap();
    let paddle = sim
        .add_solid_box([-0.1, 0.0, -0.02], [0.1, 0.15, 0.02])
        .unwrap();
    sim.animate_solid(
        paddle,
        Track::Spin {
            base: Isometry3::translation(0.5, 0.0, 0.25),
            pivot: Vec3::new(0.5, 0.0, 0.25),
            axis: Vec3::y(),
            rate: 2.0,
            start: 0.0,
        },
    )
    .unwrap();
    sim.add_emitter(EmitterDesc {
        shape: EmitterShape::Sphere { radius: 0.04 },
        transform: Isometry3::translation(0.2, 0.4, 0.25),
        velocity: Vec3::new(1.0, 0.0, 0.0),
        rate: 0.003,
        ..Default::default()
    })
    .unwrap();
    sim.add_kill_box([0.9, 0.25, 0.0], [1.0, 0.5, 0.5]).unwrap();
    // A triangle mesh (a tetrahedron), moved with the host's transform calls.
    let tet = [
        [0.0, 0.0, 0.0],
        [0.12, 0.0, 0.0],
        [0.0, 0.12, 0.0],
        [0.0, 0.0, 0.12],
    ];
    let mesh = sim
        .add_solid_mesh(&tet, &[0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2])
        .unwrap();
    sim.place_solid(mesh, Isometry3::translation(0.8, 0.0, 0.3))
        .unwrap();
    sim.set_solid_transform(mesh, Isometry3::translation(0.78, 0.0, 0.3))
        .unwrap();
    sim.add_force_field(ForceField::Vortex(Vortex {
        center: Vec3::new(0.5, 0.0, 0.25),
        swirl: 2.0,
        ..Default::default()
    }))
    .unwrap();
    let cam = look_at(
        [0.5, 0.6, 1.6].into(),
        [0.5, 0.15, 0.25].into(),
        Vec3::y(),
        50f32.to_radians(),
        0.05,
        10.0,
        [160, 120],
    )
    .and_then(Camera::new)
    .unwrap();
    sim.set_camera(cam);
    sim
}

fn bytes_of(sim: &Simulation) -> Vec<u8> {
    let mut v = Vec::new();
    sim.save_to_writer(&mut v).unwrap();
    v
}

/// A payload byte changed behind a checksum made right again (that reaches the decoder).
fn resum(b: &mut [u8]) {
    let sum = spume::io::bin::checksum(&b[28..]);
    b[20..28].copy_from_slice(&sum.to_le_bytes());
}

/// Where `pat` first stands in the payload of `b`.
fn offset_of(b: &[u8], pat: &[u8]) -> Option<usize> {
    (28..b.len() - pat.len()).find(|&k| b[k..k + pat.len()] == *pat)
}

fn load_err(bytes: &[u8]) -> spume::Error {
    match Simulation::load_from_reader(&mut &bytes[..]) {
        Ok(_) => panic!("a broken checkpoint was loaded"),
        Err(e) => e,
    }
}

#[test]
fn a_loaded_simulation_steps_on_bit_identically() {
    let mut sim = busy();
    for _ in 0..25 {
        sim.step(1.0 / 60.0).unwrap();
    }
    assert!(!sim.foam().is_empty());
    let saved = bytes_of(&sim);
    let mut resumed = Simulation::load_from_reader(&mut &saved[..]).unwrap();
    assert_eq!(resumed.state_hash(), sim.state_hash());
    // The loaded one saves to the same bytes.
    assert!(bytes_of(&resumed) == saved);
    for _ in 0..25 {
        sim.step(1.0 / 60.0).unwrap();
        resumed.step(1.0 / 60.0).unwrap();
    }
    assert_eq!(resumed.state_hash(), sim.state_hash());
    assert!(resumed.water().positions == sim.water().positions);
    assert!(resumed.foam() == sim.foam());
    assert!(resumed.baseline_foam() == sim.baseline_foam());
    println!(
        "{} bytes, {} water, {} foam",
        saved.len(),
        sim.water_count(),
        sim.foam().len()
    );
}

/// A 2-worker simulation loaded and set to one worker (`set_worker_count`) steps on to the same
/// state; a worker count that cannot be had is refused and changes nothing.
#[test]
fn a_loaded_simulation_steps_on_alike_on_other_workers() {
    let mut sim = busy();
    for _ in 0..20 {
        sim.step(1.0 / 60.0).unwrap();
    }
    let mut resumed = Simulation::load_from_reader(&mut &bytes_of(&sim)[..]).unwrap();
    assert_eq!(resumed.worker_count(), 2);
    let err = resumed.set_worker_count(5000).unwrap_err();
    assert!(err.to_string().contains("5000"), "{err}");
    assert_eq!(resumed.worker_count(), 2);
    assert_eq!(resumed.desc().worker_count, 2);
    resumed.set_worker_count(1).unwrap();
    assert_eq!(resumed.worker_count(), 1);
    for _ in 0..20 {
        sim.step(1.0 / 60.0).unwrap();
        resumed.step(1.0 / 60.0).unwrap();
    }
    assert!(!sim.foam().is_empty());
    assert_eq!(resumed.state_hash(), sim.state_hash());
    assert!(resumed.foam() == sim.foam());
}

/// Saved between a step and the next with water added in between (the last step's surface flags
/// then count fewer particles than there are): found by the fuzzer, refused as corrupt before.
#[test]
fn a_checkpoint_saved_after_adding_water_loads_and_steps_on() {
    let mut sim = busy();
    sim.step(1.0 / 60.0).unwrap();
    sim.add_fluid_box([0.6, 0.3, 0.1], [0.8, 0.4, 0.3], [0.0; 3])
        .unwrap();
    let mut resumed = Simulation::load_from_reader(&mut &bytes_of(&sim)[..]).unwrap();
    assert_eq!(resumed.state_hash(), sim.state_hash());
    for _ in 0..5 {
        sim.step(1.0 / 60.0).unwrap();
        resumed.step(1.0 / 60.0).unwrap();
    }
    assert_eq!(resumed.state_hash(), sim.state_hash());
}

/// Host water under an APIC description keeps no APIC vectors: its checkpoint was refused as
/// corrupt (found by the fuzzer).
#[test]
fn a_host_water_checkpoint_under_apic_loads() {
    let mut own = busy();
    let mut host = Simulation::new(SimDesc {
        water_source: WaterSource::Host,
        transfer: spume::Transfer::Apic,
        ..own.desc().clone()
    })
    .unwrap();
    for _ in 0..3 {
        own.step(1.0 / 60.0).unwrap();
        feed(&own, &mut host, false);
        host.step(1.0 / 60.0).unwrap();
    }
    let back = Simulation::load_from_reader(&mut &bytes_of(&host)[..]).unwrap();
    assert_eq!(back.state_hash(), host.state_hash());
}

#[test]
fn files_are_written_whole_and_read_back() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("checkpoint");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sim.spumeckp");
    let mut sim = busy();
    sim.step(1.0 / 60.0).unwrap();
    sim.save(&path).unwrap();
    assert!(!dir.join("sim.spumeckp.tmp").exists());
    let back = Simulation::load(&path).unwrap();
    assert_eq!(back.state_hash(), sim.state_hash());
    let e = Simulation::load(dir.join("missing.spumeckp"))
        .err()
        .unwrap();
    assert_eq!(e.kind, ErrorKind::Io);
    assert!(e.message.contains("missing.spumeckp"), "{}", e.message);
    let e = sim.save(dir.join("no/such/dir/x")).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Io);
}

#[test]
fn broken_checkpoints_are_refused_with_what_is_wrong() {
    let mut sim = busy();
    sim.step(1.0 / 60.0).unwrap();
    let good = bytes_of(&sim);
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (good[..good.len() - 7].to_vec(), "truncated"),
        (good[..10].to_vec(), "shorter than its 28-byte header"),
        (Vec::new(), "not a spume checkpoint"),
        (
            b"hello world, this is not it at all".to_vec(),
            "not a spume checkpoint",
        ),
        (
            {
                let mut b = good.clone();
                b[good.len() / 2] ^= 0x40;
                b
            },
            "checksum",
        ),
        (
            {
                let mut b = good.clone();
                b[8] = spume::sim::CHECKPOINT_VERSION as u8 + 1;
                b
            },
            "newer",
        ),
        (
            {
                let mut b = good.clone();
                b.push(0);
                b
            },
            "trailing",
        ),
    ];
    for (bytes, want) in cases {
        let e = load_err(&bytes);
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
        assert!(e.message.contains(want), "want `{want}`: {}", e.message);
    }
    // Every truncation point is refused, none panics.
    for cut in (0..good.len()).step_by(good.len() / 97 + 1) {
        let _ = load_err(&good[..cut]);
    }
}

/// A payload changed behind a checksum made right again reaches the decoder: a screen-map class
/// other than 0, 1, 2 is refused there (CI's fuzzer found one handed back by
/// `spume_sim_get_screen_map`).
#[test]
fn a_candidate_map_with_an_unknown_class_is_refused() {
    let mut sim = busy();
    sim.step(1.0 / 60.0).unwrap();
    let good = bytes_of(&sim);
    let c = &sim
        .screen_maps()
        .expect("the camera saw the water")
        .candidates;
    let mut pattern = (c.len() as u64).to_le_bytes().to_vec();
    pattern.extend_from_slice(c);
    let at = offset_of(&good, &pattern).expect("the candidate map is in the checkpoint") + 8;
    let mut bad = good.clone();
    bad[at + c.len() / 2] = 3;
    resum(&mut bad);
    let e = load_err(&bad);
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("candidate map"), "{}", e.message);
    // The same edit back to a class that exists loads.
    bad[at + c.len() / 2] = c[c.len() / 2];
    resum(&mut bad);
    assert_eq!(bad, good);
    assert!(Simulation::load_from_reader(&mut &bad[..]).is_ok());
}

/// Files of the older formats still load: format 2 (the water particles' velocities at the last
/// step's start after their velocities, which the next step sets itself) and format 1 (also before
/// `weber_length`, the description's last field, then 0: the cell size). Both load to the
/// saved state and step on as it does.
#[test]
fn format_1_and_2_checkpoints_load() {
    let mut sim = busy();
    sim.step(1.0 / 60.0).unwrap();
    let v3 = bytes_of(&sim);
    let file = |version: u32, payload: &[u8]| {
        let mut f = b"SPUMECKP".to_vec();
        f.extend_from_slice(&version.to_le_bytes());
        f.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        f.extend_from_slice(&spume::io::bin::checksum(payload).to_le_bytes());
        f.extend_from_slice(payload);
        f
    };
    // Header 28 bytes; the description 179 (weber_length its last 4); then the water's positions
    // and velocities, each a u64 count and 12 bytes a particle.
    let n = sim.water().len();
    let block = 8 + 12 * n;
    let mut v2 = v3[28..].to_vec();
    let at = 179 + 2 * block;
    // Any previous velocities: they are read and dropped (here the velocities' block again).
    let v_prev = v2[179 + block..at].to_vec();
    v2.splice(at..at, v_prev);
    let mut v1 = v2.clone();
    v1.drain(175..179);
    let mut next = busy();
    next.step(1.0 / 60.0).unwrap();
    next.step(1.0 / 60.0).unwrap();
    for (version, payload) in [(2u32, &v2), (1, &v1)] {
        let mut back = Simulation::load_from_reader(&mut &file(version, payload)[..]).unwrap();
        assert_eq!(back.state_hash(), sim.state_hash(), "format {version}");
        let weber = if version == 1 {
            0.0
        } else {
            sim.desc().foam.weber_length
        };
        assert_eq!(back.desc().foam.weber_length, weber);
        if version == 2 {
            back.step(1.0 / 60.0).unwrap();
            assert_eq!(back.state_hash(), next.state_hash());
        }
    }
    // A format-2 file whose previous velocities claim more entries than the file holds is
    // refused, naming them (the block is read, not skipped).
    let mut short = v2.clone();
    short[at..at + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
    let e = load_err(&file(2, &short));
    assert!(e.message.contains("previous velocities"), "{}", e.message);
}

/// Endless input is refused without being read to its end (before, both ran out of memory):
/// `/dev/zero` given as the path, and a whole checkpoint followed by endless bytes.
#[test]
fn endless_input_is_refused_after_what_the_header_announces() {
    let e = Simulation::load("/dev/zero").err().unwrap();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(
        e.message.contains("not a spume checkpoint"),
        "{}",
        e.message
    );
    let mut sim = busy();
    sim.step(1.0 / 60.0).unwrap();
    let good = bytes_of(&sim);
    let mut endless = std::io::Read::chain(&good[..], std::io::repeat(7));
    let e = Simulation::load_from_reader(&mut endless).err().unwrap();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(
        e.message.contains("at least 1048576 trailing bytes"),
        "{}",
        e.message
    );
}

/// Hands `own`'s water to `host` (ids always; forces every other frame).
fn feed(own: &Simulation, host: &mut Simulation, forces: bool) {
    let w = own.water();
    let x: Vec<[f32; 3]> = w.positions.iter().map(|p| (*p).into()).collect();
    let v: Vec<[f32; 3]> = w.velocities.iter().map(|p| (*p).into()).collect();
    let f: Vec<[f32; 3]> = w.forces.iter().map(|p| (*p).into()).collect();
    host.set_water_particles(&spume::WaterInput {
        positions: &x,
        velocities: &v,
        ids: Some(w.ids),
        forces: forces.then_some(&f[..]),
        ..Default::default()
    })
    .unwrap();
}

#[test]
fn host_water_steps_on_bit_identically() {
    let mut own = busy();
    let mut host = Simulation::new(SimDesc {
        water_source: WaterSource::Host,
        ..own.desc().clone()
    })
    .unwrap();
    host.set_camera(*own.camera().unwrap());
    for i in 0..20 {
        own.step(1.0 / 60.0).unwrap();
        // Frame 7 is not handed over: the water holds still.
        if i != 7 {
            feed(&own, &mut host, i % 2 == 0);
        }
        host.step(1.0 / 60.0).unwrap();
    }
    assert!(!host.foam().is_empty());
    // Saved with a frame handed over and not yet stepped.
    own.step(1.0 / 60.0).unwrap();
    feed(&own, &mut host, true);
    let saved = bytes_of(&host);
    let mut resumed = Simulation::load_from_reader(&mut &saved[..]).unwrap();
    assert_eq!(resumed.state_hash(), host.state_hash());
    assert!(bytes_of(&resumed) == saved);
    let at_save = host.state_hash();
    for i in 0..20 {
        if i > 0 {
            own.step(1.0 / 60.0).unwrap();
            feed(&own, &mut host, i % 3 == 0);
            feed(&own, &mut resumed, i % 3 == 0);
        }
        host.step(1.0 / 60.0).unwrap();
        resumed.step(1.0 / 60.0).unwrap();
    }
    assert_ne!(host.state_hash(), at_save);
    assert_eq!(resumed.state_hash(), host.state_hash());
    assert!(resumed.water().positions == host.water().positions);
    assert!(resumed.water().forces == host.water().forces);
    assert!(resumed.water_angular_velocities() == host.water_angular_velocities());
    assert!(resumed.foam() == host.foam());
    // A loaded host-water simulation still refuses scene calls.
    assert!(resumed.add_solid_sphere([0.5, 0.2, 0.2], 0.05).is_err());
}

#[test]
fn a_failed_save_leaves_no_file_behind() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("checkpoint_fail");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("taken")).unwrap();
    std::fs::write(dir.join("taken/keep"), b"x").unwrap();
    let sim = busy();
    // The rename fails: the path is a directory that is not empty.
    let e = sim.save(dir.join("taken")).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Io);
    assert!(e.message.contains("rename"), "{}", e.message);
    assert!(!dir.join("taken.tmp").exists());
    assert!(dir.join("taken/keep").exists());
    // The directory does not exist: nothing is created.
    let e = sim.save(dir.join("no/such/x.spumeckp")).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Io);
    assert!(e.message.contains("x.spumeckp.tmp"), "{}", e.message);
    assert!(!dir.join("no").exists());
    // A good save leaves its file and no .tmp.
    let path = dir.join("sim.spumeckp");
    sim.save(&path).unwrap();
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

/// A host-water checkpoint whose id matches repeat (two particles matched to one of the last
/// frame, which would then share its id) is refused; so is a pending frame's. Host ids 1..=n make
/// the tables easy to find: the saved ids, then the particle each is (u32s).
#[test]
fn host_water_matches_that_repeat_are_refused() {
    let n = 300usize;
    let x: Vec<[f32; 3]> = (0..n)
        .map(|k| {
            let f = |a: f32| (k as f32 * a).fract();
            [
                0.05 + 0.9 * f(0.618),
                0.05 + 0.3 * f(0.73),
                0.05 + 0.9 * f(0.414),
            ]
        })
        .collect();
    let v = vec![[0.0f32; 3]; n];
    let ids: Vec<u64> = (1..=n as u64).collect();
    let input = spume::WaterInput {
        positions: &x,
        velocities: &v,
        ids: Some(&ids),
        ..Default::default()
    };
    for pending in [false, true] {
        let mut sim = Simulation::new(SimDesc {
            domain_max: [1.0; 3],
            cell_size: 0.1,
            worker_count: 1,
            water_source: WaterSource::Host,
            ..Default::default()
        })
        .unwrap();
        sim.set_water_particles(&input).unwrap();
        sim.step(0.01).unwrap();
        if pending {
            sim.set_water_particles(&input).unwrap();
        }
        let good = bytes_of(&sim);
        let mut pat = (n as u64).to_le_bytes().to_vec();
        ids[..4]
            .iter()
            .for_each(|i| pat.extend_from_slice(&i.to_le_bytes()));
        // The first table: the pending frame's matches if there is one, else the slots.
        let at = offset_of(&good, &pat).expect("the host ids are in the checkpoint") + 8 + 8 * n;
        assert_eq!(good[at..at + 8], (n as u64).to_le_bytes());
        let mut bad = good.clone();
        let second = bad[at + 12..at + 16].to_vec();
        bad[at + 8..at + 12].copy_from_slice(&second);
        resum(&mut bad);
        let e = load_err(&bad);
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
        assert!(e.message.contains("repeat"), "{}", e.message);
    }
}
