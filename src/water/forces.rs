//! Force fields acting on the water (accelerations, m/s^2): a vortex / tornado and a point attractor.
//! Gravity is the description's vector and is applied with them.

use crate::error::{check_finite, Error, Result};
use crate::math::Vec3;

/// A vortex about an axis (the tornado of the paper's Fig. 13): swirl, inward pull and lift, each
/// weighted by exp(-(d/radius)^2) of the distance d from the axis, all scaled by a ramp in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vortex {
    /// A point on the axis (m).
    pub center: Vec3,
    /// Axis direction (any length, normalised on use); swirl is counter-clockwise about it.
    pub axis: Vec3,
    /// Core radius (m).
    pub radius: f32,
    /// Tangential acceleration at the axis' core (m/s^2).
    pub swirl: f32,
    /// Acceleration toward the axis (m/s^2).
    pub inward: f32,
    /// Acceleration along the axis (m/s^2).
    pub lift: f32,
    /// Simulated time at which the ramp starts (s).
    pub ramp_start: f32,
    /// Time over which strength grows linearly from 0 to 1 (s); 0 = full strength at once.
    pub ramp_duration: f32,
}

impl Default for Vortex {
    fn default() -> Self {
        Vortex {
            center: Vec3::zeros(),
            axis: Vec3::y(),
            radius: 0.25,
            swirl: 5.0,
            inward: 1.0,
            lift: 0.0,
            ramp_start: 0.0,
            ramp_duration: 0.0,
        }
    }
}

/// Pulls toward (positive strength) or pushes from a point, fading linearly to zero at `radius`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attractor {
    pub center: Vec3,
    /// Acceleration at the centre (m/s^2); negative repels.
    pub strength: f32,
    /// Range (m).
    pub radius: f32,
}

/// A force field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ForceField {
    Vortex(Vortex),
    Attractor(Attractor),
}

impl ForceField {
    /// Checks the parameters; the message names the bad one.
    pub fn validate(&self) -> Result<()> {
        match self {
            ForceField::Vortex(v) => {
                check_finite("vortex center", v.center.as_slice())?;
                check_finite("vortex axis", v.axis.as_slice())?;
                check_finite(
                    "vortex parameters (radius, swirl, inward, lift, ramp_start, ramp_duration)",
                    &[
                        v.radius,
                        v.swirl,
                        v.inward,
                        v.lift,
                        v.ramp_start,
                        v.ramp_duration,
                    ],
                )?;
                if v.axis.norm() < 1e-6 {
                    return Err(Error::invalid("vortex axis must be a non-zero vector"));
                }
                if v.radius <= 0.0 {
                    return Err(Error::invalid(format!(
                        "vortex radius must be > 0 m, got {}",
                        v.radius
                    )));
                }
                if v.ramp_duration < 0.0 {
                    return Err(Error::invalid(format!(
                        "vortex ramp_duration must be >= 0 s, got {}",
                        v.ramp_duration
                    )));
                }
            }
            ForceField::Attractor(a) => {
                check_finite("attractor center", a.center.as_slice())?;
                check_finite("attractor strength and radius", &[a.strength, a.radius])?;
                if a.radius <= 0.0 {
                    return Err(Error::invalid(format!(
                        "attractor radius must be > 0 m, got {}",
                        a.radius
                    )));
                }
            }
        }
        Ok(())
    }

    /// Acceleration at `x` at simulated time `t`.
    #[inline]
    pub fn accel(&self, x: &Vec3, t: f32) -> Vec3 {
        match self {
            ForceField::Vortex(v) => {
                let ramp = if v.ramp_duration > 0.0 {
                    ((t - v.ramp_start) / v.ramp_duration).clamp(0.0, 1.0)
                } else if t >= v.ramp_start {
                    1.0
                } else {
                    0.0
                };
                if ramp == 0.0 {
                    return Vec3::zeros();
                }
                let n = v.axis.normalize();
                let r = x - v.center;
                let radial = r - n * r.dot(&n);
                let d = radial.norm();
                let fall = (-(d / v.radius).powi(2)).exp() * ramp;
                let mut a = n * (v.lift * fall);
                if d > 1e-6 {
                    let er = radial / d;
                    a += n.cross(&er) * (v.swirl * fall) - er * (v.inward * fall);
                }
                a
            }
            ForceField::Attractor(a) => {
                let r = a.center - x;
                let d = r.norm();
                if d < 1e-6 || d >= a.radius {
                    return Vec3::zeros();
                }
                r / d * (a.strength * (1.0 - d / a.radius))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vortex_swirls_counter_clockwise_and_ramps() {
        let f = ForceField::Vortex(Vortex {
            swirl: 2.0,
            inward: 1.0,
            lift: 0.5,
            radius: 1.0,
            ramp_start: 1.0,
            ramp_duration: 2.0,
            ..Default::default()
        });
        let x = Vec3::new(0.5, 0.0, 0.0);
        assert_eq!(f.accel(&x, 0.5), Vec3::zeros());
        let a = f.accel(&x, 3.0);
        let fall = (-0.25f32).exp();
        // y axis, point on +x: counter-clockwise about +y is -z
        assert!(
            (a - Vec3::new(-fall, 0.5 * fall, -2.0 * fall)).norm() < 1e-6,
            "{a}"
        );
        let half = f.accel(&x, 2.0);
        assert!((half - a * 0.5).norm() < 1e-6);
    }
}
