//! The host's camera: view and projection matrices in any of the usual conventions, reduced to one
//! internal form. Screen coordinates are (pixel x, pixel y with y = 0 at the top row, view-space
//! distance along the view direction). Projection divides x and y only (the paper's Eq. 2).

use super::motion::{matrix_from_slice, MatrixLayout};
use super::Vec3;
use crate::error::{Error, Result};
use nalgebra::{Matrix3, Matrix4, Vector4};

/// Range of clip-space depth the projection matrix produces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClipDepth {
    /// OpenGL: near -1, far +1.
    NegOneToOne,
    /// Direct3D, Vulkan, Metal: near 0, far 1.
    ZeroToOne,
    /// Reversed Z (Unreal): near 1, far 0.
    OneToZero,
}

/// A camera as the host gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraDesc {
    /// View from world (column-vector convention once `layout` is applied).
    pub view: [f32; 16],
    /// Clip from view.
    pub projection: [f32; 16],
    pub layout: MatrixLayout,
    pub clip_depth: ClipDepth,
    /// NDC y points down (Vulkan).
    pub ndc_y_down: bool,
    pub viewport: [u32; 2],
}

/// A validated camera, ready to project and unproject.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub desc: CameraDesc,
    /// Clip from world, P V (the paper's P in Eq. 1).
    pub clip_from_world: Matrix4<f32>,
    pub world_from_view: Matrix4<f32>,
    pub view_from_world: Matrix4<f32>,
    pub projection: Matrix4<f32>,
    perspective: bool,
    /// Depth = forward . v_view + depth_offset, forward in view space.
    forward: Vec3,
    depth_offset: f32,
    /// Rows solved by unprojection: [row0.xyz; row1.xyz; forward] in view space, inverted.
    solve: Matrix3<f32>,
    /// Depth as an affine function of world position: depth = depth_row . (x, 1).
    depth_row: Vector4<f32>,
    width: f32,
    height: f32,
}

/// Largest viewport (pixels) a camera may have: 64 M, a 8192 x 8192 frame.
pub const MAX_PIXELS: u64 = 64 << 20;

impl Camera {
    /// Validates the matrices (finite, invertible view, a usable projection) and the viewport.
    pub fn new(desc: CameraDesc) -> Result<Camera> {
        if desc
            .view
            .iter()
            .chain(desc.projection.iter())
            .any(|v| !v.is_finite())
        {
            return Err(Error::invalid("camera matrices contain NaN or infinity"));
        }
        if desc.viewport[0] == 0
            || desc.viewport[1] == 0
            || desc.viewport[0] > 65536
            || desc.viewport[1] > 65536
        {
            return Err(Error::invalid(format!(
                "camera viewport must be 1..=65536 pixels each way, got {} x {}",
                desc.viewport[0], desc.viewport[1]
            )));
        }
        if desc.viewport[0] as u64 * desc.viewport[1] as u64 > MAX_PIXELS {
            return Err(Error::invalid(format!(
                "camera viewport {} x {} has more than {MAX_PIXELS} pixels (the screen maps would not fit in memory): foam needs only the resolution you render at, often much less",
                desc.viewport[0], desc.viewport[1]
            )));
        }
        let view = matrix_from_slice(&desc.view, desc.layout);
        let proj = matrix_from_slice(&desc.projection, desc.layout);
        let world_from_view = view
            .try_inverse()
            .ok_or_else(|| Error::invalid("camera view matrix is not invertible"))?;
        let row = |r: usize| Vec3::new(proj[(r, 0)], proj[(r, 1)], proj[(r, 2)]);
        let r3 = row(3);
        let perspective = r3.norm() > 1e-12 * (proj.abs().max() + 1e-30);
        let (forward, depth_offset) = if perspective {
            // w = row3 . v + p33 is the distance along the view direction, up to the row's scale.
            let s = r3.norm();
            (r3 / s, proj[(3, 3)] / s)
        } else {
            // Orthographic: clip depth grows (or, reversed, shrinks) with the distance.
            let r2 = row(2);
            if r2.norm() < 1e-20 {
                return Err(Error::invalid(
                    "camera projection has no depth row (row 2 is zero)",
                ));
            }
            let sign = if desc.clip_depth == ClipDepth::OneToZero {
                -1.0
            } else {
                1.0
            };
            (r2.normalize() * sign, 0.0)
        };
        let m = Matrix3::from_rows(&[row(0).transpose(), row(1).transpose(), forward.transpose()]);
        let solve = m.try_inverse().ok_or_else(|| {
            Error::invalid("camera projection matrix is singular (check its layout)")
        })?;
        let fv = forward.transpose() * view.fixed_view::<3, 4>(0, 0);
        let depth_row = Vector4::new(fv[0], fv[1], fv[2], fv[3] + depth_offset);
        Ok(Camera {
            desc,
            depth_row,
            clip_from_world: proj * view,
            world_from_view,
            view_from_world: view,
            projection: proj,
            perspective,
            forward,
            depth_offset,
            solve,
            width: desc.viewport[0] as f32,
            height: desc.viewport[1] as f32,
        })
    }

    pub fn is_perspective(&self) -> bool {
        self.perspective
    }

    pub fn viewport(&self) -> [u32; 2] {
        self.desc.viewport
    }

    /// World position of the camera (origin of view space).
    pub fn eye(&self) -> Vec3 {
        let c = self.world_from_view.column(3);
        Vec3::new(c[0], c[1], c[2]) / c[3]
    }

    /// Unit world-space view direction.
    pub fn forward_world(&self) -> Vec3 {
        let f = self.world_from_view.fixed_view::<3, 3>(0, 0) * self.forward;
        f.normalize()
    }

    /// Clip coordinates of a world point (Eq. 1).
    #[inline]
    pub fn clip(&self, x: &Vec3) -> Vector4<f32> {
        self.clip_from_world * Vector4::new(x.x, x.y, x.z, 1.0)
    }

    /// (pixel x, pixel y from the top, depth along the view direction), Eq. 2 with y flipped to rows.
    /// `None` behind the camera (w <= 0) for a perspective camera.
    #[inline]
    pub fn project(&self, x: &Vec3) -> Option<Vec3> {
        self.project_w(x).map(|(s, _)| s)
    }

    /// `project` and the clip w (1 for orthographic cameras).
    #[inline]
    pub fn project_w(&self, x: &Vec3) -> Option<(Vec3, f32)> {
        let h = Vector4::new(x.x, x.y, x.z, 1.0);
        let m = &self.clip_from_world;
        let cx = m.row(0).transpose().dot(&h);
        let cy = m.row(1).transpose().dot(&h);
        let w = if self.perspective {
            m.row(3).transpose().dot(&h)
        } else {
            1.0
        };
        if w <= 0.0 {
            return None;
        }
        let (nx, ny) = (cx / w, cy / w);
        let ny = if self.desc.ndc_y_down { -ny } else { ny };
        let depth = self.depth_row.dot(&h);
        Some((
            Vec3::new(
                self.width * (0.5 + 0.5 * nx),
                self.height * (0.5 - 0.5 * ny),
                depth,
            ),
            w,
        ))
    }

    /// Inverse of `project` (Eq. 7-8): the world point at a pixel and depth.
    pub fn unproject(&self, s: &Vec3) -> Vec3 {
        let nx = 2.0 * s.x / self.width - 1.0;
        let mut ny = 1.0 - 2.0 * s.y / self.height;
        if self.desc.ndc_y_down {
            ny = -ny;
        }
        let p = &self.projection;
        let w = if self.perspective {
            s.z * self.row3_scale()
        } else {
            1.0
        };
        let rhs = Vec3::new(
            nx * w - p[(0, 3)],
            ny * w - p[(1, 3)],
            s.z - self.depth_offset,
        );
        let v = self.solve * rhs;
        let x = self.world_from_view * Vector4::new(v.x, v.y, v.z, 1.0);
        Vec3::new(x.x, x.y, x.z) / x.w
    }

    fn row3_scale(&self) -> f32 {
        let p = &self.projection;
        Vec3::new(p[(3, 0)], p[(3, 1)], p[(3, 2)]).norm()
    }

    /// Whether a world point is inside the view frustum (in the viewport, between near and far).
    pub fn sees(&self, x: &Vec3) -> bool {
        let c = self.clip(x);
        let w = if self.perspective { c.w } else { 1.0 };
        if w <= 0.0 {
            return false;
        }
        let z = c.z / w;
        let depth_ok = match self.desc.clip_depth {
            ClipDepth::NegOneToOne => (-1.0..=1.0).contains(&z),
            ClipDepth::ZeroToOne | ClipDepth::OneToZero => (0.0..=1.0).contains(&z),
        };
        depth_ok && (c.x / w).abs() <= 1.0 && (c.y / w).abs() <= 1.0
    }
}

/// OpenGL-convention matrices of a perspective camera (right-handed view looking down -z, clip
/// depth -1..1), in the default layout: the look-at convenience of the C API.
pub fn look_at(
    eye: Vec3,
    target: Vec3,
    up: Vec3,
    fov_y: f32,
    near: f32,
    far: f32,
    viewport: [u32; 2],
) -> Result<CameraDesc> {
    let vals = [
        eye.x, eye.y, eye.z, target.x, target.y, target.z, up.x, up.y, up.z, fov_y, near, far,
    ];
    if vals.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid("look-at parameters must be finite"));
    }
    let f = target - eye;
    if f.norm() < 1e-12 {
        return Err(Error::invalid("look-at eye and target must differ"));
    }
    if f.normalize().cross(&up).norm() < 1e-6 {
        return Err(Error::invalid(
            "look-at up vector must not be parallel to the view direction",
        ));
    }
    if !(fov_y > 0.0 && fov_y < std::f32::consts::PI) {
        return Err(Error::invalid(format!(
            "fov_y must be in (0, pi) radians, got {fov_y}"
        )));
    }
    // nalgebra's perspective asserts far - near > f32::EPSILON (absolute): 1e-6 m keeps clear of
    // that panic (found by tests/fuzz_capi.rs with near 1e-30, far 1e-10).
    if !(near > 0.0 && far > near && far - near > 1e-5 * far && far - near > 1e-6) {
        return Err(Error::invalid(format!(
            "need 0 < near < far (apart by more than 1e-6 m and 1e-5 of far), got near {near}, far {far}"
        )));
    }
    if viewport[0] == 0 || viewport[1] == 0 || viewport[0] > 65536 || viewport[1] > 65536 {
        return Err(Error::invalid(format!(
            "viewport must be 1..=65536 pixels each way, got {} x {}",
            viewport[0], viewport[1]
        )));
    }
    let view = Matrix4::look_at_rh(&eye.into(), &target.into(), &up);
    let aspect = viewport[0] as f32 / viewport[1] as f32;
    let proj = Matrix4::new_perspective(aspect, fov_y, near, far);
    let mut v = [0f32; 16];
    let mut p = [0f32; 16];
    v.copy_from_slice(view.as_slice());
    p.copy_from_slice(proj.as_slice());
    if v.iter().chain(&p).any(|x| !x.is_finite()) {
        return Err(Error::invalid(format!(
            "look-at gives a non-finite matrix (eye {eye:?}, target {target:?}, up {up:?}): keep \
             the points within about 1e18 m of each other"
        )));
    }
    Ok(CameraDesc {
        view: v,
        projection: p,
        layout: MatrixLayout::Default,
        clip_depth: ClipDepth::NegOneToOne,
        ndc_y_down: false,
        viewport,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_unproject_round_trip_and_depth_is_distance() {
        let d = look_at(
            Vec3::new(0.0, 1.0, 5.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::y(),
            1.0,
            0.1,
            100.0,
            [800, 600],
        )
        .unwrap();
        let cam = Camera::new(d).unwrap();
        // The target is in the middle of the screen, 5 m away.
        let s = cam.project(&Vec3::new(0.0, 1.0, 0.0)).unwrap();
        assert!((s - Vec3::new(400.0, 300.0, 5.0)).norm() < 1e-3, "{s}");
        // Up in the world is up on screen (smaller row).
        assert!(cam.project(&Vec3::new(0.0, 1.5, 0.0)).unwrap().y < 300.0);
        let p = Vec3::new(0.3, 0.7, -1.0);
        let back = cam.unproject(&cam.project(&p).unwrap());
        assert!((back - p).norm() < 1e-4, "{back}");
        assert!(cam.sees(&p));
        assert!(!cam.sees(&Vec3::new(0.0, 1.0, 10.0)));
        assert!((cam.eye() - Vec3::new(0.0, 1.0, 5.0)).norm() < 1e-5);
    }
}
