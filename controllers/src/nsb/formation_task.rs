//! Formation plus mission velocity as the lowest NSB task (thesis 5.2, 5.6).

use super::task::{PrioritisedTask, TaskEvaluation};
use crate::geometry::Vec2;
use nalgebra::Matrix2;

/// Follows `tau_i = u_i + v(t)`: `J = I` with the velocity as the desired rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FormationTask {
    eval: TaskEvaluation<2>,
}

impl FormationTask {
    /// The task asking for `velocity` (m/s) at `position` (m).
    pub fn new(position: Vec2, velocity: Vec2) -> Self {
        let eval = TaskEvaluation {
            value: position,
            desired: position,
            desired_rate: velocity,
            jacobian: Matrix2::identity(),
            gain: Matrix2::zeros(),
        };
        Self { eval }
    }

    /// The task evaluation.
    pub fn evaluation(&self) -> &TaskEvaluation<2> {
        &self.eval
    }
}

impl PrioritisedTask for FormationTask {
    fn is_active(&self, _lower: Vec2) -> bool {
        true
    }

    fn velocity(&self) -> Vec2 {
        self.eval.velocity()
    }

    fn null_space_projector(&self) -> Matrix2<f64> {
        self.eval.null_space_projector()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_its_velocity_through() {
        let t = FormationTask::new(Vec2::new(1.0, 2.0), Vec2::new(0.3, -0.1));
        assert_eq!(t.velocity(), Vec2::new(0.3, -0.1));
        assert!(t.null_space_projector().norm() < 1e-15);
    }
}
