//! Mission state machines: init -> move (thesis 5.7) and search and rescue (chapter 6).

use crate::geometry::Vec2;
use crate::leader::MissionVelocityGenerator;
use crate::nsb::AvoidanceParams;
use serde::{Deserialize, Serialize};

/// Every mission state the thesis uses; `Run` is the single state of a plain scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MissionState {
    /// No mission logic: formation or go-to only.
    Run,
    /// Reach the first formation; `v(t) = 0`.
    Init,
    /// Move as a group to the goal.
    Move,
    /// Spread into the search formation.
    InitSearch,
    /// Sweep until the leader finds the target.
    Search,
    /// Enclose the target.
    Enclose,
}

impl MissionState {
    /// Lower-case name used in logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Run => "run",
            Self::Init => "init",
            Self::Move => "move",
            Self::InitSearch => "init-search",
            Self::Search => "search",
            Self::Enclose => "enclose",
        }
    }
}

/// A state machine that remembers when it entered each state.
#[derive(Clone, Debug, PartialEq)]
pub struct StateMachine {
    state: MissionState,
    history: Vec<(MissionState, f64)>,
}

impl StateMachine {
    /// Starts in `initial` at time `t` (s).
    pub fn new(initial: MissionState, t: f64) -> Self {
        Self {
            state: initial,
            history: vec![(initial, t)],
        }
    }

    /// The current state.
    pub fn state(&self) -> MissionState {
        self.state
    }

    /// Moves to `to` at time `t` (s); staying in the same state records nothing.
    pub fn transition(&mut self, to: MissionState, t: f64) {
        if to != self.state {
            self.state = to;
            self.history.push((to, t));
        }
    }

    /// States with their entry times (s), in order.
    pub fn history(&self) -> &[(MissionState, f64)] {
        &self.history
    }
}

/// Go from `Init` (form up, `v = 0`) to `Move` (`v = Lambda_t (p_t - x_1)`, saturated) (5.6-5.7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InitMovePlan {
    /// The target of the leader (m); a tracked target seen by the robots overrides it.
    pub target: [f64; 2],
    /// `lambda_t` (1/s).
    pub gain: f64,
    /// Saturation of `v(t)` (m/s).
    pub speed_limit: f64,
    /// Formation error (m) below which `Init` is complete.
    pub formation_tolerance: f64,
}

/// The five-state search and rescue mission of chapter 6.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchRescuePlan {
    /// Where the search starts (m): reaching it ends `Move`.
    pub search_area: [f64; 2],
    /// Where the sweep heads (m) during `Search`.
    pub search_end: [f64; 2],
    /// The object to find (m).
    pub target: [f64; 2],
    /// `Lambda_t` of the leader's go-to (1/s).
    pub gain: f64,
    /// Saturation of `v(t)` (m/s).
    pub speed_limit: f64,
    /// Formation error (m) below which a formation counts as reached.
    pub formation_tolerance: f64,
    /// Distance (m) at which the leader has reached the search area.
    pub arrive_tolerance: f64,
    /// Distance (m) from the target at which the leader has found it.
    pub detection_radius: f64,
    /// Group obstacle avoidance around the barycentre (6.2).
    pub group_obstacle: Option<AvoidanceParams>,
    /// Formation indices for travel (states 1-2), search (3-4) and enclose (5).
    pub formations: [usize; 3],
}

/// A mission as configured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum MissionPlan {
    /// One state, no mission velocity.
    Hold,
    /// Thesis 5.7.
    InitMove(InitMovePlan),
    /// Thesis chapter 6.
    SearchRescue(SearchRescuePlan),
}

impl MissionPlan {
    /// The state a mission starts in.
    pub fn initial_state(&self) -> MissionState {
        match self {
            Self::Hold => MissionState::Run,
            Self::InitMove(_) | Self::SearchRescue(_) => MissionState::Init,
        }
    }

    /// The formation shape used in `state`.
    pub fn formation_for(&self, state: MissionState) -> usize {
        match (self, state) {
            (Self::SearchRescue(p), MissionState::Init | MissionState::Move) => p.formations[0],
            (Self::SearchRescue(p), MissionState::InitSearch | MissionState::Search) => p.formations[1],
            (Self::SearchRescue(p), MissionState::Enclose) => p.formations[2],
            _ => 0,
        }
    }
}

/// What the leader knows of the group at one tick.
#[derive(Clone, Copy, Debug)]
pub struct GroupView<'a> {
    /// Time (s).
    pub time: f64,
    /// The leader's position (m).
    pub leader: Vec2,
    /// Barycentre of the group (m).
    pub barycentre: Vec2,
    /// Distance from the barycentre to the farthest robot (m).
    pub farthest: f64,
    /// Formation error of the current shape (m), infinite if a robot is unheard.
    pub formation_error: f64,
    /// Obstacle centres (m).
    pub obstacles: &'a [Vec2],
    /// A tracked target, if the robots see one (m).
    pub target: Option<Vec2>,
}

/// What the mission asks of the group this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionCommand {
    /// Current state.
    pub state: MissionState,
    /// Formation in use.
    pub formation: usize,
    /// `v(t)` (m/s).
    pub velocity: Vec2,
    /// The leader's group obstacle task was active.
    pub group_obstacle_active: bool,
}

/// The leader's running mission.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionRunner {
    plan: MissionPlan,
    machine: StateMachine,
    /// Leader's offset from the centroid in each formation (m), for enclosing a target.
    leader_offsets: Vec<Vec2>,
}

impl MissionRunner {
    /// Starts `plan` at time `t0` (s); `leader_offsets[f]` is the leader's position in shape `f`
    /// relative to the shape's centroid.
    pub fn new(plan: MissionPlan, t0: f64, leader_offsets: Vec<Vec2>) -> Self {
        Self {
            machine: StateMachine::new(plan.initial_state(), t0),
            plan,
            leader_offsets,
        }
    }

    /// The state machine.
    pub fn machine(&self) -> &StateMachine {
        &self.machine
    }

    /// Advances the state machine and computes `v(t)`.
    pub fn step(&mut self, g: &GroupView) -> MissionCommand {
        use MissionState::*;
        let (state, v, active) = match self.plan {
            MissionPlan::Hold => (Run, Vec2::zeros(), false),
            MissionPlan::InitMove(p) => {
                if self.machine.state() == Init && g.formation_error < p.formation_tolerance {
                    self.machine.transition(Move, g.time);
                }
                let generator = MissionVelocityGenerator {
                    gain: p.gain,
                    speed_limit: p.speed_limit,
                    group_obstacle: None,
                };
                let target = g.target.unwrap_or(Vec2::from(p.target));
                match self.machine.state() {
                    Move => (
                        Move,
                        generator
                            .velocity(g.leader, target, g.barycentre, g.farthest, &[])
                            .velocity,
                        false,
                    ),
                    s => (s, Vec2::zeros(), false),
                }
            }
            MissionPlan::SearchRescue(p) => self.search_rescue(&p, g),
        };
        MissionCommand {
            state,
            formation: self.plan.formation_for(state),
            velocity: v,
            group_obstacle_active: active,
        }
    }

    fn search_rescue(&mut self, p: &SearchRescuePlan, g: &GroupView) -> (MissionState, Vec2, bool) {
        use MissionState::*;
        let area = Vec2::from(p.search_area);
        let target = g.target.unwrap_or(Vec2::from(p.target));
        match self.machine.state() {
            Init if g.formation_error < p.formation_tolerance => self.machine.transition(Move, g.time),
            Move if (g.leader - area).norm() < p.arrive_tolerance => self.machine.transition(InitSearch, g.time),
            InitSearch if g.formation_error < p.formation_tolerance => self.machine.transition(Search, g.time),
            Search if (g.leader - target).norm() < p.detection_radius => self.machine.transition(Enclose, g.time),
            _ => {}
        }
        let state = self.machine.state();
        let goal = match state {
            Init => return (state, Vec2::zeros(), false),
            Move | InitSearch => area,
            Search => Vec2::from(p.search_end),
            // Put the enclosing formation's centroid on the target.
            _ => target + self.leader_offsets.get(p.formations[2]).copied().unwrap_or_default(),
        };
        let generator = MissionVelocityGenerator {
            gain: p.gain,
            speed_limit: p.speed_limit,
            group_obstacle: p.group_obstacle,
        };
        let mv = generator.velocity(g.leader, goal, g.barycentre, g.farthest, g.obstacles);
        (state, mv.velocity, mv.group_obstacle_active)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(t: f64, leader: Vec2, err: f64) -> GroupView<'static> {
        GroupView {
            time: t,
            leader,
            barycentre: leader,
            farthest: 0.5,
            formation_error: err,
            obstacles: &[],
            target: None,
        }
    }

    #[test]
    fn init_move_waits_for_the_formation() {
        let plan = MissionPlan::InitMove(InitMovePlan {
            target: [10.0, 0.0],
            gain: 1.0,
            speed_limit: 1.0,
            formation_tolerance: 0.02,
        });
        let mut m = MissionRunner::new(plan, 0.0, vec![Vec2::zeros()]);
        let c = m.step(&view(0.0, Vec2::zeros(), 0.5));
        assert_eq!((c.state, c.velocity), (MissionState::Init, Vec2::zeros()));
        let c = m.step(&view(1.0, Vec2::zeros(), 0.01));
        assert_eq!(c.state, MissionState::Move);
        assert!(
            (c.velocity - Vec2::new(1.0, 0.0)).norm() < 1e-12,
            "saturated towards the target"
        );
        assert_eq!(
            m.machine().history(),
            &[(MissionState::Init, 0.0), (MissionState::Move, 1.0)]
        );
    }

    #[test]
    fn search_and_rescue_goes_through_five_states_in_order() {
        let plan = MissionPlan::SearchRescue(SearchRescuePlan {
            search_area: [15.0, 0.0],
            search_end: [25.0, 0.0],
            target: [18.0, 0.0],
            gain: 2.0,
            speed_limit: 0.7,
            formation_tolerance: 0.02,
            arrive_tolerance: 0.05,
            detection_radius: 0.1,
            group_obstacle: None,
            formations: [0, 1, 2],
        });
        let mut m = MissionRunner::new(plan, 0.0, vec![Vec2::zeros(), Vec2::zeros(), Vec2::new(-1.0, 0.0)]);
        m.step(&view(0.0, Vec2::zeros(), 0.01));
        m.step(&view(1.0, Vec2::new(15.0, 0.01), 0.5));
        m.step(&view(2.0, Vec2::new(15.0, 0.0), 0.01));
        let c = m.step(&view(3.0, Vec2::new(17.95, 0.0), 0.5));
        assert_eq!((c.state, c.formation), (MissionState::Enclose, 2));
        assert!(
            c.velocity.x < 0.0,
            "the leader backs off to centre the circle on the target"
        );
        let states: Vec<_> = m.machine().history().iter().map(|h| h.0).collect();
        use MissionState::*;
        assert_eq!(states, vec![Init, Move, InitSearch, Search, Enclose]);
    }
}
