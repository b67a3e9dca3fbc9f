//! From a body velocity to what the wheels are told (thesis 2.2): the command saturated at
//! the travel speed limit, rotated into the body frame, allocated to the wheels through
//! the robot's geometry, scaled down together so that no shaft passes its limit, and each
//! shaft speed turned into a servo command by the servo curve; with the velocity those
//! wheels really give, which the observer predicts with.

use crate::agent_config::AgentConfig;
use crate::allocation::{Allocation, AllocationError, BodyVelocity, OmniGeometry, saturate_wheels};
use crate::geometry::{Vec2, body_to_world, saturate, world_to_body};
use crate::servo_curve::ServoCurve;

/// What the wheels are told, and what the robot does with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelDrive {
    /// Shaft speeds (rad/s).
    pub wheel_speeds: [f64; 3],
    /// Servo commands (the servo curve's units).
    pub servo_commands: [f64; 3],
    /// World velocity the saturated wheels give (m/s).
    pub velocity: Vec2,
    /// Yaw rate they give (rad/s).
    pub yaw_rate: f64,
}

/// A robot's base as its controller drives it: geometry, servo curve and limits.
#[derive(Clone, Debug)]
pub struct BaseDrive {
    allocation: Allocation,
    servo: ServoCurve,
    max_shaft_speed: f64,
    speed_limit: f64,
}

impl BaseDrive {
    /// The base of `geometry`, its `servo` curve, shaft limit (rad/s) and travel speed
    /// limit (m/s; infinite for none).
    pub fn new(
        geometry: &OmniGeometry,
        servo: ServoCurve,
        max_shaft_speed: f64,
        speed_limit: f64,
    ) -> Result<Self, AllocationError> {
        Ok(Self {
            allocation: Allocation::new(geometry)?,
            servo,
            max_shaft_speed,
            speed_limit,
        })
    }

    /// The base a controller configured by `c` drives.
    pub fn of(c: &AgentConfig) -> Result<Self, AllocationError> {
        Self::new(&c.geometry, c.servo.clone(), c.max_shaft_speed, c.speed_limit)
    }

    /// The wheels for world velocity `velocity` (m/s) and yaw rate `yaw_rate` (rad/s) of a
    /// robot heading `psi` (rad).
    pub fn drive(&self, psi: f64, velocity: Vec2, yaw_rate: f64) -> WheelDrive {
        let wanted = saturate(velocity, self.speed_limit);
        let body = world_to_body(psi, wanted);
        let omega = self.allocation.wheel_speeds(BodyVelocity {
            vx: body.x,
            vy: body.y,
            r: yaw_rate,
        });
        let (omega, _) = saturate_wheels(omega, self.max_shaft_speed);
        self.of_saturated(psi, omega)
    }

    /// The servo commands and the velocity of shaft speeds `omega` (rad/s), as a controller
    /// that allocates itself gives them; they are saturated at the shaft limit first.
    pub fn wheels(&self, psi: f64, omega: [f64; 3]) -> WheelDrive {
        let (omega, _) = saturate_wheels(omega, self.max_shaft_speed);
        self.of_saturated(psi, omega)
    }

    /// Servo commands and velocity of shaft speeds already within the limit (saturating
    /// twice could move a rounded peak by a last bit).
    fn of_saturated(&self, psi: f64, omega: [f64; 3]) -> WheelDrive {
        let servo_commands = omega.map(|w| self.servo.command_for(w));
        let achieved = self.allocation.body_velocity(omega);
        WheelDrive {
            wheel_speeds: omega,
            servo_commands,
            velocity: body_to_world(psi, Vec2::new(achieved.vx, achieved.vy)),
            yaw_rate: achieved.r,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> BaseDrive {
        let geometry = OmniGeometry {
            wheel_angles: [0.0, 240f64.to_radians(), 120f64.to_radians()],
            centre_to_wheel: 0.1,
            wheel_radius: 0.0177,
        };
        let servo = ServoCurve::new(vec![[0.0, 0.0], [4.0, 0.0], [10.0, 2.75], [20.0, 4.8]]).unwrap();
        BaseDrive::new(&geometry, servo, 4.8, 0.085).unwrap()
    }

    #[test]
    fn a_velocity_within_the_limits_is_what_the_wheels_give() {
        let d = base().drive(0.4, Vec2::new(0.03, -0.02), 0.1);
        assert!((d.velocity - Vec2::new(0.03, -0.02)).norm() < 1e-12, "{d:?}");
        assert!((d.yaw_rate - 0.1).abs() < 1e-12);
    }

    #[test]
    fn too_fast_is_saturated_first_in_travel_then_at_the_shafts() {
        let d = base().drive(0.0, Vec2::new(1.0, 0.0), 0.0);
        assert!((d.velocity.norm() - 0.085).abs() < 1e-9, "{d:?}");
        let spin = base().drive(0.0, Vec2::zeros(), 100.0);
        assert!(spin.wheel_speeds.iter().all(|w| w.abs() <= 4.8 + 1e-12), "{spin:?}");
        assert!(spin.servo_commands.iter().all(|c| c.abs() <= 20.0 + 1e-12));
    }
}
