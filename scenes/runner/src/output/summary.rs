//! `summary.json`: the outcome of a run in numbers.

use serde::Serialize;

/// A closest approach, robots and obstacles counted from 1.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ClosestApproach {
    /// Centre-to-centre distance (m).
    pub distance_m: f64,
    /// When (s).
    pub time_s: f64,
    /// `[robot, robot]` or `[robot, obstacle]`.
    pub between: [usize; 2],
    /// The safety distance it is judged against (`d_c` or `d_o`, m), if the scene has one.
    pub safety_distance_m: Option<f64>,
    /// `distance_m - safety_distance_m` (m); negative means the safety distance was broken.
    pub margin_m: Option<f64>,
}

/// The final formation.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FormationOutcome {
    /// Name of the shape held at the end.
    pub shape: String,
    /// Max over links of `|z_k - z_k^d|` at the end (m).
    pub error_m: f64,
    /// Its mean over the run's last tenth (m), every step from `tail_from_s`.
    pub tail_mean_error_m: f64,
    /// Its largest value over the run's last tenth (m).
    pub tail_max_error_m: f64,
    /// When the last tenth began (s).
    pub tail_from_s: f64,
}

/// A mission state and when it was entered.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StateEntry {
    /// State name.
    pub state: String,
    /// Entry time (s).
    pub entered_s: f64,
}

/// How close the run got to its target.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct TargetOutcome {
    /// Target position (m).
    pub position: [f64; 2],
    /// What is measured: `robot 1` or `formation centroid`.
    pub measured_from: String,
    /// Distance at the end (m).
    pub final_distance_m: f64,
    /// Tolerance (m).
    pub tolerance_m: f64,
    /// `final_distance_m <= tolerance_m`.
    pub reached: bool,
}

/// Contacts of a `dynamic` run (from `contacts.csv`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ContactSummary {
    /// Robot-robot touches (a bounce within 50 ms counted once).
    pub robot_robot: usize,
    /// Robot-obstacle touches.
    pub robot_obstacle: usize,
    /// Robot-wall touches.
    pub robot_wall: usize,
    /// The first contact, in words.
    pub first: Option<String>,
}

/// Wall-clock figures; the only part of the summary that differs between identical runs.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Performance {
    /// Wall time of the simulation loop (s).
    pub wall_time_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Scene file.
    pub file: String,
    /// The overrides applied to the file (`--set`, `--fault`, a sweep's point), each as
    /// `field=value` with a TOML value; none written when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<String>,
    /// Fidelity level.
    pub fidelity: String,
    /// Contacts (`dynamic` fidelity only).
    pub contacts: Option<ContactSummary>,
    /// The lab PC's tracker against the truth (`full` fidelity only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tracker: Option<super::lab_stats::TrackerStats>,
    /// The lab network's packets (`full` fidelity only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub network: Option<super::lab_stats::NetworkStats>,
    /// The robots whose controllers ran outside the twin (`omnitwin world` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub external: Option<super::external_stats::ExternalStats>,
    /// Seed.
    pub seed: u64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// World step (s).
    pub step_s: f64,
    /// Number of robots.
    pub robots: usize,
    /// Closest pair of robots.
    pub min_robot_distance: Option<ClosestApproach>,
    /// Closest approach of a robot to an obstacle centre.
    pub min_obstacle_distance: Option<ClosestApproach>,
    /// The final formation.
    pub final_formation: Option<FormationOutcome>,
    /// Mission states in the order entered.
    pub mission_states: Vec<StateEntry>,
    /// Target outcome.
    pub target: Option<TargetOutcome>,
    /// Timing.
    pub performance: Performance,
}
