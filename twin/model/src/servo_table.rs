//! The physical servo's command-to-speed curve (the plant's truth, which the robot's own
//! table in the controllers may only approximate).

/// Piecewise-linear `command -> shaft speed` for non-negative commands, mirrored for
/// negative ones, saturating beyond the last point.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoTable {
    points: Vec<[f64; 2]>,
}

impl ServoTable {
    /// Checks that the curve starts at `[0, 0]`, commands increase and speeds never fall.
    pub fn new(points: Vec<[f64; 2]>) -> Result<Self, String> {
        if points.len() < 2 || points[0] != [0.0, 0.0] {
            return Err("needs at least two [command, speed] points starting at [0, 0]".into());
        }
        for (i, w) in points.windows(2).enumerate() {
            if !(w[1][0] > w[0][0] && w[1][1] >= w[0][1] && w[1][1].is_finite()) {
                return Err(format!(
                    "point {} must have a larger command and no smaller speed than point {}",
                    i + 2,
                    i + 1
                ));
            }
        }
        Ok(Self { points })
    }

    /// Shaft speed (rad/s) for `command`, scaled by `gain` (1 = nominal).
    pub fn speed(&self, command: f64, gain: f64) -> f64 {
        let c = command.abs().min(self.points[self.points.len() - 1][0]);
        let i = self
            .points
            .partition_point(|p| p[0] < c)
            .clamp(1, self.points.len() - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let t = ((c - a[0]) / (b[0] - a[0])).clamp(0.0, 1.0);
        ((a[1] + t * (b[1] - a[1])) * gain).copysign(command)
    }
}
