//! The `omnitwin` command line.

use crate::output::run_summary::print_report;
use clap::{Parser, Subcommand, ValueEnum};
use omni_runner::run::run_scene;
use omni_runner::runner::RunOptions;
use omni_scene::Scene;
use std::path::PathBuf;
use std::process::ExitCode;

/// omnitwin: a digital twin of a lab of cooperative omniwheel robots.
#[derive(Debug, Parser)]
#[command(name = "omnitwin", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene; write poses.csv, agents.csv, summary.json and trajectories.png.
    Run(RunArgs),
    /// Validate scene files without running them (exit code 2 on the first bad one), with
    /// the checks a run at their fidelity makes (the camera's view and the markers at
    /// full fidelity); print what they allow that is probably not meant.
    Check {
        /// Scene files.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Check as this fidelity runs them [default: each scene's own].
        #[arg(long, value_parser = crate::fidelity_arg::fidelity_parser())]
        fidelity: Option<omni_scene::Fidelity>,
    },
    /// Render what the overhead camera sees during a run: PNG frames and truth.jsonl.
    Render(crate::camera::render_command::RenderArgs),
    /// Render random placements through a degraded camera, track them, and print the error
    /// statistics against ground truth per preset; writes error maps and vision_check.json.
    VisionCheck {
        /// Camera calibration (JSON) [default: the built-in lab camera].
        #[arg(long)]
        calib: Option<PathBuf>,
        /// Tracker settings (JSON) [default: the built-in ranges].
        #[arg(long)]
        config: Option<PathBuf>,
        /// Placements per preset.
        #[arg(long, default_value_t = 300)]
        frames: usize,
        /// Presets or TOML files, comma-separated, or `all`.
        #[arg(long, default_value = "all")]
        degrade: String,
        /// Seed of the placements and the degradations.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output folder.
        #[arg(long, default_value = "runs/vision-check")]
        out: PathBuf,
    },
    /// Track robots and objects in frames (PNG) with the OpenCV tracker; one JSON line a frame.
    Track {
        /// Camera calibration (JSON) [default: the built-in lab camera].
        #[arg(long)]
        calib: Option<PathBuf>,
        /// Tracker settings (JSON) [default: the built-in ranges].
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output file (JSON lines).
        #[arg(long)]
        out: PathBuf,
        /// Frames (PNG).
        #[arg(required = true)]
        frames: Vec<PathBuf>,
    },
    /// Run a scene in kinematic and in dynamic fidelity and draw both in one figure.
    FidelityCompare {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output folder [default: runs/<scene name>-fidelities].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Replay lab logs (Robotino CSV or omnitwin agents.csv) through the twin, kinematically
    /// and by wheel odometry; write metrics.json, overlays.png, speed_ratio_polar.png and drive_response.png (the
    /// wheel speed the drive reaches against the commanded).
    Compare {
        /// Robot profile: a built-in name (robotino, ntnu-omni) or a profile TOML file.
        #[arg(long, default_value = "robotino")]
        profile: String,
        /// Calibrated parameters (from `omnitwin calibrate`) applied to the profile.
        #[arg(long)]
        params: Option<PathBuf>,
        /// The camera's `camera_params.json` (pixel size) [default: the Robotino study's].
        #[arg(long)]
        camera_params: Option<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// A training run (repeatable): the curve fit of these runs' end displacements in the
        /// commanded direction is judged on the logs beside the twin (`curve_fit` in
        /// metrics.json). Give it the runs the parameters were calibrated on.
        #[arg(long = "train", value_name = "LOG")]
        train: Vec<PathBuf>,
        /// Replay every run this many times more, each with the robot drawn from the
        /// profile's floor spreads (`floor.load_spread`, `floor.grip_spread`, `floor.turn_spread`, which
        /// `calibrate` fits): `coverage` in metrics.json is the share of lab end points
        /// inside the predicted 50 % and 90 % regions (0: the deterministic twin only).
        #[arg(long, default_value_t = 0, value_name = "N")]
        samples: usize,
        /// Log files.
        #[arg(required = true)]
        logs: Vec<PathBuf>,
    },
    /// Fit the twin's speed loop, traction and load distribution to lab logs; write the
    /// parameter file.
    Calibrate {
        /// Robot profile: a built-in name or a profile TOML file.
        #[arg(long, default_value = "robotino")]
        profile: String,
        /// Parameter file to write (JSON).
        #[arg(long)]
        out: PathBuf,
        /// The camera's `camera_params.json` (pixel size) [default: the Robotino study's].
        #[arg(long)]
        camera_params: Option<PathBuf>,
        /// Also fit K more times, each leaving out one fold (every K-th camera run), and judge the
        /// twin on the runs each fit did not see (`cross_validation` in the parameter
        /// file): how to choose between recipes without the held-out runs.
        #[arg(long, default_value_t = 0, value_name = "K")]
        cross_validate: usize,
        /// Also fit this floor term, which the shipped recipe leaves off (repeatable):
        /// `floor.slip_ratio` or `floor.roller_bias`; judge it with --cross-validate.
        #[arg(long = "fit-also", value_name = "FIELD")]
        fit_also: Vec<String>,
        /// Log files: motor identification logs fit the speed loop, camera runs traction.
        #[arg(required = true)]
        logs: Vec<PathBuf>,
    },
    /// Run a scene over a grid of field values and seeds; one row per run in results.csv,
    /// plus sweep.png. Resumable (finished runs are skipped) and shardable.
    Sweep(crate::sweep::sweep_command::SweepArgs),
    /// Grow a scene family in each fidelity until it falls below real time: wall time per
    /// simulated second on all cores and on one, peak memory, controller tick latency,
    /// physics step time, frames tracked; a table in stress.md, stress.csv, stress.json.
    Stress(crate::stress::stress_command::StressArgs),
    /// Run a scene again and again (new seeds) for many simulated hours in one process;
    /// check each run's logs and note memory after each (soak.csv, soak.json).
    Soak(crate::soak::soak_command::SoakArgs),
    /// Write each robot's configuration for `omnitwin-robot` (robot-1.json, ...): its
    /// controller as the twin builds it, its start, its ports.
    RobotConfig(crate::lab::robot_config_command::RobotConfigArgs),
    /// Be the lab's world for robot processes outside the twin: their bodies, the camera,
    /// the lab PC and the network, on the wall clock (full fidelity) or in lockstep on
    /// simulated time (`--lockstep`, dynamic or full).
    World(crate::lab::world_command::WorldArgs),
    /// Be the lab PC: track a camera, a video file or an image sequence (OpenCV's video
    /// input) and send each robot its pose at the camera's rate.
    Lab(crate::lab::lab_pc_command::LabArgs),
    /// Write run.mcap (Foxglove's schemas, for Foxglove and Rerun) for finished runs or
    /// sweeps from their CSV logs.
    Export(crate::output::mcap_export::ExportArgs),
    /// List the scene files in a folder with their descriptions.
    List {
        /// Folder to look in.
        #[arg(default_value = "scenes/thesis")]
        dir: PathBuf,
    },
}

pub use omni_scene::Fidelity;

/// Arguments of `omnitwin run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Fidelity level [default: the scene's `fidelity`, else kinematic].
    #[arg(long, value_parser = crate::fidelity_arg::fidelity_parser())]
    pub fidelity: Option<Fidelity>,
    /// Output folder [default: runs/<scene name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Simulated seconds, overriding the scene's `duration`.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Seed, overriding the scene's `seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Replace a field of the scene file before it is checked: a dotted path and a TOML
    /// value, e.g. `--set network.loss=0.1` or `--set robots.2.start=[1.0,0.5]`
    /// (repeatable; array elements count from 1).
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub set: Vec<String>,
    /// Inject a fault, as a `[[faults]]` entry written inline (repeatable), e.g.
    /// `--fault '{kind = "camera-blackout", start = 5.0, end = 6.0}'`.
    #[arg(long = "fault", value_name = "TABLE")]
    pub fault: Vec<String>,
    /// Skip trajectories.png.
    #[arg(long)]
    pub no_plot: bool,
    /// Skip run.mcap (the run for Foxglove and Rerun; at full fidelity with the camera's
    /// frames).
    #[arg(long)]
    pub no_mcap: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Draw the run: `offscreen` renders it with bevy into video.gif and last_frame.png
    /// (built with `--features render`; Mesa's software Vulkan does without a GPU).
    #[arg(long, value_enum, default_value_t = RenderMode::None)]
    pub render: RenderMode,
    /// Simulated milliseconds between video frames.
    #[arg(long, default_value_t = 100)]
    pub frame_ms: u64,
}

/// Logs larger than this (bytes) are announced before a run starts.
pub const LARGE_LOGS_BYTES: f64 = 1e9;

/// How a run is drawn besides its plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RenderMode {
    /// Headless: no renderer at all.
    None,
    /// bevy's renderer on an image target, written as a video.
    Offscreen,
    /// A window (needs a display).
    Window,
}

/// Parses the command line and runs it.
pub fn main() -> ExitCode {
    quiet_runtime_dir();
    let cli = Cli::parse();
    omni_logs::files::clean_up_on_signals();
    match cli.command {
        Command::Run(args) => run(args),
        Command::Check { scenes, fidelity } => check(&scenes, fidelity),
        Command::List { dir } => list(&dir),
        Command::Export(args) => crate::output::mcap_export::export_main(&args),
        Command::Sweep(args) => crate::sweep::sweep_command::sweep_main(args),
        Command::Stress(args) => crate::stress::stress_command::stress_main(args),
        Command::Soak(args) => crate::soak::soak_command::soak_main(args),
        Command::RobotConfig(args) => crate::lab::robot_config_command::robot_config_main(args),
        Command::World(args) => crate::lab::world_command::world_main(args),
        Command::Lab(args) => crate::lab::lab_pc_command::lab_main(args),
        Command::Track {
            calib,
            config,
            out,
            frames,
        } => crate::camera::track_frames::track(calib.as_deref(), config.as_deref(), &out, &frames),
        Command::Render(args) => crate::camera::render_command::render_main(&args),
        Command::VisionCheck {
            calib,
            config,
            frames,
            degrade,
            seed,
            out,
        } => crate::camera::vision_check_command::vision_check(&crate::camera::vision_check_command::VisionCheckArgs {
            calib: calib.as_deref(),
            config: config.as_deref(),
            frames,
            degrade: &degrade,
            seed,
            out: &out,
        }),
        Command::FidelityCompare { scene, out } => fidelity_compare(&scene, out),
        Command::Compare {
            profile,
            params,
            camera_params,
            out,
            train,
            samples,
            logs,
        } => crate::lab_log::compare_command::compare_main(
            &profile,
            params.as_deref(),
            camera_params.as_deref(),
            &out,
            &logs,
            &train,
            samples,
        ),
        Command::Calibrate {
            profile,
            out,
            camera_params,
            cross_validate,
            fit_also,
            logs,
        } => crate::lab_log::compare_command::calibrate_main(
            &profile,
            camera_params.as_deref(),
            &out,
            &logs,
            cross_validate,
            &fit_also,
        ),
    }
}

/// Mesa's Vulkan loader prints `error: XDG_RUNTIME_DIR is invalid or not set` twice when
/// the variable is missing (a CI job, a container, `sudo`), which reads as a failure but is
/// not one: the renderer needs no runtime folder off-screen. Give it a private one.
fn quiet_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    use std::os::unix::fs::{DirBuilderExt, MetadataExt};
    let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("omnitwin-runtime-{uid}"));
    // Created here or earlier; used only while it is a private folder of this user.
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    let private = std::fs::symlink_metadata(&dir).is_ok_and(|m| m.is_dir() && m.uid() == uid && m.mode() & 0o077 == 0);
    if private {
        // SAFETY: called first thing in `main`, before any thread exists.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    }
}

/// `omnitwin check`: each scene loaded and held to the checks of a run at `fidelity`.
fn check(scenes: &[PathBuf], fidelity: Option<omni_scene::Fidelity>) -> ExitCode {
    for s in scenes {
        let scene = match Scene::load(s) {
            Ok(scene) => scene,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        };
        let at = fidelity.unwrap_or(scene.fidelity);
        if let Some(why) = omni_scene::camera_view::cannot_run_at(&scene, at) {
            eprintln!("error: at {} fidelity: {why}", at.name());
            return ExitCode::from(2);
        }
        for w in omni_scene::scene_warnings::warnings(&scene) {
            eprintln!("warning: {w}");
        }
        crate::outln!(
            "{}: ok at {} fidelity ({} robots, {} s)",
            s.display(),
            at.name(),
            scene.robots.len(),
            scene.duration
        );
    }
    ExitCode::SUCCESS
}

fn list(dir: &std::path::Path) -> ExitCode {
    let Ok(entries) = std::fs::read_dir(dir) else {
        eprintln!("error: {}: cannot read the folder", dir.display());
        return ExitCode::from(2);
    };
    let mut files: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    for f in files {
        match Scene::load(&f) {
            Ok(s) => crate::outln!("{:<40} {}", f.display(), s.description),
            Err(e) => crate::outln!("{:<40} INVALID: {e}", f.display()),
        }
    }
    ExitCode::SUCCESS
}

fn fidelity_compare(path: &std::path::Path, out: Option<PathBuf>) -> ExitCode {
    let scene = match Scene::load(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let out = out.unwrap_or_else(|| PathBuf::from("runs").join(format!("{}-fidelities", scene.name)));
    let mut tracks = Vec::new();
    for f in [
        omni_runner::runner::Fidelity::Kinematic,
        omni_runner::runner::Fidelity::Dynamic,
    ] {
        let opts = RunOptions {
            fidelity: f,
            out_dir: out.join(f.name()),
            progress: true,
            plot: true,
            video: None,
            window: false,
            camera_images: false,
        };
        match run_scene(&scene, &opts) {
            Ok(r) => {
                print_report(&r.summary);
                tracks.push(r.tracks);
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    let figure = out.join("kinematic-vs-dynamic.png");
    if let Err(e) = crate::output::fidelity_plot::draw(&figure, &scene, &tracks[0], &tracks[1]) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    crate::outln!("wrote {} and both runs under {}", figure.display(), out.display());
    ExitCode::SUCCESS
}

fn run(args: RunArgs) -> ExitCode {
    let mut scene = match crate::scene_args::load_scene(&args.scene, &args.set, &args.fault, args.duration) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(s) = args.seed {
        scene.seed = s;
    }
    let video = match args.render {
        RenderMode::None => None,
        RenderMode::Offscreen => {
            if args.frame_ms == 0 {
                eprintln!("error: --frame-ms must be at least 1");
                return ExitCode::from(2);
            }
            Some(omni_runner::runner::VideoSettings {
                every: args.frame_ms as f64 / 1000.0,
                ..Default::default()
            })
        }
        RenderMode::Window => {
            #[cfg(feature = "window")]
            let problem = omni_runner::render::window::display_problem();
            #[cfg(not(feature = "window"))]
            let problem = Some(
                if std::env::var_os("DISPLAY")
                    .or_else(|| std::env::var_os("WAYLAND_DISPLAY"))
                    .is_none()
                {
                    "there is no display here (neither DISPLAY nor WAYLAND_DISPLAY is set)"
                } else {
                    "this omnitwin has no window support compiled in (build with `--features omni-scenes/window`)"
                }
                .to_string(),
            );
            if let Some(why) = problem {
                eprintln!("error: --render window: {why}; use --render offscreen to write the video instead");
                return ExitCode::from(2);
            }
            None
        }
    };
    let window = args.render == RenderMode::Window;
    let out_dir = args.out.unwrap_or_else(|| PathBuf::from("runs").join(&scene.name));
    let fidelity = args.fidelity.unwrap_or(scene.fidelity);
    // Full fidelity is a promise that the robots see only through the camera: a scene the
    // camera cannot serve is refused, not run quietly with ideal sensing.
    if let Some(why) = omni_scene::camera_view::cannot_run_at(&scene, fidelity) {
        let asked = if args.fidelity == Some(omni_scene::Fidelity::Full) {
            "--fidelity full: "
        } else {
            ""
        };
        eprintln!("error: {asked}{why}");
        return ExitCode::from(2);
    }
    for w in omni_scene::scene_warnings::warnings(&scene) {
        eprintln!("warning: {w}");
    }
    let bytes = scene.log_bytes();
    if bytes > LARGE_LOGS_BYTES {
        eprintln!(
            "warning: {} s of {} robots will write about {:.1} GB of logs into {} (a longer world.log_period or a shorter --duration writes less)",
            scene.duration,
            scene.robots.len(),
            bytes / 1e9,
            out_dir.display()
        );
    }
    let opts = RunOptions {
        fidelity,
        out_dir: out_dir.clone(),
        progress: !args.quiet,
        plot: !args.no_plot,
        video,
        window,
        camera_images: !args.no_mcap,
    };
    match run_scene(&scene, &opts) {
        Ok(mut report) => {
            use crate::output::mcap_export::{describe, write_after_run};
            let mut mcap_line = None;
            if !args.no_mcap {
                match write_after_run(&out_dir, &scene.as_run_at(fidelity), &report) {
                    Ok((written, seconds)) => {
                        let path = out_dir.join(omni_mcap::MCAP_FILE);
                        mcap_line = Some(describe(&path, &written, seconds));
                        report.files.push(path);
                    }
                    Err(e) => {
                        eprintln!("error: run.mcap: {e}");
                        return ExitCode::FAILURE;
                    }
                }
            }
            if !args.quiet {
                print_report(&report.summary);
                let names: Vec<String> = report
                    .files
                    .iter()
                    .filter_map(|f| f.file_name())
                    .map(|f| f.to_string_lossy().into_owned())
                    .collect();
                crate::outln!("wrote {}/{{{}}}", out_dir.display(), names.join(", "));
                for (video, seconds) in &report.encoded {
                    let bytes = video.metadata().map_or(0, |m| m.len());
                    crate::outln!(
                        "  {}: {:.2} MB, encoded in {seconds:.2} s",
                        video.file_name().unwrap_or_default().to_string_lossy(),
                        bytes as f64 / 1e6
                    );
                }
                if let Some(line) = mcap_line {
                    crate::outln!("  {line}");
                }
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
