//! Eq. 1-5: water particles projected to screen (perspective division on x and y only), splatted as
//! spheres of projected radius r_p (Eq. 3, the r_x form) into the depth map Z with a depth test, the
//! acceleration map D taking the nearest surface's value (Eq. 4's argmin). Written per tile of the map
//! over the particles that reach it, in particle order: deterministic for any worker count.

use super::ScreenMaps;
use crate::frame::WaterFrame;
use crate::math::camera::Camera;
use crate::math::Vec3;
use crate::par::{Exec, CHUNK};

const TILE: usize = 32;

/// Projected particle: (x_p, y_p) in map nodes, z_p (m), r_p in nodes; r_p = 0 when not visible.
#[derive(Clone, Copy, Default)]
struct Proj {
    x: f32,
    y: f32,
    z: f32,
    r: f32,
}

pub fn splat(
    exec: &Exec,
    frame: &WaterFrame,
    cam: &Camera,
    spacing: f32,
    radius: f32,
) -> ScreenMaps {
    let [w, h] = cam.viewport();
    let nx = (w as f32 / spacing).ceil() as usize;
    let ny = (h as f32 / spacing).ceil() as usize;
    let p = &cam.clip_from_world;
    // Eq. 3: r_x = r W |(p11, p12, p13)| / w, here with the NDC half-width (W / 2 pixels) and in nodes.
    let row0 = Vec3::new(p[(0, 0)], p[(0, 1)], p[(0, 2)]).norm();
    let mut proj = vec![Proj::default(); frame.len()];
    let xs = frame.positions;
    // Particles deep inside the water cannot be the nearest surface: skip them when the water
    // says which are near the surface.
    let hint = frame.near_surface;
    let use_hint = hint.len() == xs.len();
    exec.chunks_mut(&mut proj, CHUNK, |s, c| {
        for (o, out) in c.iter_mut().enumerate() {
            if use_hint && !hint[s + o] {
                continue;
            }
            let x = &xs[s + o];
            let Some(sc) = cam.project(x) else { continue };
            let clip_w = if cam.is_perspective() {
                cam.clip(x).w
            } else {
                1.0
            };
            let rp = radius * w as f32 * row0 / (2.0 * clip_w) / spacing;
            let (gx, gy) = (sc.x / spacing, sc.y / spacing);
            if gx + rp < 0.0
                || gy + rp < 0.0
                || gx - rp > nx as f32
                || gy - rp > ny as f32
                || sc.z <= 0.0
            {
                continue;
            }
            *out = Proj {
                x: gx,
                y: gy,
                z: sc.z,
                r: rp.max(0.5),
            };
        }
    });
    // Bin (particle, tile) pairs by tile with a parallel counting sort (few tiles, so a histogram
    // per chunk is cheap); each tile's list is in particle order.
    let tx = nx.div_ceil(TILE);
    let ty = ny.div_ceil(TILE);
    let nt = tx * ty;
    let tile_range = |q: &Proj| {
        let cl = |v: f32, n: usize| ((v.max(0.0) as usize) / TILE).min(n - 1);
        (
            cl(q.x - q.r, tx),
            cl(q.x + q.r + 1.0, tx),
            cl(q.y - q.r, ty),
            cl(q.y + q.r + 1.0, ty),
        )
    };
    const BIN: usize = 16384;
    let hist: Vec<Vec<u32>> = exec.map_ranges(proj.len(), BIN, |r| {
        let mut h = vec![0u32; nt];
        for q in &proj[r] {
            if q.r > 0.0 {
                let (a, b, c, d) = tile_range(q);
                for j in c..=d {
                    for i in a..=b {
                        h[i + tx * j] += 1;
                    }
                }
            }
        }
        h
    });
    // Offsets: tile-major, then chunk order.
    let mut start = vec![0u32; nt + 1];
    for t in 0..nt {
        start[t + 1] = start[t] + hist.iter().map(|h| h[t]).sum::<u32>();
    }
    let mut chunk_off = vec![vec![0u32; nt]; hist.len()];
    for t in 0..nt {
        let mut o = start[t];
        for (c, h) in hist.iter().enumerate() {
            chunk_off[c][t] = o;
            o += h[t];
        }
    }
    let parts: Vec<Vec<(u32, u32)>> = exec.map_ranges(proj.len(), BIN, |r| {
        let mut off = chunk_off[r.start / BIN].clone();
        let mut out = Vec::with_capacity(r.len());
        for pi in r {
            let q = &proj[pi];
            if q.r > 0.0 {
                let (a, b, c, d) = tile_range(q);
                for j in c..=d {
                    for i in a..=b {
                        let t = i + tx * j;
                        out.push((off[t], pi as u32));
                        off[t] += 1;
                    }
                }
            }
        }
        out
    });
    let mut items = vec![0u32; start[nt] as usize];
    for part in parts {
        for (slot, pi) in part {
            items[slot as usize] = pi;
        }
    }
    let acc = frame.accelerations;
    let tiles: Vec<(Vec<f32>, Vec<f32>, Vec<u32>)> = exec.map_tasks(nt, |t| {
        let (ti, tj) = (t % tx, t / tx);
        let (i0, j0) = (ti * TILE, tj * TILE);
        let (w_t, h_t) = (TILE.min(nx - i0), TILE.min(ny - j0));
        let mut z = vec![f32::INFINITY; w_t * h_t];
        let mut d = vec![0.0f32; w_t * h_t];
        let mut own = vec![u32::MAX; w_t * h_t];
        for &pi in &items[start[t] as usize..start[t + 1] as usize] {
            let q = proj[pi as usize];
            let lo_i = ((q.x - q.r).ceil().max(i0 as f32) as usize).max(i0);
            let hi_i = ((q.x + q.r).floor() as isize).min((i0 + w_t) as isize - 1);
            let lo_j = ((q.y - q.r).ceil().max(j0 as f32) as usize).max(j0);
            let hi_j = ((q.y + q.r).floor() as isize).min((j0 + h_t) as isize - 1);
            let r2 = q.r * q.r;
            let front = q.z - radius;
            for j in lo_j as isize..=hi_j {
                for i in lo_i as isize..=hi_i {
                    let (dxn, dyn_) = (i as f32 - q.x, j as f32 - q.y);
                    let s = (dxn * dxn + dyn_ * dyn_) / r2;
                    let li = (i as usize - i0) + w_t * (j as usize - j0);
                    // The sphere's nearest point (q.z - radius) cannot beat what is there: the
                    // value below is at least that (sqrt <= 1, rounding is monotone).
                    if s > 1.0 || front >= z[li] {
                        continue;
                    }
                    // Eq. 4-5: z_ij <- min(z_ij, z_p - r_z h_ij), h_ij = sqrt(1 - dist^2 / r_p^2).
                    let zz = q.z - radius * (1.0 - s).sqrt();
                    if zz < z[li] {
                        z[li] = zz;
                        d[li] = acc[pi as usize];
                        own[li] = pi;
                    }
                }
            }
        }
        (z, d, own)
    });
    let mut m = ScreenMaps {
        nx,
        ny,
        spacing,
        depth: vec![f32::INFINITY; nx * ny],
        accel: vec![0.0; nx * ny],
        owner: vec![u32::MAX; nx * ny],
        curvature: vec![0.0; nx * ny],
        candidates: vec![0; nx * ny],
    };
    for (t, (z, d, own)) in tiles.into_iter().enumerate() {
        let (ti, tj) = (t % tx, t / tx);
        let (i0, j0) = (ti * TILE, tj * TILE);
        let w_t = TILE.min(nx - i0);
        for (r, row) in z.chunks(w_t).enumerate() {
            let g = i0 + nx * (j0 + r);
            m.depth[g..g + w_t].copy_from_slice(row);
            m.accel[g..g + w_t].copy_from_slice(&d[r * w_t..(r + 1) * w_t]);
            m.owner[g..g + w_t].copy_from_slice(&own[r * w_t..(r + 1) * w_t]);
        }
    }
    m
}
