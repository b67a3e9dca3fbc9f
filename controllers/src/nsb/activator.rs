//! Activation of circle-avoidance tasks (thesis 3.5.3): in range, heading in, ray hits circle.

use crate::geometry::{Vec2, cross};
use serde::{Deserialize, Serialize};

/// Activates a task that keeps the agent out of a circle of `radius` around `centre`.
///
/// Active only if the centre is within `sensing_range`, the velocity points towards the
/// centre (`|theta| < pi/2`), and the ray along the velocity passes closer to the centre
/// than `radius` (3.22-3.23).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CircleActivator {
    /// Circle centre (m).
    pub centre: [f64; 2],
    /// Circle radius, `d_o` or `d_c` (m).
    pub radius: f64,
    /// Sensing range from the agent to the centre (m); the thesis uses 1.5 radius.
    pub sensing_range: f64,
}

impl CircleActivator {
    /// Whether an agent at `p` moving with `v` is on collision course with the circle.
    pub fn is_active(&self, p: Vec2, v: Vec2) -> bool {
        let to_centre = Vec2::from(self.centre) - p;
        let dist = to_centre.norm();
        let speed = v.norm();
        if dist > self.sensing_range || speed <= f64::EPSILON {
            return false;
        }
        // cos(theta) > 0 <=> |theta| < pi/2.
        if to_centre.dot(&v) <= 0.0 {
            return false;
        }
        // Distance from the centre to the ray along v: |to_centre x v| / |v|.
        cross(to_centre, v).abs() / speed < self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn act() -> CircleActivator {
        CircleActivator {
            centre: [1.0, 0.0],
            radius: 0.5,
            sensing_range: 0.75,
        }
    }

    #[test]
    fn inactive_out_of_sensing_range() {
        assert!(!act().is_active(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0)));
    }

    #[test]
    fn active_when_ray_enters_circle() {
        assert!(act().is_active(Vec2::new(0.4, 0.0), Vec2::new(1.0, 0.3)));
    }

    #[test]
    fn inactive_when_ray_misses_or_points_away() {
        assert!(!act().is_active(Vec2::new(0.4, 0.0), Vec2::new(0.1, 1.0)));
        assert!(!act().is_active(Vec2::new(0.4, 0.0), Vec2::new(-1.0, 0.0)));
        assert!(!act().is_active(Vec2::new(0.4, 0.0), Vec2::zeros()));
    }

    #[test]
    fn perpendicular_velocity_is_not_theta_below_half_pi() {
        assert!(!act().is_active(Vec2::new(0.6, 0.0), Vec2::new(0.0, 1.0)));
    }
}
