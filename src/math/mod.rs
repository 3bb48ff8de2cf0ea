//! Small math shared by the stages: deterministic random numbers, rigid motions.

pub mod camera;
pub mod motion;
pub mod rng;

pub use nalgebra::{Isometry3, Matrix4, Point3, UnitQuaternion, Vector3};

/// Shorthand for the crate's vector type.
pub type Vec3 = Vector3<f32>;
