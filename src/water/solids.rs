//! Solids: boxes, spheres and closed triangle meshes (as signed distance fields), each moved by a rigid
//! transform the host sets each step. Enforced in the pressure solve through open face fractions
//! (Batty et al. 2007) with the solid's velocity on the covered part, and by pushing particles out.

use super::grid::Dims;
use super::mesh::TriMesh;
use crate::math::motion::Motion;
use crate::math::{Isometry3, Point3, Vec3};
use crate::par::Exec;
use std::sync::Arc;

/// Geometry of a solid in its local frame.
#[derive(Clone, Debug)]
pub enum Shape {
    /// Axis-aligned in the local frame.
    Box {
        center: Vec3,
        half: Vec3,
    },
    Sphere {
        center: Vec3,
        radius: f32,
    },
    Mesh(Arc<MeshSdf>),
}

/// A triangle mesh with a cached signed distance grid for fast far-field queries.
#[derive(Debug)]
pub struct MeshSdf {
    pub mesh: TriMesh,
    origin: Vec3,
    h: f32,
    n: [usize; 3],
    phi: Vec<f32>,
}

impl std::fmt::Debug for TriMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "TriMesh({} triangles)", self.triangle_count())
    }
}

impl MeshSdf {
    /// Samples the exact distance on a grid of spacing about `h` around the mesh (2 cells of margin).
    pub fn new(exec: &Exec, mesh: TriMesh, h: f32) -> MeshSdf {
        let (lo, hi) = mesh.bounds();
        let mut h = h;
        let ext = hi - lo;
        // Keep the cache below 256 nodes a side.
        while (ext.max() / h) > 250.0 {
            h *= 1.5;
        }
        let origin = lo - Vec3::repeat(2.0 * h);
        let n = [0, 1, 2].map(|a| ((ext[a] + 4.0 * h) / h).ceil() as usize + 1);
        let mut phi = vec![0.0f32; n[0] * n[1] * n[2]];
        let m = &mesh;
        exec.chunks_mut(&mut phi, 256, |s, c| {
            for (o, v) in c.iter_mut().enumerate() {
                let idx = s + o;
                let i = idx % n[0];
                let j = (idx / n[0]) % n[1];
                let k = idx / (n[0] * n[1]);
                let p = origin + Vec3::new(i as f32, j as f32, k as f32) * h;
                *v = m.signed_distance(&p);
            }
        });
        MeshSdf {
            mesh,
            origin,
            h,
            n,
            phi,
        }
    }

    /// Trilinear distance from the cache; outside the cache, a lower bound (distance to its box).
    /// Error against the exact distance is below `self.error_bound()`.
    #[inline]
    pub fn fast(&self, p: &Vec3) -> f32 {
        let g = (p - self.origin) / self.h;
        let mut base = [0usize; 3];
        let mut t = [0f32; 3];
        let mut outside = 0.0f32;
        for d in 0..3 {
            let hi = (self.n[d] - 1) as f32;
            let c = g[d].clamp(0.0, hi);
            outside += ((g[d] - c) * self.h).powi(2);
            let mut i = c as usize;
            if i >= self.n[d] - 1 {
                i = self.n[d] - 2;
            }
            base[d] = i;
            t[d] = c - i as f32;
        }
        let (sx, sy) = (self.n[0], self.n[0] * self.n[1]);
        let b = base[0] + sx * base[1] + sy * base[2];
        let f = &self.phi;
        let l = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let c00 = l(f[b], f[b + 1], t[0]);
        let c10 = l(f[b + sx], f[b + sx + 1], t[0]);
        let c01 = l(f[b + sy], f[b + sy + 1], t[0]);
        let c11 = l(f[b + sx + sy], f[b + sx + sy + 1], t[0]);
        let v = l(l(c00, c10, t[1]), l(c01, c11, t[1]), t[2]);
        v + outside.sqrt()
    }

    /// Bound on |fast - exact| inside the cache (1-Lipschitz distance, trilinear interpolation).
    pub fn error_bound(&self) -> f32 {
        self.h * 0.87
    }
}

/// Exact signed distance and outward normal of a local shape at local point `p`.
fn exact_local(shape: &Shape, p: &Vec3) -> (f32, Vec3) {
    match shape {
        Shape::Box { center, half } => {
            let d = p - center;
            let q = d.abs() - half;
            if q.max() > 0.0 {
                let o = q.map(|v| v.max(0.0));
                let len = o.norm();
                let n = Vec3::new(o.x * d.x.signum(), o.y * d.y.signum(), o.z * d.z.signum())
                    / len.max(1e-30);
                (len, n)
            } else {
                // Inside: nearest face.
                let a = if q.x >= q.y && q.x >= q.z {
                    0
                } else if q.y >= q.z {
                    1
                } else {
                    2
                };
                let mut n = Vec3::zeros();
                n[a] = if d[a] >= 0.0 { 1.0 } else { -1.0 };
                (q[a], n)
            }
        }
        Shape::Sphere { center, radius } => {
            let d = p - center;
            let len = d.norm();
            let n = if len > 1e-12 { d / len } else { Vec3::y() };
            (len - radius, n)
        }
        Shape::Mesh(m) => {
            let q = m.mesh.closest(p);
            (q.distance, q.normal)
        }
    }
}

/// Fast signed distance (exact for primitives, cached for meshes) and a bound on its error.
#[inline]
fn fast_local(shape: &Shape, p: &Vec3) -> (f32, f32) {
    match shape {
        Shape::Mesh(m) => (m.fast(p), m.error_bound()),
        s => (exact_local(s, p).0, 0.0),
    }
}

fn local_bounds(shape: &Shape) -> (Vec3, Vec3) {
    match shape {
        Shape::Box { center, half } => (center - half, center + half),
        Shape::Sphere { center, radius } => (
            center - Vec3::repeat(*radius),
            center + Vec3::repeat(*radius),
        ),
        Shape::Mesh(m) => m.mesh.bounds(),
    }
}

/// One solid: its shape and its motion over the current step.
#[derive(Clone, Debug)]
pub struct Solid {
    pub id: u32,
    pub shape: Shape,
    pub motion: Motion,
}

/// A solid placed for one substep: transform, velocities, world bounds.
#[derive(Clone, Copy, Debug)]
struct Placed {
    index: usize,
    world_from_local: Isometry3<f32>,
    local_from_world: Isometry3<f32>,
    lin: Vec3,
    ang: Vec3,
    lo: Vec3,
    hi: Vec3,
}

/// All solids at one instant of a step, ready for queries.
pub struct SolidsAt<'a> {
    solids: &'a [Solid],
    placed: Vec<Placed>,
}

/// Result of a solid query at a point.
#[derive(Clone, Copy, Debug)]
pub struct SolidHit {
    pub distance: f32,
    pub normal: Vec3,
    pub velocity: Vec3,
}

impl<'a> SolidsAt<'a> {
    /// The solids at fraction `s` of a step of length `dt`.
    pub fn new(solids: &'a [Solid], s: f32, dt: f32) -> Self {
        let placed = solids
            .iter()
            .enumerate()
            .map(|(index, so)| {
                let t = so.motion.at(s);
                let (lin, ang) = so.motion.velocities(dt);
                let (llo, lhi) = local_bounds(&so.shape);
                let mut lo = Vec3::repeat(f32::INFINITY);
                let mut hi = Vec3::repeat(f32::NEG_INFINITY);
                for c in 0..8 {
                    let corner = Vec3::new(
                        if c & 1 == 0 { llo.x } else { lhi.x },
                        if c & 2 == 0 { llo.y } else { lhi.y },
                        if c & 4 == 0 { llo.z } else { lhi.z },
                    );
                    let w = t * Point3::from(corner);
                    lo = lo.inf(&w.coords);
                    hi = hi.sup(&w.coords);
                }
                Placed {
                    index,
                    world_from_local: t,
                    local_from_world: t.inverse(),
                    lin,
                    ang,
                    lo,
                    hi,
                }
            })
            .collect();
        SolidsAt { solids, placed }
    }

    pub fn is_empty(&self) -> bool {
        self.placed.is_empty()
    }

    /// Fast distance to the nearest solid (lower-bounded far away), +inf with no solid within `reach`.
    #[inline]
    pub fn distance_fast(&self, p: &Vec3, reach: f32) -> f32 {
        let mut best = f32::INFINITY;
        for pl in &self.placed {
            if p.x < pl.lo.x - reach
                || p.y < pl.lo.y - reach
                || p.z < pl.lo.z - reach
                || p.x > pl.hi.x + reach
                || p.y > pl.hi.y + reach
                || p.z > pl.hi.z + reach
            {
                continue;
            }
            let lp = (pl.local_from_world * Point3::from(*p)).coords;
            let (d, _) = fast_local(&self.solids[pl.index].shape, &lp);
            best = best.min(d);
        }
        best
    }

    /// Velocity of the solid nearest to `p` (zero when none is within `reach`).
    pub fn velocity_near(&self, p: &Vec3, reach: f32) -> Vec3 {
        let mut best = f32::INFINITY;
        let mut vel = Vec3::zeros();
        for pl in &self.placed {
            // Cheap reject: distance to the solid's world box.
            if (p - p.sup(&pl.lo).inf(&pl.hi)).norm() > reach {
                continue;
            }
            let lp = (pl.local_from_world * Point3::from(*p)).coords;
            let (d, _) = fast_local(&self.solids[pl.index].shape, &lp);
            if d < best {
                best = d;
                vel = pl.lin + pl.ang.cross(&(p - pl.world_from_local.translation.vector));
            }
        }
        vel
    }

    /// The nearest solid surface if `p` is closer than `margin` to (or inside) any solid.
    pub fn penetration(&self, p: &Vec3, margin: f32) -> Option<SolidHit> {
        let mut best: Option<SolidHit> = None;
        for pl in &self.placed {
            let lp = (pl.local_from_world * Point3::from(*p)).coords;
            let shape = &self.solids[pl.index].shape;
            let (fd, err) = fast_local(shape, &lp);
            if fd > margin + err {
                continue;
            }
            let (d, nl) = if err > 0.0 {
                exact_local(shape, &lp)
            } else {
                (fd, exact_local(shape, &lp).1)
            };
            if d < margin && best.is_none_or(|b| d < b.distance) {
                let n = pl.world_from_local.rotation * nl;
                let velocity = pl.lin + pl.ang.cross(&(p - pl.world_from_local.translation.vector));
                best = Some(SolidHit {
                    distance: d,
                    normal: n,
                    velocity,
                });
            }
        }
        best
    }

    /// Exact inside test against every solid (for checks and tests).
    pub fn inside_exact(&self, p: &Vec3) -> bool {
        self.placed.iter().any(|pl| {
            let lp = (pl.local_from_world * Point3::from(*p)).coords;
            match &self.solids[pl.index].shape {
                Shape::Mesh(m) => m.mesh.contains(&lp),
                s => exact_local(s, &lp).0 < 0.0,
            }
        })
    }

    /// Solid distance at every grid node ((n+1)^3 nodes, x fastest); +inf far from solids.
    pub fn node_distances(&self, exec: &Exec, dims: &Dims) -> Vec<f32> {
        let nn = [dims.n[0] + 1, dims.n[1] + 1, dims.n[2] + 1];
        let mut phi = vec![f32::INFINITY; nn[0] * nn[1] * nn[2]];
        if self.placed.is_empty() {
            return phi;
        }
        let reach = 2.0 * dims.dx;
        let layer = nn[0] * nn[1];
        exec.chunks_mut(&mut phi, layer, |s, c| {
            let k = s / layer;
            for (o, v) in c.iter_mut().enumerate() {
                let i = o % nn[0];
                let j = o / nn[0];
                let p = dims.origin + Vec3::new(i as f32, j as f32, k as f32) * dims.dx;
                *v = self.distance_fast(&p, reach);
            }
        });
        phi
    }
}

/// Fraction of a segment inside (phi < 0), from the end values.
#[inline]
fn fraction_inside_1d(a: f32, b: f32) -> f32 {
    if a < 0.0 && b < 0.0 {
        1.0
    } else if a < 0.0 {
        a / (a - b)
    } else if b < 0.0 {
        b / (b - a)
    } else {
        0.0
    }
}

/// Fraction of a square inside (phi < 0) from its corner values in cyclic order (Bridson's scheme).
pub fn fraction_inside_2d(corners: [f32; 4]) -> f32 {
    let inside = corners.iter().filter(|v| **v < 0.0).count();
    let mut l = corners;
    let cycle = |l: &mut [f32; 4]| l.rotate_left(1);
    match inside {
        4 => 1.0,
        0 => 0.0,
        3 => {
            while l[0] < 0.0 {
                cycle(&mut l);
            }
            let s0 = 1.0 - fraction_inside_1d(l[0], l[3]);
            let s1 = 1.0 - fraction_inside_1d(l[0], l[1]);
            1.0 - 0.5 * s0 * s1
        }
        1 => {
            while l[0] >= 0.0 {
                cycle(&mut l);
            }
            let s0 = fraction_inside_1d(l[0], l[3]);
            let s1 = fraction_inside_1d(l[0], l[1]);
            0.5 * s0 * s1
        }
        _ => {
            while l[0] >= 0.0 || !(l[1] < 0.0 || l[2] < 0.0) {
                cycle(&mut l);
            }
            if l[1] < 0.0 {
                let left = fraction_inside_1d(l[0], l[3]);
                let right = fraction_inside_1d(l[1], l[2]);
                0.5 * (left + right)
            } else {
                let mid = 0.25 * (l[0] + l[1] + l[2] + l[3]);
                if mid < 0.0 {
                    let s1 = 1.0 - fraction_inside_1d(l[0], l[3]);
                    let s3 = 1.0 - fraction_inside_1d(l[2], l[3]);
                    let s2 = 1.0 - fraction_inside_1d(l[2], l[1]);
                    let s0 = 1.0 - fraction_inside_1d(l[0], l[1]);
                    1.0 - 0.5 * (s1 * s3 + s0 * s2)
                } else {
                    let s0 = fraction_inside_1d(l[0], l[1]);
                    let s1 = fraction_inside_1d(l[0], l[3]);
                    let s2 = fraction_inside_1d(l[2], l[1]);
                    let s3 = fraction_inside_1d(l[2], l[3]);
                    0.5 * (s0 * s1 + s2 * s3)
                }
            }
        }
    }
}

/// Open (liquid-passable) fraction of every face, from the node distances; domain walls are closed.
pub fn face_open_fractions(exec: &Exec, dims: &Dims, node_phi: &[f32]) -> [Vec<f32>; 3] {
    let nn = [dims.n[0] + 1, dims.n[1] + 1, dims.n[2] + 1];
    let node = |i: usize, j: usize, k: usize| node_phi[i + nn[0] * (j + nn[1] * k)];
    [0usize, 1, 2].map(|a| {
        let f = dims.face_n(a);
        let mut out = vec![1.0f32; dims.faces(a)];
        let layer = f[0] * f[1];
        exec.chunks_mut(&mut out, layer, |s, c| {
            let k = s / layer;
            for (o, v) in c.iter_mut().enumerate() {
                let i = o % f[0];
                let j = o / f[0];
                let ijk = [i, j, k];
                if ijk[a] == 0 || ijk[a] == dims.n[a] {
                    *v = 0.0;
                    continue;
                }
                // the two tangential axes
                let (b, cax) = ((a + 1) % 3, (a + 2) % 3);
                let corner = |db: usize, dc: usize| {
                    let mut q = ijk;
                    q[b] += db;
                    q[cax] += dc;
                    node(q[0], q[1], q[2])
                };
                let cs = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                if cs.iter().all(|x| *x >= 0.0) {
                    continue;
                }
                let open = 1.0 - fraction_inside_2d(cs);
                // Nearly closed faces are closed: avoids tiny, ill-conditioned couplings.
                *v = if open < 0.01 { 0.0 } else { open };
            }
        });
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_fractions() {
        assert_eq!(fraction_inside_2d([-1.0; 4]), 1.0);
        assert_eq!(fraction_inside_2d([1.0; 4]), 0.0);
        // half plane x < 0.5 over the unit square: corners (0,0),(1,0),(1,1),(0,1)
        let f = fraction_inside_2d([-0.5, 0.5, 0.5, -0.5]);
        assert!((f - 0.5).abs() < 1e-6);
        // one corner inside: triangle with legs 0.5 -> area 0.125
        let f = fraction_inside_2d([-0.5, 0.5, 1.5, 0.5]);
        assert!((f - 0.125).abs() < 1e-6, "{f}");
        // three inside -> 1 - 0.125
        let f = fraction_inside_2d([0.5, -0.5, -1.5, -0.5]);
        assert!((f - 0.875).abs() < 1e-6, "{f}");
    }

    #[test]
    fn box_distance_and_push_direction() {
        let s = Shape::Box {
            center: Vec3::zeros(),
            half: Vec3::new(1.0, 2.0, 3.0),
        };
        let (d, n) = exact_local(&s, &Vec3::new(0.9, 0.0, 0.0));
        assert!((d + 0.1).abs() < 1e-6 && (n - Vec3::x()).norm() < 1e-6);
        let (d, _) = exact_local(&s, &Vec3::new(2.0, 3.0, 0.0));
        assert!((d - 2f32.sqrt()).abs() < 1e-6);
    }
}
