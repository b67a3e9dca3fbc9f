//! A consensus rendezvous (Olfati-Saber and Murray's agreement protocol with a spacing):
//! each robot moves toward the robots it hears, `v_i = k sum_j (|p_j - p_i| - d) u_ij`
//! over the neighbours `j` within its range, `u_ij` the unit vector toward `j`, so that the
//! group gathers with its members `d` apart; its heading held at 0. An example of a law of
//! one's own: its parameters, its columns and its registration, built from the library's
//! observer and wheel allocation.

use omni_controllers::base_drive::BaseDrive;
use omni_controllers::controller_kind::{ControllerKind, ParamError, read_params};
use omni_controllers::geometry::wrap_angle;
use omni_controllers::observer::PoseObserver;
use omni_controllers::{
    AgentConfig, AgentInput, AgentMessage, Command, Controller, LogValue, LogValues, Pose2, Tick, Vec2,
};

/// The law's parameters: the scene's `[controller.params]`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RendezvousParams {
    /// Consensus gain `k` (1/s, in (0, 10]).
    pub gain: f64,
    /// Spacing `d` the robots keep between them (m, in [0, 10]).
    pub spacing: f64,
    /// Neighbours farther than this are not heard (m, > 0) [default: all].
    #[serde(default = "everywhere")]
    pub range: f64,
}

fn everywhere() -> f64 {
    f64::INFINITY
}

impl RendezvousParams {
    fn check(&self) -> Result<(), ParamError> {
        let bad = |field: &str, message: String| {
            Err(ParamError {
                field: field.into(),
                message,
            })
        };
        if !(self.gain > 0.0 && self.gain <= 10.0) {
            return bad("gain", format!("{}: give a gain in (0, 10] 1/s", self.gain));
        }
        if !(0.0..=10.0).contains(&self.spacing) {
            return bad("spacing", format!("{}: give a spacing in [0, 10] m", self.spacing));
        }
        if self.range.is_nan() || self.range <= 0.0 {
            return bad(
                "range",
                format!("{}: give a range above 0 m, or leave it out for all", self.range),
            );
        }
        Ok(())
    }
}

/// Its own `agents.csv` columns: neighbours heard, the centroid of the group it hears and
/// itself (m), and the farthest of them from it (m).
pub const COLUMNS: [&str; 4] = ["neighbours", "centroid_x", "centroid_y", "spread"];

/// One robot's rendezvous controller.
#[derive(Clone, Debug)]
pub struct Rendezvous {
    params: RendezvousParams,
    robot: usize,
    period: f64,
    heading_gain: f64,
    observer: PoseObserver,
    base: BaseDrive,
    last: AgentMessage,
}

impl Rendezvous {
    /// Robot `common.robot`'s controller, starting believing it is at `start`.
    pub fn new(common: &AgentConfig, params: RendezvousParams, start: Pose2) -> Result<Self, String> {
        params.check().map_err(|e| e.to_string())?;
        Ok(Self {
            params,
            robot: common.robot,
            period: common.period,
            heading_gain: common.heading_gain,
            observer: PoseObserver::new(start, common.observer, common.period),
            base: BaseDrive::of(common).map_err(|e| e.to_string())?,
            last: AgentMessage {
                robot: common.robot,
                stamp: 0.0,
                position: [start.x, start.y],
                velocity: [0.0; 2],
                mission: None,
            },
        })
    }

    /// The consensus velocity toward the neighbours heard within range, with how many
    /// they were, their centroid and spread (m).
    fn consensus(&self, me: Vec2, t: f64, neighbours: &[AgentMessage]) -> (Vec2, usize, Vec2, f64) {
        let mut v = Vec2::zeros();
        let (mut n, mut sum, mut spread) = (0, me, 0.0f64);
        for m in neighbours.iter().filter(|m| m.robot != self.robot) {
            let d = m.position_at(t) - me;
            let dist = d.norm();
            if dist > self.params.range || dist < 1e-9 {
                continue;
            }
            v += d / dist * (dist - self.params.spacing) * self.params.gain;
            n += 1;
            sum += me + d;
            spread = spread.max(dist);
        }
        (v, n, sum / (n + 1) as f64, spread)
    }
}

impl Controller for Rendezvous {
    fn tick(&mut self, input: &AgentInput) -> Tick {
        let estimate = self.observer.update(input.time, input.camera);
        let me = estimate.position();
        let (velocity, heard, centroid, spread) = self.consensus(me, input.time, input.neighbours);
        let yaw_rate = -self.heading_gain * wrap_angle(estimate.psi);
        // The wheels as the base allows them; the observer predicts with what they give.
        let drive = self.base.drive(estimate.psi, velocity, yaw_rate);
        self.observer.set_command(drive.velocity, drive.yaw_rate);
        self.last = AgentMessage {
            robot: self.robot,
            stamp: input.time,
            position: [me.x, me.y],
            velocity: [drive.velocity.x, drive.velocity.y],
            mission: None,
        };
        Tick {
            command: Command::Wheels(drive),
            message: self.last,
            estimate,
            avoiding: false,
            status: None,
            values: LogValues::of(&[
                LogValue::Count(heard as u64),
                LogValue::Number(centroid.x),
                LogValue::Number(centroid.y),
                LogValue::Number(spread),
            ]),
        }
    }

    fn last_message(&self) -> AgentMessage {
        self.last
    }

    fn period(&self) -> f64 {
        self.period
    }

    fn columns(&self) -> &[&'static str] {
        &COLUMNS
    }
}

/// `kind = "rendezvous"`.
pub struct RendezvousKind;

impl ControllerKind for RendezvousKind {
    fn name(&self) -> &'static str {
        "rendezvous"
    }

    fn columns(&self) -> &'static [&'static str] {
        &COLUMNS
    }

    fn check(&self, params: &serde_json::Value) -> Result<(), ParamError> {
        read_params::<RendezvousParams>(params)?.check()
    }

    fn build(
        &self,
        common: &AgentConfig,
        params: &serde_json::Value,
        start: Pose2,
    ) -> Result<Box<dyn Controller>, String> {
        let p = read_params(params).map_err(|e| e.to_string())?;
        Ok(Box::new(Rendezvous::new(common, p, start)?))
    }
}

/// Makes the rendezvous law known to this program's scenes and robot configurations.
pub fn register() {
    omni_controllers::controller_kind::register(&RendezvousKind);
}
