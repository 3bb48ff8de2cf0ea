//! Solids: a rotating box stirs the water past a triangle-mesh obstacle; no particle may ever end a
//! step inside a solid or outside the domain.

use spume::math::{Isometry3, UnitQuaternion, Vec3};
use spume::{SimDesc, Simulation};

/// A closed cube mesh of half-size `h` centred on `c`, outward-facing triangles.
fn cube_mesh(c: [f32; 3], h: f32) -> (Vec<[f32; 3]>, Vec<u32>) {
    let mut v = Vec::new();
    for i in 0..8 {
        v.push([
            c[0] + if i & 1 == 0 { -h } else { h },
            c[1] + if i & 2 == 0 { -h } else { h },
            c[2] + if i & 4 == 0 { -h } else { h },
        ]);
    }
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut idx = Vec::new();
    for q in quads {
        idx.extend([q[0], q[1], q[2], q[0], q[2], q[3]]);
    }
    (v, idx)
}

#[test]
fn rotating_box_and_mesh_never_hold_particles() {
    let mut sim = Simulation::new(SimDesc {
        domain_max: [0.5, 0.5, 0.5],
        cell_size: 1.0 / 32.0,
        worker_count: 2,
        ..Default::default()
    })
    .unwrap();
    // The mesh obstacle: a cube turned 30 degrees about y and x, in one corner.
    let (v, i) = cube_mesh([0.0, 0.0, 0.0], 0.05);
    let mesh = sim.add_solid_mesh(&v, &i).unwrap();
    let turn = UnitQuaternion::from_euler_angles(0.5, 0.52, 0.0);
    sim.set_solid_transform(
        mesh,
        Isometry3::from_parts(Vec3::new(0.40, 0.1, 0.1).into(), turn),
    )
    .unwrap();
    // The stirrer: a paddle through the water, turning about the vertical axis at the centre.
    let paddle = sim
        .add_solid_box([-0.1, 0.02, -0.02], [0.1, 0.35, 0.02])
        .unwrap();
    let centre = Vec3::new(0.25, 0.0, 0.25);
    sim.set_solid_transform(paddle, Isometry3::translation(centre.x, centre.y, centre.z))
        .unwrap();
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.5, 0.25, 0.5], [0.0; 3])
        .unwrap();
    let dt = 1.0 / 100.0;
    let omega = 3.0; // rad/s: paddle tips at 0.3 m/s; the paddle sweeps 1 cell clear of the mesh
    let hi = sim.domain_max();
    let mut worst_speed = 0.0f32;
    for step in 1..=1000 {
        let angle = omega * dt * step as f32;
        let rot = UnitQuaternion::from_axis_angle(&Vec3::y_axis(), angle);
        sim.set_solid_transform(paddle, Isometry3::from_parts(centre.into(), rot))
            .unwrap();
        let st = sim.step(dt).unwrap().water;
        worst_speed = worst_speed.max(st.max_speed);
        for (k, p) in sim.water().positions.iter().enumerate() {
            assert!(
                (0..3).all(|a| p[a] >= 0.0 && p[a] <= hi[a]),
                "step {step}: particle {k} at {:?} is outside the domain",
                p.as_slice()
            );
            assert!(
                !sim.inside_solid(*p),
                "step {step}: particle {k} at {:?} is inside a solid",
                p.as_slice()
            );
        }
    }
    // The paddle really stirred the water.
    assert!(worst_speed > 0.2, "max speed {worst_speed}");
}
