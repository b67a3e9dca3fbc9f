//! `omnitwin render`: what the overhead camera sees during a run, as PNG frames with
//! their truth, and optionally as a video for `omnitwin lab --video`.

use omni_scene::Fidelity;
use omni_twin::camera_calibration::CameraCalibration;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `omnitwin render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Camera calibration (JSON, OpenCV conventions) [default: the scene's camera,
    /// `[camera] calibration`, else the built-in lab camera].
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of frames, evenly spaced over the run, the first at t = 0.
    #[arg(long, default_value_t = 10)]
    pub frames: usize,
    /// Simulated seconds of the run [default: the scene's].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Fidelity of the run that moves the robots.
    #[arg(long, value_parser = crate::fidelity_arg::fidelity_parser(), default_value_t = Fidelity::Kinematic)]
    pub fidelity: Fidelity,
    /// Camera degradations: a preset (clean, lab, dim, bright, warm, glare, defocus,
    /// motion, noisy, jpeg, dropped, latency) or a TOML file of `Degradations`.
    #[arg(long, default_value = "clean")]
    pub degrade: String,
    /// Also encode the frames into this video (Motion-JPEG AVI, OpenCV's encoder), at
    /// the frames' rate over the run: what `omnitwin lab --video` tracks.
    #[arg(long)]
    pub video: Option<PathBuf>,
}

/// Renders the run's frames (and the video); exit 2 for a bad scene or flag.
pub fn render_main(args: &RenderArgs) -> ExitCode {
    let io = crate::lab::video_io::registered();
    if args.video.is_some() && io.is_none() {
        return crate::lab::video_io::hand_over("omnitwin render --video");
    }
    let (out, frames, fidelity, video) = (&args.out, args.frames, args.fidelity, args.video.as_deref());
    let mut scene = match crate::scene_args::load_scene(&args.scene, &[], &[], args.duration) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // Regression: the built-in lab camera was used whatever the scene's [camera] said.
    let calib = match args.calib.as_deref().map(CameraCalibration::load) {
        None => scene.camera.calibration.clone(),
        Some(Ok(c)) => c,
        Some(Err(e)) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if frames == 0 {
        eprintln!("error: --frames must be at least 1");
        return ExitCode::from(2);
    }
    // Frames of robots the camera does not see are no frames of the run.
    scene.camera.calibration = calib.clone();
    if let Some(what) = omni_scene::camera_view::out_of_view(&scene) {
        eprintln!(
            "error: {}",
            omni_scene::camera_view::out_of_view_message(&scene, &what)
                .replace("or run it at --fidelity dynamic", "or give `--calib` one that does")
        );
        return ExitCode::from(2);
    }
    let degradations = match omni_twin::degradation::Degradations::named_or_file(&args.degrade) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: --degrade: {e}");
            return ExitCode::from(2);
        }
    };
    match omni_runner::frame_writer::render_run(&scene, fidelity, &calib, &degradations, frames, out) {
        Ok(files) => {
            crate::outln!(
                "wrote {} frames ({} dropped) and truth.jsonl to {}",
                files.len() - 1,
                frames + 1 - files.len(),
                out.display()
            );
            match video
                .zip(io)
                .map(|(v, io)| encode_frames(io, v, &files[..files.len() - 1], frames, scene.duration))
            {
                Some(Err(e)) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
                Some(Ok(rate)) => {
                    crate::outln!("wrote {} at {rate:.3} frames/s", video.unwrap_or(out).display());
                    ExitCode::SUCCESS
                }
                None => ExitCode::SUCCESS,
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Encodes the PNG `frames` of a render of `count` frames evenly spaced over `duration`
/// (s) into the video `path`; returns its rate (frames/s).
fn encode_frames(
    io: &dyn crate::lab::video_io::VideoIo,
    path: &std::path::Path,
    frames: &[PathBuf],
    count: usize,
    duration: f64,
) -> Result<f64, String> {
    let mut rgb = Vec::with_capacity(frames.len());
    let mut size = (0, 0);
    for f in frames {
        let img = image::open(f).map_err(|e| format!("{}: {e}", f.display()))?.to_rgb8();
        size = img.dimensions();
        rgb.push(img.into_raw());
    }
    let rate = if count > 1 && duration > 0.0 {
        (count - 1) as f64 / duration
    } else {
        1.0
    };
    io.write_video(path, &rgb, size.0, size.1, rate)?;
    Ok(rate)
}
