//! The scene file as written (TOML): every table refuses unknown fields, so a typo is an error.

use serde::Deserialize;
use std::collections::BTreeMap;

pub type V3 = [f32; 3];

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub name: Option<String>,
    pub description: Option<String>,
    #[serde(default)]
    pub sim: SimSpec,
    #[serde(default)]
    pub foam: FoamSpec,
    #[serde(default)]
    pub run: RunSpec,
    #[serde(default)]
    pub output: OutputSpec,
    pub camera: Option<CameraSpec>,
    #[serde(default)]
    pub water: Vec<WaterSpec>,
    #[serde(default)]
    pub solid: Vec<SolidSpec>,
    #[serde(default)]
    pub emitter: Vec<EmitterSpec>,
    #[serde(default)]
    pub force: Vec<ForceSpec>,
    #[serde(default)]
    pub kill_box: Vec<BoxSpec>,
    /// Named sizes (`preview`, `paper`, `tiny`, or your own), each overriding a few settings.
    #[serde(default)]
    pub size: BTreeMap<String, SizeSpec>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    pub domain_min: Option<V3>,
    pub domain_max: Option<V3>,
    /// Cells along the longest axis (or give `cell_size`).
    pub resolution: Option<u32>,
    pub cell_size: Option<f32>,
    pub gravity: Option<V3>,
    pub seed: Option<u64>,
    /// 0 = one per core; the command's --threads overrides it.
    pub worker_count: Option<u32>,
    pub particles_per_cell: Option<u32>,
    pub flip_ratio: Option<f32>,
    /// "flip" or "apic".
    pub transfer: Option<String>,
    pub max_substeps: Option<u32>,
    pub max_cfl: Option<f32>,
    pub max_dt: Option<f32>,
    pub reseed: Option<bool>,
    pub particle_separation: Option<f32>,
    pub max_water_particles: Option<u32>,
    pub density: Option<f32>,
    pub pressure_tolerance: Option<f32>,
    pub max_pressure_iterations: Option<u32>,
    /// "multigrid" or "mic0".
    pub pressure_preconditioner: Option<String>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct FoamSpec {
    pub max_foam_particles: Option<u32>,
    pub angular_momentum: Option<bool>,
    pub alpha: Option<f32>,
    pub beta: Option<f32>,
    pub gamma: Option<f32>,
    pub inertia_k: Option<f32>,
    pub projective_spacing: Option<f32>,
    pub curvature_iterations: Option<u32>,
    pub spawn_rate: Option<f32>,
    pub weber_min: Option<f32>,
    pub weber_max: Option<f32>,
    pub weber_length: Option<f32>,
    pub lifetime: Option<f32>,
    pub momentum_gain: Option<f32>,
    pub max_screen_density: Option<u32>,
    pub spray_drag: Option<f32>,
    pub bubble_buoyancy: Option<f32>,
    pub bubble_drag: Option<f32>,
    pub cohesion: Option<f32>,
    pub support: Option<f32>,
    pub velocity_limit: Option<f32>,
    pub compare_baseline: Option<bool>,
    pub metrics: Option<bool>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Simulation step (s); a frame takes whole steps of at most this.
    pub dt: Option<f32>,
    pub fps: Option<f32>,
    pub frames: Option<u32>,
    /// Preview colour mode: "plain", "angular" or "comparison".
    pub color: Option<String>,
}

/// What the `spume` command writes (its flags override these).
#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Output directory, relative to where the command runs. Default `out/<name>`.
    pub dir: Option<String>,
    pub png: Option<bool>,
    pub ply: Option<bool>,
    pub maps: Option<bool>,
    /// Also carry and write the foam without the angular method.
    pub compare: Option<bool>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    pub eye: Option<V3>,
    pub target: Option<V3>,
    pub up: Option<V3>,
    /// Vertical field of view (degrees).
    pub fov_y: Option<f32>,
    pub near: Option<f32>,
    pub far: Option<f32>,
    pub viewport: Option<[u32; 2]>,
    /// Or the host's matrices (16 floats each).
    pub view: Option<Vec<f32>>,
    pub projection: Option<Vec<f32>>,
    /// "default" (translation at 12..14) or "transposed".
    pub layout: Option<String>,
    /// "neg_one_to_one", "zero_to_one" or "one_to_zero".
    pub clip_depth: Option<String>,
    pub ndc_y_down: Option<bool>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct WaterSpec {
    pub min: Option<V3>,
    pub max: Option<V3>,
    pub velocity: Option<V3>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    pub min: Option<V3>,
    pub max: Option<V3>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct RotationSpec {
    pub axis: Option<V3>,
    pub degrees: Option<f32>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct SpinSpec {
    /// Point the axis goes through (default: the object's centre).
    pub pivot: Option<V3>,
    pub axis: Option<V3>,
    pub degrees_per_second: Option<f32>,
    /// Time the spin starts (s).
    pub start: Option<f32>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct KeySpec {
    pub time: Option<f32>,
    /// Translation of the object's frame at this key (m).
    pub position: Option<V3>,
    pub axis: Option<V3>,
    pub degrees: Option<f32>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct SolidSpec {
    /// "box", "sphere" or "mesh".
    #[serde(rename = "type")]
    pub kind: Option<String>,
    pub min: Option<V3>,
    pub max: Option<V3>,
    pub center: Option<V3>,
    pub radius: Option<f32>,
    /// OBJ file, relative to the scene file.
    pub path: Option<String>,
    /// Mesh placement, baked into its vertices: scale, then rotation, then position.
    pub scale: Option<f32>,
    pub rotation: Option<RotationSpec>,
    pub position: Option<V3>,
    pub spin: Option<SpinSpec>,
    pub keys: Option<Vec<KeySpec>>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct EmitterSpec {
    /// "box", "sphere" or "cylinder" (axis along local y).
    pub shape: Option<String>,
    pub center: Option<V3>,
    pub half_extents: Option<V3>,
    pub radius: Option<f32>,
    pub half_height: Option<f32>,
    pub rotation: Option<RotationSpec>,
    /// In the emitter's local frame (m/s).
    pub velocity: Option<V3>,
    /// Water volume per second (m^3/s).
    pub rate: Option<f32>,
    pub enabled: Option<bool>,
    pub spin: Option<SpinSpec>,
    pub keys: Option<Vec<KeySpec>>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct ForceSpec {
    /// "vortex" or "attractor".
    #[serde(rename = "type")]
    pub kind: Option<String>,
    pub center: Option<V3>,
    pub axis: Option<V3>,
    pub radius: Option<f32>,
    pub swirl: Option<f32>,
    pub inward: Option<f32>,
    pub lift: Option<f32>,
    pub ramp_start: Option<f32>,
    pub ramp_duration: Option<f32>,
    pub strength: Option<f32>,
}

#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub struct SizeSpec {
    pub resolution: Option<u32>,
    pub particles_per_cell: Option<u32>,
    pub viewport: Option<[u32; 2]>,
    pub frames: Option<u32>,
    pub fps: Option<f32>,
    pub dt: Option<f32>,
    pub max_foam_particles: Option<u32>,
}
