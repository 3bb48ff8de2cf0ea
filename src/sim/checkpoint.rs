//! Checkpoints: the whole state of a simulation in one versioned, checksummed file, so that a
//! loaded simulation steps on bit-identically.
//!
//! Layout: `SPUMECKP`, format version (u32), payload length (u64), FNV-1a 64 of the payload
//! (u64), then the payload: the description, the scene and water (`water::checkpoint`), the
//! foam (`FoamStage::encode`), the camera, scripted motions and counters. Little-endian.

use super::{Animated, Simulation};
use crate::desc::{FoamParams, PressurePreconditioner, SimDesc, Transfer, WaterSource};
use crate::error::{Error, ErrorKind, Result};
use crate::foam::FoamStage;
use crate::io::bin::{checksum, Dec, Enc};
use crate::math::camera::{Camera, CameraDesc, ClipDepth};
use crate::math::motion::{Key, MatrixLayout, Track};
use crate::sim::{EmitterId, SolidId};
use std::io::{Read, Write};
use std::path::Path;

const MAGIC: &[u8; 8] = b"SPUMECKP";
/// The format this library writes; it reads this one, 2 (water particles with their velocity at
/// the last step's start) and 1 (also before `weber_length`).
pub const CHECKPOINT_VERSION: u32 = 3;
const HEADER: usize = 8 + 4 + 8 + 8;

fn io_err(what: String, e: std::io::Error) -> Error {
    Error::new(ErrorKind::Io, format!("{what}: {e}"))
}

fn desc(e: &mut Enc, d: &SimDesc) {
    // Exhaustive: a new field must be saved here too.
    let SimDesc {
        domain_min,
        domain_max,
        cell_size,
        gravity,
        worker_count,
        seed,
        max_water_particles,
        max_substeps,
        max_cfl,
        max_dt,
        flip_ratio,
        transfer,
        particles_per_cell,
        density,
        pressure_tolerance,
        max_pressure_iterations,
        pressure_preconditioner,
        reseed,
        particle_separation,
        foam,
        water_source,
    } = d;
    e.arr3(domain_min);
    e.arr3(domain_max);
    e.f32(*cell_size);
    e.arr3(gravity);
    e.u32(*worker_count);
    e.u64(*seed);
    e.u32(*max_water_particles);
    e.u32(*max_substeps);
    e.f32(*max_cfl);
    e.f32(*max_dt);
    e.f32(*flip_ratio);
    e.u8(matches!(transfer, Transfer::Apic) as u8);
    e.u32(*particles_per_cell);
    e.f32(*density);
    e.f32(*pressure_tolerance);
    e.u32(*max_pressure_iterations);
    e.u8(matches!(pressure_preconditioner, PressurePreconditioner::Mic0) as u8);
    e.bool(*reseed);
    e.f32(*particle_separation);
    e.u8(matches!(water_source, WaterSource::Host) as u8);
    let FoamParams {
        max_foam_particles,
        angular_momentum,
        alpha,
        beta,
        gamma,
        inertia_k,
        projective_spacing,
        curvature_iterations,
        spawn_rate,
        weber_min,
        weber_max,
        weber_length,
        lifetime,
        momentum_gain,
        max_screen_density,
        spray_drag,
        bubble_buoyancy,
        bubble_drag,
        cohesion,
        support,
        velocity_limit,
        compare_baseline,
        metrics,
    } = foam;
    e.u32(*max_foam_particles);
    e.bool(*angular_momentum);
    for v in [*alpha, *beta, *gamma, *inertia_k, *projective_spacing] {
        e.f32(v);
    }
    e.u32(*curvature_iterations);
    for v in [
        *spawn_rate,
        *weber_min,
        *weber_max,
        *lifetime,
        *momentum_gain,
    ] {
        e.f32(v);
    }
    e.u32(*max_screen_density);
    for v in [
        *spray_drag,
        *bubble_buoyancy,
        *bubble_drag,
        *cohesion,
        *support,
        *velocity_limit,
    ] {
        e.f32(v);
    }
    e.bool(*compare_baseline);
    e.bool(*metrics);
    e.f32(*weber_length);
}

/// `version`: the file's format (1 has no `weber_length`: 0, the cell size, as then).
fn get_desc(d: &mut Dec, version: u32) -> Result<SimDesc> {
    let w = "the description";
    let mut s = SimDesc {
        domain_min: d.arr3(w)?,
        domain_max: d.arr3(w)?,
        cell_size: d.f32(w)?,
        gravity: d.arr3(w)?,
        worker_count: d.u32(w)?,
        seed: d.u64(w)?,
        max_water_particles: d.u32(w)?,
        max_substeps: d.u32(w)?,
        max_cfl: d.f32(w)?,
        max_dt: d.f32(w)?,
        flip_ratio: d.f32(w)?,
        ..Default::default()
    };
    s.transfer = match d.u8(w)? {
        0 => Transfer::FlipPic,
        1 => Transfer::Apic,
        k => {
            return Err(Error::invalid(format!(
                "checkpoint is corrupt: transfer {k}"
            )))
        }
    };
    s.particles_per_cell = d.u32(w)?;
    s.density = d.f32(w)?;
    s.pressure_tolerance = d.f32(w)?;
    s.max_pressure_iterations = d.u32(w)?;
    s.pressure_preconditioner = match d.u8(w)? {
        0 => PressurePreconditioner::Multigrid,
        1 => PressurePreconditioner::Mic0,
        k => {
            return Err(Error::invalid(format!(
                "checkpoint is corrupt: pressure preconditioner {k}"
            )))
        }
    };
    s.reseed = d.bool(w)?;
    s.particle_separation = d.f32(w)?;
    s.water_source = match d.u8(w)? {
        0 => WaterSource::Simulated,
        1 => WaterSource::Host,
        k => {
            return Err(Error::invalid(format!(
                "checkpoint is corrupt: water source {k}"
            )))
        }
    };
    let f = &mut s.foam;
    f.max_foam_particles = d.u32(w)?;
    f.angular_momentum = d.bool(w)?;
    f.alpha = d.f32(w)?;
    f.beta = d.f32(w)?;
    f.gamma = d.f32(w)?;
    f.inertia_k = d.f32(w)?;
    f.projective_spacing = d.f32(w)?;
    f.curvature_iterations = d.u32(w)?;
    f.spawn_rate = d.f32(w)?;
    f.weber_min = d.f32(w)?;
    f.weber_max = d.f32(w)?;
    f.lifetime = d.f32(w)?;
    f.momentum_gain = d.f32(w)?;
    f.max_screen_density = d.u32(w)?;
    f.spray_drag = d.f32(w)?;
    f.bubble_buoyancy = d.f32(w)?;
    f.bubble_drag = d.f32(w)?;
    f.cohesion = d.f32(w)?;
    f.support = d.f32(w)?;
    f.velocity_limit = d.f32(w)?;
    f.compare_baseline = d.bool(w)?;
    f.metrics = d.bool(w)?;
    if version >= 2 {
        f.weber_length = d.f32(w)?;
    }
    Ok(s)
}

fn camera(e: &mut Enc, c: &CameraDesc) {
    c.view.iter().for_each(|&v| e.f32(v));
    c.projection.iter().for_each(|&v| e.f32(v));
    e.u8(matches!(c.layout, MatrixLayout::Transposed) as u8);
    e.u8(match c.clip_depth {
        ClipDepth::NegOneToOne => 0,
        ClipDepth::ZeroToOne => 1,
        ClipDepth::OneToZero => 2,
    });
    e.bool(c.ndc_y_down);
    e.u32(c.viewport[0]);
    e.u32(c.viewport[1]);
}

fn get_camera(d: &mut Dec) -> Result<Camera> {
    let w = "the camera";
    let mut view = [0f32; 16];
    let mut projection = [0f32; 16];
    for v in view.iter_mut().chain(projection.iter_mut()) {
        *v = d.f32(w)?;
    }
    let layout = match d.u8(w)? {
        0 => MatrixLayout::Default,
        1 => MatrixLayout::Transposed,
        k => return Err(Error::invalid(format!("checkpoint is corrupt: layout {k}"))),
    };
    let clip_depth = match d.u8(w)? {
        0 => ClipDepth::NegOneToOne,
        1 => ClipDepth::ZeroToOne,
        2 => ClipDepth::OneToZero,
        k => {
            return Err(Error::invalid(format!(
                "checkpoint is corrupt: clip depth {k}"
            )))
        }
    };
    let desc = CameraDesc {
        view,
        projection,
        layout,
        clip_depth,
        ndc_y_down: d.bool(w)?,
        viewport: [d.u32(w)?, d.u32(w)?],
    };
    Camera::new(desc)
}

fn track(e: &mut Enc, t: &Track) {
    match t {
        Track::Spin {
            base,
            pivot,
            axis,
            rate,
            start,
        } => {
            e.u8(0);
            e.iso(base);
            e.vec3(pivot);
            e.vec3(axis);
            e.f32(*rate);
            e.f32(*start);
        }
        Track::Keys { base, center, keys } => {
            e.u8(1);
            e.iso(base);
            e.vec3(center);
            e.len(keys.len());
            for k in keys {
                e.f32(k.time);
                e.vec3(&k.offset);
                e.quat(&k.rotation);
            }
        }
    }
}

fn get_track(d: &mut Dec) -> Result<Track> {
    let w = "a scripted motion";
    Ok(match d.u8(w)? {
        0 => Track::Spin {
            base: d.iso(w)?,
            pivot: d.vec3(w)?,
            axis: d.vec3(w)?,
            rate: d.f32(w)?,
            start: d.f32(w)?,
        },
        1 => {
            let base = d.iso(w)?;
            let center = d.vec3(w)?;
            let n = d.len(32, w)?;
            let keys = (0..n)
                .map(|_| {
                    Ok(Key {
                        time: d.f32(w)?,
                        offset: d.vec3(w)?,
                        rotation: d.quat(w)?,
                    })
                })
                .collect::<Result<_>>()?;
            Track::Keys { base, center, keys }
        }
        k => {
            return Err(Error::invalid(format!(
                "checkpoint is corrupt: motion kind {k}"
            )))
        }
    })
    .and_then(|t| {
        t.validate().map_err(|e| {
            Error::invalid(format!(
                "checkpoint is corrupt: a scripted motion: {}",
                e.message
            ))
        })?;
        Ok(t)
    })
}

impl Simulation {
    /// Writes the whole state to `w` (see the module's layout).
    pub fn save_to_writer(&self, w: &mut impl Write) -> Result<()> {
        let mut e = Enc::default();
        desc(&mut e, &self.desc);
        self.water.encode(&mut e);
        self.foam.encode(&mut e);
        e.f32(self.last_dt);
        e.u32(self.next_object);
        e.bool(self.guard_on);
        e.bool(self.camera.is_some());
        if let Some(c) = &self.camera {
            camera(&mut e, &c.desc);
        }
        e.len(self.tracks.len());
        for (what, t) in &self.tracks {
            match what {
                Animated::Solid(id) => {
                    e.u8(0);
                    e.u32(id.0);
                }
                Animated::Emitter(id) => {
                    e.u8(1);
                    e.u32(id.0);
                }
            }
            track(&mut e, t);
        }
        let payload = e.0;
        let mut head = Vec::with_capacity(HEADER);
        head.extend_from_slice(MAGIC);
        head.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
        head.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        head.extend_from_slice(&checksum(&payload).to_le_bytes());
        w.write_all(&head)
            .and_then(|_| w.write_all(&payload))
            .map_err(|e| io_err("could not write the checkpoint".into(), e))
    }

    /// Writes a checkpoint file: into `path.tmp`, then renamed over `path`, so `path` is always
    /// a whole checkpoint (the old one or the new one).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = std::path::PathBuf::from(tmp);
        let r = (|| {
            let mut f = std::fs::File::create(&tmp)
                .map_err(|e| io_err(format!("could not create {}", tmp.display()), e))?;
            self.save_to_writer(&mut f)?;
            f.sync_all()
                .map_err(|e| io_err(format!("could not write {}", tmp.display()), e))?;
            std::fs::rename(&tmp, path).map_err(|e| {
                io_err(
                    format!("could not rename {} to {}", tmp.display(), path.display()),
                    e,
                )
            })
        })();
        if r.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        r
    }

    /// Reads a checkpoint written by `save_to_writer`. A short, corrupted or newer-version
    /// stream is an `InvalidArgument` error naming what is wrong (a read failure: `Io`); nothing
    /// is half-loaded.
    pub fn load_from_reader(r: &mut impl Read) -> Result<Simulation> {
        // The header first, then only the data it announces, as it arrives: an endless stream
        // (`/dev/zero`, a pipe) is refused without being read to its end.
        let read_err = |e| io_err("could not read the checkpoint".into(), e);
        let mut buf = Vec::with_capacity(HEADER);
        r.by_ref()
            .take(HEADER as u64)
            .read_to_end(&mut buf)
            .map_err(read_err)?;
        let n = buf.len().min(8);
        if buf.len() < HEADER && n > 0 && buf[..n] == MAGIC[..n] {
            return Err(Error::invalid(format!(
                "checkpoint is truncated: {} bytes, shorter than its {HEADER}-byte header",
                buf.len()
            )));
        }
        if buf.len() < HEADER || &buf[..8] != MAGIC {
            return Err(Error::invalid(
                "not a spume checkpoint (no SPUMECKP header)",
            ));
        }
        let version = u32::from_le_bytes(buf[8..12].try_into().unwrap());
        if version > CHECKPOINT_VERSION {
            return Err(Error::invalid(format!(
                "checkpoint format {version} is newer than this library's ({CHECKPOINT_VERSION}): load it with the spume that wrote it"
            )));
        }
        if version == 0 {
            return Err(Error::invalid(format!(
                "checkpoint format {version} is not one this library reads (1 to {CHECKPOINT_VERSION})"
            )));
        }
        let len = u64::from_le_bytes(buf[12..20].try_into().unwrap());
        let sum = u64::from_le_bytes(buf[20..28].try_into().unwrap());
        let mut payload = Vec::new();
        r.by_ref()
            .take(len)
            .read_to_end(&mut payload)
            .map_err(read_err)?;
        if (payload.len() as u64) < len {
            return Err(Error::invalid(format!(
                "checkpoint is truncated: the header says {len} bytes of data, there are {}",
                payload.len()
            )));
        }
        // Trailing bytes, counted up to 1 MiB.
        let mut extra = Vec::new();
        r.take(1 << 20).read_to_end(&mut extra).map_err(read_err)?;
        if !extra.is_empty() {
            return Err(Error::invalid(format!(
                "checkpoint has {}{} trailing bytes after its {len} bytes of data",
                if extra.len() == 1 << 20 {
                    "at least "
                } else {
                    ""
                },
                extra.len()
            )));
        }
        let payload = &payload[..];
        if checksum(payload) != sum {
            return Err(Error::invalid(
                "checkpoint is corrupt: its checksum does not match its data",
            ));
        }
        let mut d = Dec::new(payload);
        let desc = get_desc(&mut d, version)?;
        let mut sim = Simulation::new(desc)?;
        sim.water.decode(&sim.exec, &mut d, version)?;
        sim.foam = FoamStage::decode(&mut d)?;
        sim.last_dt = d.f32("last dt")?;
        sim.next_object = d.u32("next object id")?;
        sim.guard_on = d.bool("guard flag")?;
        if d.bool("camera flag")? {
            sim.camera = Some(get_camera(&mut d)?);
        }
        let n = d.len(2, "scripted motions")?;
        for _ in 0..n {
            let what = match d.u8("motion target")? {
                0 => Animated::Solid(SolidId(d.u32("solid id")?)),
                1 => Animated::Emitter(EmitterId(d.u32("emitter id")?)),
                k => return Err(Error::invalid(format!("checkpoint is corrupt: target {k}"))),
            };
            sim.tracks.push((what, get_track(&mut d)?));
        }
        if !d.done() {
            return Err(Error::invalid(
                "checkpoint is corrupt: data left after the last field",
            ));
        }
        // Solids, emitters, kill boxes and fields share one id counter from 1: ids are unique and
        // below the next one (else a new object could take a used id and a removal take two), and
        // the next is at least 1 with no objects too (a fuzzed 0 gave the next solid id 0, and
        // the simulation's own checkpoint was then refused).
        let w = &sim.water;
        let ids: Vec<u32> = (w.solids.iter().map(|s| s.id))
            .chain(w.emitters.iter().map(|e| e.id))
            .chain(w.kills.iter().map(|k| k.id))
            .chain(w.fields.iter().map(|f| f.0))
            .collect();
        let outside = |&i: &u32| i == 0 || i >= sim.next_object;
        if sim.next_object == 0 || !crate::io::bin::all_unique(&ids) || ids.iter().any(outside) {
            return Err(Error::invalid(
                "checkpoint is corrupt: an object id is 0, repeats or is not below the next id",
            ));
        }
        // The last step's figures are not saved, only where it stands.
        sim.stats.step = sim.water.steps;
        sim.stats.time = sim.water.time;
        sim.stats.water.particles = sim.water.p.len() as u32;
        sim.stats.foam.count = sim.foam.set.len() as u32;
        Ok(sim)
    }

    /// Reads a checkpoint file (see `load_from_reader`).
    pub fn load(path: impl AsRef<Path>) -> Result<Simulation> {
        let path = path.as_ref();
        let mut f = std::fs::File::open(path)
            .map_err(|e| io_err(format!("could not open {}", path.display()), e))?;
        Simulation::load_from_reader(&mut f)
            .map_err(|e| Error::new(e.kind, format!("{}: {}", path.display(), e.message)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Isometry3, Vec3};
    use crate::water::emitters::{EmitterDesc, EmitterShape};

    /// A small sim with a solid, an emitter (given `carry`) and a spinning solid; `edit` then
    /// changes its state behind the API's checks, and the checkpoint saved of it is loaded.
    fn reload(edit: impl FnOnce(&mut Simulation)) -> Result<Simulation> {
        let mut sim = Simulation::new(SimDesc {
            domain_max: [0.5, 0.5, 0.5],
            cell_size: 1.0 / 16.0,
            worker_count: 1,
            ..Default::default()
        })
        .unwrap();
        let s = sim.add_solid_box([0.1; 3], [0.2; 3]).unwrap();
        sim.add_emitter(EmitterDesc {
            shape: EmitterShape::Sphere { radius: 0.05 },
            transform: Isometry3::translation(0.25, 0.4, 0.25),
            rate: 0.001,
            ..Default::default()
        })
        .unwrap();
        sim.animate_solid(
            s,
            Track::Spin {
                base: Isometry3::identity(),
                pivot: Vec3::zeros(),
                axis: Vec3::y(),
                rate: 1.0,
                start: 0.0,
            },
        )
        .unwrap();
        sim.step(0.01).unwrap();
        edit(&mut sim);
        let mut v = Vec::new();
        sim.save_to_writer(&mut v).unwrap();
        Simulation::load_from_reader(&mut &v[..])
    }

    fn refused(r: Result<Simulation>, want: &str) {
        match r {
            Ok(_) => panic!("a checkpoint with {want} was loaded"),
            Err(e) => assert!(e.message.contains(want), "want `{want}`: {}", e.message),
        }
    }

    /// What the API never lets into a simulation is refused when a checkpoint holds it (a
    /// payload changed behind a checksum made right reaches the decoder).
    #[test]
    fn state_the_api_refuses_is_refused_in_a_checkpoint() {
        assert!(reload(|_| {}).is_ok());
        refused(reload(|s| s.next_object = 1), "object id");
        let none = |s: &mut Simulation| {
            s.water.solids.clear();
            s.water.emitters.clear();
            s.tracks.clear();
        };
        assert!(reload(none).is_ok());
        refused(
            reload(|s| {
                none(s);
                s.next_object = 0
            }),
            "object id",
        );
        refused(reload(|s| s.water.emitters[0].id = 0), "object id");
        refused(
            reload(|s| s.water.emitters[0].id = s.water.solids[0].id),
            "object id",
        );
        refused(
            reload(|s| s.water.emitters[0].desc.rate = -1.0),
            "emitter rate",
        );
        refused(reload(|s| s.water.emitters[0].carry = 1.5), "carried");
        refused(
            reload(|s| {
                if let Track::Spin { axis, .. } = &mut s.tracks[0].1 {
                    *axis = Vec3::zeros();
                }
            }),
            "spin axis",
        );
    }
}
