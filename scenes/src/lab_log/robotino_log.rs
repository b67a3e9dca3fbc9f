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
        let text = omni_logs::files::read_capped(path, 1 << 20).map_err(|e| LogError::io(path, e))?;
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
    ("m1cur", "A", false, MAX_MOTOR_CURRENT),
    ("m2cur", "A", false, MAX_MOTOR_CURRENT),
    ("m3cur", "A", false, MAX_MOTOR_CURRENT),
    ("xpos", "pix", false, 1e5),
    ("ypos", "pix", false, 1e5),
    ("ang", "deg", false, 1e5),
];

/// The largest motor speed a log may hold (rad/s, motor side): five times the Robotino's.
pub const MAX_MOTOR_SPEED: f64 = 1000.0;

/// The largest motor current a log may hold (A): ten times the Robotino's stall current.
pub const MAX_MOTOR_CURRENT: f64 = 100.0;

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
    let layout = Layout::read(path, lines[1], lines[2])?;
    let mut decoder = RowDecoder {
        scale,
        t0: None,
        last_pose: None,
        pos0: None,
    };
    let mut samples: Vec<LabSample> = Vec::with_capacity(lines.len() - 3);
    for (n, line) in lines.iter().enumerate().skip(3) {
        if line.trim().is_empty() {
            continue;
        }
        let row = Row::split(path, &layout, n + 1, line)?;
        let sample = decoder.sample(&row, samples.last().map(|s| s.t))?;
        samples.push(sample);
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

/// Where the columns read are in a log's rows, from its unit and short-name rows.
struct Layout<'a> {
    /// The short names, in row order.
    names: Vec<&'a str>,
    /// Each field's largest magnitude and unit, by its place in the row (found once, not
    /// looked up by name for every number of every row).
    limits: Vec<(f64, &'static str)>,
    t: usize,
    /// Set motor speeds.
    set: [usize; 3],
    /// Set body velocity, motor positions, measured motor speeds, camera pose (each all
    /// three or none).
    body: Option<[usize; 3]>,
    pos: Option<[usize; 3]>,
    vel: Option<[usize; 3]>,
    /// Motor currents.
    cur: Option<[usize; 3]>,
    cam: Option<[usize; 3]>,
}

impl<'a> Layout<'a> {
    /// Checks the header: every column read has its unit, the required ones are there
    /// and the optional ones come in whole groups.
    fn read(path: &Path, unit_row: &'a str, name_row: &'a str) -> Result<Self, LogError> {
        let (units, names) = (fields(unit_row), fields(name_row));
        super::log_error::check_header(path, 3, name_row, &names, ';', "a Robotino log")?;
        let mut index = [None; COLUMNS.len()];
        for (k, &(name, unit, required, _)) in COLUMNS.iter().enumerate() {
            match names.iter().position(|n| *n == name) {
                Some(i) => {
                    let got = units.get(i).copied().unwrap_or("");
                    if got != unit {
                        let why = format!("unit is `{got}`, expected `{unit}`: convert the column or fix the unit row");
                        return Err(LogError::at(path, 2, Some(name), why));
                    }
                    index[k] = Some(i);
                }
                None if required => {
                    let why = "missing: the short-name row needs it (t and m1setvel..m3setvel at least)";
                    return Err(LogError::at(path, 3, Some(name), why));
                }
                None => {}
            }
        }
        let col = |name: &str| index[COLUMNS.iter().position(|c| c.0 == name).expect("known column")];
        // The optional columns come in groups of three; half a group is a broken file.
        let group = |g: [&str; 3]| -> Result<Option<[usize; 3]>, LogError> {
            let present: Vec<&str> = g.iter().copied().filter(|n| col(n).is_some()).collect();
            match g.iter().find(|n| col(n).is_none()) {
                None => Ok(Some(g.map(|n| col(n).expect("present")))),
                Some(_) if present.is_empty() => Ok(None),
                Some(missing) => Err(LogError::at(
                    path,
                    3,
                    Some(missing),
                    format!(
                        "missing while {} are there: these columns come together ({})",
                        present.join(", "),
                        g.join(", ")
                    ),
                )),
            }
        };
        let body = group(["xsetspeed", "ysetspeed", "setvel"])?;
        let pos = group(["m1pos", "m2pos", "m3pos"])?;
        let vel = group(["m1vel", "m2vel", "m3vel"])?;
        let cur = group(["m1cur", "m2cur", "m3cur"])?;
        let cam = group(["xpos", "ypos", "ang"])?;
        let set = group(["m1setvel", "m2setvel", "m3setvel"])?.expect("required");
        let limits = names
            .iter()
            .map(|n| {
                COLUMNS
                    .iter()
                    .find(|c| c.0 == *n)
                    .map_or((f64::MAX, ""), |c| (c.3, c.1))
            })
            .collect();
        Ok(Self {
            t: col("t").expect("required"),
            names,
            limits,
            set,
            body,
            pos,
            vel,
            cur,
            cam,
        })
    }
}

/// One data row split into its fields, with what its errors name.
struct Row<'a, 'l> {
    path: &'a Path,
    layout: &'a Layout<'l>,
    /// Line number (from 1).
    number: usize,
    fields: Vec<&'a str>,
}

impl<'a, 'l> Row<'a, 'l> {
    /// The fields of `line` (line `number`), all there.
    fn split(path: &'a Path, layout: &'a Layout<'l>, number: usize, line: &'a str) -> Result<Self, LogError> {
        let (f, names) = (fields(line), &layout.names);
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
        Ok(Self {
            path,
            layout,
            number,
            fields: f,
        })
    }

    /// Field `i`: a finite number within what a Robotino logs in that column.
    fn num(&self, i: usize) -> Result<f64, LogError> {
        let (s, name) = (self.fields[i], self.layout.names[i]);
        let at = |why: String| LogError::at(self.path, self.number, Some(name), why);
        if s.trim().is_empty() {
            // A column that ends before the others: commanded and measured wheel columns
            // of different lengths, as a logger that stopped one stream gives.
            return Err(at(format!(
                "empty while the line has its other columns: `{name}` ends before them (columns of \
                 different lengths); cut the log before line {}",
                self.number
            )));
        }
        let v = s
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| at(format!("`{s}` is not a finite number")))?;
        let (limit, unit) = self.layout.limits[i];
        if v.abs() > limit {
            return Err(at(format!(
                "`{s}` is beyond what a Robotino logs (at most {limit:e} {unit} in magnitude): a corrupt row?"
            )));
        }
        Ok(v)
    }

    /// Three fields.
    fn three(&self, cols: [usize; 3]) -> Result<[f64; 3], LogError> {
        Ok([self.num(cols[0])?, self.num(cols[1])?, self.num(cols[2])?])
    }

    /// Three fields of an optional group.
    fn maybe_three(&self, cols: Option<[usize; 3]>) -> Result<Option<[f64; 3]>, LogError> {
        cols.map(|c| self.three(c)).transpose()
    }
}

/// From rows to samples: times from the first row, wheel angles from the first
/// position, camera poses only when the camera updated, pixels to metres.
struct RowDecoder {
    scale: CameraScale,
    t0: Option<f64>,
    last_pose: Option<[f64; 3]>,
    pos0: Option<[f64; 3]>,
}

impl RowDecoder {
    /// The sample of `row`, which follows a sample at `previous` (s).
    fn sample(&mut self, row: &Row, previous: Option<f64>) -> Result<LabSample, LogError> {
        let (path, number, layout) = (row.path, row.number, row.layout);
        let t_ms = row.num(layout.t)?;
        let t = (t_ms - *self.t0.get_or_insert(t_ms)) / 1000.0;
        super::log_error::check_sample_time(path, number, previous, t, " (the Robotino logs every 30 ms)")?;
        if t > MAX_LOG_SPAN_S {
            let why = format!("{t:.0} s after the first row: a log is at most {MAX_LOG_SPAN_S} s long; split it");
            return Err(LogError::at(path, number, Some("t"), why));
        }
        let motor = row.three(layout.set)?;
        let body_command = row.maybe_three(layout.body)?.unwrap_or([0.0; 3]);
        let wheel_angles = row.maybe_three(layout.pos)?.map(|ticks| {
            let p0 = *self.pos0.get_or_insert(ticks);
            let per_rad = TICKS_PER_MOTOR_REV / std::f64::consts::TAU * GEAR_RATIO;
            std::array::from_fn(|k| (ticks[k] - p0[k]) / per_rad)
        });
        let shaft_speeds = row.maybe_three(layout.vel)?.map(|v| v.map(|w| w / GEAR_RATIO));
        let motor_currents = row.maybe_three(layout.cur)?;
        let camera = row.maybe_three(layout.cam)?.and_then(|raw| self.camera_pose(raw));
        Ok(LabSample {
            t,
            shaft_commands: motor.map(|w| w / GEAR_RATIO),
            servo_commands: None,
            body_command,
            camera,
            wheel_angles,
            shaft_speeds,
            motor_currents,
        })
    }

    /// The camera's pose (pixels and degrees, y down) in metres and radians, or `None`
    /// where the row repeats the last pose until the camera updates.
    fn camera_pose(&mut self, raw: [f64; 3]) -> Option<Pose2> {
        let fresh = self.last_pose != Some(raw);
        self.last_pose = Some(raw);
        fresh.then(|| {
            Pose2::new(
                raw[0] * self.scale.pixel_resolution_x / 1000.0,
                -raw[1] * self.scale.pixel_resolution_y / 1000.0,
                omni_controllers::geometry::wrap_angle((raw[2] + 90.0).to_radians()),
            )
        })
    }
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
    fn reads_the_motor_currents_where_the_log_has_them() {
        let head =
            "Time;a;b;c;d;e;f;g\nms;rad/s;rad/s;rad/s;A;A;A;A\nt;m1setvel;m2setvel;m3setvel;m1cur;m2cur;m3cur;xcur\n";
        let run = parse(
            Path::new("cur.csv"),
            &format!("{head}0;1;2;3;0.5;-0.25;1.125;9\n30;1;2;3;0.5;0.25;1;9\n"),
        )
        .unwrap();
        assert_eq!(run.samples[0].motor_currents, Some([0.5, -0.25, 1.125]));
        assert_eq!(
            parse_text("0;0.1;0;0;-34.641;0;34.641;100;200;0;\n30;0.1;0;0;-34.641;0;34.641;100;200;0;\n")
                .unwrap()
                .samples[0]
                .motor_currents,
            None
        );
        // Two of the three: the group is broken.
        let half =
            "Time;a;b;c;d;e\nms;rad/s;rad/s;rad/s;A;A\nt;m1setvel;m2setvel;m3setvel;m1cur;m2cur\n0;1;2;3;0.5;0.5\n";
        let err = parse(Path::new("half.csv"), half).unwrap_err().to_string();
        assert!(err.contains("m3cur") && err.contains("come together"), "{err}");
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
