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
use crate::par::Exec;
use crate::screen::candidates::ScreenTriangle;
use crate::screen::ScreenMaps;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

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

/// One candidate triangle in 3D and the births it asks for.
struct Tri {
    w: [Vec3; 3],
    n: u64,
    crest: bool,
}

/// Triangles per task of the parallel form.
const TRIS_PER_TASK: usize = 1024;

#[allow(clippy::too_many_arguments)]
pub fn spawn(
    exec: &Exec,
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
    let misses = (room as u64).saturating_add(tris.len() as u64);
    // Eq. 7-8 and the Weber number: the triangle in 3D and its births.
    let prepare = |ti: usize, t: &ScreenTriangle| -> Option<Tri> {
        let w =
            t.v.map(|q| cam.unproject(&Vec3::new(q[0] * h, q[1] * h, q[2])));
        let area = 0.5 * (w[1] - w[0]).cross(&(w[2] - w[0])).norm();
        if !(area > 0.0 && area.is_finite()) {
            return None;
        }
        let c = (w[0] + w[1] + w[2]) / 3.0;
        let u = frame.velocity_field.sample(&c);
        let we = RHO * u.norm_squared() * l / SIGMA;
        let expect =
            potential(we, p.weber_min, p.weber_max) * area * p.spawn_rate * per_volume * dt;
        let whole = expect.floor();
        let h0 = hash4(seed, STREAM, step, ti as u64);
        let n = (whole as u64).saturating_add(u64::from(unit(h0) < expect - whole));
        Some(Tri {
            w,
            n,
            crest: t.crest,
        })
    };
    // Birth `s` of triangle `ti`, None when it lands out of view.
    let draw = |ti: usize, s: u64, t: &Tri| -> Option<Birth> {
        let hs = hash4(seed, STREAM + 1, step, ((ti as u64) << 20) | s);
        let [r1, r2, r3] = unit3(hs);
        let a = r1.sqrt();
        let w = &t.w;
        let mut x = w[0] * (1.0 - a) + w[1] * (a * (1.0 - r2)) + w[2] * (a * r2);
        let ray = if cam.is_perspective() {
            (x - eye).normalize()
        } else {
            fwd
        };
        x += ray * ((2.0 * r3 - 1.0) * r);
        cam.sees(&x).then(|| Birth {
            x,
            v: frame.velocity_field.sample(&x),
            label: if t.crest { WAVE } else { SURFACE },
        })
    };
    // Over the workers, the triangles in tasks: the same births in the same order as one pass
    // when neither the budget nor the misses' bound binds (fewer than `room` births, at most
    // `misses` misses, counted across the tasks). A task that reaches either stops them all, and
    // the serial pass below says which births are made.
    if exec.threads() > 1 && room > 0 && tris.len() > TRIS_PER_TASK {
        let (born, missed) = (AtomicUsize::new(0), AtomicU64::new(0));
        let stop = AtomicBool::new(false);
        let parts = exec.map_ranges(tris.len(), TRIS_PER_TASK, |range| {
            let mut out = Vec::new();
            for ti in range {
                let Some(t) = prepare(ti, &tris[ti]) else {
                    continue;
                };
                for s in 0..t.n {
                    if stop.load(Ordering::Relaxed) {
                        return None;
                    }
                    let bound = match draw(ti, s, &t) {
                        Some(b) => {
                            out.push(b);
                            born.fetch_add(1, Ordering::Relaxed) + 1 >= room
                        }
                        None => missed.fetch_add(1, Ordering::Relaxed) + 1 > misses,
                    };
                    if bound {
                        stop.store(true, Ordering::Relaxed);
                        return None;
                    }
                }
            }
            Some(out)
        });
        if let Some(parts) = parts.into_iter().collect::<Option<Vec<_>>>() {
            return (parts.concat(), 0);
        }
    }
    let mut out = Vec::new();
    let mut over = 0u64;
    let mut misses_left = misses;
    'tris: for (ti, t) in tris.iter().enumerate() {
        let Some(t) = prepare(ti, t) else {
            continue;
        };
        for s in 0..t.n {
            if out.len() >= room {
                over = over.saturating_add(t.n - s);
                break;
            }
            match draw(ti, s, &t) {
                Some(b) => out.push(b),
                None => {
                    if misses_left == 0 {
                        break 'tris;
                    }
                    misses_left -= 1;
                }
            }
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
            let out = spawn(
                &Exec::new(1).unwrap(),
                &frame(),
                &ortho(64),
                &m,
                &tris,
                &p,
                0,
                0,
                0.01,
            );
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

    /// Over two and three workers the triangles give the births of one pass, in its order, and
    /// the same count refused: with room to spare, with the budget binding, at the budget's edge
    /// (room for one more birth than are asked for, and for exactly as many), and with every draw
    /// out of view (the misses' bound binding).
    #[test]
    fn two_workers_spawn_what_one_does() {
        let mut tris = Vec::new();
        for i in 0..3000u32 {
            let (x, y) = ((i * 37 % 61) as f32, (i * 53 % 59) as f32);
            // Every fifth triangle reaches past the view's edge.
            let d = if i % 5 == 0 { 40.0 } else { 2.5 };
            tris.push(ScreenTriangle {
                v: [[x, y, 1.0], [x + d, y, 1.0], [x, y + d, 1.0]],
                crest: i % 3 == 0,
            });
        }
        // Inside the view: no draw misses.
        let inside: Vec<ScreenTriangle> = (0..3000u32)
            .map(|i| {
                let (x, y) = (4.0 + (i * 37 % 53) as f32, 4.0 + (i * 53 % 51) as f32);
                ScreenTriangle {
                    v: [[x, y, 1.0], [x + 2.0, y, 1.0], [x, y + 2.0, 1.0]],
                    crest: i % 3 == 0,
                }
            })
            .collect();
        let far: Vec<ScreenTriangle> = (0..3000)
            .map(|i| ScreenTriangle {
                v: [[1e4 + i as f32, 0.0, 1.0], [2e4, 0.0, 1.0], [1e4, 1e4, 1.0]],
                crest: false,
            })
            .collect();
        let m = ScreenMaps {
            spacing: 1.0,
            ..Default::default()
        };
        let key = |b: &Birth| (b.x.map(f32::to_bits), b.v.map(f32::to_bits), b.label);
        let run = |workers, tris: &[ScreenTriangle], room: usize| {
            let p = FoamParams {
                max_foam_particles: room as u32,
                ..Default::default()
            };
            let e = Exec::new(workers).unwrap();
            let (born, over) = spawn(&e, &frame(), &ortho(64), &m, tris, &p, 3, 7, 0.01);
            (born.iter().map(key).collect::<Vec<_>>(), over)
        };
        for (name, tris, room) in [
            ("room to spare", &tris, 10_000_000usize),
            ("budget binding", &inside, 500),
            ("out of view", &far, 10),
        ] {
            let one = run(1, tris, room);
            if name != "out of view" {
                assert!(
                    one.0.len() > 1000.min(room - 1),
                    "{name}: {} births",
                    one.0.len()
                );
            }
            if name == "budget binding" {
                assert!(one.1 > 0, "the budget did not bind");
            }
            assert_eq!(one, run(2, tris, room), "{name}");
            assert_eq!(one, run(3, tris, room), "{name}");
        }
        // At the budget's edge: `asked` births with room to spare, then room for asked + 1 (the
        // tasks' pass stands) and for exactly asked (the serial pass decides).
        let asked = run(1, &inside, 10_000_000).0.len();
        for room in [asked + 1, asked] {
            let one = run(1, &inside, room);
            assert_eq!((one.0.len(), one.1), (asked, 0), "room {room}");
            assert_eq!(one, run(2, &inside, room), "room {room}");
        }
    }
}
