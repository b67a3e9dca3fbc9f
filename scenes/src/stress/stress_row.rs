//! One measured point of `omnitwin stress` and the table they make.

use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// What one scene size at one fidelity and thread count measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StressRow {
    /// Robots.
    pub robots: usize,
    /// `kinematic`, `dynamic` or `full`.
    pub fidelity: String,
    /// Threads the run could use (1 = the single-thread figure).
    pub threads: usize,
    /// Simulated seconds measured.
    pub simulated_s: f64,
    /// Wall seconds per simulated second (below 1 is faster than real time).
    pub wall_per_sim_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Wall seconds to build the scene and its app (not in `wall_per_sim_s`).
    pub setup_s: f64,
    /// Peak resident memory of the measuring process (MiB), where the OS tells it.
    pub peak_memory_mib: Option<f64>,
    /// Controller ticks timed.
    pub ticks: u64,
    /// Median wall time of one controller tick (µs).
    pub tick_median_us: Option<f64>,
    /// 99th percentile (µs).
    pub tick_p99_us: Option<f64>,
    /// Longest tick (µs).
    pub tick_max_us: Option<f64>,
    /// Mean wall time of one physics step of the whole world (ms); none at kinematic.
    pub physics_step_ms: Option<f64>,
    /// Camera frames tracked per wall second; `full` only.
    pub frames_tracked_per_s: Option<f64>,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.digits$}"))
}

/// Column names of `stress.csv`.
pub const STRESS_HEADER: &str = "robots,fidelity,threads,simulated_s,wall_per_sim_s,real_time_factor,setup_s,\
peak_memory_mib,ticks,tick_median_us,tick_p99_us,tick_max_us,physics_step_ms,frames_tracked_per_s";

impl StressRow {
    /// The row as a line of `stress.csv` (empty fields where nothing was measured).
    pub fn csv(&self) -> String {
        let o = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.robots,
            self.fidelity,
            self.threads,
            self.simulated_s,
            self.wall_per_sim_s,
            self.real_time_factor,
            self.setup_s,
            o(self.peak_memory_mib),
            self.ticks,
            o(self.tick_median_us),
            o(self.tick_p99_us),
            o(self.tick_max_us),
            o(self.physics_step_ms),
            o(self.frames_tracked_per_s)
        )
    }
}

/// The rows as a Markdown table: one line per size and fidelity, the single-thread wall
/// time beside the all-threads one.
pub fn markdown(rows: &[StressRow]) -> String {
    let mut t = String::from(
        "| fidelity | robots | wall s / sim s | real time x | 1 thread: wall s / sim s | peak MiB | \
         tick median / p99 / max (µs) | physics step (ms) | frames tracked / s |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let most = rows.iter().map(|r| r.threads).max().unwrap_or(1);
    for r in rows.iter().filter(|r| r.threads == most) {
        let single = rows
            .iter()
            .find(|s| s.threads == 1 && s.robots == r.robots && s.fidelity == r.fidelity)
            .filter(|_| most > 1)
            .map(|s| s.wall_per_sim_s);
        let _ = writeln!(
            t,
            "| {} | {} | {:.4} | {:.2} | {} | {} | {} / {} / {} | {} | {} |",
            r.fidelity,
            r.robots,
            r.wall_per_sim_s,
            r.real_time_factor,
            opt(single, 4),
            opt(r.peak_memory_mib, 0),
            opt(r.tick_median_us, 1),
            opt(r.tick_p99_us, 1),
            opt(r.tick_max_us, 0),
            opt(r.physics_step_ms, 3),
            opt(r.frames_tracked_per_s, 1),
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(threads: usize, wall: f64) -> StressRow {
        StressRow {
            robots: 100,
            fidelity: "dynamic".into(),
            threads,
            simulated_s: 2.0,
            wall_per_sim_s: wall,
            real_time_factor: 1.0 / wall,
            setup_s: 0.1,
            peak_memory_mib: Some(50.0),
            ticks: 2000,
            tick_median_us: Some(3.0),
            tick_p99_us: Some(9.0),
            tick_max_us: Some(40.0),
            physics_step_ms: Some(0.2),
            frames_tracked_per_s: None,
        }
    }

    #[test]
    fn the_table_puts_the_single_thread_figure_beside_the_parallel_one() {
        let t = markdown(&[row(2, 0.25), row(1, 0.4)]);
        let line = t.lines().nth(2).expect("a data line");
        assert_eq!(
            line,
            "| dynamic | 100 | 0.2500 | 4.00 | 0.4000 | 50 | 3.0 / 9.0 / 40 | 0.200 | - |"
        );
        assert_eq!(t.lines().count(), 3, "{t}");
        assert_eq!(row(1, 0.4).csv().split(',').count(), STRESS_HEADER.split(',').count());
    }
}
