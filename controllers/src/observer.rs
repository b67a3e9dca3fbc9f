//! Corrector-predictor pose observer of thesis 2.6, with dead reckoning between measurements.
//!
//! Corrector: `eta_hat = eta_bar + h K (y - eta_bar)`; predictor:
//! `eta_bar(next) = eta_hat + dt R(psi) nu`. The predictor integrates over the time that
//! really elapsed (the agent's clock is injected), so a late tick is not mistaken for a
//! nominal one; the corrector is skipped when no camera pose arrived.

use crate::geometry::{Pose2, Vec2, wrap_angle};
use serde::{Deserialize, Serialize};

/// Observer gains `K_pos = diag(k_pos, k_pos, k_heading)` (1/s). With the nominal period
/// `h`, the corrector weight `h k` must lie in (0, 1]; `h k = 1` trusts the camera fully.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObserverGains {
    /// Position gain (1/s, > 0).
    pub k_pos: f64,
    /// Heading gain (1/s, > 0).
    pub k_heading: f64,
}

/// The corrector-predictor observer of one robot.
#[derive(Clone, Debug)]
pub struct PoseObserver {
    gains: ObserverGains,
    period: f64,
    predicted: Pose2,
    estimate: Pose2,
    velocity: Vec2,
    yaw_rate: f64,
    last_time: Option<f64>,
}

impl PoseObserver {
    /// An observer starting at `initial`, for an agent ticking with nominal period `period` (s).
    pub fn new(initial: Pose2, gains: ObserverGains, period: f64) -> Self {
        Self {
            gains,
            period,
            predicted: initial,
            estimate: initial,
            velocity: Vec2::zeros(),
            yaw_rate: 0.0,
            last_time: None,
        }
    }

    /// Runs predictor then corrector at time `t` (s): dead-reckons from the last estimate
    /// with the last commanded world velocity, then blends in `measurement` if present.
    pub fn update(&mut self, t: f64, measurement: Option<Pose2>) -> Pose2 {
        let dt = self.last_time.map_or(0.0, |last| (t - last).max(0.0));
        self.last_time = Some(t);
        let p = self.estimate.position() + self.velocity * dt;
        self.predicted = Pose2::new(p.x, p.y, self.estimate.psi + self.yaw_rate * dt);
        self.estimate = match measurement {
            Some(y) => {
                let wp = (self.period * self.gains.k_pos).clamp(0.0, 1.0);
                let wh = (self.period * self.gains.k_heading).clamp(0.0, 1.0);
                let e = y.position() - self.predicted.position();
                let eh = wrap_angle(y.psi - self.predicted.psi);
                Pose2::new(
                    self.predicted.x + wp * e.x,
                    self.predicted.y + wp * e.y,
                    self.predicted.psi + wh * eh,
                )
            }
            None => self.predicted,
        };
        self.estimate
    }

    /// Records the world velocity (m/s) and yaw rate (rad/s) just commanded, for the predictor.
    pub fn set_command(&mut self, velocity: Vec2, yaw_rate: f64) {
        self.velocity = velocity;
        self.yaw_rate = yaw_rate;
    }

    /// The latest corrected estimate.
    pub fn estimate(&self) -> Pose2 {
        self.estimate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GAINS: ObserverGains = ObserverGains {
        k_pos: 5.0,
        k_heading: 5.0,
    };

    #[test]
    fn dead_reckons_without_measurement() {
        let mut o = PoseObserver::new(Pose2::new(0.0, 0.0, 0.0), GAINS, 0.1);
        o.update(0.0, None);
        o.set_command(Vec2::new(0.1, -0.2), 0.5);
        let e = o.update(0.3, None);
        assert!((e.x - 0.03).abs() < 1e-12 && (e.y + 0.06).abs() < 1e-12 && (e.psi - 0.15).abs() < 1e-12);
    }

    #[test]
    fn corrector_error_decays_geometrically_with_weight_h_k() {
        let mut o = PoseObserver::new(Pose2::new(1.0, 0.0, 0.0), GAINS, 0.1);
        let truth = Pose2::new(0.0, 0.0, 0.0);
        let mut err = 1.0;
        for k in 0..10 {
            let e = o.update(k as f64 * 0.1, Some(truth));
            // eta_tilde(k+1) = (1 - h k_pos) eta_tilde(k), the discrete form of (2.21).
            err *= 0.5;
            assert!((e.x - err).abs() < 1e-12, "step {k}: {} vs {err}", e.x);
        }
    }

    #[test]
    fn heading_correction_takes_the_short_way_round() {
        let mut o = PoseObserver::new(Pose2::new(0.0, 0.0, 3.1), GAINS, 0.1);
        let e = o.update(0.0, Some(Pose2::new(0.0, 0.0, -3.1)));
        // Halfway along the short arc across +-pi, not through zero.
        assert!(e.psi.abs() > 3.1, "{}", e.psi);
    }

    #[test]
    fn full_weight_trusts_the_camera() {
        let mut o = PoseObserver::new(
            Pose2::default(),
            ObserverGains {
                k_pos: 10.0,
                k_heading: 10.0,
            },
            0.1,
        );
        let y = Pose2::new(0.3, -0.2, 0.4);
        assert_eq!(o.update(0.0, Some(y)), y);
    }
}
