//! Which broadcasts each robot of a large group is handed: those of robots within its
//! sensing range, found on a uniform grid over the senders' positions rebuilt every step
//! (O(N) to build, O(k) per robot), plus those it listens to wherever they are.
//!
//! Small groups get every broadcast, as before; the agents pick what they need either way,
//! so the commands are the same (tested), only the `neighbours` heard count in
//! `agents.csv` differs.

use super::close_pairs::floor_i64;
use omni_controllers::{AgentMessage, Vec2};

/// Above this many robots each robot is handed only its neighbourhood.
pub const SPARSE_ABOVE: usize = 64;

/// The senders' positions by grid cell.
#[derive(Debug, Default)]
pub struct NeighbourGrid {
    cell: f64,
    /// (cell, index into the messages), sorted: the layout when the group is spread thin.
    cells: Vec<((i64, i64), usize)>,
    /// The dense layout, when the group's bounding box has few cells per robot.
    dense: Option<DenseCells>,
}

/// Cells of a bounding box in rows of `width`: the messages of cell `c` are
/// `members[starts[c]..starts[c + 1]]` (a counting sort, no search to look one up).
#[derive(Debug, Default)]
struct DenseCells {
    origin: (i64, i64),
    size: (i64, i64),
    starts: Vec<u32>,
    members: Vec<u32>,
    /// Scratch: the next free slot of each cell while filling.
    next: Vec<u32>,
}

/// The dense layout is used while the box has at most this many cells per robot.
const DENSE_CELLS_PER_ROBOT: i64 = 4;

impl NeighbourGrid {
    /// The grid of `messages` at time `t` (s) with cells of `cell` m (the largest sensing
    /// range, so that the 3x3 block around a robot holds everyone in range).
    pub fn rebuild(&mut self, messages: &[AgentMessage], t: f64, cell: f64) {
        self.cell = cell.max(1e-3);
        self.cells.clear();
        for (i, m) in messages.iter().enumerate() {
            self.cells.push((self.key(m.position_at(t)), i));
        }
        let mut dense = self.dense.take().unwrap_or_default();
        if self.fill_dense(&mut dense) {
            self.dense = Some(dense);
        } else {
            self.cells.sort_unstable();
        }
    }

    /// Counts the messages into `dense` if the box is small enough; false otherwise.
    fn fill_dense(&self, dense: &mut DenseCells) -> bool {
        let Some(first) = self.cells.first() else {
            return false;
        };
        let (mut lo, mut hi) = (first.0, first.0);
        for &((x, y), _) in &self.cells {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
        let size = (hi.0 - lo.0 + 1, hi.1 - lo.1 + 1);
        let limit = DENSE_CELLS_PER_ROBOT * self.cells.len() as i64 + 1024;
        if self.cells.len() >= u32::MAX as usize || size.0 > limit || size.1 > limit || size.0 * size.1 > limit {
            return false;
        }
        let index = |(x, y): (i64, i64)| ((y - lo.1) * size.0 + (x - lo.0)) as usize;
        dense.origin = lo;
        dense.size = size;
        dense.starts.clear();
        dense.starts.resize((size.0 * size.1) as usize + 1, 0);
        for &(key, _) in &self.cells {
            dense.starts[index(key) + 1] += 1;
        }
        for c in 1..dense.starts.len() {
            dense.starts[c] += dense.starts[c - 1];
        }
        dense.members.clear();
        dense.members.resize(self.cells.len(), 0);
        dense.next.clear();
        dense.next.extend_from_slice(&dense.starts[..dense.starts.len() - 1]);
        for &(key, i) in &self.cells {
            let slot = &mut dense.next[index(key)];
            dense.members[*slot as usize] = i as u32;
            *slot += 1;
        }
        true
    }

    fn key(&self, p: Vec2) -> (i64, i64) {
        (floor_i64(p.x / self.cell), floor_i64(p.y / self.cell))
    }

    /// Appends the indices of the messages in the 3x3 cells around `p` (in no set order).
    pub fn near(&self, p: Vec2, out: &mut Vec<usize>) {
        let (cx, cy) = self.key(p);
        if let Some(d) = &self.dense {
            let xs = (cx - 1).max(d.origin.0)..=(cx + 1).min(d.origin.0 + d.size.0 - 1);
            for y in (cy - 1).max(d.origin.1)..=(cy + 1).min(d.origin.1 + d.size.1 - 1) {
                if xs.is_empty() {
                    break;
                }
                let row = (y - d.origin.1) * d.size.0 - d.origin.0;
                let (a, b) = ((row + xs.start()) as usize, (row + xs.end()) as usize + 1);
                let members = &d.members[d.starts[a] as usize..d.starts[b] as usize];
                out.extend(members.iter().map(|&i| i as usize));
            }
            return;
        }
        for dx in -1..=1 {
            let (lo, hi) = ((cx + dx, cy - 1), (cx + dx, cy + 1));
            let start = self.cells.partition_point(|c| c.0 < lo);
            out.extend(self.cells[start..].iter().take_while(|c| c.0 <= hi).map(|c| c.1));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_finds_everyone_within_a_cell_and_no_one_far() {
        let msgs: Vec<AgentMessage> = (0..400)
            .map(|i| AgentMessage {
                robot: i,
                stamp: 0.0,
                position: [(i % 20) as f64 * 0.3, (i / 20) as f64 * 0.3],
                velocity: [0.0; 2],
                mission: None,
            })
            .collect();
        let mut g = NeighbourGrid::default();
        g.rebuild(&msgs, 0.0, 0.5);
        let p = Vec2::new(3.0, 3.0);
        let mut out = Vec::new();
        g.near(p, &mut out);
        for (i, m) in msgs.iter().enumerate() {
            let d = (Vec2::from(m.position) - p).norm();
            if d <= 0.5 {
                assert!(out.contains(&i), "robot {i} at {d} m is missed");
            }
            if d > 1.5 * 2f64.sqrt() {
                assert!(!out.contains(&i), "robot {i} at {d} m is handed over");
            }
        }
        assert!(out.len() < 60, "{} of 400", out.len());
    }

    fn message(i: usize, p: [f64; 2]) -> AgentMessage {
        AgentMessage {
            robot: i,
            stamp: 0.0,
            position: p,
            velocity: [0.0; 2],
            mission: None,
        }
    }

    #[test]
    fn dense_and_sorted_layouts_hand_over_exactly_the_three_by_three_cells() {
        let mut rng = omni_twin::seed::SplitMix64::new(3);
        // A compact group (dense layout) and one with a robot 10 km away (sorted layout).
        for outlier in [None, Some([1e4, -1e4])] {
            let mut msgs: Vec<AgentMessage> = (0..500)
                .map(|i| message(i, [rng.uniform(-8.0, 8.0), rng.uniform(-5.0, 5.0)]))
                .collect();
            if let Some(p) = outlier {
                msgs.push(message(500, p));
            }
            let mut g = NeighbourGrid::default();
            g.rebuild(&msgs, 0.0, 1.3);
            assert_eq!(g.dense.is_some(), outlier.is_none());
            for q in 0..200 {
                // Queries inside, at the edge of and outside the group's box.
                let p = Vec2::new(rng.uniform(-11.0, 11.0), rng.uniform(-8.0, 8.0));
                let mut out = Vec::new();
                g.near(p, &mut out);
                out.sort_unstable();
                let key = |v: Vec2| ((v.x / 1.3).floor() as i64, (v.y / 1.3).floor() as i64);
                let (cx, cy) = key(p);
                let expected: Vec<usize> = msgs
                    .iter()
                    .enumerate()
                    .filter(|(_, m)| {
                        let (x, y) = key(Vec2::from(m.position));
                        (x - cx).abs() <= 1 && (y - cy).abs() <= 1
                    })
                    .map(|(i, _)| i)
                    .collect();
                assert_eq!(out, expected, "query {q} at {p:?}, outlier {outlier:?}");
            }
        }
    }
}
