//! Everything one robot's controller is configured with; checked once when the agent starts.

use crate::allocation::{AllocationError, OmniGeometry};
use crate::formation::{FormationGraph, FormationShape};
use crate::mission::MissionPlan;
use crate::nsb::AvoidanceParams;
use crate::observer::ObserverGains;
use crate::servo_curve::ServoCurve;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// An own go-to target (single-agent scenarios, thesis 3.6-3.7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetParams {
    /// Target position (m); a tracked target seen by the robot overrides it.
    pub position: [f64; 2],
    /// `Lambda_t` (1/s, both axes).
    pub gain: f64,
    /// Saturation of the task output (m/s).
    pub speed_limit: f64,
}

/// The formation part of the controller (chapters 4-6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FormationConfig {
    /// The communication graph.
    pub graph: FormationGraph,
    /// Shapes, indexed by the mission (at least one).
    pub shapes: Vec<FormationShape>,
    /// `true`: `tau = u_i + v(t)` is the lowest NSB task, so obstacle avoidance also checks
    /// the mission velocity (figure 5.6). `false`: `v(t)` is added after the chain (5.1, 6.3).
    pub mission_velocity_in_chain: bool,
    /// `false` makes the leader ignore the formation feedback, `u_1 = 0` (6.2).
    pub leader_feedback: bool,
}

/// How a robot keeps `d_o` and `d_c`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AvoidanceMode {
    /// Only ever pushes away: every obstacle and robot in sensing range is a half-plane of
    /// velocities (`nsb::keep_out`), applied to the whole command, the mission velocity
    /// included, so nothing bypasses it.
    #[default]
    Repel,
    /// The thesis' tasks (3.13-3.17, 5.1-5.2): active on a collision course within the
    /// sensing range, driving the distance to `d` (from outside too), obstacles closest
    /// first and the closest robot in the NSB chain.
    Thesis,
}

/// One robot's controller configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentConfig {
    /// This robot (0-based).
    pub robot: usize,
    /// Nominal tick period `h` (s, 0.001 to 60).
    pub period: f64,
    /// Base geometry for allocation.
    pub geometry: OmniGeometry,
    /// Servo table for commands.
    pub servo: ServoCurve,
    /// Shaft speed limit used by the allocation (rad/s, > 0).
    pub max_shaft_speed: f64,
    /// Travel speed limit of the velocity command (m/s, > 0; infinite disables it).
    pub speed_limit: f64,
    /// `k_p` of the heading controller `r_d = -k_p psi` (1/s, >= 0).
    pub heading_gain: f64,
    /// Observer gains.
    pub observer: ObserverGains,
    /// Obstacle avoidance (`d_o`, `lambda_o`), if the robot avoids obstacles.
    pub obstacle: Option<AvoidanceParams>,
    /// Collision avoidance (`d_c`, `lambda_c`): every robot in range, or the thesis' closest.
    pub collision: Option<AvoidanceParams>,
    /// How `obstacle` and `collision` act [default: repel].
    #[serde(default)]
    pub avoidance: AvoidanceMode,
    /// Own go-to target, used when there is no formation.
    pub target: Option<TargetParams>,
    /// Formation control, shared by the whole group (one copy however many robots).
    pub formation: Option<Arc<FormationConfig>>,
    /// The mission; run by the leader, followed by the others.
    pub mission: MissionPlan,
    /// The leader (0-based).
    pub leader: usize,
}

/// Why an agent configuration was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum AgentConfigError {
    /// A parameter is out of range: its name and the rule.
    Parameter {
        /// The parameter.
        name: &'static str,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// The base geometry cannot be allocated.
    Allocation(AllocationError),
}

impl std::fmt::Display for AgentConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Parameter { name, rule } => write!(f, "{name}: {rule}"),
            Self::Allocation(e) => write!(f, "geometry: {e}"),
        }
    }
}

impl std::error::Error for AgentConfigError {}

/// The shortest tick period taken (s): 1 kHz, where a robot's log already grows by
/// 250 kB a second.
pub const MIN_PERIOD_S: f64 = 1e-3;

/// The longest tick period taken (s).
pub const MAX_PERIOD_S: f64 = 60.0;

impl AgentConfig {
    /// Checks ranges that the types cannot express.
    pub fn validate(&self) -> Result<(), AgentConfigError> {
        let positive = |name, v: f64| {
            if v > 0.0 && !v.is_nan() {
                Ok(())
            } else {
                Err(AgentConfigError::Parameter {
                    name,
                    rule: "must be > 0",
                })
            }
        };
        // 1 kHz computed as a step count times a step may round a hair below 1 ms.
        if !(MIN_PERIOD_S * (1.0 - 1e-9)..=MAX_PERIOD_S).contains(&self.period) {
            return Err(AgentConfigError::Parameter {
                name: "period",
                rule: "must be 0.001 to 60 s: a controller ticks at most 1000 times a second, at least once a minute",
            });
        }
        positive("max_shaft_speed", self.max_shaft_speed)?;
        positive("speed_limit", self.speed_limit)?;
        if !(self.heading_gain >= 0.0 && self.heading_gain.is_finite()) {
            return Err(AgentConfigError::Parameter {
                name: "heading_gain",
                rule: "must be >= 0",
            });
        }
        let weight_ok = |k: f64| (0.0..=1.0 + 1e-9).contains(&(self.period * k)) && k > 0.0;
        if !weight_ok(self.observer.k_pos) || !weight_ok(self.observer.k_heading) {
            return Err(AgentConfigError::Parameter {
                name: "observer",
                rule: "the corrector weight period * k must be in (0, 1]: k <= rate_hz",
            });
        }
        for (name, p) in [("obstacle", self.obstacle), ("collision", self.collision)] {
            if let Some(p) = p {
                positive(name, p.distance)?;
                positive(name, p.gain)?;
                if p.sensing_factor.is_nan() || p.sensing_factor < 1.0 {
                    return Err(AgentConfigError::Parameter {
                        name,
                        rule: "sensing_factor must be >= 1",
                    });
                }
            }
        }
        if let Some(f) = &self.formation {
            if f.shapes.is_empty() {
                return Err(AgentConfigError::Parameter {
                    name: "formation",
                    rule: "needs at least one shape",
                });
            }
            if self.robot >= f.graph.robots() || self.leader >= f.graph.robots() {
                return Err(AgentConfigError::Parameter {
                    name: "robot",
                    rule: "must be a node of the formation graph",
                });
            }
        }
        crate::allocation::Allocation::new(&self.geometry)
            .map(|_| ())
            .map_err(AgentConfigError::Allocation)
    }
}
