//! Scene files: the schema, loading with located errors, and the validated [`Scene`];
//! the fidelity a scene runs at; what the overhead camera sees of a scene; and the tracker
//! checked against rendered ground truth. Plain data: nothing here needs bevy.

pub mod camera_view;
pub mod error;
pub mod fault;
mod fault_table;
pub mod fidelity;
mod field_check;
pub mod marker_layout;
mod placement;
pub mod profile;
pub mod scene_family;
pub mod scene_override;
pub mod scene_warnings;
pub mod schema;
pub mod span_index;
mod validate;

pub use field_check::{MAX_COORDINATE, MAX_DURATION, number};
pub use validate::{MAX_NAME_LENGTH, MIN_PHYSICS_RATE, NAME_CHARACTERS, check_name};

pub use error::SceneError;
pub use fidelity::Fidelity;
pub use marker_layout::MarkerLayout;
pub use profile::RobotHardware;
pub use scene_override::SceneOverride;
pub use schema::Colour;

use omni_controllers::AgentConfig;
use omni_controllers::formation::{FormationGraph, FormationShape};
use omni_controllers::mission::MissionPlan;
use omni_controllers::{Pose2, Vec2};
use std::path::{Path, PathBuf};

/// A robot at the start of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotStart {
    /// Start pose.
    pub pose: Pose2,
    /// Centre marker colour.
    pub colour: Colour,
}

/// A static disc obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Centre (m).
    pub position: Vec2,
    /// Physical radius (m).
    pub radius: f64,
    /// Marker colour.
    pub colour: Colour,
}

/// A target location or object.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// Position (m).
    pub position: Vec2,
    /// Reached within this distance (m).
    pub tolerance: f64,
    /// Marker colour: the scene's, or the first no robot's marker uses; `None`: none is
    /// free (patterns take every colour), so the disc is drawn in [`TARGET_GREY`], which
    /// no marker is.
    pub colour: Option<Colour>,
}

/// The target disc's colour when every marker colour is a robot's (camera RGB).
pub const TARGET_GREY: [u8; 3] = [205, 205, 205];

/// Whether a robot wears `c` (as its centre, a pattern dot, or the heading marker every
/// robot has) when the robots' centres are `robots` under `markers`.
pub fn marker_colour(c: Colour, robots: &[Colour], markers: MarkerLayout) -> bool {
    robots.contains(&c)
        || c == Colour::Yellow
        || (markers == MarkerLayout::Pattern && marker_layout::PATTERN_DOT_COLOURS.contains(&c))
}

/// The first colour of the palette that no robot wears under `markers`, if one is free.
pub fn free_colour(robots: &[Colour], markers: MarkerLayout) -> Option<Colour> {
    Colour::ALL.into_iter().find(|&c| !marker_colour(c, robots, markers))
}

/// The formation as the scene defines it, with shape names.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneFormation {
    /// The graph.
    pub graph: FormationGraph,
    /// Named shapes, in file order.
    pub shapes: Vec<(String, FormationShape)>,
}

/// A validated scene, ready to run.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file it came from.
    pub file: PathBuf,
    /// The overrides applied to the file, in order, each as `field=value` with a TOML
    /// value ([`SceneOverride::setting`]), so that a run's summary can rebuild its scene.
    pub overrides: Vec<String>,
    /// How the camera tells the robots apart (`[robot] markers`).
    pub markers: MarkerLayout,
    /// Short name.
    pub name: String,
    /// What it reproduces.
    pub description: String,
    /// Simulated time (s).
    pub duration: f64,
    /// Seed.
    pub seed: u64,
    /// World step (s).
    pub step: f64,
    /// `poses.csv` row every this many steps.
    pub log_every: u64,
    /// Agents tick every this many steps.
    pub agent_every: u64,
    /// Plant speed saturation (m/s).
    pub speed_limit: f64,
    /// Robot hardware.
    pub profile: RobotHardware,
    /// Physics steps per world step (`dynamic` fidelity).
    pub physics_substeps: u64,
    /// Arena walls `[x_min, y_min, x_max, y_max]` (m), if any.
    pub arena: Option<[f64; 4]>,
    /// Robots, in order (robot 1 first).
    pub robots: Vec<RobotStart>,
    /// Obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Target.
    pub target: Option<Target>,
    /// One controller configuration per robot: what every law shares (the robot's base,
    /// period, observer, avoidance) and the thesis' own parameters.
    pub agents: Vec<AgentConfig>,
    /// The control law every robot runs, with its own parameters (checked).
    pub controller: omni_controllers::controller_kind::ControllerChoice,
    /// Formation, if any.
    pub formation: Option<SceneFormation>,
    /// The mission.
    pub mission: MissionPlan,
    /// `d_c` (m) for the `dynamic` fidelity, if the scene changes it.
    pub dynamic_collision_distance: Option<f64>,
    /// The fidelity the scene runs at unless told otherwise.
    pub fidelity: crate::Fidelity,
    /// The `full` fidelity's camera and tracker.
    pub camera: SceneCamera,
    /// The `full` fidelity's network.
    pub network: SceneNetwork,
    /// Faults injected during the run.
    pub faults: Vec<fault::Fault>,
}

/// The overhead camera and lab PC of the `full` fidelity.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneCamera {
    /// Frames per second (Hz), in (0, 120].
    pub rate: f64,
    /// Time of the first frame (s).
    pub phase: f64,
    /// The camera.
    pub calibration: omni_camera::CameraCalibration,
    /// What the camera does to frames (latency included).
    pub degradations: omni_twin_model::degradation::Degradations,
    /// Use the fast tracker instead of the reference pipeline.
    pub fast_tracker: bool,
}

/// The lab network of the `full` fidelity: camera poses and robot broadcasts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SceneNetwork {
    /// Delay of every packet (s), in [0, 2].
    pub delay: f64,
    /// Extra uniform delay in `[0, jitter]` (s), in [0, 1]; packets may overtake.
    pub jitter: f64,
    /// Loss probability per packet and receiver, in [0, 1).
    pub loss: f64,
}

/// The largest scene file read (bytes): a family of ten thousand robots is a few MB.
pub const MAX_SCENE_BYTES: u64 = 64 << 20;

impl Scene {
    /// Reads and validates a scene file (at most [`MAX_SCENE_BYTES`]).
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = omni_logs::files::read_capped(path, MAX_SCENE_BYTES).map_err(|source| SceneError::Read {
            file: path.into(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Reads a scene file, applies `overrides` (`--set`) to its fields, and validates it.
    pub fn load_with(path: &Path, overrides: &[SceneOverride]) -> Result<Self, SceneError> {
        if overrides.is_empty() {
            return Self::load(path);
        }
        let text = omni_logs::files::read_capped(path, MAX_SCENE_BYTES).map_err(|source| SceneError::Read {
            file: path.into(),
            source,
        })?;
        let changed = scene_override::apply_all(&text, overrides).map_err(|source| SceneError::Override {
            file: path.into(),
            source,
        })?;
        let mut scene = Self::parse(&changed, path).map_err(|e| match e {
            SceneError::Invalid { field, message, .. } => SceneError::Overridden {
                file: path.into(),
                sets: overrides.iter().map(ToString::to_string).collect::<Vec<_>>().join(" "),
                field,
                message,
            },
            other => other,
        })?;
        scene.overrides = overrides.iter().map(SceneOverride::setting).collect();
        Ok(scene)
    }

    /// Validates scene text; `file` names it in errors and anchors relative profile paths.
    pub fn parse(text: &str, file: &Path) -> Result<Self, SceneError> {
        validate::parse(text, file)
    }

    /// Removes every speed limit: plant, velocity command and wheel shaft speeds (for
    /// comparing with the thesis' unsaturated closed-form solutions).
    pub fn remove_speed_limits(&mut self) {
        self.speed_limit = f64::INFINITY;
        for a in &mut self.agents {
            a.speed_limit = f64::INFINITY;
            a.max_shaft_speed = f64::INFINITY;
        }
    }

    /// `d_o` (m), if robots avoid obstacles: the obstacle task's distance, or the group
    /// obstacle task's of a search-and-rescue mission. Read from the robots' controller
    /// configuration, the one owner of the distances.
    pub fn obstacle_distance(&self) -> Option<f64> {
        let agent = self.agents.first()?;
        agent.obstacle.map(|o| o.distance).or(match &agent.mission {
            MissionPlan::SearchRescue(p) => p.group_obstacle.map(|g| g.distance),
            _ => None,
        })
    }

    /// `d_c` (m), if robots avoid each other (at `dynamic` fidelity, after
    /// [`Scene::for_dynamic`], the `[dynamic]` one).
    pub fn collision_distance(&self) -> Option<f64> {
        self.agents.first()?.collision.map(|c| c.distance)
    }

    /// The scene as a run at `fidelity` runs it: itself at `kinematic`, with the
    /// `[dynamic]` changes ([`Scene::for_dynamic`]) at `dynamic` and `full`.
    pub fn as_run_at(&self, fidelity: Fidelity) -> std::borrow::Cow<'_, Scene> {
        if fidelity == Fidelity::Kinematic {
            std::borrow::Cow::Borrowed(self)
        } else {
            std::borrow::Cow::Owned(self.for_dynamic())
        }
    }

    /// The scene as run at `dynamic` fidelity: applies the `[dynamic]` changes.
    pub fn for_dynamic(&self) -> Scene {
        let mut s = self.clone();
        if let Some(d) = self.dynamic_collision_distance {
            for a in &mut s.agents {
                if let Some(c) = a.collision.as_mut() {
                    c.distance = d;
                }
            }
        }
        s
    }

    /// Replaces the run's length (`--duration`): a positive number of seconds, at most
    /// [`MAX_DURATION`], and a whole number of world steps, so that what is reported is
    /// what is simulated.
    pub fn set_duration(&mut self, seconds: f64) -> Result<(), String> {
        self.duration = duration_in_steps(seconds, self.step)?;
        Ok(())
    }

    /// Why the run at `fidelity` would ignore one of the scene's faults (the first), if it
    /// would: a fault that cannot act is refused rather than logged as if it had.
    pub fn inert_fault(&self, fidelity: crate::Fidelity) -> Option<String> {
        let (i, f) = self.faults.iter().enumerate().find(|(_, f)| f.acts_from() > fidelity)?;
        Some(format!(
            "{}: field `faults[{}]`: `{}` acts on what is only simulated at {} fidelity and up; this run is {}: run it at --fidelity {} or leave the fault out",
            self.file.display(),
            i + 1,
            f.name(),
            f.acts_from().name(),
            fidelity.name(),
            f.acts_from().name()
        ))
    }

    /// About how many bytes a run's `poses.csv` and `agents.csv` take (about 40 bytes a
    /// robot and log period, 250 a robot and controller tick), to warn before a long run
    /// fills a disk.
    pub fn log_bytes(&self) -> f64 {
        let steps = self.steps() as f64;
        let robots = self.robots.len() as f64;
        robots * steps * (40.0 / self.log_every.max(1) as f64 + 250.0 / self.agent_every.max(1) as f64)
    }

    /// Number of world steps in the run.
    pub fn steps(&self) -> u64 {
        (self.duration / self.step).round() as u64
    }

    /// The shape the formation ends in for this mission, if any.
    pub fn final_shape(&self) -> Option<&(String, FormationShape)> {
        let f = self.formation.as_ref()?;
        let idx = match &self.mission {
            MissionPlan::SearchRescue(p) => p.formations[2],
            _ => 0,
        };
        f.shapes.get(idx)
    }
}

/// `seconds` checked as a run's length with world step `step` (s); the error says why and
/// what to use instead.
pub fn duration_in_steps(seconds: f64, step: f64) -> Result<f64, String> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(format!(
            "must be a positive number of seconds, found {}",
            number(seconds)
        ));
    }
    if seconds > MAX_DURATION {
        return Err(format!(
            "{} s is longer than a simulated day ({MAX_DURATION} s): split it into runs (omnitwin soak, omnitwin sweep)",
            number(seconds)
        ));
    }
    let steps = seconds / step;
    let whole = steps.round();
    if whole < 1.0 || (steps - whole).abs() > 1e-6 * steps.max(1.0) {
        let below = (steps.floor().max(1.0) * step * 1e9).round() / 1e9;
        let above = (steps.ceil().max(1.0) * step * 1e9).round() / 1e9;
        return Err(format!(
            "{} s is not a whole number of world steps ({step} s): use {below} or {above}",
            number(seconds)
        ));
    }
    Ok(seconds)
}
