//! Planar poses, rotations and angle wrapping in the world frame (x right, y up, yaw CCW).

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// A 2-D vector in metres (positions) or metres per second (velocities).
pub type Vec2 = Vector2<f64>;

/// Wraps an angle to (-pi, pi] (rad). Non-finite input is returned unchanged.
pub fn wrap_angle(angle: f64) -> f64 {
    // Most angles are already in range, or one turn out: the remainder (slow) is rarely needed.
    if angle > -PI && angle <= PI {
        return angle;
    }
    if angle > PI && angle <= PI + TAU {
        // Exact (Sterbenz): `angle` lies within a factor of two of TAU.
        return angle - TAU;
    }
    let w = angle.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// The rotation `R(psi)` from the body frame to the world frame (thesis 2.4, planar part).
pub fn rotation(psi: f64) -> Matrix2<f64> {
    let (s, c) = psi.sin_cos();
    Matrix2::new(c, -s, s, c)
}

/// Rotates a world-frame vector into the body frame of a robot with yaw `psi` (rad).
pub fn world_to_body(psi: f64, v: Vec2) -> Vec2 {
    rotation(psi).transpose() * v
}

/// Rotates a body-frame vector into the world frame for a robot with yaw `psi` (rad).
pub fn body_to_world(psi: f64, v: Vec2) -> Vec2 {
    rotation(psi) * v
}

/// The 2-D cross product `a.x * b.y - a.y * b.x` (positive when `b` is CCW of `a`).
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The vector rotated by +90 degrees.
pub fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// Scales `v` down so that its norm is at most `limit` (m/s); direction is kept.
pub fn saturate(v: Vec2, limit: f64) -> Vec2 {
    let n = v.norm();
    if n > limit && n > 0.0 { v * (limit / n) } else { v }
}

/// A planar pose: position (m) and yaw `psi` (rad, wrapped to (-pi, pi]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    /// World x (m).
    pub x: f64,
    /// World y (m).
    pub y: f64,
    /// Yaw from the world x axis, counter-clockwise (rad).
    pub psi: f64,
}

impl Pose2 {
    /// A pose from position (m) and yaw (rad); the yaw is wrapped.
    pub fn new(x: f64, y: f64, psi: f64) -> Self {
        Self {
            x,
            y,
            psi: wrap_angle(psi),
        }
    }

    /// The position (m).
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn wrap_keeps_pi_and_maps_minus_pi_to_pi() {
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert_eq!(wrap_angle(0.0), 0.0);
    }

    #[test]
    fn rotation_of_quarter_turn_maps_x_to_y() {
        let v = body_to_world(PI / 2.0, Vec2::new(1.0, 0.0));
        assert!((v - Vec2::new(0.0, 1.0)).norm() < 1e-15);
    }

    proptest! {
        #[test]
        fn wrapped_angle_is_in_range_and_equivalent(a in -100.0f64..100.0) {
            let w = wrap_angle(a);
            prop_assert!(w > -PI && w <= PI);
            prop_assert!(((a - w) / TAU - ((a - w) / TAU).round()).abs() < 1e-9);
        }

        #[test]
        fn wrap_shortcut_leaves_angles_in_range_untouched(a in -PI..=PI) {
            prop_assume!(a > -PI);
            prop_assert_eq!(wrap_angle(a), a);
            // One turn out comes back to the same angle, up to the rounding of `a + TAU`.
            prop_assert!((wrap_angle(a + TAU) - a).abs() < 1e-15);
        }

        #[test]
        fn rotation_is_orthonormal_and_inverts(psi in -10.0f64..10.0, x in -5.0f64..5.0, y in -5.0f64..5.0) {
            let r = rotation(psi);
            prop_assert!((r.transpose() * r - Matrix2::identity()).norm() < 1e-12);
            prop_assert!((r.determinant() - 1.0).abs() < 1e-12);
            let v = Vec2::new(x, y);
            prop_assert!((world_to_body(psi, body_to_world(psi, v)) - v).norm() < 1e-12);
        }

        #[test]
        fn saturation_never_exceeds_limit_and_keeps_direction(x in -5.0f64..5.0, y in -5.0f64..5.0, l in 0.01f64..3.0) {
            let v = Vec2::new(x, y);
            let s = saturate(v, l);
            prop_assert!(s.norm() <= l + 1e-12);
            prop_assert!(cross(v, s).abs() < 1e-9);
        }
    }
}
