//! Spawning (Sec. 3.1.2): candidate triangles unprojected to 3D (Eq. 7-8), foam per triangle from the
//! Weber number We = rho |u|^2 l / sigma of the water there (l `weber_length`, else the cell size), clamped as Ihmsen et al. (2012) clamp
//! their potentials, times the water particles of a surface layer under the triangle (area times
//! `spawn_rate` dt over one particle's volume) and dt: foam per water particle, so the foam / water
//! ratio does not depend on the grid resolution (Table 2 counts foam against water). Positions
//! uniform in the triangle, jittered along the view ray by at most the water particle radius.
//! Counter-based random numbers. At most `max_foam_particles` births a step (the whole budget: at
//! the budget births replace the particles nearest their end, `dissolve::make_room`): the rest are
//! counted, not made. Draws that land out of view are dropped; after the budget plus one per triangle
//! of them the step spawns no more: a degenerate camera (a triangle unprojected to 1e17 m asks for
//! 1e30 births) then costs a bounded step, not an endless one.

use super::{SURFACE, WAVE};
use crate::desc::FoamParams;
use crate::frame::WaterFrame;
use crate::math::camera::Camera;
use crate::math::rng::{hash4, unit, unit3};
use crate::math::Vec3;
use crate::screen::candidates::ScreenTriangle;
use crate::screen::ScreenMaps;

/// Water density (kg/m^3) and surface tension of water against air (N/m) for the Weber number.
pub const RHO: f32 = 1000.0;
pub const SIGMA: f32 = 0.0728;
const STREAM: u64 = 11;

/// A foam particle to be born.
#[derive(Clone, Copy, Debug)]
pub struct Birth {
    pub x: Vec3,
    pub v: Vec3,
    pub label: u32,
}

/// Ihmsen's clamp: (min(We, max) - min(We, min)) / (max - min), in [0, 1].
#[inline]
pub fn potential(we: f32, we_min: f32, we_max: f32) -> f32 {
    ((we.min(we_max) - we.min(we_min)) / (we_max - we_min).max(1e-30)).clamp(0.0, 1.0)
}

#[allow(clippy::too_many_arguments)]
pub fn spawn(
    frame: &WaterFrame,
    cam: &Camera,
    m: &ScreenMaps,
    tris: &[ScreenTriangle],
    p: &FoamParams,
    seed: u64,
    step: u64,
    dt: f32,
) -> (Vec<Birth>, u64) {
    let room = p.max_foam_particles as usize;
    let h = m.spacing;
    let l = if p.weber_length > 0.0 {
        p.weber_length
    } else {
        frame.cell_size
    };
    let r = frame.particle_radius;
    let eye = cam.eye();
    let fwd = cam.forward_world();
    let per_volume = 1.0 / frame.particle_volume();
    let mut out = Vec::new();
    let mut over = 0u64;
    let mut misses_left = (room as u64).saturating_add(tris.len() as u64);
    'tris: for (ti, t) in tris.iter().enumerate() {
        let w =
            t.v.map(|q| cam.unproject(&Vec3::new(q[0] * h, q[1] * h, q[2])));
        let area = 0.5 * (w[1] - w[0]).cross(&(w[2] - w[0])).norm();
        if !(area > 0.0 && area.is_finite()) {
            continue;
        }
        let c = (w[0] + w[1] + w[2]) / 3.0;
        let u = frame.velocity_field.sample(&c);
        let we = RHO * u.norm_squared() * l / SIGMA;
        let expect =
            potential(we, p.weber_min, p.weber_max) * area * p.spawn_rate * per_volume * dt;
        let whole = expect.floor();
        let h0 = hash4(seed, STREAM, step, ti as u64);
        let n = (whole as u64).saturating_add(u64::from(unit(h0) < expect - whole));
        for s in 0..n {
            if out.len() >= room {
                over = over.saturating_add(n - s);
                break;
            }
            let hs = hash4(seed, STREAM + 1, step, ((ti as u64) << 20) | s);
            let [r1, r2, r3] = unit3(hs);
            let a = r1.sqrt();
            let mut x = w[0] * (1.0 - a) + w[1] * (a * (1.0 - r2)) + w[2] * (a * r2);
            let ray = if cam.is_perspective() {
                (x - eye).normalize()
            } else {
                fwd
            };
            x += ray * ((2.0 * r3 - 1.0) * r);
            if !cam.sees(&x) {
                if misses_left == 0 {
                    break 'tris;
                }
                misses_left -= 1;
                continue;
            }
            out.push(Birth {
                x,
                v: frame.velocity_field.sample(&x),
                label: if t.crest { WAVE } else { SURFACE },
            });
        }
    }
    (out, over)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foam::metrics::tests::{frame, ortho};
    use std::time::Duration;

    /// Runs `spawn` on one triangle (the 64-pixel unit-square orthographic camera, the spinning
    /// water of the metrics tests) on a thread, failing if it has not returned after 60 s.
    fn spawn_one(v: [[f32; 3]; 3], room: u32) -> (Vec<Birth>, u64) {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let m = ScreenMaps {
                spacing: 1.0,
                ..Default::default()
            };
            let tris = [ScreenTriangle { v, crest: false }];
            let p = FoamParams {
                max_foam_particles: room,
                ..Default::default()
            };
            let out = spawn(&frame(), &ortho(64), &m, &tris, &p, 0, 0, 0.01);
            tx.send(out).ok();
        });
        rx.recv_timeout(Duration::from_secs(60))
            .expect("spawn did not return within 60 s")
    }

    /// A triangle far outside the view (a degenerate camera in the fuzzer, seed
    /// 1797890756359260108) asks for more births than a u64 holds and every draw misses: the
    /// step must still end. Before the miss budget it drew for ever.
    #[test]
    fn births_out_of_view_cost_a_bounded_step() {
        let (born, over) = spawn_one([[1e9, 0.0, 1.0], [2e9, 0.0, 1.0], [1e9, 1e9, 1.0]], 1000);
        assert!(born.is_empty(), "{} births out of view", born.len());
        assert_eq!(over, 0, "misses are not births refused for the budget");
    }

    /// In view, the budget still binds as before: `room` births, the rest counted as refused.
    #[test]
    fn births_in_view_fill_the_room_and_count_the_rest() {
        let (born, over) = spawn_one([[0.0, 0.0, 1.0], [64.0, 0.0, 1.0], [0.0, 64.0, 1.0]], 100);
        assert_eq!(born.len(), 100);
        assert!(
            over > 0,
            "a half-screen triangle of fast water asks for more than 100"
        );
    }
}
