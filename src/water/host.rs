//! Host-fed water (`WaterSource::Host`): the host's own particles take the FLIP's place. Each
//! frame is matched to the last one by id, which gives v(t), the force, and the angular momentum L
//! (Sec. 3.2) that rides with each particle, then scattered onto the MAC grid, whose velocity
//! field the foam stages sample. No pressure solve, no advection: the host moves the water.

use super::extrapolate::extrapolate;
use super::particles::{sort_by_cell_perm, Particles};
use super::{transfer, Flip, WaterStats, WaterTimings};
use crate::error::{Error, ErrorKind, Result};
use crate::io::bin::all_unique;
use crate::math::Vec3;
use crate::par::{Exec, CHUNK};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::time::Instant;

/// The host's water for the next step: one entry per particle, in the host's order.
#[derive(Clone, Copy, Debug, Default)]
pub struct WaterInput<'a> {
    /// Positions (m), inside the domain.
    pub positions: &'a [[f32; 3]],
    /// Velocities (m/s) at the end of the step.
    pub velocities: &'a [[f32; 3]],
    /// Stable ids (a particle keeps its id from frame to frame): L rides with them and v(t) is
    /// the same particle's last velocity. None: each frame's particles are new (see README).
    pub ids: Option<&'a [u64]>,
    /// Non-gravitational forces per unit mass over the step, i.e. accelerations (m/s^2). None:
    /// from the change of velocity of the same id (or, without ids, of the last frame's velocity
    /// field), minus gravity.
    pub forces: Option<&'a [[f32; 3]]>,
    /// Radius of one particle (m); 0 = from the cell size and `particles_per_cell`.
    pub particle_radius: f32,
}

/// Not in the last frame.
const NEW: u32 = u32::MAX;

/// A validated frame waiting for the next step.
#[derive(Clone)]
pub(crate) struct Pending {
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    acc: Option<Vec<Vec3>>,
    host_ids: Option<Vec<u64>>,
    /// Index in the last frame's particle arrays of each particle (NEW = not there).
    prev: Vec<u32>,
    radius: f32,
}

/// What host-water mode keeps between frames.
#[derive(Clone, Default)]
pub(crate) struct HostState {
    pending: Option<Pending>,
    /// The last frame's host ids in the host's order (empty without ids), and where each sits in
    /// the particle arrays (sorted by cell).
    host_ids: Vec<u64>,
    slot: Vec<u32>,
    frames: u64,
}

/// splitmix64's finaliser: ids are often sequential, which a plain multiply would cluster.
#[derive(Default)]
pub(crate) struct IdHasher(u64);

impl Hasher for IdHasher {
    fn finish(&self) -> u64 {
        let mut z = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 << 8) ^ *b as u64;
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = v;
    }
}

type IdMap = HashMap<u64, u32, BuildHasherDefault<IdHasher>>;

fn bad(i: usize, what: &str, v: &[f32; 3], why: &str) -> Error {
    Error::invalid(format!(
        "water particle {i}: {what} ({}, {}, {}) {why}; nothing was changed",
        v[0], v[1], v[2]
    ))
}

/// The host's particle radius: finite and >= 0 (0 = from the cell size).
pub(crate) fn check_radius(r: f32) -> Result<()> {
    if r.is_finite() && r >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(format!(
            "particle_radius must be finite and >= 0 m (0 = from the cell size), got {r}"
        )))
    }
}

/// What a host frame must be (`set_host_water`, and a checkpoint's pending frame): a valid
/// radius, finite positions inside the domain, finite velocities and forces.
fn check_frame<P: Copy + Into<[f32; 3]>>(
    dims: &super::grid::Dims,
    radius: f32,
    x: &[P],
    v: &[P],
    acc: Option<&[P]>,
) -> Result<()> {
    check_radius(radius)?;
    let (lo, hi) = (dims.origin, dims.max_corner());
    for (i, p) in x.iter().enumerate() {
        let p: [f32; 3] = (*p).into();
        if !p.iter().all(|c| c.is_finite()) {
            return Err(bad(i, "position", &p, "is not finite"));
        }
        if (0..3).any(|a| p[a] < lo[a] || p[a] > hi[a]) {
            return Err(bad(
                i,
                "position",
                &p,
                &format!(
                    "is outside the domain [({}, {}, {}), ({}, {}, {})]",
                    lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
                ),
            ));
        }
    }
    let finite = |what: &str, s: &[P]| {
        for (i, q) in s.iter().enumerate() {
            let q: [f32; 3] = (*q).into();
            if !q.iter().all(|c| c.is_finite()) {
                return Err(bad(i, what, &q, "is not finite"));
            }
        }
        Ok(())
    };
    finite("velocity", v)?;
    acc.map_or(Ok(()), |a| finite("force", a))
}

impl Flip {
    /// Feeds the water's id counter and the host-water state (the pending frame, the last frame's
    /// ids) to `f`, word by word, for `Simulation::state_hash`.
    pub(crate) fn hash_host(&self, f: &mut dyn FnMut(u64)) {
        f(self.next_id);
        f(self.host_radius.to_bits() as u64);
        let Some(h) = &self.host else {
            return;
        };
        let vecs = |v: &[Vec3], f: &mut dyn FnMut(u64)| {
            f(v.len() as u64);
            for p in v {
                for c in p.iter() {
                    f(c.to_bits() as u64);
                }
            }
        };
        f(h.frames);
        f(h.host_ids.len() as u64);
        h.host_ids.iter().for_each(|&i| f(i));
        f(h.slot.len() as u64);
        h.slot.iter().for_each(|&i| f(i as u64));
        match &h.pending {
            None => f(0),
            Some(p) => {
                f(1);
                vecs(&p.x, f);
                vecs(&p.v, f);
                match &p.acc {
                    None => f(0),
                    Some(a) => vecs(a, f),
                }
                match &p.host_ids {
                    None => f(u64::MAX),
                    Some(ids) => {
                        f(ids.len() as u64);
                        ids.iter().for_each(|&i| f(i));
                    }
                }
                f(p.prev.len() as u64);
                p.prev.iter().for_each(|&i| f(i as u64));
                f(p.radius.to_bits() as u64);
            }
        }
    }

    /// True when the water comes from the host.
    pub fn is_host_fed(&self) -> bool {
        self.host.is_some()
    }

    /// Validates and keeps the host's particles for the next step. On error nothing changes.
    pub(crate) fn set_host_water(&mut self, input: &WaterInput) -> Result<()> {
        let n = input.positions.len();
        let lens = [
            ("velocities", input.velocities.len()),
            ("ids", input.ids.map_or(n, |s| s.len())),
            ("forces", input.forces.map_or(n, |s| s.len())),
        ];
        for (what, len) in lens {
            if len != n {
                return Err(Error::invalid(format!(
                    "{len} {what} for {n} positions: give one per particle; nothing was changed"
                )));
            }
        }
        if n > self.capacity {
            return Err(Error::new(
                ErrorKind::CapacityExceeded,
                format!(
                    "{n} water particles is above max_water_particles = {}: raise the budget in the description; nothing was changed",
                    self.capacity
                ),
            ));
        }
        let r = input.particle_radius;
        check_frame(
            &self.dims,
            r,
            input.positions,
            input.velocities,
            input.forces,
        )?;
        let host = self.host.as_ref().expect("host-fed water");
        let prev = match input.ids {
            None => vec![NEW; n],
            Some(ids) if ids == &host.host_ids[..] => host.slot.clone(),
            Some(ids) => {
                let mut seen = IdMap::with_capacity_and_hasher(n, Default::default());
                for (i, &id) in ids.iter().enumerate() {
                    if let Some(first) = seen.insert(id, i as u32) {
                        return Err(Error::invalid(format!(
                            "water particle {i}: id {id} is also the id of particle {first}; ids must be unique; nothing was changed"
                        )));
                    }
                }
                let mut old =
                    IdMap::with_capacity_and_hasher(host.host_ids.len(), Default::default());
                for (k, &id) in host.host_ids.iter().enumerate() {
                    old.insert(id, host.slot[k]);
                }
                ids.iter()
                    .map(|id| old.get(id).copied().unwrap_or(NEW))
                    .collect()
            }
        };
        let v3 = |s: &[[f32; 3]]| s.iter().map(|p| Vec3::from(*p)).collect::<Vec<_>>();
        let pending = Pending {
            x: v3(input.positions),
            v: v3(input.velocities),
            acc: input.forces.map(v3),
            host_ids: input.ids.map(|s| s.to_vec()),
            prev,
            radius: r,
        };
        self.host.as_mut().expect("host-fed water").pending = Some(pending);
        Ok(())
    }

    /// One step of host-fed water: the frame set last (or, if none was set since the last step,
    /// the same water held still) becomes the water the foam stages read.
    pub(crate) fn host_step(&mut self, exec: &Exec, dt: f32) -> Result<WaterStats> {
        let t_start = Instant::now();
        let ms = |t: Instant| t.elapsed().as_secs_f32() * 1e3;
        let mut tm = WaterTimings::default();
        let host = self.host.as_mut().expect("host-fed water");
        let Some(pend) = host.pending.take() else {
            if host.frames == 0 {
                return Err(Error::invalid(
                    "no water yet: call set_water_particles (spume_sim_set_water_particles) before the first step of a host-water simulation",
                ));
            }
            // No new frame: the water holds still over this step.
            let m = self.particle_mass();
            // v(t) = v, in the force slots (`Particles::force`).
            self.p.force.clone_from(&self.p.v);
            self.p.set_step_forces(exec, dt, m, self.gravity, None);
            self.time += dt as f64;
            self.steps += 1;
            self.host.as_mut().expect("host-fed water").frames += 1;
            return Ok(self.host_stats(tm, t_start));
        };
        host.frames += 1;
        self.host_radius = pend.radius;
        let n = pend.x.len();
        let old = std::mem::take(&mut self.p);
        let t0 = Instant::now();
        let mut p = Particles {
            x: pend.x,
            v: pend.v,
            force: vec![Vec3::zeros(); n],
            accel: vec![0.0; n],
            id: vec![0; n],
            aux: vec![Vec3::zeros(); n],
            affine: Vec::new(),
        };
        // v(t), in the force slots until the forces are set (`Particles::force`): the same
        // particle's last velocity. A new one (or every one, without ids) has no
        // history: the last field where it was, u_old(x - v dt), stands in until the new field is
        // built (below), and the change is taken field to field so the particle's own noise
        // about the field does not count as acceleration.
        let field = self.grid_valid.then_some(&self.grid);
        let prev = &pend.prev;
        let (x, v) = (&p.x, &p.v);
        exec.chunks_mut2(&mut p.force, &mut p.aux, CHUNK, |s, vp, l| {
            for o in 0..vp.len() {
                let i = s + o;
                match prev[i] {
                    NEW => {
                        vp[o] = field.map_or(v[i], |g| g.sample(&(x[i] - v[i] * dt)));
                    }
                    k => {
                        vp[o] = old.v[k as usize];
                        l[o] = old.aux[k as usize];
                    }
                }
            }
        });
        let first_new = self.next_id;
        for i in 0..n {
            p.id[i] = match prev[i] {
                NEW => {
                    self.next_id += 1;
                    self.next_id - 1
                }
                k => old.id[k as usize],
            };
        }
        let from_field = field.is_some();
        let mut acc = pend.acc;
        tm.sources_ms += ms(t0);

        let t0 = Instant::now();
        let (idx, perm) = sort_by_cell_perm(exec, &self.dims, &mut p);
        if let (Some(perm), Some(a)) = (&perm, acc.as_mut()) {
            *a = perm.iter().map(|&k| a[k as usize]).collect();
        }
        let host = self.host.as_mut().expect("host-fed water");
        host.host_ids = pend.host_ids.unwrap_or_default();
        if host.host_ids.is_empty() {
            host.slot.clear();
        } else {
            host.slot = match &perm {
                None => (0..n as u32).collect(),
                Some(perm) => {
                    let mut slot = vec![0u32; n];
                    for (i, &k) in perm.iter().enumerate() {
                        slot[k as usize] = i as u32;
                    }
                    slot
                }
            };
        }
        tm.sort_ms += ms(t0);

        // The velocity field: P2G, then extended a few cells past the water for the foam there.
        let t0 = Instant::now();
        transfer::p2g(
            exec,
            &self.dims,
            &p,
            &idx,
            false,
            &mut self.scratch,
            &mut self.weight,
        );
        self.grid.c.clone_from(&self.scratch.c);
        tm.p2g_ms += ms(t0);
        let t0 = Instant::now();
        for a in 0..3 {
            let w = &self.weight[a];
            exec.chunks_mut(&mut self.valid[a], CHUNK, |s, c| {
                for (o, f) in c.iter_mut().enumerate() {
                    *f = (w[s + o] > 0.0) as u8;
                }
            });
        }
        extrapolate(exec, &self.dims, &mut self.grid, &mut self.valid, 4);
        self.grid_valid = true;
        tm.extrapolate_ms += ms(t0);
        if from_field {
            let (grid, x, v, id) = (&self.grid, &p.x, &p.v, &p.id);
            exec.chunks_mut(&mut p.force, CHUNK, |s, vp| {
                for (o, u_old) in vp.iter_mut().enumerate() {
                    let i = s + o;
                    if id[i] >= first_new {
                        *u_old = v[i] - (grid.sample(&x[i]) - *u_old);
                    }
                }
            });
        }

        p.set_step_forces(exec, dt, self.particle_mass(), self.gravity, acc.as_deref());
        self.p = p;
        self.near_surface = self.surface_flags(exec);
        self.time += dt as f64;
        self.steps += 1;
        Ok(self.host_stats(tm, t_start))
    }

    fn host_stats(&self, mut tm: WaterTimings, t_start: Instant) -> WaterStats {
        tm.total_ms = t_start.elapsed().as_secs_f32() * 1e3;
        WaterStats {
            substeps: 1,
            particles: self.p.len() as u32,
            pressure_converged: true,
            max_speed: self.p.v.iter().fold(0.0f32, |m, v| m.max(v.norm())),
            timings: tm,
            ..Default::default()
        }
    }
}

impl HostState {
    /// Writes what is kept between frames (checkpoints).
    pub(crate) fn encode(&self, e: &mut crate::io::bin::Enc) {
        e.bool(self.pending.is_some());
        if let Some(p) = &self.pending {
            e.vec3s(&p.x);
            e.vec3s(&p.v);
            e.bool(p.acc.is_some());
            if let Some(a) = &p.acc {
                e.vec3s(a);
            }
            e.bool(p.host_ids.is_some());
            if let Some(ids) = &p.host_ids {
                e.u64s(ids);
            }
            e.u32s(&p.prev);
            e.f32(p.radius);
        }
        e.u64s(&self.host_ids);
        e.u32s(&self.slot);
        e.u64(self.frames);
    }

    /// Reads what `encode` wrote; `particles` is the number of water particles of the last
    /// frame (the indices kept must point into it).
    pub(crate) fn decode(
        d: &mut crate::io::bin::Dec,
        particles: usize,
        dims: &super::grid::Dims,
    ) -> Result<HostState> {
        let corrupt = |what: &str| Error::invalid(format!("checkpoint is corrupt: {what}"));
        let in_range = |v: &[u32]| v.iter().all(|&k| k == NEW || (k as usize) < particles);
        let pending = if d.bool("host frame flag")? {
            let x = d.vec3s("host frame positions")?;
            let v = d.vec3s("host frame velocities")?;
            let acc = if d.bool("host forces flag")? {
                Some(d.vec3s("host frame forces")?)
            } else {
                None
            };
            let host_ids = if d.bool("host ids flag")? {
                Some(d.u64s("host frame ids")?)
            } else {
                None
            };
            let prev = d.u32s("host frame matches")?;
            let radius = d.f32("host particle radius")?;
            let n = x.len();
            if v.len() != n
                || acc.as_ref().is_some_and(|a| a.len() != n)
                || host_ids.as_ref().is_some_and(|a| a.len() != n)
                || prev.len() != n
                || !in_range(&prev)
            {
                return Err(corrupt("the pending host frame's arrays do not match"));
            }
            // A frame `set_host_water` could not have kept.
            check_frame(dims, radius, &x, &v, acc.as_deref())
                .map_err(|e| corrupt(&format!("the pending host frame: {}", e.message)))?;
            // Two particles matched to one of the last frame would share its id.
            if !host_ids.as_deref().is_none_or(all_unique) || !distinct(&prev) {
                return Err(corrupt("the pending host frame's ids or matches repeat"));
            }
            Some(Pending {
                x,
                v,
                acc,
                host_ids,
                prev,
                radius,
            })
        } else {
            None
        };
        let host_ids = d.u64s("host ids")?;
        let slot = d.u32s("host slots")?;
        if slot.len() != host_ids.len() || slot.iter().any(|&k| k as usize >= particles) {
            return Err(corrupt("the host ids do not match the water particles"));
        }
        if !all_unique(&host_ids) || !distinct(&slot) {
            return Err(corrupt("the host ids or their particles repeat"));
        }
        Ok(HostState {
            pending,
            host_ids,
            slot,
            frames: d.u64("host frame count")?,
        })
    }
}

/// Whether no index other than `NEW` repeats.
fn distinct(v: &[u32]) -> bool {
    let kept: Vec<u32> = v.iter().copied().filter(|&k| k != NEW).collect();
    all_unique(&kept)
}
