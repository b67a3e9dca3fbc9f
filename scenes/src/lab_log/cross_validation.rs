//! Judging a calibration recipe on its own training runs: `calibrate --cross-validate K`
//! fits K times, each time leaving one fold of the camera runs out, and measures the
//! twin's final error, and the stochastic twin's coverage, on the fold it did not see. A
//! modelling choice (a profile field, a fitted parameter) is then chosen by these figures,
//! never by the held-out runs.

use super::calibration::{CalibratedParams, ExtraTerm, FitError, calibrate};
use super::curve_fit_baseline::{end_displacement, group_shares, median_p90, share_rows};
use super::end_spread::{coverage, run_spread};
use super::floor_table::FloorRow;
use super::lab_run::LabRun;
use super::run_comparison::compare_run;
use omni_twin::profile::RobotProfile;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The cross-validated figures of a recipe.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrossValidation {
    /// Folds.
    pub folds: usize,
    /// Camera runs judged (each once, by the fit that left it out).
    pub runs: usize,
    /// Median final error over distance on the left-out runs.
    pub final_error_median: f64,
    /// Its 90th percentile.
    pub final_error_p90: f64,
    /// Share of the left-out runs' lab ends inside the 50 % region of
    /// [`SAMPLES`] draws of the fit that left them out ([0, 1]; about 0.5 when the spreads
    /// are right for runs the fit did not see).
    #[serde(default)]
    pub inside_50: f64,
    /// The same for the 90 % region (about 0.9).
    #[serde(default)]
    pub inside_90: f64,
    /// Per commanded speed and pooled: the twin beside the curve fit of each fit's own
    /// training runs, both judged on the runs left out, with the coverage.
    #[serde(default)]
    pub per_speed: Vec<FloorRow>,
}

/// Draws per left-out run for the coverage, as `compare --samples 20`.
pub const SAMPLES: usize = 20;

/// Fewest folds; each fold needs enough runs left to fit the floor stage on.
pub const MIN_FOLDS: usize = 2;

/// Fold `k` of `folds` holds every `folds`-th camera run from the `k`-th, in the given
/// order (so each fold spans every direction and speed of a recording sorted by them).
fn in_fold(index: usize, k: usize, folds: usize) -> bool {
    index % folds == k
}

/// Cross-validates the calibration of `profile` on `runs` with `folds` folds, the terms
/// `also` added to the recipe; runs without a camera (motor identification) are in every
/// fit.
pub fn cross_validate(
    runs: &[LabRun],
    profile: &RobotProfile,
    folds: usize,
    also: &[ExtraTerm],
) -> Result<CrossValidation, FitError> {
    let tracked: Vec<&LabRun> = runs.iter().filter(|r| r.first_pose().is_some()).collect();
    if folds < MIN_FOLDS || tracked.len() < 2 * folds {
        return Err(FitError::CrossValidation(format!(
            "{folds} folds of {} camera runs: give at least {MIN_FOLDS} folds and two camera runs a fold",
            tracked.len()
        )));
    }
    let motor: Vec<LabRun> = runs.iter().filter(|r| r.first_pose().is_none()).cloned().collect();
    let mut errors = Vec::new();
    let mut spreads = Vec::new();
    let mut shares = Vec::new();
    for k in 0..folds {
        let mut train = motor.clone();
        let mut judged = Vec::new();
        for (i, r) in tracked.iter().enumerate() {
            if in_fold(i, k, folds) {
                judged.push(*r);
            } else {
                train.push((*r).clone());
            }
        }
        let fitted: CalibratedParams = calibrate(&train, profile, also)?;
        let mut p = profile.clone();
        fitted.apply(&mut p).map_err(FitError::CrossValidation)?;
        let mut compared = Vec::new();
        for r in &judged {
            if let Ok((c, _)) = compare_run(r, &p) {
                errors.push(c.twin_final_error_m / c.distance_m.max(1e-9));
                compared.push(c);
            }
        }
        let ends: Vec<_> = train.iter().filter_map(end_displacement).collect();
        shares.extend(share_rows(&ends, &judged, &compared));
        spreads.par_extend(judged.par_iter().filter_map(|r| run_spread(r, &p, SAMPLES)));
    }
    let runs = errors.len();
    let (final_error_median, final_error_p90) = median_p90(errors);
    // The pooled group comes first.
    let cov = coverage(&spreads);
    let pooled = &cov[0];
    Ok(CrossValidation {
        folds,
        runs,
        final_error_median,
        final_error_p90,
        inside_50: pooled.inside_50,
        inside_90: pooled.inside_90,
        per_speed: super::floor_table::rows(&[], &group_shares(&shares), &cov),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_run_is_in_exactly_one_fold() {
        for folds in 2..6 {
            for i in 0..40 {
                assert_eq!((0..folds).filter(|&k| in_fold(i, k, folds)).count(), 1);
            }
        }
    }
}
