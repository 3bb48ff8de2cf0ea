//! Cameras: descs, look-at, projecting and unprojecting points, the camera the foam is found from.

use super::enums::*;
use super::status::*;
use super::versioned::{init_versioned, read_versioned, versioned, write_versioned, Versioned};
use super::{finish, guard, layout, req_mut, vec3, with_sim_mut, SpumeSim};
use crate::math::camera::{look_at, Camera, CameraDesc, ClipDepth};
use crate::math::Vec3;

/// A camera: the host's own view and projection matrices. Fill with SPUME_CAMERA_DESC_INIT (a
/// perspective camera at the origin looking down -z) or spume_camera_look_at.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct SpumeCameraDesc {
    /// sizeof(SpumeCameraDesc) as the caller compiled it.
    pub struct_size: usize,
    /// SPUME_MATRIX_LAYOUT_DEFAULT or SPUME_MATRIX_LAYOUT_TRANSPOSED, for both matrices.
    pub matrix_layout: u32,
    /// SPUME_CLIP_DEPTH_*: the depth range the projection produces.
    pub clip_depth: u32,
    /// SPUME_CAMERA_NDC_Y_DOWN or 0.
    pub flags: u32,
    /// View from world.
    pub view: [f32; 16],
    /// Clip from view.
    pub projection: [f32; 16],
    /// Viewport in pixels.
    pub viewport_width: u32,
    /// Viewport height in pixels.
    pub viewport_height: u32,
}

versioned!(SpumeCameraDesc, default_camera_desc();
    struct_size, matrix_layout, clip_depth, flags, view, projection, viewport_width, viewport_height);

fn default_camera_desc() -> SpumeCameraDesc {
    let d = look_at(
        Vec3::zeros(),
        -Vec3::z(),
        Vec3::y(),
        std::f32::consts::FRAC_PI_3,
        0.1,
        100.0,
        [800, 600],
    )
    .expect("valid default camera");
    SpumeCameraDesc {
        struct_size: std::mem::size_of::<SpumeCameraDesc>(),
        matrix_layout: SPUME_MATRIX_LAYOUT_DEFAULT,
        clip_depth: SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE,
        flags: 0,
        view: d.view,
        projection: d.projection,
        viewport_width: 800,
        viewport_height: 600,
    }
}

fn camera_from_c(p: *const SpumeCameraDesc) -> Call<Camera> {
    let c = read_versioned(p, "camera")?;
    let clip_depth = match c.clip_depth {
        SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE => ClipDepth::NegOneToOne,
        SPUME_CLIP_DEPTH_ZERO_TO_ONE => ClipDepth::ZeroToOne,
        SPUME_CLIP_DEPTH_ONE_TO_ZERO => ClipDepth::OneToZero,
        v => {
            return Err(fail(
                SPUME_ERR_INVALID_ARGUMENT,
                format!("clip_depth {v} is not a SPUME_CLIP_DEPTH_* value"),
            ))
        }
    };
    if c.flags & !SPUME_CAMERA_NDC_Y_DOWN != 0 {
        return Err(fail(
            SPUME_ERR_INVALID_ARGUMENT,
            format!(
                "camera flags {:#x} has unknown bits (only SPUME_CAMERA_NDC_Y_DOWN is defined)",
                c.flags
            ),
        ));
    }
    Ok(Camera::new(CameraDesc {
        view: c.view,
        projection: c.projection,
        layout: layout(c.matrix_layout)?,
        clip_depth,
        ndc_y_down: c.flags & SPUME_CAMERA_NDC_Y_DOWN != 0,
        viewport: [c.viewport_width, c.viewport_height],
    })?)
}

/// Fills a camera desc with defaults: OpenGL conventions, at the origin looking down -z, 60 degree
/// vertical field of view, near 0.1 m, far 100 m, 800 x 600. Use SPUME_CAMERA_DESC_INIT(&camera).
#[no_mangle]
pub unsafe extern "C" fn spume_camera_desc_init(
    camera: *mut SpumeCameraDesc,
    abi_version: u32,
    desc_size: usize,
) -> SpumeStatus {
    guard(|| init_versioned(camera, abi_version, desc_size, "camera"))
}

/// Fills the matrices of an initialised camera desc for a perspective camera at eye looking at
/// target (OpenGL conventions, default layout); fov_y in radians; near and far in metres.
#[no_mangle]
pub unsafe extern "C" fn spume_camera_look_at(
    camera: *mut SpumeCameraDesc,
    eye: *const f32,
    target: *const f32,
    up: *const f32,
    fov_y: f32,
    near_plane: f32,
    far_plane: f32,
    viewport_width: u32,
    viewport_height: u32,
) -> SpumeStatus {
    guard(|| {
        let c = read_versioned(camera as *const SpumeCameraDesc, "camera")?;
        let d = look_at(
            vec3(eye, "eye")?,
            vec3(target, "target")?,
            vec3(up, "up")?,
            fov_y,
            near_plane,
            far_plane,
            [viewport_width, viewport_height],
        )?;
        let v = SpumeCameraDesc {
            struct_size: c.struct_size,
            matrix_layout: SPUME_MATRIX_LAYOUT_DEFAULT,
            clip_depth: SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE,
            flags: 0,
            view: d.view,
            projection: d.projection,
            viewport_width,
            viewport_height,
        };
        write_versioned(camera, &v, "camera")
    })
}

/// Sets the camera the foam is found from (call whenever it moves). The desc is copied.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_set_projection_matrix(
    sim: *mut SpumeSim,
    camera: *const SpumeCameraDesc,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let cam = camera_from_c(camera)?;
        s.sim.set_camera(cam);
        Ok(())
    });
    finish(sim, r)
}

/// Projects a world point to (pixel x, pixel y with y = 0 at the top row, view-space distance along
/// the view direction). SPUME_ERR_INVALID_ARGUMENT for a point behind a perspective camera.
#[no_mangle]
pub unsafe extern "C" fn spume_camera_project(
    camera: *const SpumeCameraDesc,
    world: *const f32,
    out_screen: *mut f32,
) -> SpumeStatus {
    guard(|| {
        let cam = camera_from_c(camera)?;
        let x = vec3(world, "world")?;
        let out = req_mut(out_screen as *mut [f32; 3], "out_screen")?;
        let s = cam
            .project(&x)
            .ok_or_else(|| fail(SPUME_ERR_INVALID_ARGUMENT, "the point is behind the camera"))?;
        *out = s.into();
        Ok(())
    })
}

/// Inverse of spume_camera_project: the world point at (pixel x, pixel y from the top, depth).
#[no_mangle]
pub unsafe extern "C" fn spume_camera_unproject(
    camera: *const SpumeCameraDesc,
    screen: *const f32,
    out_world: *mut f32,
) -> SpumeStatus {
    guard(|| {
        let cam = camera_from_c(camera)?;
        let s = vec3(screen, "screen")?;
        let out = req_mut(out_world as *mut [f32; 3], "out_world")?;
        *out = cam.unproject(&s).into();
        Ok(())
    })
}
