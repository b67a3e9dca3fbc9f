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

/// Above this many robots the closest pair is searched on a grid, not over all pairs.
const BRUTE_FORCE_ROBOTS: usize = 64;

/// Grid cell (m): pairs farther apart than this are not closest approaches worth logging.
const CELL: f64 = 1.0;

fn measure(
    clock: Res<SimClock>,
    mut metrics: ResMut<SafetyMetrics>,
    robots: Query<(&RobotIndex, &TrueState), Without<super::robot::Removed>>,
    mut scratch: Local<Vec<(i64, i64, usize, Vec2)>>,
) {
    let t = clock.time();
    let m = &mut *metrics;
    let pts = &mut *scratch;
    pts.clear();
    pts.extend(robots.iter().map(|(i, s)| {
        let p = Vec2::new(s.0.x, s.0.y);
        ((p.x / CELL).floor() as i64, (p.y / CELL).floor() as i64, i.0, p)
    }));
    for &(_, _, ia, pa) in pts.iter() {
        for (k, o) in m.obstacles.iter().enumerate() {
            closer(
                &mut m.obstacle,
                Approach {
                    distance: (pa - o).norm(),
                    time: t,
                    a: ia,
                    b: k,
                },
            );
        }
    }
    let mut pair = |a: &(i64, i64, usize, Vec2), b: &(i64, i64, usize, Vec2)| {
        let d = (a.3 - b.3).norm();
        closer(
            &mut m.robots,
            Approach {
                distance: d,
                time: t,
                a: a.2.min(b.2),
                b: a.2.max(b.2),
            },
        );
    };
    if pts.len() <= BRUTE_FORCE_ROBOTS {
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                pair(&pts[i], &pts[j]);
            }
        }
        return;
    }
    // Sort by cell; each robot meets the robots of its own and the neighbouring cells.
    pts.sort_unstable_by_key(|p| (p.0, p.1, p.2));
    for i in 0..pts.len() {
        let (cx, cy) = (pts[i].0, pts[i].1);
        for dx in -1..=1 {
            for dy in -1..=1 {
                let key = (cx + dx, cy + dy);
                let start = pts.partition_point(|p| (p.0, p.1) < key);
                for j in start..pts.len() {
                    if (pts[j].0, pts[j].1) != key {
                        break;
                    }
                    if pts[j].2 > pts[i].2 {
                        pair(&pts[i], &pts[j]);
                    }
                }
            }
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
