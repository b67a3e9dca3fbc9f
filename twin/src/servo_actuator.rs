//! Continuous servo: command -> table (dead band) -> first-order lag -> saturation.

use crate::actuator::{ActuatorState, WheelActuator};
use crate::servo_table::ServoTable;

/// A continuous servo. Its internal position loop is stiff, so the floor's load does not
/// slow it (the wheel slips instead when traction saturates).
#[derive(Debug, Clone)]
pub struct ServoActuator {
    table: ServoTable,
    time_constant: f64,
    max_speed: f64,
    gain: f64,
    command: f64,
    speed: f64,
    /// `(command, target)` and `(dt, decay)` of the last step: commands change at the
    /// controller's 10 Hz, the physics steps at 1 kHz.
    target_cache: (f64, f64),
    decay_cache: (f64, f64),
}

impl ServoActuator {
    /// A servo following `table` scaled by `gain` (1 nominal) with lag `time_constant` (s)
    /// and saturation `max_speed` (rad/s).
    pub fn new(table: ServoTable, time_constant: f64, max_speed: f64, gain: f64) -> Self {
        Self {
            table,
            time_constant,
            max_speed,
            gain,
            command: 0.0,
            speed: 0.0,
            target_cache: (0.0, 0.0),
            decay_cache: (0.0, 1.0),
        }
    }
}

impl WheelActuator for ServoActuator {
    fn set_command(&mut self, command: f64) {
        self.command = command;
    }

    fn step(&mut self, dt: f64, _load_torque: f64) -> f64 {
        if self.target_cache.0 != self.command {
            let target = self
                .table
                .speed(self.command, self.gain)
                .clamp(-self.max_speed, self.max_speed);
            self.target_cache = (self.command, target);
        }
        if self.decay_cache.0 != dt {
            // Exact solution of the first-order lag over the step, stable for any dt.
            self.decay_cache = (dt, (-dt / self.time_constant).exp());
        }
        let (target, a) = (self.target_cache.1, self.decay_cache.1);
        self.speed = target + (self.speed - target) * a;
        self.speed
    }

    fn state(&self) -> ActuatorState {
        ActuatorState {
            command: self.command,
            shaft_speed: self.speed,
            current: 0.0,
            voltage: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn servo() -> ServoActuator {
        let t = ServoTable::new(vec![[0.0, 0.0], [4.0, 0.0], [10.0, 2.75], [20.0, 4.8]]).unwrap();
        ServoActuator::new(t, 0.05, 4.8, 1.0)
    }

    #[test]
    fn steady_state_follows_the_table() {
        let mut s = servo();
        s.set_command(10.0);
        for _ in 0..2000 {
            s.step(0.001, 0.0);
        }
        assert!((s.state().shaft_speed - 2.75).abs() < 1e-9);
        s.set_command(-30.0);
        for _ in 0..2000 {
            s.step(0.001, 0.0);
        }
        assert!((s.state().shaft_speed + 4.8).abs() < 1e-9, "saturates");
    }

    #[test]
    fn step_response_reaches_63_percent_at_the_time_constant() {
        let mut s = servo();
        s.set_command(20.0);
        for _ in 0..50 {
            s.step(0.001, 0.0);
        }
        let frac = s.state().shaft_speed / 4.8;
        assert!((frac - (1.0 - (-1.0f64).exp())).abs() < 1e-9, "{frac}");
    }

    #[test]
    fn below_the_dead_band_nothing_turns() {
        let mut s = servo();
        s.set_command(3.9);
        for _ in 0..1000 {
            s.step(0.001, 0.0);
        }
        assert_eq!(s.state().shaft_speed, 0.0);
    }
}
