//! A robot's body as its controller sees it: a drive that takes wheel commands and
//! reports what it can (openrr's `arci` style: a small trait, the twin and the robot as
//! two implementations).

use omni_protocol::{WheelCommand, WheelState};

/// Why a drive could not act.
#[derive(Debug, thiserror::Error)]
pub enum DriveError {
    /// A file of the drive (a PWM channel's) could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The drive is set up wrongly (a channel missing, a pulse outside the period).
    #[error("{0}")]
    Setup(String),
    /// The body cannot be reached (the twin's socket).
    #[error("the body: {0}")]
    Link(String),
}

/// The wheels of one robot.
pub trait Drive: Send {
    /// Carries out `command` (the drive takes the shaft speeds or the servo commands,
    /// whichever its actuators need).
    fn command(&mut self, command: &WheelCommand) -> Result<(), DriveError>;

    /// What the wheels did, if the drive can tell (encoders, the twin); `None` for servos
    /// without feedback.
    fn state(&mut self) -> Option<WheelState>;

    /// Stops every wheel (zero speed); called on stop and on a lost camera.
    fn stop(&mut self) -> Result<(), DriveError>;

    /// Stops every wheel and leaves the drive safe to walk away from (servos neutral and
    /// their channels disabled); called whenever the run ends, however it ends.
    fn release(&mut self) -> Result<(), DriveError> {
        self.stop()
    }

    /// A new episode (the lab's reset): a drive that sends packets numbers them in a new
    /// epoch, so that the world tells them from the last episode's.
    fn new_episode(&mut self) {}

    /// The robot's run time now (s), for a drive that checks the times of what comes
    /// back (the twin's); others ignore it.
    fn set_run_time(&mut self, _now: f64) {}
}
