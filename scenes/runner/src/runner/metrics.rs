//! Safety metrics over the whole run: closest robot pair and closest robot-obstacle
//! approach; and how well the final formation held over the run's last tenth.

pub use super::approach::{Approach, closer};
use super::clock::{SimClock, SimSet};
use super::close_pairs::ClosePairs;
use super::robot::{RobotIndex, TrueState};
use bevy::prelude::*;
use omni_controllers::Vec2;

/// Closest approaches so far, measured on the true poses every step.
#[derive(Resource, Debug, Default)]
pub struct SafetyMetrics {
    /// Obstacle centres (m).
    pub obstacles: Vec<Vec2>,
    /// Closest pair of robots.
    pub robots: Option<Approach>,
    /// Closest robot to an obstacle centre.
    pub obstacle: Option<Approach>,
    /// The final shape's error over the last tenth of the run.
    pub formation_tail: FormationTail,
}

/// The final shape's error (max over links of `|z_k - z_k^d|`, m) at every step of the
/// run's last tenth: one instant of an oscillation says little.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct FormationTail {
    /// When the tail began (s).
    pub from_s: f64,
    /// Steps measured.
    pub samples: u64,
    /// Sum of the errors (m), for the mean.
    pub sum_m: f64,
    /// Largest error (m).
    pub max_m: f64,
}

impl FormationTail {
    /// The mean error over the tail (m); 0 before it began.
    pub fn mean_m(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            self.sum_m / self.samples as f64
        }
    }
}

/// The final shape's error, every step of the run's last tenth.
fn measure_formation_tail(
    clock: Res<SimClock>,
    scene: Res<super::run_scene::RunScene>,
    mut metrics: ResMut<SafetyMetrics>,
    robots: Query<(&RobotIndex, &TrueState)>,
    mut positions: Local<Vec<Vec2>>,
) {
    let scene = &scene.0;
    let from = 0.9 * scene.duration;
    let (Some(f), Some((_, shape))) = (&scene.formation, scene.final_shape()) else {
        return;
    };
    if clock.time() < from - 1e-9 {
        return;
    }
    positions.clear();
    positions.resize(scene.robots.len(), Vec2::zeros());
    for (i, s) in &robots {
        positions[i.0] = Vec2::new(s.0.x, s.0.y);
    }
    let error = shape.error(&f.graph, &positions);
    let tail = &mut metrics.formation_tail;
    if tail.samples == 0 {
        tail.from_s = clock.time();
    }
    tail.samples += 1;
    tail.sum_m += error;
    tail.max_m = tail.max_m.max(error);
}

/// Above this many robots the closest pair is found from a list of close pairs
/// ([`ClosePairs`]), not by comparing all pairs.
const BRUTE_FORCE_ROBOTS: usize = 64;

/// Scratch kept between steps: positions by robot index, the close pairs of a large
/// group, and a small group's positions in query order.
type MeasureScratch = (Vec<Option<Vec2>>, ClosePairs, Vec<(usize, Vec2)>);

fn measure(
    clock: Res<SimClock>,
    mut metrics: ResMut<SafetyMetrics>,
    robots: Query<(&RobotIndex, &TrueState), Without<super::robot::Removed>>,
    mut scratch: Local<MeasureScratch>,
) {
    let t = clock.time();
    let m = &mut *metrics;
    let (by_robot, pairs, placed) = &mut *scratch;
    let mut present = 0;
    by_robot.iter_mut().for_each(|p| *p = None);
    for (i, s) in &robots {
        present += 1;
        if by_robot.len() <= i.0 {
            by_robot.resize(i.0 + 1, None);
        }
        by_robot[i.0] = Some(Vec2::new(s.0.x, s.0.y));
    }
    if !m.obstacles.is_empty() {
        for (ia, pa) in by_robot.iter().enumerate().filter_map(|(i, p)| p.map(|p| (i, p))) {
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
    }
    if present > BRUTE_FORCE_ROBOTS {
        pairs.update(by_robot, present, t, &mut m.robots);
        return;
    }
    // A small group is compared pair by pair in query order.
    placed.clear();
    placed.extend(robots.iter().map(|(i, s)| (i.0, Vec2::new(s.0.x, s.0.y))));
    for (k, &(ia, pa)) in placed.iter().enumerate() {
        for &(ib, pb) in &placed[k + 1..] {
            closer(
                &mut m.robots,
                Approach {
                    distance: (pa - pb).norm(),
                    time: t,
                    a: ia.min(ib),
                    b: ia.max(ib),
                },
            );
        }
    }
}

/// Tracks closest approaches.
pub struct MetricsPlugin;

impl Plugin for MetricsPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, (measure, measure_formation_tail).in_set(SimSet::Record));
    }
}

#[cfg(test)]
mod tests {
    use super::super::plugin_test_app::{app_for, at, steps, thesis_scene};
    use super::super::robot::Removed;
    use super::*;

    #[test]
    fn the_closest_pair_and_obstacle_approach_are_kept_with_their_time_and_robots() {
        let scene = thesis_scene("4.6.1-ring-square", &[]);
        let mut app = app_for(&scene);
        app.add_plugins(MetricsPlugin).insert_resource(SafetyMetrics {
            obstacles: vec![Vec2::new(0.0, 0.0)],
            ..Default::default()
        });
        let mut spawn = |i, x, y| app.world_mut().spawn((RobotIndex(i), TrueState(at(x, y, 0.0)))).id();
        let (_, _, third) = (spawn(0, 1.0, 0.0), spawn(1, 1.0, 0.5), spawn(2, 3.0, 0.0));
        steps(&mut app, 1);
        let m = app.world().resource::<SafetyMetrics>();
        let pair = m.robots.expect("a closest pair");
        assert_eq!((pair.distance, pair.time, pair.a, pair.b), (0.5, 0.0, 0, 1));
        let obstacle = m.obstacle.expect("a closest obstacle approach");
        assert_eq!((obstacle.distance, obstacle.a, obstacle.b), (1.0, 0, 0));

        // Robot 3 comes closer to robot 1 in the next step: the pair and its time change.
        app.world_mut().get_mut::<TrueState>(third).unwrap().0 = at(1.0, -0.2, 0.0);
        steps(&mut app, 1);
        let pair = app.world().resource::<SafetyMetrics>().robots.unwrap();
        assert_eq!((pair.a, pair.b), (0, 2));
        assert!((pair.distance - 0.2).abs() < 1e-15 && (pair.time - scene.step).abs() < 1e-15);

        // A robot lifted off the floor is no longer measured.
        app.world_mut().entity_mut(third).insert(Removed);
        app.world_mut().get_mut::<TrueState>(third).unwrap().0 = at(1.0, 0.01, 0.0);
        steps(&mut app, 1);
        let pair = app.world().resource::<SafetyMetrics>().robots.unwrap();
        assert!((pair.distance - 0.2).abs() < 1e-15, "{pair:?}");
    }
}
