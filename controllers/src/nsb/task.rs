//! The task abstraction: value, Jacobian, desired value, gain, pseudo-inverse, projector.

use crate::geometry::Vec2;
use nalgebra::{Matrix2, SMatrix, SVector};

/// One task function `sigma = f(p)` of dimension `M`, evaluated at the agent's position
/// `p` in the plane (thesis 3.1-3.7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskEvaluation<const M: usize> {
    /// `sigma`, the task value.
    pub value: SVector<f64, M>,
    /// `sigma_d`, the desired value.
    pub desired: SVector<f64, M>,
    /// `d sigma_d / dt`, the desired rate (feed-forward).
    pub desired_rate: SVector<f64, M>,
    /// `J = d sigma / d p` (M x 2).
    pub jacobian: SMatrix<f64, M, 2>,
    /// `Lambda`, positive definite (M x M).
    pub gain: SMatrix<f64, M, M>,
}

impl<const M: usize> TaskEvaluation<M> {
    /// `sigma_tilde = sigma_d - sigma`.
    pub fn error(&self) -> SVector<f64, M> {
        self.desired - self.value
    }

    /// `J^+ = J^T (J J^T)^-1` (3.4); `None` when `J` has no full row rank.
    pub fn pseudo_inverse(&self) -> Option<SMatrix<f64, 2, M>> {
        let jt = self.jacobian.transpose();
        (self.jacobian * jt).try_inverse().map(|inv| jt * inv)
    }

    /// The task velocity `v = J^+ (sigma_d' + Lambda sigma_tilde)` (3.6); zero if singular.
    pub fn velocity(&self) -> Vec2 {
        self.pseudo_inverse().map_or_else(Vec2::zeros, |pinv| {
            pinv * (self.desired_rate + self.gain * self.error())
        })
    }

    /// The null-space projector `N = I - J^+ J` (3.7); identity if singular.
    pub fn null_space_projector(&self) -> Matrix2<f64> {
        self.pseudo_inverse()
            .map_or_else(Matrix2::identity, |pinv| Matrix2::identity() - pinv * self.jacobian)
    }
}

/// A task placed in an NSB chain, with its own activator (thesis 3.3, figure 3.3).
pub trait PrioritisedTask {
    /// Whether the task takes part, given the velocity the lower-priority tasks ask for.
    fn is_active(&self, lower: Vec2) -> bool;

    /// This task's own velocity `v_i` (m/s).
    fn velocity(&self) -> Vec2;

    /// The projector onto this task's null space.
    fn null_space_projector(&self) -> Matrix2<f64>;

    /// Merges the lower tasks' velocity: `v_i + N_i lower` (3.8).
    fn compose(&self, lower: Vec2) -> Vec2 {
        self.velocity() + self.null_space_projector() * lower
    }
}
