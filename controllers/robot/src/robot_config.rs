//! What one robot process is told: its run, its controller configuration, where it
//! listens and whom it tells, and its body. A JSON file, written by
//! `omnitwin robot-config` from a scene or by hand.

use super::pwm_servo_drive::PwmChannel;
use super::servo_pulse::ServoPulse;
use omni_controllers::AgentConfig;
use serde::{Deserialize, Serialize};
use std::net::SocketAddr;
use std::path::Path;

/// One robot's process.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// The run's id: packets of any other run are dropped.
    pub run: u32,
    /// Robots in the run.
    pub robots: u16,
    /// The robot's unchanged controller configuration (its `robot` field is its index).
    pub agent: AgentConfig,
    /// Its belief before the first camera pose: x, y (m), psi (rad).
    pub start: [f64; 3],
    /// Where poses, broadcasts and run control arrive (UDP).
    pub listen: SocketAddr,
    /// Where its broadcasts go: the other robots, or the twin that relays them.
    pub peers: Vec<SocketAddr>,
    /// Its body.
    pub body: BodyConfig,
    /// Obstacle centres the robot knows of (m), as the scene gives them.
    #[serde(default)]
    pub obstacles: Vec<[f64; 2]>,
    /// Without a camera pose for this long (s) the wheels stop until poses return.
    #[serde(default = "default_pose_timeout")]
    pub pose_timeout_s: f64,
    /// Packets older than this (s of run time) are dropped.
    #[serde(default = "default_max_age")]
    pub max_age_s: f64,
    /// Packets further ahead of this robot's clock than this (s) are dropped.
    #[serde(default = "default_max_ahead")]
    pub max_ahead_s: f64,
}

fn default_pose_timeout() -> f64 {
    1.0
}

fn default_max_age() -> f64 {
    5.0
}

fn default_max_ahead() -> f64 {
    0.5
}

/// The robot's body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum BodyConfig {
    /// The twin plays the body: wheel commands go to `address`, wheel states come back.
    Twin {
        /// The twin's body socket.
        address: SocketAddr,
    },
    /// The thesis' servos on Linux PWM.
    Pwm {
        /// Wheel 1 to 3.
        channels: [PwmChannel; 3],
        /// The servos' pulses (defaults: 20 ms period, 1.5 ms neutral, 0.5 ms span).
        #[serde(default)]
        pulse: ServoPulse,
    },
}

/// Why a robot configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum RobotConfigError {
    /// Unreadable.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// Not the expected JSON, or a value out of range.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// Which field and why, with the fix.
        message: String,
    },
}

impl RobotConfig {
    /// What this robot's inboxes accept: its run, its robots, its clock limits.
    pub fn inbox_limits(&self) -> omni_protocol::InboxLimits {
        omni_protocol::InboxLimits {
            run: self.run,
            robots: self.robots,
            max_age_s: self.max_age_s,
            max_ahead_s: self.max_ahead_s,
        }
    }

    /// Reads and checks `path`.
    pub fn load(path: &Path) -> Result<Self, RobotConfigError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| RobotConfigError::Read {
            path: shown.clone(),
            source,
        })?;
        let invalid = |message: String| RobotConfigError::Invalid {
            path: shown.clone(),
            message,
        };
        let cfg: Self = serde_json::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        cfg.check().map_err(invalid)?;
        Ok(cfg)
    }

    /// The ranges a file's values must lie in, the field named.
    pub fn check(&self) -> Result<(), String> {
        if self.robots == 0 || self.agent.robot >= self.robots as usize {
            return Err(format!(
                "field `agent.robot`: robot {} of a run of {} robots (robots count from 0)",
                self.agent.robot, self.robots
            ));
        }
        self.agent.validate().map_err(|e| format!("field `agent`: {e}"))?;
        if !self.start.iter().all(|v| v.is_finite() && v.abs() <= 1000.0) {
            return Err(format!(
                "field `start`: {:?} must be finite and within 1000 m (and rad)",
                self.start
            ));
        }
        for (name, v, hi) in [
            ("pose_timeout_s", self.pose_timeout_s, 60.0),
            ("max_age_s", self.max_age_s, 600.0),
            ("max_ahead_s", self.max_ahead_s, 60.0),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= hi) {
                return Err(format!("field `{name}`: {v} must be in (0, {hi}] s"));
            }
        }
        if let BodyConfig::Pwm { pulse, .. } = &self.body {
            pulse.validate().map_err(|e| format!("field `body.pulse`: {e}"))?;
        }
        Ok(())
    }
}
