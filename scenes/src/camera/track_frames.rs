//! `omnitwin track`: the tracker over PNG frames, one JSON line per frame. A frame that
//! cannot be read or tracked gets a line with its `error`; the others still run.

use omni_vision::{Calibration, PixelFormat, Tracker, TrackerConfig};
use serde_json::json;
use std::io::Write;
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
        None => serde_json::from_str(include_str!("../../../twin/cameras/lab.json")).expect("built-in calibration"),
    };
    let config: TrackerConfig = match config {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            TrackerConfig::parse(&text, &p.display().to_string())?
        }
        None => TrackerConfig::default(),
    };
    Ok((calib, config))
}

/// Runs the tracker over `frames` and writes `out`.
pub fn track(calib: Option<&Path>, config: Option<&Path>, out: &Path, frames: &[PathBuf]) -> ExitCode {
    let (calib, config) = match tracker_inputs(calib, config) {
        Ok(x) => x,
        Err(e) => return fail(e),
    };
    let tracker = Tracker::new(calib, config);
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
            Ok(d) => json!({"frame": name, "robots": d.robots, "objects": d.objects}),
            Err(e) => {
                failed += 1;
                eprintln!("warning: {}: {e}", f.display());
                json!({"frame": name, "error": e, "robots": [], "objects": []})
            }
        };
        lines.push_str(&line.to_string());
        lines.push('\n');
    }
    let partial = out.with_extension("partial");
    let written = std::fs::File::create(&partial)
        .and_then(|mut w| w.write_all(lines.as_bytes()))
        .and_then(|_| std::fs::rename(&partial, out));
    if let Err(e) = written {
        return fail(format!("{}: {e}", out.display()));
    }
    println!(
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
