//! The NSB chain: lower tasks move in the null space of higher ones (3.8), one activator each.

use super::task::PrioritisedTask;
use crate::geometry::Vec2;

/// The merged velocity of a chain and which of its higher tasks were active.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChainOutput {
    /// `v_d` (m/s).
    pub velocity: Vec2,
    /// Bit `i` set when `higher[i]` was active.
    pub active: u64,
}

impl ChainOutput {
    /// Whether `higher[i]` was active.
    pub fn is_active(&self, i: usize) -> bool {
        self.active & (1 << i) != 0
    }
}

/// Resolves `v_d = v_1 + N_1 (v_2 + N_2 (... + v_lowest))`.
///
/// `higher` is ordered from the highest priority down (at most 64 tasks); `lowest` is
/// always active. Evaluation runs bottom-up so that each activator sees the velocity the
/// tasks below it ask for (figure 3.3).
pub fn resolve(higher: &[&dyn PrioritisedTask], lowest: &dyn PrioritisedTask) -> ChainOutput {
    debug_assert!(higher.len() <= 64, "at most 64 prioritised tasks");
    let mut velocity = lowest.velocity();
    let mut active = 0u64;
    for (i, task) in higher.iter().enumerate().rev() {
        if task.is_active(velocity) {
            velocity = task.compose(velocity);
            active |= 1 << i;
        }
    }
    ChainOutput { velocity, active }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nsb::{AvoidanceTask, FormationTask, MoveToTargetTask};
    use proptest::prelude::*;

    fn v2() -> impl Strategy<Value = Vec2> {
        (-3.0f64..3.0, -3.0f64..3.0).prop_map(|(x, y)| Vec2::new(x, y))
    }

    proptest! {
        #[test]
        fn jacobian_times_null_space_is_zero_for_every_task(p in v2(), c in v2(), t in v2(), d in 0.05f64..2.0, g in 0.1f64..10.0) {
            let a = AvoidanceTask::new(p, c, d, g, 1.5 * d);
            let e = a.evaluation();
            prop_assert!((e.jacobian * e.null_space_projector()).norm() < 1e-12);
            let m = MoveToTargetTask::new(p, t, g, 1.0);
            let e = m.evaluation();
            prop_assert!((e.jacobian * e.null_space_projector()).norm() < 1e-12);
            let f = FormationTask::new(p, t);
            let e = f.evaluation();
            prop_assert!((e.jacobian * e.null_space_projector()).norm() < 1e-12);
        }

        /// (3.9)-(3.12): the highest active task sees sigma_tilde' = -Lambda sigma_tilde,
        /// whatever the lower tasks ask, including the deadlock push (tangential).
        #[test]
        fn highest_active_task_converges_as_3_12(p in v2(), c in v2(), t in v2(), d in 0.05f64..2.0, g in 0.1f64..10.0, lower in v2()) {
            prop_assume!((p - c).norm() > 1e-3);
            let high = AvoidanceTask::new(p, c, d, g, 1e9);
            let low = FormationTask::new(p, lower);
            let target = MoveToTargetTask::new(p, t, 2.0, 0.7);
            let out = resolve(&[&high, &target], &low);
            // Force the top task active to test the law itself.
            let v = high.compose(target.compose(lower));
            let e = high.evaluation();
            let sigma_dot = e.jacobian * v;
            prop_assert!((sigma_dot - e.gain * e.error()).norm() < 1e-9);
            if out.is_active(0) {
                prop_assert!(((e.jacobian * out.velocity) - e.gain * e.error()).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn integrated_top_task_error_decays_exponentially() {
        // Euler-integrate p' = v_d with the avoidance task active and compare with exp(-lambda t).
        let (c, d, g, h) = (Vec2::zeros(), 0.5, 2.0, 1e-4);
        let mut p = Vec2::new(0.9, 0.1);
        let e0 = d - p.norm();
        for _ in 0..10_000 {
            let high = AvoidanceTask::new(p, c, d, g, 1e9);
            p += high.compose(Vec2::new(0.0, 0.3)) * h;
        }
        let e1 = d - p.norm();
        assert!(
            (e1 - e0 * (-g * 1.0f64).exp()).abs() < 1e-3,
            "{e1} vs {}",
            e0 * (-g * 1.0f64).exp()
        );
    }

    #[test]
    fn inactive_higher_task_leaves_lower_velocity() {
        let high = AvoidanceTask::new(Vec2::zeros(), Vec2::new(5.0, 5.0), 0.5, 1.0, 0.75);
        let low = FormationTask::new(Vec2::zeros(), Vec2::new(0.2, 0.0));
        let out = resolve(&[&high], &low);
        assert_eq!(out.velocity, Vec2::new(0.2, 0.0));
        assert_eq!(out.active, 0);
    }
}
