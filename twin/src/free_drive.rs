//! Robots driving clear of everything, integrated outside rapier's solver until something
//! comes near enough to touch (as rapier's own sleeping leaves resting bodies out).
//!
//! A robot far from every other body feels only its wheels, so stepping its chassis here
//! (the same semi-implicit Euler step rapier takes: impulses change the velocity, the new
//! velocity moves the body) gives the same motion for a fraction of the cost. Whenever its
//! bounding circle comes within [`ENGAGE_MARGIN`] of another robot, an obstacle or a wall,
//! it is handed back to rapier, which then handles the contact; it is taken out again once
//! it is [`RELEASE_MARGIN`] clear.

/// Clearance (m) between bounding circles, or to an obstacle or wall, under which a robot
/// is stepped by rapier.
pub const ENGAGE_MARGIN: f64 = 0.05;

/// Clearance (m) over which a robot stepped by rapier is taken out again (hysteresis, so
/// robots passing close by do not flip every check).
pub const RELEASE_MARGIN: f64 = 0.10;

/// Most physics steps between two clearance checks.
pub const MAX_CHECK_INTERVAL: u64 = 20;

/// A bound on any robot's acceleration between two checks (m/s^2): wheel traction gives at
/// most `mu g`, about 6 m/s^2; contacts only act on robots rapier steps.
const ACCELERATION_BOUND: f64 = 20.0;

/// The chassis state of a robot stepped here (world frame).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FreeMotion {
    /// Position (m).
    pub position: [f64; 2],
    /// Yaw (rad, in (-pi, pi]).
    pub psi: f64,
    /// Velocity (m/s).
    pub velocity: [f64; 2],
    /// Yaw rate (rad/s).
    pub yaw_rate: f64,
}

impl FreeMotion {
    /// Applies `impulse` (N s, world) at `offset` (m, world, from the centre) to a chassis
    /// of inverse mass `inv_mass` (1/kg) and inverse yaw inertia `inv_inertia`.
    pub fn apply_impulse(&mut self, impulse: [f64; 2], offset: [f64; 2], inv_mass: f64, inv_inertia: f64) {
        self.velocity[0] += impulse[0] * inv_mass;
        self.velocity[1] += impulse[1] * inv_mass;
        self.yaw_rate += (offset[0] * impulse[1] - offset[1] * impulse[0]) * inv_inertia;
    }

    /// Moves the chassis over `dt` (s) at its current velocity.
    pub fn integrate(&mut self, dt: f64) {
        self.position[0] += self.velocity[0] * dt;
        self.position[1] += self.velocity[1] * dt;
        self.psi = crate::kinematic_base::wrap(self.psi + self.yaw_rate * dt);
    }
}

/// Physics steps until the next clearance check, when the fastest robot moves at
/// `fastest` (m/s, its centre speed plus its bounding radius times its yaw rate) and a step
/// lasts `dt` (s): no two robots can close half of [`ENGAGE_MARGIN`] before it.
pub fn check_interval(fastest: f64, dt: f64) -> u64 {
    let slack = ACCELERATION_BOUND * MAX_CHECK_INTERVAL as f64 * dt;
    let closing = 2.0 * (fastest + slack);
    let steps = (ENGAGE_MARGIN / 2.0 / (closing * dt)).floor();
    if steps.is_finite() {
        (steps as u64).clamp(1, MAX_CHECK_INTERVAL)
    } else {
        1
    }
}

/// A static body for the clearance check: a disc or an axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StaticShape {
    /// Centre (m) and radius (m).
    Disc([f64; 2], f64),
    /// Centre (m) and half extents (m).
    Box([f64; 2], [f64; 2]),
}

impl StaticShape {
    /// Distance (m) from `p` to the shape's surface (0 inside).
    fn distance(&self, p: [f64; 2]) -> f64 {
        match *self {
            StaticShape::Disc(c, r) => ((p[0] - c[0]).hypot(p[1] - c[1]) - r).max(0.0),
            StaticShape::Box(c, h) => {
                let dx = ((p[0] - c[0]).abs() - h[0]).max(0.0);
                let dy = ((p[1] - c[1]).abs() - h[1]).max(0.0);
                dx.hypot(dy)
            }
        }
    }
}

/// Each robot's clearance (m): the gap between its bounding circle (`centres`, `radii`)
/// and the nearest other robot's, obstacle or wall, or `f64::INFINITY` when nothing is
/// within [`RELEASE_MARGIN`]. Robots whose `centres` entry is `None` (lifted) take part in
/// nothing. Robots are found on a grid sorted by cell, so a check is O(n log n).
pub fn clearances(centres: &[Option<[f64; 2]>], radii: &[f64], statics: &[StaticShape]) -> Vec<f64> {
    let largest = radii.iter().copied().fold(0.0, f64::max);
    let cell = 2.0 * largest + RELEASE_MARGIN;
    // Cells clamped far inside i64, so that the neighbour cells `c - 1..=c + 1` of a robot
    // at any finite (or non-finite) position exist: a start of 1e19 m once overflowed here.
    let cell_of = |v: f64| (v / cell).floor().clamp(-1e15, 1e15) as i64;
    let key = |p: [f64; 2]| (cell_of(p[0]), cell_of(p[1]));
    let mut sorted: Vec<((i64, i64), usize)> = centres
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.map(|c| (key(c), i)))
        .collect();
    sorted.sort_unstable();
    let mut out = vec![f64::INFINITY; centres.len()];
    for &((cx, cy), i) in &sorted {
        let p = centres[i].expect("sorted robots are placed");
        let mut gap = f64::INFINITY;
        for x in cx - 1..=cx + 1 {
            let from = sorted.partition_point(|e| e.0 < (x, cy - 1));
            for &((ex, ey), j) in &sorted[from..] {
                if (ex, ey) > (x, cy + 1) {
                    break;
                }
                if j != i {
                    let q = centres[j].expect("sorted robots are placed");
                    gap = gap.min((p[0] - q[0]).hypot(p[1] - q[1]) - radii[i] - radii[j]);
                }
            }
        }
        for s in statics {
            gap = gap.min(s.distance(p) - radii[i]);
        }
        if gap <= RELEASE_MARGIN {
            out[i] = gap;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_at_the_edge_of_a_float_do_not_overflow_the_cell_grid() {
        let centres = [
            Some([1e19, 0.0]),
            Some([-1e300, 1e300]),
            Some([f64::MAX, f64::MIN]),
            Some([0.0, 0.0]),
        ];
        let gaps = clearances(&centres, &[0.15; 4], &[]);
        assert!(
            gaps.iter().all(|g| *g == f64::INFINITY),
            "no robot is near another: {gaps:?}"
        );
    }

    #[test]
    fn clearances_match_every_pair() {
        // A scatter of robots, some close, some lifted, a disc and a wall box.
        let mut seed = 7u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let centres: Vec<Option<[f64; 2]>> = (0..300)
            .map(|i| (i % 17 != 0).then(|| [next() * 6.0 - 3.0, next() * 6.0 - 3.0]))
            .collect();
        let radii: Vec<f64> = (0..300).map(|i| 0.08 + 0.02 * (i % 3) as f64).collect();
        let statics = [
            StaticShape::Disc([0.5, 0.5], 0.2),
            StaticShape::Box([0.0, 3.05], [3.1, 0.05]),
        ];
        let got = clearances(&centres, &radii, &statics);
        for (i, c) in centres.iter().enumerate() {
            let Some(p) = c else {
                assert_eq!(got[i], f64::INFINITY);
                continue;
            };
            let mut gap = statics
                .iter()
                .map(|s| s.distance(*p) - radii[i])
                .fold(f64::INFINITY, f64::min);
            for (j, q) in centres.iter().enumerate() {
                if let (true, Some(q)) = (i != j, q) {
                    gap = gap.min((p[0] - q[0]).hypot(p[1] - q[1]) - radii[i] - radii[j]);
                }
            }
            let want = if gap <= RELEASE_MARGIN { gap } else { f64::INFINITY };
            assert_eq!(got[i], want, "robot {i}");
        }
        assert!(got.iter().filter(|g| g.is_finite()).count() > 10);
    }

    #[test]
    fn checks_come_often_enough_for_fast_robots() {
        let dt = 0.001;
        for fastest in [0.0, 0.1, 0.5, 2.0, 10.0] {
            let k = check_interval(fastest, dt);
            let slack = ACCELERATION_BOUND * MAX_CHECK_INTERVAL as f64 * dt;
            assert!(k == 1 || 2.0 * (fastest + slack) * k as f64 * dt <= ENGAGE_MARGIN / 2.0);
        }
        assert_eq!(check_interval(0.1, dt), MAX_CHECK_INTERVAL);
        assert_eq!(check_interval(f64::INFINITY, dt), 1);
    }
}
