//! `omnitwin soak`: a scene restarted over and over for many simulated hours in one
//! process, each run's logs checked complete, the process's memory logged after each.

pub mod log_check;
pub mod soak_command;

pub use log_check::{LogCheck, check_logs};
