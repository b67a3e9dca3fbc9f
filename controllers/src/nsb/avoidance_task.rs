//! Keep-out-of-a-circle task: obstacle (3.13-3.17), closest agent (5.1-5.2), group (6.2).

use super::activator::CircleActivator;
use super::task::{PrioritisedTask, TaskEvaluation};
use crate::geometry::{Vec2, cross, perp};
use nalgebra::{Matrix1, Matrix2, RowVector2, Vector1};
use serde::{Deserialize, Serialize};

/// Parameters of an avoidance behaviour.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AvoidanceParams {
    /// Safe distance `d_o` / `d_c` from the centre (m, > 0).
    pub distance: f64,
    /// Gain `lambda` (1/s, > 0).
    pub gain: f64,
    /// Sensing range as a multiple of `distance` (thesis: 1.5).
    pub sensing_factor: f64,
}

/// If the lower tasks ask to go (almost) straight at the centre, their projection on the
/// tangent vanishes and the agent would stop on the circle (3.5.3). Below this fraction of
/// the lower speed the task adds a tangential push of this fraction instead.
pub const MIN_TANGENTIAL_FRACTION: f64 = 0.1;

/// `sigma = |p - c|`, `sigma_d = d`, `J = (p - c)^T / |p - c|`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AvoidanceTask {
    position: Vec2,
    activator: CircleActivator,
    eval: TaskEvaluation<1>,
}

impl AvoidanceTask {
    /// The task for an agent at `position` (m) keeping `distance` (m) from `centre` (m)
    /// with `gain` (1/s), sensing up to `sensing_range` (m).
    pub fn new(position: Vec2, centre: Vec2, distance: f64, gain: f64, sensing_range: f64) -> Self {
        let offset = position - centre;
        let dist = offset.norm();
        // At the centre itself the direction is undefined; pick +x so the agent is pushed out.
        let dir = if dist > 1e-12 { offset / dist } else { Vec2::x() };
        let eval = TaskEvaluation {
            value: Vector1::new(dist),
            desired: Vector1::new(distance),
            desired_rate: Vector1::zeros(),
            jacobian: RowVector2::new(dir.x, dir.y),
            gain: Matrix1::new(gain),
        };
        let activator = CircleActivator {
            centre: [centre.x, centre.y],
            radius: distance,
            sensing_range,
        };
        Self {
            position,
            activator,
            eval,
        }
    }

    /// The task with parameters from `params`.
    pub fn with_params(position: Vec2, centre: Vec2, params: &AvoidanceParams) -> Self {
        Self::new(
            position,
            centre,
            params.distance,
            params.gain,
            params.distance * params.sensing_factor,
        )
    }

    /// The task evaluation (value, Jacobian, gains).
    pub fn evaluation(&self) -> &TaskEvaluation<1> {
        &self.eval
    }
}

impl PrioritisedTask for AvoidanceTask {
    fn is_active(&self, lower: Vec2) -> bool {
        self.activator.is_active(self.position, lower)
    }

    fn velocity(&self) -> Vec2 {
        self.eval.velocity()
    }

    fn null_space_projector(&self) -> Matrix2<f64> {
        self.eval.null_space_projector()
    }

    fn compose(&self, lower: Vec2) -> Vec2 {
        let projected = self.null_space_projector() * lower;
        let speed = lower.norm();
        if projected.norm() >= MIN_TANGENTIAL_FRACTION * speed {
            return self.velocity() + projected;
        }
        // Degenerate case: heading straight at the centre. Slide along the tangent on the
        // side the lower velocity already leans to (CCW when exactly aligned), deterministically.
        let radial = self.eval.jacobian.transpose();
        let tangent = perp(radial);
        let side = if cross(radial, lower) < 0.0 { -1.0 } else { 1.0 };
        self.velocity() + tangent * (side * MIN_TANGENTIAL_FRACTION * speed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_points_to_the_circle_surface() {
        // Outside the circle the task pulls onto it (thesis figure 3.6).
        let t = AvoidanceTask::new(Vec2::new(0.7, 0.0), Vec2::zeros(), 0.5, 1.0, 0.75);
        assert!((t.velocity() - Vec2::new(-0.2, 0.0)).norm() < 1e-12);
        let inside = AvoidanceTask::new(Vec2::new(0.3, 0.0), Vec2::zeros(), 0.5, 1.0, 0.75);
        assert!((inside.velocity() - Vec2::new(0.2, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn null_space_is_the_tangent() {
        let t = AvoidanceTask::new(Vec2::new(0.0, 0.5), Vec2::zeros(), 0.5, 1.0, 0.75);
        let v = t.compose(Vec2::new(1.0, -1.0));
        assert!((v - Vec2::new(1.0, 0.0)).norm() < 1e-12, "{v}");
    }

    #[test]
    fn straight_at_centre_does_not_stop() {
        // Regression for the deadlock of 3.5.3: the projection is zero, the agent must slide.
        let t = AvoidanceTask::new(Vec2::new(-0.5, 0.0), Vec2::zeros(), 0.5, 1.0, 0.75);
        let v = t.compose(Vec2::new(1.0, 0.0));
        assert!(v.norm() > 0.05, "{v}");
        assert!(v.x.abs() < 1e-12, "no radial motion on the circle: {v}");
    }
}
