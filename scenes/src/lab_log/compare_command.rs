//! `omnitwin compare` and `omnitwin calibrate`: batches of lab logs on both cores, with a
//! progress bar; a file that cannot be read is reported and the rest still run.

use super::calibration::{CalibratedParams, ExtraTerm, SETTLE_S, calibrate};
use super::cross_validation::{CrossValidation, cross_validate};
use super::lab_run::LabRun;
use super::log_error::LogError;
use super::motor_response::{MotorComparison, MotorSeries, compare_motors};
use super::robotino_log::CameraScale;
use omni_twin::profile::RobotProfile;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

pub use super::run_comparison::{ComparedTracks, RunComparison, compare_run};

/// One number of a comparison, where it has it.
type Column = fn(&RunComparison) -> Option<f64>;

/// A file of the batch that could not be used.
#[derive(Clone, Debug, Serialize)]
pub struct FailedRun {
    /// The file.
    pub file: String,
    /// Why.
    pub error: String,
}

/// Median of finite values; `None` when there are none.
pub fn median(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite());
    omni_logs::quantiles::median(&mut v)
}

impl FailedRun {
    /// `file` failed because of `error`.
    pub fn new(file: &Path, error: impl std::fmt::Display) -> Self {
        Self {
            file: file.display().to_string(),
            error: error.to_string(),
        }
    }
}

/// `f` over `items` on every core (rayon), results in input order, with a progress bar
/// saying `what`.
fn with_progress<T: Sync, R: Send>(items: &[T], what: &str, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let bar = indicatif::ProgressBar::new(items.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({elapsed}, ~{eta} left)")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    let out = items
        .par_iter()
        .map(|x| {
            let r = f(x);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    out
}

/// Reads every file on both cores (Robotino pixels at `scale`); unreadable ones come back
/// as failures.
pub fn read_batch(files: &[PathBuf], scale: CameraScale) -> (Vec<LabRun>, Vec<FailedRun>) {
    let read: Vec<Result<LabRun, LogError>> = with_progress(files, "reading", |f| super::read_any_with(f, 1, scale));
    let mut runs = Vec::new();
    let mut failed = Vec::new();
    for (f, r) in files.iter().zip(read) {
        match r {
            Ok(run) => runs.push(run),
            Err(e) => failed.push(FailedRun::new(f, e)),
        }
    }
    (runs, failed)
}

/// What `compare` found: per run and the medians.
pub struct Comparison {
    /// The `metrics.json` document.
    pub metrics: serde_json::Value,
    /// Runs compared.
    pub runs: Vec<RunComparison>,
    /// Their tracks, same order.
    pub tracks: Vec<ComparedTracks>,
    /// Motor logs compared, with motor 1's speeds over time.
    pub motors: Vec<(MotorComparison, MotorSeries)>,
    /// Every log's held commands and the settled speeds its wheels reached.
    pub drive: Vec<super::drive_response::DrivePoint>,
    /// Files that failed.
    pub failed: Vec<FailedRun>,
    /// The floor's figures per speed beside the curve fit (filled by [`compare_command`]).
    pub floor: Vec<super::floor_table::FloorRow>,
}

/// Compares `runs` with the twin of `profile`.
pub fn compare(runs: &[LabRun], profile: &RobotProfile, mut failed: Vec<FailedRun>) -> Comparison {
    // Logs without a camera but with motor speeds are motor identification runs.
    let (runs, motor_logs): (Vec<LabRun>, Vec<LabRun>) = runs
        .iter()
        .cloned()
        .partition(|r| r.first_pose().is_some() || r.samples.iter().all(|s| s.shaft_speeds.is_none()));
    let runs = &runs[..];
    let mut motors = Vec::new();
    for r in &motor_logs {
        match compare_motors(r, profile) {
            Ok(m) => motors.push(m),
            Err(error) => failed.push(FailedRun::new(&r.file, error)),
        }
    }
    let results = with_progress(runs, "replaying", |r| compare_run(r, profile));
    let mut done = Vec::new();
    let mut tracks = Vec::new();
    for (run, r) in runs.iter().zip(results) {
        match r {
            Ok((c, t)) => {
                done.push(c);
                tracks.push(t);
            }
            Err(error) => failed.push(FailedRun::new(&run.file, error)),
        }
    }
    let drive: Vec<_> = runs
        .iter()
        .chain(&motor_logs)
        .flat_map(|r| super::drive_response::settled_points(r, SETTLE_S))
        .collect();
    let mut doc = serde_json::Map::new();
    doc.insert("profile".into(), profile.name.clone().into());
    doc.insert(
        "drive_response".into(),
        serde_json::to_value(super::drive_response::fit(&drive)).expect("serialises"),
    );
    doc.insert(
        "drive_steps".into(),
        serde_json::to_value(super::drive_steps::fit_steps(&drive)).expect("serialises"),
    );
    doc.insert(
        "drive_dead_time".into(),
        serde_json::to_value(super::drive_delay::dead_time(runs.iter().chain(&motor_logs))).expect("serialises"),
    );
    doc.insert("runs".into(), serde_json::to_value(&done).expect("serialises"));
    doc.insert(
        "per_speed".into(),
        serde_json::to_value(super::speed_figures::speed_figures(&done)).expect("serialises"),
    );
    let column = |f: Column| median(done.iter().filter_map(f).collect());
    let medians: [(&str, Column); 9] = [
        ("twin_final_error_m", |r| Some(r.twin_final_error_m)),
        ("twin_ate_m", |r| Some(r.twin_ate_m)),
        ("kinematic_final_error_m", |r| Some(r.kinematic_final_error_m)),
        ("kinematic_ate_m", |r| Some(r.kinematic_ate_m)),
        ("odometry_final_error_m", |r| r.odometry_final_error_m),
        ("odometry_ate_m", |r| r.odometry_ate_m),
        ("twin_final_error_of_distance", |r| {
            Some(r.twin_final_error_m / r.distance_m)
        }),
        ("speed_ratio_difference", |r| {
            Some((r.twin_speed_ratio - r.lab_speed_ratio).abs())
        }),
        ("twin_motor_speed_rmse", |r| r.twin_motor_speed_rmse),
    ];
    for (name, f) in medians {
        doc.insert(format!("median_{name}"), column(f).into());
    }
    let within = done
        .iter()
        .filter(|r| (r.twin_speed_ratio - r.lab_speed_ratio).abs() <= 0.05)
        .count();
    doc.insert(
        "speed_ratio_within_0_05".into(),
        (within as f64 / done.len().max(1) as f64).into(),
    );
    let motor_rows: Vec<&MotorComparison> = motors.iter().map(|m| &m.0).collect();
    doc.insert(
        "motor_runs".into(),
        serde_json::to_value(&motor_rows).expect("serialises"),
    );
    doc.insert(
        "median_steady_motor_speed_rmse".into(),
        median(motor_rows.iter().map(|m| m.steady_motor_speed_rmse).collect()).into(),
    );
    doc.insert("failed".into(), serde_json::to_value(&failed).expect("serialises"));
    Comparison {
        metrics: serde_json::Value::Object(doc),
        runs: done,
        tracks,
        motors,
        drive,
        failed,
        floor: Vec::new(),
    }
}

/// `omnitwin compare`: writes `metrics.json` and the plots into `out`.
pub fn compare_command(
    profile: &RobotProfile,
    files: &[PathBuf],
    train: &[PathBuf],
    samples: usize,
    scale: CameraScale,
    out: &Path,
) -> Result<Comparison, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let (runs, failed) = read_batch(files, scale);
    let mut c = compare(&runs, profile, failed);
    let (mut fit, mut cov) = (Vec::new(), Vec::new());
    if samples > 0 {
        let tracked: Vec<&LabRun> = runs.iter().filter(|r| r.first_pose().is_some()).collect();
        let spreads: Vec<_> = with_progress(&tracked, "sampling", |r| {
            super::end_spread::run_spread(r, profile, samples)
        })
        .into_iter()
        .flatten()
        .collect();
        if let serde_json::Value::Object(doc) = &mut c.metrics {
            doc.insert("samples".into(), samples.into());
            cov = super::end_spread::coverage(&spreads);
            doc.insert("coverage".into(), serde_json::to_value(&cov).expect("serialises"));
            doc.insert(
                "run_spreads".into(),
                serde_json::to_value(&spreads).expect("serialises"),
            );
        }
    }
    if !train.is_empty() {
        // The curve fit of the training runs, judged on the same held-out runs as the twin.
        let (train_runs, train_failed) = read_batch(train, scale);
        let ends: Vec<_> = train_runs
            .iter()
            .filter_map(super::curve_fit_baseline::end_displacement)
            .collect();
        fit = super::curve_fit_baseline::error_shares(&ends, &runs, &c.runs);
        if let serde_json::Value::Object(doc) = &mut c.metrics {
            doc.insert("curve_fit_training_runs".into(), ends.len().into());
            doc.insert("curve_fit".into(), serde_json::to_value(&fit).expect("serialises"));
        }
        c.failed.extend(train_failed);
    }
    c.floor = super::floor_table::rows(&super::speed_figures::speed_figures(&c.runs), &fit, &cov);
    if let serde_json::Value::Object(doc) = &mut c.metrics {
        doc.insert(
            "floor_table".into(),
            serde_json::to_value(&c.floor).expect("serialises"),
        );
    }
    let path = out.join("metrics.json");
    let json = serde_json::to_string_pretty(&c.metrics).expect("serialises");
    omni_logs::files::write_atomically(&path, json.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
    if !c.runs.is_empty() {
        super::compare_plot::overlays(&out.join("overlays.png"), &c.runs, &c.tracks).map_err(|e| e.0)?;
        super::compare_plot::polar(&out.join("speed_ratio_polar.png"), &c.runs).map_err(|e| e.0)?;
    }
    if !c.drive.is_empty() {
        let line = super::drive_response::fit(&c.drive);
        super::drive_response::draw(&out.join("drive_response.png"), &c.drive, line.as_ref()).map_err(|e| e.0)?;
    }
    for (m, series) in &c.motors {
        let stem = Path::new(&m.file)
            .file_stem()
            .map_or("log".into(), |s| s.to_string_lossy().into_owned());
        let title = format!(
            "{stem}: motor 1, twin against the log; RMSE {:.1} rad/s, {:.1} rad/s steady",
            m.motor_speed_rmse, m.steady_motor_speed_rmse
        );
        super::motor_response::draw(&out.join(format!("motor_{stem}.png")), &title, series).map_err(|e| e.0)?;
    }
    Ok(c)
}

/// `omnitwin calibrate`: fits `profile` with the terms `also` added and writes the
/// parameter file.
pub fn calibrate_command(
    profile: &RobotProfile,
    files: &[PathBuf],
    folds: usize,
    also: &[ExtraTerm],
    scale: CameraScale,
    out: &Path,
) -> Result<(CalibratedParams, Option<CrossValidation>, Vec<FailedRun>), String> {
    let (runs, failed) = read_batch(files, scale);
    // A fit that cannot be made says why each unreadable file was left out, too.
    let params = calibrate(&runs, profile, also).map_err(|e| {
        failed
            .iter()
            .map(|f| format!("{}\nerror: ", f.error))
            .chain([e.to_string()])
            .collect::<String>()
    })?;
    let cv = (folds > 0)
        .then(|| cross_validate(&runs, profile, folds, also).map_err(|e| e.to_string()))
        .transpose()?;
    /// The file as the fit writes it, the cross-validation's figures after its fields.
    #[derive(Serialize)]
    struct WithFigures<'a> {
        #[serde(flatten)]
        params: &'a CalibratedParams,
        #[serde(skip_serializing_if = "Option::is_none")]
        cross_validation: Option<&'a CrossValidation>,
    }
    let json = serde_json::to_string_pretty(&WithFigures {
        params: &params,
        cross_validation: cv.as_ref(),
    })
    .expect("serialises");
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    omni_logs::files::write_atomically(out, json.as_bytes()).map_err(|e| format!("{}: {e}", out.display()))?;
    Ok((params, cv, failed))
}

/// A built-in profile by name, or a profile TOML file.
pub fn load_profile(name: &str) -> Result<RobotProfile, String> {
    if let Some(p) = RobotProfile::built_in(name) {
        return Ok(p);
    }
    let path = Path::new(name);
    if !path.exists() {
        return Err(format!(
            "--profile {name}: neither a built-in profile ({}) nor a file",
            RobotProfile::built_in_names().join(", ")
        ));
    }
    let text = omni_logs::files::read_capped(path, 1 << 20).map_err(|e| format!("{name}: {e}"))?;
    RobotProfile::parse(&text).map_err(|e| format!("{name}: {e}"))
}

/// The camera's pixel size from `--camera-params`, else the study's.
fn load_scale(camera: Option<&Path>) -> Result<CameraScale, String> {
    camera.map_or(Ok(CameraScale::default()), |f| {
        CameraScale::load(f).map_err(|e| e.to_string())
    })
}

/// Exit 1 when some files of the batch failed (the rest were written), else 0.
fn batch_exit(failed: &[FailedRun]) -> std::process::ExitCode {
    if failed.is_empty() {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::FAILURE
    }
}

fn report_failures(failed: &[FailedRun]) {
    for f in failed {
        eprintln!("error: {}", f.error);
    }
}

/// The files `omnitwin compare` writes into its folder (and `motor_<log>.png`).
pub const COMPARE_OUTPUTS: [&str; 4] = [
    "metrics.json",
    "overlays.png",
    "speed_ratio_polar.png",
    "drive_response.png",
];

/// `omnitwin compare` from the command line: exit 0, 1 when some files failed (the rest
/// are in metrics.json), 2 on bad arguments.
pub fn compare_main(
    profile: &str,
    params: Option<&Path>,
    camera: Option<&Path>,
    out: &Path,
    files: &[PathBuf],
    train: &[PathBuf],
    samples: usize,
) -> std::process::ExitCode {
    use std::process::ExitCode;
    if (1..super::end_spread::MIN_SAMPLES).contains(&samples) {
        eprintln!(
            "error: --samples {samples}: a region needs at least {} samples (0 replays the deterministic twin only)",
            super::end_spread::MIN_SAMPLES
        );
        return ExitCode::from(2);
    }
    // Every file compare writes, against every file it reads.
    let mut inputs: Vec<&Path> = files.iter().chain(train).map(PathBuf::as_path).collect();
    inputs.extend(params.into_iter().chain(camera));
    for name in COMPARE_OUTPUTS {
        if let Err(e) = omni_logs::files::refuse_output_over_inputs(&out.join(name), "--out", &inputs) {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    }
    let (mut p, scale) = match load_profile(profile).and_then(|p| Ok((p, load_scale(camera)?))) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(file) = params {
        let applied = CalibratedParams::load(file)
            .map_err(|e| e.to_string())
            .and_then(|c| c.apply(&mut p).map_err(|e| format!("{}: {e}", file.display())));
        if let Err(e) = applied {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    }
    if samples > 0 && p.floor.load_spread == 0.0 && p.floor.grip_spread == 0.0 && p.floor.turn_spread == 0.0 {
        eprintln!(
            "warning: --samples {samples}: the profile has no floor spread (floor.load_spread, floor.grip_spread, \
             floor.turn_spread are 0), \
             so every sample is the same robot; give --params from `omnitwin calibrate`, which fits them"
        );
    }
    match compare_command(&p, files, train, samples, scale, out) {
        Ok(c) => {
            report_failures(&c.failed);
            let m = &c.metrics;
            let show = |k: &str| m[k].as_f64().map_or("-".into(), |v| format!("{v:.4}"));
            crate::outln!(
                "{} runs compared ({} failed). Median final error: twin {} m, kinematic {} m, odometry {} m; \
                 median ATE: twin {} m, kinematic {} m",
                c.runs.len(),
                c.failed.len(),
                show("median_twin_final_error_m"),
                show("median_kinematic_final_error_m"),
                show("median_odometry_final_error_m"),
                show("median_twin_ate_m"),
                show("median_kinematic_ate_m"),
            );
            crate::outln!(
                "twin final error {} of the distance (median); speed ratio within 0.05 of the lab's in {:.0} % of runs",
                show("median_twin_final_error_of_distance"),
                m["speed_ratio_within_0_05"].as_f64().unwrap_or(0.0) * 100.0
            );
            for (m, _) in &c.motors {
                crate::outln!(
                    "{}: twin motor speeds {:.2} rad/s RMSE, {:.2} rad/s on steady samples",
                    m.file,
                    m.motor_speed_rmse,
                    m.steady_motor_speed_rmse
                );
            }
            // The floor's figures per speed: the twin's final error over distance beside the
            // curve fit of `--train` and the coverage of `--samples` draws.
            if !c.floor.is_empty() {
                crate::outln!("{}", super::floor_table::table(&c.floor).trim_end());
            }
            crate::outln!("wrote {}/metrics.json and its figures", out.display());
            batch_exit(&c.failed)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `omnitwin calibrate` from the command line.
pub fn calibrate_main(
    profile: &str,
    camera: Option<&Path>,
    out: &Path,
    files: &[PathBuf],
    folds: usize,
    also: &[String],
) -> std::process::ExitCode {
    use std::process::ExitCode;
    let also: Vec<ExtraTerm> = match also.iter().map(|n| ExtraTerm::parse(n)).collect() {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let mut inputs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    inputs.extend(camera);
    if let Err(e) = omni_logs::files::refuse_output_over_inputs(out, "--out", &inputs) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let (p, scale) = match load_profile(profile).and_then(|p| Ok((p, load_scale(camera)?))) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let started = std::time::Instant::now();
    match calibrate_command(&p, files, folds, &also, scale, out) {
        Ok((params, cv, failed)) => {
            report_failures(&failed);
            for s in &params.fit {
                crate::outln!(
                    "{}: {} runs, cost {:.5} -> {:.5} ({} evaluations)",
                    s.stage,
                    s.runs,
                    s.initial_cost,
                    s.final_cost,
                    s.evaluations
                );
            }
            for (name, v) in &params.values {
                crate::outln!("  {name} = {v:.6}");
            }
            for (name, v, lo, hi) in super::calibration::at_bounds(&params) {
                eprintln!(
                    "warning: `{name}` = {v:.6} ended at an end of its range [{lo}, {hi}]: the logs push it past what the fit allows, so it is not identified by them"
                );
            }
            if let Some(cv) = cv {
                crate::outln!(
                    "cross-validated ({} folds, {} runs each judged by the fit that left it out): final error {:.4} of the distance median, {:.4} p90; {:.0} % / {:.0} % inside the 50 % / 90 % regions of {} draws",
                    cv.folds,
                    cv.runs,
                    cv.final_error_median,
                    cv.final_error_p90,
                    100.0 * cv.inside_50,
                    100.0 * cv.inside_90,
                    super::cross_validation::SAMPLES
                );
                crate::outln!("{}", super::floor_table::table(&cv.per_speed).trim_end());
            }
            crate::outln!("wrote {} in {:.1} s", out.display(), started.elapsed().as_secs_f64());
            batch_exit(&failed)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
