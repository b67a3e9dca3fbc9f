//! Lab logs against the twin: readers for the Robotino format and our own robot log, replay
//! of the logged wheel commands through the twin, trajectory metrics and calibration.

pub mod calibration;
pub mod compare_command;
pub mod compare_plot;
pub mod cross_validation;
pub mod curve_fit_baseline;
pub mod drive_delay;
pub mod drive_response;
pub mod drive_steps;
pub mod end_spread;
pub mod floor_table;
pub mod lab_run;
pub mod log_error;
pub mod motor_response;
pub mod profile_digest;
pub mod replay;
pub mod robotino_log;
pub mod run_comparison;
pub mod run_metrics;
pub mod speed_figures;
pub mod spread_fit;
pub mod twin_log;

pub use lab_run::{LabRun, LabSample};
pub use log_error::LogError;

/// Reads a log in whichever format it is: the Robotino's (`;`-separated, three header
/// lines) or the twin's `agents.csv` (robot `robot`, from 1; a log of one robot alone, as
/// a robot's own process writes it, is that robot's whichever is asked).
pub fn read_any(path: &std::path::Path, robot: usize) -> Result<LabRun, LogError> {
    read_any_with(path, robot, robotino_log::CameraScale::default())
}

/// The largest lab log read (bytes): a day of a robot's log at 50 Hz is about 100 MB.
pub const MAX_LOG_BYTES: u64 = 1 << 30;

/// [`read_any`] with the camera's pixel size for Robotino logs.
pub fn read_any_with(
    path: &std::path::Path,
    robot: usize,
    scale: robotino_log::CameraScale,
) -> Result<LabRun, LogError> {
    let text = omni_logs::files::read_capped(path, MAX_LOG_BYTES).map_err(|e| LogError::io(path, e))?;
    if text.lines().next().is_some_and(|l| l.starts_with("t,robot,")) {
        twin_log::parse(path, &text, robot)
    } else {
        robotino_log::parse_with(path, &text, scale)
    }
}
