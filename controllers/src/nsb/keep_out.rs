//! Avoidance that only pushes away (set-based NSB tasks): each circle to keep out of is one
//! half-plane of velocities, `n . v >= -lambda (|p - c| - d)` with `n` the unit vector from
//! the centre to the robot: a robot outside may close in no faster than its distance to
//! the circle decays at `lambda`, one inside is pushed out at `lambda` times its depth. The
//! command is the velocity of every half-plane at once closest to the one the lower tasks
//! ask for: nothing changes while they keep their distances, and what changes is only ever
//! outward. Unlike the thesis' equality task (3.13-3.17), a circle never pulls a robot
//! outside it towards its edge, and every circle in sensing range counts, not the closest.

use crate::geometry::{Vec2, cross, perp};

/// How much further than `d` the robot keeps (a fraction of `d`): what the robots cover
/// between two ticks, the drive's lag and the camera's noise eat into the distance; with
/// `d_c` the chassis' width, the distance itself would be a touch.
pub const MARGIN: f64 = 0.02;

/// The distance kept for a safety distance `d` (m): `d` and [`MARGIN`] of it.
pub fn kept(d: f64) -> f64 {
    d * (1.0 + MARGIN)
}

/// A circle the robot keeps out of, as the half-plane of velocities that keep it out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeepOut {
    /// Who it is (an obstacle's or a robot's index), for the log.
    pub id: usize,
    /// Unit vector from the centre to the robot.
    pub normal: Vec2,
    /// The least `normal . v` allowed (m/s): `-lambda (distance - d)`.
    pub bound: f64,
    /// Distance from the centre (m).
    pub distance: f64,
}

impl KeepOut {
    /// The half-plane for a robot at `p` keeping `d` (m) from `centre` with gain `lambda`
    /// (1/s). At the centre itself the direction is undefined: +x, so the robot is pushed out.
    pub fn new(id: usize, p: Vec2, centre: Vec2, d: f64, lambda: f64) -> Self {
        let offset = p - centre;
        let distance = offset.norm();
        let normal = if distance > 1e-12 { offset / distance } else { Vec2::x() };
        Self {
            id,
            normal,
            bound: -lambda * (distance - d),
            distance,
        }
    }

    /// How far `v` falls short of the half-plane (m/s; 0 or less: inside it).
    fn shortfall(&self, v: Vec2) -> f64 {
        self.bound - self.normal.dot(&v)
    }
}

/// What [`keep_out`] decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeptOut {
    /// The command (m/s).
    pub velocity: Vec2,
    /// The half-plane that bound it and is closest to its centre (index into the slice).
    pub binding: Option<usize>,
}

/// Velocities closer than this (m/s) to a half-plane's edge count as on it.
const EDGE: f64 = 1e-12;

/// When the lower tasks ask to go (almost) straight at the one circle that binds, the
/// command would stop on its edge (the thesis' deadlock of 3.5.3): below this fraction of
/// the asked speed along the edge, the robot slides along it at this fraction, on the side
/// it took last time (`side`, kept by the caller) or else the side the asked velocity
/// leans to.
pub const MIN_SLIDE_FRACTION: f64 = 0.1;

/// The velocity closest to `wanted` (m/s) inside every half-plane of `circles` (a convex
/// quadratic programme in the plane, solved exactly: its optimum lies on at most two
/// edges). When the half-planes have no common point (a robot wedged between circles it is
/// inside of), the least-squares push out of every circle it is inside of. `side` is the
/// slide direction (+1 CCW, -1 CW) kept from the last tick for the binding circle's id:
/// read and updated.
pub fn keep_out(wanted: Vec2, circles: &[KeepOut], side: &mut Option<(usize, f64)>) -> KeptOut {
    let feasible = |v: Vec2| circles.iter().all(|c| c.shortfall(v) <= EDGE);
    if feasible(wanted) {
        *side = None;
        return KeptOut {
            velocity: wanted,
            binding: None,
        };
    }
    let mut best: Option<(f64, Vec2, usize, bool)> = None;
    let mut consider = |v: Vec2, on: usize, alone: bool| {
        if feasible(v) {
            let cost = (v - wanted).norm_squared();
            if best.is_none_or(|b| cost < b.0 - 1e-15) {
                best = Some((cost, v, on, alone));
            }
        }
    };
    for (k, c) in circles.iter().enumerate() {
        consider(wanted + c.shortfall(wanted) * c.normal, k, true);
        for (l, e) in circles.iter().enumerate().skip(k + 1) {
            let det = cross(c.normal, e.normal);
            if det.abs() > 1e-9 {
                // n_c . v = b_c and n_e . v = b_e.
                let v = Vec2::new(
                    (c.bound * e.normal.y - e.bound * c.normal.y) / det,
                    (c.normal.x * e.bound - e.normal.x * c.bound) / det,
                );
                let on = if c.distance <= e.distance { k } else { l };
                consider(v, on, false);
            }
        }
    }
    let Some((_, velocity, on, alone)) = best else {
        *side = None;
        return KeptOut {
            velocity: push_out(circles),
            binding: circles.iter().position(|c| c.bound > 0.0),
        };
    };
    let velocity = match alone.then(|| slide(wanted, velocity, &circles[on], side)) {
        // Sliding along one edge must not cross another's.
        Some(slid) if feasible(slid) => slid,
        _ => velocity,
    };
    KeptOut {
        velocity,
        binding: Some(on),
    }
}

/// `v` on the edge of `c` with at least [`MIN_SLIDE_FRACTION`] of the asked speed along it.
fn slide(wanted: Vec2, v: Vec2, c: &KeepOut, side: &mut Option<(usize, f64)>) -> Vec2 {
    let tangent = perp(c.normal);
    let along = tangent.dot(&v);
    let least = MIN_SLIDE_FRACTION * wanted.norm();
    if along.abs() >= least {
        *side = Some((c.id, along.signum()));
        return v;
    }
    let s = match *side {
        Some((id, s)) if id == c.id => s,
        _ if cross(c.normal, wanted) < 0.0 => -1.0,
        _ => 1.0,
    };
    *side = Some((c.id, s));
    v + tangent * (s * least - along)
}

/// The roundabout rule between robots: closing in on another robot (faster than it moves
/// away), a robot swerves to its right, the more the closer it is (from nothing at the
/// sensing range to as much as it closes in at `d`). Every robot swerving the same way,
/// robots that meet head on pass each other, and robots that jam symmetrically in a
/// crossing (where each would only wait for the others) turn round one another instead;
/// moving together (a formation on its way) nobody swerves. `n` is the unit vector from
/// the partner to the robot, `partner` its velocity (m/s), `distance` and `d` (m) as in
/// [`KeepOut`], `range` the sensing range (m).
pub fn keep_right(wanted: Vec2, n: Vec2, partner: Vec2, distance: f64, d: f64, range: f64) -> Vec2 {
    let closing = -n.dot(&(wanted - partner));
    if closing <= 0.0 || range <= d {
        return wanted;
    }
    let near = ((range - distance) / (range - d)).clamp(0.0, 1.0);
    // Right of the motion towards the partner (along -n) is +90 degrees from n.
    wanted + perp(n) * (closing * near)
}

/// The least-squares solution of `n . v = bound` over the circles the robot is inside of.
fn push_out(circles: &[KeepOut]) -> Vec2 {
    let (mut a, mut b) = (nalgebra::Matrix2::zeros(), Vec2::zeros());
    for c in circles.iter().filter(|c| c.bound > 0.0) {
        a += c.normal * c.normal.transpose();
        b += c.normal * c.bound;
    }
    a.try_inverse()
        .map(|inv| inv * b)
        .unwrap_or_else(|| a.pseudo_inverse(1e-12).map_or(Vec2::zeros(), |p| p * b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn near(a: Vec2, b: Vec2) -> bool {
        (a - b).norm() < 1e-9
    }

    #[test]
    fn a_velocity_that_keeps_every_distance_is_left_alone() {
        let c = KeepOut::new(0, Vec2::new(0.5, 0.0), Vec2::zeros(), 0.3, 1.0);
        let mut side = None;
        // Towards the circle, but slower than the distance decays at lambda (0.2 m/s).
        let out = keep_out(Vec2::new(-0.1, 0.05), &[c], &mut side);
        assert_eq!(
            out,
            KeptOut {
                velocity: Vec2::new(-0.1, 0.05),
                binding: None
            }
        );
    }

    /// Regression: the thesis' task pulled a robot outside its circle towards the edge
    /// (neighbours 0.498 m apart against d_c 0.35 m stepped at full speed to each other).
    #[test]
    fn outside_the_circle_it_never_pulls_in_and_only_takes_away_the_approach() {
        let c = KeepOut::new(0, Vec2::new(0.498, 0.0), Vec2::zeros(), 0.35, 1.0);
        let mut side = None;
        let still = keep_out(Vec2::new(-5e-5, 0.0), &[c], &mut side);
        assert!(
            near(still.velocity, Vec2::new(-5e-5, 0.0)),
            "a tiny residual passes: {still:?}"
        );
        let fast = keep_out(Vec2::new(-0.3, 0.1), &[c], &mut side);
        assert!(near(fast.velocity, Vec2::new(-0.148, 0.1)), "{fast:?}");
        assert_eq!(fast.binding, Some(0));
    }

    #[test]
    fn inside_the_circle_it_pushes_out_at_lambda_times_the_depth() {
        let c = KeepOut::new(0, Vec2::new(0.0, 0.25), Vec2::zeros(), 0.3, 2.0);
        let out = keep_out(Vec2::new(0.05, 0.0), &[c], &mut None);
        assert!(near(out.velocity, Vec2::new(0.05, 0.1)), "{out:?}");
    }

    /// Regression: one partner at a time let a robot wedged between two drive into the
    /// third; every circle in range now holds at once.
    #[test]
    fn two_circles_hold_together_at_their_corner() {
        let p = Vec2::zeros();
        let a = KeepOut::new(1, p, Vec2::new(0.4, 0.0), 0.35, 1.0);
        let b = KeepOut::new(2, p, Vec2::new(0.0, 0.4), 0.35, 1.0);
        let out = keep_out(Vec2::new(0.2, 0.2), &[a, b], &mut None);
        // Each approach at most 0.05 m/s: the corner of the two half-planes.
        assert!(near(out.velocity, Vec2::new(0.05, 0.05)), "{out:?}");
        assert!(a.shortfall(out.velocity) <= 1e-12 && b.shortfall(out.velocity) <= 1e-12);
    }

    #[test]
    fn straight_at_a_circle_it_slides_and_keeps_its_side() {
        let c = KeepOut::new(4, Vec2::new(-0.4, 0.0), Vec2::zeros(), 0.3, 1.0);
        let mut side = None;
        let out = keep_out(Vec2::new(0.2, 0.0), &[c], &mut side);
        assert!(out.velocity.y.abs() >= 0.02 - 1e-12, "it slides: {out:?}");
        let first = out.velocity.y.signum();
        // The asked velocity now leans the other way by a hair: the side is kept.
        let again = keep_out(Vec2::new(0.2, -first * 1e-6), &[c], &mut side);
        assert_eq!(again.velocity.y.signum(), first, "{again:?}");
    }

    #[test]
    fn closing_in_on_a_robot_it_swerves_right_and_moving_with_it_it_does_not() {
        // The partner ahead along +x: n points back at the robot, -x.
        let n = Vec2::new(-1.0, 0.0);
        let v = keep_right(Vec2::new(0.1, 0.0), n, Vec2::zeros(), 0.35, 0.3, 0.45);
        assert!(near(v, Vec2::new(0.1, -0.1 * (0.1 / 0.15))), "right is -y: {v}");
        let together = keep_right(Vec2::new(0.1, 0.0), n, Vec2::new(0.1, 0.0), 0.35, 0.3, 0.45);
        assert!(near(together, Vec2::new(0.1, 0.0)), "{together}");
        let far = keep_right(Vec2::new(0.1, 0.0), n, Vec2::zeros(), 0.5, 0.3, 0.45);
        assert!(near(far, Vec2::new(0.1, 0.0)), "beyond the sensing range: {far}");
    }

    #[test]
    fn wedged_inside_two_circles_it_is_pushed_out_of_both() {
        let p = Vec2::zeros();
        let a = KeepOut::new(1, p, Vec2::new(0.2, 0.0), 0.3, 1.0);
        let b = KeepOut::new(2, p, Vec2::new(-0.2, 0.0), 0.3, 1.0);
        let c = KeepOut::new(3, p, Vec2::new(0.0, 0.2), 0.3, 1.0);
        let out = keep_out(Vec2::new(0.1, 0.1), &[a, b, c], &mut None);
        assert!(out.velocity.y < 0.0 && out.velocity.x.abs() < 1e-9, "{out:?}");
    }
}
