//! One wheel's actuator: takes a command, feels the floor's load, turns the shaft.

/// What an actuator reports each step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ActuatorState {
    /// The command in the actuator's own units (servo table units, or wheel rad/s).
    pub command: f64,
    /// Wheel shaft speed (rad/s).
    pub shaft_speed: f64,
    /// Motor current (A); zero for servos, which do not model it.
    pub current: f64,
    /// Applied voltage (V); zero for servos.
    pub voltage: f64,
}

/// A wheel actuator stepped by the physics at its fixed rate.
pub trait WheelActuator: Send + Sync {
    /// Sets the command (held until the next call).
    fn set_command(&mut self, command: f64);

    /// Advances by `dt` (s) against `load_torque` (N m at the wheel, opposing positive
    /// rotation when positive) and returns the new shaft speed (rad/s).
    fn step(&mut self, dt: f64, load_torque: f64) -> f64;

    /// The current state.
    fn state(&self) -> ActuatorState;
}
