//! Robot profiles: the hardware a scene's robots have (geometry, servo table, size).

use super::error::{SceneError, line_column};
use omni_controllers::allocation::OmniGeometry;
use omni_controllers::servo_curve::ServoCurve;
use serde::Deserialize;
use std::path::Path;

/// The built-in profiles, by name.
const BUILT_IN: &[(&str, &str)] = &[("ntnu-omni", include_str!("../../profiles/ntnu-omni.toml"))];

/// A profile file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    name: String,
    wheel_angles_deg: [f64; 3],
    centre_to_wheel: f64,
    wheel_radius: f64,
    max_shaft_speed: f64,
    footprint_radius: f64,
    servo_curve: Vec<[f64; 2]>,
}

/// A robot's hardware as the controllers and the plant need it.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotProfile {
    /// Profile name.
    pub name: String,
    /// Base geometry.
    pub geometry: OmniGeometry,
    /// Shaft speed limit (rad/s).
    pub max_shaft_speed: f64,
    /// Radius of the circle that holds the chassis (m).
    pub footprint_radius: f64,
    /// Servo command table.
    pub servo: ServoCurve,
}

impl RobotProfile {
    /// Loads a built-in profile by name, or a profile file relative to `scene_dir`.
    pub fn load(spec: &str, scene_dir: &Path) -> Result<Self, SceneError> {
        let (file, text) = match BUILT_IN.iter().find(|(n, _)| *n == spec) {
            Some((n, t)) => (Path::new("<built-in>").join(format!("{n}.toml")), (*t).to_string()),
            None => {
                let file = scene_dir.join(spec);
                let text = std::fs::read_to_string(&file).map_err(|source| SceneError::Read {
                    file: file.clone(),
                    source,
                })?;
                (file, text)
            }
        };
        let invalid = |offset: usize, field: Option<String>, message: String| {
            let (line, column) = line_column(&text, offset);
            SceneError::Invalid {
                file: file.clone(),
                line,
                column,
                field,
                message,
            }
        };
        let p: ProfileFile = toml::from_str(&text)
            .map_err(|e| invalid(e.span().map_or(0, |s| s.start), None, e.message().to_string()))?;
        let bad = |field: &str, rule: &str| invalid(0, Some(field.to_string()), rule.to_string());
        let finite = p.wheel_angles_deg.iter().all(|a| a.is_finite());
        if !finite {
            return Err(bad("wheel_angles_deg", "must be finite numbers (degrees)"));
        }
        for (name, v) in [
            ("centre_to_wheel", p.centre_to_wheel),
            ("wheel_radius", p.wheel_radius),
            ("max_shaft_speed", p.max_shaft_speed),
            ("footprint_radius", p.footprint_radius),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(name, "must be a positive finite number"));
            }
        }
        let servo = ServoCurve::new(p.servo_curve).map_err(|e| bad("servo_curve", &e.to_string()))?;
        let geometry = OmniGeometry {
            wheel_angles: p.wheel_angles_deg.map(f64::to_radians),
            centre_to_wheel: p.centre_to_wheel,
            wheel_radius: p.wheel_radius,
        };
        omni_controllers::allocation::Allocation::new(&geometry)
            .map_err(|e| bad("wheel_angles_deg", &e.to_string()))?;
        Ok(Self {
            name: p.name,
            geometry,
            max_shaft_speed: p.max_shaft_speed,
            footprint_radius: p.footprint_radius,
            servo,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ntnu_omni_reaches_85_mm_per_s_in_every_direction() {
        let p = RobotProfile::load("ntnu-omni", Path::new(".")).unwrap();
        assert!((p.geometry.wheel_radius * p.max_shaft_speed - 0.085).abs() < 1e-3);
        assert_eq!(p.servo.dead_band(), 4.0);
        assert_eq!(p.servo.max_speed(), 4.8);
    }
}
