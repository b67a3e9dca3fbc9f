//! The size of what does not repeat: the floor spreads (`floor.load_spread`,
//! `floor.grip_spread`, `floor.turn_spread`) that make the stochastic twin's spread of end
//! points as wide as the fitted twin's misses on its own training runs.
//!
//! Each run's miss (lab end minus twin end) is split along and across the twin's track;
//! each spread's effect on the end comes from four more replays (the centre of mass moved
//! a millimetre in each axis, the slip stiffness one per cent up, a turn rate of a
//! milliradian per second). The three variances then solve `E[miss^2] = sum of (effect^2
//! spread^2)` along and across at each commanded speed, non-negative, in least squares: the
//! speeds tell the spreads apart, as a load offset turns the robot by the distance it
//! drives and a turn rate by the time it takes. The misses' mean squares are first scaled
//! by `n / (n - k)` for the `k` parameters the floor stage fitted on the same `n` runs (an
//! in-sample miss is smaller than a new run's).
//!
//! Mean squares size a spread whose misses are normal. Where the model fits the floor less
//! well the misses have heavier tails, and a region sized by mean squares holds too few of
//! them, so the variances are then scaled together until the 90 % region (the normal
//! spread they give each run along and across its track) holds 90 % of the training runs'
//! misses, scaled by `n / (n - k)` as above: the mean squares set the shares of the three
//! spreads, the misses' 90th percentile their size.

use super::curve_fit_baseline::{SAME_SPEED_MPS, distinct_speeds, end_displacement};
use super::end_spread::{along_across, mahalanobis2, twin_end};
use super::lab_run::LabRun;
use nalgebra::{DMatrix, DVector};
use omni_twin::profile::RobotProfile;
use rayon::prelude::*;

/// The centre of mass step of the effect replays (m).
const LOAD_STEP_M: f64 = 1e-3;

/// The relative slip stiffness step of the effect replays.
const GRIP_STEP: f64 = 0.01;

/// The turn rate step of the effect replays (rad/s).
const TURN_STEP_RAD_S: f64 = 1e-3;

/// The fitted spreads and what they came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spreads {
    /// Standard deviation of the centre of mass per axis (m).
    pub load_spread: f64,
    /// Relative standard deviation of the slip stiffness.
    pub grip_spread: f64,
    /// Standard deviation of the floor's turn rate (rad/s).
    pub turn_spread: f64,
    /// Runs used.
    pub runs: usize,
    /// Mean square miss along plus across, scaled for the fit (m^2).
    pub miss_m2: f64,
    /// The mean square the spreads give (m^2): near `miss_m2` unless the speeds disagree
    /// or a spread is at 0 or at its profile limit.
    pub spread_m2: f64,
}

/// One run's miss and the spreads' effects, all along and across the twin's track:
/// `[miss, load x, load y, grip, turn]`, each `[along, across]` (m per unit of the spread),
/// with the run's commanded speed (m/s).
fn run_effects(run: &LabRun, p: &RobotProfile) -> Option<(f64, [[f64; 2]; 5])> {
    let lab = end_displacement(run)?;
    let base = twin_end(run, p)?;
    let moved = |f: &dyn Fn(&mut RobotProfile)| {
        let mut q = p.clone();
        f(&mut q);
        twin_end(run, &q)
    };
    let lx = moved(&|q| q.chassis.centre_of_mass[0] += LOAD_STEP_M)?;
    let ly = moved(&|q| q.chassis.centre_of_mass[1] += LOAD_STEP_M)?;
    let g = moved(&|q| q.floor.slip_stiffness *= 1.0 + GRIP_STEP)?;
    let t = moved(&|q| q.floor.turn_rate += TURN_STEP_RAD_S)?;
    let split = |v: [f64; 2]| along_across(base, v);
    let diff = |a: [f64; 2], k: f64| split([(a[0] - base[0]) / k, (a[1] - base[1]) / k]);
    let miss = [lab.displacement[0] - base[0], lab.displacement[1] - base[1]];
    Some((
        lab.speed_mps,
        [
            split(miss),
            diff(lx, LOAD_STEP_M),
            diff(ly, LOAD_STEP_M),
            diff(g, GRIP_STEP),
            diff(t, TURN_STEP_RAD_S),
        ],
    ))
}

/// One equation of the spread fit: `miss = effects . variances`, weighted by its runs.
#[derive(Clone, Copy, Debug, PartialEq)]
struct MeanSquares {
    /// The runs' share of all runs.
    weight: f64,
    /// Mean square miss (m^2, scaled for the fit).
    miss: f64,
    /// Mean square effect of each spread: load (both axes), grip, turn.
    effects: [f64; 3],
}

/// The spreads for `profile` (already fitted) on the camera runs of `runs`, `fitted` the
/// number of parameters fitted on them; `None` with no more runs than parameters.
pub fn fit_spreads(runs: &[LabRun], profile: &RobotProfile, fitted: usize) -> Option<Spreads> {
    let effects: Vec<(f64, [[f64; 2]; 5])> = runs.par_iter().filter_map(|r| run_effects(r, profile)).collect();
    let n = effects.len();
    if n <= fitted {
        return None;
    }
    let scale = n as f64 / (n - fitted) as f64;
    let mut rows = Vec::new();
    for speed in distinct_speeds(effects.iter().map(|e| e.0)) {
        let of: Vec<&[[f64; 2]; 5]> = effects
            .iter()
            .filter(|e| (e.0 - speed).abs() < SAME_SPEED_MPS)
            .map(|e| &e.1)
            .collect();
        let m = of.len() as f64;
        let mean = |f: &dyn Fn(&[[f64; 2]; 5]) -> f64| of.iter().map(|e| f(e)).sum::<f64>() / m;
        for a in 0..2 {
            rows.push(MeanSquares {
                weight: m / n as f64,
                miss: scale * mean(&|e| e[0][a].powi(2)),
                // The two load axes are drawn with one size.
                effects: [
                    mean(&|e| e[1][a].powi(2) + e[2][a].powi(2)),
                    mean(&|e| e[3][a].powi(2)),
                    mean(&|e| e[4][a].powi(2)),
                ],
            });
        }
    }
    let v = solve_nonnegative(&rows);
    let size = tail_factor(&effects, &v, scale);
    let sd = [
        (v[0] * size).sqrt().min(0.05),
        (v[1] * size).sqrt().min(0.5),
        (v[2] * size).sqrt().min(0.2),
    ];
    let pooled = |f: &dyn Fn(&MeanSquares) -> f64| rows.iter().map(|r| r.weight * f(r)).sum::<f64>();
    Some(Spreads {
        load_spread: sd[0],
        grip_spread: sd[1],
        turn_spread: sd[2],
        runs: n,
        miss_m2: pooled(&|r| r.miss),
        spread_m2: pooled(&|r| (0..3).map(|k| r.effects[k] * sd[k].powi(2)).sum()),
    })
}

/// The radius a 90 % region of a normal spread in the plane reaches, in Mahalanobis
/// distance squared: `-2 ln(0.1)`.
const CHI2_90: f64 = 4.605_170_185_988_091;

/// What the variances `v` (load, grip, turn) must be multiplied by for the 90 % region to
/// hold 90 % of the training runs' ends, each run's miss scaled by `scale` (`n / (n - k)`,
/// in squares): the mean squares size a spread whose misses are normal, and the misses of
/// a floor the model fits less well have heavier tails. Each run's region is the normal
/// spread the variances give along and across its track (its own effects); a run whose
/// spread is flat counts as outside. 1 where a tenth of the runs or more have a flat one
/// (nothing to scale: no spread at all, or one that cannot reach across the track).
fn tail_factor(effects: &[(f64, [[f64; 2]; 5])], v: &[f64; 3], scale: f64) -> f64 {
    let mut d2: Vec<f64> = effects
        .iter()
        .map(|(_, e)| {
            // The spreads' covariance along and across: `[sxx, sxy, syy]`.
            let mut c = [0.0; 3];
            for (k, var) in [(1, v[0]), (2, v[0]), (3, v[1]), (4, v[2])] {
                let [a, b] = e[k];
                c[0] += var * a * a;
                c[1] += var * a * b;
                c[2] += var * b * b;
            }
            mahalanobis2(c, e[0]).map_or(f64::INFINITY, |d| scale * d)
        })
        .collect();
    let [q] = omni_logs::quantiles::quantiles(&mut d2, [0.9], f64::NAN);
    if q.is_finite() && q > 0.0 { q / CHI2_90 } else { 1.0 }
}

/// Non-negative variances `x` minimising `sum weight (effects . x - miss)^2` over `rows`:
/// the least-squares solution on each set of spreads allowed to be non-zero, the best of
/// those that need no negative one (three unknowns: seven sets, each solved exactly).
fn solve_nonnegative(rows: &[MeanSquares]) -> [f64; 3] {
    let mut best = ([0.0; 3], residual(rows, &[0.0; 3]));
    for set in 1..8u8 {
        let free: Vec<usize> = (0..3).filter(|k| set & (1 << k) != 0).collect();
        let Some(x) = least_squares(rows, &free) else {
            continue;
        };
        if x.iter().all(|v| *v >= 0.0) {
            let r = residual(rows, &x);
            if r < best.1 {
                best = (x, r);
            }
        }
    }
    best.0
}

/// `sum weight (effects . x - miss)^2` over `rows`.
fn residual(rows: &[MeanSquares], x: &[f64; 3]) -> f64 {
    rows.iter()
        .map(|r| r.weight * ((0..3).map(|k| r.effects[k] * x[k]).sum::<f64>() - r.miss).powi(2))
        .sum()
}

/// The weighted least-squares solution with only the spreads of `free` non-zero, by the
/// normal equations (LU with partial pivoting); `None` where they are singular (the rows
/// cannot tell those apart: a pivot below `1e-12` of the matrix's trace).
fn least_squares(rows: &[MeanSquares], free: &[usize]) -> Option<[f64; 3]> {
    let k = free.len();
    let mut a = DMatrix::<f64>::zeros(k, k);
    let mut b = DVector::<f64>::zeros(k);
    for r in rows {
        for (i, &fi) in free.iter().enumerate() {
            for (j, &fj) in free.iter().enumerate() {
                a[(i, j)] += r.weight * r.effects[fi] * r.effects[fj];
            }
            b[i] += r.weight * r.effects[fi] * r.miss;
        }
    }
    let size = a.trace();
    let lu = a.lu();
    if lu.u().diagonal().iter().any(|p| p.abs() <= 1e-12 * size) {
        return None;
    }
    let solved = lu.solve(&b)?;
    let mut x = [0.0; 3];
    for (i, &fi) in free.iter().enumerate() {
        x[fi] = solved[i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(miss: f64, effects: [f64; 3]) -> MeanSquares {
        MeanSquares {
            weight: 1.0 / 6.0,
            miss,
            effects,
        }
    }

    /// Six rows (three speeds, along and across) made from the variances `x`.
    fn rows_of(x: [f64; 3], effects: [[f64; 3]; 6]) -> Vec<MeanSquares> {
        effects
            .iter()
            .map(|e| row((0..3).map(|k| e[k] * x[k]).sum(), *e))
            .collect()
    }

    /// Along: the grip acts; across: the load by distance, the turn by time (18, 10, 6 s).
    const EFFECTS: [[f64; 3]; 6] = [
        [0.1, 4.0, 0.0],
        [2.0, 0.0, 9.0],
        [0.1, 4.0, 0.0],
        [2.0, 0.0, 2.8],
        [0.1, 4.0, 0.0],
        [2.0, 0.0, 1.0],
    ];

    #[test]
    fn three_spreads_are_told_apart_by_the_speeds() {
        let x = solve_nonnegative(&rows_of([1.0, 2.0, 0.5], EFFECTS));
        for (got, want) in x.iter().zip([1.0, 2.0, 0.5]) {
            assert!((got - want).abs() < 1e-9, "{x:?}");
        }
    }

    #[test]
    fn a_spread_the_misses_would_need_negative_stays_at_zero() {
        // Across misses that shrink faster with speed than the turn's effect would need a
        // negative load variance: the load stays 0 and the rest is the best fit without it.
        let mut rows = rows_of([0.0, 1.0, 1.0], EFFECTS);
        rows[5].miss = 0.2;
        let x = solve_nonnegative(&rows);
        assert_eq!(x[0], 0.0, "{x:?}");
        assert!(x[1] > 0.0 && x[2] > 0.0, "{x:?}");
        // No set of spreads does better without a negative one.
        for probe in [[0.1, 1.0, 1.0], [0.0, 1.1, 0.9], [0.0, 0.9, 1.1], [0.0, 1.0, 1.0]] {
            assert!(
                residual(&rows, &x) <= residual(&rows, &probe) + 1e-15,
                "{x:?} against {probe:?}"
            );
        }
    }

    /// A run whose load spread alone moves its end by a unit along and across (two load
    /// axes, `[along, across]` each) and which missed by `miss`.
    fn unit_run(miss: [f64; 2]) -> (f64, [[f64; 2]; 5]) {
        (0.1, [miss, [1.0, 0.0], [0.0, 1.0], [0.0; 2], [0.0; 2]])
    }

    #[test]
    fn misses_at_the_90_percent_radius_keep_the_spread_and_heavier_tails_widen_it() {
        // Ten runs: eight well inside the unit spread's 90 % radius, one on it and one far
        // out. The nearest-sample 90th percentile is the one on it, so the size stays.
        let r = CHI2_90.sqrt();
        let mut runs: Vec<_> = (0..8).map(|k| unit_run([0.1 * f64::from(k), 0.0])).collect();
        runs.push(unit_run([0.0, r]));
        runs.push(unit_run([3.0 * r, 0.0]));
        let f = tail_factor(&runs, &[1.0, 0.0, 0.0], 1.0);
        assert!((f - 1.0).abs() < 1e-12, "{f}");
        // Two far out: the variances grow until the 90 % region reaches the nearer.
        runs[7] = unit_run([2.0 * r, 0.0]);
        let f = tail_factor(&runs, &[1.0, 0.0, 0.0], 1.0);
        assert!((f - 4.0).abs() < 1e-9, "{f}");
        // The in-sample scaling counts as the misses grown by it.
        let g = tail_factor(&runs, &[1.0, 0.0, 0.0], 1.5);
        assert!((g - 6.0).abs() < 1e-9, "{g}");
    }

    #[test]
    fn without_a_spread_the_size_is_left_alone() {
        let runs = vec![unit_run([1.0, 1.0]); 5];
        assert_eq!(tail_factor(&runs, &[0.0; 3], 1.3), 1.0);
        // A spread only along the track cannot hold a miss across it: outside, not a NaN.
        let flat: Vec<_> = (0..5)
            .map(|_| (0.1, [[0.0, 1.0], [1.0, 0.0], [0.0; 2], [0.0; 2], [0.0; 2]]))
            .collect();
        assert_eq!(tail_factor(&flat, &[1.0, 0.0, 0.0], 1.0), 1.0);
    }

    #[test]
    fn one_speed_cannot_tell_three_spreads_apart_but_still_gives_its_misses() {
        // Two rows for three unknowns: the full set is singular; a pair fits exactly.
        let rows = vec![row(5.0, [1.0, 2.0, 3.0]), row(6.0, [4.0, 1.0, 2.0])];
        let x = solve_nonnegative(&rows);
        assert!(x.iter().all(|v| *v >= 0.0), "{x:?}");
        for r in &rows {
            let got: f64 = (0..3).map(|k| r.effects[k] * x[k]).sum();
            assert!((got - r.miss).abs() < 1e-9, "{x:?}");
        }
        assert_eq!(solve_nonnegative(&[row(0.0, [1.0, 1.0, 1.0])]), [0.0; 3]);
    }
}
