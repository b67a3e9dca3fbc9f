//! DC motor with gearbox and a PI speed loop (the Robotino's drive).
//!
//! `L di/dt = u - R i - k_e w_m`, `J dw_m/dt = k_t i - b w_m - tau_load / N`, with
//! `u = clamp(kp e + ki int e, +-V)` on the motor speed error and anti-windup. The
//! electrical part is integrated exactly over each internal substep (it is stiff: L/R is
//! 1.5 ms for the Robotino), the mechanical part semi-implicitly. A command reaches the
//! loop `command_delay` after it is set (the Robotino's logs show 0.107 s from a
//! set-speed change to the first motion; `omnitwin calibrate` reads it off them), in the
//! drive's own set-speed steps (`set_speed_step`, [`crate::speed_setpoint`]), less
//! `current_droop` times the motor current (low-passed over 20 ms): the Robotino's wheels
//! fall short under load in proportion to the current, by more than its P loop alone
//! leaves (docs/lab-logs.md).

use crate::actuator::{ActuatorState, WheelActuator};
use crate::profile::DcMotorParams;
use crate::speed_setpoint::{SetpointSteps, SpeedSetpoint};
use std::collections::VecDeque;

/// Internal substeps per physics step; the loop is stiff at the motor side.
const SUBSTEPS: usize = 10;

/// The low-pass of the current the set-speed droop acts through (s).
const DROOP_TIME_CONSTANT: f64 = 0.02;

/// A DC motor drive commanded in wheel shaft speed (rad/s).
#[derive(Debug, Clone)]
pub struct DcMotorActuator {
    p: DcMotorParams,
    command: f64,
    motor_speed: f64,
    current: f64,
    /// The current low-passed for the set-speed droop (A).
    droop_current: f64,
    voltage: f64,
    integral: f64,
    /// Time since the drive was made (s).
    clock: f64,
    /// Commands on their way to the loop: (due time, wheel speed).
    pending: VecDeque<(f64, f64)>,
}

impl DcMotorActuator {
    /// A drive at rest.
    pub fn new(p: DcMotorParams) -> Self {
        Self {
            p,
            command: 0.0,
            motor_speed: 0.0,
            current: 0.0,
            droop_current: 0.0,
            voltage: 0.0,
            integral: 0.0,
            clock: 0.0,
            pending: VecDeque::new(),
        }
    }
}

impl WheelActuator for DcMotorActuator {
    fn set_command(&mut self, command: f64) {
        let command = command.clamp(-self.p.max_shaft_speed, self.p.max_shaft_speed);
        let steps = SetpointSteps {
            step: self.p.set_speed_step,
        };
        let command = steps.regulated(command * self.p.gear_ratio) / self.p.gear_ratio;
        if self.p.command_delay > 0.0 {
            self.pending.push_back((self.clock + self.p.command_delay, command));
        } else {
            self.command = command;
        }
    }

    fn step(&mut self, dt: f64, load_torque: f64) -> f64 {
        let p = &self.p;
        let h = dt / SUBSTEPS as f64;
        let load = load_torque / p.gear_ratio;
        let decay = (-h * p.resistance / p.inductance).exp();
        let droop_gain = (h / DROOP_TIME_CONSTANT).min(1.0);
        for _ in 0..SUBSTEPS {
            self.clock += h;
            while let Some(&(due, c)) = self.pending.front() {
                if due > self.clock + 1e-12 {
                    break;
                }
                self.command = c;
                self.pending.pop_front();
            }
            self.droop_current += (self.current - self.droop_current) * droop_gain;
            let sag = (p.current_droop * self.droop_current.abs()).min((self.command * p.gear_ratio).abs());
            let target = self.command * p.gear_ratio - sag * self.command.signum();
            let e = target - self.motor_speed;
            let raw = p.speed_feedforward * target + p.speed_kp * e + p.speed_ki * (self.integral + e * h);
            let u = raw.clamp(-p.supply_voltage, p.supply_voltage);
            // Anti-windup: integrate only while not pushing further into saturation.
            if raw == u || raw.signum() != e.signum() {
                self.integral += e * h;
            }
            self.voltage = u;
            let i_ss = (u - p.back_emf_constant * self.motor_speed) / p.resistance;
            self.current = i_ss + (self.current - i_ss) * decay;
            let torque = p.torque_constant * self.current - load;
            let free = (self.motor_speed * p.rotor_inertia + torque * h) / (p.rotor_inertia + p.viscous_friction * h);
            // Dry friction opposes motion and can at most stop the rotor within the substep.
            let stop = p.coulomb_friction * h / (p.rotor_inertia + p.viscous_friction * h);
            self.motor_speed = if free.abs() <= stop {
                0.0
            } else {
                free - stop * free.signum()
            };
        }
        self.motor_speed / p.gear_ratio
    }

    fn state(&self) -> ActuatorState {
        ActuatorState {
            command: self.command,
            shaft_speed: self.motor_speed / self.p.gear_ratio,
            current: self.current,
            voltage: self.voltage,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{ActuatorParams, RobotProfile};

    fn robotino() -> DcMotorActuator {
        match RobotProfile::built_in("robotino").unwrap().actuator {
            ActuatorParams::DcMotor(p) => DcMotorActuator::new(p),
            _ => unreachable!("robotino has DC motors"),
        }
    }

    #[test]
    fn speed_loop_reaches_the_set_speed_without_load_and_under_load() {
        let mut m = robotino();
        // The drive holds the set-speed step below 10 rad/s: 56 steps of 27 rpm at the motor.
        let held = 56.0 * m.p.set_speed_step / m.p.gear_ratio;
        assert!(held < 10.0 && held > 10.0 - m.p.set_speed_step / m.p.gear_ratio);
        m.set_command(10.0);
        assert_eq!(m.state().command, held);
        for _ in 0..1000 {
            m.step(0.001, 0.0);
        }
        assert!((m.state().shaft_speed - held).abs() < 1e-3, "{:?}", m.state());
        // The integrator removes the steady error under a constant load as well.
        for _ in 0..3000 {
            m.step(0.001, 0.5);
        }
        assert!((m.state().shaft_speed - held).abs() < 1e-3, "{:?}", m.state());
        assert!(
            m.state().current > 0.5 / 16.0 / 0.0514 * 0.9,
            "current carries the load: {:?}",
            m.state()
        );
    }

    #[test]
    fn under_load_a_drooping_drive_holds_its_set_speed_less_the_droop_times_the_current() {
        // The profile's PI loop removes any steady error, so what is left under load is the
        // droop: the set speed less `current_droop * i` at the motor.
        let mut m = robotino();
        m.p.current_droop = 8.0;
        m.set_command(10.0);
        let held = m.state().command * m.p.gear_ratio;
        for _ in 0..6000 {
            m.step(0.001, 0.5);
        }
        let s = m.state();
        let expected = (held - 8.0 * s.current) / m.p.gear_ratio;
        assert!(s.current > 0.5, "{s:?}");
        assert!(
            (s.shaft_speed - expected).abs() < 1e-3,
            "{} rad/s against {expected} rad/s",
            s.shaft_speed
        );
        // Never past zero, however large the droop.
        m.p.current_droop = 100.0;
        for _ in 0..3000 {
            m.step(0.001, 0.5);
        }
        assert!(m.state().shaft_speed.is_finite() && m.state().command == held / m.p.gear_ratio);
    }

    #[test]
    fn step_response_is_fast_and_bounded_by_the_supply() {
        let mut m = robotino();
        m.set_command(20.0);
        let mut t63 = None;
        for k in 0..1000 {
            let w = m.step(0.001, 0.0);
            assert!(m.state().voltage.abs() <= 24.0);
            if t63.is_none() && w >= 0.632 * 20.0 {
                t63 = Some(k as f64 * 0.001);
            }
        }
        let t63 = t63.expect("reaches 63 %");
        assert!(t63 < 0.1, "time constant {t63} s");
    }
}
