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
    mut scratch: Local<(Vec<Placed>, Vec<Option<Vec2>>)>,
) {
    let t = clock.time();
    let m = &mut *metrics;
    let (pts, by_robot) = &mut *scratch;
    let place = |i: usize, p: Vec2| ((p.x / CELL).floor() as i64, (p.y / CELL).floor() as i64, i, p);
    let mut present = 0;
    by_robot.iter_mut().for_each(|p| *p = None);
    for (i, s) in &robots {
        present += 1;
        if by_robot.len() <= i.0 {
            by_robot.resize(i.0 + 1, None);
        }
        by_robot[i.0] = Some(Vec2::new(s.0.x, s.0.y));
    }
    // A large group keeps last step's cell order, which the grid's sort then finds almost
    // sorted; a small one is compared pair by pair in query order, as always.
    let same_robots = pts.len() == present && pts.iter().all(|p| by_robot[p.2].is_some());
    if present > BRUTE_FORCE_ROBOTS && same_robots {
        for p in pts.iter_mut() {
            *p = place(p.2, by_robot[p.2].expect("present"));
        }
    } else {
        pts.clear();
        pts.extend(robots.iter().map(|(i, s)| place(i.0, Vec2::new(s.0.x, s.0.y))));
    }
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
    closest_pair(pts, t, &mut m.robots);
}

/// A robot's grid cell, index and position.
type Placed = (i64, i64, usize, Vec2);

/// Updates `slot` with the closest pair of `pts` at time `t` (s), if closer; above
/// [`BRUTE_FORCE_ROBOTS`] only pairs within a cell of each other are compared.
fn closest_pair(pts: &mut [Placed], t: f64, slot: &mut Option<Approach>) {
    let mut pair = |a: &Placed, b: &Placed| {
        closer(
            slot,
            Approach {
                distance: (a.3 - b.3).norm(),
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
    // Sort by cell. Each pair is met once: a robot meets those after it in its own column
    // (its cell and the one above) and those of the next column's three cells, whose start
    // only moves forward as the robots are walked in order, so no search is needed.
    // The key is unique, so a stable sort gives the same order; it finds last step's
    // order (robots barely change cells) in long runs and merges them in about O(n).
    // Checking first skips the sort's copies in the many steps where no robot changed cells.
    if !pts.is_sorted_by_key(|p| (p.0, p.1, p.2)) {
        pts.sort_by_key(|p| (p.0, p.1, p.2));
    }
    let pts = &*pts;
    let chunks = pts.len().div_ceil(SCAN_CHUNK);
    // Chunks of robots are scanned on rayon's threads; their closest pairs are then taken
    // in scan order, first one winning a tie, as one scan would.
    let found: Vec<Option<Approach>> = if chunks > 1 {
        use rayon::prelude::*;
        (0..chunks)
            .into_par_iter()
            .map(|c| scan(pts, c * SCAN_CHUNK..((c + 1) * SCAN_CHUNK).min(pts.len()), t))
            .collect()
    } else {
        vec![scan(pts, 0..pts.len(), t)]
    };
    for a in found.into_iter().flatten() {
        closer(slot, a);
    }
}

/// Robots per chunk of the parallel closest-pair scan.
const SCAN_CHUNK: usize = 8192;

/// The closest pair met by the robots `range` of the cell-sorted `pts`, first in scan order.
fn scan(pts: &[Placed], range: std::ops::Range<usize>, t: f64) -> Option<Approach> {
    let cell = |p: &Placed| (p.0, p.1);
    // Squared distances, one square root at the end: most pairs are only compared.
    let mut best: Option<(f64, usize, usize)> = None;
    let mut pair = |a: &Placed, b: &Placed| {
        let d = a.3 - b.3;
        let d2 = d.x * d.x + d.y * d.y;
        if best.is_none_or(|(b2, _, _)| d2 < b2) {
            best = Some((d2, a.2.min(b.2), a.2.max(b.2)));
        }
    };
    let mut next_column = match range.clone().next() {
        Some(i) => {
            let (cx, cy) = cell(&pts[i]);
            pts.partition_point(|p| cell(p) < (cx + 1, cy - 1))
        }
        None => return None,
    };
    for i in range {
        let (cx, cy) = cell(&pts[i]);
        for j in i + 1..pts.len() {
            if cell(&pts[j]) > (cx, cy + 1) {
                break;
            }
            pair(&pts[i], &pts[j]);
        }
        while next_column < pts.len() && cell(&pts[next_column]) < (cx + 1, cy - 1) {
            next_column += 1;
        }
        for j in next_column..pts.len() {
            if cell(&pts[j]) > (cx + 1, cy + 1) {
                break;
            }
            pair(&pts[i], &pts[j]);
        }
    }
    best.map(|(d2, a, b)| Approach {
        distance: d2.sqrt(),
        time: t,
        a,
        b,
    })
}

/// Tracks closest approaches.
pub struct MetricsPlugin;

impl Plugin for MetricsPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, measure.in_set(SimSet::Record));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn placed(points: &[Vec2]) -> Vec<Placed> {
        points
            .iter()
            .enumerate()
            .map(|(i, p)| ((p.x / CELL).floor() as i64, (p.y / CELL).floor() as i64, i, *p))
            .collect()
    }

    #[test]
    fn the_grid_finds_the_same_closest_distance_as_every_pair() {
        let mut rng = super::super::seed::SplitMix64::new(7);
        for trial in 0..40 {
            // 100-400 robots over 3-30 m squares: close pairs in and across cells.
            let n = 100 + trial * 7;
            let side = 3.0 + trial as f64 * 0.7;
            let points: Vec<Vec2> = (0..n)
                .map(|_| Vec2::new(rng.uniform(-side, side), rng.uniform(-side, side)))
                .collect();
            let mut brute = None;
            for i in 0..n {
                for j in i + 1..n {
                    closer(
                        &mut brute,
                        Approach {
                            distance: (points[i] - points[j]).norm(),
                            time: 0.0,
                            a: i,
                            b: j,
                        },
                    );
                }
            }
            let mut grid = None;
            closest_pair(&mut placed(&points), 0.0, &mut grid);
            let (brute, grid) = (brute.unwrap(), grid.unwrap());
            assert!(brute.distance < CELL, "trial {trial}: make the robots denser");
            assert_eq!(grid.distance, brute.distance, "trial {trial}");
            assert_eq!((grid.a, grid.b), (brute.a, brute.b), "trial {trial}");
        }
    }
}
