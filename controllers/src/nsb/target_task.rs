//! Move-to-target task (3.18-3.21), saturated to the robot's speed (3.5.3).

use super::task::{PrioritisedTask, TaskEvaluation};
use crate::geometry::{Vec2, saturate};
use nalgebra::{Matrix2, Vector2};

/// `sigma = p`, `sigma_d = p_t`, `J = I`; output saturated to `speed_limit`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MoveToTargetTask {
    eval: TaskEvaluation<2>,
    speed_limit: f64,
}

impl MoveToTargetTask {
    /// An agent at `position` (m) going to `target` (m) with gain `gain` (1/s, both axes)
    /// and output speed at most `speed_limit` (m/s).
    pub fn new(position: Vec2, target: Vec2, gain: f64, speed_limit: f64) -> Self {
        let eval = TaskEvaluation {
            value: position,
            desired: target,
            desired_rate: Vector2::zeros(),
            jacobian: Matrix2::identity(),
            gain: Matrix2::from_diagonal_element(gain),
        };
        Self { eval, speed_limit }
    }

    /// The task evaluation.
    pub fn evaluation(&self) -> &TaskEvaluation<2> {
        &self.eval
    }
}

impl PrioritisedTask for MoveToTargetTask {
    fn is_active(&self, _lower: Vec2) -> bool {
        true
    }

    fn velocity(&self) -> Vec2 {
        saturate(self.eval.velocity(), self.speed_limit)
    }

    fn null_space_projector(&self) -> Matrix2<f64> {
        self.eval.null_space_projector()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_near_and_saturated_far() {
        let near = MoveToTargetTask::new(Vec2::zeros(), Vec2::new(0.1, 0.0), 8.0, 1.0);
        assert!((near.velocity() - Vec2::new(0.8, 0.0)).norm() < 1e-12);
        let far = MoveToTargetTask::new(Vec2::zeros(), Vec2::new(3.0, 4.0), 8.0, 1.0);
        assert!((far.velocity() - Vec2::new(0.6, 0.8)).norm() < 1e-12);
    }
}
