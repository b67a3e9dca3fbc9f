//! The closest robot pair of a large group, step after step: a list of the pairs that can
//! still beat the closest approach so far (a Verlet list), rebuilt on a cell grid only when
//! the robots have moved far enough to bring another pair in.
//!
//! At a rebuild every pair closer than `r = best + skin` is listed, `best` being the closest
//! approach so far. A pair left out was at least `r` apart, so while no robot has moved
//! `skin / 2` from where it was, it is still more than `best` apart and cannot be a new
//! closest approach: each step compares only the listed pairs, exactly.

use super::approach::{Approach, closer};
use omni_controllers::Vec2;

/// A robot's grid cell, index and position.
type Placed = (i64, i64, usize, Vec2);

/// The first step's grid cell (m): it finds every pair closer than this.
pub const FIRST_CELL: f64 = 1.0;

/// The largest skin (m): a rebuild once some robot has moved half of it.
const MAX_SKIN: f64 = 0.05;

/// Robots per chunk of the parallel grid scans.
const SCAN_CHUNK: usize = 8192;

/// `x.floor() as i64` without the libm call the baseline x86-64 target makes of `floor`
/// (the same value for every finite `x`; NaN gives 0 either way).
pub fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x { t - 1 } else { t }
}

/// The listed pairs and where their robots were when they were listed.
#[derive(Debug, Default)]
pub struct ClosePairs {
    /// Robot index pairs (a < b), in the grid scan's order.
    pairs: Vec<(u32, u32)>,
    /// Each robot's position at the rebuild (`None`: absent then).
    anchors: Vec<Option<Vec2>>,
    /// Robots present at the rebuild.
    present: usize,
    /// Half the skin (m): the displacement that forces a rebuild.
    half_skin: f64,
    listed: bool,
    /// Scratch for the grid.
    pts: Vec<Placed>,
    /// Rebuilds so far (for tests and profiling).
    pub rebuilds: u64,
}

impl ClosePairs {
    /// Updates `slot` with the closest pair of the `present` robots at `positions` (by robot
    /// index, `None` for an absent one) at time `t` (s), if it is closer.
    pub fn update(&mut self, positions: &[Option<Vec2>], present: usize, t: f64, slot: &mut Option<Approach>) {
        if !self.still_valid(positions, present) || slot.is_none() {
            self.rebuild(positions, present, t, slot);
        }
        if !self.listed {
            return;
        }
        let at = |i: u32| positions.get(i as usize).copied().flatten();
        let mut best: Option<(f64, u32, u32)> = None;
        for &(a, b) in &self.pairs {
            let (Some(pa), Some(pb)) = (at(a), at(b)) else {
                continue;
            };
            let d = pa - pb;
            let d2 = d.x * d.x + d.y * d.y;
            if best.is_none_or(|(b2, _, _)| d2 < b2) {
                best = Some((d2, a, b));
            }
        }
        if let Some((d2, a, b)) = best {
            closer(
                slot,
                Approach {
                    distance: d2.sqrt(),
                    time: t,
                    a: a as usize,
                    b: b as usize,
                },
            );
        }
    }

    /// Whether the list still holds every pair that can beat the closest approach: the
    /// same robots are present and none has moved half the skin since the rebuild.
    fn still_valid(&self, positions: &[Option<Vec2>], present: usize) -> bool {
        if !self.listed || present != self.present || positions.len() != self.anchors.len() {
            return false;
        }
        let limit = self.half_skin * self.half_skin;
        positions.iter().zip(&self.anchors).all(|(p, a)| match (p, a) {
            (Some(p), Some(a)) => {
                let d = p - a;
                d.x * d.x + d.y * d.y < limit
            }
            (None, None) => true,
            _ => false,
        })
    }

    fn rebuild(&mut self, positions: &[Option<Vec2>], present: usize, t: f64, slot: &mut Option<Approach>) {
        self.rebuilds += 1;
        self.listed = false;
        if slot.is_none() {
            // No approach yet to bound the list: the closest pair within a first cell.
            self.place(positions, FIRST_CELL);
            if let Some(a) = closest_in_grid(&self.pts, t) {
                closer(slot, a);
            }
        }
        let Some(best) = slot.map(|s| s.distance) else {
            return;
        };
        // A skin of a quarter of the closest approach keeps the list short when the robots
        // are packed closely; a millimetre at least, so that each rebuild lasts some steps.
        let skin = (best * 0.25).clamp(1e-3, MAX_SKIN);
        let reach = best + skin;
        self.place(positions, reach);
        self.pairs.clear();
        let r2 = reach * reach;
        let chunks = self.pts.len().div_ceil(SCAN_CHUNK);
        let pts = &self.pts;
        let list = |c: usize| {
            let mut out = Vec::new();
            let range = c * SCAN_CHUNK..((c + 1) * SCAN_CHUNK).min(pts.len());
            scan(pts, range, |a, b| {
                let d = a.3 - b.3;
                if d.x * d.x + d.y * d.y < r2 {
                    out.push((a.2.min(b.2) as u32, a.2.max(b.2) as u32));
                }
            });
            out
        };
        // Chunks are listed on rayon's threads and joined in scan order.
        if chunks > 1 {
            use rayon::prelude::*;
            let lists: Vec<Vec<(u32, u32)>> = (0..chunks).into_par_iter().map(list).collect();
            lists.into_iter().for_each(|l| self.pairs.extend(l));
        } else {
            self.pairs = list(0);
        }
        self.anchors.clear();
        self.anchors.extend_from_slice(positions);
        self.present = present;
        self.half_skin = skin / 2.0;
        self.listed = true;
    }

    /// Fills the scratch grid with the present robots in cells of `cell` m, sorted by cell.
    fn place(&mut self, positions: &[Option<Vec2>], cell: f64) {
        self.pts.clear();
        self.pts.extend(
            positions
                .iter()
                .enumerate()
                .filter_map(|(i, p)| p.map(|p| (floor_i64(p.x / cell), floor_i64(p.y / cell), i, p))),
        );
        // The key is unique, so an unstable sort gives one order.
        self.pts.sort_unstable_by_key(|p| (p.0, p.1, p.2));
    }
}

/// The closest pair of the cell-sorted `pts` among those in neighbouring cells, first in
/// scan order on a tie.
fn closest_in_grid(pts: &[Placed], t: f64) -> Option<Approach> {
    let mut best: Option<(f64, usize, usize)> = None;
    scan(pts, 0..pts.len(), |a, b| {
        let d = a.3 - b.3;
        let d2 = d.x * d.x + d.y * d.y;
        if best.is_none_or(|(b2, _, _)| d2 < b2) {
            best = Some((d2, a.2.min(b.2), a.2.max(b.2)));
        }
    });
    best.map(|(d2, a, b)| Approach {
        distance: d2.sqrt(),
        time: t,
        a,
        b,
    })
}

/// Hands `visit` every pair of the cell-sorted `pts` in neighbouring cells whose first robot
/// is in `range`, each pair once. A robot meets those after it in its own column (its cell
/// and the one above) and those of the next column's three cells, whose start only moves
/// forward as the robots are walked in order, so no search is needed.
fn scan(pts: &[Placed], range: std::ops::Range<usize>, mut visit: impl FnMut(&Placed, &Placed)) {
    let cell = |p: &Placed| (p.0, p.1);
    let Some(first) = range.clone().next() else {
        return;
    };
    let (cx, cy) = cell(&pts[first]);
    let mut next_column = pts.partition_point(|p| cell(p) < (cx + 1, cy - 1));
    for i in range {
        let (cx, cy) = cell(&pts[i]);
        for j in i + 1..pts.len() {
            if cell(&pts[j]) > (cx, cy + 1) {
                break;
            }
            visit(&pts[i], &pts[j]);
        }
        while next_column < pts.len() && cell(&pts[next_column]) < (cx + 1, cy - 1) {
            next_column += 1;
        }
        for j in next_column..pts.len() {
            if cell(&pts[j]) > (cx + 1, cy + 1) {
                break;
            }
            visit(&pts[i], &pts[j]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use omni_twin::seed::SplitMix64;

    fn brute(points: &[Option<Vec2>], t: f64, slot: &mut Option<Approach>) {
        for i in 0..points.len() {
            for j in i + 1..points.len() {
                if let (Some(a), Some(b)) = (points[i], points[j]) {
                    closer(
                        slot,
                        Approach {
                            distance: (a - b).norm(),
                            time: t,
                            a: i,
                            b: j,
                        },
                    );
                }
            }
        }
    }

    #[test]
    fn floor_i64_is_floor() {
        for x in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.9999,
            -2.0001,
            1e15 + 0.5,
            -1e15 - 0.5,
            4e18,
            -4e18,
        ] {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
        }
    }

    #[test]
    fn the_grid_finds_the_same_closest_distance_as_every_pair() {
        let mut rng = SplitMix64::new(7);
        for trial in 0..40 {
            // 100-400 robots over 3-30 m squares: close pairs in and across cells.
            let n = 100 + trial * 7;
            let side = 3.0 + trial as f64 * 0.7;
            let points: Vec<Option<Vec2>> = (0..n)
                .map(|_| Some(Vec2::new(rng.uniform(-side, side), rng.uniform(-side, side))))
                .collect();
            let mut expected = None;
            brute(&points, 0.0, &mut expected);
            let mut watch = ClosePairs::default();
            let mut found = None;
            watch.update(&points, n, 0.0, &mut found);
            let (expected, found) = (expected.unwrap(), found.unwrap());
            assert!(expected.distance < FIRST_CELL, "trial {trial}: make the robots denser");
            assert_eq!(found.distance, expected.distance, "trial {trial}");
            assert_eq!((found.a, found.b), (expected.a, expected.b), "trial {trial}");
        }
    }

    #[test]
    fn the_listed_pairs_follow_every_pair_as_the_robots_move() {
        // Robots wandering at up to 3 mm per step, one removed half way: the closest
        // approach of each step agrees with comparing every pair, with far fewer rebuilds
        // than steps.
        let mut rng = SplitMix64::new(11);
        let n = 300;
        let mut points: Vec<Option<Vec2>> = (0..n)
            .map(|i| Some(Vec2::new((i % 20) as f64 * 0.8, (i / 20) as f64 * 0.8)))
            .collect();
        let mut velocity: Vec<Vec2> = (0..n)
            .map(|_| Vec2::new(rng.uniform(-0.003, 0.003), rng.uniform(-0.003, 0.003)))
            .collect();
        let (mut watch, mut found, mut expected) = (ClosePairs::default(), None, None);
        let steps = 400;
        for step in 0..steps {
            let t = step as f64 * 0.01;
            if step == 200 {
                points[17] = None;
            }
            for (p, v) in points.iter_mut().zip(&mut velocity) {
                if let Some(p) = p {
                    *p += *v;
                    if rng.uniform(0.0, 1.0) < 0.05 {
                        *v = Vec2::new(rng.uniform(-0.003, 0.003), rng.uniform(-0.003, 0.003));
                    }
                }
            }
            let present = points.iter().flatten().count();
            watch.update(&points, present, t, &mut found);
            brute(&points, t, &mut expected);
            assert_eq!(found.map(|a| a.distance), expected.map(|a| a.distance), "step {step}");
            assert_eq!(found.map(|a| a.time), expected.map(|a| a.time), "step {step}");
        }
        assert!(expected.unwrap().distance < 0.5, "the robots should have come close");
        assert!(
            watch.rebuilds < steps / 3,
            "{} rebuilds in {steps} steps",
            watch.rebuilds
        );
    }
}
