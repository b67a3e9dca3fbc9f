//! `omnitwin lab`: the lab PC. Frames from a camera, a video file or an image sequence
//! through OpenCV's video input, the tracker (fast or reference) with the camera's
//! calibration, and each robot's pose sent over the lab protocol at the camera's rate:
//! to the robots, or to the twin (`--world`) whose robots it then sees for.

use super::lab_key_arg::LabKeyArg;
use super::lab_pc::{LabPc, LabPcPlan};
use super::lab_ports::LabPorts;
use super::video_io::{SourceSpec, hand_over, registered};
use omni_protocol::{InboxLimits, Kind, LAB, Origin, SourceRule};
use omni_runner::external::{ReceiveOn, WorldSocket, scene_value_ranges};
use omni_runner::runner::lab_tracker::LabTracker;
use omni_scene::Scene;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// The slowest frame rate taken (Hz): a frame every 10 s.
pub const MIN_RATE: f64 = 0.1;

/// The fastest frame rate taken (Hz).
pub const MAX_RATE: f64 = 1000.0;

/// Which tracker the lab PC runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TrackerChoice {
    /// The scene's choice (`[camera] fast_tracker`).
    Scene,
    /// The fast tracker (one pass over the pixels, a colour table).
    Fast,
    /// The reference OpenCV pipeline.
    Reference,
}

/// Arguments of `omnitwin lab`.
#[derive(Debug, clap::Args)]
pub struct LabArgs {
    /// The scene file (TOML): its robots' colours and markers tell the tracker whom it sees.
    pub scene: PathBuf,
    /// Frames: a camera (`0`, `/dev/video0`), a video file, or an image sequence
    /// (`frames/frame_%05d.png`).
    #[arg(long)]
    pub video: String,
    /// Frames per second [default: what the source declares].
    #[arg(long)]
    pub rate: Option<f64>,
    /// Camera calibration (JSON) [default: the scene's camera].
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// The tracker.
    #[arg(long, value_enum, default_value_t = TrackerChoice::Scene)]
    pub tracker: TrackerChoice,
    /// The lab's addresses and run id (as `omnitwin robot-config` was given them).
    #[command(flatten)]
    pub ports: LabPorts,
    /// The lab's key.
    #[command(flatten)]
    pub key: LabKeyArg,
    /// Send the robots the run's start first and its stop at the end.
    #[arg(long)]
    pub start: bool,
    /// Track a file as fast as it goes instead of at its frame rate.
    #[arg(long)]
    pub no_pace: bool,
    /// Stop after this many frames.
    #[arg(long)]
    pub frames: Option<u64>,
    /// Folder for `tracker.csv` and `lab.json`.
    #[arg(long, default_value = "runs/lab")]
    pub out: PathBuf,
    /// The lab PC of `omnitwin world --camera outside`: listen on the port after the last
    /// robot's, take run time from the world's start, send every pose to the world, and
    /// end at its stop (its reset rewinds the source for the next start).
    #[arg(long, conflicts_with_all = ["start", "no_pace"])]
    pub world: bool,
    /// With `--world`: how long to wait for the world's start (s).
    #[arg(long, default_value_t = 30.0)]
    pub wait: f64,
}

/// Runs the lab PC; exit 2 for a bad scene, flag or source, 1 when it failed on the way.
pub fn lab_main(args: LabArgs) -> ExitCode {
    let Some(io) = registered() else {
        return hand_over("omnitwin lab");
    };
    let fail = |e: String| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    let mut scene = match Scene::load(&args.scene) {
        Ok(s) => s,
        Err(e) => return fail(e.to_string()),
    };
    if let Some(path) = &args.calib {
        match omni_twin::camera_calibration::CameraCalibration::load(path) {
            Ok(c) => scene.camera.calibration = c,
            Err(e) => return fail(e.to_string()),
        }
    }
    match args.tracker {
        TrackerChoice::Scene => {}
        TrackerChoice::Fast => scene.camera.fast_tracker = true,
        TrackerChoice::Reference => scene.camera.fast_tracker = false,
    }
    let n = scene.robots.len();
    // With the world, every pose goes to the twin, which passes it to the robot. Either
    // way the lab PC sends from its own port, where the robots (or the twin) expect it.
    let addresses = args.ports.lab_pc(n).and_then(|pc| {
        if args.world {
            Ok((pc, vec![args.ports.twin(); n]))
        } else {
            args.ports.robots(n).map(|r| (pc, r))
        }
    });
    let (listen, robots) = match addresses {
        Ok(a) => a,
        Err(e) => return fail(e),
    };
    if !(args.wait.is_finite() && args.wait > 0.0 && args.wait <= 86_400.0) {
        return fail(format!("--wait {}: give seconds in (0, 86400]", args.wait));
    }
    let tracker = match LabTracker::new(&scene) {
        Ok(t) => t,
        Err(e) => return fail(e),
    };
    let in_range = |r: f64| (MIN_RATE..=MAX_RATE).contains(&r);
    if let Some(r) = args.rate.filter(|&r| !in_range(r)) {
        return fail(format!(
            "--rate {}: give frames per second in [{MIN_RATE}, {MAX_RATE}]",
            omni_logs::number_text::short(r)
        ));
    }
    let key = match args.key.load() {
        Ok(k) => k,
        Err(e) => return fail(e),
    };
    let spec = SourceSpec::parse(&args.video);
    let mut source = match io.open(&spec) {
        Ok(s) => s,
        Err(e) => return fail(format!("--video {e}")),
    };
    let rate = match args
        .rate
        .or((source.declared_rate() > 0.0).then_some(source.declared_rate()))
    {
        Some(r) if in_range(r) => r,
        Some(r) => {
            return fail(format!(
                "--video {} declares {} frames per second, outside [{MIN_RATE}, {MAX_RATE}]; give --rate",
                args.video,
                omni_logs::number_text::short(r)
            ));
        }
        None => {
            return fail(format!(
                "--video {}: the source declares no frame rate; give --rate",
                args.video
            ));
        }
    };
    let limits = InboxLimits {
        run: args.ports.run_of(&scene),
        robots: n as u16,
        max_age_s: 5.0,
        max_ahead_s: 0.5,
        ranges: scene_value_ranges(&scene),
    };
    // Run control comes from the world only.
    let sources = vec![SourceRule {
        sender: LAB,
        kinds: vec![Kind::RunControl],
        from: vec![Origin::Socket(args.ports.twin())],
    }];
    let socket = match WorldSocket::bind(
        listen,
        robots,
        (limits, key, sources),
        Instant::now(),
        ReceiveOn::Thread {
            spare_first_core: false,
        },
    ) {
        Ok(s) => s,
        Err(e) => return fail(format!("{listen}: {e}")),
    };
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        return fail(format!("{}: {e}", args.out.display()));
    }
    let pace = !(args.no_pace || source.live());
    let plan = LabPcPlan {
        world: args.world,
        start: args.start,
        frames: args.frames,
        wait_s: args.wait,
        log: args.out.join("tracker.csv"),
    };
    match LabPc::new(tracker, socket, rate, pace, n).run((io, &mut source), &spec, &plan) {
        Ok(report) => {
            let json = serde_json::to_string_pretty(&report).expect("the report serialises");
            let path = args.out.join("lab.json");
            if let Err(e) = omni_logs::files::write_atomically(&path, json.as_bytes()) {
                eprintln!("error: {}: {e}", path.display());
                return ExitCode::FAILURE;
            }
            crate::outln!("{json}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
