//! The twin's own robot log (`agents.csv` of `omnitwin run`), read back as a lab run: one
//! robot's ticks with the camera pose it received and the commands it sent.

use super::lab_run::{LabRun, LabSample};
use super::log_error::LogError;
use omni_controllers::Pose2;
use std::path::Path;

/// Columns read; all must be there.
const COLUMNS: &[&str] = &[
    "t",
    "robot",
    "camera",
    "camera_x",
    "camera_y",
    "camera_psi",
    "est_psi",
    "vx",
    "vy",
    "r",
    "w1",
    "w2",
    "w3",
    "servo1",
    "servo2",
    "servo3",
];

/// The robot (from 1) of an `agents.csv` whose rows are all one robot's (a robot's own
/// process writes such a log), `None` for a log of several robots or none.
pub fn only_robot(text: &str) -> Option<usize> {
    let mut robots = text
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(1)?.parse::<usize>().ok());
    let first = robots.next()?;
    robots.all(|r| r == first).then_some(first)
}

/// Parses robot `robot`'s (from 1) rows of an `agents.csv`.
pub fn parse(path: &Path, text: &str, robot: usize) -> Result<LabRun, LogError> {
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = lines.next().map(|(_, l)| l.split(',').collect()).unwrap_or_default();
    let raw = text.lines().next().unwrap_or("");
    super::log_error::check_header(path, 1, raw, &header, ',', "an omnitwin agents.csv")?;
    let mut index = [0usize; COLUMNS.len()];
    for (k, name) in COLUMNS.iter().enumerate() {
        index[k] = header.iter().position(|h| h == name).ok_or_else(|| {
            LogError::at(
                path,
                1,
                Some(name),
                "missing from the header: is this an omnitwin agents.csv?",
            )
        })?;
    }
    let mut samples = Vec::new();
    let mut t0 = None;
    for (n, line) in lines {
        let number = n + 1;
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < header.len() {
            return Err(LogError::at(
                path,
                number,
                header.get(f.len()).copied(),
                format!("{} of {} fields: the line is cut short", f.len(), header.len()),
            ));
        }
        let num = |k: usize| -> Result<f64, LogError> {
            let s = f[index[k]];
            let v =
                s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                    LogError::at(path, number, Some(COLUMNS[k]), format!("`{s}` is not a finite number"))
                })?;
            if v.abs() > omni_scene::span_index::MAX_MAGNITUDE {
                return Err(LogError::at(
                    path,
                    number,
                    Some(COLUMNS[k]),
                    format!(
                        "`{s}` is beyond +-{:e}: omnitwin never logs such a value; a corrupt row?",
                        omni_scene::span_index::MAX_MAGNITUDE
                    ),
                ));
            }
            Ok(v)
        };
        if num(1)? as usize != robot {
            continue;
        }
        let t = num(0)?;
        let t = t - *t0.get_or_insert(t);
        super::log_error::check_sample_time(path, number, samples.last().map(|s: &LabSample| s.t), t, "")?;
        let camera = if num(2)? == 1.0 {
            Some(Pose2::new(num(3)?, num(4)?, num(5)?))
        } else {
            None
        };
        // The log's velocity command is in the world frame; the robot frame is its belief.
        let (s, c) = num(6)?.sin_cos();
        let (vx, vy) = (num(7)?, num(8)?);
        samples.push(LabSample {
            t,
            shaft_commands: [num(10)?, num(11)?, num(12)?],
            servo_commands: Some([num(13)?, num(14)?, num(15)?]),
            body_command: [c * vx + s * vy, -s * vx + c * vy, num(9)?],
            camera,
            wheel_angles: None,
            shaft_speeds: None,
            motor_currents: None,
        });
    }
    if samples.len() < 2 {
        return Err(LogError::file(
            path,
            format!("robot {robot} has fewer than two ticks in this log: nothing to compare"),
        ));
    }
    if samples.last().is_some_and(|s| s.t <= 0.0) {
        return Err(LogError::file(
            path,
            format!(
                "robot {robot}'s rows all have the same time: the log spans no time, so it holds no motion to compare"
            ),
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

    #[test]
    fn a_robot_s_own_log_is_that_robot_s_and_a_group_log_is_no_one_s() {
        let head = "t,robot,camera\n";
        assert_eq!(only_robot(&format!("{head}0,3,0\n0.1,3,1\n")), Some(3));
        assert_eq!(only_robot(&format!("{head}0,1,0\n0,2,0\n")), None);
        assert_eq!(only_robot(head), None);
    }
}
