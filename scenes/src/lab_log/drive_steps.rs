//! Whether a drive takes its set speeds in steps: the settled speeds regressed on the
//! set speed and the motor current, once as given and once cut down to whole steps of
//! `q` (toward zero), with `q` scanned; a drive with steps fits far better at its own.

use super::drive_response::{DrivePoint, FIT_FROM_RAD_S};
use serde::Serialize;

/// Steps scanned (rad/s at the wheel shaft): from here...
pub const SCAN_FROM_RAD_S: f64 = 0.05;
/// ...to here...
pub const SCAN_TO_RAD_S: f64 = 0.5;
/// ...this far apart.
pub const SCAN_STEP_RAD_S: f64 = 1e-5;

/// The two regressions of `|reached| = a S(|set|) + b + c current`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StepFit {
    /// Points with a current, commanded at least [`FIT_FROM_RAD_S`].
    pub points: usize,
    /// Residual sd with `S` the set speed itself (rad/s at the shaft).
    pub continuous_residual_sd_rad_s: f64,
    /// The step that fits best (rad/s at the shaft).
    pub step_rad_s: f64,
    /// Residual sd with `S = step floor(|set| / step)` (rad/s at the shaft).
    pub stepped_residual_sd_rad_s: f64,
    /// `a`, `b` (rad/s) and `c` (rad/s per A) at that step.
    pub coefficients: [f64; 3],
}

/// Least squares of `y` on the columns `[s, 1, i]`: coefficients and residual sd.
fn regress(rows: &[(f64, f64, f64)]) -> Option<([f64; 3], f64)> {
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for &(s, i, y) in rows {
        let x = [s, 1.0, i];
        for p in 0..3 {
            for q in 0..3 {
                a[p][q] += x[p] * x[q];
            }
            b[p] += x[p] * y;
        }
    }
    let coef = solve3(a, b)?;
    let n = rows.len() as f64;
    let ss: f64 = rows
        .iter()
        .map(|&(s, i, y)| (y - coef[0] * s - coef[1] - coef[2] * i).powi(2))
        .sum();
    Some((coef, (ss / (n - 3.0).max(1.0)).sqrt()))
}

/// Cramer's rule; `None` when singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-12 || !d.is_finite() {
        return None;
    }
    Some(std::array::from_fn(|k| {
        let mut m = a;
        for (row, v) in m.iter_mut().zip(b) {
            row[k] = v;
        }
        det(m) / d
    }))
}

/// The continuous and the best stepped regression over `points`; `None` with fewer than
/// ten points that have a current (a log without current columns).
pub fn fit_steps(points: &[DrivePoint]) -> Option<StepFit> {
    let used: Vec<(f64, f64, f64)> = points
        .iter()
        .filter(|p| p.set.abs() >= FIT_FROM_RAD_S && p.set.is_finite() && p.reached.is_finite())
        .filter_map(|p| Some((p.set.abs(), p.current.filter(|c| c.is_finite())?, p.reached.abs())))
        .collect();
    if used.len() < 10 {
        return None;
    }
    let (_, continuous) = regress(&used)?;
    let stepped = |q: f64| {
        let rows: Vec<(f64, f64, f64)> = used.iter().map(|&(s, i, y)| (q * (s / q).floor(), i, y)).collect();
        regress(&rows)
    };
    let scans = ((SCAN_TO_RAD_S - SCAN_FROM_RAD_S) / SCAN_STEP_RAD_S).round() as usize;
    let (step, coefficients, sd) = (0..=scans)
        .map(|k| SCAN_FROM_RAD_S + k as f64 * SCAN_STEP_RAD_S)
        .filter_map(|q| stepped(q).map(|(c, sd)| (q, c, sd)))
        .min_by(|a, b| a.2.total_cmp(&b.2))?;
    Some(StepFit {
        points: used.len(),
        continuous_residual_sd_rad_s: continuous,
        step_rad_s: step,
        stepped_residual_sd_rad_s: sd,
        coefficients,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_drive_with_steps_is_found_at_its_step_and_one_without_fits_no_better_stepped() {
        let q = 0.1767;
        let mut stepped = Vec::new();
        let mut smooth = Vec::new();
        for k in 0..200 {
            let set = 0.6 + k as f64 * 0.0313;
            let current = 0.3 + 0.9 * ((k * 7919) % 97) as f64 / 97.0;
            let wobble = 0.004 * (((k * 104_729) % 13) as f64 / 13.0 - 0.5);
            let reached = 0.98 * q * (set / q).floor() - 0.02 - 0.43 * current + wobble;
            stepped.push(DrivePoint {
                set,
                reached,
                current: Some(current),
            });
            smooth.push(DrivePoint {
                set,
                reached: 0.95 * set - 0.3 * current + wobble,
                current: Some(current),
            });
        }
        let f = fit_steps(&stepped).unwrap();
        assert!((f.step_rad_s - q).abs() < 2e-4, "{f:?}");
        assert!(
            f.stepped_residual_sd_rad_s < 0.01 && f.continuous_residual_sd_rad_s > 0.04,
            "{f:?}"
        );
        assert!(
            (f.coefficients[0] - 0.98).abs() < 0.01 && (f.coefficients[2] + 0.43).abs() < 0.01,
            "{f:?}"
        );
        let g = fit_steps(&smooth).unwrap();
        assert!(g.continuous_residual_sd_rad_s < 0.01, "{g:?}");
        // A step finer than the scatter lets any drive fit as well as the smooth line, no better.
        assert!(
            g.stepped_residual_sd_rad_s > 0.5 * g.continuous_residual_sd_rad_s,
            "{g:?}"
        );
        // No currents, no fit.
        let none: Vec<DrivePoint> = smooth.iter().map(|p| DrivePoint { current: None, ..*p }).collect();
        assert_eq!(fit_steps(&none), None);
    }
}
