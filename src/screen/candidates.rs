//! Candidate regions C = {d > gamma} (Eq. 6) and C* = {d > gamma and f > beta} (Eq. 10), and marching
//! squares over C with interpolated edges, giving screen triangles to unproject (Eq. 7-8).

use super::{ScreenMaps, ScreenParams, ACCEL_UNIT};

/// Node classes: 0 none, 1 in C, 2 in C*.
pub fn classify(m: &ScreenMaps, p: &ScreenParams) -> Vec<u8> {
    m.depth
        .iter()
        .zip(&m.accel)
        .zip(&m.curvature)
        .map(|((z, d), f)| {
            if !z.is_finite() || d / ACCEL_UNIT <= p.gamma {
                0
            } else if f * p.curvature_length > p.beta {
                2
            } else {
                1
            }
        })
        .collect()
}

/// A triangle in map-node coordinates (x, y, depth per vertex) and whether it touches C*.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenTriangle {
    pub v: [[f32; 3]; 3],
    pub crest: bool,
}

/// Marching squares over the C mask: each map cell whose four corners see water contributes the
/// polygon of its inside part (corners in C, edge crossings interpolated on d - gamma), fanned into
/// triangles; depth is interpolated bilinearly. Cells are visited row by row (a fixed order).
pub fn triangulate(m: &ScreenMaps, p: &ScreenParams) -> Vec<ScreenTriangle> {
    let (nx, ny) = (m.nx, m.ny);
    let val = |k: usize| m.accel[k] / ACCEL_UNIT - p.gamma;
    let mut out = Vec::new();
    for j in 0..ny.saturating_sub(1) {
        for i in 0..nx.saturating_sub(1) {
            // corners counter-clockwise on screen: (i,j) (i+1,j) (i+1,j+1) (i,j+1)
            let ks = [
                m.index(i, j),
                m.index(i + 1, j),
                m.index(i + 1, j + 1),
                m.index(i, j + 1),
            ];
            let inside = ks.map(|k| m.candidates[k] > 0);
            if !inside.iter().any(|b| *b) || ks.iter().any(|&k| !m.depth[k].is_finite()) {
                continue;
            }
            let pos = [(0.0f32, 0.0f32), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
            let z = ks.map(|k| m.depth[k]);
            let depth_at = |u: f32, v: f32| {
                (1.0 - u) * (1.0 - v) * z[0]
                    + u * (1.0 - v) * z[1]
                    + u * v * z[2]
                    + (1.0 - u) * v * z[3]
            };
            let mut poly: Vec<(f32, f32)> = Vec::with_capacity(8);
            for c in 0..4 {
                let n = (c + 1) % 4;
                if inside[c] {
                    poly.push(pos[c]);
                }
                if inside[c] != inside[n] {
                    let (a, b) = (val(ks[c]), val(ks[n]));
                    let t = if (a - b).abs() > 1e-30 {
                        (a / (a - b)).clamp(0.0, 1.0)
                    } else {
                        0.5
                    };
                    poly.push((
                        pos[c].0 + t * (pos[n].0 - pos[c].0),
                        pos[c].1 + t * (pos[n].1 - pos[c].1),
                    ));
                }
            }
            if poly.len() < 3 {
                continue;
            }
            let crest = ks
                .iter()
                .zip(&inside)
                .any(|(&k, &ins)| ins && m.candidates[k] == 2);
            let vtx = |q: (f32, f32)| [i as f32 + q.0, j as f32 + q.1, depth_at(q.0, q.1)];
            for t in 1..poly.len() - 1 {
                out.push(ScreenTriangle {
                    v: [vtx(poly[0]), vtx(poly[t]), vtx(poly[t + 1])],
                    crest,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn maps(inside: &[[u8; 3]; 3]) -> ScreenMaps {
        let mut m = ScreenMaps {
            nx: 3,
            ny: 3,
            spacing: 1.0,
            depth: vec![1.0; 9],
            accel: vec![0.0; 9],
            owner: vec![0; 9],
            curvature: vec![0.0; 9],
            candidates: vec![0; 9],
        };
        for j in 0..3 {
            for i in 0..3 {
                let k = i + 3 * j;
                m.candidates[k] = inside[j][i];
                m.accel[k] = if inside[j][i] > 0 {
                    3.0 * ACCEL_UNIT
                } else {
                    -ACCEL_UNIT
                };
            }
        }
        m
    }

    fn area(ts: &[ScreenTriangle]) -> f32 {
        ts.iter()
            .map(|t| {
                let (a, b, c) = (t.v[0], t.v[1], t.v[2]);
                0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs()
            })
            .sum()
    }

    #[test]
    fn areas_follow_the_interpolated_boundary() {
        let p = ScreenParams {
            spacing: 1.0,
            gamma: 0.0,
            beta: 0.1,
            curvature_iterations: 0,
            curvature_length: 1.0,
            radius: 0.1,
        };
        // All inside: the full 2 x 2 cells.
        assert!((area(&triangulate(&maps(&[[1; 3]; 3]), &p)) - 4.0).abs() < 1e-5);
        // One node inside with values +3 inside, -1 outside: edges cut at 3/4, 4 quarter-cells
        // each with a triangle of legs 0.75.
        let t = triangulate(&maps(&[[0, 0, 0], [0, 1, 0], [0, 0, 0]]), &p);
        assert!(
            (area(&t) - 4.0 * 0.5 * 0.75 * 0.75).abs() < 1e-5,
            "{}",
            area(&t)
        );
        assert!(area(&triangulate(&maps(&[[0; 3]; 3]), &p)) == 0.0);
    }
}
