//! `omnitwin track`: the tracker over PNG frames, one JSON line per frame. A frame that
//! cannot be read or tracked gets a line with its `error`; the others still run.

use omni_vision::detections::object_kind;
use omni_vision::{Calibration, PixelFormat, Tracker, TrackerConfig};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn fail(message: String) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(2)
}

/// The tracker's calibration (or the built-in lab camera) and settings (or the defaults).
pub(crate) fn tracker_inputs(
    calib: Option<&Path>,
    config: Option<&Path>,
) -> Result<(Calibration, TrackerConfig), String> {
    let calib = match calib {
        Some(p) => Calibration::load(p).map_err(|e| e.to_string())?,
        None => Calibration::default_lab(),
    };
    let config: TrackerConfig = match config {
        Some(p) => TrackerConfig::load(p)?,
        None => TrackerConfig::default(),
    };
    Ok((calib, config))
}

/// The robot colours `omnitwin track` looks for without `--config`: every centre colour a
/// shipped scene gives its robots.
pub const TRACK_ROBOT_COLOURS: [&str; 5] = ["green", "magenta", "blue", "cyan", "red"];

/// Runs the tracker over `frames` and writes `out`.
pub fn track(calib: Option<&Path>, config: Option<&Path>, out: &Path, frames: &[PathBuf]) -> ExitCode {
    let mut inputs: Vec<&Path> = frames.iter().map(PathBuf::as_path).collect();
    inputs.extend(calib.into_iter().chain(config));
    if let Err(e) = omni_logs::files::refuse_output_over_inputs(out, "--out", &inputs) {
        return fail(e.to_string());
    }
    let given = config.is_some();
    let (calib, mut config) = match tracker_inputs(calib, config) {
        Ok(x) => x,
        Err(e) => return fail(e),
    };
    if !given {
        // Without settings, every robot colour the shipped scenes use (4.7 has a red robot);
        // a red disc without a heading marker is still reported as an object.
        config.robot_colours = TRACK_ROBOT_COLOURS.iter().map(|c| c.to_string()).collect();
    }
    let tracker = Tracker::new(calib, config);
    let mut unpaired = std::collections::BTreeMap::<String, usize>::new();
    let mut lines = String::new();
    let mut failed = 0;
    for f in frames {
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let result = image::open(f).map_err(|e| e.to_string()).and_then(|img| {
            let rgb = img.to_rgb8();
            tracker
                .track(rgb.as_raw(), rgb.width(), rgb.height(), PixelFormat::Rgb8)
                .map_err(|e| e.to_string())
        });
        let line = match result {
            Ok(d) => {
                for o in &d.objects {
                    if o.kind == object_kind::HEADING_WITHOUT_CENTRE || o.kind == object_kind::NO_HEADING_MARKER {
                        *unpaired.entry(o.kind.clone()).or_default() += 1;
                    }
                }
                json!({"frame": name, "robots": d.robots, "objects": d.objects})
            }
            Err(e) => {
                failed += 1;
                eprintln!("warning: {}: {e}", f.display());
                json!({"frame": name, "error": e, "robots": [], "objects": []})
            }
        };
        lines.push_str(&line.to_string());
        lines.push('\n');
    }
    let written = omni_logs::files::write_atomically(out, lines.as_bytes());
    if let Err(e) = written {
        return fail(format!("{}: {e}", out.display()));
    }
    for (kind, n) in &unpaired {
        let why = if kind == object_kind::NO_HEADING_MARKER {
            "blobs of a robot colour with no heading marker beside them: objects of that colour (an obstacle, a target), or robots whose heading marker was not seen; they are listed as objects"
        } else {
            "heading markers with no robot's centre beside them: a robot colour missing from `robot_colours`, or a centre marker cut off by the image edge"
        };
        eprintln!("warning: {n} in {} frames: {why}", frames.len());
    }
    crate::outln!(
        "tracked {} frames ({failed} could not be tracked) into {}",
        frames.len(),
        out.display()
    );
    if failed > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
