//! The paper's scenes (Sec. 5.2, Table 2) and the validation scenes, as scene files built in. The
//! same files are in `scenes/` to copy and edit.

use crate::error::{Error, Result};

/// A built-in scene.
pub struct Preset {
    pub name: &'static str,
    /// One line for `spume scenes`.
    pub summary: &'static str,
    pub source: &'static str,
}

macro_rules! preset {
    ($name:literal, $summary:literal) => {
        Preset {
            name: $name,
            summary: $summary,
            source: include_str!(concat!("../../scenes/", $name, ".toml")),
        }
    };
}

/// Every preset, in the order `spume scenes` lists them.
pub const LIST: &[Preset] = &[
    preset!(
        "rotating-emitter",
        "Fig. 10: a jet from an emitter circling above a still pool"
    ),
    preset!(
        "two-boxes",
        "Fig. 12: two paddles spinning in opposite senses in a shallow tank"
    ),
    preset!(
        "tornado",
        "Fig. 13: a vortex that strengthens over 3 s and lifts the water"
    ),
    preset!(
        "u-corridor",
        "Fig. 14: water round a U-shaped channel (a triangle mesh), coloured by angular speed"
    ),
    preset!(
        "dam-break",
        "Validation: a water column collapses in a tank"
    ),
    preset!(
        "still-tank",
        "Validation: water at rest stays at rest, no foam"
    ),
    preset!(
        "db128",
        "Benchmark: the DB128 dam break the peers are timed on"
    ),
    preset!(
        "realtime",
        "Game scale: a dam break hits a box, 64 x 32 x 64 cells, 131 k particles, 60 Hz steps"
    ),
];

/// Files the presets refer to (meshes), by the name they use.
pub fn asset(name: &str) -> Option<&'static str> {
    match name {
        "u_corridor.obj" => Some(include_str!("../../scenes/u_corridor.obj")),
        _ => None,
    }
}

pub fn names() -> Vec<&'static str> {
    LIST.iter().map(|p| p.name).collect()
}

pub fn find(name: &str) -> Result<&'static Preset> {
    LIST.iter().find(|p| p.name == name).ok_or_else(|| {
        Error::not_found(format!(
            "no preset `{name}`; the presets are {}",
            names().join(", ")
        ))
    })
}
