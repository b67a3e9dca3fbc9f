//! `omnitwin lab`: the lab PC. Frames from a camera, a video file or an image sequence
//! through OpenCV's video input, the tracker (fast or reference) with the camera's
//! calibration, and each robot's pose sent over the lab protocol at the camera's rate.

use super::lab_ports::LabPorts;
use super::video::{SourceSpec, VideoSource};
use omni_logs::csv_writer::CsvWriter;
use omni_protocol::{CameraPose, InboxLimits, RunCommand};
use omni_runner::external::WorldSocket;
use omni_runner::runner::lab_tracker::LabTracker;
use omni_scene::Scene;
use omni_vision::tracker::PixelFormat;
use serde::Serialize;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Header of the lab PC's `tracker.csv`: one row per robot per frame tracked.
pub const LAB_TRACKER_HEADER: &str = "frame,exposed_at,sent_at,robot,x,y,psi";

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
}

/// What `omnitwin lab` reports at its end (`lab.json`, and printed).
#[derive(Clone, Debug, Default, Serialize)]
pub struct LabReport {
    /// Frames read.
    pub frames: u64,
    /// Frames the tracker refused.
    pub refused: u64,
    /// Poses sent, per robot (from 1).
    pub poses_sent: Vec<u64>,
    /// The frame rate used (Hz).
    pub rate_hz: f64,
    /// Mean wall time of tracking one frame (ms).
    pub track_ms_mean: f64,
}

/// Runs the lab PC; exit 2 for a bad scene, flag or source, 1 when it failed on the way.
pub fn lab_main(args: LabArgs) -> ExitCode {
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
    let robots = match args.ports.robots(n) {
        Ok(a) => a,
        Err(e) => return fail(e),
    };
    let mut tracker = match LabTracker::new(&scene) {
        Ok(t) => t,
        Err(e) => return fail(e),
    };
    let mut source = match VideoSource::open(&SourceSpec::parse(&args.video)) {
        Ok(s) => s,
        Err(e) => return fail(format!("--video {e}")),
    };
    let rate = match args
        .rate
        .or((source.declared_rate > 0.0).then_some(source.declared_rate))
    {
        Some(r) if r.is_finite() && r > 0.0 && r <= 1000.0 => r,
        Some(r) => return fail(format!("--rate {r}: give frames per second in (0, 1000]")),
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
    };
    let mut socket = match WorldSocket::bind(
        SocketAddr::new(args.ports.host, 0),
        robots,
        limits,
        Instant::now(),
        false,
    ) {
        Ok(s) => s,
        Err(e) => return fail(format!("{}: {e}", args.ports.host)),
    };
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        return fail(format!("{}: {e}", args.out.display()));
    }
    let pace = !(args.no_pace || source.live);
    match track_and_send(&mut source, &mut tracker, &mut socket, &args, rate, pace, n) {
        Ok(report) => {
            let json = serde_json::to_string_pretty(&report).expect("the report serialises");
            let path = args.out.join("lab.json");
            if let Err(e) = omni_logs::files::write_atomically(&path, json.as_bytes()) {
                eprintln!("error: {}: {e}", path.display());
                return ExitCode::FAILURE;
            }
            println!("{json}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Reads, tracks and sends until the source ends (or `args.frames`), each frame exposed at
/// its index over `rate` (a file) or when it was read (a camera).
fn track_and_send(
    source: &mut VideoSource,
    tracker: &mut LabTracker,
    socket: &mut WorldSocket,
    args: &LabArgs,
    rate: f64,
    pace: bool,
    robots: usize,
) -> Result<LabReport, String> {
    let path = args.out.join("tracker.csv");
    let named = |e: std::io::Error| format!("{}: {e}", path.display());
    let mut log = CsvWriter::create(&path, LAB_TRACKER_HEADER).map_err(named)?;
    let mut report = LabReport {
        poses_sent: vec![0; robots],
        rate_hz: rate,
        ..Default::default()
    };
    let started = Instant::now();
    let now = || started.elapsed().as_secs_f64();
    if args.start {
        (0..robots).for_each(|r| socket.send_run(r, RunCommand::Start, 0.0));
    }
    let mut tracking_s = 0.0;
    while args.frames.is_none_or(|max| report.frames < max) {
        let k = report.frames;
        let due = k as f64 / rate;
        if pace {
            std::thread::sleep(Duration::from_secs_f64(due).saturating_sub(started.elapsed()));
        }
        let live = source.live;
        let Some((bgr, w, h)) = source.next_frame()? else { break };
        let exposed_at = if live { now() } else { due };
        report.frames += 1;
        let began = Instant::now();
        let seen = tracker.poses(bgr, w, h, PixelFormat::Bgr8);
        tracking_s += began.elapsed().as_secs_f64();
        let Ok(seen) = seen else {
            report.refused += 1;
            continue;
        };
        for (i, pose) in seen.iter().enumerate() {
            let Some(p) = pose else { continue };
            let sent_at = now();
            socket.send_pose(CameraPose {
                robot: i as u16,
                frame: k.min(u32::MAX as u64) as u32,
                exposed_at,
                x: p.x,
                y: p.y,
                psi: p.psi,
                sent_at,
            });
            report.poses_sent[i] += 1;
            log_pose(&mut log, k, exposed_at, sent_at, i, p).map_err(named)?;
        }
    }
    if args.start {
        (0..robots).for_each(|r| socket.send_run(r, RunCommand::Stop, now()));
    }
    log.finish().map_err(named)?;
    report.track_ms_mean = 1000.0 * tracking_s / report.frames.max(1) as f64;
    Ok(report)
}

fn log_pose(
    log: &mut CsvWriter,
    frame: u64,
    exposed_at: f64,
    sent_at: f64,
    robot: usize,
    p: &omni_controllers::Pose2,
) -> std::io::Result<()> {
    log.u(frame);
    log.f(exposed_at);
    log.f(sent_at);
    log.u(robot as u64 + 1);
    log.f(p.x);
    log.f(p.y);
    log.f(p.psi);
    log.end()
}
