//! The headless bevy runner: one plugin per subsystem, a fixed step advanced by the runner.

pub mod agents;
pub mod approach;
pub mod camera_archive;
pub mod clock;
pub mod close_pairs;
pub mod dynamic_plant;
pub mod dynamic_world;
pub mod external_stats;
pub mod fault_injector;
pub mod ideal_sensing;
pub mod kinematic_plant;
pub mod lab_camera;
pub mod lab_network;
pub mod lab_tracker;
pub mod metrics;
pub mod neighbour_grid;
pub mod recorder;
pub mod robot;
pub mod run_scene;
pub mod tick_latency;

use crate::output::summary::*;
use crate::output::trajectory_plot::{self, PlotError};
use agents::{AgentsPlugin, Network, WorldKnowledge};
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use clock::{ClockPlugin, SimClock};
use dynamic_plant::{DynamicLogs, DynamicPlantPlugin, DynamicWorld};
use ideal_sensing::IdealSensingPlugin;
use kinematic_plant::{KinematicPlant, KinematicPlantPlugin};
use metrics::{MetricsPlugin, SafetyMetrics};
use omni_controllers::mission::{MissionPlan, MissionState};
use omni_controllers::{ControlledRobot, Vec2};
use omni_scene::Scene;
use omni_twin::TwinWorld;
use omni_twin::seed::SplitMix64;
use omni_twin::world::{ContactEvent, ContactPhase, Party};
use omni_twin::{KinematicBase, PlanarState};
use recorder::{Recorder, RecorderPlugin};
use robot::{BaseCommand, CameraInbox, Controller, RobotIndex, TrueState};
pub use run_scene::RunScene;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The output folder or a file in it could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The scene's controller configuration was refused.
    #[error("robot {robot}: {message}")]
    Agent {
        /// Robot (from 1).
        robot: usize,
        /// Why.
        message: String,
    },
    /// The figure could not be drawn.
    #[error("trajectories.png: {0}")]
    Plot(#[from] PlotError),
    /// Off-screen rendering is not available.
    #[error("off-screen rendering: {0}")]
    Render(String),
    /// The camera frames kept for `run.mcap` could not be encoded.
    #[error("camera frames for run.mcap: {0}")]
    CameraImages(String),
    /// A fault of the scene acts on a part this fidelity does not simulate.
    #[error("{0}")]
    InertFault(String),
    /// The lab camera's tracker cannot be set up for the scene (full fidelity).
    #[error("the lab tracker: {0}")]
    Tracker(String),
    /// Robots outside the twin cannot be served as asked (`omnitwin world`).
    #[error("{0}")]
    External(String),
}

/// How to run a scene.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Fidelity level.
    pub fidelity: Fidelity,
    /// Folder for the logs, summary and figure (created if missing).
    pub out_dir: PathBuf,
    /// Show a progress bar once the run has taken a second.
    pub progress: bool,
    /// Draw `trajectories.png`.
    pub plot: bool,
    /// Render the run off-screen into `video.gif` and `last_frame.png` (needs the
    /// `render` feature).
    pub video: Option<VideoSettings>,
    /// Show the run in a window as it runs, in real time (needs the `window` feature and a
    /// display); `last_frame.png` is the window's last frame.
    pub window: bool,
    /// Keep the camera frames that reach the lab PC (`full` fidelity) as JPEG in
    /// [`RunReport::camera_images`], for `run.mcap`.
    pub camera_images: bool,
}

/// What `--render offscreen` writes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VideoSettings {
    /// Frame size (px).
    pub size: [u32; 2],
    /// Simulated time between frames (s).
    pub every: f64,
}

impl Default for VideoSettings {
    fn default() -> Self {
        Self {
            size: [800, 640],
            every: 0.1,
        }
    }
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// The summary, as written to `summary.json`.
    pub summary: Summary,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Each robot's path at the log period, for figures.
    pub tracks: Vec<Vec<recorder::TrackPoint>>,
    /// Each video written and the wall time its encoding took (s), for the user and the
    /// docs' figures (not in `summary.json`, which a run's seed fixes).
    pub encoded: Vec<(PathBuf, f64)>,
    /// The camera frames the lab PC received, if [`RunOptions::camera_images`] asked.
    pub camera_images: Vec<camera_archive::CameraImage>,
}

pub use omni_scene::Fidelity;

/// The `kinematic` fidelity: ideal sensing and `x' = u` plants.
pub struct KinematicFidelityPlugin;

impl Plugin for KinematicFidelityPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((IdealSensingPlugin, KinematicPlantPlugin));
    }
}

/// The `dynamic` fidelity: ideal sensing and the rapier world.
pub struct DynamicFidelityPlugin;

impl Plugin for DynamicFidelityPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((IdealSensingPlugin, DynamicPlantPlugin));
    }
}

/// The `full` fidelity: the rapier world, seen only through the camera and the tracker,
/// with poses and broadcasts over the lab network. Reads the [`RunScene`] (camera,
/// network, what the camera sees); insert the [`lab_tracker::LabTracker`] with it.
pub struct FullFidelityPlugin;

impl Plugin for FullFidelityPlugin {
    fn build(&self, app: &mut App) {
        let scene = RunScene::of(app);
        app.add_plugins((
            lab_camera::LabCameraPlugin,
            camera_archive::CameraArchivePlugin,
            lab_tracker::LabTrackerPlugin,
            lab_network::LabNetworkPlugin,
            DynamicPlantPlugin,
        ))
        .insert_resource(lab_network::LabNetwork::new(
            scene.network,
            scene.robots.len(),
            scene.seed,
        ));
    }
}

/// Builds the headless app for `scene` at `fidelity`: clock, agents, plant, metrics and,
/// if given, the recorder. Call [`App::update`] to advance; [`run_scene`] does it for you.
pub fn build_app(scene: &Scene, fidelity: Fidelity, recorder: Option<Recorder>) -> Result<App, RunError> {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins);
    populate(app, scene, fidelity, recorder)
}

pub(crate) fn populate(
    mut app: App,
    scene: &Scene,
    fidelity: Fidelity,
    recorder: Option<Recorder>,
) -> Result<App, RunError> {
    install_plugins(&mut app, scene, fidelity, recorder)?;
    app.world_mut()
        .resource_mut::<Time<Virtual>>()
        .set_max_delta(Duration::from_secs(3600));
    let obstacles: Vec<Vec2> = scene.obstacles.iter().map(|o| o.position).collect();
    app.insert_resource(WorldKnowledge {
        obstacles: obstacles.clone(),
        target: None,
    });
    app.insert_resource(SafetyMetrics {
        obstacles,
        ..Default::default()
    });
    let messages = spawn_robots(&mut app, scene, fidelity)?;
    if fidelity == Fidelity::Full {
        let mut q = app.world_mut().query_filtered::<Entity, With<RobotIndex>>();
        let robots: Vec<Entity> = q.iter(app.world()).collect();
        for e in robots {
            app.world_mut().entity_mut(e).insert((
                lab_network::NeighbourInbox(messages.clone()),
                lab_network::PoseStamp::default(),
            ));
        }
    }
    let mut schedule = robot::ControlSchedule::default();
    let mut q = app.world_mut().query::<&Controller>();
    for c in q.iter(app.world()) {
        schedule.add(c.every, c.phase);
    }
    app.insert_resource(schedule);
    // Robots announce themselves before the first tick.
    let reach = q
        .iter(app.world())
        .map(|c| c.robot.controller().sensing_range())
        .fold(0.0, f64::max);
    app.insert_resource(Network {
        latest: messages,
        reach,
        ..Default::default()
    });
    app.finish();
    app.cleanup();
    Ok(app)
}

/// The scene as the [`RunScene`], the clock, agents, metrics and faults, the fidelity's
/// plant and sensing, and the recorder if given.
fn install_plugins(
    app: &mut App,
    scene: &Scene,
    fidelity: Fidelity,
    recorder: Option<Recorder>,
) -> Result<(), RunError> {
    app.insert_resource(RunScene(std::sync::Arc::new(scene.clone())));
    app.add_plugins((
        ClockPlugin {
            step: scene.step,
            steps: scene.steps(),
        },
        AgentsPlugin,
        MetricsPlugin,
        fault_injector::FaultPlugin,
    ));
    match fidelity {
        Fidelity::Kinematic => app.add_plugins(KinematicFidelityPlugin),
        Fidelity::Dynamic => app.add_plugins(DynamicFidelityPlugin),
        Fidelity::Full => {
            let tracker = lab_tracker::LabTracker::new(scene).map_err(RunError::Tracker)?;
            app.insert_resource(tracker).add_plugins(FullFidelityPlugin)
        }
    };
    if let Some(r) = recorder {
        app.insert_resource(r).add_plugins(RecorderPlugin);
    }
    Ok(())
}

/// Each robot with its unchanged controller at its start pose, and its body: a kinematic
/// plant, or (with physics) a chassis in the rapier world with its own servo curves.
/// Returns the robots' first broadcasts.
fn spawn_robots(
    app: &mut App,
    scene: &Scene,
    fidelity: Fidelity,
) -> Result<Vec<omni_controllers::AgentMessage>, RunError> {
    let mut dynamic = (fidelity != Fidelity::Kinematic).then(|| {
        let mut world = TwinWorld::new(scene.step / scene.physics_substeps as f64);
        for o in &scene.obstacles {
            world.add_obstacle(o.position.x, o.position.y, o.radius);
        }
        if let Some(a) = scene.arena {
            world.add_walls([a[0], a[1]], [a[2], a[3]]);
        }
        world
    });
    // Each servo's own curve, drawn once per robot from the seed (profile `variation`).
    let mut servo_spread = SplitMix64::new(scene.seed ^ 0x5E7_05E7);
    let variation = match &scene.profile.physical.actuator {
        omni_twin::profile::ActuatorParams::Servo(s) => s.variation,
        omni_twin::profile::ActuatorParams::DcMotor(_) => 0.0,
    };
    // Each robot's run on the floor, drawn likewise (profile `load_spread`, `grip_spread`, `turn_spread`).
    let mut floor_spread = SplitMix64::new(scene.seed ^ 0xF100_5EED);
    let mut messages = Vec::with_capacity(scene.robots.len());
    let mut controller_phase = SplitMix64::new(scene.seed ^ 0x0070_6861_7365);
    for (i, start) in scene.robots.iter().enumerate() {
        let agent = controlled_robot(scene, i).map_err(|message| RunError::Agent { robot: i + 1, message })?;
        messages.push(agent.controller().last_message());
        let p = start.pose;
        let mut robot = app.world_mut().spawn((
            RobotIndex(i),
            TrueState(PlanarState {
                x: p.x,
                y: p.y,
                psi: p.psi,
                ..Default::default()
            }),
            Controller {
                robot: agent,
                every: scene.agent_every,
                // At `full` fidelity each robot's clock has its own phase, as in the lab.
                phase: if fidelity == Fidelity::Full {
                    controller_phase.next_u64() % scene.agent_every
                } else {
                    0
                },
                last: None,
            },
            CameraInbox::default(),
            BaseCommand::default(),
        ));
        match dynamic.as_mut() {
            Some(world) => {
                let gains = std::array::from_fn(|_| 1.0 + variation * servo_spread.uniform(-1.0, 1.0));
                let physical = scene.profile.physical.drawn(&mut floor_spread);
                world.add_robot(&physical, p.x, p.y, p.psi, gains);
            }
            None => {
                robot.insert(KinematicPlant(KinematicBase::new(p.x, p.y, p.psi, scene.speed_limit)));
            }
        }
    }
    if let Some(world) = dynamic {
        app.insert_resource(DynamicWorld {
            world,
            substeps: scene.physics_substeps,
            speed_commanded: scene.profile.speed_commanded,
            floor_mu: scene.profile.physical.floor.mu,
            contacts: Vec::new(),
        });
    }
    Ok(messages)
}

/// Advances `app` until its clock has done its last (recording) pass, calling `progress`
/// with the fraction done after each update.
pub fn run_to_end(app: &mut App, mut progress: impl FnMut(f64)) {
    let chunk = 100u64;
    loop {
        let clock = *app.world().resource::<SimClock>();
        if clock.tick > clock.end {
            break;
        }
        let n = chunk.min(clock.end + 1 - clock.tick) as u32;
        app.insert_resource(TimeUpdateStrategy::FixedTimesteps(n));
        app.update();
        progress(clock.tick as f64 / (clock.end + 1) as f64);
    }
}

/// Advances `app` until its clock reaches `tick` (or its end).
pub fn run_until(app: &mut App, tick: u64) {
    loop {
        let clock = *app.world().resource::<SimClock>();
        if clock.tick >= tick.min(clock.end + 1) {
            break;
        }
        let n = (tick.min(clock.end + 1) - clock.tick).min(100) as u32;
        app.insert_resource(TimeUpdateStrategy::FixedTimesteps(n));
        app.update();
    }
}

/// Closes the logs of a finished run in `world` and writes its summary and plot; `videos`
/// are the video files the run wrote as it went and each video's encoding time (s).
pub(crate) fn finish_run(
    world: &mut World,
    scene: &Scene,
    opts: &RunOptions,
    wall: f64,
    videos: Option<crate::output::WrittenVideos>,
) -> Result<RunReport, RunError> {
    let dir = &opts.out_dir;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RunError::Io { path, source }
    };
    let mut files = Vec::new();
    let mut recorder = world.remove_resource::<Recorder>().expect("recorder installed");
    world.remove_resource::<agents::RecordAgents>();
    recorder.finish().map_err(io(dir))?;
    files.push(dir.join("poses.csv"));
    files.push(dir.join("agents.csv"));
    if let Some(mut logs) = world.remove_resource::<DynamicLogs>() {
        let open = world.resource::<DynamicWorld>().world.open_contacts();
        logs.finish(&open).map_err(io(dir))?;
        files.push(dir.join("contacts.csv"));
        files.push(dir.join("wheels.csv"));
    }
    if let Some(mut t) = world.get_resource_mut::<lab_tracker::LabTracker>() {
        t.finish().map_err(io(dir))?;
        files.push(dir.join("tracker.csv"));
    }
    let end = world.resource::<SimClock>().time();
    if let Some(mut f) = world.get_resource_mut::<fault_injector::FaultInjector>() {
        f.finish(end.min(scene.duration)).map_err(io(dir))?;
        files.push(dir.join("faults.csv"));
    }

    let camera_images = match world.remove_resource::<camera_archive::CameraArchive>() {
        Some(archive) => archive.finish().map_err(RunError::CameraImages)?,
        None => Vec::new(),
    };
    let summary = summarise(scene, opts.fidelity, world, wall);
    let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
    let summary_path = dir.join("summary.json");
    omni_logs::files::write_atomically(&summary_path, json.as_bytes()).map_err(io(&summary_path))?;
    files.push(summary_path);

    let encoded = match videos {
        Some(v) => {
            files.extend(v.files);
            v.encoded
        }
        None => Vec::new(),
    };
    if opts.plot {
        let path = dir.join("trajectories.png");
        trajectory_plot::draw(&path, scene, &recorder.tracks, &summary)?;
        files.push(path);
    }
    remove_stale_run_files(dir, &files).map_err(io(dir))?;
    Ok(RunReport {
        summary,
        files,
        tracks: std::mem::take(&mut recorder.tracks),
        encoded,
        camera_images,
    })
}

/// Every file a run may write into its folder. A run removes those of them it did not
/// write this time, so that a folder holds one run (a `--no-plot` kinematic run over a
/// dynamic one leaves no `wheels.csv` or `trajectories.png` of the older run); other
/// files in the folder are the user's and are left alone.
pub const RUN_FILES: [&str; 12] = [
    "poses.csv",
    "agents.csv",
    "contacts.csv",
    "wheels.csv",
    "tracker.csv",
    "faults.csv",
    "summary.json",
    "trajectories.png",
    "video.gif",
    "video.mp4",
    "last_frame.png",
    "run.mcap",
];

fn remove_stale_run_files(dir: &Path, written: &[PathBuf]) -> std::io::Result<()> {
    for name in RUN_FILES {
        let path = dir.join(name);
        if !written.contains(&path) {
            match std::fs::remove_file(&path) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
                _ => {}
            }
        }
    }
    Ok(())
}

/// The true states of all robots, in robot order.
pub fn true_states(world: &mut World) -> Vec<PlanarState> {
    let mut q = world.query::<(&RobotIndex, &TrueState)>();
    let mut rows: Vec<_> = q.iter(world).map(|(i, s)| (i.0, s.0)).collect();
    rows.sort_by_key(|r| r.0);
    rows.into_iter().map(|r| r.1).collect()
}

/// The true positions of all robots, in robot order.
pub fn true_positions(world: &mut World) -> Vec<Vec2> {
    let mut q = world.query::<(&RobotIndex, &TrueState)>();
    let mut rows: Vec<_> = q.iter(world).map(|(i, s)| (i.0, Vec2::new(s.0.x, s.0.y))).collect();
    rows.sort_by_key(|r| r.0);
    rows.into_iter().map(|r| r.1).collect()
}

fn summarise(scene: &Scene, fidelity: Fidelity, world: &mut World, wall: f64) -> Summary {
    let positions = true_positions(world);
    let metrics = world.resource::<SafetyMetrics>();
    let approach = |a: &metrics::Approach, safety: Option<f64>| ClosestApproach {
        distance_m: a.distance,
        time_s: a.time,
        between: [a.a + 1, a.b + 1],
        safety_distance_m: safety,
        margin_m: safety.map(|s| a.distance - s),
    };
    let min_robot_distance = metrics.robots.as_ref().map(|a| approach(a, scene.collision_distance()));
    let min_obstacle_distance = metrics
        .obstacle
        .as_ref()
        .map(|a| approach(a, scene.obstacle_distance()));

    let final_formation = scene
        .formation
        .as_ref()
        .zip(scene.final_shape())
        .map(|(f, (name, shape))| FormationOutcome {
            shape: name.clone(),
            error_m: shape.error(&f.graph, &positions),
            tail_mean_error_m: metrics.formation_tail.mean_m(),
            tail_max_error_m: metrics.formation_tail.max_m,
            tail_from_s: metrics.formation_tail.from_s,
        });
    let mut q = world.query::<(&RobotIndex, &Controller)>();
    let leader = q.iter(world).find(|(i, _)| i.0 == 0).map(|(_, c)| c);
    let external_leader = world
        .get_resource::<external_stats::ExternalReport>()
        .map(|r| r.1.clone())
        .filter(|h| !h.is_empty());
    let history = external_leader
        .or_else(|| {
            leader
                .and_then(|c| c.robot.controller().mission_history())
                .map(|h| h.to_vec())
        })
        .unwrap_or_else(|| vec![(MissionState::Run, 0.0)]);
    let mission_states = history
        .iter()
        .map(|(s, t)| StateEntry {
            state: s.name().to_string(),
            entered_s: *t,
        })
        .collect();

    let target = scene.target.as_ref().map(|t| {
        let (from, p) = match scene.mission {
            MissionPlan::SearchRescue(_) => (
                "formation centroid",
                positions.iter().sum::<Vec2>() / positions.len().max(1) as f64,
            ),
            _ => ("robot 1", positions[0]),
        };
        let d = (p - t.position).norm();
        TargetOutcome {
            position: [t.position.x, t.position.y],
            measured_from: from.to_string(),
            final_distance_m: d,
            tolerance_m: t.tolerance,
            reached: d <= t.tolerance,
        }
    });
    Summary {
        scene: scene.name.clone(),
        file: scene.file.display().to_string(),
        overrides: scene.overrides.clone(),
        fidelity: fidelity.name().into(),
        contacts: world
            .get_resource::<DynamicWorld>()
            .map(|d| contact_summary(&d.contacts)),
        tracker: world.get_resource::<lab_tracker::LabTracker>().map(|t| {
            let c = world.resource::<lab_camera::LabCamera>();
            t.stats(c.exposed, c.dropped)
        }),
        network: world.get_resource::<lab_network::LabNetwork>().map(|n| n.stats),
        external: world
            .get_resource::<external_stats::ExternalReport>()
            .map(|r| r.0.clone()),
        seed: scene.seed,
        duration_s: scene.duration,
        step_s: scene.step,
        robots: scene.robots.len(),
        min_robot_distance,
        min_obstacle_distance,
        final_formation,
        mission_states,
        target,
        performance: Performance {
            wall_time_s: wall,
            real_time_factor: scene.duration / wall.max(1e-9),
        },
    }
}

/// Two parties that part and touch again within this (s) touched once: the chassis
/// bounces for a few milliseconds against a wall or another robot.
pub const BOUNCE_S: f64 = 0.05;

/// The contacts that started a touch: a start within [`BOUNCE_S`] of the same pair's last
/// end is that touch going on.
fn touches(events: &[ContactEvent]) -> Vec<&ContactEvent> {
    let mut ended: std::collections::BTreeMap<(Party, Party), f64> = std::collections::BTreeMap::new();
    let mut out = Vec::new();
    for e in events {
        match e.phase {
            ContactPhase::Started if ended.get(&(e.a, e.b)).is_none_or(|&t| e.time - t > BOUNCE_S) => out.push(e),
            ContactPhase::Started => {}
            ContactPhase::Ended => {
                ended.insert((e.a, e.b), e.time);
            }
        }
    }
    out
}

/// Robot `i`'s controller, the law `scene` chooses, with its base.
pub fn controlled_robot(scene: &Scene, i: usize) -> Result<ControlledRobot, String> {
    let config = &scene.agents[i];
    let controller = scene.controller.build(config, scene.robots[i].pose)?;
    let base = omni_controllers::base_drive::BaseDrive::of(config).map_err(|e| e.to_string())?;
    Ok(ControlledRobot::new(i, controller, base))
}

/// Counts of touches (a bounce counted once), by kind, and the first one.
fn contact_summary(events: &[ContactEvent]) -> ContactSummary {
    let touches = touches(events);
    let started = || touches.iter().copied();
    let count = |f: fn(Party) -> bool| started().filter(|e| f(e.b)).count();
    ContactSummary {
        robot_robot: count(|p| matches!(p, Party::Robot(_))),
        robot_obstacle: count(|p| matches!(p, Party::Obstacle(_))),
        robot_wall: count(|p| matches!(p, Party::Wall)),
        first: started().next().map(|e| {
            format!(
                "{} touched {} at {:.3} s",
                dynamic_plant::party_name(e.a),
                dynamic_plant::party_name(e.b),
                e.time
            )
        }),
    }
}

#[cfg(test)]
pub(crate) mod plugin_test_app;

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: a 3 ms bounce was counted as two contacts.
    #[test]
    fn a_bounce_is_one_touch_and_a_second_touch_later_is_another() {
        let e = |time, phase, b| ContactEvent {
            time,
            phase,
            a: Party::Robot(0),
            b,
            peak_force_n: 1.0,
            impact_speed: 0.1,
        };
        use ContactPhase::{Ended, Started};
        let events = [
            e(1.000, Started, Party::Robot(1)),
            e(1.010, Ended, Party::Robot(1)),
            e(1.013, Started, Party::Robot(1)),
            e(1.020, Ended, Party::Robot(1)),
            e(1.015, Started, Party::Wall),
            e(3.000, Started, Party::Robot(1)),
        ];
        let s = contact_summary(&events);
        assert_eq!((s.robot_robot, s.robot_wall), (2, 1));
    }

    #[test]
    fn each_fidelity_installs_its_plant_its_sensing_and_one_shared_scene() {
        let scene = plugin_test_app::thesis_scene("4.7-four-robot-square-lab", &[]);
        for fidelity in [Fidelity::Kinematic, Fidelity::Dynamic, Fidelity::Full] {
            let mut app = build_app(&scene, fidelity, None).unwrap();
            let world = app.world_mut();
            let kinematic = world.query::<&KinematicPlant>().iter(world).count();
            let ideal = app.is_plugin_added::<IdealSensingPlugin>();
            let camera = app.is_plugin_added::<lab_camera::LabCameraPlugin>();
            let physics = app.world().contains_resource::<DynamicWorld>();
            let lab = [
                app.world().contains_resource::<lab_camera::LabCamera>(),
                app.world().contains_resource::<lab_tracker::LabTracker>(),
                app.world().contains_resource::<lab_network::LabNetwork>(),
            ];
            let (want_kinematic, want_physics, want_lab) = match fidelity {
                Fidelity::Kinematic => (4, false, false),
                Fidelity::Dynamic => (0, true, false),
                Fidelity::Full => (0, true, true),
            };
            assert_eq!(kinematic, want_kinematic, "{fidelity:?}");
            assert_eq!(physics, want_physics, "{fidelity:?}");
            assert_eq!((ideal, camera), (!want_lab, want_lab), "{fidelity:?}");
            assert_eq!(lab, [want_lab; 3], "{fidelity:?}");
            assert_eq!(*app.world().resource::<RunScene>().0, scene, "{fidelity:?}");
        }
    }
}
