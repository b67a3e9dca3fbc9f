//! Robot profiles: the hardware of one robot type, as data (TOML), validated on load.

use serde::Deserialize;

/// Built-in profiles by name.
const BUILT_IN: &[(&str, &str)] = &[
    ("ntnu-omni", include_str!("../profiles/ntnu-omni.toml")),
    ("robotino", include_str!("../profiles/robotino.toml")),
];

/// A profile that cannot be used: the field and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}field `{field}`: {message}", line.map(|l| format!("line {l}: ")).unwrap_or_default())]
pub struct ProfileError {
    /// Dotted field path, e.g. `chassis.mass`.
    pub field: String,
    /// What is wrong and how to fix it.
    pub message: String,
    /// 1-based line, when the TOML parser knows it.
    pub line: Option<usize>,
}

/// `[chassis]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chassis {
    /// Convex outline in the body frame, CCW (m).
    pub outline: Vec<[f64; 2]>,
    /// Mass (kg, > 0).
    pub mass: f64,
    /// Yaw moment of inertia about the centre (kg m^2, > 0).
    pub inertia: f64,
    /// Height of the top plate (m, > 0).
    pub height: f64,
    /// Centre of mass in the body frame (m; default the centre): it splits the weight over
    /// the wheels, and with it traction and roller resistance.
    #[serde(default)]
    pub centre_of_mass: [f64; 2],
}

/// `[wheels]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wheels {
    /// Wheel positions from the body x axis, CCW (deg); drive direction is the CCW tangent.
    pub angles_deg: [f64; 3],
    /// Centre to contact point, `l` (m, > 0).
    pub centre_to_wheel: f64,
    /// Wheel radius `r` (m, > 0).
    pub radius: f64,
}

/// `[floor]`: traction at each wheel.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Floor {
    /// Friction coefficient wheel-floor (0, 2].
    pub mu: f64,
    /// Drive force per slip speed before saturation at a wheel carrying a third of the
    /// weight (N s/m, > 0); each wheel's scales with its normal load, as a tyre's does.
    pub slip_stiffness: f64,
    /// Sideways rolling resistance of the rollers at a wheel carrying a third of the
    /// weight (N s/m, >= 0); each wheel's scales with its normal load.
    pub roller_resistance: f64,
    /// Dry rolling resistance of the rollers: force over normal load ([0, 1]; default 0). Being independent of speed, it costs a slow robot more.
    #[serde(default)]
    pub rolling_resistance: f64,
    /// The drive force the slip curve bends toward, `F = G tanh(C s / G)`, at a wheel
    /// carrying a third of the weight (N, [0, 1e4]; default 0: linear up to `mu N`); each
    /// wheel's scales with its normal load.
    #[serde(default)]
    pub grip_force: f64,
    /// How far the slip curve follows the slip ratio rather than the slip speed ([0, 1];
    /// default 0): the stiffness is `C / (1 - w + w u / 0.2 m/s)` at a rim or ground speed
    /// `u` (the larger), so at 1 the force depends on `s / u` alone, as a tyre's does.
    #[serde(default)]
    pub slip_ratio: f64,
    /// How much more the rollers resist a slide outward along the axle than inward
    /// ([-0.9, 0.9]; default 0): the viscous roller resistance is `R (1 + b)` while the
    /// contact slides outward, `R (1 - b)` inward, so a robot need not drive back as it
    /// drove forth.
    #[serde(default)]
    pub roller_bias: f64,
    /// What does not repeat from run to run, drawn once per robot and run from the seed
    /// ([`RobotProfile::drawn`]): the standard deviation of the centre of mass's offset in
    /// each axis (m, [0, 0.05]; default 0), which turns the robot as it drives.
    #[serde(default)]
    pub load_spread: f64,
    /// The relative standard deviation of the slip stiffness, drawn likewise ([0, 0.5];
    /// default 0): how far a run gets.
    #[serde(default)]
    pub grip_spread: f64,
    /// The standard deviation of [`Floor::turn_rate`], drawn likewise (rad/s, [0, 0.2];
    /// default 0): a turn that grows with the run's time, not its distance.
    #[serde(default)]
    pub turn_spread: f64,
    /// A yaw rate the floor adds to the robot (rad/s, [-1, 1]; default 0): each wheel's rim
    /// meets the floor `turn_rate l` faster than its drive turns it, as unevenness or a
    /// worn roller would make it; what [`Floor::turn_spread`] draws per run.
    #[serde(default)]
    pub turn_rate: f64,
}

/// `[contact]`: chassis contacts with robots, obstacles and walls.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactMaterial {
    /// Restitution [0, 1].
    pub restitution: f64,
    /// Coulomb friction [0, 2].
    pub friction: f64,
}

/// `[servo]`: a continuous servo.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoParams {
    /// `[command, shaft speed rad/s]` for non-negative commands, from `[0, 0]`.
    pub curve: Vec<[f64; 2]>,
    /// First-order lag (s, > 0).
    pub time_constant: f64,
    /// Shaft speed saturation (rad/s, > 0).
    pub max_shaft_speed: f64,
    /// Relative spread of each servo's curve, drawn per servo from the seed [0, 0.5].
    pub variation: f64,
}

/// `[dc_motor]`: a DC motor with gearbox and a PI speed loop (Robotino).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DcMotorParams {
    /// Armature resistance (ohm, > 0).
    pub resistance: f64,
    /// Armature inductance (H, > 0).
    pub inductance: f64,
    /// Torque constant (N m/A, > 0).
    pub torque_constant: f64,
    /// Back-EMF constant (V s/rad, > 0).
    pub back_emf_constant: f64,
    /// Motor turns per wheel turn (>= 1).
    pub gear_ratio: f64,
    /// Rotor + gearbox inertia at the motor (kg m^2, > 0).
    pub rotor_inertia: f64,
    /// Viscous loss at the motor (N m s/rad, >= 0).
    pub viscous_friction: f64,
    /// Dry (Coulomb) friction of motor and gearbox, at the motor (N m, >= 0; default 0).
    #[serde(default)]
    pub coulomb_friction: f64,
    /// Time from a set speed to the speed loop (s, 0..=1; default 0): the command path.
    #[serde(default)]
    pub command_delay: f64,
    /// The drive controller's set-speed step at the motor (rad/s, 0..=100; default 0, any
    /// speed): set speeds are taken in whole steps toward zero
    /// (`omni_twin::speed_setpoint::SetpointSteps`).
    #[serde(default)]
    pub set_speed_step: f64,
    /// How far the drive's set speed sags under load (rad/s at the motor per A of motor
    /// current, 0..=100; default 0, none). Acts through the current low-passed over 20 ms;
    /// the sag never takes the set speed past zero.
    #[serde(default)]
    pub current_droop: f64,
    /// Supply voltage, the PI output limit (V, > 0).
    pub supply_voltage: f64,
    /// Proportional gain (V per rad/s, >= 0).
    pub speed_kp: f64,
    /// Feed-forward of the motor speed set point (V per rad/s, >= 0; default 0): a
    /// controller that knows the back-EMF needs little integral action.
    #[serde(default)]
    pub speed_feedforward: f64,
    /// Integral gain (V per rad, >= 0).
    pub speed_ki: f64,
    /// Wheel speed the controllers may ask for (rad/s, > 0).
    pub max_shaft_speed: f64,
}

/// `[markers]`: what the overhead camera sees.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Markers {
    /// Side of the centre square (m, > 0).
    pub centre_size: f64,
    /// Heading disc distance ahead of the centre (m, > 0).
    pub heading_offset: f64,
    /// Heading disc diameter (m, > 0).
    pub heading_diameter: f64,
}

/// The actuator of every wheel.
#[derive(Debug, Clone, PartialEq)]
pub enum ActuatorParams {
    /// Continuous servo.
    Servo(ServoParams),
    /// DC motor with speed loop.
    DcMotor(DcMotorParams),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    name: String,
    chassis: Chassis,
    wheels: Wheels,
    floor: Floor,
    contact: ContactMaterial,
    servo: Option<ServoParams>,
    dc_motor: Option<DcMotorParams>,
    markers: Markers,
}

/// A validated robot profile.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotProfile {
    /// Name.
    pub name: String,
    /// Chassis.
    pub chassis: Chassis,
    /// Wheels.
    pub wheels: Wheels,
    /// Traction.
    pub floor: Floor,
    /// Chassis contact material.
    pub contact: ContactMaterial,
    /// Wheel actuators.
    pub actuator: ActuatorParams,
    /// Markers.
    pub markers: Markers,
}

fn bad(field: &str, message: impl Into<String>) -> ProfileError {
    ProfileError {
        field: field.into(),
        message: message.into(),
        line: None,
    }
}

fn check(field: &str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<(), ProfileError> {
    let ok = v.is_finite() && if lo_open { v > lo } else { v >= lo } && v <= hi;
    if ok {
        Ok(())
    } else {
        let open = if lo_open { "(" } else { "[" };
        Err(bad(
            field,
            format!("{v} is outside the physical range {open}{lo}, {hi}]"),
        ))
    }
}

impl RobotProfile {
    /// This robot as one run meets the floor: its centre of mass moved by `load_spread`,
    /// its slip stiffness scaled by `grip_spread` and a turn rate of `turn_spread` added,
    /// each a normal draw from `rng` (always four draws, so the stream stays in step
    /// whatever the sizes). With the spreads 0 it is the profile itself.
    pub fn drawn(&self, rng: &mut crate::seed::SplitMix64) -> Self {
        let (dx, dy, dc, dt) = (rng.normal(), rng.normal(), rng.normal(), rng.normal());
        let mut p = self.clone();
        let f = &mut p.floor;
        if f.load_spread > 0.0 {
            p.chassis.centre_of_mass[0] += f.load_spread * dx;
            p.chassis.centre_of_mass[1] += f.load_spread * dy;
        }
        if f.grip_spread > 0.0 {
            // Kept positive: a draw three spreads below would stop the robot.
            f.slip_stiffness *= (1.0 + f.grip_spread * dc).max(0.1);
        }
        if f.turn_spread > 0.0 {
            f.turn_rate = (f.turn_rate + f.turn_spread * dt).clamp(-1.0, 1.0);
        }
        p
    }

    /// The names of the built-in profiles.
    pub fn built_in_names() -> Vec<&'static str> {
        BUILT_IN.iter().map(|(n, _)| *n).collect()
    }

    /// A built-in profile by name.
    pub fn built_in(name: &str) -> Option<Self> {
        BUILT_IN
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| Self::parse(t).expect("built-in profiles are valid"))
    }

    /// Parses and validates profile TOML.
    pub fn parse(text: &str) -> Result<Self, ProfileError> {
        let f: ProfileFile = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
            ProfileError {
                field: "(file)".into(),
                message: e.message().to_string(),
                line,
            }
        })?;
        let actuator = match (f.servo, f.dc_motor) {
            (Some(s), None) => ActuatorParams::Servo(s),
            (None, Some(d)) => ActuatorParams::DcMotor(d),
            _ => return Err(bad("servo", "give exactly one actuator table: [servo] or [dc_motor]")),
        };
        let p = Self {
            name: f.name,
            chassis: f.chassis,
            wheels: f.wheels,
            floor: f.floor,
            contact: f.contact,
            actuator,
            markers: f.markers,
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks every value against its physical range.
    pub fn validate(&self) -> Result<(), ProfileError> {
        let c = &self.chassis;
        check("chassis.mass", c.mass, 0.0, 1000.0, true)?;
        check("chassis.inertia", c.inertia, 0.0, 1000.0, true)?;
        check("chassis.height", c.height, 0.0, 2.0, true)?;
        for (i, v) in c.centre_of_mass.iter().enumerate() {
            check(&format!("chassis.centre_of_mass[{}]", i + 1), *v, -0.5, 0.5, false)?;
        }
        if c.outline.len() < 3 {
            return Err(bad("chassis.outline", "needs at least three vertices"));
        }
        for (i, v) in c.outline.iter().enumerate() {
            if !(v[0].is_finite() && v[1].is_finite()) {
                return Err(bad(&format!("chassis.outline[{}]", i + 1), "must be finite"));
            }
        }
        let n = c.outline.len();
        for i in 0..n {
            let (a, b, d) = (c.outline[i], c.outline[(i + 1) % n], c.outline[(i + 2) % n]);
            let cross = (b[0] - a[0]) * (d[1] - b[1]) - (b[1] - a[1]) * (d[0] - b[0]);
            if cross <= 0.0 {
                return Err(bad(
                    &format!("chassis.outline[{}]", (i + 1) % n + 1),
                    "the outline must be convex and counter-clockwise",
                ));
            }
        }
        let w = &self.wheels;
        check("wheels.centre_to_wheel", w.centre_to_wheel, 0.0, 2.0, true)?;
        check("wheels.radius", w.radius, 0.0, 0.5, true)?;
        for (i, a) in w.angles_deg.iter().enumerate() {
            if !a.is_finite() {
                return Err(bad(&format!("wheels.angles_deg[{}]", i + 1), "must be finite"));
            }
        }
        check("floor.mu", self.floor.mu, 0.0, 2.0, true)?;
        check("floor.slip_stiffness", self.floor.slip_stiffness, 0.0, 1e6, true)?;
        check("floor.roller_resistance", self.floor.roller_resistance, 0.0, 1e4, false)?;
        check("floor.grip_force", self.floor.grip_force, 0.0, 1e4, false)?;
        check("floor.slip_ratio", self.floor.slip_ratio, 0.0, 1.0, false)?;
        check("floor.roller_bias", self.floor.roller_bias, -0.9, 0.9, false)?;
        check("floor.load_spread", self.floor.load_spread, 0.0, 0.05, false)?;
        check("floor.grip_spread", self.floor.grip_spread, 0.0, 0.5, false)?;
        check("floor.turn_spread", self.floor.turn_spread, 0.0, 0.2, false)?;
        check("floor.turn_rate", self.floor.turn_rate, -1.0, 1.0, false)?;
        check(
            "floor.rolling_resistance",
            self.floor.rolling_resistance,
            0.0,
            1.0,
            false,
        )?;
        check("contact.restitution", self.contact.restitution, 0.0, 1.0, false)?;
        check("contact.friction", self.contact.friction, 0.0, 2.0, false)?;
        match &self.actuator {
            ActuatorParams::Servo(s) => {
                check("servo.time_constant", s.time_constant, 0.0, 10.0, true)?;
                check("servo.max_shaft_speed", s.max_shaft_speed, 0.0, 1e4, true)?;
                check("servo.variation", s.variation, 0.0, 0.5, false)?;
                crate::servo_table::ServoTable::new(s.curve.clone()).map_err(|m| bad("servo.curve", m))?;
            }
            ActuatorParams::DcMotor(d) => {
                for (f, v, lo, hi, open) in [
                    ("dc_motor.resistance", d.resistance, 0.0, 1e3, true),
                    ("dc_motor.inductance", d.inductance, 0.0, 10.0, true),
                    ("dc_motor.torque_constant", d.torque_constant, 0.0, 10.0, true),
                    ("dc_motor.back_emf_constant", d.back_emf_constant, 0.0, 10.0, true),
                    ("dc_motor.gear_ratio", d.gear_ratio, 1.0, 1e4, false),
                    ("dc_motor.rotor_inertia", d.rotor_inertia, 0.0, 10.0, true),
                    ("dc_motor.viscous_friction", d.viscous_friction, 0.0, 10.0, false),
                    ("dc_motor.coulomb_friction", d.coulomb_friction, 0.0, 10.0, false),
                    ("dc_motor.command_delay", d.command_delay, 0.0, 1.0, false),
                    ("dc_motor.set_speed_step", d.set_speed_step, 0.0, 100.0, false),
                    ("dc_motor.current_droop", d.current_droop, 0.0, 100.0, false),
                    ("dc_motor.supply_voltage", d.supply_voltage, 0.0, 1e3, true),
                    ("dc_motor.speed_kp", d.speed_kp, 0.0, 1e3, false),
                    ("dc_motor.speed_feedforward", d.speed_feedforward, 0.0, 10.0, false),
                    ("dc_motor.speed_ki", d.speed_ki, 0.0, 1e5, false),
                    ("dc_motor.max_shaft_speed", d.max_shaft_speed, 0.0, 1e4, true),
                ] {
                    check(f, v, lo, hi, open)?;
                }
            }
        }
        let m = &self.markers;
        check("markers.centre_size", m.centre_size, 0.0, 1.0, true)?;
        check("markers.heading_offset", m.heading_offset, 0.0, 1.0, true)?;
        check("markers.heading_diameter", m.heading_diameter, 0.0, 1.0, true)?;
        Ok(())
    }

    /// Radius of the smallest centred circle holding the chassis (m).
    pub fn footprint_radius(&self) -> f64 {
        self.chassis
            .outline
            .iter()
            .map(|v| v[0].hypot(v[1]))
            .fold(0.0, f64::max)
    }

    /// Shaft speed limit of the wheels (rad/s).
    pub fn max_shaft_speed(&self) -> f64 {
        match &self.actuator {
            ActuatorParams::Servo(s) => s.max_shaft_speed,
            ActuatorParams::DcMotor(d) => d.max_shaft_speed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_ins_are_valid() {
        for n in RobotProfile::built_in_names() {
            let p = RobotProfile::built_in(n).unwrap();
            assert!(p.footprint_radius() > 0.1, "{n}");
        }
        let ntnu = RobotProfile::built_in("ntnu-omni").unwrap();
        assert!((ntnu.footprint_radius() - 0.15).abs() < 1e-3);
        assert!((ntnu.wheels.radius * ntnu.max_shaft_speed() - 0.085).abs() < 1e-3);
    }

    #[test]
    fn a_drawn_robot_moves_its_load_grip_and_turn_by_the_spreads_and_repeats_by_seed() {
        let mut p = RobotProfile::built_in("robotino").unwrap();
        let mut rng = crate::seed::SplitMix64::new(3);
        assert_eq!(p.drawn(&mut rng), p, "no spread, no change");
        p.floor.load_spread = 0.01;
        p.floor.grip_spread = 0.2;
        p.floor.turn_spread = 0.03;
        let draws: Vec<RobotProfile> = {
            let mut rng = crate::seed::SplitMix64::new(3);
            (0..400).map(|_| p.drawn(&mut rng)).collect()
        };
        let again = p.drawn(&mut crate::seed::SplitMix64::new(3));
        assert_eq!(again, draws[0], "the same seed draws the same robot");
        // Sample standard deviations within 15 % of the spreads (400 draws: about 3.5 %).
        let sd = |f: &dyn Fn(&RobotProfile) -> f64| {
            let m = draws.iter().map(f).sum::<f64>() / 400.0;
            (draws.iter().map(|d| (f(d) - m).powi(2)).sum::<f64>() / 399.0).sqrt()
        };
        let com_x = sd(&|d| d.chassis.centre_of_mass[0]);
        let grip = sd(&|d| d.floor.slip_stiffness) / p.floor.slip_stiffness;
        assert!((com_x / 0.01 - 1.0).abs() < 0.15, "{com_x}");
        assert!((grip / 0.2 - 1.0).abs() < 0.15, "{grip}");
        let turn = sd(&|d| d.floor.turn_rate);
        assert!((turn / 0.03 - 1.0).abs() < 0.15, "{turn}");
        assert!(
            draws.iter().all(|d| d.floor.slip_stiffness > 0.0),
            "the grip stays positive"
        );
    }

    fn with(replace: &str, by: &str) -> Result<RobotProfile, ProfileError> {
        let text = BUILT_IN[0].1;
        assert!(text.contains(replace), "{replace}");
        RobotProfile::parse(&text.replacen(replace, by, 1))
    }

    #[test]
    fn non_physical_values_name_the_field() {
        assert_eq!(with("mass = 1.5", "mass = -1.5").unwrap_err().field, "chassis.mass");
        assert_eq!(
            with("radius = 0.0177", "radius = 0.0").unwrap_err().field,
            "wheels.radius"
        );
        assert_eq!(with("mu = 0.6", "mu = 3.0").unwrap_err().field, "floor.mu");
        assert_eq!(with("[6.0, 0.95]", "[6.0, 0.3]").unwrap_err().field, "servo.curve");
        assert_eq!(
            with("restitution = 0.2", "restitution = 1.5").unwrap_err().field,
            "contact.restitution"
        );
        assert_eq!(
            with("[-0.1494, 0.0137]", "[0.0, 0.0]").unwrap_err().field,
            "chassis.outline[4]"
        );
        for (by, field) in [
            ("mu = 0.6\nturn_spread = 0.5", "floor.turn_spread"),
            ("mu = 0.6\nturn_rate = -1.5", "floor.turn_rate"),
            ("mu = 0.6\nturn_rate = nan", "floor.turn_rate"),
        ] {
            assert_eq!(with("mu = 0.6", by).unwrap_err().field, field, "{by}");
        }
        assert!(
            with("mu = 0.6", "mu = 0.6\nturn_rate = -1.0").is_ok(),
            "the range is closed"
        );
        let e = with("mass = 1.5", "mas = 1.5").unwrap_err();
        assert!(e.message.contains("unknown field `mas`") && e.line.is_some(), "{e}");
    }
}
