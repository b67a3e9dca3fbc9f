//! Whether a finished run's logs are complete: every file there under this version's
//! header, every row written, each file ending in a whole line.

use omni_logs::csv_table::{CsvTable, HeaderRule};
use omni_logs::log_headers::{POSES_HEADER, TRACKER_HEADER};
use std::path::Path;

/// Rows found in a run's logs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LogCheck {
    /// Data rows of `poses.csv`.
    pub poses: usize,
    /// Data rows of `agents.csv`.
    pub agents: usize,
    /// Data rows of `tracker.csv` (0 without a camera).
    pub tracker: usize,
}

/// `name` in `dir`, read by the one CSV reader under this version's `rule` (its header, a
/// whole last line, every row's fields).
fn table(dir: &Path, name: &str, rule: HeaderRule) -> Result<CsvTable, String> {
    CsvTable::read(&dir.join(name), rule).map_err(|e| e.to_string())
}

/// Checks the logs `omnitwin run` wrote into `dir` for a run of `robots` robots logged
/// every `log_period` s, with controllers ticking every `tick_period` s.
pub fn check_logs(dir: &Path, robots: usize, log_period: f64, tick_period: f64) -> Result<LogCheck, String> {
    let summary_path = dir.join("summary.json");
    let summary: serde_json::Value = std::fs::read_to_string(&summary_path)
        .map_err(|e| e.to_string())
        .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()))
        .map_err(|e| format!("{}: {e}", summary_path.display()))?;
    let duration = summary["duration_s"]
        .as_f64()
        .ok_or_else(|| format!("{}: no duration_s", summary_path.display()))?;
    // Truth at every log period from 0 to the end, every robot.
    let poses = table(dir, "poses.csv", HeaderRule::Exactly(POSES_HEADER))?;
    let samples = (duration / log_period + 1e-9).floor() as usize + 1;
    if poses.rows().len() != samples * robots {
        return Err(format!(
            "poses.csv: {} rows, {samples} samples of {robots} robots expected",
            poses.rows().len()
        ));
    }
    let last_t = match poses.rows().next_back() {
        Some(row) => row.number("t").map_err(|e| e.to_string())?,
        None => return Err("poses.csv: no rows".into()),
    };
    if (last_t - (samples - 1) as f64 * log_period).abs() > 1e-6 {
        return Err(format!(
            "poses.csv ends at t = {last_t} s, not at the run's end ({duration} s)"
        ));
    }
    // Every robot ticked all along: its tick count and its last tick at the end.
    let agents = table(dir, "agents.csv", HeaderRule::Agents)?;
    let mut per_robot = vec![(0usize, f64::NEG_INFINITY); robots];
    for row in agents.rows() {
        let t = row.number("t").map_err(|e| e.to_string())?;
        let r = row.count("robot").map_err(|e| e.to_string())? as usize;
        let slot = per_robot
            .get_mut(r.wrapping_sub(1))
            .ok_or_else(|| format!("agents.csv: robot {r} of {robots}"))?;
        *slot = (slot.0 + 1, slot.1.max(t));
    }
    let ticks = (duration / tick_period).floor() as usize;
    // A robot outside ticks in its own program: the twin counts its wheel commands, one
    // per tick in lockstep.
    for r in summary["external"]["robots"].as_array().into_iter().flatten() {
        let (Some(k), Some(commands)) = (r["robot"].as_u64(), r["commands"].as_u64()) else {
            return Err(format!(
                "{}: a robot outside without its number or commands",
                summary_path.display()
            ));
        };
        if let Some(slot) = per_robot.get_mut((k as usize).wrapping_sub(1)) {
            *slot = (commands as usize, duration);
        }
    }
    for (i, &(n, last)) in per_robot.iter().enumerate() {
        if n < ticks || last < duration - 2.0 * tick_period {
            return Err(format!(
                "agents.csv: robot {} ticked {n} times up to {last} s; {ticks} ticks to {duration} s expected",
                i + 1
            ));
        }
    }
    // One row per robot per frame the lab PC tracked.
    let tracker = match summary["tracker"]["frames_tracked"].as_u64() {
        Some(frames) => {
            let rows = table(dir, "tracker.csv", HeaderRule::Exactly(TRACKER_HEADER))?
                .rows()
                .len();
            if rows as u64 != frames * robots as u64 {
                return Err(format!(
                    "tracker.csv: {rows} rows for {frames} frames of {robots} robots"
                ));
            }
            rows
        }
        None => 0,
    };
    Ok(LogCheck {
        poses: poses.rows().len(),
        agents: agents.rows().len(),
        tracker,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use omni_runner::run::run_scene;
    use omni_runner::runner::{Fidelity, RunOptions};

    #[test]
    fn complete_logs_pass_and_a_cut_or_missing_row_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let scene = omni_scene::scene_family::ring_grid(3, 1.0);
        let opts = RunOptions {
            fidelity: Fidelity::Kinematic,
            out_dir: dir.path().to_path_buf(),
            progress: false,
            plot: false,
            video: None,
            window: false,
            camera_images: false,
        };
        run_scene(&scene, &opts).unwrap();
        let (log, tick) = (
            scene.log_every as f64 * scene.step,
            scene.agent_every as f64 * scene.step,
        );
        let ok = check_logs(dir.path(), 3, log, tick).unwrap();
        assert_eq!(ok.poses, 3 * ((1.0 / log).round() as usize + 1));
        assert_eq!(ok.agents, 3 * 10);

        let poses = dir.path().join("poses.csv");
        let text = std::fs::read_to_string(&poses).unwrap();
        std::fs::write(&poses, &text[..text.len() - 3]).unwrap();
        let e = check_logs(dir.path(), 3, log, tick).unwrap_err();
        assert!(e.contains("poses.csv: truncated") && e.contains("no line end"), "{e}");

        let mut lines: Vec<&str> = text.lines().collect();
        lines.remove(5);
        std::fs::write(&poses, lines.join("\n") + "\n").unwrap();
        let e = check_logs(dir.path(), 3, log, tick).unwrap_err();
        assert!(e.contains("poses.csv:") && e.contains("rows"), "{e}");
    }
}
