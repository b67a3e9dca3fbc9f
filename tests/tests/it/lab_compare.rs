//! Lab-log comparison end to end: vendored Robotino runs read, replayed three ways and
//! measured; and our own robot log, written by the closed-loop twin, compared against the
//! same twin and against one with a different floor.

use omni_runner::runner::Fidelity;
use omni_scenes::lab_log::compare_command::{compare, compare_run, load_profile};
use omni_scenes::lab_log::read_any;
use omni_tests::{repo_root, run_with, thesis_scene};

#[test]
fn robotino_runs_replay_three_ways() {
    let profile = load_profile("robotino").unwrap();
    for (file, direction) in [("exp144.csv", 0.0), ("exp156.csv", 60.0)] {
        let run = read_any(&repo_root().join("tests/data/robotino").join(file), 1).unwrap();
        assert!((run.direction_deg() - direction).abs() < 0.5, "{file}");
        assert!((run.speed() - 0.3).abs() < 1e-6);
        let (c, tracks) = compare_run(&run, &profile).unwrap();
        eprintln!("{c:?}");
        // What the README says of these runs: the robot covers 51-65 % of the commanded
        // distance; a kinematic replay covers all of it and misses by 40-50 % of it.
        assert!((0.5..0.7).contains(&c.lab_speed_ratio), "{}", c.lab_speed_ratio);
        assert!((c.kinematic_speed_ratio - 1.0).abs() < 0.01);
        assert!(c.kinematic_final_error_m > 0.3 * c.commanded_distance_m);
        // The twin's own speed loop and traction lose distance, so it beats the kinematic replay.
        assert!(c.twin_speed_ratio < 0.99, "{}", c.twin_speed_ratio);
        assert!(c.twin_final_error_m < c.kinematic_final_error_m);
        assert!(c.odometry_final_error_m.is_some() && c.twin_motor_speed_rmse.is_some());
        assert_eq!(tracks.twin.len(), tracks.kinematic.len());
        assert!(tracks.lab.len() > 50, "the camera's ~17 Hz poses");
    }
}

#[test]
fn own_log_compares_worse_against_a_different_floor() {
    let scene = thesis_scene("3.7-single-robot-obstacle-lab");
    let run = run_with(&scene.for_dynamic(), Fidelity::Dynamic, false);
    let log = read_any(&run.file("agents.csv"), 1).unwrap();
    assert!(log.samples.iter().all(|s| s.servo_commands.is_some()));
    let same = scene.profile.physical.clone();
    let mut slippery = same.clone();
    slippery.floor.mu *= 0.2;
    slippery.floor.roller_resistance *= 20.0;
    let a = compare(std::slice::from_ref(&log), &same, Vec::new());
    let b = compare(std::slice::from_ref(&log), &slippery, Vec::new());
    let (ea, eb) = (a.runs[0].twin_ate_m, b.runs[0].twin_ate_m);
    eprintln!("own log replayed: ATE {ea:.4} m on the same floor, {eb:.4} m on a slippery one");
    assert!(ea < 0.05, "the same twin replays its own log closely: {ea} m");
    assert!(eb > 2.0 * ea + 0.01, "a different floor shows: {eb} m against {ea} m");
    assert!(a.metrics["median_twin_ate_m"].as_f64().unwrap() == ea);
}

#[test]
fn bad_logs_fail_alone_and_say_where() {
    let dir = tempfile::tempdir().unwrap();
    let good = repo_root().join("tests/data/robotino/exp156.csv");
    let text = std::fs::read_to_string(&good).unwrap();
    let cut = dir.path().join("cut.csv");
    let cut_text = &text[..text.len() - 40];
    std::fs::write(&cut, cut_text).unwrap();
    let units = dir.path().join("units.csv");
    std::fs::write(&units, text.replacen("ms;m/s;", "s;m/s;", 1)).unwrap();
    let files = vec![good, cut.clone(), units.clone(), dir.path().join("missing.csv")];
    let (runs, failed) = omni_scenes::lab_log::compare_command::read_batch(&files, Default::default());
    assert_eq!(runs.len(), 1, "the good file still runs");
    assert_eq!(failed.len(), 3);
    let lines = cut_text.lines().count();
    assert!(
        failed[0]
            .error
            .starts_with(&format!("{}:{lines} column `", cut.display())),
        "{}",
        failed[0].error
    );
    assert!(failed[0].error.contains("cut short"), "{}", failed[0].error);
    assert!(
        failed[1].error.contains(":2 column `t`: unit is `s`, expected `ms`"),
        "{}",
        failed[1].error
    );
    assert!(failed[2].error.contains("cannot read"), "{}", failed[2].error);
}

/// The vendored runs' calibration, fitted once for the tests that read it (a fit is the
/// costliest thing these tests do).
fn vendored_fit() -> &'static omni_scenes::lab_log::calibration::CalibratedParams {
    use omni_scenes::lab_log::calibration::calibrate;
    static FIT: std::sync::OnceLock<omni_scenes::lab_log::calibration::CalibratedParams> = std::sync::OnceLock::new();
    FIT.get_or_init(|| calibrate(&vendored_runs(), &load_profile("robotino").unwrap(), &[]).unwrap())
}

/// The two Robotino runs vendored in `tests/data/robotino`.
fn vendored_runs() -> Vec<omni_scenes::lab_log::lab_run::LabRun> {
    ["exp144.csv", "exp156.csv"]
        .iter()
        .map(|f| read_any(&repo_root().join("tests/data/robotino").join(f), 1).unwrap())
        .collect()
}

#[test]
fn calibration_is_reproducible_physical_and_better_than_the_start() {
    use omni_scenes::lab_log::calibration::calibrate;
    let runs = vendored_runs();
    let profile = load_profile("robotino").unwrap();
    let a = vendored_fit();
    let b = calibrate(&runs, &profile, &[]).unwrap();
    assert_eq!(
        serde_json::to_string(a).unwrap(),
        serde_json::to_string(&b).unwrap(),
        "same inputs, same parameter file"
    );
    for s in &a.fit {
        assert!(s.final_cost < s.initial_cost, "{s:?}");
    }
    // The values are inside the profile's physical ranges, and the fitted twin replays the
    // runs closer than the profile's own values did.
    let mut fitted = profile.clone();
    a.apply(&mut fitted).unwrap();
    for run in &runs {
        let (before, _) = compare_run(run, &profile).unwrap();
        let (after, _) = compare_run(run, &fitted).unwrap();
        assert!(after.twin_final_error_m < before.twin_final_error_m, "{after:?}");
    }
    // A parameter file for another profile is refused with the fix.
    let mut other = load_profile("ntnu-omni").unwrap();
    assert!(a.apply(&mut other).unwrap_err().contains("use --profile robotino"));
}

/// The bug: values fitted with a modified profile file of the same name were applied to
/// the built-in profile without a word (the twin then missed its runs by three times).
#[test]
fn params_fitted_on_a_modified_profile_file_are_refused_on_the_built_in_one() {
    use omni_scenes::lab_log::calibration::unfitted_digest;
    let built_in = load_profile("robotino").unwrap();
    // What calibrate writes: the digest of the fields its values do not set.
    let mut old = vendored_fit().clone();
    let digest = old.profile_digest.take().expect("calibrate writes the digest");
    assert_eq!(digest, unfitted_digest(&built_in, &old.values).unwrap());
    // The same values as a fit with a profile file that sets `floor.slip_ratio` writes them.
    let mut modified = built_in.clone();
    modified.floor.slip_ratio = 1.0;
    let mut fit = old.clone();
    fit.profile_digest = Some(unfitted_digest(&modified, &old.values).unwrap());
    let mut p = built_in.clone();
    let err = fit.apply(&mut p).unwrap_err();
    assert!(err.contains("profile_digest") && err.contains("--profile"), "{err}");
    assert_eq!(p, built_in, "a refused file changes nothing");
    // On the profile it was fitted with, it applies; so does a file without the digest.
    let mut m = modified.clone();
    fit.apply(&mut m).unwrap();
    assert_eq!(m.floor.slip_ratio, 1.0);
    old.apply(&mut p).unwrap();
    let text = serde_json::to_string(&old).unwrap();
    assert!(!text.contains("profile_digest"), "an old file stays as it was written");
}

/// The bug: `scripts/coverage-scan` scales a parameter file's spreads, and every scale but
/// 1 was refused as fitted on another profile (the digest covered the fitted values too).
#[test]
fn a_parameter_file_with_its_values_edited_still_applies() {
    let built_in = load_profile("robotino").unwrap();
    let mut edited = vendored_fit().clone();
    assert!(edited.profile_digest.is_some());
    let mu = edited
        .values
        .iter_mut()
        .find(|(n, _)| n == "floor.mu")
        .expect("the fit sets floor.mu");
    mu.1 *= 1.01;
    let want = mu.1;
    let mut p = built_in.clone();
    edited.apply(&mut p).unwrap();
    assert_eq!(p.floor.mu, want);
}

#[test]
fn the_drive_dead_time_is_read_off_the_logs_and_calibrated_as_read() {
    use omni_scenes::lab_log::drive_delay::dead_time;
    let runs = vendored_runs();
    // Both are 30-degree runs: each starts two wheels from rest (the third stays still)
    // and the log ends before they stop, so four changes; answered 0.10-0.11 s later (the
    // 216 gray runs: 0.107 s over 546 changes).
    let d = dead_time(&runs).unwrap();
    assert_eq!(d.changes, 4, "{d:?}");
    assert!((0.08..0.13).contains(&d.seconds), "{d:?}");
    // calibrate takes it as read, not searched.
    let fitted = vendored_fit()
        .values
        .iter()
        .find(|(n, _)| n == "dc_motor.command_delay")
        .unwrap();
    assert_eq!(fitted.1, d.seconds);
}
