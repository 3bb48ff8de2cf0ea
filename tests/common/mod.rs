//! Scenes shared by the foam and angular tests.
#![allow(dead_code)] // each test file uses some of these

use spume::math::camera::{look_at, Camera, CameraDesc};
use spume::math::Vec3;
use spume::{SimDesc, Simulation};

/// A camera with y up, near 0.05 m, far 10 m.
pub fn camera_desc(eye: [f32; 3], target: [f32; 3], fov_y: f32, viewport: [u32; 2]) -> CameraDesc {
    look_at(
        Vec3::from(eye),
        Vec3::from(target),
        Vec3::y(),
        fov_y,
        0.05,
        10.0,
        viewport,
    )
    .unwrap()
}

pub fn camera(eye: [f32; 3], target: [f32; 3], fov_y: f32, viewport: [u32; 2]) -> Camera {
    Camera::new(camera_desc(eye, target, fov_y, viewport)).unwrap()
}

/// Looks at the middle of the 1 x 0.5 x 0.25 m box from the front (+z), a little above.
pub fn front_camera() -> CameraDesc {
    camera_desc([0.5, 0.45, 1.6], [0.5, 0.15, 0.125], 0.8, [400, 300])
}

/// The 1 x 0.5 x 0.25 m box with `workers` threads and cells of `dx`.
pub fn desc(workers: u32, dx: f32) -> SimDesc {
    SimDesc {
        domain_max: [1.0, 0.5, 0.25],
        cell_size: dx,
        worker_count: workers,
        seed: 3,
        ..Default::default()
    }
}

/// A 0.3 x 0.4 m column in the box of `d`, seen by the front camera.
pub fn dam_break(d: SimDesc) -> Simulation {
    let mut sim = Simulation::new(d).unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.3, 0.4, 0.25], [0.0; 3])
        .unwrap();
    sim.set_camera(Camera::new(front_camera()).unwrap());
    sim
}
