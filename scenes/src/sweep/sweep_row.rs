//! One results row per run of a sweep: its values, seed, outcome and safety figures.

use super::PlannedRun;
use omni_runner::output::Summary;
use omni_scene::scene_override::inline;
use serde::{Deserialize, Serialize};

/// The outcome of one run, as `results.csv` has it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// Run folder name (`p<point>-r<repeat>`).
    pub run: String,
    /// Combination of values, from 0.
    pub point: usize,
    /// Repeat, from 0.
    pub repeat: usize,
    /// Seed the run used.
    pub seed: u64,
    /// The swept values, in axis order.
    pub values: Vec<String>,
    /// `ok`, `contact` (robots touched each other or an obstacle), `breach` (a safety
    /// distance was broken), `missed-target`, or `failed` (the run stopped with an error).
    pub outcome: String,
    /// Closest robot pair (m).
    pub min_robot_distance_m: Option<f64>,
    /// Closest robot pair minus `d_c` (m); negative is a breach.
    pub min_robot_margin_m: Option<f64>,
    /// Closest robot to an obstacle centre (m).
    pub min_obstacle_distance_m: Option<f64>,
    /// Closest obstacle approach minus `d_o` (m).
    pub min_obstacle_margin_m: Option<f64>,
    /// Robot-robot contacts (dynamic and full fidelity).
    pub robot_robot_contacts: Option<usize>,
    /// Robot-obstacle contacts.
    pub robot_obstacle_contacts: Option<usize>,
    /// Final formation error, max over links (m).
    pub formation_error_m: Option<f64>,
    /// Final distance to the target (m).
    pub target_distance_m: Option<f64>,
    /// Simulated seconds per wall second.
    pub real_time_factor: Option<f64>,
    /// The error, for a failed run.
    pub error: Option<String>,
}

impl SweepRow {
    /// The row of a finished run.
    pub fn from_summary(run: &PlannedRun, s: &Summary) -> Self {
        let contacts = s.contacts.as_ref();
        let touched = contacts.is_some_and(|c| c.robot_robot + c.robot_obstacle > 0);
        // Below the logs' micrometre a margin is no breach, only rounding.
        let breached = [&s.min_robot_distance, &s.min_obstacle_distance]
            .iter()
            .any(|a| a.as_ref().and_then(|a| a.margin_m).is_some_and(|m| m < -1e-6));
        let missed = s.target.as_ref().is_some_and(|t| !t.reached);
        let outcome = if touched {
            "contact"
        } else if breached {
            "breach"
        } else if missed {
            "missed-target"
        } else {
            "ok"
        };
        Self {
            outcome: outcome.into(),
            min_robot_distance_m: s.min_robot_distance.as_ref().map(|a| a.distance_m),
            min_robot_margin_m: s.min_robot_distance.as_ref().and_then(|a| a.margin_m),
            min_obstacle_distance_m: s.min_obstacle_distance.as_ref().map(|a| a.distance_m),
            min_obstacle_margin_m: s.min_obstacle_distance.as_ref().and_then(|a| a.margin_m),
            robot_robot_contacts: contacts.map(|c| c.robot_robot),
            robot_obstacle_contacts: contacts.map(|c| c.robot_obstacle),
            formation_error_m: s.final_formation.as_ref().map(|f| f.error_m),
            target_distance_m: s.target.as_ref().map(|t| t.final_distance_m),
            real_time_factor: Some(s.performance.real_time_factor),
            ..Self::failed(run, s.seed, String::new())
        }
    }

    /// The row of a run that stopped with `error`.
    pub fn failed(run: &PlannedRun, seed: u64, error: String) -> Self {
        Self {
            run: run.id.clone(),
            point: run.point,
            repeat: run.repeat,
            seed,
            values: run.overrides.iter().map(|o| inline(&o.value)).collect(),
            outcome: "failed".into(),
            min_robot_distance_m: None,
            min_robot_margin_m: None,
            min_obstacle_distance_m: None,
            min_obstacle_margin_m: None,
            robot_robot_contacts: None,
            robot_obstacle_contacts: None,
            formation_error_m: None,
            target_distance_m: None,
            real_time_factor: None,
            error: (!error.is_empty()).then_some(error),
        }
    }
}

/// `results.csv`: a header (`run, point, repeat, seed`, the swept fields, then the
/// figures) and the rows in run order.
pub fn results_csv(fields: &[String], rows: &[SweepRow]) -> String {
    let opt = |v: Option<f64>| v.map(|x| format!("{x:.6}")).unwrap_or_default();
    let cnt = |v: Option<usize>| v.map(|x| x.to_string()).unwrap_or_default();
    let mut out = String::from("run,point,repeat,seed");
    for f in fields {
        out.push(',');
        out.push_str(&quote(f));
    }
    out.push_str(
        ",outcome,min_robot_distance_m,min_robot_margin_m,min_obstacle_distance_m,min_obstacle_margin_m,\
         robot_robot_contacts,robot_obstacle_contacts,formation_error_m,target_distance_m,real_time_factor,error\n",
    );
    for r in rows {
        let mut cells = vec![
            r.run.clone(),
            r.point.to_string(),
            r.repeat.to_string(),
            r.seed.to_string(),
        ];
        cells.extend(r.values.iter().map(|v| quote(v)));
        cells.extend([
            r.outcome.clone(),
            opt(r.min_robot_distance_m),
            opt(r.min_robot_margin_m),
            opt(r.min_obstacle_distance_m),
            opt(r.min_obstacle_margin_m),
            cnt(r.robot_robot_contacts),
            cnt(r.robot_obstacle_contacts),
            opt(r.formation_error_m),
            opt(r.target_distance_m),
            r.real_time_factor.map(|x| format!("{x:.2}")).unwrap_or_default(),
            quote(r.error.as_deref().unwrap_or("")),
        ]);
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// A CSV cell: quoted when it holds a comma, quote or line break.
fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}
