//! The scene file as written by hand (TOML): every field, its unit and its default.

use serde::Deserialize;

/// A scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Short name, used for the default output folder.
    pub name: String,
    /// What the scene reproduces.
    #[serde(default)]
    pub description: String,
    /// Simulated time to run (s, > 0).
    pub duration: f64,
    /// Seed of every random source (none in kinematic mode yet).
    #[serde(default)]
    pub seed: u64,
    /// The world's clock and plant limits.
    pub world: WorldSpec,
    /// The robot hardware.
    #[serde(default)]
    pub robot: RobotSpec,
    /// The controller every robot runs.
    pub controller: ControllerSpec,
    /// Formation control, if the robots hold one.
    pub formation: Option<FormationSpec>,
    /// The mission; `hold` (none) if absent.
    pub mission: Option<MissionSpec>,
    /// The robots, numbered from 1 in order.
    pub robots: Vec<RobotStartSpec>,
    /// Static obstacles.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// A target location or object.
    pub target: Option<TargetSpec>,
    /// Changes for the `dynamic` and later fidelities, where robots have a body.
    pub dynamic: Option<DynamicSpec>,
    /// The fidelity `omnitwin run` uses unless `--fidelity` says otherwise.
    #[serde(default)]
    pub fidelity: crate::Fidelity,
    /// The overhead camera and lab PC tracker of the `full` fidelity.
    #[serde(default)]
    pub camera: CameraSpec,
    /// The lab network of the `full` fidelity.
    #[serde(default)]
    pub network: NetworkSpec,
    /// Faults injected during the run (`[[faults]]`), each from `start` to `end`: a
    /// `kind` and the fields that kind takes, read by [`crate::fault::FaultKind`].
    #[serde(default)]
    pub faults: Vec<toml::Table>,
}

/// `[camera]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSpec {
    /// Frames per second (Hz).
    pub rate: f64,
    /// Time of the first frame (s), in `[0, 1/rate)`.
    pub phase: f64,
    /// Calibration JSON, relative to the scene file [default: the built-in lab camera].
    pub calibration: Option<String>,
    /// Degradation preset or TOML file (relative to the scene file).
    pub degrade: String,
    /// `fast` (default) or `reference` (the thesis' OpenCV steps, same detections).
    pub tracker: TrackerSpec,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self {
            rate: 4.0,
            phase: 0.0,
            calibration: None,
            degrade: "lab".into(),
            // The fast tracker gives the reference pipeline's detections (tests hold it
            // to 0.1 px) at a tenth of the cost, so it is the loop's default.
            tracker: TrackerSpec::Fast,
        }
    }
}

/// `camera.tracker`.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum TrackerSpec {
    /// The reference pipeline.
    Reference,
    /// The fast tracker.
    Fast,
}

/// `[network]`.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct NetworkSpec {
    /// Delay of every packet (s).
    pub delay: f64,
    /// Extra delay drawn uniformly in `[0, jitter]` per packet (s); packets may overtake.
    pub jitter: f64,
    /// Probability that a packet is lost, per receiver.
    pub loss: f64,
}

/// `[dynamic]`: what a point-agent simulation needs changed once robots have a chassis.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicSpec {
    /// Replaces `controller.collision.distance` (m).
    pub collision_distance: Option<f64>,
}

/// `[world]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Fixed step of the world (s, > 0); agent periods must be multiples of it.
    pub step: f64,
    /// Travel speed saturation of the plant (m/s, > 0).
    pub speed_limit: f64,
    /// Period of `poses.csv` rows (s, multiple of `step`; default 0.01).
    #[serde(default = "default_log_period")]
    pub log_period: f64,
    /// Physics rate of the `dynamic` fidelity (Hz, >= 500, a whole number of steps per
    /// world step; default 1000).
    #[serde(default = "default_physics_rate")]
    pub physics_rate: f64,
    /// Arena walls `[x_min, y_min, x_max, y_max]` (m); none if absent.
    pub arena: Option<[f64; 4]>,
}

fn default_physics_rate() -> f64 {
    1000.0
}

fn default_log_period() -> f64 {
    0.01
}

/// `[robot]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// A built-in profile name (`ntnu-omni`) or a profile file relative to the scene.
    #[serde(default = "default_profile")]
    pub profile: String,
    /// Overrides the profile's shaft speed limit (rad/s).
    pub max_shaft_speed: Option<f64>,
    /// `colour` (one centre colour per robot, default) or `pattern` (marker patterns).
    #[serde(default)]
    pub markers: super::MarkerLayout,
}

impl Default for RobotSpec {
    fn default() -> Self {
        Self {
            profile: default_profile(),
            max_shaft_speed: None,
            markers: super::MarkerLayout::default(),
        }
    }
}

fn default_profile() -> String {
    "ntnu-omni".into()
}

/// `[controller]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Tick rate (Hz, > 0); its period must be a multiple of `world.step`.
    pub rate: f64,
    /// `k_p` of `r_d = -k_p psi` (1/s).
    pub heading_gain: f64,
    /// Observer gains.
    pub observer: ObserverSpec,
    /// Speed limit of the velocity command (m/s; default `world.speed_limit`).
    pub speed_limit: Option<f64>,
    /// Obstacle avoidance.
    pub obstacle: Option<AvoidanceSpec>,
    /// Collision avoidance.
    pub collision: Option<AvoidanceSpec>,
    /// How obstacle and collision avoidance act: `repel` (default) or `thesis`.
    #[serde(default)]
    pub avoidance: omni_controllers::agent_config::AvoidanceMode,
    /// The control law, by name (default `thesis`; `omni_controllers::controller_kind`).
    #[serde(default = "thesis")]
    pub kind: String,
    /// The law's own parameters (its table; the thesis' are the fields above).
    pub params: Option<toml::Value>,
    /// Own go-to task towards `[target]` (single-agent scenes).
    pub goto: Option<GotoSpec>,
}

fn thesis() -> String {
    "thesis".into()
}

/// Observer gains (1/s); `k / rate` must lie in (0, 1].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverSpec {
    /// Position gain (1/s).
    pub k_pos: f64,
    /// Heading gain (1/s).
    pub k_heading: f64,
}

/// An avoidance behaviour.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AvoidanceSpec {
    /// Safe distance `d_o` or `d_c` (m).
    pub distance: f64,
    /// Gain `lambda` (1/s).
    pub gain: f64,
    /// Sensing range as a multiple of `distance` (default 1.5, thesis 3.5.3).
    #[serde(default = "default_sensing_factor")]
    pub sensing_factor: f64,
}

fn default_sensing_factor() -> f64 {
    1.5
}

/// A saturated go-to.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GotoSpec {
    /// `Lambda_t` (1/s).
    pub gain: f64,
    /// Output saturation (m/s).
    pub speed_limit: f64,
}

/// Graph topology shorthands.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub enum Topology {
    /// `1-2, 2-3, ..., N-1`.
    Ring,
    /// Every pair.
    Complete,
}

/// Where the mission velocity enters the controller.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MissionVelocitySpec {
    /// `tau = u + v` is the lowest task (figure 5.6).
    InChain,
    /// `v` is added after the chain (figures 5.1, 6.3).
    #[default]
    AfterChain,
}

/// `[formation]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FormationSpec {
    /// Links `[tail, head]` (robots from 1): `z_k = x_head - x_tail`.
    pub links: Option<Vec<[usize; 2]>>,
    /// Instead of `links`: `ring` or `complete`.
    pub topology: Option<Topology>,
    /// `delta_k` per link (1/s; default 1).
    pub gains: Option<Vec<f64>>,
    /// Where `v(t)` enters (default `after-chain`).
    #[serde(default)]
    pub mission_velocity: MissionVelocitySpec,
    /// `false`: the leader ignores the formation feedback (`u_1 = 0`, thesis 6.2).
    #[serde(default = "yes")]
    pub leader_feedback: bool,
    /// The shapes; the mission picks one by name.
    pub shapes: Vec<ShapeSpec>,
}

fn yes() -> bool {
    true
}

/// `[[formation.shapes]]`: positions `x_f` or link offsets `z_d`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeSpec {
    /// Name used by the mission.
    pub name: String,
    /// `x_i^f` per robot (m).
    pub positions: Option<Vec<[f64; 2]>>,
    /// `z_k^d` per link (m); must be feasible (4.7).
    pub offsets: Option<Vec<[f64; 2]>>,
}

/// Mission kinds.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub enum MissionKind {
    /// No mission logic.
    Hold,
    /// Thesis 5.7: form up, then go to `[target]`.
    InitMove,
    /// Thesis chapter 6.
    SearchAndRescue,
}

/// `[mission]`; which fields are needed depends on `kind`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSpec {
    /// The mission.
    pub kind: MissionKind,
    /// `lambda_t` of `v(t)` (1/s).
    pub gain: Option<f64>,
    /// Saturation of `v(t)` (m/s).
    pub speed_limit: Option<f64>,
    /// Formation error (m) that completes a forming state.
    pub formation_tolerance: Option<f64>,
    /// Search and rescue: the search area (m).
    pub search_area: Option<[f64; 2]>,
    /// Search and rescue: where the sweep heads (m).
    pub search_end: Option<[f64; 2]>,
    /// Search and rescue: distance to the search area that counts as arrived (m).
    pub arrive_tolerance: Option<f64>,
    /// Search and rescue: distance to the target that counts as found (m).
    pub detection_radius: Option<f64>,
    /// Search and rescue: the group obstacle task around the barycentre (6.2).
    pub group_obstacle: Option<AvoidanceSpec>,
    /// Search and rescue: shape names for travel, search and enclose.
    pub formations: Option<[String; 3]>,
}

/// Colours of the lab's markers.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Colour {
    /// Blue.
    Blue,
    /// Red.
    Red,
    /// Green.
    Green,
    /// Cyan.
    Cyan,
    /// Yellow.
    Yellow,
    /// Magenta.
    Magenta,
}

impl Colour {
    /// Its colour on a screen or paper (8-bit RGB; yellow darkened to show on white), as
    /// the trajectory plot and the viewers draw it.
    pub fn screen_rgb(self) -> [u8; 3] {
        match self {
            Self::Blue => [31, 119, 180],
            Self::Red => [214, 39, 40],
            Self::Green => [44, 160, 44],
            Self::Cyan => [23, 170, 190],
            Self::Yellow => [190, 150, 0],
            Self::Magenta => [190, 40, 190],
        }
    }

    /// Every colour, in the order a free one is picked.
    pub const ALL: [Self; 6] = [
        Self::Blue,
        Self::Red,
        Self::Green,
        Self::Cyan,
        Self::Yellow,
        Self::Magenta,
    ];

    /// The name used in files and logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Blue => "blue",
            Self::Red => "red",
            Self::Green => "green",
            Self::Cyan => "cyan",
            Self::Yellow => "yellow",
            Self::Magenta => "magenta",
        }
    }

    /// How the marker paper looks to the camera (RGB): saturated, hue at the tracker's
    /// range centre (OpenCV H: red 0, yellow 30, green 60, cyan 90, blue 120, magenta 150).
    pub fn camera_rgb(self) -> [u8; 3] {
        match self {
            Self::Blue => [0, 0, 230],
            Self::Red => [230, 0, 0],
            Self::Green => [0, 210, 0],
            Self::Cyan => [0, 210, 210],
            Self::Yellow => [235, 235, 0],
            Self::Magenta => [220, 0, 220],
        }
    }
}

/// `[[robots]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotStartSpec {
    /// Start position (m).
    pub start: [f64; 2],
    /// Start yaw (rad; default 0).
    #[serde(default)]
    pub heading: f64,
    /// Centre marker colour.
    pub colour: Colour,
}

/// `[[obstacles]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Centre (m).
    pub position: [f64; 2],
    /// Physical radius (m, > 0).
    pub radius: f64,
    /// Marker colour (default red).
    #[serde(default = "red")]
    pub colour: Colour,
}

fn red() -> Colour {
    Colour::Red
}

/// `[target]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Position (m).
    pub position: [f64; 2],
    /// Distance (m) within which the target counts as reached (default 0.02).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Marker colour [default: the first colour no robot's marker uses, else a grey the
    /// tracker does not look for].
    pub colour: Option<Colour>,
}

fn default_tolerance() -> f64 {
    0.02
}
