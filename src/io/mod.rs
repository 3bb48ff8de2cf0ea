//! File exports of the simulation state for DCC tools (Blender, Houdini).

pub mod ply;
