//! End-to-end test helpers: run a shipped scene into a temporary folder and read back
//! what a user would read: `summary.json` and `poses.csv`.

pub use omni_runner::runner::Fidelity;
use omni_scenes::{RunOptions, Scene, run_scene};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is inside the repo")
        .to_path_buf()
}

/// A shipped thesis scene by file stem, e.g. `4.6.1-ring-square`.
pub fn thesis_scene(stem: &str) -> Scene {
    let path = repo_root().join("scenes/thesis").join(format!("{stem}.toml"));
    Scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// One row of `poses.csv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseRow {
    /// Time (s).
    pub t: f64,
    /// Robot, from 1.
    pub robot: usize,
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Yaw (rad).
    pub psi: f64,
}

/// What a run left on disk.
pub struct RunArtifacts {
    /// Keeps the folder alive.
    pub dir: tempfile::TempDir,
    /// `summary.json`.
    pub summary: Value,
    /// `poses.csv` rows.
    pub poses: Vec<PoseRow>,
}

/// The number at `path` (dot-separated keys or array indices, e.g. `final_formation.error_m`,
/// `tracker.position_error_m.1`) of a run's
/// `summary.json`: a missing field, a `null` (how a NaN or an infinity is written) or a
/// non-number fails the test, so no check is skipped when a figure goes missing.
pub fn figure(summary: &Value, path: &str) -> f64 {
    let value = path.split('.').fold(summary, |v, key| match (v, key.parse::<usize>()) {
        (Value::Array(items), Ok(i)) => items.get(i).unwrap_or(&Value::Null),
        _ => &v[key],
    });
    match value.as_f64() {
        Some(x) if x.is_finite() => x,
        _ => panic!("summary.json has no finite {path}: {value} in {summary}"),
    }
}

/// With a `bound`, the figure `section.key` of `summary` must be at most it (returned);
/// without one the scene has no such outcome and `section` must be `null`, not a figure
/// nobody checks. `what` names the run in the message.
pub fn assert_at_most(summary: &Value, section: &str, key: &str, bound: Option<f64>, what: &str) -> Option<f64> {
    match bound {
        Some(bound) => {
            let x = figure(summary, &format!("{section}.{key}"));
            assert!(x <= bound, "{what}: {section}.{key} {x}, at most {bound}");
            Some(x)
        }
        None => {
            assert!(summary[section].is_null(), "{what}: {section} {}", summary[section]);
            None
        }
    }
}

/// The lowest margins (m) a lab experiment must keep to its safety distances: the closest
/// robot pair less `d_c`, the closest robot-obstacle approach less `d_o`; `None` where the
/// scene has no such distance (its summary must then have no margin either).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyMargins {
    /// Least margin to `d_c` (m).
    pub robots: Option<f64>,
    /// Least margin to `d_o` (m).
    pub obstacles: Option<f64>,
}

/// Fails unless `summary` keeps `margins` (naming `what` and the measured margin).
pub fn assert_margins(summary: &Value, margins: SafetyMargins, what: &str) {
    for (key, least) in [
        ("min_robot_distance", margins.robots),
        ("min_obstacle_distance", margins.obstacles),
    ] {
        match least {
            Some(least) => {
                let margin = figure(summary, &format!("{key}.margin_m"));
                assert!(
                    margin >= least,
                    "{what}: {key} margin {margin:.4} m, at least {least} m expected: {}",
                    summary[key]
                );
            }
            None => assert!(
                summary[key]["margin_m"].is_null(),
                "{what}: {key} has a margin where the scene has no safety distance: {}",
                summary[key]
            ),
        }
    }
}

/// The least margins of each lab experiment: `(scene, to d_c, to d_o)` (m).
pub type MarginTable = [(&'static str, Option<f64>, Option<f64>); 4];

/// The margins every thesis lab experiment keeps at dynamic and at full fidelity (camera at
/// 4 or 30 Hz, network ideal or 50 ms with 5 % loss). Measured, least over those runs:
/// 3.7 +0.3 mm to `d_o`; 5.4 +8.1 mm to `d_c`; 5.8 +54.7 mm to `d_c` and +1.4 mm to `d_o`.
/// The obstacle task holds a robot on its `d_o` circle, so it may sit a millimetre inside;
/// the collision margins are held to about half of what is measured.
pub const LAB_MARGINS: MarginTable = [
    ("3.7-single-robot-obstacle-lab", None, Some(-0.001)),
    ("4.7-four-robot-square-lab", None, None),
    ("5.4-two-robot-collision-lab", Some(0.004), None),
    ("5.8-two-robots-obstacle-target-lab", Some(0.04), Some(-0.001)),
];

/// `stem`'s row of `table`.
pub fn margins_in(table: &MarginTable, stem: &str) -> SafetyMargins {
    let &(_, robots, obstacles) = table
        .iter()
        .find(|(s, ..)| *s == stem)
        .unwrap_or_else(|| panic!("{stem} is not a lab experiment"));
    SafetyMargins { robots, obstacles }
}

/// `stem`'s row of [`LAB_MARGINS`].
pub fn lab_margins(stem: &str) -> SafetyMargins {
    margins_in(&LAB_MARGINS, stem)
}

impl RunArtifacts {
    /// Path of a file in the run folder.
    pub fn file(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// Positions of every robot at time `t` (s), in robot order.
    pub fn positions_at(&self, t: f64) -> Vec<[f64; 2]> {
        let mut rows: Vec<&PoseRow> = self.poses.iter().filter(|r| (r.t - t).abs() < 1e-9).collect();
        rows.sort_by_key(|r| r.robot);
        assert!(!rows.is_empty(), "no poses at t = {t}");
        rows.iter().map(|r| [r.x, r.y]).collect()
    }

    /// Mission state names from `summary.json`, in the order entered.
    pub fn mission_states(&self) -> Vec<String> {
        let states = self.summary["mission_states"].as_array().expect("mission_states");
        states
            .iter()
            .map(|e| e["state"].as_str().expect("state name").to_string())
            .collect()
    }

    /// The last time in `poses.csv`.
    pub fn last_time(&self) -> f64 {
        self.poses.last().map_or(0.0, |r| r.t)
    }
}

/// Reads `poses.csv`, checking its header.
pub fn read_poses(path: &Path) -> Vec<PoseRow> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,robot,x,y,psi"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 5, "bad row {l}");
            PoseRow {
                t: f[0].parse().unwrap(),
                robot: f[1].parse().unwrap(),
                x: f[2].parse().unwrap(),
                y: f[3].parse().unwrap(),
                psi: f[4].parse().unwrap(),
            }
        })
        .collect()
}

/// Runs a scene in kinematic fidelity without the figure and reads its outputs.
pub fn run(scene: &Scene) -> RunArtifacts {
    run_with(scene, Fidelity::Kinematic, false)
}

/// Runs a scene, optionally drawing the figure, and reads its outputs.
pub fn run_with(scene: &Scene, fidelity: Fidelity, plot: bool) -> RunArtifacts {
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        fidelity,
        out_dir: dir.path().to_path_buf(),
        progress: false,
        plot,
        video: None,
        window: false,
        camera_images: false,
    };
    run_scene(scene, &opts).unwrap_or_else(|e| panic!("{}: {e}", scene.name));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    let poses = read_poses(&dir.path().join("poses.csv"));
    RunArtifacts { dir, summary, poses }
}

/// Minimum distance between any two robots over all rows of `poses.csv` (m).
pub fn min_robot_distance(poses: &[PoseRow]) -> f64 {
    let mut best = f64::INFINITY;
    let mut i = 0;
    while i < poses.len() {
        let t = poses[i].t;
        let j = poses[i..].iter().position(|r| r.t != t).map_or(poses.len(), |k| i + k);
        for a in i..j {
            for b in a + 1..j {
                best = best.min((poses[a].x - poses[b].x).hypot(poses[a].y - poses[b].y));
            }
        }
        i = j;
    }
    best
}

/// Minimum distance from any robot to any of `obstacles` over `poses.csv` (m).
pub fn min_obstacle_distance(poses: &[PoseRow], obstacles: &[[f64; 2]]) -> f64 {
    poses
        .iter()
        .flat_map(|r| obstacles.iter().map(move |o| (r.x - o[0]).hypot(r.y - o[1])))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_figure_is_read_through_keys_and_indices() {
        let s: Value = serde_json::json!({"tracker": {"position_error_m": [0.001, 0.004]}, "a": {"b": 2}});
        assert_eq!(figure(&s, "tracker.position_error_m.1"), 0.004);
        assert_eq!(figure(&s, "a.b"), 2.0);
    }

    #[test]
    #[should_panic(expected = "no finite final_formation.error_m")]
    fn a_missing_figure_fails() {
        figure(&serde_json::json!({"final_formation": {}}), "final_formation.error_m");
    }

    #[test]
    #[should_panic(expected = "no finite final_formation.error_m")]
    fn a_nan_written_as_null_fails() {
        figure(
            &serde_json::json!({"final_formation": {"error_m": null}}),
            "final_formation.error_m",
        );
    }

    #[test]
    #[should_panic(expected = "margin")]
    fn a_margin_below_the_least_fails() {
        let s = serde_json::json!({"min_robot_distance": {"margin_m": 0.001}, "min_obstacle_distance": null});
        assert_margins(
            &s,
            SafetyMargins {
                robots: Some(0.004),
                obstacles: None,
            },
            "test",
        );
    }
}
