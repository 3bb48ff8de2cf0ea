//! The simulation description: every setting with its documented default, validated at create.

use crate::error::{check_finite, Error, Result};

/// How particle and grid velocities are exchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transfer {
    /// FLIP/PIC blend with `SimDesc::flip_ratio` (Zhu & Bridson 2005).
    FlipPic,
    /// Affine particle-in-cell (Jiang et al. 2015): stable, less noisy, a little more dissipative.
    Apic,
}

/// The preconditioner of the pressure solve's conjugate gradients.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PressurePreconditioner {
    /// One multigrid V-cycle (McAdams, Sifakis & Teran 2010): iterations nearly independent of
    /// the grid size, parallel (default).
    #[default]
    Multigrid,
    /// Modified incomplete Cholesky, MIC(0) (Bridson 2015): sequential, iterations grow with the
    /// grid.
    Mic0,
}

/// Where the water the foam stages read comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WaterSource {
    /// spume's own FLIP solver (default).
    #[default]
    Simulated,
    /// The host's particles, handed over before every step (`Simulation::set_water_particles`):
    /// no FLIP runs; the domain and cell size still give the grid the foam stages use for the
    /// velocity field and the neighbour search.
    Host,
}

/// Everything a simulation is created with. Units are SI: metres, seconds, kilograms.
#[derive(Clone, Debug, PartialEq)]
pub struct SimDesc {
    /// Lower corner of the simulated box (m). Default (0, 0, 0).
    pub domain_min: [f32; 3],
    /// Upper corner (m), rounded up to whole cells. Default (1, 1, 1).
    pub domain_max: [f32; 3],
    /// Grid cell size (m). Default 1/32.
    pub cell_size: f32,
    /// Gravity (m/s^2). Default (0, -9.81, 0).
    pub gravity: [f32; 3],
    /// Worker threads: 0 = one per core (default), 1 = the caller's thread only.
    pub worker_count: u32,
    /// Seed of every random number the simulation draws. Default 0.
    pub seed: u64,
    /// Budget of water particles; emitters and reseeding stop at it. Default 16 M.
    pub max_water_particles: u32,
    /// Most substeps one `step` takes. Default 8.
    pub max_substeps: u32,
    /// Largest CFL number a substep may run at: max particle speed * substep / cell size. Default 2.
    pub max_cfl: f32,
    /// Largest `dt` that `step` accepts (s). Default 0.1.
    pub max_dt: f32,
    /// FLIP share of the FLIP/PIC blend, in [0, 1]. Default 0.95.
    pub flip_ratio: f32,
    /// Velocity transfer. Default `Transfer::FlipPic`.
    pub transfer: Transfer,
    /// Particles seeded per cell (and the density reseeding keeps). Default 8.
    pub particles_per_cell: u32,
    /// Liquid density (kg/m^3). Default 1000.
    pub density: f32,
    /// Relative residual (max norm) the pressure solve stops at. Default 1e-6.
    pub pressure_tolerance: f32,
    /// Most PCG iterations per solve. Default 1000.
    pub max_pressure_iterations: u32,
    /// Preconditioner of the pressure PCG. Default `PressurePreconditioner::Multigrid`.
    pub pressure_preconditioner: PressurePreconditioner,
    /// Refill holes and thin over-full cells every step. Default true.
    pub reseed: bool,
    /// Strength in [0, 1] of the pass that pushes apart particles closer than their rest spacing
    /// (against FLIP clumping); 0 turns it off. Default 0.5.
    pub particle_separation: f32,
    /// Foam settings (the paper's Table 1). Read by the foam stages.
    pub foam: FoamParams,
    /// spume's FLIP or the host's own particles. Default `WaterSource::Simulated`.
    pub water_source: WaterSource,
}

/// Foam settings with the paper's Table 1 defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct FoamParams {
    /// Budget of foam particles, a hard cap: at it a birth replaces the particle with the least
    /// lifespan left (`foam::dissolve::make_room`). Default 4 M.
    pub max_foam_particles: u32,
    /// Advect foam with the water's angular momentum (Sec. 3.2); off is the paper's baseline
    /// (Kim and Lee). Default true.
    pub angular_momentum: bool,
    /// Angular momentum transfer alpha (Eq. 15). Default 10.
    pub alpha: f32,
    /// Curvature threshold beta (Eq. 10). Default 0.1.
    pub beta: f32,
    /// Acceleration threshold gamma (Eq. 6). Default 0.0001.
    pub gamma: f32,
    /// Inertia weight k, I_p = k m_p r_p^2 with r_p the particle radius (Eq. 13). Default 1/30.
    pub inertia_k: f32,
    /// Projective spacing h: screen pixels per map cell. Default 2.
    pub projective_spacing: f32,
    /// Curvature flow iterations on the depth map (Eq. 9). Default 16.
    pub curvature_iterations: u32,
    /// Foam births at full Weber potential, as the depth (m) of surface water under the candidate
    /// region whose particle count is born as foam each second (m/s): births = potential x area x
    /// spawn_rate x dt / (one water particle's volume). Default 1.
    pub spawn_rate: f32,
    /// Weber numbers between which the spawn potential rises from 0 to 1 (Ihmsen's clamp).
    /// Defaults 20 and 2000.
    pub weber_min: f32,
    pub weber_max: f32,
    /// The length l of the Weber number We = rho |u|^2 l / sigma (m); 0 = the cell size (then a
    /// finer grid gives less foam per water particle). A fixed length keeps one foam amount at
    /// every resolution of a scene. Default 0.
    pub weber_length: f32,
    /// Lifespan of a new foam particle (s). Default 3.
    pub lifetime: f32,
    /// Lifespan regained per second per m/s of the particle's speed (s/m). Default 0.5.
    pub momentum_gain: f32,
    /// Most foam particles per screen map node; the excess is removed. 0 = no limit. Default 0.
    pub max_screen_density: u32,
    /// Air drag on spray (1/s). Default 0.5.
    pub spray_drag: f32,
    /// Bubble buoyancy k_b (Ihmsen). Default 2.
    pub bubble_buoyancy: f32,
    /// Bubble drag k_d toward the water velocity (Ihmsen). Default 0.8.
    pub bubble_drag: f32,
    /// Strength in [0, 1] of the surface-foam spring. Default 0.25.
    pub cohesion: f32,
    /// Support of the angular kernel W (Eq. 11, 15) in water particle radii, in [1, 8]. Default 2.
    pub support: f32,
    /// Cap of Eq. 15's velocity change as a multiple of the local water speed; 0 = no cap (the
    /// paper has none). Default 10: a guard on the tail of omega's noise, which it rarely reaches.
    pub velocity_limit: f32,
    /// Comparison mode: also carry a second foam set, born identically, advected without the
    /// angular term (the paper's Fig. 15). Default false.
    pub compare_baseline: bool,
    /// Measure the foam after every step (`foam::metrics`: clumping, slip, spread, symmetry),
    /// for both sets in comparison mode, into `FoamStats::metrics`. Costs one pass over the foam
    /// and a nearest-neighbour search of what the camera sees; changes nothing. Any value is
    /// valid. Default false.
    pub metrics: bool,
}

impl Default for FoamParams {
    fn default() -> Self {
        FoamParams {
            max_foam_particles: 4 << 20,
            angular_momentum: true,
            alpha: 10.0,
            beta: 0.1,
            gamma: 1e-4,
            inertia_k: 1.0 / 30.0,
            projective_spacing: 2.0,
            curvature_iterations: 16,
            spawn_rate: 1.0,
            weber_min: 20.0,
            weber_max: 2000.0,
            weber_length: 0.0,
            lifetime: 3.0,
            momentum_gain: 0.5,
            max_screen_density: 0,
            spray_drag: 0.5,
            bubble_buoyancy: 2.0,
            bubble_drag: 0.8,
            cohesion: 0.25,
            support: 2.0,
            velocity_limit: 10.0,
            compare_baseline: false,
            metrics: false,
        }
    }
}

impl FoamParams {
    pub fn validate(&self) -> Result<()> {
        let nonneg = |name: &str, v: f32| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(format!(
                    "{name} must be finite and >= 0, got {v}"
                )))
            }
        };
        nonneg("alpha (Eq. 15)", self.alpha)?;
        nonneg("beta (Eq. 10)", self.beta)?;
        nonneg("gamma (Eq. 6)", self.gamma)?;
        nonneg("spawn_rate", self.spawn_rate)?;
        nonneg("weber_length", self.weber_length)?;
        nonneg("momentum_gain", self.momentum_gain)?;
        nonneg("spray_drag", self.spray_drag)?;
        nonneg("bubble_buoyancy", self.bubble_buoyancy)?;
        if !(self.weber_min.is_finite()
            && self.weber_min >= 0.0
            && self.weber_max.is_finite()
            && self.weber_max > self.weber_min)
        {
            return Err(Error::invalid(format!(
                "need 0 <= weber_min < weber_max, got {} and {}",
                self.weber_min, self.weber_max
            )));
        }
        if !(self.lifetime.is_finite() && self.lifetime > 0.0) {
            return Err(Error::invalid(format!(
                "lifetime must be finite and > 0 s, got {}",
                self.lifetime
            )));
        }
        if !(0.0..=1.0).contains(&self.bubble_drag) {
            return Err(Error::invalid(format!(
                "bubble_drag must be in [0, 1], got {}",
                self.bubble_drag
            )));
        }
        if !(self.support.is_finite() && (1.0..=8.0).contains(&self.support)) {
            return Err(Error::invalid(format!(
                "support must be in [1, 8] particle radii, got {}",
                self.support
            )));
        }
        nonneg("velocity_limit", self.velocity_limit)?;
        if !(0.0..=1.0).contains(&self.cohesion) {
            return Err(Error::invalid(format!(
                "cohesion must be in [0, 1], got {}",
                self.cohesion
            )));
        }
        if self.curvature_iterations > 1000 {
            return Err(Error::invalid(format!(
                "curvature_iterations must be at most 1000, got {}",
                self.curvature_iterations
            )));
        }
        if !(self.inertia_k.is_finite() && self.inertia_k > 0.0) {
            return Err(Error::invalid(format!(
                "inertia_k (Eq. 13) must be finite and > 0, got {}",
                self.inertia_k
            )));
        }
        if !(self.projective_spacing.is_finite()
            && self.projective_spacing >= 0.5
            && self.projective_spacing <= 64.0)
        {
            return Err(Error::invalid(format!(
                "projective_spacing must be in [0.5, 64] pixels, got {}",
                self.projective_spacing
            )));
        }
        Ok(())
    }
}

impl Default for SimDesc {
    fn default() -> Self {
        SimDesc {
            domain_min: [0.0; 3],
            domain_max: [1.0; 3],
            cell_size: 1.0 / 32.0,
            gravity: [0.0, -9.81, 0.0],
            worker_count: 0,
            seed: 0,
            max_water_particles: 16 << 20,
            max_substeps: 8,
            max_cfl: 2.0,
            max_dt: 0.1,
            flip_ratio: 0.95,
            transfer: Transfer::FlipPic,
            particles_per_cell: 8,
            density: 1000.0,
            pressure_tolerance: 1e-6,
            max_pressure_iterations: 1000,
            pressure_preconditioner: PressurePreconditioner::Multigrid,
            reseed: true,
            particle_separation: 0.5,
            foam: FoamParams::default(),
            water_source: WaterSource::Simulated,
        }
    }
}

/// Grid cells at most (about 4 GiB of grid and particle data at 8 particles a cell).
pub const MAX_CELLS: usize = 64 << 20;

impl SimDesc {
    /// Grid resolution the description gives (cells per axis).
    pub fn resolution(&self) -> [usize; 3] {
        [0, 1, 2].map(|a| {
            let e = (self.domain_max[a] - self.domain_min[a]) / self.cell_size;
            (e - 1e-4).ceil().max(1.0) as usize
        })
    }

    /// Checks every field; the message names the field and the accepted range.
    pub fn validate(&self) -> Result<()> {
        check_finite("domain_min", &self.domain_min)?;
        check_finite("domain_max", &self.domain_max)?;
        check_finite("gravity", &self.gravity)?;
        let pos = |name: &str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(format!(
                    "{name} must be finite and > 0, got {v}"
                )))
            }
        };
        pos("cell_size (m)", self.cell_size)?;
        pos("max_cfl", self.max_cfl)?;
        pos("max_dt (s)", self.max_dt)?;
        pos("density (kg/m^3)", self.density)?;
        for a in 0..3 {
            if self.domain_max[a] <= self.domain_min[a] {
                return Err(Error::invalid(format!(
                    "domain_max[{a}] = {} must be greater than domain_min[{a}] = {}",
                    self.domain_max[a], self.domain_min[a]
                )));
            }
        }
        let n = self.resolution();
        if n.iter().any(|&v| v < 2) {
            return Err(Error::invalid(format!(
                "the grid must be at least 2 cells along each axis, got {n:?}: make cell_size smaller or the domain larger"
            )));
        }
        // Saturating: three axes of up to usize::MAX cells (an infinite extent / cell_size) would
        // overflow even u128 (found by tests/fuzz_capi.rs).
        let cells = n.iter().fold(1u128, |c, &v| c.saturating_mul(v as u128));
        if cells > MAX_CELLS as u128 {
            return Err(Error::new(
                crate::ErrorKind::CapacityExceeded,
                format!(
                    "the grid would have {cells} cells ({n:?}), more than the {MAX_CELLS} allowed: make cell_size larger"
                ),
            ));
        }
        if !(0.0..=1.0).contains(&self.flip_ratio) {
            return Err(Error::invalid(format!(
                "flip_ratio must be in [0, 1], got {}",
                self.flip_ratio
            )));
        }
        if !(self.pressure_tolerance > 0.0 && self.pressure_tolerance < 1.0) {
            return Err(Error::invalid(format!(
                "pressure_tolerance must be in (0, 1), got {}",
                self.pressure_tolerance
            )));
        }
        if !(0.0..=1.0).contains(&self.particle_separation) {
            return Err(Error::invalid(format!(
                "particle_separation must be in [0, 1], got {}",
                self.particle_separation
            )));
        }
        self.foam.validate()?;
        if self.max_substeps == 0 || self.max_substeps > 1000 {
            return Err(Error::invalid(format!(
                "max_substeps must be in 1..=1000, got {}",
                self.max_substeps
            )));
        }
        if self.max_pressure_iterations == 0 {
            return Err(Error::invalid("max_pressure_iterations must be at least 1"));
        }
        if self.particles_per_cell == 0 || self.particles_per_cell > 64 {
            return Err(Error::invalid(format!(
                "particles_per_cell must be in 1..=64, got {}",
                self.particles_per_cell
            )));
        }
        Ok(())
    }
}
