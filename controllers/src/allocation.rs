//! Omniwheel control allocation: wheel shaft speeds from body velocity and back (thesis 2.5).
//!
//! Derived from the geometry, not copied from (2.12): the thesis scales the translational
//! rows of its forward map by r/3 where the exact inverse of the wheel kinematics needs
//! 2r/3 (erratum in DESIGN.md). Wheel `i` sits at angle `alpha_i` from the body x axis at
//! distance `l`; its drive direction is the CCW tangent, so its rim speed is
//! `-sin(alpha_i) vx + cos(alpha_i) vy + l r`.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Geometry of a three-omniwheel base.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OmniGeometry {
    /// Angle of each wheel's position from the body x axis, CCW (rad).
    pub wheel_angles: [f64; 3],
    /// Distance from the robot centre to each wheel's contact point, `l` (m, > 0).
    pub centre_to_wheel: f64,
    /// Wheel radius `r` (m, > 0).
    pub wheel_radius: f64,
}

/// Body-frame velocity `nu = [vx, vy, r]`: m/s forward, m/s left, rad/s CCW.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyVelocity {
    /// Surge (m/s).
    pub vx: f64,
    /// Sway (m/s).
    pub vy: f64,
    /// Yaw rate (rad/s).
    pub r: f64,
}

/// Why a geometry cannot be allocated.
#[derive(Clone, Debug, PartialEq)]
pub enum AllocationError {
    /// `l` or `r` is not a positive finite number.
    NonPositiveLength,
    /// The wheel directions do not span the plane (e.g. two wheels at the same angle).
    Singular,
}

impl std::fmt::Display for AllocationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NonPositiveLength => write!(f, "wheel radius and centre-to-wheel distance must be positive"),
            Self::Singular => write!(f, "wheel angles do not span the plane: no two wheels may be parallel"),
        }
    }
}

impl std::error::Error for AllocationError {}

/// The allocation matrices of one base: exact inverse pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocation {
    /// Shaft speeds (rad/s) from body velocity: `omega = inverse * nu`.
    inverse: Matrix3<f64>,
    /// Body velocity from shaft speeds: `nu = forward * omega` (the thesis' `T`, exact).
    forward: Matrix3<f64>,
}

impl Allocation {
    /// Builds the allocation from the base geometry.
    pub fn new(g: &OmniGeometry) -> Result<Self, AllocationError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(g.centre_to_wheel) || !ok(g.wheel_radius) {
            return Err(AllocationError::NonPositiveLength);
        }
        let mut inverse = Matrix3::zeros();
        for (i, a) in g.wheel_angles.iter().enumerate() {
            let (s, c) = a.sin_cos();
            inverse[(i, 0)] = -s / g.wheel_radius;
            inverse[(i, 1)] = c / g.wheel_radius;
            inverse[(i, 2)] = g.centre_to_wheel / g.wheel_radius;
        }
        if inverse.determinant().abs() < 1e-9 / g.wheel_radius.powi(3) {
            return Err(AllocationError::Singular);
        }
        let forward = inverse.try_inverse().ok_or(AllocationError::Singular)?;
        Ok(Self { inverse, forward })
    }

    /// Shaft speeds (rad/s, positive drives the rim CCW about the robot centre) for `nu`.
    pub fn wheel_speeds(&self, nu: BodyVelocity) -> [f64; 3] {
        let w = self.inverse * Vector3::new(nu.vx, nu.vy, nu.r);
        [w.x, w.y, w.z]
    }

    /// Body velocity produced by shaft speeds `omega` (rad/s) without slip.
    pub fn body_velocity(&self, omega: [f64; 3]) -> BodyVelocity {
        let v = self.forward * Vector3::from(omega);
        BodyVelocity {
            vx: v.x,
            vy: v.y,
            r: v.z,
        }
    }

    /// The forward matrix `T` (body velocity from shaft speeds).
    pub fn forward_matrix(&self) -> Matrix3<f64> {
        self.forward
    }
}

/// Scales all three shaft speeds by one factor so that none exceeds `max` (rad/s);
/// the direction of motion is kept. Returns the speeds and the factor in (0, 1].
pub fn saturate_wheels(omega: [f64; 3], max: f64) -> ([f64; 3], f64) {
    let peak = omega.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    if peak > max && peak > 0.0 {
        let k = max / peak;
        (omega.map(|w| w * k), k)
    } else {
        (omega, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn thesis_robot() -> OmniGeometry {
        // Wheel A on the body x axis, C at 120 deg, B at 240 deg (thesis figure 2.8).
        OmniGeometry {
            wheel_angles: [0.0, 240f64.to_radians(), 120f64.to_radians()],
            centre_to_wheel: 0.1,
            wheel_radius: 0.02,
        }
    }

    #[test]
    fn forward_matrix_matches_corrected_thesis_2_12() {
        let g = thesis_robot();
        let t = Allocation::new(&g).unwrap().forward_matrix();
        let s3 = 3f64.sqrt() / 2.0;
        // The thesis' T with the 2r/3 erratum on the translational rows.
        let expected = Matrix3::new(
            0.0,
            s3,
            -s3,
            1.0,
            -0.5,
            -0.5,
            0.5 / g.centre_to_wheel,
            0.5 / g.centre_to_wheel,
            0.5 / g.centre_to_wheel,
        ) * (2.0 * g.wheel_radius / 3.0);
        assert!((t - expected).norm() < 1e-12, "{t} vs {expected}");
    }

    #[test]
    fn parallel_wheels_are_refused() {
        let g = OmniGeometry {
            wheel_angles: [0.0, 0.0, PI / 2.0],
            ..thesis_robot()
        };
        assert_eq!(Allocation::new(&g), Err(AllocationError::Singular));
        let g = OmniGeometry {
            wheel_radius: 0.0,
            ..thesis_robot()
        };
        assert_eq!(Allocation::new(&g), Err(AllocationError::NonPositiveLength));
    }

    #[test]
    fn saturation_scales_uniformly() {
        let (w, k) = saturate_wheels([10.0, -5.0, 2.0], 4.8);
        assert!((k - 0.48).abs() < 1e-12);
        assert!((w[0] - 4.8).abs() < 1e-12 && (w[1] + 2.4).abs() < 1e-12);
        assert_eq!(saturate_wheels([1.0, 2.0, 3.0], 4.8), ([1.0, 2.0, 3.0], 1.0));
    }

    proptest! {
        #[test]
        fn allocation_then_forward_kinematics_is_identity(
            a0 in 0.0f64..6.0, d1 in 0.5f64..2.6, d2 in 0.5f64..2.6,
            l in 0.05f64..0.3, r in 0.01f64..0.1,
            vx in -2.0f64..2.0, vy in -2.0f64..2.0, w in -5.0f64..5.0,
        ) {
            let g = OmniGeometry { wheel_angles: [a0, a0 + d1, a0 + d1 + d2], centre_to_wheel: l, wheel_radius: r };
            prop_assume!((d1 + d2) < 2.0 * PI - 0.5);
            let alloc = Allocation::new(&g).unwrap();
            let nu = BodyVelocity { vx, vy, r: w };
            let back = alloc.body_velocity(alloc.wheel_speeds(nu));
            prop_assert!((back.vx - vx).abs() < 1e-9 && (back.vy - vy).abs() < 1e-9 && (back.r - w).abs() < 1e-9);
        }
    }
}
