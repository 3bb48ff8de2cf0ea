//! Dissolution (Sec. 3.2.3): each particle's lifespan drains with time and is replenished by its
//! momentum (per unit mass, |v|) each step; below zero it is removed. Then the screen-density
//! reduction of Kim & Lee (2021): where a map node holds more foam than `max_screen_density`, the
//! excess (chosen by a hash of the ids) is removed.

use super::FoamSet;
use crate::desc::FoamParams;
use crate::math::camera::Camera;
use crate::math::rng::hash4;
use crate::screen::ScreenMaps;

/// Returns (removed by lifespan, removed by screen density).
pub fn dissolve(
    f: &mut FoamSet,
    cam: Option<&Camera>,
    maps: Option<&ScreenMaps>,
    p: &FoamParams,
    seed: u64,
    dt: f32,
) -> (u32, u32) {
    let cap = 2.0 * p.lifetime;
    let mut keep = vec![true; f.len()];
    let mut dissolved = 0;
    for i in 0..f.len() {
        let l = (f.life[i] - dt + p.momentum_gain * f.v[i].norm() * dt).min(cap);
        f.life[i] = l;
        if l <= 0.0 {
            keep[i] = false;
            dissolved += 1;
        }
    }
    let mut thinned = 0;
    if let (Some(cam), Some(m)) = (cam, maps) {
        if p.max_screen_density > 0 {
            let mut per_node: Vec<Vec<(u64, usize)>> = vec![Vec::new(); m.nx * m.ny];
            for i in 0..f.len() {
                if !keep[i] {
                    continue;
                }
                if let Some(s) = cam.project(&f.x[i]) {
                    let (a, b) = ((s.x / m.spacing).round(), (s.y / m.spacing).round());
                    if a >= 0.0 && b >= 0.0 && (a as usize) < m.nx && (b as usize) < m.ny {
                        per_node[a as usize + m.nx * b as usize]
                            .push((hash4(seed, 13, f.id[i], 0), i));
                    }
                }
            }
            for node in &mut per_node {
                if node.len() > p.max_screen_density as usize {
                    node.sort_unstable();
                    for &(_, i) in &node[p.max_screen_density as usize..] {
                        keep[i] = false;
                        thinned += 1;
                    }
                }
            }
        }
    }
    if dissolved + thinned > 0 {
        f.retain_mask(&keep);
    }
    (dissolved, thinned)
}
