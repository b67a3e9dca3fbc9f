//! The Robotino lab format of `../shared/data/robotino` (BrOleg5/research-wheel-slippage):
//! `;`-separated, three header lines (long names, units, short names), one row a sample.
//!
//! Camera axes, found from the data (the logged robot-frame displacements `dx, dy` against
//! the pixel displacements, all 216 gray-surface runs agree to 0.2-0.7 mm a sample): the
//! pixel y axis points down, so the twin's world is `x = xpos sx`, `y = -ypos sy`, and the
//! robot's x axis points at `ang + 90` degrees, CCW, in that world.

use super::lab_run::{LabRun, LabSample};
use super::log_error::LogError;
use omni_controllers::Pose2;
use serde::Deserialize;
use std::path::Path;

/// Motor turns per wheel turn.
pub const GEAR_RATIO: f64 = 16.0;

/// Encoder ticks per motor revolution. The logs agree to 1.5 %: ticks over the integral of
/// the logged motor speed give 314 ticks/rad (2000/2pi = 318).
pub const TICKS_PER_MOTOR_REV: f64 = 2000.0;

/// Pixel size on the floor (mm/px), `camera_params.json` of the study.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
pub struct CameraScale {
    /// Along pixel x (mm/px).
    pub pixel_resolution_x: f64,
    /// Along pixel y (mm/px).
    pub pixel_resolution_y: f64,
}

impl Default for CameraScale {
    /// The study's `config/camera_params.json`.
    fn default() -> Self {
        Self {
            pixel_resolution_x: 1.840_461_969_375_610_4,
            pixel_resolution_y: 1.837_163_925_170_898_4,
        }
    }
}

impl CameraScale {
    /// Reads a `camera_params.json` (other fields are ignored).
    pub fn load(path: &Path) -> Result<Self, LogError> {
        let text = std::fs::read_to_string(path).map_err(|e| LogError::io(path, e))?;
        let s: Self = serde_json::from_str(&text).map_err(|e| {
            LogError::file(
                path,
                format!("{e}; expected pixel_resolution_x and pixel_resolution_y in mm/px"),
            )
        })?;
        for (name, v) in [
            ("pixel_resolution_x", s.pixel_resolution_x),
            ("pixel_resolution_y", s.pixel_resolution_y),
        ] {
            // From a micrometre to a metre a pixel: any camera that sees a robot.
            if !(v.is_finite() && (1e-3..=1e3).contains(&v)) {
                return Err(LogError::file(
                    path,
                    format!(
                        "field `{name}`: {} is not a pixel size; use mm/px in [0.001, 1000] (the study's camera: 1.84)",
                        omni_scene::number(v)
                    ),
                ));
            }
        }
        Ok(s)
    }
}

/// (short name, unit, the largest magnitude a Robotino can log) of the columns read;
/// `true` where the column must be there. The bounds are several times what the robot
/// can do (its motors reach about 200 rad/s, its set speeds 0.3 m/s in the study's logs):
/// a value beyond one is a corrupt or foreign file, not a measurement.
const COLUMNS: &[(&str, &str, bool, f64)] = &[
    ("t", "ms", true, f64::MAX),
    ("m1setvel", "rad/s", true, MAX_MOTOR_SPEED),
    ("m2setvel", "rad/s", true, MAX_MOTOR_SPEED),
    ("m3setvel", "rad/s", true, MAX_MOTOR_SPEED),
    ("xsetspeed", "m/s", false, 10.0),
    ("ysetspeed", "m/s", false, 10.0),
    ("setvel", "rad/s", false, 100.0),
    ("m1pos", "ticks", false, 1e12),
    ("m2pos", "ticks", false, 1e12),
    ("m3pos", "ticks", false, 1e12),
    ("m1vel", "rad/s", false, MAX_MOTOR_SPEED),
    ("m2vel", "rad/s", false, MAX_MOTOR_SPEED),
    ("m3vel", "rad/s", false, MAX_MOTOR_SPEED),
    ("xpos", "pix", false, 1e5),
    ("ypos", "pix", false, 1e5),
    ("ang", "deg", false, 1e5),
];

/// The largest motor speed a log may hold (rad/s, motor side): five times the Robotino's.
pub const MAX_MOTOR_SPEED: f64 = 1000.0;

/// The longest log (s): an hour, fifty times the study's longest.
pub const MAX_LOG_SPAN_S: f64 = 3600.0;

fn fields(line: &str) -> Vec<&str> {
    let line = line.trim_end_matches(['\r', '\n']);
    let line = line.strip_suffix(';').unwrap_or(line);
    line.split(';').map(str::trim).collect()
}

/// Parses a Robotino log with the study's camera scale.
pub fn parse(path: &Path, text: &str) -> Result<LabRun, LogError> {
    parse_with(path, text, CameraScale::default())
}

/// Parses a Robotino log, converting pixels with `scale`.
pub fn parse_with(path: &Path, text: &str, scale: CameraScale) -> Result<LabRun, LogError> {
    let lines: Vec<&str> = text.lines().collect();
    if lines.len() < 3 {
        return Err(LogError::file(
            path,
            "a Robotino log starts with three header lines (long names, units, short names)",
        ));
    }
    let (units, names) = (fields(lines[1]), fields(lines[2]));
    super::log_error::check_header(path, 3, lines[2], &names, ';', "a Robotino log")?;
    let mut index = [None; COLUMNS.len()];
    for (k, &(name, unit, required, _)) in COLUMNS.iter().enumerate() {
        match names.iter().position(|n| *n == name) {
            Some(i) => {
                let got = units.get(i).copied().unwrap_or("");
                if got != unit {
                    return Err(LogError::at(
                        path,
                        2,
                        Some(name),
                        format!("unit is `{got}`, expected `{unit}`: convert the column or fix the unit row"),
                    ));
                }
                index[k] = Some(i);
            }
            None if required => {
                return Err(LogError::at(
                    path,
                    3,
                    Some(name),
                    "missing: the short-name row needs it (t and m1setvel..m3setvel at least)",
                ));
            }
            None => {}
        }
    }
    let col = |name: &str| index[COLUMNS.iter().position(|c| c.0 == name).expect("known column")];
    let group = |names: &[&str]| -> Option<Vec<usize>> { names.iter().map(|n| col(n)).collect() };
    // The optional columns come in groups of three; half a group is a broken file.
    for g in [
        ["xsetspeed", "ysetspeed", "setvel"],
        ["m1pos", "m2pos", "m3pos"],
        ["m1vel", "m2vel", "m3vel"],
        ["xpos", "ypos", "ang"],
    ] {
        let present: Vec<&str> = g.iter().copied().filter(|n| col(n).is_some()).collect();
        if let Some(missing) = g.iter().find(|n| col(n).is_none())
            && !present.is_empty()
        {
            return Err(LogError::at(
                path,
                3,
                Some(missing),
                format!(
                    "missing while {} are there: these columns come together ({})",
                    present.join(", "),
                    g.join(", ")
                ),
            ));
        }
    }
    let set = group(&["m1setvel", "m2setvel", "m3setvel"]).expect("required");
    let body = group(&["xsetspeed", "ysetspeed", "setvel"]);
    let pos = group(&["m1pos", "m2pos", "m3pos"]);
    let vel = group(&["m1vel", "m2vel", "m3vel"]);
    let cam = group(&["xpos", "ypos", "ang"]);
    let t_col = col("t").expect("required");

    // Each field's largest magnitude and unit, by its place in the row (read once, not
    // looked up by name for every number of every row).
    let limits: Vec<(f64, &str)> = names
        .iter()
        .map(|n| {
            COLUMNS
                .iter()
                .find(|c| c.0 == *n)
                .map_or((f64::MAX, ""), |c| (c.3, c.1))
        })
        .collect();
    let mut samples: Vec<LabSample> = Vec::with_capacity(lines.len() - 3);
    let mut t0 = None;
    let mut last_pose: Option<[f64; 3]> = None;
    let mut pos0: Option<[f64; 3]> = None;
    for (n, line) in lines.iter().enumerate().skip(3) {
        let number = n + 1;
        if line.trim().is_empty() {
            continue;
        }
        let f = fields(line);
        if f.len() < names.len() {
            return Err(LogError::at(
                path,
                number,
                names.get(f.len()).copied(),
                format!(
                    "{} of {} fields: the line is cut short (a truncated last line? delete it)",
                    f.len(),
                    names.len()
                ),
            ));
        }
        let num = |i: usize| -> Result<f64, LogError> {
            let s = f[i];
            let v =
                s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                    LogError::at(path, number, Some(names[i]), format!("`{s}` is not a finite number"))
                })?;
            let (limit, unit) = limits[i];
            if v.abs() > limit {
                return Err(LogError::at(
                    path,
                    number,
                    Some(names[i]),
                    format!(
                        "`{s}` is beyond what a Robotino logs (at most {limit:e} {unit} in magnitude): a corrupt row?"
                    ),
                ));
            }
            Ok(v)
        };
        let three =
            |cols: &[usize]| -> Result<[f64; 3], LogError> { Ok([num(cols[0])?, num(cols[1])?, num(cols[2])?]) };
        let t_ms = num(t_col)?;
        let t = (t_ms - *t0.get_or_insert(t_ms)) / 1000.0;
        super::log_error::check_sample_time(
            path,
            number,
            samples.last().map(|s| s.t),
            t,
            " (the Robotino logs every 30 ms)",
        )?;
        if t > MAX_LOG_SPAN_S {
            return Err(LogError::at(
                path,
                number,
                Some("t"),
                format!("{t:.0} s after the first row: a log is at most {MAX_LOG_SPAN_S} s long; split it"),
            ));
        }
        let motor = three(&set)?;
        let body_command = match &body {
            Some(b) => three(b)?,
            None => [0.0; 3],
        };
        let wheel_angles = match &pos {
            Some(p) => {
                let ticks = three(p)?;
                let p0 = *pos0.get_or_insert(ticks);
                let per_rad = TICKS_PER_MOTOR_REV / std::f64::consts::TAU * GEAR_RATIO;
                Some(std::array::from_fn(|k| (ticks[k] - p0[k]) / per_rad))
            }
            None => None,
        };
        let shaft_speeds = match &vel {
            Some(v) => Some(three(v)?.map(|w| w / GEAR_RATIO)),
            None => None,
        };
        let camera = match &cam {
            Some(c) => {
                let raw = three(c)?;
                // Rows repeat the last pose until the camera updates.
                let fresh = last_pose != Some(raw);
                last_pose = Some(raw);
                fresh.then(|| {
                    Pose2::new(
                        raw[0] * scale.pixel_resolution_x / 1000.0,
                        -raw[1] * scale.pixel_resolution_y / 1000.0,
                        omni_controllers::geometry::wrap_angle((raw[2] + 90.0).to_radians()),
                    )
                })
            }
            None => None,
        };
        samples.push(LabSample {
            t,
            shaft_commands: motor.map(|w| w / GEAR_RATIO),
            servo_commands: None,
            body_command,
            camera,
            wheel_angles,
            shaft_speeds,
        });
    }
    if samples.len() < 2 {
        return Err(LogError::file(path, "fewer than two samples: nothing to compare"));
    }
    if samples.last().is_some_and(|s| s.t <= 0.0) {
        return Err(LogError::at(
            path,
            4,
            Some("t"),
            "every row has the same time: the log spans no time, so it holds no motion to compare",
        ));
    }
    Ok(LabRun {
        file: path.to_path_buf(),
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "Time;x;y;r;m1;m2;m3;xp;yp;a;\nms;m/s;m/s;rad/s;rad/s;rad/s;rad/s;pix;pix;deg;\n\
t;xsetspeed;ysetspeed;setvel;m1setvel;m2setvel;m3setvel;xpos;ypos;ang;\n";

    fn parse_text(body: &str) -> Result<LabRun, LogError> {
        parse(Path::new("exp.csv"), &format!("{HEAD}{body}"))
    }

    #[test]
    fn reads_samples_in_si_and_the_twins_axes() {
        let run = parse_text("0;0.1;0;0;-34.641;0;34.641;100;200;0;\n30;0.1;0;0;-34.641;0;34.641;100;200;0;\n60;0.1;0;0;-34.641;0;34.641;100;190;0;\n")
            .unwrap();
        assert_eq!(run.samples.len(), 3);
        assert!((run.samples[1].t - 0.03).abs() < 1e-12);
        assert!((run.samples[0].shaft_commands[0] + 34.641 / 16.0).abs() < 1e-12);
        let c = run.samples[0].camera.unwrap();
        assert!((c.x - 0.184_046_196_937_561).abs() < 1e-12 && (c.y + 0.367_432_785_034_179_7).abs() < 1e-12);
        assert!((c.psi - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(run.samples[1].camera.is_none(), "a repeated pose is no new measurement");
        // Pixel y down is world y up.
        assert!(run.samples[2].camera.unwrap().y > c.y);
        assert_eq!(run.direction_deg(), 0.0);
    }

    #[test]
    fn truncated_last_line_names_line_and_column() {
        let e = parse_text("0;0.1;0;0;-34.641;0;34.641;100;200;0;\n30;0.1;0;0;-34.6").unwrap_err();
        assert_eq!(e.line, Some(5));
        assert_eq!(e.column.as_deref(), Some("m2setvel"));
        assert!(
            e.to_string().contains("exp.csv:5 column `m2setvel`: 5 of 10 fields"),
            "{e}"
        );
    }

    #[test]
    fn wrong_unit_and_bad_number_and_missing_column() {
        let text = HEAD.replacen("ms;", "s;", 1) + "0;0.1;0;0;1;0;1;1;1;0;\n0;0.1;0;0;1;0;1;1;1;0;\n";
        let e = parse(Path::new("a.csv"), &text).unwrap_err();
        assert_eq!((e.line, e.column.as_deref()), (Some(2), Some("t")));
        assert!(e.message.contains("expected `ms`"), "{e}");

        let e = parse_text("0;0.1;0;0;1;0;1;1;1;0;\n30;0.1;zero;0;1;0;1;1;1;0;\n").unwrap_err();
        assert_eq!((e.line, e.column.as_deref()), (Some(5), Some("ysetspeed")));
        assert!(e.message.contains("`zero` is not a finite number"), "{e}");

        let text = HEAD.replace("m3setvel", "m3speed") + "0;0.1;0;0;1;0;1;1;1;0;\n";
        let e = parse(Path::new("b.csv"), &text).unwrap_err();
        assert_eq!((e.line, e.column.as_deref()), (Some(3), Some("m3setvel")));
    }
}
