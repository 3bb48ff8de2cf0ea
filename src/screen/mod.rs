//! Screen space (the paper's Sec. 3.1): water projected with the host's camera into a depth map Z and
//! an acceleration map D (Eq. 1-5), curvature F of the depth map by curvature flow (Eq. 9), candidate
//! regions C and C* (Eq. 6, 10), and their triangulation by marching squares.

pub mod candidates;
pub mod curvature;
pub mod maps;

/// Which map a debugging view shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapKind {
    /// Z: distance along the view direction to the nearest water surface (m); +inf where none.
    Depth,
    /// D: acceleration |v(t+dt) - v(t)| / dt of the nearest water (m/s^2).
    Acceleration,
    /// F: mean curvature of the depth surface after curvature flow (1/m).
    Curvature,
    /// 0 outside, 1 in C (fast flow), 2 in C* (fast and sharply curved: wave crests).
    Candidates,
}

/// Settings of the screen stage (SI; see the README for how gamma and beta are scaled).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenParams {
    /// Projective spacing h: pixels per map node.
    pub spacing: f32,
    /// Acceleration threshold of Eq. 6 (the paper's units, scaled by `ACCEL_UNIT`).
    pub gamma: f32,
    /// Curvature threshold of Eq. 10 (the paper's units, scaled by the reference length).
    pub beta: f32,
    /// Curvature flow iterations (Eq. 9).
    pub curvature_iterations: u32,
    /// Reference length that makes curvature dimensionless (m): f = H * length.
    pub curvature_length: f32,
    /// Splat radius of a water particle (m).
    pub radius: f32,
}

/// gamma is compared with D / ACCEL_UNIT: the paper's gamma = 1e-4 then means 0.5 g (4.9 m/s^2),
/// which still water never reaches and falling, impacting or breaking water always does.
pub const ACCEL_UNIT: f32 = 5000.0 * 9.81;

/// The maps of one step; nodes are at pixels (i h, j h), row j = 0 at the top.
#[derive(Clone, Debug, Default)]
pub struct ScreenMaps {
    pub nx: usize,
    pub ny: usize,
    pub spacing: f32,
    pub depth: Vec<f32>,
    pub accel: Vec<f32>,
    /// Water particle nearest the camera at each node (u32::MAX = none).
    pub owner: Vec<u32>,
    pub curvature: Vec<f32>,
    pub candidates: Vec<u8>,
}

impl ScreenMaps {
    /// A map as floats for viewing (candidates as 0, 1, 2).
    pub fn view(&self, kind: MapKind) -> Vec<f32> {
        match kind {
            MapKind::Depth => self.depth.clone(),
            MapKind::Acceleration => self.accel.clone(),
            MapKind::Curvature => self.curvature.clone(),
            MapKind::Candidates => self.candidates.iter().map(|&c| c as f32).collect(),
        }
    }

    #[inline]
    pub fn index(&self, i: usize, j: usize) -> usize {
        i + self.nx * j
    }
}
