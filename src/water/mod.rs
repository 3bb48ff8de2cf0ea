//! FLIP water on a staggered MAC grid (the paper's Sec. 3 and Sec. 4): particles carry velocity,
//! the grid makes it divergence free; solids, emitters, kill regions and force fields act on it.

pub mod checkpoint;
pub mod emitters;
pub mod extrapolate;
pub mod forces;
pub mod grid;
pub mod host;
pub mod mesh;
mod multigrid;
pub mod particles;
pub mod pressure;
pub mod reseed;
pub mod separate;
pub mod solids;
pub mod transfer;
pub mod undo;

use crate::desc::{SimDesc, Transfer};
use crate::error::{Error, ErrorKind, Result};
use crate::math::rng::{hash4, stream, unit3};
use crate::math::Vec3;
use crate::par::{par_copy, Exec, CHUNK};
use emitters::{Emitter, KillRegion};
use forces::ForceField;
use grid::{Dims, Mac};
use particles::{sort_by_cell_with, CellIndex, Particles, SortScratch};
use pressure::{PressureSolver, Projection};
use solids::{Solid, SolidsAt};
use std::sync::Arc;
use std::time::Instant;

/// Milliseconds spent in each stage of the last step (summed over substeps).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WaterTimings {
    /// Counting sort of particles by cell.
    pub sort_ms: f32,
    /// Particle-to-grid transfer.
    pub p2g_ms: f32,
    /// Body forces, liquid level set, matrix build and PCG solve.
    pub pressure_ms: f32,
    /// Velocity extrapolation into air and solids.
    pub extrapolate_ms: f32,
    /// Grid-to-particle transfer and RK2 advection, solid push-out.
    pub advect_ms: f32,
    /// Solid face fractions and velocities.
    pub solids_ms: f32,
    /// Emitters, kill regions, reseeding.
    pub sources_ms: f32,
    pub total_ms: f32,
}

/// What the last step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WaterStats {
    pub substeps: u32,
    /// Largest CFL number a substep ran at (max particle speed * substep / cell size).
    pub cfl: f32,
    /// True when the CFL limit asked for more than `max_substeps` and the step ran at a higher CFL.
    pub cfl_limited: bool,
    pub particles: u32,
    pub emitted: u32,
    pub killed: u32,
    pub reseed_added: u32,
    pub reseed_removed: u32,
    /// Particles not created because `max_water_particles` was reached.
    pub refused: u32,
    /// PCG iterations, summed over substeps.
    pub pressure_iterations: u32,
    /// Worst final relative residual (max norm) over the substeps' solves.
    pub pressure_residual: f64,
    pub pressure_converged: bool,
    /// Liquid cells in the last solve.
    pub fluid_cells: u32,
    /// Largest max|div u| dx / max|u| over liquid cells after a projection, over the substeps.
    pub divergence: f64,
    pub max_speed: f32,
    pub timings: WaterTimings,
}

/// Depth (cells) of the layer under the surface that a camera may see (see `Flip::near_surface`).
pub const SURFACE_CELLS: usize = 3;

/// Cached solid geometry on the grid (recomputed when solids move or change).
struct Geometry {
    open: [Vec<f32>; 3],
    solid_vel: Mac,
}

/// The FLIP solver and its scene.
pub struct Flip {
    pub dims: Dims,
    pub p: Particles,
    pub solids: Vec<Solid>,
    pub emitters: Vec<Emitter>,
    pub kills: Vec<KillRegion>,
    pub fields: Vec<(u32, ForceField)>,
    /// Grid velocity after the last projection, extrapolated.
    pub grid: Mac,
    /// Per particle after the step: within `SURFACE_CELLS` cells of air, a wall or a solid (the
    /// only particles a camera outside the water can see).
    pub near_surface: Vec<bool>,
    grid_valid: bool,
    scratch: Mac,
    /// The counting sort's buffers, kept between sorts.
    sort: SortScratch,
    weight: [Vec<f32>; 3],
    valid: [Vec<u8>; 3],
    pressure: PressureSolver,
    /// Shared so that the undo copy (`undo.rs`) costs a reference count.
    geometry: Option<Arc<Geometry>>,
    pub gravity: Vec3,
    flip: f32,
    apic: bool,
    pub ppc: u32,
    density: f32,
    tolerance: f64,
    max_iterations: u32,
    preconditioner: crate::desc::PressurePreconditioner,
    max_cfl: f32,
    max_substeps: u32,
    seed: u64,
    pub capacity: usize,
    reseed: bool,
    separation: f32,
    next_id: u64,
    pub time: f64,
    pub steps: u64,
    /// Host-fed water (`WaterSource::Host`): what is kept between the host's frames.
    host: Option<host::HostState>,
    /// The host's particle radius (m); 0 = from the cell size.
    host_radius: f32,
}

impl Flip {
    pub fn new(desc: &SimDesc) -> Result<Flip> {
        desc.validate()?;
        let n = desc.resolution();
        let dims = Dims::new(n, desc.cell_size, Vec3::from(desc.domain_min));
        Ok(Flip {
            dims,
            p: Particles::default(),
            solids: Vec::new(),
            emitters: Vec::new(),
            kills: Vec::new(),
            fields: Vec::new(),
            grid: Mac::new(dims),
            near_surface: Vec::new(),
            grid_valid: false,
            scratch: Mac::new(dims),
            sort: SortScratch::default(),
            weight: [0, 1, 2].map(|a| vec![0.0; dims.faces(a)]),
            valid: [0, 1, 2].map(|a| vec![0; dims.faces(a)]),
            pressure: PressureSolver::default(),
            geometry: None,
            gravity: Vec3::from(desc.gravity),
            flip: desc.flip_ratio,
            apic: desc.transfer == Transfer::Apic,
            ppc: desc.particles_per_cell,
            density: desc.density,
            tolerance: desc.pressure_tolerance as f64,
            max_iterations: desc.max_pressure_iterations,
            preconditioner: desc.pressure_preconditioner,
            max_cfl: desc.max_cfl,
            max_substeps: desc.max_substeps,
            seed: desc.seed,
            capacity: desc.max_water_particles as usize,
            reseed: desc.reseed,
            separation: desc.particle_separation,
            next_id: 0,
            time: 0.0,
            steps: 0,
            host: (desc.water_source == crate::desc::WaterSource::Host)
                .then(host::HostState::default),
            host_radius: 0.0,
        })
    }

    /// Mass of one particle (kg).
    pub fn particle_mass(&self) -> f32 {
        self.density * self.particle_volume()
    }

    /// Volume one particle stands for (m^3).
    pub fn particle_volume(&self) -> f32 {
        if self.host_radius > 0.0 {
            (2.0 * self.host_radius / 3f32.sqrt()).powi(3)
        } else {
            self.dims.dx.powi(3) / self.ppc as f32
        }
    }

    /// Radius of a particle for surfaces and splatting (m): half the diagonal of its share of a
    /// cell (or the host's radius for host-fed water).
    pub fn particle_radius(&self) -> f32 {
        if self.host_radius > 0.0 {
            self.host_radius
        } else {
            0.5 * 3f32.sqrt() * self.dims.dx / (self.ppc as f32).cbrt()
        }
    }

    /// Solids, emitter or domain changed: the cached geometry must be rebuilt.
    pub fn invalidate_geometry(&mut self) {
        self.geometry = None;
    }

    /// Whether `x` is inside the domain and outside every solid (with a small margin).
    fn placeable(&self, at: &SolidsAt, x: &Vec3) -> bool {
        let lo = self.dims.origin;
        let hi = self.dims.max_corner();
        let m = 1e-3 * self.dims.dx;
        (0..3).all(|a| x[a] > lo[a] + m && x[a] < hi[a] - m)
            && at.penetration(x, 0.05 * self.dims.dx).is_none()
    }

    /// Fills the part of the box inside the domain and outside solids with particles (a jittered
    /// lattice, `ppc` per cell) moving at `velocity`. Returns how many were added.
    pub fn add_fluid_box(&mut self, min: Vec3, max: Vec3, velocity: Vec3) -> Result<usize> {
        let d = self.dims;
        let m = (self.ppc as f32).cbrt().round() as usize;
        let lattice = m * m * m == self.ppc as usize;
        let lo = d.cell_of(&min);
        let hi = d.cell_of(&max);
        let at = SolidsAt::new(&self.solids, 1.0, 1.0);
        let mut pts = Vec::new();
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    let c = d.cell(i, j, k) as u64;
                    for s in 0..self.ppc as usize {
                        let h = hash4(
                            self.seed,
                            stream::FLUID_BOX,
                            self.next_id.wrapping_add(c),
                            s as u64,
                        );
                        let u = unit3(h);
                        let off = if lattice {
                            let (a, b, e) = (s % m, (s / m) % m, s / (m * m));
                            Vec3::new(
                                (a as f32 + 0.25 + 0.5 * u[0]) / m as f32,
                                (b as f32 + 0.25 + 0.5 * u[1]) / m as f32,
                                (e as f32 + 0.25 + 0.5 * u[2]) / m as f32,
                            )
                        } else {
                            Vec3::new(u[0], u[1], u[2])
                        };
                        let x = d.origin + (Vec3::new(i as f32, j as f32, k as f32) + off) * d.dx;
                        if (0..3).all(|a| x[a] >= min[a] && x[a] < max[a])
                            && self.placeable(&at, &x)
                        {
                            pts.push(x);
                        }
                    }
                }
            }
        }
        if self.p.len() + pts.len() > self.capacity {
            return Err(Error::new(
                ErrorKind::CapacityExceeded,
                format!(
                    "adding {} particles would exceed max_water_particles = {} ({} in use): raise the budget or add a smaller box",
                    pts.len(),
                    self.capacity,
                    self.p.len()
                ),
            ));
        }
        let n = pts.len();
        for x in pts {
            self.p.push(x, velocity, self.next_id, self.apic);
            self.next_id += 1;
        }
        Ok(n)
    }

    /// Advances the water by `dt` seconds (validated by the caller), in CFL-limited substeps.
    pub fn step(&mut self, exec: &Exec, dt: f32) -> WaterStats {
        let t_start = Instant::now();
        let mut st = WaterStats {
            pressure_converged: true,
            ..Default::default()
        };
        let mut tm = WaterTimings::default();
        let ms = |t: Instant| t.elapsed().as_secs_f32() * 1e3;
        let dx = self.dims.dx;

        // v(t) for the acceleration and force kept per particle, in the force slots until the
        // step's end (`Particles::force`).
        par_copy(exec, &mut self.p.force, &self.p.v);
        let vmax = exec
            .map_ranges(self.p.len(), CHUNK, |r| {
                self.p.v[r].iter().fold(0.0f32, |m, v| m.max(v.norm()))
            })
            .into_iter()
            .fold(0.0f32, f32::max);
        let want = ((vmax * dt) / (self.max_cfl * dx)).ceil().max(1.0);
        let n_sub = (want as u32).min(self.max_substeps).max(1);
        st.cfl_limited = want > self.max_substeps as f32;
        st.substeps = n_sub;
        let dt_s = dt / n_sub as f32;
        st.cfl = vmax * dt_s / dx;

        let moving = self.solids.iter().any(|s| s.motion.is_moving());
        // Taken out for the step so queries can borrow them while the rest of `self` changes.
        let solids = std::mem::take(&mut self.solids);
        for sub in 0..n_sub {
            let s1 = (sub + 1) as f32 / n_sub as f32;
            let sim_t = self.time as f32 + dt_s;

            // Emitters (at this substep's end placement).
            let t0 = Instant::now();
            let at = SolidsAt::new(&solids, s1, dt);
            if !self.emitters.is_empty() {
                let pv = self.particle_volume();
                let mut emitters = std::mem::take(&mut self.emitters);
                for e in &mut emitters {
                    // Once the budget is full, the rest of the substep's particles are refused
                    // without being made (a huge rate would otherwise make millions to drop).
                    let rest = e.emit(self.seed, s1, dt_s, dt, pv, |x, v| {
                        if !self.placeable(&at, &x) {
                            return true;
                        }
                        if self.p.len() >= self.capacity {
                            st.refused += 1;
                            return false;
                        }
                        self.p.push_in_step(x, v, self.next_id, self.apic);
                        self.next_id += 1;
                        st.emitted += 1;
                        true
                    });
                    st.refused = st.refused.saturating_add(rest as u32);
                }
                self.emitters = emitters;
            }
            tm.sources_ms += ms(t0);

            let t0 = Instant::now();
            let mut idx = sort_by_cell_with(exec, &self.dims, &mut self.p, &mut self.sort).0;
            tm.sort_ms += ms(t0);
            if sub == 0 && self.separation > 0.0 {
                let t0 = Instant::now();
                // Moves particles at most a quarter cell: `idx` stays usable for this substep.
                separate::separate(
                    exec,
                    &self.dims,
                    &mut self.p,
                    &idx,
                    self.ppc,
                    self.separation,
                    self.sort.spare_positions(),
                );
                tm.sources_ms += ms(t0);
            }
            if sub == 0 && self.reseed && self.grid_valid {
                let t0 = Instant::now();
                let rs = reseed::Reseed {
                    dims: &self.dims,
                    ppc: self.ppc,
                    seed: self.seed,
                    step: self.steps,
                    grid: &self.grid,
                    solids: &at,
                    capacity: self.capacity,
                    apic: self.apic,
                };
                let (counts, changed) = rs.run(exec, &mut self.p, &idx, &mut self.next_id);
                st.reseed_added += counts.added;
                st.reseed_removed += counts.removed;
                st.refused += counts.refused;
                if changed {
                    idx = sort_by_cell_with(exec, &self.dims, &mut self.p, &mut self.sort).0;
                }
                tm.sources_ms += ms(t0);
            }
            let mut fluid = vec![false; self.dims.cells()];
            exec.chunks_mut(&mut fluid, CHUNK, |s, c| {
                for (o, f) in c.iter_mut().enumerate() {
                    *f = idx.count(s + o) > 0;
                }
            });

            // Solid geometry on the grid.
            let t0 = Instant::now();
            if self.geometry.is_none() || moving {
                self.geometry = Some(Arc::new(self.build_geometry(exec, &at)));
            }
            tm.solids_ms += ms(t0);

            // P2G into `scratch` (u*), weights.
            let t0 = Instant::now();
            transfer::p2g(
                exec,
                &self.dims,
                &self.p,
                &idx,
                self.apic,
                &mut self.scratch,
                &mut self.weight,
            );
            tm.p2g_ms += ms(t0);

            // Body forces, then projection into `grid`.
            let t0 = Instant::now();
            for a in 0..3 {
                par_copy(exec, &mut self.grid.c[a], &self.scratch.c[a]);
            }
            self.apply_forces(exec, dt_s, sim_t);
            let phi = liquid_phi(
                exec,
                &self.dims,
                &idx,
                &self.p.x,
                &fluid,
                self.particle_radius(),
            );
            let geom = self.geometry.as_ref().expect("geometry built above");
            let proj = Projection {
                dims: &self.dims,
                fluid: &fluid,
                liquid_phi: &phi,
                open: &geom.open,
                solid_vel: &geom.solid_vel,
                dt: dt_s,
                density: self.density,
                tolerance: self.tolerance,
                max_iterations: self.max_iterations,
                preconditioner: self.preconditioner,
            };
            let ps = self
                .pressure
                .project(exec, &proj, &mut self.grid, &mut self.valid);
            st.pressure_iterations += ps.iterations;
            st.pressure_residual = st.pressure_residual.max(ps.residual);
            st.pressure_converged &= ps.converged;
            st.fluid_cells = ps.unknowns;
            st.divergence = st.divergence.max(relative_divergence(
                exec, &self.dims, &self.grid, geom, &fluid,
            ));
            tm.pressure_ms += ms(t0);

            let t0 = Instant::now();
            // cfl may be huge or infinite on a blowing-up step (the guard then refuses it): clamp
            // before the cast and the add (an overflow found by tests/fuzz_capi.rs).
            let layers = st.cfl.ceil().clamp(0.0, 6.0) as usize + 2;
            extrapolate::extrapolate(exec, &self.dims, &mut self.grid, &mut self.valid, layers);
            self.grid_valid = true;
            tm.extrapolate_ms += ms(t0);

            // FLIP delta = new - old, in `scratch`.
            let t0 = Instant::now();
            if !self.apic {
                for a in 0..3 {
                    let g = &self.grid.c[a];
                    exec.chunks_mut(&mut self.scratch.c[a], CHUNK, |s, c| {
                        for (o, v) in c.iter_mut().enumerate() {
                            *v = g[s + o] - *v;
                        }
                    });
                }
            }
            transfer::g2p_advect(
                exec,
                &self.grid,
                &self.scratch,
                self.flip,
                self.apic,
                dt_s,
                &mut self.p,
            );
            self.keep_out_of_solids(exec, &at);
            tm.advect_ms += ms(t0);

            let t0 = Instant::now();
            if !self.kills.is_empty() {
                let keep: Vec<bool> = self
                    .p
                    .x
                    .iter()
                    .map(|x| !self.kills.iter().any(|k| k.contains(x)))
                    .collect();
                let killed = keep.iter().filter(|k| !**k).count();
                if killed > 0 {
                    self.p.retain_mask(&keep);
                    st.killed += killed as u32;
                }
            }
            tm.sources_ms += ms(t0);
            self.time += dt_s as f64;
        }
        self.solids = solids;
        for s in &mut self.solids {
            s.motion.finish_step();
        }
        for e in &mut self.emitters {
            e.motion.finish_step();
        }

        // Per-particle acceleration and non-gravitational force over the step.
        let m = self.particle_mass();
        self.p.set_step_forces(exec, dt, m, self.gravity, None);
        st.max_speed = exec
            .map_ranges(self.p.len(), CHUNK, |r| {
                self.p.v[r].iter().fold(0.0f32, |m, v| m.max(v.norm()))
            })
            .into_iter()
            .fold(0.0f32, f32::max);
        self.near_surface = self.surface_flags(exec);
        st.particles = self.p.len() as u32;
        self.steps += 1;
        tm.total_ms = ms(t_start);
        st.timings = tm;
        st
    }

    /// Flags the particles within `SURFACE_CELLS` cells (6-connected) of a cell without water, the
    /// domain walls, or a face a solid covers.
    fn surface_flags(&self, exec: &Exec) -> Vec<bool> {
        let d = self.dims;
        let n = d.n;
        let occupied = particles::occupied_cells(exec, &d, &self.p.x);
        let open = self.geometry.as_ref().map(|g| &g.open);
        let strides = [1usize, n[0], n[0] * n[1]];
        let mut near: Vec<bool> = vec![false; d.cells()];
        exec.chunks_mut(&mut near, d.layer(), |s, c| {
            for (o, v) in c.iter_mut().enumerate() {
                let cell = s + o;
                if !occupied[cell] {
                    continue;
                }
                let ijk = d.ijk(cell);
                let mut edge = false;
                for a in 0..3 {
                    if ijk[a] == 0 || ijk[a] + 1 == n[a] {
                        edge = true;
                        break;
                    }
                    if !occupied[cell - strides[a]] || !occupied[cell + strides[a]] {
                        edge = true;
                        break;
                    }
                    if let Some(open) = open {
                        let f = d.face_n(a);
                        let lo = ijk[0] + f[0] * (ijk[1] + f[1] * ijk[2]);
                        let hi = lo + [1, f[0], f[0] * f[1]][a];
                        if open[a][lo] < 1.0 || open[a][hi] < 1.0 {
                            edge = true;
                            break;
                        }
                    }
                }
                *v = edge;
            }
        });
        for _ in 1..SURFACE_CELLS {
            let prev = near.clone();
            let pr = &prev;
            exec.chunks_mut(&mut near, d.layer(), |s, c| {
                for (o, v) in c.iter_mut().enumerate() {
                    let cell = s + o;
                    if *v || !occupied[cell] {
                        continue;
                    }
                    // Not a boundary cell (those are flagged already), so all 6 neighbours exist.
                    *v = (0..3).any(|a| pr[cell - strides[a]] || pr[cell + strides[a]]);
                }
            });
        }
        let mut flags = vec![false; self.p.len()];
        let x = &self.p.x;
        let nr = &near;
        exec.chunks_mut(&mut flags, CHUNK, |s, c| {
            for (o, f) in c.iter_mut().enumerate() {
                *f = nr[d.cell_index_of(&x[s + o])];
            }
        });
        flags
    }

    fn build_geometry(&self, exec: &Exec, at: &SolidsAt) -> Geometry {
        let d = &self.dims;
        let node_phi = at.node_distances(exec, d);
        let open = solids::face_open_fractions(exec, d, &node_phi);
        let mut solid_vel = Mac::new(*d);
        if !at.is_empty() {
            for a in 0..3 {
                let f = d.face_n(a);
                let lsize = f[0] * f[1];
                let op = &open[a];
                exec.chunks_mut(&mut solid_vel.c[a], lsize, |s, c| {
                    let k = s / lsize;
                    for (o, v) in c.iter_mut().enumerate() {
                        if op[s + o] >= 1.0 {
                            continue;
                        }
                        let x = d.face_center(a, o % f[0], o / f[0], k);
                        *v = at.velocity_near(&x, 2.0 * d.dx)[a];
                    }
                });
            }
        }
        Geometry { open, solid_vel }
    }

    fn apply_forces(&mut self, exec: &Exec, dt: f32, t: f32) {
        let d = self.dims;
        let fields = &self.fields;
        for a in 0..3 {
            let ga = self.gravity[a] * dt;
            let f = d.face_n(a);
            let lsize = f[0] * f[1];
            let w = &self.weight[a];
            exec.chunks_mut(&mut self.grid.c[a], lsize, |s, c| {
                let k = s / lsize;
                for (o, v) in c.iter_mut().enumerate() {
                    if w[s + o] <= 0.0 {
                        continue;
                    }
                    let mut acc = ga;
                    if !fields.is_empty() {
                        let x = d.face_center(a, o % f[0], o / f[0], k);
                        for (_, ff) in fields {
                            acc += ff.accel(&x, t)[a] * dt;
                        }
                    }
                    *v += acc;
                }
            });
        }
    }

    /// Pushes particles out of solids (exact distance, small margin) and inside the domain walls;
    /// velocity into a surface is removed relative to the surface's own velocity.
    fn keep_out_of_solids(&mut self, exec: &Exec, at: &SolidsAt) {
        let (lo, hi) = (self.dims.origin, self.dims.max_corner());
        let dx = self.dims.dx;
        exec.chunks_mut2(&mut self.p.x, &mut self.p.v, CHUNK, |_, xc, vc| {
            for (x, v) in xc.iter_mut().zip(vc.iter_mut()) {
                push_out(at, lo, hi, dx, x, v);
            }
        });
    }
}

impl crate::frame::Boundary for Flip {
    fn keep_inside(&self, x: &mut [Vec3], v: &mut [Vec3]) {
        let at = SolidsAt::new(&self.solids, 1.0, 1.0);
        let (lo, hi) = (self.dims.origin, self.dims.max_corner());
        for (x, v) in x.iter_mut().zip(v.iter_mut()) {
            push_out(&at, lo, hi, self.dims.dx, x, v);
        }
    }
}

/// Moves one point out of the solids and inside the walls [lo, hi], alternating so a point in a
/// corner between a solid and a wall settles outside both.
#[inline]
fn push_out(at: &SolidsAt, lo: Vec3, hi: Vec3, dx: f32, x: &mut Vec3, v: &mut Vec3) {
    let wall = 1e-3 * dx;
    let margin = 0.05 * dx;
    for _ in 0..4 {
        let mut hit_any = false;
        if !at.is_empty() {
            if let Some(hit) = at.penetration(x, margin) {
                hit_any = true;
                *x += hit.normal * (margin - hit.distance);
                let rel = (*v - hit.velocity).dot(&hit.normal);
                if rel < 0.0 {
                    *v -= hit.normal * rel;
                }
            }
        }
        for a in 0..3 {
            if x[a] < lo[a] + wall {
                x[a] = lo[a] + wall;
                v[a] = v[a].max(0.0);
            } else if x[a] > hi[a] - wall {
                x[a] = hi[a] - wall;
                v[a] = v[a].min(0.0);
            }
        }
        if !hit_any {
            break;
        }
    }
}

/// max |outflow| / max |u| over liquid cells (the outflow is dx times the divergence).
fn relative_divergence(exec: &Exec, dims: &Dims, u: &Mac, g: &Geometry, fluid: &[bool]) -> f64 {
    // Per z layer (max is order-independent), then combined.
    let parts = exec.map_ranges(dims.cells(), dims.layer(), |r| {
        let (mut dmax, mut umax) = (0.0f64, 0.0f64);
        for c in r {
            if !fluid[c] {
                continue;
            }
            let [i, j, k] = dims.ijk(c);
            dmax = dmax.max(pressure::outflow(dims, u, &g.open, &g.solid_vel, i, j, k).abs());
            for a in 0..3 {
                let f = dims.face_n(a);
                let lo = i + f[0] * (j + f[1] * k);
                let hi = lo + [1, f[0], f[0] * f[1]][a];
                umax = umax
                    .max((u.c[a][lo] as f64).abs())
                    .max((u.c[a][hi] as f64).abs());
            }
        }
        (dmax, umax)
    });
    let (dmax, umax) = parts
        .into_iter()
        .fold((0.0f64, 0.0f64), |(a, b), (c, d)| (a.max(c), b.max(d)));
    if umax > 0.0 {
        dmax / umax
    } else {
        0.0
    }
}

/// Liquid signed distance at cell centres near the surface: min |x_c - x_p| - r over particles in the
/// 27 surrounding cells; -dx deep inside, +dx far outside.
fn liquid_phi(
    exec: &Exec,
    dims: &Dims,
    idx: &CellIndex,
    x: &[Vec3],
    fluid: &[bool],
    r: f32,
) -> Vec<f32> {
    let n = dims.n;
    let dx = dims.dx;
    let mut phi = vec![0.0f32; dims.cells()];
    exec.chunks_mut(&mut phi, dims.layer(), |s, c| {
        let k = s / dims.layer();
        for (o, out) in c.iter_mut().enumerate() {
            let (i, j) = (o % n[0], o / n[0]);
            let cell = s + o;
            let me = fluid[cell];
            let mut band = false;
            for a in 0..3 {
                let ijk = [i, j, k];
                let st = [1, n[0], n[0] * n[1]][a];
                if ijk[a] > 0 && fluid[cell - st] != me {
                    band = true;
                }
                if ijk[a] + 1 < n[a] && fluid[cell + st] != me {
                    band = true;
                }
            }
            if !band {
                *out = if me { -dx } else { dx };
                continue;
            }
            // Zhu & Bridson (2005): distance to the kernel-weighted mean of nearby particles, which is
            // smooth across a flat surface of jittered particles (the nearest particle is not).
            let cpos = dims.cell_center(i, j, k);
            let inv_r2 = 1.0 / (1.5 * dx * 1.5 * dx);
            let (lo, hi) = (dims.origin, dims.max_corner());
            let mut walls = 0usize;
            let mut wall_at = Vec3::zeros();
            for (a, ia) in [i, j, k].into_iter().enumerate() {
                if ia == 0 {
                    walls |= 1 << a;
                    wall_at[a] = lo[a];
                } else if ia + 1 == n[a] {
                    walls |= 1 << a;
                    wall_at[a] = hi[a];
                }
            }
            let mut wsum = 0.0f32;
            let mut xsum = Vec3::zeros();
            for kk in k.saturating_sub(1)..(k + 2).min(n[2]) {
                for jj in j.saturating_sub(1)..(j + 2).min(n[1]) {
                    for ii in i.saturating_sub(1)..(i + 2).min(n[0]) {
                        for p in idx.range(dims.cell(ii, jj, kk)) {
                            // Mirror images across adjacent domain walls keep the mean unbiased there.
                            let mut m = walls;
                            loop {
                                let mut xp = x[p];
                                for a in 0..3 {
                                    if m & (1 << a) != 0 {
                                        xp[a] = 2.0 * wall_at[a] - xp[a];
                                    }
                                }
                                // W = 0 beyond the kernel as a product, not a branch (taken
                                // about half the time: mispredicted): adding 0 changes no sum.
                                let s2 = (xp - cpos).norm_squared() * inv_r2;
                                let w = (1.0 - s2).max(0.0).powi(3);
                                wsum += w;
                                xsum += xp * w;
                                // next submask of `walls` (ends after the empty mask)
                                if m == 0 {
                                    break;
                                }
                                m = (m - 1) & walls;
                            }
                        }
                    }
                }
            }
            *out = if wsum > 0.0 {
                ((cpos - xsum / wsum).norm() - r).clamp(-dx, dx)
            } else {
                dx
            };
        }
    });
    phi
}
