//! Which broadcasts each robot of a large group is handed: those of robots within its
//! sensing range, found on a uniform grid over the senders' positions rebuilt every step
//! (O(N) to build, O(k) per robot), plus those it listens to wherever they are.
//!
//! Small groups get every broadcast, as before; the agents pick what they need either way,
//! so the commands are the same (tested), only the `neighbours` heard count in
//! `agents.csv` differs.

use omni_controllers::{AgentMessage, Vec2};

/// Above this many robots each robot is handed only its neighbourhood.
pub const SPARSE_ABOVE: usize = 64;

/// The senders' positions by grid cell.
#[derive(Debug, Default)]
pub struct NeighbourGrid {
    cell: f64,
    /// (cell, index into the messages), sorted.
    cells: Vec<((i64, i64), usize)>,
}

impl NeighbourGrid {
    /// The grid of `messages` at time `t` (s) with cells of `cell` m (the largest sensing
    /// range, so that the 3x3 block around a robot holds everyone in range).
    pub fn rebuild(&mut self, messages: &[AgentMessage], t: f64, cell: f64) {
        self.cell = cell.max(1e-3);
        self.cells.clear();
        for (i, m) in messages.iter().enumerate() {
            self.cells.push((self.key(m.position_at(t)), i));
        }
        self.cells.sort_unstable();
    }

    fn key(&self, p: Vec2) -> (i64, i64) {
        ((p.x / self.cell).floor() as i64, (p.y / self.cell).floor() as i64)
    }

    /// Appends the indices of the messages in the 3x3 cells around `p`.
    pub fn near(&self, p: Vec2, out: &mut Vec<usize>) {
        let (cx, cy) = self.key(p);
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
}
