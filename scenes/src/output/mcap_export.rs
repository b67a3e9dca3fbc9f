//! `run.mcap` for the viewers: written after `omnitwin run`, and by `omnitwin export` for
//! a finished run or every run of a sweep, its scene rebuilt from the run's summary.

use omni_mcap::{ExportError, MCAP_FILE, McapReport, write_run_mcap};
use omni_runner::runner::RunReport;
use omni_scene::{Fidelity, Scene, SceneOverride};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `omnitwin export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// Run folders (holding summary.json) or sweep folders (holding sweep.json, whose
    /// runs/*/ are exported).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// The scene file the runs ran [default: each summary's `file`, with its `overrides`].
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Replace a run.mcap already there (one written by the run holds the camera frames,
    /// which the CSV logs do not).
    #[arg(long)]
    pub force: bool,
}

/// `run.mcap` of the run `report` just wrote into `dir` from `scene` as run (the
/// fidelity's changes applied); returns what was written and the wall time it took (s).
pub fn write_after_run(dir: &Path, scene: &Scene, report: &RunReport) -> Result<(McapReport, f64), ExportError> {
    let began = Instant::now();
    let written = write_run_mcap(dir, scene, &report.camera_images)?;
    Ok((written, began.elapsed().as_secs_f64()))
}

/// The scene of the run in `dir` as it ran: the file (`scene`, else the summary's) with
/// the summary's overrides, seed and duration, and the changes of its fidelity.
pub fn scene_of_run(dir: &Path, scene: Option<&Path>) -> Result<Scene, ExportError> {
    let summary = omni_mcap::run_logs::read_summary(dir)?;
    let bad = |field: &'static str, why: String| ExportError::Summary {
        path: dir.join("summary.json"),
        field,
        why,
    };
    let file = match scene {
        Some(s) => s.to_path_buf(),
        None => PathBuf::from(summary["file"].as_str().unwrap_or_default()),
    };
    let overrides = match summary.get("overrides") {
        None => Vec::new(),
        Some(v) => v
            .as_array()
            .ok_or_else(|| bad("overrides", "not a list of `field=value` texts".into()))?
            .iter()
            .map(|o| {
                let text = o.as_str().unwrap_or_default();
                SceneOverride::parse(text).map_err(|e| bad("overrides", format!("`{text}`: {e}")))
            })
            .collect::<Result<Vec<_>, _>>()?,
    };
    let mut s = Scene::load_with(&file, &overrides).map_err(|e| {
        let fix = if scene.is_some() {
            String::new()
        } else {
            "; give the run's scene file with --scene".into()
        };
        bad("file", format!("{e}{fix}"))
    })?;
    s.seed = summary["seed"]
        .as_u64()
        .ok_or_else(|| bad("seed", "not a whole number".into()))?;
    let duration = summary["duration_s"].as_f64().unwrap_or(f64::NAN);
    s.set_duration(duration).map_err(|why| bad("duration_s", why))?;
    let fidelity = match summary["fidelity"].as_str() {
        Some("kinematic") => Fidelity::Kinematic,
        _ => Fidelity::Dynamic,
    };
    Ok(s.as_run_at(fidelity).into_owned())
}

/// The run folders that `dir` names: itself, or a sweep's runs that finished.
fn runs_in(dir: &Path) -> Result<Vec<PathBuf>, ExportError> {
    if dir.join("summary.json").is_file() || !dir.join("sweep.json").is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let runs = dir.join("runs");
    let entries = std::fs::read_dir(&runs).map_err(|source| ExportError::Read {
        path: runs.clone(),
        source,
    })?;
    let mut found: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.join("summary.json").is_file())
        .collect();
    found.sort();
    Ok(found)
}

/// Exports one run folder; `Ok(None)` when its run.mcap is kept.
fn export_run(dir: &Path, scene: Option<&Path>, force: bool) -> Result<Option<McapReport>, ExportError> {
    let target = dir.join(MCAP_FILE);
    // The summary is checked before anything else, so that a folder that is no run says so.
    omni_mcap::run_logs::read_summary(dir)?;
    if target.exists() && !force {
        return Ok(None);
    }
    let s = scene_of_run(dir, scene)?;
    write_run_mcap(dir, &s, &[]).map(Some)
}

/// `omnitwin export DIR...`.
pub fn export_main(args: &ExportArgs) -> ExitCode {
    let mut failed = false;
    for dir in &args.dirs {
        let runs = match runs_in(dir) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {e}");
                failed = true;
                continue;
            }
        };
        if runs.is_empty() {
            eprintln!(
                "error: {}: a sweep folder with no finished run under runs/",
                dir.display()
            );
            failed = true;
        }
        for run in runs {
            let began = Instant::now();
            match export_run(&run, args.scene.as_deref(), args.force) {
                Ok(Some(r)) => crate::outln!("{}", describe(&run.join(MCAP_FILE), &r, began.elapsed().as_secs_f64())),
                Ok(None) => crate::outln!(
                    "{}: kept (--force replaces it; the one a run wrote holds its camera frames)",
                    run.join(MCAP_FILE).display()
                ),
                Err(e) => {
                    eprintln!("error: {e}");
                    failed = true;
                }
            }
        }
    }
    if failed { ExitCode::FAILURE } else { ExitCode::SUCCESS }
}

/// One line on a written file: size, messages, topics and the time it took.
pub fn describe(path: &Path, r: &McapReport, seconds: f64) -> String {
    let messages: u64 = r.messages.iter().map(|m| m.1).sum();
    format!(
        "{}: {:.2} MB, {messages} messages on {} topics, written in {seconds:.2} s",
        path.display(),
        r.bytes as f64 / 1e6,
        r.messages.len()
    )
}
