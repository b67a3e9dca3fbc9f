//! Per-run metrics of a replay against the camera: trajectory error after aligning the
//! start (the replays start at the first camera pose; RMSE over the camera samples, as
//! evo's APE), final error, distance, speed ratio and heading drift.

use super::lab_run::LabRun;
use super::replay::Trajectory;
use omni_controllers::geometry::wrap_angle;
use serde::Serialize;

/// Samples of a path closer than this in time (s) are merged before measuring its length,
/// so that camera noise does not add length.
const PATH_SPACING_S: f64 = 0.25;

/// How a predicted trajectory matches the camera.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TrackDeviation {
    /// RMSE of the position error over the camera samples (m).
    pub ate_m: f64,
    /// Position error at the last camera sample (m).
    pub final_error_m: f64,
    /// Path length at the camera samples' times (m).
    pub distance_m: f64,
    /// Heading change over the run (deg).
    pub heading_drift_deg: f64,
    /// Direction of the start-to-end displacement in the starting robot frame (deg,
    /// -180..180): the course actually made good, to hold against the commanded direction.
    pub course_deg: f64,
}

/// Direction of `b - a` in the robot frame of `a` (deg).
fn course(a: &omni_controllers::Pose2, b: &omni_controllers::Pose2) -> f64 {
    wrap_angle((b.y - a.y).atan2(b.x - a.x) - a.psi).to_degrees()
}

/// The camera samples of `run` from `start` on: (index, pose).
fn camera_samples(run: &LabRun, start: usize) -> Vec<(usize, omni_controllers::Pose2)> {
    run.samples
        .iter()
        .enumerate()
        .skip(start)
        .filter_map(|(i, s)| s.camera.map(|c| (i, c)))
        .collect()
}

/// Length of a path given at times `t`, its points taken at least `PATH_SPACING_S` apart
/// (and the last one).
fn path_length(points: impl Iterator<Item = (f64, [f64; 2])>) -> f64 {
    let points: Vec<_> = points.collect();
    let mut kept: Vec<[f64; 2]> = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    for (k, &(t, p)) in points.iter().enumerate() {
        if t - last_t >= PATH_SPACING_S || k + 1 == points.len() {
            kept.push(p);
            last_t = t;
        }
    }
    kept.windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// The camera's own track: its length and heading drift (errors are zero).
pub fn lab_track(run: &LabRun) -> TrackDeviation {
    let start = run.first_pose().map_or(0, |p| p.0);
    let cam = camera_samples(run, start);
    let distance_m = path_length(cam.iter().map(|(i, c)| (run.samples[*i].t, [c.x, c.y])));
    let (heading_drift_deg, course_deg) = match (cam.first(), cam.last()) {
        (Some(a), Some(b)) => (wrap_angle(b.1.psi - a.1.psi).to_degrees(), course(&a.1, &b.1)),
        _ => (0.0, 0.0),
    };
    TrackDeviation {
        distance_m,
        heading_drift_deg,
        course_deg,
        ..Default::default()
    }
}

/// How `prediction` matches the camera in `run`.
pub fn track_error(run: &LabRun, prediction: &Trajectory) -> TrackDeviation {
    let cam = camera_samples(run, prediction.start);
    let at = |i: usize| prediction.poses.get(i - prediction.start);
    let mut sum = 0.0;
    let mut n = 0usize;
    let mut final_error_m = 0.0;
    let (mut first, mut last) = (None, None);
    for (i, c) in &cam {
        if let Some(p) = at(*i) {
            let e = (p.x - c.x).hypot(p.y - c.y);
            sum += e * e;
            n += 1;
            final_error_m = e;
            first = first.or(Some(*p));
            last = Some(*p);
        }
    }
    let distance_m = path_length(
        cam.iter()
            .filter_map(|(i, _)| at(*i).map(|p| (run.samples[*i].t, [p.x, p.y]))),
    );
    let heading_drift_deg = match (prediction.poses.first(), prediction.poses.last()) {
        (Some(a), Some(b)) => wrap_angle(b.psi - a.psi).to_degrees(),
        _ => 0.0,
    };
    TrackDeviation {
        ate_m: if n > 0 { (sum / n as f64).sqrt() } else { 0.0 },
        final_error_m,
        distance_m,
        heading_drift_deg,
        course_deg: match (first, last) {
            (Some(a), Some(b)) => course(&a, &b),
            _ => 0.0,
        },
    }
}

/// Distance the commands ask for: the commanded speed integrated over the run (m).
pub fn commanded_distance(run: &LabRun) -> f64 {
    run.samples
        .windows(2)
        .map(|w| w[0].body_command[0].hypot(w[0].body_command[1]) * (w[1].t - w[0].t))
        .sum()
}

/// RMSE of the predicted wheel speeds against the logged measured ones (rad/s at the
/// wheel), over the samples where both exist; `None` without logged speeds.
pub fn wheel_speed_rmse(run: &LabRun, prediction: &Trajectory) -> Option<f64> {
    let mut sum = 0.0;
    let mut n = 0usize;
    for (k, w) in prediction.shaft_speeds.iter().enumerate() {
        if let Some(m) = run.samples.get(prediction.start + k).and_then(|s| s.shaft_speeds) {
            for i in 0..3 {
                sum += (w[i] - m[i]).powi(2);
                n += 1;
            }
        }
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// Mean square of the predicted wheel speeds against the logged ones ((rad/s)^2 at the
/// wheel) over the samples whose set speeds have not changed for `settle` s.
pub fn steady_wheel_speed_mse(run: &LabRun, prediction: &Trajectory, settle: f64) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    let mut changed = 0.0;
    for (k, w) in prediction.shaft_speeds.iter().enumerate() {
        let i = prediction.start + k;
        let Some(s) = run.samples.get(i) else { break };
        if i > 0 && run.samples[i - 1].shaft_commands != s.shaft_commands {
            changed = s.t;
        }
        if let Some(m) = s.shaft_speeds.filter(|_| s.t - changed >= settle) {
            for j in 0..3 {
                sum += (w[j] - m[j]).powi(2);
                n += 1;
            }
        }
    }
    if n == 0 { 0.0 } else { sum / n as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn course_is_the_travel_direction_in_the_starting_robot_frame() {
        use omni_controllers::Pose2;
        // Facing +y (psi 90 deg) and moving towards -x: 90 deg to the robot's left.
        let a = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let b = Pose2::new(0.0, 2.0, 0.3);
        assert!((course(&a, &b) - 90.0).abs() < 1e-9, "{}", course(&a, &b));
        let c = Pose2::new(1.0, 1.0, 0.0);
        assert!((course(&a, &c).abs() - 180.0).abs() < 1e-9);
    }

    #[test]
    fn path_length_ignores_jitter_between_spaced_points() {
        // A straight 1 m path sampled at 100 Hz with 1 mm zig-zag.
        let pts = (0..=100).map(|k| {
            let t = k as f64 * 0.01;
            (t, [t, if k % 2 == 0 { 0.001 } else { -0.001 }])
        });
        let l = path_length(pts);
        assert!((l - 1.0).abs() < 0.002, "{l}");
    }
}
