//! The curve fit a physics twin must beat: each training run's end displacement in its
//! starting robot frame, interpolated periodically and linearly in the commanded
//! direction, per commanded speed. No physics; it predicts only where a run ends.

use super::lab_run::LabRun;
use super::run_comparison::RunComparison;
use serde::Serialize;

/// Runs whose commanded speeds differ by less than this (m/s) are of one speed.
pub const SAME_SPEED_MPS: f64 = 0.02;

/// Where one run ended, as the curve fit reads it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EndDisplacement {
    /// Commanded direction in the robot frame (deg, 0..360).
    pub direction_deg: f64,
    /// Commanded speed (m/s).
    pub speed_mps: f64,
    /// First to last camera position in the first camera pose's frame (m).
    pub displacement: [f64; 2],
}

/// Where `b` lies in the frame of `a` (m): the displacement from `a` turned by `-a.psi`.
pub fn displacement_in_frame(a: &omni_controllers::Pose2, b: &omni_controllers::Pose2) -> [f64; 2] {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let (s, c) = a.psi.sin_cos();
    [c * dx + s * dy, -s * dx + c * dy]
}

/// The run's end displacement, `None` without a camera pose.
pub fn end_displacement(run: &LabRun) -> Option<EndDisplacement> {
    let first = run.samples.iter().find_map(|s| s.camera)?;
    let last = run.samples.iter().rev().find_map(|s| s.camera)?;
    Some(EndDisplacement {
        direction_deg: run.direction_deg(),
        speed_mps: run.speed(),
        displacement: displacement_in_frame(&first, &last),
    })
}

/// The displacement the training runs of the same speed give for `direction_deg`: linear
/// between the two neighbouring directions, round the circle; `None` with fewer than two
/// training runs of that speed.
pub fn predict(train: &[EndDisplacement], direction_deg: f64, speed_mps: f64) -> Option<[f64; 2]> {
    let mut same: Vec<&EndDisplacement> = train
        .iter()
        .filter(|t| (t.speed_mps - speed_mps).abs() < SAME_SPEED_MPS)
        .collect();
    if same.len() < 2 {
        return None;
    }
    same.sort_by(|a, b| a.direction_deg.total_cmp(&b.direction_deg));
    let d = direction_deg.rem_euclid(360.0);
    // The first training direction above d, and the one before it (wrapping round).
    let k = same.iter().position(|t| t.direction_deg > d).unwrap_or(0);
    let (hi, lo) = (same[k], same[(k + same.len() - 1) % same.len()]);
    let span = (hi.direction_deg - lo.direction_deg).rem_euclid(360.0);
    let w = if span < 1e-9 {
        0.0
    } else {
        (d - lo.direction_deg).rem_euclid(360.0) / span
    };
    Some(std::array::from_fn(|i| {
        lo.displacement[i] + w * (hi.displacement[i] - lo.displacement[i])
    }))
}

/// The curve fit's final error for `run` (m): its predicted end against where it ended.
pub fn final_error(train: &[EndDisplacement], run: &EndDisplacement) -> Option<f64> {
    let p = predict(train, run.direction_deg, run.speed_mps)?;
    Some((p[0] - run.displacement[0]).hypot(p[1] - run.displacement[1]))
}

/// Median and 90th percentile of final errors as shares of the distance, twin beside the
/// curve fit, over one group of held-out runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ErrorShares {
    /// Commanded speed of the group (m/s); `None` for all runs pooled.
    pub speed_mps: Option<f64>,
    /// Runs in the group that both predict.
    pub runs: usize,
    /// The twin's median final error over distance.
    pub twin_median: f64,
    /// The twin's 90th percentile.
    pub twin_p90: f64,
    /// The curve fit's median final error over distance.
    pub curve_fit_median: f64,
    /// The curve fit's 90th percentile.
    pub curve_fit_p90: f64,
}

/// The distinct commanded speeds of `speeds` (within [`SAME_SPEED_MPS`]), slowest first.
pub fn distinct_speeds(speeds: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for v in speeds {
        if !out.iter().any(|s| (s - v).abs() < SAME_SPEED_MPS) {
            out.push(v);
        }
    }
    out.sort_by(f64::total_cmp);
    out
}

/// `(median, 90th percentile)` of `v`, the median halfway between the middle two.
pub fn median_p90(mut v: Vec<f64>) -> (f64, f64) {
    let median = omni_logs::quantiles::median(&mut v).unwrap_or(f64::NAN);
    let [p90] = omni_logs::quantiles::quantiles(&mut v, [0.9], f64::NAN);
    (median, p90)
}

/// One held-out run's final error over distance: (commanded speed m/s, twin, curve fit).
pub type ShareRow = (f64, f64, f64);

/// The twin's and the curve fit's final errors over distance for the `held` runs (their
/// `compared` rows matched by file), the curve fit trained on `train`; runs the fit cannot
/// predict (no training run of their speed) are left out.
pub fn share_rows(train: &[EndDisplacement], held: &[&LabRun], compared: &[RunComparison]) -> Vec<ShareRow> {
    let mut rows = Vec::new();
    for c in compared {
        let Some(run) = held.iter().find(|r| r.file.display().to_string() == c.file) else {
            continue;
        };
        let end = end_displacement(run);
        if let Some(e) = end.as_ref().and_then(|e| final_error(train, e)) {
            let d = c.distance_m.max(1e-9);
            rows.push((c.speed_mps, c.twin_final_error_m / d, e / d));
        }
    }
    rows
}

/// `rows` pooled (first), then per commanded speed, slowest first.
pub fn group_shares(rows: &[ShareRow]) -> Vec<ErrorShares> {
    let speeds = distinct_speeds(rows.iter().map(|r| r.0));
    let group = |speed: Option<f64>| {
        let of: Vec<&ShareRow> = rows
            .iter()
            .filter(|r| speed.is_none_or(|s| (s - r.0).abs() < SAME_SPEED_MPS))
            .collect();
        let (twin_median, twin_p90) = median_p90(of.iter().map(|r| r.1).collect());
        let (curve_fit_median, curve_fit_p90) = median_p90(of.iter().map(|r| r.2).collect());
        ErrorShares {
            speed_mps: speed,
            runs: of.len(),
            twin_median,
            twin_p90,
            curve_fit_median,
            curve_fit_p90,
        }
    };
    std::iter::once(group(None))
        .chain(speeds.into_iter().map(|s| group(Some(s))))
        .collect()
}

/// [`group_shares`] of [`share_rows`].
pub fn error_shares(train: &[EndDisplacement], held: &[LabRun], compared: &[RunComparison]) -> Vec<ErrorShares> {
    let held: Vec<&LabRun> = held.iter().collect();
    group_shares(&share_rows(train, &held, compared))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(direction_deg: f64, speed_mps: f64, displacement: [f64; 2]) -> EndDisplacement {
        EndDisplacement {
            direction_deg,
            speed_mps,
            displacement,
        }
    }

    #[test]
    fn between_two_training_directions_the_prediction_is_linear_and_wraps_round_the_circle() {
        let train = [
            at(0.0, 0.1, [1.0, 0.0]),
            at(90.0, 0.1, [0.0, 1.0]),
            at(330.0, 0.1, [0.8, -0.5]),
            at(0.0, 0.3, [3.0, 0.0]),
            at(180.0, 0.3, [-3.0, 0.0]),
        ];
        let p = predict(&train, 30.0, 0.1).unwrap();
        assert!(
            (p[0] - (1.0 - 1.0 / 3.0)).abs() < 1e-12 && (p[1] - 1.0 / 3.0).abs() < 1e-12,
            "{p:?}"
        );
        // 345 deg: halfway from 330 to 360 (= 0).
        let p = predict(&train, 345.0, 0.1).unwrap();
        assert!((p[0] - 0.9).abs() < 1e-12 && (p[1] + 0.25).abs() < 1e-12, "{p:?}");
        // Only the runs of its own speed count.
        assert_eq!(predict(&train, 90.0, 0.3).unwrap(), [0.0, 0.0]);
        assert_eq!(predict(&train, 10.0, 0.2), None);
        assert_eq!(final_error(&train, &at(90.0, 0.1, [0.0, 1.5])), Some(0.5));
    }

    #[test]
    fn median_and_p90_of_odd_and_even_counts() {
        assert_eq!(median_p90(vec![3.0, 1.0, 2.0]), (2.0, 3.0));
        assert_eq!(median_p90(vec![4.0, 1.0, 3.0, 2.0]), (2.5, 4.0));
        let (m, p) = median_p90(Vec::new());
        assert!(m.is_nan() && p.is_nan());
    }
}
