//! Safety metrics over the whole run: closest robot pair and closest robot-obstacle approach.

use super::clock::{SimClock, SimSet};
use super::robot::{RobotIndex, TrueState};
use bevy::prelude::*;
use omni_controllers::Vec2;

/// A closest approach: distance (m), time (s) and the two parties (0-based).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approach {
    /// Centre-to-centre distance (m).
    pub distance: f64,
    /// When (s).
    pub time: f64,
    /// First party (robot).
    pub a: usize,
    /// Second party (robot or obstacle).
    pub b: usize,
}

/// Closest approaches so far, measured on the true poses every step.
#[derive(Resource, Debug, Default)]
pub struct SafetyMetrics {
    /// Obstacle centres (m).
    pub obstacles: Vec<Vec2>,
    /// Closest pair of robots.
    pub robots: Option<Approach>,
    /// Closest robot to an obstacle centre.
    pub obstacle: Option<Approach>,
}

fn closer(slot: &mut Option<Approach>, candidate: Approach) {
    if slot.is_none_or(|s| candidate.distance < s.distance) {
        *slot = Some(candidate);
    }
}

fn measure(clock: Res<SimClock>, mut metrics: ResMut<SafetyMetrics>, robots: Query<(&RobotIndex, &TrueState)>) {
    let t = clock.time();
    let m = &mut *metrics;
    for (i, (ia, sa)) in robots.iter().enumerate() {
        let pa = Vec2::new(sa.0.x, sa.0.y);
        for (ib, sb) in robots.iter().skip(i + 1) {
            let d = (pa - Vec2::new(sb.0.x, sb.0.y)).norm();
            closer(
                &mut m.robots,
                Approach {
                    distance: d,
                    time: t,
                    a: ia.0.min(ib.0),
                    b: ia.0.max(ib.0),
                },
            );
        }
        for (k, o) in m.obstacles.iter().enumerate() {
            closer(
                &mut m.obstacle,
                Approach {
                    distance: (pa - o).norm(),
                    time: t,
                    a: ia.0,
                    b: k,
                },
            );
        }
    }
}

/// Tracks closest approaches.
pub struct MetricsPlugin;

impl Plugin for MetricsPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, measure.in_set(SimSet::Record));
    }
}
