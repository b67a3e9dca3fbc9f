//! The size of what does not repeat: the floor spreads (`floor.load_spread`,
//! `floor.grip_spread`) that make the stochastic twin's spread of end points as wide as
//! the fitted twin's misses on its own training runs.
//!
//! Each run's miss (lab end minus twin end) is split along and across the twin's track;
//! each spread's effect on the end comes from three more replays (the centre of mass moved
//! a millimetre in each axis, the slip stiffness one per cent up). The two variances then
//! solve `E[miss^2] = sum of (effect^2 spread^2)` along and across, the misses' mean
//! squares first scaled by `n / (n - k)` for the `k` parameters the floor stage fitted on
//! the same `n` runs (an in-sample miss is smaller than a new run's).

use super::curve_fit_baseline::end_displacement;
use super::end_spread::{along_across, twin_end};
use super::lab_run::LabRun;
use omni_twin::profile::RobotProfile;

/// The centre of mass step of the effect replays (m).
const LOAD_STEP_M: f64 = 1e-3;

/// The relative slip stiffness step of the effect replays.
const GRIP_STEP: f64 = 0.01;

/// The fitted spreads and what they came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spreads {
    /// Standard deviation of the centre of mass per axis (m).
    pub load_spread: f64,
    /// Relative standard deviation of the slip stiffness.
    pub grip_spread: f64,
    /// Runs used.
    pub runs: usize,
    /// Mean square miss along plus across, scaled for the fit (m^2).
    pub miss_m2: f64,
    /// The mean square the spreads give (m^2): equal to `miss_m2` unless a spread is at 0
    /// or at its profile limit.
    pub spread_m2: f64,
}

/// One run's miss and the spreads' effects, all along and across the twin's track:
/// `[miss, load x, load y, grip]`, each `[along, across]` (m per unit of the spread).
fn run_effects(run: &LabRun, p: &RobotProfile) -> Option<[[f64; 2]; 4]> {
    let lab = end_displacement(run)?.displacement;
    let base = twin_end(run, p)?;
    let moved = |f: &dyn Fn(&mut RobotProfile)| {
        let mut q = p.clone();
        f(&mut q);
        twin_end(run, &q)
    };
    let lx = moved(&|q| q.chassis.centre_of_mass[0] += LOAD_STEP_M)?;
    let ly = moved(&|q| q.chassis.centre_of_mass[1] += LOAD_STEP_M)?;
    let g = moved(&|q| q.floor.slip_stiffness *= 1.0 + GRIP_STEP)?;
    let split = |v: [f64; 2]| along_across(base, v);
    let diff = |a: [f64; 2], k: f64| split([(a[0] - base[0]) / k, (a[1] - base[1]) / k]);
    Some([
        split([lab[0] - base[0], lab[1] - base[1]]),
        diff(lx, LOAD_STEP_M),
        diff(ly, LOAD_STEP_M),
        diff(g, GRIP_STEP),
    ])
}

/// The spreads for `profile` (already fitted) on the camera runs of `runs`, `fitted` the
/// number of parameters fitted on them; `None` with no more runs than parameters.
pub fn fit_spreads(runs: &[LabRun], profile: &RobotProfile, fitted: usize) -> Option<Spreads> {
    let effects: Vec<[[f64; 2]; 4]> = super::par_map::par_map(runs, |r| run_effects(r, profile))
        .into_iter()
        .flatten()
        .collect();
    let n = effects.len();
    if n <= fitted {
        return None;
    }
    let scale = n as f64 / (n - fitted) as f64;
    // Per axis (along, across): the mean square miss, and the mean square effect of each
    // spread (the two load axes drawn with one size).
    let mean = |f: &dyn Fn(&[[f64; 2]; 4]) -> f64| effects.iter().map(f).sum::<f64>() / n as f64;
    let miss = [0, 1].map(|a| scale * mean(&|e| e[0][a].powi(2)));
    let load = [0, 1].map(|a| mean(&|e| e[1][a].powi(2) + e[2][a].powi(2)));
    let grip = [0, 1].map(|a| mean(&|e| e[3][a].powi(2)));
    let (vl, vg) = solve_nonnegative(miss, load, grip);
    let load_spread = vl.sqrt().min(0.05);
    let grip_spread = vg.sqrt().min(0.5);
    let spread_m2 = (0..2)
        .map(|a| load[a] * load_spread.powi(2) + grip[a] * grip_spread.powi(2))
        .sum();
    Some(Spreads {
        load_spread,
        grip_spread,
        runs: n,
        miss_m2: miss[0] + miss[1],
        spread_m2,
    })
}

/// Non-negative `(x, y)` with `load[a] x + grip[a] y = miss[a]` on both axes, or the best
/// single spread in least squares where the exact pair would need a negative one.
fn solve_nonnegative(miss: [f64; 2], load: [f64; 2], grip: [f64; 2]) -> (f64, f64) {
    let det = load[0] * grip[1] - load[1] * grip[0];
    if det.abs() > 1e-18 {
        let x = (miss[0] * grip[1] - miss[1] * grip[0]) / det;
        let y = (load[0] * miss[1] - load[1] * miss[0]) / det;
        if x >= 0.0 && y >= 0.0 {
            return (x, y);
        }
    }
    let alone = |e: [f64; 2]| {
        let ee = e[0] * e[0] + e[1] * e[1];
        let v = if ee > 0.0 {
            ((e[0] * miss[0] + e[1] * miss[1]) / ee).max(0.0)
        } else {
            0.0
        };
        let r = (miss[0] - e[0] * v).powi(2) + (miss[1] - e[1] * v).powi(2);
        (v, r)
    };
    let ((x, rx), (y, ry)) = (alone(load), alone(grip));
    if rx <= ry { (x, 0.0) } else { (0.0, y) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exact_pair_is_found_and_a_negative_one_falls_back_to_one_spread() {
        // load (1, 4), grip (2, 1): x = 1, y = 2 gives (5, 6).
        let (x, y) = solve_nonnegative([5.0, 6.0], [1.0, 4.0], [2.0, 1.0]);
        assert!((x - 1.0).abs() < 1e-12 && (y - 2.0).abs() < 1e-12, "{x} {y}");
        // Misses only across, where only the load acts: the grip stays 0.
        let (x, y) = solve_nonnegative([0.0, 8.0], [0.0, 4.0], [1.0, 0.0]);
        assert_eq!((x, y), (2.0, 0.0));
        // A pair needing a negative grip: the load alone in least squares.
        let (x, y) = solve_nonnegative([1.0, 8.0], [1.0, 4.0], [2.0, 0.5]);
        assert_eq!(y, 0.0);
        assert!((x - (1.0 + 32.0) / 17.0).abs() < 1e-12, "{x}");
    }
}
