//! The stochastic twin: `compare --samples N` replays every run N times, each with the
//! robot drawn afresh from the profile's floor spreads ([`RobotProfile::drawn`]), and
//! reports how often the lab's end point falls inside the predicted 50 % and 90 % regions.
//!
//! A region is the set of end points nearer the samples' mean, in the samples' own
//! covariance (Mahalanobis), than that share of the samples: it follows the spread's
//! shape (long along the track when the grip varies, across it when the heading does).

use super::curve_fit_baseline::{
    EndDisplacement, SAME_SPEED_MPS, displacement_in_frame, distinct_speeds, end_displacement,
};
use super::lab_run::LabRun;
use super::replay;
use omni_twin::profile::RobotProfile;
use omni_twin::seed::SplitMix64;
use serde::Serialize;

/// Where the samples of one run ended and how deep in them the lab's end lies.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSpread {
    /// The log.
    pub file: String,
    /// Commanded speed (m/s).
    pub speed_mps: f64,
    /// Share of the samples nearer the samples' mean than the lab's end point ([0, 1]):
    /// the lab lies inside the predicted `p` region when this is below `p`.
    pub lab_depth: f64,
    /// Mean end displacement of the samples in the first pose's frame (m).
    pub mean_end: [f64; 2],
    /// Standard deviations of the samples' end along and across the mean track (m).
    pub spread_along_across: [f64; 2],
}

/// The share of lab end points inside the predicted regions, over one group of runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Coverage {
    /// Commanded speed of the group (m/s); `None` for all runs pooled.
    pub speed_mps: Option<f64>,
    /// Runs in the group.
    pub runs: usize,
    /// Share inside the 50 % region (a calibrated spread gives about 0.5).
    pub inside_50: f64,
    /// Share inside the 90 % region (about 0.9).
    pub inside_90: f64,
}

/// Fewest samples a region can be read from.
pub const MIN_SAMPLES: usize = 4;

/// The run's own stream of draws, from its file name (FNV-1a), so a run's samples depend
/// neither on which other runs are in the batch nor on the folder it is read from.
fn run_seed(file: &std::path::Path) -> u64 {
    let name = file.file_name().map_or(file.as_os_str(), |n| n);
    omni_twin::seed::fnv1a(name.as_encoded_bytes())
}

/// Where the twin of `profile` ends `run`: its pose at the lab's last camera sample, in
/// its first pose's frame (m); `None` without a camera or a replay.
pub fn twin_end(run: &LabRun, profile: &RobotProfile) -> Option<[f64; 2]> {
    let last = run.samples.iter().rposition(|s| s.camera.is_some())?;
    let track = replay::twin(run, profile).ok()?;
    let (a, b) = (track.poses.first()?, track.poses.get(last.checked_sub(track.start)?)?);
    Some(displacement_in_frame(a, b))
}

/// `v` along and across the direction of `track` (both m).
pub fn along_across(track: [f64; 2], v: [f64; 2]) -> [f64; 2] {
    let (s, c) = track[1].atan2(track[0]).sin_cos();
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

/// The squared Mahalanobis distance of `v` in the covariance `[sxx, sxy, syy]` (m^2);
/// `None` for a covariance too thin to invert (its determinant below `1e-12` of its
/// trace squared).
pub fn mahalanobis2([sxx, sxy, syy]: [f64; 3], v: [f64; 2]) -> Option<f64> {
    let det = sxx * syy - sxy * sxy;
    let scale = (sxx + syy).max(1e-300);
    (det > 1e-12 * scale * scale).then(|| (syy * v[0] * v[0] - 2.0 * sxy * v[0] * v[1] + sxx * v[1] * v[1]) / det)
}

/// `samples` replays of `run`, each with the robot drawn from `profile`'s spreads, and the
/// lab's depth among them; `None` without a camera or with fewer than [`MIN_SAMPLES`].
pub fn run_spread(run: &LabRun, profile: &RobotProfile, samples: usize) -> Option<RunSpread> {
    let lab: EndDisplacement = end_displacement(run)?;
    if samples < MIN_SAMPLES {
        return None;
    }
    let file = run.file.display().to_string();
    let mut rng = SplitMix64::new(run_seed(&run.file));
    let ends: Vec<[f64; 2]> = (0..samples)
        .filter_map(|_| {
            let p = profile.drawn(&mut rng);
            twin_end(run, &p)
        })
        .collect();
    if ends.len() < MIN_SAMPLES {
        return None;
    }
    let n = ends.len() as f64;
    let mean = [0, 1].map(|i| ends.iter().map(|e| e[i]).sum::<f64>() / n);
    let d: Vec<[f64; 2]> = ends.iter().map(|e| [e[0] - mean[0], e[1] - mean[1]]).collect();
    let (sxx, sxy, syy) = d.iter().fold((0.0, 0.0, 0.0), |a, v| {
        (a.0 + v[0] * v[0] / n, a.1 + v[0] * v[1] / n, a.2 + v[1] * v[1] / n)
    });
    // Mahalanobis in the samples' covariance; a spread too thin to invert (no spreads set)
    // leaves the plain distance, so a deterministic twin's regions are its one point.
    let distance = |v: [f64; 2]| mahalanobis2([sxx, sxy, syy], v).unwrap_or(v[0] * v[0] + v[1] * v[1]);
    let lab_d = distance([lab.displacement[0] - mean[0], lab.displacement[1] - mean[1]]);
    let nearer = d.iter().filter(|v| distance(**v) < lab_d).count();
    let split: Vec<[f64; 2]> = d.iter().map(|v| along_across(mean, *v)).collect();
    let along = split.iter().map(|v| v[0] * v[0]).sum::<f64>() / n;
    let across = split.iter().map(|v| v[1] * v[1]).sum::<f64>() / n;
    Some(RunSpread {
        file,
        speed_mps: lab.speed_mps,
        lab_depth: nearer as f64 / n,
        mean_end: mean,
        spread_along_across: [along.sqrt(), across.sqrt()],
    })
}

/// Coverage of `runs` pooled, then per commanded speed, slowest first.
pub fn coverage(runs: &[RunSpread]) -> Vec<Coverage> {
    let group = |speed: Option<f64>| {
        let of: Vec<&RunSpread> = runs
            .iter()
            .filter(|r| speed.is_none_or(|s| (s - r.speed_mps).abs() < SAME_SPEED_MPS))
            .collect();
        let share = |p: f64| of.iter().filter(|r| r.lab_depth < p).count() as f64 / of.len().max(1) as f64;
        Coverage {
            speed_mps: speed,
            runs: of.len(),
            inside_50: share(0.5),
            inside_90: share(0.9),
        }
    };
    let speeds = distinct_speeds(runs.iter().map(|r| r.speed_mps));
    std::iter::once(group(None))
        .chain(speeds.into_iter().map(|s| group(Some(s))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spread(speed_mps: f64, lab_depth: f64) -> RunSpread {
        RunSpread {
            file: String::new(),
            speed_mps,
            lab_depth,
            mean_end: [0.0; 2],
            spread_along_across: [0.0; 2],
        }
    }

    #[test]
    fn coverage_counts_the_runs_below_each_depth_pooled_and_per_speed() {
        let runs = [spread(0.1, 0.1), spread(0.1, 0.6), spread(0.1, 0.95), spread(0.3, 0.45)];
        let c = coverage(&runs);
        assert_eq!(c.len(), 3);
        assert_eq!((c[0].runs, c[0].inside_50, c[0].inside_90), (4, 0.5, 0.75));
        assert_eq!(c[1].speed_mps, Some(0.1));
        assert_eq!((c[1].inside_50, c[1].inside_90), (1.0 / 3.0, 2.0 / 3.0));
        assert_eq!((c[2].inside_50, c[2].inside_90), (1.0, 1.0));
    }

    #[test]
    fn a_run_seed_is_its_file_names_alone() {
        let seed = |f: &str| run_seed(std::path::Path::new(f));
        assert_eq!(seed("a/exp01.csv"), seed("a/exp01.csv"));
        assert_ne!(seed("a/exp01.csv"), seed("a/exp02.csv"));
        // Regression: the whole path was hashed, so the logs unpacked elsewhere drew other
        // samples and `compare --samples` gave other coverages.
        assert_eq!(seed("/work/logs/exp01.csv"), seed("runs/robotino/exp01.csv"));
    }
}
