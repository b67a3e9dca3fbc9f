//! The files the lab writes: every file under a temporary name until complete
//! ([`files`]), the fast CSV rows ([`csv_writer`]) and `agents.csv` ([`agent_log`]), the
//! same for the twin's agents and a robot's own process; and the [`quantiles`] of the
//! latencies and errors its reports give.

pub mod agent_log;
pub mod camera_image;
pub mod csv_table;
pub mod csv_writer;
pub mod files;
pub mod log_headers;
pub mod number_text;
pub mod quantiles;
