//! Eq. 9: screen-space curvature flow of the depth map (van der Laan et al. 2009), dz/dt = H, with
//! H the mean curvature of the depth surface from C_x = 2 / (V_x P00), C_y = 2 / (V_y P11), and zero
//! derivatives across depth jumps. Returns F, the mean curvature of the flowed surface in world units
//! (1/m, positive where the surface bulges toward the camera: crests).

use super::ScreenMaps;
use crate::math::camera::Camera;
use crate::par::Exec;
use multiversion::multiversion;

/// Per node: (H in 1/pixel by van der Laan's formula, world size of a pixel at that depth), at
/// index `k` of a depth map padded with a border of +inf (`stride` = its row length), so a
/// neighbour off the map and one across a depth jump are both "no value".
#[inline(always)]
fn mean_curvature(
    z: &[f32],
    k: usize,
    stride: usize,
    h: f32,
    c: (f32, f32),
    persp: bool,
    jump: f32,
) -> (f32, f32) {
    let z0 = z[k];
    let at = |q: usize| -> Option<f32> {
        let v = z[q];
        if v.is_finite() && (v - z0).abs() < jump {
            Some(v)
        } else {
            None
        }
    };
    let d1 = |p: Option<f32>, n: Option<f32>| match (p, n) {
        (Some(p), Some(n)) => (0.5 * (p - n), p - 2.0 * z0 + n),
        (Some(p), None) => (p - z0, 0.0),
        (None, Some(n)) => (z0 - n, 0.0),
        (None, None) => (0.0, 0.0),
    };
    let (zx, zxx) = d1(at(k + 1), at(k - 1));
    let (zy, zyy) = d1(at(k + stride), at(k - stride));
    let zxy = match (
        at(k + stride + 1),
        at(k - stride - 1),
        at(k - stride + 1),
        at(k + stride - 1),
    ) {
        (Some(a), Some(b), Some(c2), Some(d)) => 0.25 * (a + b - c2 - d),
        _ => 0.0,
    };
    // Node differences to pixel derivatives.
    let (zx, zy, zxx, zyy, zxy) = (zx / h, zy / h, zxx / (h * h), zyy / (h * h), zxy / (h * h));
    let (cx, cy) = c;
    let zeta = if persp { z0 } else { 1.0 };
    let d = cy * cy * zx * zx + cx * cx * zy * zy + cx * cx * cy * cy * zeta * zeta;
    let zt = if persp { cx * cx * cy * cy * z0 } else { 0.0 };
    let dd_x = 2.0 * (cy * cy * zx * zxx + cx * cx * zy * zxy + zt * zx);
    let dd_y = 2.0 * (cy * cy * zx * zxy + cx * cx * zy * zyy + zt * zy);
    let ex = 0.5 * zx * dd_x - zxx * d;
    let ey = 0.5 * zy * dd_y - zyy * d;
    // d^1.5 (as d sqrt(d): a powf per node and flow iteration cost 3% of a step).
    let hv = (cy * ex + cx * ey) / (2.0 * d * d.sqrt()).max(1e-30);
    let pixel = (cx * cy).sqrt() * zeta;
    (hv, pixel)
}

/// The flow's constants over one map: `nx` nodes a row, padded rows of `stride`, node spacing
/// `h`, (C_x, C_y), perspective, and the depth jump that cuts a derivative.
struct Flow {
    nx: usize,
    stride: usize,
    h: f32,
    c: (f32, f32),
    persp: bool,
    jump: f32,
}

/// One flow iteration on the padded row starting at `s` of `zr`, written to `row`.
fn flow_row(zr: &[f32], s: usize, row: &mut [f32], f: &Flow) {
    if crate::simd::baseline() {
        return flow_row_body(zr, s, row, f);
    }
    flow_row_wide(zr, s, row, f)
}

/// `flow_row` compiled for AVX2 too (`crate::simd`): the same operations in the same order.
#[multiversion(targets("x86_64+avx2+fma"))]
fn flow_row_wide(zr: &[f32], s: usize, row: &mut [f32], f: &Flow) {
    flow_row_body(zr, s, row, f)
}

#[inline(always)]
fn flow_row_body(zr: &[f32], s: usize, row: &mut [f32], f: &Flow) {
    let &Flow {
        nx,
        stride,
        h,
        c,
        persp,
        jump,
    } = f;
    let src = &zr[s..s + stride];
    for i in 1..=nx {
        let z0 = src[i];
        if !z0.is_finite() {
            row[i] = z0;
            continue;
        }
        let (hv, pixel) = mean_curvature(zr, s + i, stride, h, c, persp, jump);
        // dz/dt = -H (our depth grows away from the camera); explicit step at 0.2 of the
        // diffusion limit of a node, h^2 * pixel / 2 in these units.
        let dt = 0.2 * h * h * pixel;
        row[i] = z0 - hv * dt;
    }
}

/// Runs the flow on `m.depth` (smoothing it in place) and returns F.
pub fn curvature_flow(
    exec: &Exec,
    m: &mut ScreenMaps,
    cam: &Camera,
    iterations: u32,
    radius: f32,
) -> Vec<f32> {
    let [vw, vh] = cam.viewport();
    let p = &cam.projection;
    let c = (
        2.0 / (vw as f32 * p[(0, 0)].abs().max(1e-12)),
        2.0 / (vh as f32 * p[(1, 1)].abs().max(1e-12)),
    );
    let persp = cam.is_perspective();
    let jump = 4.0 * radius;
    let (nx, ny, h) = (m.nx, m.ny, m.spacing);
    // The depth with a border of +inf, and a second buffer; each iteration reads one and writes
    // the other (nodes off the water keep their value).
    let stride = nx + 2;
    // Node (i, j) of the map in the padded one.
    let padded = |i: usize, j: usize| (i + 1) + stride * (j + 1);
    let mut z = vec![f32::INFINITY; stride * (ny + 2)];
    for (j, row) in m.depth.chunks(nx).enumerate() {
        let k = padded(0, j);
        z[k..k + nx].copy_from_slice(row);
    }
    let mut out = z.clone();
    let flow = Flow {
        nx,
        stride,
        h,
        c,
        persp,
        jump,
    };
    for _ in 0..iterations {
        let zr = &z;
        exec.chunks_mut(&mut out, stride, |s, row| {
            let j = s / stride;
            if j == 0 || j > ny {
                return;
            }
            flow_row(zr, s, row, &flow);
        });
        std::mem::swap(&mut z, &mut out);
    }
    for (j, row) in m.depth.chunks_mut(nx).enumerate() {
        let k = padded(0, j);
        row.copy_from_slice(&z[k..k + nx]);
    }
    let mut f = vec![0.0f32; m.depth.len()];
    let zr = &z;
    exec.chunks_mut(&mut f, nx, |s, row| {
        let j = s / nx;
        for (i, v) in row.iter_mut().enumerate() {
            let k = padded(i, j);
            if !zr[k].is_finite() {
                continue;
            }
            let (hv, pixel) = mean_curvature(zr, k, stride, h, c, persp, jump);
            *v = -hv / pixel.max(1e-30);
        }
    });
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rng::{hash4, unit3};

    /// On a CPU with AVX2 + FMA (`crate::simd`) `flow_row` runs its AVX2 build; `flow_row_body`
    /// is compiled here for baseline x86-64. The same bits: no tolerance.
    #[test]
    fn the_avx2_build_of_the_flow_gives_the_baseline_bits() {
        let (nx, ny) = (61, 40);
        let stride = nx + 2;
        // A bumpy depth surface with holes (no water) and depth jumps, padded with +inf.
        let mut z = vec![f32::INFINITY; stride * (ny + 2)];
        for j in 0..ny {
            for i in 0..nx {
                let q = unit3(hash4(3, i as u64, j as u64, 0));
                let v = 2.0 + 0.01 * q[0] + if q[1] > 0.9 { 0.5 } else { 0.0 };
                z[(i + 1) + stride * (j + 1)] = if q[2] > 0.95 { f32::INFINITY } else { v };
            }
        }
        let mut changed = 0;
        for persp in [true, false] {
            for j in 1..=ny {
                let s = j * stride;
                let (mut a, mut b) = (vec![0.0f32; stride], vec![0.0f32; stride]);
                let f = Flow {
                    nx,
                    stride,
                    h: 1.0,
                    c: (0.002, 0.003),
                    persp,
                    jump: 0.1,
                };
                flow_row_wide(&z, s, &mut a, &f);
                flow_row_body(&z, s, &mut b, &f);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&b), "row {j}, perspective {persp}");
                changed += (1..=nx).filter(|&i| a[i] != z[s + i]).count();
            }
        }
        assert!(changed > nx * ny, "{changed} nodes moved by the flow");
    }
}
