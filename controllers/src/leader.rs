//! The leader's mission velocity: its own NSB of group obstacle avoidance and go-to (6.2).

use crate::geometry::Vec2;
use crate::nsb::{AvoidanceParams, AvoidanceTask, MoveToTargetTask, PrioritisedTask, resolve};
use serde::{Deserialize, Serialize};

/// Barycentre (6.1) and `d_farthest`, the distance from it to the farthest robot (m).
pub fn group_extent(positions: impl Iterator<Item = Vec2> + Clone) -> (Vec2, f64) {
    let (sum, n) = positions
        .clone()
        .fold((Vec2::zeros(), 0usize), |(s, n), p| (s + p, n + 1));
    let bary = if n > 0 { sum / n as f64 } else { Vec2::zeros() };
    let far = positions.map(|p| (p - bary).norm()).fold(0.0, f64::max);
    (bary, far)
}

/// Generates `v(t)`: go to a goal with the leader, saturated; optionally keep the whole
/// group clear of obstacles (6.2: `v_o = J^+ lambda_o (d_o + d_farthest - |x_bary - x_o|)`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionVelocityGenerator {
    /// Go-to gain `Lambda_t` (1/s).
    pub gain: f64,
    /// Saturation of the go-to output (m/s).
    pub speed_limit: f64,
    /// Group obstacle avoidance around the barycentre; `None` leaves obstacles to each robot.
    pub group_obstacle: Option<AvoidanceParams>,
}

/// `v(t)` and whether the group obstacle task was active.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MissionVelocity {
    /// `v(t)` (m/s).
    pub velocity: Vec2,
    /// The group obstacle task shaped `v(t)`.
    pub group_obstacle_active: bool,
}

impl MissionVelocityGenerator {
    /// `v(t)` for the leader at `leader` (m) going to `goal` (m), with the group's barycentre
    /// and `d_farthest` (m) and the obstacle centres (m).
    pub fn velocity(&self, leader: Vec2, goal: Vec2, bary: Vec2, farthest: f64, obstacles: &[Vec2]) -> MissionVelocity {
        let goto = MoveToTargetTask::new(leader, goal, self.gain, self.speed_limit);
        let closest = obstacles
            .iter()
            .min_by(|a, b| (*a - bary).norm().total_cmp(&(*b - bary).norm()));
        match (self.group_obstacle, closest) {
            (Some(p), Some(&o)) => {
                let radius = p.distance + farthest;
                let task = AvoidanceTask::new(bary, o, radius, p.gain, radius * p.sensing_factor);
                let out = resolve(&[&task], &goto);
                MissionVelocity {
                    velocity: out.velocity,
                    group_obstacle_active: out.is_active(0),
                }
            }
            _ => MissionVelocity {
                velocity: goto.velocity(),
                group_obstacle_active: false,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extent_of_a_square() {
        let pts = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]].map(Vec2::from);
        let (b, far) = group_extent(pts.iter().copied());
        assert!((b - Vec2::new(1.0, 1.0)).norm() < 1e-12);
        assert!((far - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn group_is_steered_round_an_obstacle_by_its_barycentre() {
        let g = MissionVelocityGenerator {
            gain: 2.0,
            speed_limit: 0.7,
            group_obstacle: Some(AvoidanceParams {
                distance: 0.5,
                gain: 1.0,
                sensing_factor: 1.5,
            }),
        };
        // Obstacle ahead, slightly left of the barycentre; group radius 1 m.
        let v = g.velocity(
            Vec2::new(0.0, 0.0),
            Vec2::new(10.0, 0.0),
            Vec2::new(0.0, 0.0),
            1.0,
            &[Vec2::new(1.8, 0.3)],
        );
        assert!(v.group_obstacle_active);
        assert!(v.velocity.y < 0.0, "passes on the right: {}", v.velocity);
        let free = g.velocity(
            Vec2::zeros(),
            Vec2::new(10.0, 0.0),
            Vec2::zeros(),
            1.0,
            &[Vec2::new(-5.0, 0.0)],
        );
        assert!(!free.group_obstacle_active);
        assert!((free.velocity - Vec2::new(0.7, 0.0)).norm() < 1e-12);
    }
}
