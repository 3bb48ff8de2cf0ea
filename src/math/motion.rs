//! Rigid motion of a solid or emitter over one step: from the transform at the last step's end to the
//! transform the host set for this step's end; velocity derived from the change.

use super::Vec3;
use crate::error::{Error, Result};
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};

/// Row-major or column-major 4x4 input, as the C ABI names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MatrixLayout {
    /// Translation at elements 12..14 (OpenGL, glm, Unity, Unreal, DirectXMath, Houdini, nalgebra).
    Default,
    /// Translation at elements 3, 7, 11 (numpy C order, Blender mathutils flattened).
    Transposed,
}

/// A 4x4 from 16 floats in the given layout.
pub fn matrix_from_slice(m: &[f32; 16], layout: MatrixLayout) -> Matrix4<f32> {
    let cm = Matrix4::from_column_slice(m);
    match layout {
        MatrixLayout::Default => cm,
        MatrixLayout::Transposed => cm.transpose(),
    }
}

/// A rigid transform from a 4x4 world-from-local matrix; rejects non-finite, scaled, sheared or
/// projective matrices with a message that says which.
pub fn rigid_from_matrix(m: &Matrix4<f32>) -> Result<Isometry3<f32>> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "transform contains NaN or infinity; pass a finite rigid 4x4 matrix",
        ));
    }
    let last = m.row(3);
    if last[0].abs() > 1e-5
        || last[1].abs() > 1e-5
        || last[2].abs() > 1e-5
        || (last[3] - 1.0).abs() > 1e-5
    {
        return Err(Error::invalid(format!(
            "transform is not affine: its last row is {:?}, expected (0, 0, 0, 1) (check the matrix layout)",
            [last[0], last[1], last[2], last[3]]
        )));
    }
    let r: Matrix3<f32> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let rtr = r.transpose() * r;
    let err = (rtr - Matrix3::identity()).abs().max();
    if err > 1e-3 {
        return Err(Error::invalid(format!(
            "transform is not rigid (rotation part not orthonormal, error {err:.3e}): solids and emitters take rotation and translation only; bake scale into the geometry"
        )));
    }
    if r.determinant() < 0.0 {
        return Err(Error::invalid(
            "transform mirrors (determinant < 0): solids and emitters take proper rotations only",
        ));
    }
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let t = Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    Ok(Isometry3::from_parts(t, rot))
}

/// A rigid body's motion within the current step.
#[derive(Clone, Copy, Debug)]
pub struct Motion {
    /// Transform at the end of the last step.
    pub prev: Isometry3<f32>,
    /// Transform the host set for the end of this step.
    pub target: Isometry3<f32>,
}

impl Motion {
    pub fn fixed(t: Isometry3<f32>) -> Self {
        Motion { prev: t, target: t }
    }

    /// Whether the body moves during this step.
    pub fn is_moving(&self) -> bool {
        self.prev != self.target
    }

    /// Transform at fraction `s` in [0, 1] of the step (translation lerp, rotation slerp).
    pub fn at(&self, s: f32) -> Isometry3<f32> {
        if !self.is_moving() {
            return self.target;
        }
        let t = self
            .prev
            .translation
            .vector
            .lerp(&self.target.translation.vector, s);
        let r = self
            .prev
            .rotation
            .try_slerp(&self.target.rotation, s, 1e-6)
            .unwrap_or(self.target.rotation);
        Isometry3::from_parts(Translation3::from(t), r)
    }

    /// Linear velocity of the frame origin and angular velocity over a step of `dt` seconds.
    pub fn velocities(&self, dt: f32) -> (Vec3, Vec3) {
        if !self.is_moving() || dt <= 0.0 {
            return (Vec3::zeros(), Vec3::zeros());
        }
        let lin = (self.target.translation.vector - self.prev.translation.vector) / dt;
        let dr = self.target.rotation * self.prev.rotation.inverse();
        let ang = dr.scaled_axis() / dt;
        (lin, ang)
    }

    /// Velocity of the material point at world position `x` when the body is at `at` (see `at`).
    #[inline]
    pub fn point_velocity(lin: &Vec3, ang: &Vec3, origin: &Vec3, x: &Vec3) -> Vec3 {
        lin + ang.cross(&(x - origin))
    }

    /// The step is over: the target becomes the start of the next.
    pub fn finish_step(&mut self) {
        self.prev = self.target;
    }
}

/// One keyframe of a `Track::Keys`: at `time` the object's centre is moved by `offset` from where it
/// rests and the object is turned by `rotation` about that centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    pub time: f32,
    pub offset: Vec3,
    pub rotation: UnitQuaternion<f32>,
}

/// A scripted rigid motion over time (scene files): a spin about a pivot, or keyframes.
#[derive(Clone, Debug, PartialEq)]
pub enum Track {
    /// `base`, then turned about `axis` through `pivot` at `rate` rad/s from time `start`.
    Spin {
        base: Isometry3<f32>,
        pivot: Vec3,
        axis: Vec3,
        rate: f32,
        start: f32,
    },
    /// Keys at increasing times: offsets lerped and rotations slerped between keys (the shorter
    /// way, so consecutive keys must be less than 180 degrees apart), held before the first and
    /// after the last. `base` is the rest placement, `center` the point keys move and turn.
    Keys {
        base: Isometry3<f32>,
        center: Vec3,
        keys: Vec<Key>,
    },
}

fn finite_iso(i: &Isometry3<f32>) -> bool {
    i.translation.vector.iter().all(|v| v.is_finite())
        && i.rotation.coords.iter().all(|v| v.is_finite())
}

impl Track {
    /// Checks the track; the message names the bad part.
    pub fn validate(&self) -> Result<()> {
        match self {
            Track::Spin {
                base,
                pivot,
                axis,
                rate,
                start,
            } => {
                let ok = finite_iso(base)
                    && pivot.iter().all(|v| v.is_finite())
                    && axis.iter().all(|v| v.is_finite())
                    && rate.is_finite()
                    && start.is_finite();
                if !ok {
                    return Err(Error::invalid("spin values must be finite"));
                }
                if axis.norm() < 1e-6 {
                    return Err(Error::invalid("spin axis must not be zero"));
                }
                Ok(())
            }
            Track::Keys { base, center, keys } => {
                if !finite_iso(base) || !center.iter().all(|v| v.is_finite()) {
                    return Err(Error::invalid("keyframes: placement must be finite"));
                }
                if keys.is_empty() {
                    return Err(Error::invalid("keyframes: need at least one key"));
                }
                for (i, k) in keys.iter().enumerate() {
                    let ok = k.time.is_finite()
                        && k.offset.iter().all(|v| v.is_finite())
                        && k.rotation.coords.iter().all(|v| v.is_finite());
                    if !ok {
                        return Err(Error::invalid(format!(
                            "keyframe {i}: values must be finite"
                        )));
                    }
                    if i > 0 {
                        let prev = &keys[i - 1];
                        if k.time <= prev.time {
                            return Err(Error::invalid(format!(
                                "keyframe {i}: time {} s must be after the previous key's {} s",
                                k.time, prev.time
                            )));
                        }
                        let turn = (prev.rotation.inverse() * k.rotation).angle();
                        if turn > 179.0f32.to_radians() {
                            return Err(Error::invalid(format!(
                                "keyframe {i}: turns {:.1} degrees from the previous key; keys are slerped the short way, so add keys less than 180 degrees apart",
                                turn.to_degrees()
                            )));
                        }
                    }
                }
                Ok(())
            }
        }
    }

    /// World from local at time `t` (s).
    pub fn at(&self, t: f32) -> Isometry3<f32> {
        match self {
            Track::Spin {
                base,
                pivot,
                axis,
                rate,
                start,
            } => {
                let angle = rate * (t - start).max(0.0);
                let r =
                    UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(*axis), angle);
                let about = Isometry3::from_parts(Translation3::from(*pivot), r)
                    * Translation3::from(-*pivot);
                about * base
            }
            Track::Keys { base, center, keys } => {
                let i = keys.partition_point(|k| k.time <= t);
                let (off, rot) = if i == 0 {
                    (keys[0].offset, keys[0].rotation)
                } else if i == keys.len() {
                    (keys[i - 1].offset, keys[i - 1].rotation)
                } else {
                    let (a, b) = (&keys[i - 1], &keys[i]);
                    let s = (t - a.time) / (b.time - a.time);
                    let r = a
                        .rotation
                        .try_slerp(&b.rotation, s, 1e-6)
                        .unwrap_or(b.rotation);
                    (a.offset.lerp(&b.offset, s), r)
                };
                let about = Isometry3::from_parts(Translation3::from(center + off), rot)
                    * Translation3::from(-*center);
                about * base
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_agree_and_velocity_is_derived() {
        // translation (1,2,3), rotation 90 degrees about z
        let gl = [
            0., 1., 0., 0., -1., 0., 0., 0., 0., 0., 1., 0., 1., 2., 3., 1.,
        ];
        let mut np = [0f32; 16];
        for r in 0..4 {
            for c in 0..4 {
                np[r * 4 + c] = gl[c * 4 + r];
            }
        }
        let a = rigid_from_matrix(&matrix_from_slice(&gl, MatrixLayout::Default)).unwrap();
        let b = rigid_from_matrix(&matrix_from_slice(&np, MatrixLayout::Transposed)).unwrap();
        let p = a * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!((p.coords - Vec3::new(1.0, 3.0, 3.0)).norm() < 1e-6);
        assert!((a.translation.vector - b.translation.vector).norm() < 1e-6);
        assert!(a.rotation.angle_to(&b.rotation) < 1e-6);

        let m = Motion {
            prev: Isometry3::identity(),
            target: a,
        };
        let (lin, ang) = m.velocities(0.5);
        assert!((lin - Vec3::new(2.0, 4.0, 6.0)).norm() < 1e-5);
        assert!((ang - Vec3::new(0.0, 0.0, std::f32::consts::PI)).norm() < 1e-5);
    }

    #[test]
    fn rejects_scale_nan_and_projective() {
        let mut s = [0f32; 16];
        s[0] = 2.0;
        s[5] = 1.0;
        s[10] = 1.0;
        s[15] = 1.0;
        let e = rigid_from_matrix(&matrix_from_slice(&s, MatrixLayout::Default)).unwrap_err();
        assert!(e.message.contains("not rigid"), "{}", e.message);
        s[0] = f32::NAN;
        let e = rigid_from_matrix(&matrix_from_slice(&s, MatrixLayout::Default)).unwrap_err();
        assert!(e.message.contains("NaN"), "{}", e.message);
        s[0] = 1.0;
        s[3] = 0.5;
        let e = rigid_from_matrix(&matrix_from_slice(&s, MatrixLayout::Default)).unwrap_err();
        assert!(e.message.contains("last row"), "{}", e.message);
    }
}
