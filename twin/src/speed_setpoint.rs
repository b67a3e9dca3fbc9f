//! What a drive's own speed controller makes of a set speed before it regulates to it.
//!
//! The Robotino's firmware takes its motor set speeds in whole steps of 27 rpm
//! (2.8274 rad/s at the motor) and drops the remainder: on the gray-surface logs the
//! speed each wheel settles at is `0.983 q floor(|set| / q) - 6.95 rad/s per A of motor
//! current` with a spread of 0.31 rad/s, against 0.89 rad/s for any line in the set speed
//! itself (`docs/lab-logs.md`, "The drive's set-speed steps"). A controller that knows its
//! drive can ask [`SpeedSetpoint::regulated`] what the wheel will be held at.

/// A drive's rule from the set speed it is sent to the speed its loop holds.
pub trait SpeedSetpoint {
    /// The speed the drive regulates to for a set speed `set` (same unit and sign as `set`).
    fn regulated(&self, set: f64) -> f64;
}

/// Set speeds taken in whole steps, the remainder dropped (toward zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointSteps {
    /// One step (the set speed's unit, > 0), or 0 for a drive that takes any speed.
    pub step: f64,
}

/// A set speed this close to a whole step (relative) counts as on it: a speed computed as
/// `k q` in floating point may land a rounding error below `k q`.
const ON_STEP: f64 = 1e-9;

impl SpeedSetpoint for SetpointSteps {
    fn regulated(&self, set: f64) -> f64 {
        if self.step.is_nan() || self.step <= 0.0 || !set.is_finite() {
            return set;
        }
        let x = set.abs() / self.step;
        let mut steps = x.floor();
        if x - steps > 1.0 - ON_STEP * x.max(1.0) {
            steps += 1.0;
        }
        // Never above the set speed: a step snapped up is the set speed itself.
        (steps * self.step).min(set.abs()).copysign(set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const Q: f64 = 2.827_433_388_230_814; // 27 rpm in rad/s

    #[test]
    fn set_speeds_drop_to_the_step_below_toward_zero() {
        let s = SetpointSteps { step: Q };
        // The gray runs' commands either side of the 13th and 14th steps (motor side).
        assert_eq!(s.regulated(36.25), 12.0 * Q);
        assert_eq!(s.regulated(37.59), 13.0 * Q);
        assert_eq!(s.regulated(39.39), 13.0 * Q);
        assert_eq!(s.regulated(39.85), 14.0 * Q);
        assert_eq!(s.regulated(-39.85), -14.0 * Q);
        // Below one step the wheel is not driven at all: the drive's dead zone.
        assert_eq!(s.regulated(2.8), 0.0);
        assert_eq!(s.regulated(-2.8), 0.0);
    }

    #[test]
    fn a_speed_computed_as_a_whole_step_stays_on_it() {
        let s = SetpointSteps { step: Q };
        for k in 1..200 {
            let set = k as f64 * Q;
            assert_eq!(s.regulated(set), set, "step {k}");
            assert_eq!(s.regulated(-set), -set, "step -{k}");
        }
    }

    #[test]
    fn no_step_and_non_finite_speeds_pass_through() {
        assert_eq!(SetpointSteps { step: 0.0 }.regulated(37.59), 37.59);
        let s = SetpointSteps { step: Q };
        // At the edge of what a float holds: finite, never above the set speed.
        let top = s.regulated(f64::MAX);
        assert!(top.is_finite() && top <= f64::MAX && top > 0.999 * f64::MAX, "{top}");
        assert!(s.regulated(f64::NAN).is_nan());
        assert_eq!(s.regulated(f64::INFINITY), f64::INFINITY);
    }
}
