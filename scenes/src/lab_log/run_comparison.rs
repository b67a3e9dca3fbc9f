//! One lab run held against the twin: the figures (`RunComparison`) and the tracks drawn
//! (`ComparedTracks`) of replaying its logged commands kinematically, through the twin and
//! by wheel odometry.

use super::lab_run::LabRun;
use super::replay::{self, Trajectory};
use super::run_metrics::{commanded_distance, lab_track, track_error, wheel_speed_rmse};
use omni_twin::profile::RobotProfile;
use serde::Serialize;

/// One run compared: lab, twin, kinematic replay and wheel odometry side by side.
#[derive(Clone, Debug, Serialize)]
pub struct RunComparison {
    /// The log.
    pub file: String,
    /// Commanded direction in the robot frame (deg).
    pub direction_deg: f64,
    /// Commanded speed (m/s).
    pub speed_mps: f64,
    /// Distance the camera saw travelled (m).
    pub distance_m: f64,
    /// Distance commanded (m).
    pub commanded_distance_m: f64,
    /// Twin: final position error (m).
    pub twin_final_error_m: f64,
    /// Twin: RMSE over the camera samples (m).
    pub twin_ate_m: f64,
    /// Kinematic replay of the commands: final position error (m).
    pub kinematic_final_error_m: f64,
    /// Kinematic replay: RMSE (m).
    pub kinematic_ate_m: f64,
    /// Wheel odometry: final position error (m), where the log has encoders.
    pub odometry_final_error_m: Option<f64>,
    /// Wheel odometry: RMSE (m).
    pub odometry_ate_m: Option<f64>,
    /// Lab distance over commanded distance.
    pub lab_speed_ratio: f64,
    /// Twin distance over commanded distance.
    pub twin_speed_ratio: f64,
    /// Kinematic replay distance over commanded distance.
    pub kinematic_speed_ratio: f64,
    /// Heading change the camera saw (deg).
    pub lab_heading_drift_deg: f64,
    /// Heading change of the twin (deg).
    pub twin_heading_drift_deg: f64,
    /// Course the camera saw: direction of the start-to-end displacement in the starting
    /// robot frame (deg).
    pub lab_course_deg: f64,
    /// Course of the twin (deg).
    pub twin_course_deg: f64,
    /// Twin wheel speeds against the logged measured ones, RMSE (rad/s at the motor).
    pub twin_motor_speed_rmse: Option<f64>,
}

/// The trajectories of one comparison, for the plots.
pub struct ComparedTracks {
    /// Camera poses (x, y).
    pub lab: Vec<(f64, f64)>,
    /// Twin.
    pub twin: Vec<(f64, f64)>,
    /// Kinematic replay.
    pub kinematic: Vec<(f64, f64)>,
    /// Odometry, if logged.
    pub odometry: Vec<(f64, f64)>,
}

fn xy(t: &Trajectory) -> Vec<(f64, f64)> {
    t.poses.iter().map(|p| (p.x, p.y)).collect()
}

/// Replays `run` three ways and measures each against the camera.
pub fn compare_run(run: &LabRun, profile: &RobotProfile) -> Result<(RunComparison, ComparedTracks), String> {
    let twin = replay::twin(run, profile).map_err(|e| e.to_string())?;
    let kinematic = replay::kinematic(run).map_err(|e| e.to_string())?;
    let odometry = replay::odometry(run, profile);
    let lab = lab_track(run);
    let (et, ek) = (track_error(run, &twin), track_error(run, &kinematic));
    let eo = odometry.as_ref().map(|o| track_error(run, o));
    let commanded = commanded_distance(run).max(1e-9);
    let c = RunComparison {
        file: run.file.display().to_string(),
        direction_deg: run.direction_deg(),
        speed_mps: run.speed(),
        distance_m: lab.distance_m,
        commanded_distance_m: commanded,
        twin_final_error_m: et.final_error_m,
        twin_ate_m: et.ate_m,
        kinematic_final_error_m: ek.final_error_m,
        kinematic_ate_m: ek.ate_m,
        odometry_final_error_m: eo.map(|e| e.final_error_m),
        odometry_ate_m: eo.map(|e| e.ate_m),
        lab_speed_ratio: lab.distance_m / commanded,
        twin_speed_ratio: et.distance_m / commanded,
        kinematic_speed_ratio: ek.distance_m / commanded,
        lab_heading_drift_deg: lab.heading_drift_deg,
        twin_heading_drift_deg: et.heading_drift_deg,
        lab_course_deg: lab.course_deg,
        twin_course_deg: et.course_deg,
        twin_motor_speed_rmse: wheel_speed_rmse(run, &twin).map(|r| r * super::robotino_log::GEAR_RATIO),
    };
    let cam: Vec<(f64, f64)> = run
        .samples
        .iter()
        .filter_map(|s| s.camera.map(|p| (p.x, p.y)))
        .collect();
    Ok((
        c,
        ComparedTracks {
            lab: cam,
            twin: xy(&twin),
            kinematic: xy(&kinematic),
            odometry: odometry.as_ref().map(xy).unwrap_or_default(),
        },
    ))
}
