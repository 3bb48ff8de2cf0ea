//! Dam break seen by a camera: prints foam counts per step (a quick look at the foam stages).
use spume::math::camera::{look_at, Camera};
use spume::math::Vec3;
use spume::{SimDesc, Simulation};

fn main() -> Result<(), spume::Error> {
    let args: Vec<String> = std::env::args().collect();
    let steps: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100);
    let res: f32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(32.0);
    let dt: f32 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.005);
    let mut sim = Simulation::new(SimDesc {
        domain_max: [2.0, 1.0, 1.0],
        cell_size: 1.0 / res,
        ..Default::default()
    })?;
    sim.add_fluid_box([0.0, 0.0, 0.0], [0.5, 0.75, 1.0], [0.0; 3])?;
    let cam = look_at(
        Vec3::new(1.0, 1.2, 3.2),
        Vec3::new(1.0, 0.2, 0.5),
        Vec3::y(),
        0.9,
        0.1,
        20.0,
        [800, 600],
    )?;
    sim.set_camera(Camera::new(cam)?);
    for i in 0..steps {
        let s = *sim.step(dt)?;
        if i % 10 == 9 {
            let f = s.foam;
            println!("t {:.3} water {} foam {} spawned {} tris {} kinds {:?} ms maps {:.1} curv {:.1} cand {:.1} spawn {:.1} adv {:.1} diss {:.1} water {:.1}",
                s.time, s.water.particles, f.count, f.spawned, f.triangles, f.by_kind, f.timings.maps_ms, f.timings.curvature_ms, f.timings.candidates_ms, f.timings.spawn_ms, f.timings.advect_ms, f.timings.dissolve_ms, s.water.timings.total_ms);
        }
    }
    if let Some(m) = sim.screen_maps() {
        std::fs::create_dir_all("out").ok();
        for (k, n) in [
            (spume::screen::MapKind::Depth, "depth"),
            (spume::screen::MapKind::Acceleration, "acceleration"),
            (spume::screen::MapKind::Curvature, "curvature"),
            (spume::screen::MapKind::Candidates, "candidates"),
        ] {
            spume::render::write_map_png(m, k, std::path::Path::new(&format!("out/map_{n}.png")))?;
        }
    }
    Ok(())
}
