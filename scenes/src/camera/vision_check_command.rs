//! The `omnitwin vision-check` command: one report per preset, printed as a table and
//! written as `vision_check.json` with an error map per preset.

use super::track_frames::tracker_inputs;
use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::degradation::Degradations;
use omni_twin::degradation_preset::PRESET_NAMES;
use omni_vision_check::{budget, check};
use std::path::Path;
use std::process::ExitCode;

/// What `vision-check` was asked.
#[derive(Debug, Clone)]
pub struct VisionCheckArgs<'a> {
    /// Calibration file, or the built-in lab camera.
    pub calib: Option<&'a Path>,
    /// Tracker settings file, or the defaults.
    pub config: Option<&'a Path>,
    /// Placements per preset.
    pub frames: usize,
    /// Preset names or TOML files, comma-separated, or `all`.
    pub degrade: &'a str,
    /// Seed of placements and degradations.
    pub seed: u64,
    /// Output folder.
    pub out: &'a Path,
}

fn fail(message: String) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(2)
}

/// Runs the check; exit 1 when a preset misses its budget, 2 on bad input.
pub fn vision_check(a: &VisionCheckArgs) -> ExitCode {
    if a.frames == 0 {
        return fail("--frames must be at least 1".into());
    }
    let (tracker_calib, config) = match tracker_inputs(a.calib, a.config) {
        Ok(x) => x,
        Err(e) => return fail(e),
    };
    let calib = match a.calib.map(CameraCalibration::load) {
        None => CameraCalibration::default_lab(),
        Some(Ok(c)) => c,
        Some(Err(e)) => return fail(e.to_string()),
    };
    let names: Vec<&str> = if a.degrade == "all" {
        PRESET_NAMES.to_vec()
    } else {
        a.degrade.split(',').map(str::trim).filter(|s| !s.is_empty()).collect()
    };
    let mut presets = Vec::new();
    for n in &names {
        match Degradations::named_or_file(n) {
            Ok(d) => presets.push((n.to_string(), d)),
            Err(e) => return fail(e.to_string()),
        }
    }
    if let Err(e) = std::fs::create_dir_all(a.out) {
        return fail(format!("{}: {e}", a.out.display()));
    }
    crate::outln!(
        "{:<10} {:>9} {:>22} {:>22} {:>8} {:>7} {:>5} {:>8} {:>8}  budget",
        "preset",
        "delivered",
        "position mm med/p95/max",
        "heading deg med/p95/max",
        "floor mm",
        "found",
        "fp",
        "obstacle",
        "fast px"
    );
    let mut reports = Vec::new();
    let mut missed_budget = false;
    for (name, d) in &presets {
        let r = match check(&calib, &tracker_calib, &config, name, d, a.frames, a.seed) {
            Ok(r) => r,
            Err(e) => return fail(format!("preset {name}: {e}")),
        };
        let verdict = match budget(name) {
            Some(b) if r.within(&b) => "ok".to_string(),
            Some(_) => {
                missed_budget = true;
                "MISSED".to_string()
            }
            None => "-".to_string(),
        };
        crate::outln!(
            "{:<10} {:>9} {:>22} {:>22} {:>8.2} {:>6.1}% {:>5} {:>7.1}% {:>8.3}  {verdict}",
            name,
            format!("{}/{}", r.delivered, r.frames),
            format!(
                "{:.2}/{:.2}/{:.2}",
                r.position_mm[0], r.position_mm[1], r.position_mm[2]
            ),
            format!(
                "{:.2}/{:.2}/{:.2}",
                r.heading_deg[0], r.heading_deg[1], r.heading_deg[2]
            ),
            r.floor_plane_median_mm,
            r.detection_rate * 100.0,
            r.false_positives,
            r.obstacle_rate * 100.0,
            r.fast_vs_reference_px,
        );
        let map = a.out.join(format!("error_map_{}.png", file_stem(name)));
        if let Err(e) = crate::output::error_map::draw(&map, &r, calib.image_size[0], calib.image_size[1]) {
            return fail(e.to_string());
        }
        reports.push(r);
    }
    let json = a.out.join("vision_check.json");
    let body = serde_json::to_string_pretty(&reports).expect("reports serialise");
    let written = omni_logs::files::write_atomically(&json, body.as_bytes());
    if let Err(e) = written {
        return fail(format!("{}: {e}", json.display()));
    }
    crate::outln!("wrote {} and error maps to {}", json.display(), a.out.display());
    if missed_budget {
        eprintln!("a preset missed its error budget");
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// A preset name, or a file's stem, safe as part of a file name.
fn file_stem(name: &str) -> String {
    let stem = Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    stem.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
