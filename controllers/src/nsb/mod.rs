//! Null-space-based behavioural control (thesis 3.2-3.5): tasks, activators and the chain.

pub mod activator;
pub mod avoidance_task;
pub mod chain;
pub mod formation_task;
pub mod keep_out;
pub mod target_task;
pub mod task;

pub use activator::CircleActivator;
pub use avoidance_task::{AvoidanceParams, AvoidanceTask};
pub use chain::{ChainOutput, resolve};
pub use formation_task::FormationTask;
pub use keep_out::{KeepOut, KeptOut, keep_out, keep_right, kept};
pub use target_task::MoveToTargetTask;
pub use task::{PrioritisedTask, TaskEvaluation};
