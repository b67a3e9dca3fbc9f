//! The twin's own robot log (`agents.csv` of `omnitwin run`), read back as a lab run: one
//! robot's ticks with the camera pose it received and the commands it sent.

use super::lab_run::{LabRun, LabSample};
use super::log_error::LogError;
use omni_controllers::Pose2;
use omni_logs::csv_table::{CsvError, CsvTable, HeaderRule};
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
fn only_robot(table: &CsvTable) -> Option<usize> {
    let mut robots = table.rows().filter_map(|r| r.text("robot").ok()?.parse::<usize>().ok());
    let first = robots.next()?;
    robots.all(|r| r == first).then_some(first)
}

/// The located error of the shared reader's `e`, as the lab-log tools report it.
fn located(header: &[&str], e: CsvError) -> LogError {
    match e {
        CsvError::Read { path, source } => LogError::io(&path, source),
        CsvError::Header { path, found, expected } => {
            LogError::at(&path, 1, None, format!("header `{found}` is not {expected}"))
        }
        CsvError::MissingColumn { path, column, .. } => LogError::at(
            &path,
            1,
            Some(&column),
            "missing from the header: is this an omnitwin agents.csv?",
        ),
        CsvError::Truncated { path, why } => LogError::file(&path, why),
        CsvError::Fields {
            path,
            line,
            found,
            expected,
        } => LogError::at(
            &path,
            line,
            header.get(found).copied(),
            if found < expected {
                format!("{found} of {expected} fields: the line is cut short")
            } else {
                format!("{found} fields where the header has {expected}: a corrupt row?")
            },
        ),
        CsvError::Field {
            path,
            line,
            column,
            why,
        } => LogError::at(&path, line, (!column.is_empty()).then_some(column.as_str()), why),
    }
}

/// Parses robot `robot`'s (from 1) rows of an `agents.csv`, or the robot's own when every
/// row is one robot's (a robot's process writes such a log).
pub fn parse(path: &Path, text: &str, robot: usize) -> Result<LabRun, LogError> {
    let raw = text.lines().next().unwrap_or("");
    let header: Vec<&str> = raw.split(',').collect();
    super::log_error::check_header(path, 1, raw, &header, ',', "an omnitwin agents.csv")?;
    let table = CsvTable::parse(path, text, HeaderRule::Naming(COLUMNS)).map_err(|e| located(&header, e))?;
    let robot = only_robot(&table).unwrap_or(robot);
    let mut samples = Vec::new();
    let mut t0 = None;
    for row in table.rows() {
        let number = row.line();
        let num = |k: usize| -> Result<f64, LogError> {
            let v = row.number(COLUMNS[k]).map_err(|e| located(&header, e))?;
            if v.abs() > omni_scene::span_index::MAX_MAGNITUDE {
                return Err(LogError::at(
                    path,
                    number,
                    Some(COLUMNS[k]),
                    format!(
                        "`{}` is beyond +-{:e}: omnitwin never logs such a value; a corrupt row?",
                        row.text(COLUMNS[k]).unwrap_or_default(),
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
        let robots = |text: &str| {
            only_robot(&CsvTable::parse(Path::new("agents.csv"), text, HeaderRule::Naming(&["robot"])).unwrap())
        };
        let head = "t,robot,camera\n";
        assert_eq!(robots(&format!("{head}0,3,0\n0.1,3,1\n")), Some(3));
        assert_eq!(robots(&format!("{head}0,1,0\n0,2,0\n")), None);
        assert_eq!(robots(head), None);
    }
}
