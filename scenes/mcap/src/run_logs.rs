//! A finished run's folder read back: `summary.json` and every CSV log, typed, checked
//! against each other (robot numbers in range, logs reaching the run's end).

use crate::csv_table::{self, CsvRow, CsvTable, time_ns};
use crate::error::ExportError;
use omni_logs::agent_log::{AGENTS_HEAD, AGENTS_HEADER, AGENTS_TAIL};
use omni_logs::log_headers::{CONTACTS_HEADER, FAULTS_HEADER, POSES_HEADER, TRACKER_HEADER, WHEELS_HEADER};
use std::path::{Path, PathBuf};

/// A robot's true pose (`poses.csv`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseRow {
    /// Time (ns of simulated time).
    pub t: u64,
    /// Robot (from 0).
    pub robot: usize,
    /// `[x (m), y (m), psi (rad)]`.
    pub pose: [f64; 3],
}

/// One controller tick of one robot (`agents.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct AgentRow {
    /// Time (ns).
    pub t: u64,
    /// Robot (from 0).
    pub robot: usize,
    /// The camera pose received this tick `[x, y, psi]` and when its frame was exposed (s).
    pub camera: Option<([f64; 3], Option<f64>)>,
    /// The observer's estimate `[x (m), y (m), psi (rad)]`.
    pub estimate: [f64; 3],
    /// The controller's own cells: the thesis' typed, any other's as written.
    pub own: OwnCells,
    /// Commanded `[vx (m/s), vy (m/s), r (rad/s)]`.
    pub command: [f64; 3],
    /// Wheel speeds (rad/s).
    pub wheel_speeds: [f64; 3],
    /// Servo commands.
    pub servo_commands: [f64; 3],
}

/// A controller's own cells of one `agents.csv` row.
#[derive(Clone, Debug, PartialEq)]
pub enum OwnCells {
    /// The thesis controller's.
    Thesis(ThesisCells),
    /// Another controller's, in [`RunLogs::agent_columns`] order, as written.
    Columns(Vec<String>),
}

/// The thesis controller's own columns of one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct ThesisCells {
    /// Neighbours heard.
    pub neighbours: u64,
    /// Mission state name.
    pub mission_state: String,
    /// Formation shape (from 1).
    pub formation: u64,
    /// The mission task's velocity (m/s).
    pub mission_velocity: [f64; 2],
    /// The lowest task's velocity (m/s).
    pub lowest_velocity: [f64; 2],
    /// Obstacle avoided (from 1; 0 none).
    pub obstacle_active: u64,
    /// Robot avoided (from 1; 0 none).
    pub collision_with: u64,
    /// The group's obstacle task is active.
    pub group_obstacle_active: bool,
}

impl AgentRow {
    /// The thesis controller's cells, if it wrote the row.
    pub fn thesis(&self) -> Option<&ThesisCells> {
        match &self.own {
            OwnCells::Thesis(t) => Some(t),
            OwnCells::Columns(_) => None,
        }
    }
}

/// A contact starting or ending (`contacts.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactRow {
    /// Time (ns).
    pub t: u64,
    /// `start` or `end`.
    pub event: String,
    /// The two parties (`robot 1`, `obstacle 2`, `wall`).
    pub between: [String; 2],
    /// Peak normal force (N).
    pub peak_force_n: f64,
    /// Closing speed at impact (m/s).
    pub impact_speed: f64,
}

/// One wheel at one log period (`wheels.csv`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelRow {
    /// Time (ns).
    pub t: u64,
    /// Robot (from 0).
    pub robot: usize,
    /// Wheel (from 0).
    pub wheel: usize,
    /// `[command, shaft_speed, slip, drive_force, normal_load, current, voltage]`.
    pub values: [f64; 7],
}

/// One robot in one tracked frame (`tracker.csv`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerRow {
    /// Frame number (from 0).
    pub frame: u64,
    /// Exposure time (ns).
    pub exposed: u64,
    /// Arrival at the lab PC (ns).
    pub delivered: u64,
    /// Robot (from 0).
    pub robot: usize,
    /// Where the tracker saw it `[x, y, psi]`, if it did.
    pub seen: Option<[f64; 3]>,
}

/// A fault starting or ending (`faults.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct FaultRow {
    /// Time (ns).
    pub t: u64,
    /// `start` or `end`.
    pub event: String,
    /// Fault kind.
    pub fault: String,
    /// Its number in the scene (from 1).
    pub index: u64,
    /// Its parameters.
    pub detail: String,
}

/// Everything a run folder holds that `run.mcap` shows.
#[derive(Debug)]
pub struct RunLogs {
    /// The folder.
    pub dir: PathBuf,
    /// `summary.json` less its wall-clock `performance` block.
    pub summary: serde_json::Map<String, serde_json::Value>,
    /// Robots in the run.
    pub robots: usize,
    /// `poses.csv`.
    pub poses: Vec<PoseRow>,
    /// `agents.csv`.
    pub agents: Vec<AgentRow>,
    /// The controller's own columns of `agents.csv` (between the common ones).
    pub agent_columns: Vec<String>,
    /// `contacts.csv` (`dynamic` and `full` fidelity).
    pub contacts: Vec<ContactRow>,
    /// `wheels.csv` (`dynamic` and `full` fidelity).
    pub wheels: Vec<WheelRow>,
    /// `tracker.csv` (`full` fidelity).
    pub tracker: Vec<TrackerRow>,
    /// `faults.csv` (scenes with faults).
    pub faults: Vec<FaultRow>,
}

impl RunLogs {
    /// Reads the run in `dir`, whose scene logs poses every `log_period` (s).
    pub fn read(dir: &Path, log_period: f64) -> Result<Self, ExportError> {
        let summary_path = dir.join("summary.json");
        let summary = read_summary(dir)?;
        let field = |field: &'static str, why: String| ExportError::Summary {
            path: summary_path.clone(),
            field,
            why,
        };
        let robots = summary
            .get("robots")
            .and_then(serde_json::Value::as_u64)
            .filter(|&n| n > 0)
            .ok_or_else(|| field("robots", "missing or not a positive whole number".into()))?
            as usize;
        let fidelity = summary.get("fidelity").and_then(|v| v.as_str()).unwrap_or("");
        let dynamic = match fidelity {
            "kinematic" => false,
            "dynamic" | "full" => true,
            other => {
                return Err(field(
                    "fidelity",
                    format!("`{other}` is none of kinematic, dynamic, full"),
                ));
            }
        };
        let robot = |row: &CsvRow<'_>, column: &'static str| -> Result<usize, ExportError> {
            let n = row.count(column)? as usize;
            if n == 0 || n > robots {
                return Err(row
                    .error(column, format!("robot {n} where the run has robots 1 to {robots}"))
                    .into());
            }
            Ok(n - 1)
        };
        let table = |name: &str, header: &'static str, required: bool| -> Result<Option<CsvTable>, ExportError> {
            let path = dir.join(name);
            if !path.exists() && !required {
                return Ok(None);
            }
            if !path.exists() {
                return Err(ExportError::Truncated {
                    path,
                    why: format!("missing, where a {fidelity} run writes it"),
                });
            }
            csv_table::read(&path, header).map(Some)
        };

        let poses_table = table("poses.csv", POSES_HEADER, true)?.expect("required");
        let mut poses = Vec::new();
        for r in poses_table.rows() {
            poses.push(PoseRow {
                t: time_ns(&r, "t")?,
                robot: robot(&r, "robot")?,
                pose: [r.number("x")?, r.number("y")?, r.number("psi")?],
            });
        }
        check_reaches_end(
            &summary,
            &summary_path,
            &poses_table,
            poses.last().map(|p| p.t),
            log_period,
        )?;

        let agents_table = csv_table::read_agents(&dir.join("agents.csv"))?;
        let thesis = agents_table.columns().join(",") == AGENTS_HEADER;
        let head = AGENTS_HEAD.split(',').count();
        let tail = AGENTS_TAIL.split(',').count();
        let all = agents_table.columns();
        let agent_columns = all[head..all.len() - tail].to_vec();
        let mut agents = Vec::new();
        for r in agents_table.rows() {
            let own = if thesis {
                OwnCells::Thesis(thesis_cells(&r)?)
            } else {
                OwnCells::Columns(
                    agent_columns
                        .iter()
                        .map(|c| r.text(c).map(str::to_string))
                        .collect::<Result<_, _>>()?,
                )
            };
            agents.push(agent_row(&r, robot(&r, "robot")?, own)?);
        }
        let mut contacts = Vec::new();
        for r in table("contacts.csv", CONTACTS_HEADER, dynamic)?
            .iter()
            .flat_map(CsvTable::rows)
        {
            contacts.push(ContactRow {
                t: time_ns(&r, "t")?,
                event: r.text("event")?.to_string(),
                between: [r.text("a")?.to_string(), r.text("b")?.to_string()],
                peak_force_n: r.number("peak_force_n")?,
                impact_speed: r.number("impact_speed")?,
            });
        }
        let mut wheels = Vec::new();
        for r in table("wheels.csv", WHEELS_HEADER, dynamic)?
            .iter()
            .flat_map(CsvTable::rows)
        {
            let wheel = r.count("wheel")? as usize;
            if !(1..=3).contains(&wheel) {
                return Err(r
                    .error("wheel", format!("wheel {wheel} where a robot has wheels 1 to 3"))
                    .into());
            }
            let mut values = [0.0; 7];
            for (v, c) in values.iter_mut().zip(WHEEL_COLUMNS) {
                *v = r.number(c)?;
            }
            wheels.push(WheelRow {
                t: time_ns(&r, "t")?,
                robot: robot(&r, "robot")?,
                wheel: wheel - 1,
                values,
            });
        }
        let mut tracker = Vec::new();
        for r in table("tracker.csv", TRACKER_HEADER, false)?
            .iter()
            .flat_map(CsvTable::rows)
        {
            let seen = match (r.maybe_number("x")?, r.maybe_number("y")?, r.maybe_number("psi")?) {
                (Some(x), Some(y), Some(psi)) => Some([x, y, psi]),
                (None, None, None) => None,
                _ => return Err(r.error("x", "x, y and psi must be all given or all empty").into()),
            };
            tracker.push(TrackerRow {
                frame: r.count("frame")?,
                exposed: time_ns(&r, "exposed")?,
                delivered: time_ns(&r, "delivered")?,
                robot: robot(&r, "robot")?,
                seen,
            });
        }
        let mut faults = Vec::new();
        for r in table("faults.csv", FAULTS_HEADER, false)?
            .iter()
            .flat_map(CsvTable::rows)
        {
            faults.push(FaultRow {
                t: time_ns(&r, "t")?,
                event: r.text("event")?.to_string(),
                fault: r.text("fault")?.to_string(),
                index: r.count("index")?,
                detail: r.text("detail")?.to_string(),
            });
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            summary,
            robots,
            poses,
            agents,
            agent_columns,
            contacts,
            wheels,
            tracker,
            faults,
        })
    }

    /// The run's fidelity (`kinematic`, `dynamic` or `full`).
    pub fn fidelity(&self) -> &str {
        self.summary.get("fidelity").and_then(|v| v.as_str()).unwrap_or("")
    }
}

/// The value columns of `wheels.csv`, in [`WheelRow::values`] order.
pub const WHEEL_COLUMNS: [&str; 7] = [
    "command",
    "shaft_speed",
    "slip",
    "drive_force",
    "normal_load",
    "current",
    "voltage",
];

/// `summary.json` of the run in `dir`, less its wall-clock `performance` block, with the
/// fields every version's run has checked present.
pub fn read_summary(dir: &Path) -> Result<serde_json::Map<String, serde_json::Value>, ExportError> {
    let path = &dir.join("summary.json");
    if !path.is_file() {
        return Err(ExportError::NotARun { dir: dir.to_path_buf() });
    }
    // A run's summary is a few kB; a gigabyte there is no run's.
    let text = omni_logs::files::read_bytes_capped(path, 64 << 20).map_err(|source| ExportError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let value: serde_json::Value = serde_json::from_slice(&text).map_err(|e| ExportError::Summary {
        path: path.to_path_buf(),
        field: "",
        why: format!("not JSON ({e}); the run did not finish: run the scene again"),
    })?;
    let serde_json::Value::Object(mut map) = value else {
        return Err(ExportError::Summary {
            path: path.to_path_buf(),
            field: "",
            why: "not a JSON object".into(),
        });
    };
    for field in ["scene", "file", "fidelity", "seed", "duration_s", "step_s", "robots"] {
        if !map.contains_key(field) {
            return Err(ExportError::Summary {
                path: path.to_path_buf(),
                field,
                why: "missing: the run was written by another omnitwin version, or is not a run's summary; run its scene again".into(),
            });
        }
    }
    map.remove("performance");
    Ok(map)
}

/// `poses.csv` cut at a line end passes the row checks: its last time against the
/// summary's duration shows it (a run that the lab stopped early says so in `external`).
fn check_reaches_end(
    summary: &serde_json::Map<String, serde_json::Value>,
    summary_path: &Path,
    poses: &CsvTable,
    last: Option<u64>,
    log_period: f64,
) -> Result<(), ExportError> {
    let number = |field: &'static str| {
        summary
            .get(field)
            .and_then(serde_json::Value::as_f64)
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| ExportError::Summary {
                path: summary_path.to_path_buf(),
                field,
                why: "not a finite number of seconds at least 0".into(),
            })
    };
    let duration = number("duration_s")?;
    let step = number("step_s")?;
    let stopped = summary
        .get("external")
        .and_then(|e| e.get("ended_by"))
        .and_then(|e| e.as_str())
        .is_some_and(|e| e != "end");
    let last_s = last.map_or(-1.0, |t| t as f64 * 1e-9);
    // The last row is within one log period of the end.
    if !stopped && last_s + log_period + step + 1e-6 < duration {
        return Err(ExportError::Truncated {
            path: poses.path().to_path_buf(),
            why: format!("its last row is at {last_s:.3} s of a {duration} s run"),
        });
    }
    Ok(())
}

fn agent_row(r: &CsvRow<'_>, robot: usize, own: OwnCells) -> Result<AgentRow, ExportError> {
    let camera = match r.count("camera")? {
        0 => None,
        1 => Some((
            [r.number("camera_x")?, r.number("camera_y")?, r.number("camera_psi")?],
            r.maybe_number("camera_exposed")?,
        )),
        n => {
            return Err(r
                .error("camera", format!("{n} where 0 (no pose) or 1 (a pose) belongs"))
                .into());
        }
    };
    let triple = |a, b, c| -> Result<[f64; 3], ExportError> { Ok([r.number(a)?, r.number(b)?, r.number(c)?]) };
    Ok(AgentRow {
        t: time_ns(r, "t")?,
        robot,
        camera,
        estimate: triple("est_x", "est_y", "est_psi")?,
        own,
        command: triple("vx", "vy", "r")?,
        wheel_speeds: triple("w1", "w2", "w3")?,
        servo_commands: triple("servo1", "servo2", "servo3")?,
    })
}

fn thesis_cells(r: &CsvRow<'_>) -> Result<ThesisCells, ExportError> {
    let pair = |a, b| -> Result<[f64; 2], ExportError> { Ok([r.number(a)?, r.number(b)?]) };
    Ok(ThesisCells {
        neighbours: r.count("neighbours")?,
        mission_state: r.text("mission_state")?.to_string(),
        formation: r.count("formation")?,
        mission_velocity: pair("mission_vx", "mission_vy")?,
        lowest_velocity: pair("lowest_vx", "lowest_vy")?,
        obstacle_active: r.count("obstacle_active")?,
        collision_with: r.count("collision_with")?,
        group_obstacle_active: r.count("group_obstacle_active")? != 0,
    })
}
