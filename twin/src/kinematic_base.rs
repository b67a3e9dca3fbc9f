//! The `kinematic` plant: `x' = u` with the speed saturation of the thesis' simulations.
//!
//! The command is held for each step (zero-order hold), so integration over a step is
//! exact: the position moves by `u dt` and the yaw by `r dt`.

use crate::planar_state::PlanarState;
use std::f64::consts::{PI, TAU};

/// A holonomic base that follows a world-frame velocity command instantly, up to a limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicBase {
    state: PlanarState,
    speed_limit: f64,
}

impl KinematicBase {
    /// A base at `(x, y, psi)` (m, m, rad) whose travel speed saturates at `speed_limit`
    /// (m/s; `f64::INFINITY` disables saturation).
    pub fn new(x: f64, y: f64, psi: f64, speed_limit: f64) -> Self {
        Self {
            state: PlanarState {
                x,
                y,
                psi: wrap(psi),
                ..Default::default()
            },
            speed_limit,
        }
    }

    /// Sets the command: world velocity (m/s) and yaw rate (rad/s). The travel speed is
    /// scaled down to the limit, keeping its direction.
    pub fn command(&mut self, vx: f64, vy: f64, r: f64) {
        let speed = vx.hypot(vy);
        let k = if speed > self.speed_limit && speed > 0.0 {
            self.speed_limit / speed
        } else {
            1.0
        };
        self.state.vx = vx * k;
        self.state.vy = vy * k;
        self.state.r = r;
    }

    /// Advances by `dt` (s) under the held command.
    pub fn step(&mut self, dt: f64) {
        self.state.x += self.state.vx * dt;
        self.state.y += self.state.vy * dt;
        self.state.psi = wrap(self.state.psi + self.state.r * dt);
    }

    /// The current state.
    pub fn state(&self) -> PlanarState {
        self.state
    }
}

/// Wraps a yaw (rad) to (-pi, pi].
pub(crate) fn wrap(a: f64) -> f64 {
    // A step turns by far less than a turn: the remainder (slow) is rarely needed.
    if a > -PI && a <= PI {
        return a;
    }
    if a > PI && a <= PI + TAU {
        // Exact (Sterbenz): `a` lies within a factor of two of TAU.
        return a - TAU;
    }
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_held_command_exactly() {
        let mut b = KinematicBase::new(0.0, 0.0, 0.0, f64::INFINITY);
        b.command(0.3, -0.4, 0.1);
        for _ in 0..100 {
            b.step(0.01);
        }
        let s = b.state();
        assert!((s.x - 0.3).abs() < 1e-12 && (s.y + 0.4).abs() < 1e-12 && (s.psi - 0.1).abs() < 1e-12);
    }

    #[test]
    fn saturates_speed_keeping_direction() {
        let mut b = KinematicBase::new(0.0, 0.0, 0.0, 1.0);
        b.command(3.0, 4.0, 0.0);
        let s = b.state();
        assert!((s.vx - 0.6).abs() < 1e-12 && (s.vy - 0.8).abs() < 1e-12);
    }
}
