//! The robot hardware of a scene: the twin's physical profile, and what the robot's own
//! controller believes about it (geometry, servo table, limits).

use super::error::SceneError;
use omni_controllers::allocation::OmniGeometry;
use omni_controllers::servo_curve::ServoCurve;
use omni_twin_model::RobotProfile;
use omni_twin_model::profile::ActuatorParams;
use std::path::{Path, PathBuf};

/// A scene's robots: the physical profile and the controller's view of it.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotHardware {
    /// The twin's profile (with any scene override applied).
    pub physical: RobotProfile,
    /// Base geometry for the controller's allocation.
    pub geometry: OmniGeometry,
    /// The controller's command table: the servo curve, or the identity for speed-commanded
    /// DC drives.
    pub servo: ServoCurve,
    /// Shaft speed limit (rad/s).
    pub max_shaft_speed: f64,
    /// Radius of the circle that holds the chassis (m).
    pub footprint_radius: f64,
    /// The actuators take wheel speeds (rad/s) rather than servo commands.
    pub speed_commanded: bool,
}

/// Why a profile could not be used, before it is tied to a scene field.
#[derive(Debug)]
pub enum ProfileLoadError {
    /// Neither built in nor readable.
    Missing(PathBuf, std::io::Error),
    /// Read but invalid.
    Invalid(PathBuf, omni_twin_model::profile::ProfileError),
    /// The scene's `robot.max_shaft_speed` leaves no usable servo table.
    ShaftSpeed(String),
}

/// The range of `robot.max_shaft_speed` (rad/s): a hundredth of a turn a second to ten
/// times the fastest small-robot motor, so that the rescaled servo table stays one.
pub const SHAFT_SPEED_RANGE: std::ops::RangeInclusive<f64> = 0.01..=1000.0;

impl RobotHardware {
    /// Loads a built-in profile by name or a profile file relative to `scene_dir`;
    /// `max_shaft_speed` rescales the servo curve (an idealised, faster robot).
    pub fn load(spec: &str, scene_dir: &Path, max_shaft_speed: Option<f64>) -> Result<Self, ProfileLoadError> {
        let mut physical = match RobotProfile::built_in(spec) {
            Some(p) => p,
            None => {
                let file = scene_dir.join(spec);
                let text = omni_logs::files::read_capped(&file, 1 << 20)
                    .map_err(|e| ProfileLoadError::Missing(file.clone(), e))?;
                RobotProfile::parse(&text).map_err(|e| ProfileLoadError::Invalid(file, e))?
            }
        };
        if let Some(w) = max_shaft_speed {
            if !SHAFT_SPEED_RANGE.contains(&w) {
                return Err(ProfileLoadError::ShaftSpeed(format!(
                    "must be in [{}, {}] rad/s, found {}",
                    SHAFT_SPEED_RANGE.start(),
                    SHAFT_SPEED_RANGE.end(),
                    crate::number(w)
                )));
            }
            match &mut physical.actuator {
                ActuatorParams::Servo(s) => {
                    let k = w / s.max_shaft_speed;
                    s.curve.iter_mut().for_each(|p| p[1] *= k);
                    s.max_shaft_speed = w;
                }
                ActuatorParams::DcMotor(d) => d.max_shaft_speed = w,
            }
        }
        let (servo, speed_commanded) = match &physical.actuator {
            ActuatorParams::Servo(s) => (ServoCurve::new(s.curve.clone()), false),
            ActuatorParams::DcMotor(d) => (
                ServoCurve::new(vec![[0.0, 0.0], [d.max_shaft_speed, d.max_shaft_speed]]),
                true,
            ),
        };
        let servo = servo.map_err(|e| ProfileLoadError::ShaftSpeed(format!("leaves no usable servo table ({e:?})")))?;
        let w = &physical.wheels;
        Ok(Self {
            geometry: OmniGeometry {
                wheel_angles: w.angles_deg.map(f64::to_radians),
                centre_to_wheel: w.centre_to_wheel,
                wheel_radius: w.radius,
            },
            servo,
            max_shaft_speed: physical.max_shaft_speed(),
            footprint_radius: physical.footprint_radius(),
            speed_commanded,
            physical,
        })
    }
}

impl ProfileLoadError {
    /// The error located at the scene's `robot.profile` field, via `at`.
    pub fn into_scene_error(self, spec: &str, at: impl Fn(&str, String) -> SceneError) -> SceneError {
        match self {
            Self::Missing(file, e) => at(
                "robot.profile",
                format!(
                    "`{spec}` is neither a built-in profile ({}) nor a readable profile file ({}: {e})",
                    RobotProfile::built_in_names().join(", "),
                    file.display()
                ),
            ),
            Self::Invalid(file, e) => at("robot.profile", format!("{}: {e}", file.display())),
            Self::ShaftSpeed(why) => at("robot.max_shaft_speed", why),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ntnu_omni_reaches_85_mm_per_s_in_every_direction() {
        let p = RobotHardware::load("ntnu-omni", Path::new("."), None).unwrap();
        assert!((p.geometry.wheel_radius * p.max_shaft_speed - 0.085).abs() < 1e-3);
        assert_eq!(p.servo.dead_band(), 4.0);
        assert_eq!(p.servo.max_speed(), 4.8);
    }

    #[test]
    fn a_shaft_speed_at_the_edge_of_a_float_is_refused_not_a_panic() {
        // The fuzzer's 4e-324 once scaled the servo table into a non-monotonic one.
        for w in [4e-324, 1e-9, 0.0, -1.0, 1e300] {
            let e = RobotHardware::load("ntnu-omni", Path::new("."), Some(w)).unwrap_err();
            assert!(matches!(e, ProfileLoadError::ShaftSpeed(_)), "{w}: {e:?}");
        }
    }

    #[test]
    fn shaft_speed_override_scales_the_servo_curve() {
        let p = RobotHardware::load("ntnu-omni", Path::new("."), Some(48.0)).unwrap();
        assert_eq!(p.servo.max_speed(), 48.0);
        assert_eq!(p.servo.dead_band(), 4.0);
    }
}
