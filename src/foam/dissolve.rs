//! Dissolution (Sec. 3.2.3): each particle's lifespan drains with time and is replenished by its
//! momentum (per unit mass, |v|) each step; below zero it is removed. Then the screen-density
//! reduction of Kim & Lee (2021): where a map node holds more foam than `max_screen_density`, the
//! excess (chosen by a hash of the ids) is removed. At the foam budget, births take the places of
//! the particles nearest their end (`make_room`).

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

/// Makes room for `births` new particles under a budget of `max`: removes the
/// `len + births - max` particles with the least lifespan left (the oldest, by id, among equal
/// ones), as if they had dissolved a little early, so that foam keeps being born where the camera
/// sees crests once the budget is reached. Returns how many were removed.
pub fn make_room(f: &mut FoamSet, births: usize, max: usize) -> u32 {
    let over = (f.len() + births).saturating_sub(max).min(f.len());
    if over == 0 {
        return 0;
    }
    // One key per particle, (lifespan, id) in one integer: the lifespan's bits flipped so that
    // integers order as f32::total_cmp orders the floats. Ids are unique, so the `over` smallest
    // keys are one set whatever the particles' order.
    let key = |i: usize| {
        let b = f.life[i].to_bits();
        let b = if b >> 31 == 1 { !b } else { b | 1 << 31 };
        (u128::from(b) << 64) | u128::from(f.id[i])
    };
    let mut keys: Vec<u128> = (0..f.len()).map(key).collect();
    let (_, &mut last, _) = keys.select_nth_unstable(over - 1);
    let keep: Vec<bool> = (0..f.len()).map(|i| key(i) > last).collect();
    f.retain_mask(&keep);
    over as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    fn set(lives: &[f32], ids: &[u64]) -> FoamSet {
        let n = lives.len();
        FoamSet {
            x: vec![Vec3::zeros(); n],
            v: vec![Vec3::zeros(); n],
            life: lives.to_vec(),
            kind: vec![crate::foam::SURFACE; n],
            label: vec![crate::foam::SURFACE; n],
            angular_speed: vec![0.0; n],
            spin: vec![Vec3::zeros(); n],
            id: ids.to_vec(),
        }
    }

    #[test]
    fn room_is_made_from_the_particles_nearest_their_end_oldest_first() {
        let mut f = set(&[2.0, 0.5, 6.0, 0.5, 1.0], &[10, 11, 12, 7, 13]);
        // Budget 5, 3 births: 3 must go, the two at 0.5 s (id 7 before 11) and the one at 1 s.
        assert_eq!(make_room(&mut f, 3, 5), 3);
        assert_eq!(f.id, vec![10, 12]);
        assert_eq!(f.life, vec![2.0, 6.0]);
    }

    #[test]
    fn negative_lifespans_come_first_in_float_order() {
        let mut f = set(&[-1.0, 0.25, -2.0, 3.0, -0.0, 0.0], &[1, 2, 3, 4, 5, 6]);
        // -2 < -1 < -0 < 0 < 0.25 < 3, as f32::total_cmp orders them.
        assert_eq!(make_room(&mut f, 4, 6), 4);
        assert_eq!(f.id, vec![2, 4]);
    }

    #[test]
    fn under_the_budget_nothing_is_removed_and_a_flood_removes_all() {
        let mut f = set(&[1.0, 2.0], &[1, 2]);
        assert_eq!(make_room(&mut f, 3, 5), 0);
        assert_eq!(f.len(), 2);
        assert_eq!(make_room(&mut f, 9, 5), 2);
        assert!(f.is_empty());
    }
}
