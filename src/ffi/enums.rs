//! The values of the enum-like u32 fields and arguments. All in one file: cbindgen writes
//! constants in the order it reads them, and the header lists them in this order.

/// Matrix layout: translation at elements 12..14 (OpenGL, glm, Unity, Unreal, DirectXMath, Houdini, nalgebra).
pub const SPUME_MATRIX_LAYOUT_DEFAULT: u32 = 0;
/// Matrix layout: translation at elements 3, 7, 11 (numpy C order, Blender mathutils flattened).
pub const SPUME_MATRIX_LAYOUT_TRANSPOSED: u32 = 1;
/// Clip depth -1..1 (OpenGL).
pub const SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE: u32 = 0;
/// Clip depth 0..1 (Direct3D, Vulkan, Metal).
pub const SPUME_CLIP_DEPTH_ZERO_TO_ONE: u32 = 1;
/// Clip depth 1..0, reversed Z (Unreal).
pub const SPUME_CLIP_DEPTH_ONE_TO_ZERO: u32 = 2;
/// Camera flag: NDC y points down (Vulkan).
pub const SPUME_CAMERA_NDC_Y_DOWN: u32 = 1;

/// Velocity transfer: FLIP/PIC blend (flip_ratio).
pub const SPUME_TRANSFER_FLIP_PIC: u32 = 0;
/// Velocity transfer: APIC.
pub const SPUME_TRANSFER_APIC: u32 = 1;

/// Water source: spume's own FLIP (default).
pub const SPUME_WATER_SOURCE_SIMULATED: u32 = 0;
/// Water source: the host's particles, handed over with spume_sim_set_water_particles before
/// each step; no FLIP runs and the scene calls are refused.
pub const SPUME_WATER_SOURCE_HOST: u32 = 1;

/// Pressure preconditioner: one multigrid V-cycle (McAdams et al. 2010; default).
pub const SPUME_PRESSURE_PRECONDITIONER_MULTIGRID: u32 = 0;
/// Pressure preconditioner: MIC(0), incomplete Cholesky (sequential).
pub const SPUME_PRESSURE_PRECONDITIONER_MIC0: u32 = 1;

/// Emitter shape: box with half_extents.
pub const SPUME_EMITTER_SHAPE_BOX: u32 = 0;
/// Emitter shape: sphere with radius.
pub const SPUME_EMITTER_SHAPE_SPHERE: u32 = 1;
/// Emitter shape: cylinder along local y with radius and half_height.
pub const SPUME_EMITTER_SHAPE_CYLINDER: u32 = 2;

/// Force field: vortex / tornado about an axis.
pub const SPUME_FORCE_FIELD_VORTEX: u32 = 0;
/// Force field: point attractor (negative strength repels).
pub const SPUME_FORCE_FIELD_ATTRACTOR: u32 = 1;

/// Foam kind: spray (fewer than 4 water neighbours within 2 particle radii), ballistic.
pub const SPUME_FOAM_KIND_SPRAY: u32 = 0;
/// Foam kind: wave-crest foam (born in C*), carried by the water.
pub const SPUME_FOAM_KIND_WAVE: u32 = 1;
/// Foam kind: surface foam, carried by the water, held together.
pub const SPUME_FOAM_KIND_SURFACE: u32 = 2;
/// Foam kind: bubble (more than 13 water neighbours within 2 particle radii), buoyant.
pub const SPUME_FOAM_KIND_BUBBLE: u32 = 3;

/// Log level: an error (also returned as a status).
pub const SPUME_LOG_ERROR: u32 = 1;
/// Log level: a warning (the call succeeded, but look).
pub const SPUME_LOG_WARNING: u32 = 2;

/// Screen map kinds for spume_sim_get_screen_map.
pub const SPUME_SCREEN_MAP_DEPTH: u32 = 0;
/// Acceleration map D (m/s^2).
pub const SPUME_SCREEN_MAP_ACCELERATION: u32 = 1;
/// Curvature map F (1/m, positive at crests).
pub const SPUME_SCREEN_MAP_CURVATURE: u32 = 2;
/// Candidates: 0 none, 1 in C, 2 in C*.
pub const SPUME_SCREEN_MAP_CANDIDATES: u32 = 3;
