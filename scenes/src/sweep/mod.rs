//! `omnitwin sweep`: one scene run over a grid of field values and seeds, resumable and
//! shardable, one results row per run.

pub mod slurm_array;
pub mod sweep_axis;
pub mod sweep_command;
pub mod sweep_plan;
pub mod sweep_plot;
pub mod sweep_row;

pub use sweep_axis::SweepAxis;
pub use sweep_plan::{PlannedRun, Shard, SweepPlan};
pub use sweep_row::SweepRow;
