//! What one robot process is told: its run, its controller configuration, where it
//! listens and whom it tells, and its body. A JSON file, written by
//! `omnitwin robot-config` from a scene or by hand.

use super::pwm_servo_drive::PwmChannel;
use super::servo_pulse::ServoPulse;
use omni_controllers::AgentConfig;
use omni_logs::number_text::short;
use omni_protocol::agent_wire::reach;
use omni_protocol::{Kind, LAB, LabKey, Origin, SourceRule, ValueRanges};
use serde::{Deserialize, Serialize};
use std::net::SocketAddr;
use std::path::Path;

/// The largest robot configuration read (bytes): a formation of thousands of robots fits.
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// One robot's process.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// The run's id: packets of any other run are dropped.
    pub run: u32,
    /// The lab's key (64 hexadecimal digits): packets not tagged under it are dropped,
    /// and every packet sent is tagged under it. `omnitwin robot-config` writes it.
    pub key: LabKey,
    /// Robots in the run.
    pub robots: u16,
    /// The robot's unchanged controller configuration (its `robot` field is its index):
    /// what every law shares, and the thesis' parameters.
    pub agent: AgentConfig,
    /// The control law it runs and the law's own parameters [default: the thesis'].
    #[serde(default)]
    pub controller: omni_controllers::controller_kind::ControllerChoice,
    /// Its belief before the first camera pose: x, y (m), psi (rad).
    pub start: [f64; 3],
    /// Where poses, broadcasts and run control arrive (UDP).
    pub listen: SocketAddr,
    /// Where its broadcasts go: the other robots, or the twin that relays them; the
    /// others' broadcasts are taken only from these addresses.
    pub peers: Vec<SocketAddr>,
    /// Where the lab's packets (camera poses, run control) come from: the twin, or the
    /// lab PC's socket. Given, the lab's packets from anywhere else are dropped.
    #[serde(default)]
    pub lab: Option<SocketAddr>,
    /// The floor (x_min, y_min, x_max, y_max, m): poses and broadcasts further than
    /// 0.5 m off it are refused [default: 100 m about the origin].
    #[serde(default)]
    pub arena: Option<[f64; 4]>,
    /// The longest run (s): times after it, and a start that joins later, are refused.
    #[serde(default = "default_max_run_time")]
    pub max_run_time_s: f64,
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

fn default_max_run_time() -> f64 {
    86_400.0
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
    /// What this robot's inboxes accept: its run, its robots, its clock limits and the
    /// values its robots can take.
    pub fn inbox_limits(&self) -> omni_protocol::InboxLimits {
        omni_protocol::InboxLimits {
            run: self.run,
            robots: self.robots,
            max_age_s: self.max_age_s,
            max_ahead_s: self.max_ahead_s,
            ranges: self.value_ranges(),
        }
    }

    /// The values a robot of this run can take (`ValueRanges::of` this robot's reach):
    /// its floor, its speeds, its longest run.
    pub fn value_ranges(&self) -> ValueRanges {
        ValueRanges::of(self.arena, &[reach(&self.agent)], self.max_run_time_s)
    }

    /// Where this robot takes its packets from: the lab's from [`Self::lab`] when given,
    /// the others' broadcasts from its peers.
    pub fn sources(&self) -> Vec<SourceRule> {
        let mut rules: Vec<SourceRule> = self
            .lab
            .map(|lab| SourceRule {
                sender: LAB,
                kinds: Vec::new(),
                from: vec![Origin::Socket(lab)],
            })
            .into_iter()
            .collect();
        let peers: Vec<Origin> = self.peers.iter().map(|&p| Origin::Socket(p)).collect();
        rules.extend((0..self.robots).map(|sender| SourceRule {
            sender,
            kinds: vec![Kind::Broadcast],
            from: peers.clone(),
        }));
        rules
    }

    /// Reads and checks `path` (at most [`MAX_CONFIG_BYTES`]).
    pub fn load(path: &Path) -> Result<Self, RobotConfigError> {
        let shown = path.display().to_string();
        let text = omni_logs::files::read_capped(path, MAX_CONFIG_BYTES).map_err(|source| RobotConfigError::Read {
            path: shown.clone(),
            source,
        })?;
        let invalid = |message: String| RobotConfigError::Invalid {
            path: shown.clone(),
            message,
        };
        let cfg: Self = serde_json::from_str(&text).map_err(|e| {
            let e = e.to_string();
            if e.contains("`key`") || e.contains("hexadecimal") {
                invalid(format!(
                    "field `key`: {e} (`omnitwin robot-config` writes the lab's key; give each robot of a lab the same)"
                ))
            } else {
                invalid(e)
            }
        })?;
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
        let law = self
            .controller
            .law()
            .map_err(|e| format!("field `controller.kind`: {e}"))?;
        law.check(&self.controller.params).map_err(|e| match e.field.as_str() {
            "" => format!("field `controller.params`: {}", e.message),
            f => format!("field `controller.params.{f}`: {}", e.message),
        })?;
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
            ("max_run_time_s", self.max_run_time_s, 86_400.0),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= hi) {
                return Err(format!("field `{name}`: {} must be in (0, {hi}] s", short(v)));
            }
        }
        if let Some(a) = self.arena
            && !(a.iter().all(|v| v.is_finite() && v.abs() <= 1e4) && a[0] < a[2] && a[1] < a[3])
        {
            return Err(format!(
                "field `arena`: {} must be [x_min, y_min, x_max, y_max] within 10 km, max > min",
                a.map(short).join(", ")
            ));
        }
        for (name, a) in self
            .peers
            .iter()
            .map(|p| ("peers", p))
            .chain(self.lab.iter().map(|l| ("lab", l)))
            .chain(match &self.body {
                BodyConfig::Twin { address } => Some(("body.address", address)),
                BodyConfig::Pwm { .. } => None,
            })
        {
            if a.port() == 0 {
                return Err(format!(
                    "field `{name}`: {a} has port 0, where nothing can be reached; give the port that program listens on"
                ));
            }
        }
        if let BodyConfig::Pwm { pulse, channels } = &self.body {
            pulse.validate().map_err(|e| format!("field `body.pulse`: {e}"))?;
            super::pwm_servo_drive::check_channels(channels).map_err(|e| format!("field `body.channels`: {e}"))?;
        }
        Ok(())
    }
}
