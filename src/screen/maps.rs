//! Eq. 1-5: water particles projected to screen (perspective division on x and y only), splatted as
//! spheres of projected radius r_p (Eq. 3, the r_x form) into the depth map Z with a depth test, the
//! acceleration map D taking the nearest surface's value (Eq. 4's argmin). Written per tile of the map
//! over the particles that reach it, in particle order: deterministic for any worker count.

use super::ScreenMaps;
use crate::frame::WaterFrame;
use crate::math::camera::Camera;
use crate::math::Vec3;
use crate::par::Exec;

const TILE: usize = 32;

/// Projected particle: (x_p, y_p) in map nodes, z_p (m), r_p in nodes.
#[derive(Clone, Copy)]
struct Proj {
    x: f32,
    y: f32,
    z: f32,
    r: f32,
}

/// One chunk of the particles: those that reach the maps and their (particle, tile) pairs.
struct Seen {
    /// Particle indices, in order.
    index: Vec<u32>,
    proj: Vec<Proj>,
    /// Pairs of tile t: `items[local[t]..local[t + 1]]`, positions in `index` and `proj`.
    local: Vec<u32>,
    items: Vec<u32>,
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
    let xs = frame.positions;
    // Particles deep inside the water cannot be the nearest surface: skip them when the water
    // says which are near the surface.
    let hint = frame.near_surface;
    let use_hint = hint.len() == xs.len();
    let project = |i: usize| -> Option<Proj> {
        if use_hint && !hint[i] {
            return None;
        }
        let x = &xs[i];
        let sc = cam.project(x)?;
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
            return None;
        }
        Some(Proj {
            x: gx,
            y: gy,
            z: sc.z,
            r: rp.max(0.5),
        })
    };
    // Bin (particle, tile) pairs by tile, a chunk of particles at a time: each chunk keeps the
    // particles that reach the maps (index and projection, in index order) and its pairs sorted
    // by tile, `items[local[t]..local[t + 1]]` (positions in its lists). A tile's list is then its
    // pieces in chunk order, so in particle order.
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
    let chunks: Vec<Seen> = exec.map_ranges(frame.len(), BIN, |r| {
        let (mut index, mut proj) = (Vec::new(), Vec::new());
        let mut local = vec![0u32; nt + 1];
        for i in r {
            if let Some(q) = project(i) {
                let (a, b, c, d) = tile_range(&q);
                for tj in c..=d {
                    for ti in a..=b {
                        local[ti + tx * tj + 1] += 1;
                    }
                }
                index.push(i as u32);
                proj.push(q);
            }
        }
        for t in 0..nt {
            local[t + 1] += local[t];
        }
        let mut off = local.clone();
        let mut items = vec![0u32; local[nt] as usize];
        for (k, q) in proj.iter().enumerate() {
            let (a, b, c, d) = tile_range(q);
            for tj in c..=d {
                for ti in a..=b {
                    let t = ti + tx * tj;
                    items[off[t] as usize] = k as u32;
                    off[t] += 1;
                }
            }
        }
        Seen {
            index,
            proj,
            local,
            items,
        }
    });
    let acc = frame.accelerations;
    // A tile costs about its items: the water is often in a few of them.
    let cost: Vec<u64> = (0..nt)
        .map(|t| {
            chunks
                .iter()
                .map(|c| (c.local[t + 1] - c.local[t]) as u64)
                .sum()
        })
        .collect();
    let tiles: Vec<(Vec<f32>, Vec<f32>, Vec<u32>)> = exec.map_tasks_by_cost(&cost, |t| {
        let (ti, tj) = (t % tx, t / tx);
        let (i0, j0) = (ti * TILE, tj * TILE);
        let (w_t, h_t) = (TILE.min(nx - i0), TILE.min(ny - j0));
        let mut z = vec![f32::INFINITY; w_t * h_t];
        let mut d = vec![0.0f32; w_t * h_t];
        let mut own = vec![u32::MAX; w_t * h_t];
        let items = chunks.iter().flat_map(|c| {
            c.items[c.local[t] as usize..c.local[t + 1] as usize]
                .iter()
                .map(|&k| (c.index[k as usize], c.proj[k as usize]))
        });
        for (pi, q) in items {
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
    // The tiles into the maps, a band of tile rows (contiguous in the maps) at a time; every
    // node is in one tile, so the fill values are all overwritten.
    let nodes = nx * ny;
    let mut depth = exec.collect_vec(nodes, |_| f32::INFINITY);
    let mut accel = exec.collect_vec(nodes, |_| 0.0f32);
    let mut owner = exec.collect_vec(nodes, |_| u32::MAX);
    let band = TILE * nx;
    exec.chunks_mut3(&mut depth, &mut accel, &mut owner, band, |s, zc, dc, oc| {
        let tj = s / band;
        for ti in 0..tx {
            let (z, d, own) = &tiles[ti + tx * tj];
            let i0 = ti * TILE;
            let w_t = TILE.min(nx - i0);
            for r in 0..z.len() / w_t {
                let (g, l) = (i0 + nx * r, r * w_t);
                zc[g..g + w_t].copy_from_slice(&z[l..l + w_t]);
                dc[g..g + w_t].copy_from_slice(&d[l..l + w_t]);
                oc[g..g + w_t].copy_from_slice(&own[l..l + w_t]);
            }
        }
    });
    ScreenMaps {
        nx,
        ny,
        spacing,
        depth,
        accel,
        owner,
        curvature: exec.collect_vec(nodes, |_| 0.0),
        candidates: exec.collect_vec(nodes, |_| 0),
    }
}
