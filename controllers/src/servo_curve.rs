//! Continuous-servo command table: command to shaft speed with a dead band, and its inverse.
//!
//! The thesis (2.5.2, figure 2.10) measured shaft speed against command: non-linear, about
//! 4.8 rad/s at most, and no motion below command 4. The table is data in the robot
//! profile so that a lab can drop in its own measured curve. Negative commands mirror
//! positive ones.

use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A measured servo curve: `(command, shaft speed rad/s)` points for non-negative commands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServoCurve {
    /// Shared by the clones: a group of robots reads one table, which stays in cache.
    points: Arc<[[f64; 2]]>,
    dead_band: f64,
}

/// Why a servo table was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum ServoCurveError {
    /// Fewer than two points.
    TooShort,
    /// The first point is not `[0, 0]`.
    MustStartAtZero,
    /// A number is negative or not finite (index of the point).
    BadPoint(usize),
    /// Commands must increase strictly; speeds must not decrease and, after the dead
    /// band, must increase strictly so that the inverse exists (index of the point).
    NotMonotonic(usize),
}

impl std::fmt::Display for ServoCurveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TooShort => write!(f, "a servo curve needs at least two [command, speed] points"),
            Self::MustStartAtZero => write!(f, "a servo curve must start at [0, 0]"),
            Self::BadPoint(i) => write!(f, "point {i} has a negative or non-finite value"),
            Self::NotMonotonic(i) => write!(
                f,
                "point {i}: commands must increase, and speeds must increase after the dead band"
            ),
        }
    }
}

impl std::error::Error for ServoCurveError {}

impl ServoCurve {
    /// Builds a curve from `[command, speed]` points starting at `[0, 0]`. Points with zero
    /// speed at the start form the dead band.
    pub fn new(points: Vec<[f64; 2]>) -> Result<Self, ServoCurveError> {
        if points.len() < 2 {
            return Err(ServoCurveError::TooShort);
        }
        if points[0] != [0.0, 0.0] {
            return Err(ServoCurveError::MustStartAtZero);
        }
        for (i, p) in points.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite() && p[0] >= 0.0 && p[1] >= 0.0) {
                return Err(ServoCurveError::BadPoint(i));
            }
        }
        let mut dead_band = 0.0;
        for i in 1..points.len() {
            let (a, b) = (points[i - 1], points[i]);
            let in_dead_band = a[1] == 0.0 && b[1] == 0.0;
            if b[0] <= a[0] || (!in_dead_band && b[1] <= a[1]) {
                return Err(ServoCurveError::NotMonotonic(i));
            }
            if in_dead_band {
                dead_band = b[0];
            }
        }
        if points.last().is_some_and(|p| p[1] == 0.0) {
            return Err(ServoCurveError::NotMonotonic(points.len() - 1));
        }
        Ok(Self {
            points: points.into(),
            dead_band,
        })
    }

    /// Commands with magnitude below this give no motion.
    pub fn dead_band(&self) -> f64 {
        self.dead_band
    }

    /// The largest command in the table; larger commands saturate.
    pub fn max_command(&self) -> f64 {
        self.points[self.points.len() - 1][0]
    }

    /// The top shaft speed (rad/s).
    pub fn max_speed(&self) -> f64 {
        self.points[self.points.len() - 1][1]
    }

    /// The table's points.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// Shaft speed (rad/s) for a command, by linear interpolation; saturates beyond the table.
    pub fn shaft_speed(&self, command: f64) -> f64 {
        let c = command.abs().min(self.max_command());
        let speed = interpolate(&self.points, c, 0, 1);
        speed.copysign(command)
    }

    /// The command that gives a wanted shaft speed (rad/s): zero for zero, just above the
    /// dead band for the slowest speeds, the largest command for speeds beyond the table.
    pub fn command_for(&self, speed: f64) -> f64 {
        if speed == 0.0 || !speed.is_finite() {
            return 0.0;
        }
        let s = speed.abs().min(self.max_speed());
        // Search only past the dead band, where speed increases strictly.
        let start = self.points.iter().rposition(|p| p[1] == 0.0).unwrap_or(0);
        interpolate(&self.points[start..], s, 1, 0).copysign(speed)
    }
}

/// Piecewise-linear lookup of column `to` at `x` in column `from` (ascending).
fn interpolate(points: &[[f64; 2]], x: f64, from: usize, to: usize) -> f64 {
    let i = points.partition_point(|p| p[from] < x).clamp(1, points.len() - 1);
    let (a, b) = (points[i - 1], points[i]);
    let t = (x - a[from]) / (b[from] - a[from]);
    a[to] + t.clamp(0.0, 1.0) * (b[to] - a[to])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn curve() -> ServoCurve {
        ServoCurve::new(vec![[0.0, 0.0], [4.0, 0.0], [6.0, 1.0], [10.0, 3.0], [20.0, 4.8]]).unwrap()
    }

    #[test]
    fn dead_band_gives_no_motion() {
        let c = curve();
        assert_eq!(c.dead_band(), 4.0);
        assert_eq!(c.shaft_speed(3.9), 0.0);
        assert_eq!(c.shaft_speed(-3.9), 0.0);
        assert!(c.shaft_speed(4.5) > 0.0);
    }

    #[test]
    fn saturates_at_max_speed() {
        let c = curve();
        assert_eq!(c.shaft_speed(50.0), 4.8);
        assert_eq!(c.shaft_speed(-50.0), -4.8);
        assert_eq!(c.command_for(9.0), 20.0);
        assert_eq!(c.command_for(0.0), 0.0);
    }

    #[test]
    fn slowest_speeds_map_just_above_dead_band() {
        let c = curve();
        let cmd = c.command_for(0.01);
        assert!(cmd > 4.0 && cmd < 4.1, "{cmd}");
    }

    #[test]
    fn bad_tables_are_refused() {
        assert_eq!(ServoCurve::new(vec![[0.0, 0.0]]), Err(ServoCurveError::TooShort));
        assert_eq!(
            ServoCurve::new(vec![[1.0, 0.0], [2.0, 1.0]]),
            Err(ServoCurveError::MustStartAtZero)
        );
        assert_eq!(
            ServoCurve::new(vec![[0.0, 0.0], [4.0, 2.0], [5.0, 1.0]]),
            Err(ServoCurveError::NotMonotonic(2))
        );
        assert_eq!(
            ServoCurve::new(vec![[0.0, 0.0], [4.0, f64::NAN]]),
            Err(ServoCurveError::BadPoint(1))
        );
    }

    proptest! {
        #[test]
        fn command_for_inverts_shaft_speed(speed in -4.8f64..4.8) {
            let c = curve();
            prop_assume!(speed != 0.0);
            let back = c.shaft_speed(c.command_for(speed));
            prop_assert!((back - speed).abs() < 1e-9, "{speed} -> {back}");
        }
    }
}
