//! The `omnitwin` binary as a user meets it: help, a run, and bad input.

use crate::binary::omnitwin;
use std::process::Command;

#[test]
fn every_subcommand_has_help() {
    for sub in [
        &[][..],
        &["run"],
        &["check"],
        &["list"],
        &["fidelity-compare"],
        &["render"],
        &["track"],
        &["vision-check"],
        &["compare"],
        &["calibrate"],
        &["sweep"],
        &["stress"],
        &["soak"],
        &["robot-config"],
        &["world"],
        &["lab"],
        &["export"],
    ] {
        let out = omnitwin().args(sub).arg("--help").output().unwrap();
        assert!(out.status.success(), "{sub:?} --help");
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(text.contains("Usage: omnitwin"), "{sub:?}: {text}");
    }
}

#[test]
fn run_writes_every_output_and_reports() {
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin()
        .args([
            "run",
            "scenes/thesis/5.3-two-agent-collision.toml",
            "--duration",
            "4",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("real time"), "{text}");
    assert!(text.contains("closest robots"), "{text}");
    for f in ["poses.csv", "agents.csv", "summary.json", "trajectories.png"] {
        assert!(dir.path().join(f).metadata().unwrap().len() > 0, "{f}");
    }
    let poses = std::fs::read_to_string(dir.path().join("poses.csv")).unwrap();
    assert_eq!(poses.lines().next(), Some("t,robot,x,y,psi"));
    // 4 s at 0.01 s, two robots, both ends included.
    assert_eq!(poses.lines().count(), 1 + 2 * 401);
    assert!(!dir.path().join("poses.csv.partial").exists());
}

#[test]
fn bad_scene_exits_2_with_a_located_message() {
    let out = omnitwin()
        .args(["run", "tests/bad_scenes/robot_inside_obstacle.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("robot_inside_obstacle.toml:15:1: field `robots[1].start`"),
        "{err}"
    );
}

#[test]
fn bad_duration_is_refused() {
    let out = omnitwin()
        .args([
            "run",
            "scenes/thesis/3.6-single-agent-obstacle.toml",
            "--duration",
            "-1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("--duration: must be a positive number")
    );
}

#[test]
fn unknown_fidelity_is_refused_by_clap() {
    let out = omnitwin()
        .args([
            "run",
            "scenes/thesis/3.6-single-agent-obstacle.toml",
            "--fidelity",
            "magic",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn list_shows_the_thesis_scenes() {
    let out = omnitwin().args(["list"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 10, "{text}");
    assert!(!text.contains("INVALID"), "{text}");
}

#[test]
fn dynamic_run_writes_contacts_and_wheels() {
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin()
        .args([
            "run",
            "scenes/thesis/5.4-two-robot-collision-lab.toml",
            "--fidelity",
            "dynamic",
            "--duration",
            "3",
            "--no-plot",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("dynamic fidelity") && text.contains("contacts: 0 robot-robot"),
        "{text}"
    );
    let contacts = std::fs::read_to_string(dir.path().join("contacts.csv")).unwrap();
    assert_eq!(contacts.lines().next(), Some("t,event,a,b,peak_force_n,impact_speed"));
    let wheels = std::fs::read_to_string(dir.path().join("wheels.csv")).unwrap();
    // 3 s at 0.01 s, both ends, two robots, three wheels.
    assert_eq!(wheels.lines().count(), 1 + 301 * 2 * 3);
}

#[test]
fn fidelity_compare_draws_both_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin()
        .args([
            "fidelity-compare",
            "scenes/thesis/5.3-two-agent-collision.toml",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.path().join("kinematic-vs-dynamic.png").metadata().unwrap().len() > 10_000);
    assert!(dir.path().join("dynamic/contacts.csv").exists() && dir.path().join("kinematic/poses.csv").exists());
}

#[test]
fn degraded_render_then_track_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    let out = omnitwin()
        .args([
            "render",
            "scenes/thesis/4.7-four-robot-square-lab.toml",
            "--frames",
            "12",
            "--degrade",
            "dropped",
        ])
        .arg("--out")
        .arg(&frames)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let truth = std::fs::read_to_string(frames.join("truth.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = truth.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 12, "one truth line per exposure");
    let dropped = lines.iter().filter(|l| l["dropped"] == true).count();
    assert!(dropped > 0 && dropped < 12, "20 % of 12 frames dropped, got {dropped}");
    let mut pngs: Vec<_> = std::fs::read_dir(&frames)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    pngs.sort();
    assert_eq!(pngs.len(), 12 - dropped);
    // The scene's red robot is an object to the default tracker; name it a robot colour.
    let config = dir.path().join("tracker.json");
    std::fs::write(&config, r#"{"robot_colours": ["green", "magenta", "blue", "red"]}"#).unwrap();
    let detections = dir.path().join("detections.jsonl");
    let out = omnitwin()
        .arg("track")
        .arg("--config")
        .arg(&config)
        .arg("--out")
        .arg(&detections)
        .args(&pngs)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&detections).unwrap();
    let first: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    let shown = lines.iter().find(|l| l["frame"] == first["frame"]).unwrap();
    assert!(shown["delivered_at"].is_number(), "{shown}");
    let robots = first["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 4, "{first}");
    for key in ["colour", "x", "y", "psi", "u", "v"] {
        assert!(robots[0].get(key).is_some(), "robot field {key}: {first}");
    }
    let t0 = &shown["robots"];
    let green = t0.as_array().unwrap().iter().find(|r| r["colour"] == "green").unwrap();
    let seen = robots.iter().find(|r| r["colour"] == "green").unwrap();
    let err = (seen["x"].as_f64().unwrap() - green["x"].as_f64().unwrap())
        .hypot(seen["y"].as_f64().unwrap() - green["y"].as_f64().unwrap());
    assert!(err < 0.004, "green robot tracked {err} m from the truth");
}

#[test]
fn vision_check_prints_the_table_and_writes_maps() {
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin()
        .args(["vision-check", "--frames", "20", "--degrade", "lab,noisy"])
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        stdout.contains("position mm med/p95/max") && stdout.contains("noisy"),
        "{stdout}"
    );
    for f in ["vision_check.json", "error_map_lab.png", "error_map_noisy.png"] {
        assert!(dir.path().join(f).metadata().unwrap().len() > 0, "{f}");
    }
    let reports: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("vision_check.json")).unwrap()).unwrap();
    assert_eq!(reports[0]["preset"], "lab");
    assert_eq!(reports[0]["detection_rate"], 1.0);
}

#[test]
fn bad_degradations_are_refused_with_the_field_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin()
        .args([
            "render",
            "scenes/thesis/4.7-four-robot-square-lab.toml",
            "--degrade",
            "foggy",
        ])
        .arg("--out")
        .arg(dir.path().join("f"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("foggy") && err.contains("lab") && err.contains("glare"),
        "{err}"
    );
    assert!(!dir.path().join("f").exists(), "nothing written on bad input");
    let file = dir.path().join("cam.toml");
    std::fs::write(&file, "noise_sigma = 3.0\njpeg_quality = 0\n").unwrap();
    let out = omnitwin()
        .args(["vision-check", "--frames", "2", "--degrade"])
        .arg(&file)
        .arg("--out")
        .arg(dir.path().join("v"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cam.toml") && err.contains("jpeg_quality") && err.contains("1..=100"),
        "{err}"
    );
}

#[test]
fn compare_and_calibrate_round_trip_on_vendored_robotino_runs() {
    let dir = tempfile::tempdir().unwrap();
    let logs = ["tests/data/robotino/exp144.csv", "tests/data/robotino/exp156.csv"];
    let params = dir.path().join("params.json");
    let out = omnitwin()
        .args(["calibrate", "--profile", "robotino", "--out"])
        .arg(&params)
        .args(logs)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let cmp = dir.path().join("cmp");
    let out = omnitwin()
        .args(["compare", "--profile", "robotino", "--params"])
        .arg(&params)
        .arg("--out")
        .arg(&cmp)
        .args(logs)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cmp.join("metrics.json")).unwrap()).unwrap();
    let runs = m["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for key in [
        "file",
        "distance_m",
        "twin_final_error_m",
        "twin_ate_m",
        "kinematic_final_error_m",
        "kinematic_ate_m",
        "odometry_final_error_m",
        "lab_speed_ratio",
        "twin_speed_ratio",
    ] {
        assert!(!runs[0][key].is_null(), "{key}");
    }
    assert!(m["median_twin_final_error_m"].as_f64().unwrap() < m["median_kinematic_final_error_m"].as_f64().unwrap());
    for f in ["overlays.png", "speed_ratio_polar.png", "drive_response.png"] {
        assert!(cmp.join(f).metadata().unwrap().len() > 1000, "{f}");
    }
    // Both runs hold each wheel at one speed of one size: no line through a single
    // command, said as null rather than made up.
    assert!(
        m.get("drive_response").is_some_and(|d| d.is_null()),
        "{}",
        m["drive_response"]
    );

    // The curve fit judged on its own training runs lands on them exactly; the twin
    // beside it does not.
    let fit = dir.path().join("fit");
    let out = omnitwin()
        .args(["compare", "--profile", "robotino", "--out"])
        .arg(&fit)
        .args(logs.iter().flat_map(|l| ["--train", l]))
        .args(logs)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fit.join("metrics.json")).unwrap()).unwrap();
    let pooled = &m["curve_fit"][0];
    assert_eq!(
        (pooled["runs"].as_u64(), pooled["speed_mps"].is_null()),
        (Some(2), true),
        "{pooled}"
    );
    assert_eq!(pooled["curve_fit_median"].as_f64(), Some(0.0), "{pooled}");
    assert!(pooled["twin_median"].as_f64().unwrap() > 0.01, "{pooled}");
    let speeds = m["per_speed"].as_array().unwrap();
    assert_eq!(
        speeds.len(),
        2,
        "pooled, then the one speed both runs have (0.3 m/s): {speeds:?}"
    );
    assert_eq!(speeds[0]["runs"], 2);
    assert!(
        speeds[0]["heading_drift_correlation"].is_null(),
        "two runs give no correlation"
    );
    // The floor's table: the one speed, then all runs, the twin worse than a fit judged on
    // its own training runs (which it meets exactly).
    let printed = String::from_utf8_lossy(&out.stdout);
    let table: Vec<&str> = printed
        .lines()
        .skip_while(|l| !l.starts_with("speed "))
        .take(3)
        .collect();
    assert!(table.len() == 3 && table[0].ends_with("twin vs fit"), "{printed}");
    assert!(
        table[1].starts_with("0.30 m/s") && table[1].ends_with("worse"),
        "{printed}"
    );
    assert!(table[2].starts_with("all") && table[2].contains("0.0 %"), "{printed}");
    assert_eq!(
        m["floor_table"].as_array().map(Vec::len),
        Some(2),
        "{}",
        m["floor_table"]
    );

    // Bad parameter and camera files: exit 2, naming the file and the fix.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"pixel_resolution_x\": -1, \"pixel_resolution_y\": 1}").unwrap();
    for (flag, why) in [
        ("--camera-params", "field `pixel_resolution_x`: -1 is not a pixel size"),
        ("--params", "write it with `omnitwin calibrate`"),
    ] {
        let out = omnitwin()
            .args(["compare", flag])
            .arg(&bad)
            .arg("--out")
            .arg(&cmp)
            .args(logs)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag}: {err}");
        assert!(err.contains("bad.json") && err.contains(why), "{flag}: {err}");
    }
}

/// `omnitwin stress` over small sizes: one row per size, fidelity and thread count, each
/// with what was measured; the camera family stops where its 1920x1080 view is full.
#[test]
fn stress_measures_every_point_and_says_where_it_stopped() {
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin()
        .args(["stress", "--fidelity", "kinematic,dynamic,full", "--sizes", "5,100"])
        .args(["--seconds", "0.5", "--threads", "2", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("stress.json")).unwrap()).unwrap();
    // kinematic and dynamic at 5 and 100 robots, full at 5; each on 2 threads and on 1.
    assert_eq!(rows.len(), 10, "{rows:#?}");
    for r in &rows {
        let (fidelity, robots) = (r["fidelity"].as_str().unwrap(), r["robots"].as_u64().unwrap());
        assert!(r["wall_per_sim_s"].as_f64().unwrap() > 0.0, "{r}");
        assert!(r["peak_memory_mib"].as_f64().unwrap() > 1.0, "{r}");
        // Every controller ticks at 10 Hz: at 0, 0.1, ..., 0.4 s.
        assert!(r["ticks"].as_u64().unwrap() >= robots * 5, "{r}");
        let p99 = r["tick_p99_us"].as_f64().unwrap();
        assert!(
            p99 >= r["tick_median_us"].as_f64().unwrap() && p99 <= r["tick_max_us"].as_f64().unwrap(),
            "{r}"
        );
        assert_eq!(r["physics_step_ms"].is_null(), fidelity == "kinematic", "{r}");
        assert_eq!(r["frames_tracked_per_s"].is_null(), fidelity != "full", "{r}");
        if fidelity == "full" {
            // A 4 Hz camera over 0.5 s: frames at 0, 0.25 s at least.
            assert!(r["frames_tracked_per_s"].as_f64().unwrap() > 0.0, "{r}");
        }
    }
    let table = std::fs::read_to_string(dir.path().join("stress.md")).unwrap();
    assert!(table.contains("| kinematic | 100 |"), "{table}");
    assert!(
        table.contains("full: 5 robots at real time") || table.contains("full: no size ran at real time"),
        "{table}"
    );
    assert!(table.contains("the 1920x1080 view holds 66"), "{table}");
    let csv = std::fs::read_to_string(dir.path().join("stress.csv")).unwrap();
    assert_eq!(csv.lines().count(), 11, "{csv}");
}

#[test]
fn stress_refuses_bad_arguments_before_measuring() {
    for (args, says) in [
        (&["--sizes", "2"][..], "at least 3 robots"),
        (&["--seconds", "0"], "--seconds 0"),
        (&["--threads", "0"], "--threads 0"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = omnitwin()
            .arg("stress")
            .args(args)
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!dir.path().join("stress.csv").exists(), "{args:?}");
    }
}

/// `omnitwin soak`, briefly: every run restarts the lab scene, its logs are checked and the
/// memory noted; the verdict says whether memory stayed flat.
#[test]
fn soak_restarts_the_scene_checks_each_run_and_notes_memory() {
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin()
        .args([
            "soak",
            "scenes/thesis/4.7-four-robot-square-lab.toml",
            "--hours",
            "0.01",
        ])
        .args(["--restart-every", "12", "--jobs", "2", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let csv = std::fs::read_to_string(dir.path().join("soak.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    let mut runs: Vec<u64> = Vec::new();
    for r in &rows {
        let f: Vec<&str> = r.split(',').collect();
        assert_eq!(f[10], "ok", "{r}");
        // 12 s at the 0.01 s log period, four robots; a 4 Hz camera.
        assert_eq!(f[6], "4804", "{r}");
        assert!(f[8].parse::<u64>().unwrap() >= 4 * 40, "{r}");
        assert!(f[5].parse::<f64>().unwrap() > 1.0, "{r}");
        runs.push(f[0].parse().unwrap());
    }
    runs.sort_unstable();
    assert_eq!(runs, [0, 1, 2]);
    // Each run had its own seed.
    let seeds: std::collections::BTreeSet<&str> = rows.iter().map(|r| r.split(',').nth(2).unwrap()).collect();
    assert_eq!(seeds.len(), 3);
    let verdict: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("soak.json")).unwrap()).unwrap();
    assert_eq!(verdict["runs"], 3);
    assert_eq!(verdict["failed"], 0);
    assert!(verdict["start_rss_mib"].as_f64().unwrap() > 1.0, "{verdict}");
    let peak = verdict["peak_rss_mib"].as_f64().unwrap();
    assert!(
        peak >= verdict["end_rss_mib"].as_f64().unwrap() && peak >= verdict["start_rss_mib"].as_f64().unwrap(),
        "{verdict}"
    );
    assert_eq!(verdict["memory_flat"], true, "{verdict}");
}

/// A scene of `SCENE_5_3` with one line replaced, written into `dir`.
fn scene_with(dir: &std::path::Path, from: &str, to: &str) -> std::path::PathBuf {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let text = std::fs::read_to_string(format!("{root}/scenes/thesis/5.3-two-agent-collision.toml")).unwrap();
    assert!(text.contains(from), "{from}");
    let path = dir.join("scene.toml");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

#[test]
fn a_scene_name_that_is_not_one_folder_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "..",
        ".",
        ".hidden",
        "a/b",
        "/tmp/x",
        "line\nbreak",
        "tab\tname",
        "",
        "caf\u{e9}",
    ] {
        let scene = scene_with(
            dir.path(),
            "name = \"5.3-two-agent-collision\"",
            &format!("name = {name:?}"),
        );
        let out = omnitwin()
            .current_dir(dir.path())
            .args(["run", "scene.toml", "--duration", "1", "--no-plot"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{name:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("field `name`"), "{name:?}: {err}");
        let listing: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(listing, vec![std::ffi::OsString::from("scene.toml")], "{name:?}");
        std::fs::remove_file(scene).unwrap();
    }
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let frame = dir.path().join("f0.png");
    image::RgbImage::new(8, 8).save(&frame).unwrap();
    let before = std::fs::read(&frame).unwrap();
    let out = omnitwin()
        .arg("track")
        .arg("--out")
        .arg(&frame)
        .arg(&frame)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is also an input"));
    assert_eq!(std::fs::read(&frame).unwrap(), before);

    let log = dir.path().join("exp.csv");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/robotino/exp144.csv"),
        &log,
    )
    .unwrap();
    let before = std::fs::read(&log).unwrap();
    // Spelt differently: through `.` of the folder.
    let spelt = dir.path().join(".").join("exp.csv");
    let out = omnitwin()
        .arg("calibrate")
        .arg("--out")
        .arg(&spelt)
        .arg(&log)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is also an input"));
    assert_eq!(std::fs::read(&log).unwrap(), before);
}

#[test]
fn a_run_into_an_older_runs_folder_leaves_only_its_own_files() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let out = omnitwin()
            .args([
                "run",
                "scenes/thesis/5.3-two-agent-collision.toml",
                "--duration",
                "1",
                "--out",
            ])
            .arg(dir.path())
            .args(args)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    };
    run(&["--fidelity", "dynamic"]);
    std::fs::write(dir.path().join("notes.txt"), b"mine").unwrap();
    assert!(dir.path().join("wheels.csv").exists() && dir.path().join("trajectories.png").exists());
    assert!(dir.path().join("run.mcap").exists());
    run(&["--fidelity", "kinematic", "--no-plot", "--no-mcap"]);
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["agents.csv", "notes.txt", "poses.csv", "summary.json"]);
}

#[test]
fn a_killed_run_leaves_no_partial_file_and_the_previous_run_intact() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "run",
        "scenes/thesis/5.3-two-agent-collision.toml",
        "--no-plot",
        "--out",
    ];
    let out = omnitwin()
        .args(args)
        .arg(dir.path())
        .args(["--duration", "2"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let previous: Vec<(String, Vec<u8>)> = ["poses.csv", "agents.csv", "summary.json"]
        .iter()
        .map(|f| (f.to_string(), std::fs::read(dir.path().join(f)).unwrap()))
        .collect();
    for signal in ["TERM", "INT"] {
        let mut child = omnitwin()
            .args(args)
            .arg(dir.path())
            .args(["--duration", "86400", "--quiet"])
            .spawn()
            .unwrap();
        // Wait until the run has its partial files open, then signal it.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        let partials = || {
            std::fs::read_dir(dir.path())
                .unwrap()
                .flatten()
                .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
                .count()
        };
        while partials() == 0 && std::time::Instant::now() < deadline {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        assert!(partials() > 0, "the run never started writing");
        std::thread::sleep(std::time::Duration::from_millis(300));
        let status = Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(status.success());
        let code = child.wait().unwrap();
        assert!(!code.success(), "SIG{signal}: {code:?}");
        assert_eq!(partials(), 0, "SIG{signal} left partial files");
        for (f, bytes) in &previous {
            assert_eq!(
                &std::fs::read(dir.path().join(f)).unwrap(),
                bytes,
                "SIG{signal}: {f} changed"
            );
        }
    }
}

#[test]
fn requests_that_cannot_be_honoured_are_refused_not_run_otherwise() {
    let dir = tempfile::tempdir().unwrap();
    // A duration that is not a whole number of steps.
    let out = omnitwin()
        .args([
            "run",
            "scenes/thesis/5.3-two-agent-collision.toml",
            "--duration",
            "0.015",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not a whole number of world steps") && err.contains("0.01 or 0.02"),
        "{err}"
    );
    // A camera fault in a kinematic run.
    let out = omnitwin()
        .args([
            "run",
            "scenes/thesis/5.3-two-agent-collision.toml",
            "--duration",
            "1",
            "--fault",
        ])
        .arg("{kind = \"position-noise\", sigma = 0.01, heading_sigma = 0.01, start = 0.0}")
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("faults[1]") && err.contains("--fidelity full"), "{err}");
    // Full fidelity asked for a scene the camera cannot see.
    let far = scene_with(
        dir.path(),
        "[[robots]]",
        "[[obstacles]]\nposition = [50.0, 0.0]\nradius = 0.1\n\n[[robots]]",
    );
    let out = omnitwin()
        .arg("run")
        .arg(&far)
        .args(["--fidelity", "full", "--out"])
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--fidelity full") && err.contains("--fidelity dynamic"),
        "{err}"
    );
    assert!(!dir.path().join("o").exists());
    // Two robots of one colour at full fidelity: `check` refuses it with the field.
    let shared = scene_with(dir.path(), "colour = \"red\"", "colour = \"blue\"");
    let text = std::fs::read_to_string(&shared)
        .unwrap()
        .replacen("[world]", "fidelity = \"full\"\n\n[world]", 1);
    std::fs::write(&shared, text).unwrap();
    let out = omnitwin().arg("check").arg(&shared).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("field `robots[2].colour`") && err.contains("both blue"),
        "{err}"
    );
}

#[test]
fn numbers_at_the_edge_of_a_float_are_refused_where_the_file_is_loaded() {
    let dir = tempfile::tempdir().unwrap();
    for (from, to, field) in [
        ("start = [0.0, 0.0]", "start = [1e19, 0.0]", "robots[1].start"),
        ("start = [0.0, 0.0]", "start = [1e307, 0.0]", "robots[1].start"),
        ("start = [0.0, 0.0]", "start = [2000.0, 0.0]", "robots[1].start"),
        ("duration = ", "duration = 1e9 #", "duration"),
    ] {
        let scene = scene_with(dir.path(), from, to);
        let out = omnitwin().arg("check").arg(&scene).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{to}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&format!("field `{field}")), "{to}: {err}");
        assert!(err.len() < 400, "a short message: {err}");
    }
    let out = omnitwin()
        .args([
            "run",
            "scenes/thesis/5.3-two-agent-collision.toml",
            "--set",
            "world.speed_limit=1e400",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a finite number"));
}

#[test]
fn a_soak_ends_at_its_hours_even_when_runs_do_not_divide_them() {
    let dir = tempfile::tempdir().unwrap();
    // 36 s in runs of 7 s: five whole runs and one of 1 s.
    let out = omnitwin()
        .args(["soak", "scenes/thesis/5.3-two-agent-collision.toml", "--hours", "0.01"])
        .args(["--restart-every", "7", "--jobs", "1", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let verdict: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("soak.json")).unwrap()).unwrap();
    assert_eq!(verdict["runs"], 6, "{verdict}");
    assert!(
        (verdict["simulated_h"].as_f64().unwrap() - 0.01).abs() < 1e-9,
        "{verdict}"
    );
}

#[test]
fn track_with_its_defaults_finds_every_robot_of_a_shipped_scene() {
    let dir = tempfile::tempdir().unwrap();
    // 4.7 has a red robot, which the library's default robot colours leave out.
    let out = omnitwin()
        .args([
            "render",
            "scenes/thesis/4.7-four-robot-square-lab.toml",
            "--frames",
            "2",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let frames: Vec<_> = ["frame_00000.png", "frame_00001.png"]
        .iter()
        .map(|f| dir.path().join(f))
        .collect();
    let lines = dir.path().join("tracked.jsonl");
    let out = omnitwin()
        .arg("track")
        .arg("--out")
        .arg(&lines)
        .args(&frames)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("warning"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for line in std::fs::read_to_string(&lines).unwrap().lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let mut colours: Vec<&str> = v["robots"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["colour"].as_str().unwrap())
            .collect();
        colours.sort_unstable();
        assert_eq!(colours, ["blue", "green", "magenta", "red"], "{line}");
        assert_eq!(v["objects"].as_array().unwrap().len(), 0, "{line}");
    }
    // 5.8's red obstacle and blue target have no heading marker: objects, mapped on the
    // objects' plane (0.1 m, the obstacle's top; the target lies on the floor, which only a
    // `--config` with `object_heights` can say), with a warning that says so.
    let out = omnitwin()
        .args([
            "render",
            "scenes/thesis/5.8-two-robots-obstacle-target-lab.toml",
            "--frames",
            "1",
            "--out",
        ])
        .arg(dir.path().join("58"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let out = omnitwin()
        .arg("track")
        .arg("--out")
        .arg(&lines)
        .arg(dir.path().join("58/frame_00000.png"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning: 2 in 1 frames: blobs of a robot colour with no heading marker"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(std::fs::read_to_string(&lines).unwrap().trim()).unwrap();
    let at = |colour: &str| {
        let o = v["objects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["colour"] == colour)
            .unwrap();
        [o["x"].as_f64().unwrap(), o["y"].as_f64().unwrap()]
    };
    let (obstacle, target) = (at("red"), at("blue"));
    assert!((obstacle[0] - 0.0).hypot(obstacle[1] - 0.3) < 0.005, "{obstacle:?}");
    // On the floor, seen as if 0.1 m up: 0.1 / 2.5 of its 0.82 m from the camera's axis.
    let off = (target[0] - 0.8).hypot(target[1] + 0.2);
    assert!((off - 0.82 * 0.1 / 2.5).abs() < 0.005, "{target:?}");
}

/// `omnitwin calibrate --out params log`, which must fail: its stderr.
fn refused_calibration(params: &std::path::Path, log: &std::path::Path) -> String {
    refused_calibration_with(params, &[log.to_path_buf()], &[])
}

/// `omnitwin calibrate ARGS --out params logs`.
fn calibration(params: &std::path::Path, logs: &[std::path::PathBuf], args: &[&str]) -> std::process::Output {
    omnitwin()
        .arg("calibrate")
        .args(args)
        .arg("--out")
        .arg(params)
        .args(logs)
        .output()
        .unwrap()
}

/// `omnitwin calibrate ARGS --out params logs`, which must fail: its stderr.
fn refused_calibration_with(params: &std::path::Path, logs: &[std::path::PathBuf], args: &[&str]) -> String {
    let out = calibration(params, logs, args);
    assert!(!out.status.success(), "calibrate took {logs:?}");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// `omnitwin calibrate ARGS --out params logs`, which must succeed: the parameter file it
/// wrote and what it printed.
fn calibrated_with(
    params: &std::path::Path,
    logs: &[std::path::PathBuf],
    args: &[&str],
) -> (serde_json::Value, String) {
    let out = calibration(params, logs, args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let p = serde_json::from_str(&std::fs::read_to_string(params).unwrap()).unwrap();
    (p, String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn calibrate_refuses_logs_that_cannot_identify_the_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/robotino/exp144.csv"
    ))
    .unwrap();
    let short: Vec<&str> = text.lines().take(5).collect();
    let log = dir.path().join("two-rows.csv");
    std::fs::write(&log, short.join("\n") + "\n").unwrap();
    let params = dir.path().join("params.json");
    let err = refused_calibration(&params, &log);
    assert!(
        err.contains("two-rows.csv") && err.contains("cannot identify the parameters"),
        "{err}"
    );
    assert!(!params.exists(), "no parameter file from a log that identifies nothing");
}

#[test]
fn robot_config_writes_each_robot_s_controller_as_the_twin_builds_it() {
    use omni_robot::robot_config::{BodyConfig, RobotConfig};
    let dir = tempfile::tempdir().unwrap();
    let scene_file = "scenes/thesis/4.7-four-robot-square-lab.toml";
    // Ports from the OS: the configurations name them, a later run would bind them.
    let base = super::lab_processes::free_base();
    let base_arg = base.to_string();
    let out = omnitwin()
        .args([
            "robot-config",
            scene_file,
            "--run",
            "77",
            "--base-port",
            &base_arg,
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scene = omni_scene::Scene::load(&root.join(scene_file)).unwrap();
    for (i, robot) in scene.robots.iter().enumerate() {
        let cfg = RobotConfig::load(&dir.path().join(format!("robot-{}.json", i + 1))).unwrap();
        assert_eq!((cfg.run, cfg.robots), (77, 4));
        // The very configuration the twin's agent runs with, through JSON and back.
        assert_eq!(cfg.agent, scene.agents[i], "robot {}", i + 1);
        assert_eq!(cfg.start, [robot.pose.x, robot.pose.y, robot.pose.psi]);
        assert_eq!(cfg.listen.port(), base + 1 + i as u16);
        // Body and broadcasts go to the twin's one socket, which relays them.
        let twin = std::net::SocketAddr::from(([127, 0, 0, 1], base));
        assert_eq!(cfg.peers, [twin]);
        assert!(cfg.listen.ip().is_loopback());
        assert_eq!(cfg.body, BodyConfig::Twin { address: twin });
    }
    // Straight to the others, for a lab without the twin in between.
    let direct = omnitwin()
        .args([
            "robot-config",
            scene_file,
            "--peers",
            "direct",
            "--base-port",
            &base_arg,
            "--out",
        ])
        .arg(dir.path().join("direct"))
        .output()
        .unwrap();
    assert!(direct.status.success(), "{}", String::from_utf8_lossy(&direct.stderr));
    let cfg = RobotConfig::load(&dir.path().join("direct/robot-2.json")).unwrap();
    let ports: Vec<u16> = cfg.peers.iter().map(|p| p.port()).collect();
    assert_eq!(ports, [base + 1, base + 3, base + 4]);
    // A base port whose bodies would pass the last port is refused before anything is
    // written (a bad value, bound by nobody).
    let high_port = (u16::MAX - 2).to_string();
    let high = omnitwin()
        .args(["robot-config", scene_file, "--base-port", &high_port, "--out"])
        .arg(dir.path().join("high"))
        .output()
        .unwrap();
    assert_eq!(high.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&high.stderr).contains(&format!("--base-port {high_port}")));
    assert!(!dir.path().join("high").exists());
}

/// The vendored 0.3 m/s run with `edit` applied to each data row's fields (from row 0).
fn edited_robotino_log(
    dir: &std::path::Path,
    name: &str,
    edit: impl Fn(usize, &mut Vec<String>),
) -> std::path::PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/robotino/exp144.csv"
    ))
    .unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        if i < 3 {
            out.push_str(line);
        } else {
            let mut fields: Vec<String> = line.split(';').map(str::to_string).collect();
            edit(i - 3, &mut fields);
            out.push_str(&fields.join(";"));
        }
        out.push('\n');
    }
    let path = dir.join(name);
    std::fs::write(&path, out).unwrap();
    path
}

#[test]
fn calibrate_refuses_a_stalled_wheel_and_keeps_the_parameter_file() {
    let dir = tempfile::tempdir().unwrap();
    // Wheel 1 is commanded -103.9 rad/s in this run; its logged speed held at 0.
    let log = edited_robotino_log(dir.path(), "stalled.csv", |_, f| f[10] = "0".into());
    let params = dir.path().join("params.json");
    std::fs::write(&params, "{\"kept\": true}").unwrap();
    let err = refused_calibration(&params, &log);
    assert!(
        err.contains("stalled.csv") && err.contains("wheel 1") && err.contains("stalled"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&params).unwrap(), "{\"kept\": true}");
}

#[test]
fn a_measured_column_shorter_than_the_commanded_names_its_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    // The measured speed of wheel 3 stops 20 rows before the rest of the log.
    let rows = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/robotino/exp144.csv"
    ))
    .unwrap()
    .lines()
    .count()
        - 3;
    let log = edited_robotino_log(dir.path(), "short-column.csv", |i, f| {
        if i >= rows - 20 {
            f[12] = String::new();
        }
    });
    let first_empty = rows - 20 + 4;
    let params = dir.path().join("params.json");
    std::fs::write(&params, "{\"kept\": true}").unwrap();
    for args in [vec!["calibrate", "--out"], vec!["compare", "--out"]] {
        let target = if args[0] == "calibrate" {
            params.clone()
        } else {
            dir.path().join("cmp")
        };
        let out = omnitwin().args(&args).arg(&target).arg(&log).output().unwrap();
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("short-column.csv:{first_empty}"))
                && err.contains("m3vel")
                && err.contains("ends before"),
            "{args:?}: {err}"
        );
    }
    assert_eq!(std::fs::read_to_string(&params).unwrap(), "{\"kept\": true}");
}

#[test]
fn compare_samples_the_stochastic_twin_and_reports_coverage() {
    let dir = tempfile::tempdir().unwrap();
    let logs = ["tests/data/robotino/exp144.csv", "tests/data/robotino/exp156.csv"];
    let params = dir.path().join("params.json");
    std::fs::write(
        &params,
        r#"{"profile": "robotino", "values": [["floor.load_spread", 0.006], ["floor.grip_spread", 0.1]], "fit": []}"#,
    )
    .unwrap();
    let run = |out: &std::path::Path, samples: &str| {
        omnitwin()
            .args(["compare", "--params"])
            .arg(&params)
            .args(["--samples", samples, "--out"])
            .arg(out)
            .args(logs)
            .output()
            .unwrap()
    };
    let refused = run(&dir.path().join("few"), "3");
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("at least 4 samples"));
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for out in [&a, &b] {
        let r = run(out, "8");
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    let read = |d: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("metrics.json")).unwrap()).unwrap()
    };
    let (ma, mb) = (read(&a), read(&b));
    assert_eq!(ma["coverage"], mb["coverage"], "seeded: the same samples twice");
    assert_eq!(ma["run_spreads"], mb["run_spreads"]);
    let spreads = ma["run_spreads"].as_array().unwrap();
    assert_eq!(spreads.len(), 2);
    for s in spreads {
        let depth = s["lab_depth"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&depth), "{s}");
        // A centre of mass spread of 6 mm and a grip spread of 10 % move a 1.8 m run's
        // end by centimetres, along and across.
        for k in 0..2 {
            let sd = s["spread_along_across"][k].as_f64().unwrap();
            assert!(sd > 0.002 && sd < 0.3, "{s}");
        }
    }
    let pooled = &ma["coverage"][0];
    assert_eq!(pooled["runs"], 2);
    let (i50, i90) = (
        pooled["inside_50"].as_f64().unwrap(),
        pooled["inside_90"].as_f64().unwrap(),
    );
    assert!(i50 <= i90, "{pooled}");
}

#[test]
fn calibrate_cross_validates_on_runs_each_fit_did_not_see() {
    let dir = tempfile::tempdir().unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/robotino");
    // Four camera runs: the two vendored ones and a copy of each under another name, in
    // an order that puts a run and its copy in different folds (every second run). Each
    // is cut to its first 72 samples (2.2 s: the start and the steady speed): three fits
    // cost in proportion to the samples, and what is checked does not need the rest.
    let mut logs = Vec::new();
    for (k, name) in ["exp144.csv", "exp144.csv", "exp156.csv", "exp156.csv"]
        .iter()
        .enumerate()
    {
        let to = dir.path().join(format!("{k}-{name}"));
        let text = std::fs::read_to_string(root.join(name)).unwrap();
        let head: String = text.split_inclusive('\n').take(75).collect();
        std::fs::write(&to, head).unwrap();
        logs.push(to);
    }
    let params = dir.path().join("params.json");
    let err = refused_calibration_with(&params, &logs[..2], &["--cross-validate", "2"]);
    assert!(err.contains("2 folds of 2 camera runs"), "{err}");
    assert!(!params.exists(), "no parameter file from a refused cross-validation");
    let (p, printed) = calibrated_with(&params, &logs, &["--cross-validate", "2"]);
    let cv = &p["cross_validation"];
    assert_eq!((cv["folds"].as_u64(), cv["runs"].as_u64()), (Some(2), Some(4)), "{cv}");
    let (median, p90) = (
        cv["final_error_median"].as_f64().unwrap(),
        cv["final_error_p90"].as_f64().unwrap(),
    );
    // Each fit saw the same runs' twins (the copies), so the left-out runs are ones it
    // fitted: small errors, but not the zero of a fit judged on nothing.
    assert!(median > 0.0 && median <= p90 && p90 < 0.5, "{cv}");
    // The coverage of the 4 left-out runs: a share of them, the 50 % region inside the 90 %.
    let (in50, in90) = (cv["inside_50"].as_f64().unwrap(), cv["inside_90"].as_f64().unwrap());
    assert!(in50 <= in90 && in90 <= 1.0, "{cv}");
    assert_eq!([in50 * 4.0, in90 * 4.0].map(|x| x.fract()), [0.0; 2], "{cv}");
    assert!(printed.contains("cross-validated (2 folds, 4 runs"), "{printed}");
    // Out of fold, per speed: each left-out run judged by the twin and by the curve fit of
    // the same fit's training runs (its copy among them, so the fit meets it exactly).
    let rows = cv["per_speed"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "all runs, then 0.3 m/s: {cv}");
    assert_eq!(
        (rows[0]["runs"].as_u64(), rows[0]["curve_fit"][0].as_f64()),
        (Some(4), Some(0.0)),
        "{cv}"
    );
    assert!(
        printed.contains("twin vs fit") && printed.lines().any(|l| l.starts_with("0.30 m/s")),
        "{printed}"
    );
}

#[test]
fn calibrate_fits_a_term_it_is_asked_to_add_and_refuses_one_it_does_not_know() {
    let dir = tempfile::tempdir().unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/robotino");
    // Two camera runs cut to their first 72 samples (2.2 s), as above: a fit that is quick.
    let logs: Vec<_> = ["exp144.csv", "exp156.csv"]
        .iter()
        .map(|name| {
            let to = dir.path().join(name);
            let text = std::fs::read_to_string(root.join(name)).unwrap();
            std::fs::write(&to, text.split_inclusive('\n').take(75).collect::<String>()).unwrap();
            to
        })
        .collect();
    let params = dir.path().join("params.json");
    let err = refused_calibration_with(&params, &logs, &["--fit-also", "floor.mu"]);
    assert!(
        err.contains(
            "--fit-also floor.mu: not a term the fit can add; the terms are floor.slip_ratio, floor.roller_bias"
        ),
        "{err}"
    );
    assert!(!params.exists(), "no parameter file from a refused recipe");
    let (p, _) = calibrated_with(&params, &logs, &["--fit-also", "floor.roller_bias"]);
    let values = p["values"].as_array().unwrap();
    let names: Vec<&str> = values.iter().map(|v| v[0].as_str().unwrap()).collect();
    // After the shipped floor terms, before the spreads.
    let at = names
        .iter()
        .position(|n| *n == "floor.roller_bias")
        .expect("the added term is fitted");
    assert_eq!(names[at - 1], "wheels.radius", "{names:?}");
    let bias = values[at][1].as_f64().unwrap();
    assert!((-0.9..=0.9).contains(&bias), "{bias}");
    assert!(
        !names.contains(&"floor.slip_ratio"),
        "only the term asked for: {names:?}"
    );
}

#[test]
fn robot_config_makes_the_lab_s_key_once_and_keeps_it() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let scene = "scenes/thesis/4.7-four-robot-square-lab.toml";
    let write = |extra: &[&std::ffi::OsStr]| {
        let out = omnitwin()
            .args(["robot-config", scene, "--out"])
            .arg(dir.path().join("robots"))
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(
            !String::from_utf8_lossy(&out.stdout).contains("key"),
            "the key is not printed"
        );
        let cfg: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join("robots/robot-3.json")).unwrap()).unwrap();
        cfg["key"].as_str().unwrap().to_string()
    };
    let first = write(&[]);
    let key_file = dir.path().join("robots/lab.key");
    assert_eq!(std::fs::read_to_string(&key_file).unwrap().trim(), first);
    let mode = std::fs::metadata(&key_file).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600, "the key is its owner's alone");
    assert_eq!(write(&[]), first, "written again, the lab keeps its key");
    let other = dir.path().join("other.key");
    std::fs::write(&other, "ab".repeat(32)).unwrap();
    assert_eq!(write(&["--key-file".as_ref(), other.as_os_str()]), "ab".repeat(32));
}

/// Every `--flag value` example in `omnitwin run --help` that is a flag of `run`, run as
/// given (one the help shows but `run` refuses would tell a user a wrong thing).
#[test]
fn every_flag_example_in_run_s_help_runs_as_given() {
    let help = String::from_utf8(omnitwin().args(["run", "--help"]).output().unwrap().stdout).unwrap();
    let flags: Vec<&str> = help
        .lines()
        .filter_map(|l| l.trim_start().split([' ', ',', '=']).find(|w| w.starts_with("--")))
        .collect();
    let examples: Vec<&str> = help
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|e| e.starts_with("--") && e.contains(' ') && flags.contains(&e.split(' ').next().unwrap()))
        .collect();
    assert!(examples.len() >= 3, "the help's examples: {examples:?}");
    let dir = tempfile::tempdir().unwrap();
    for (k, example) in examples.iter().enumerate() {
        let (flag, value) = example.split_once(' ').unwrap();
        let value = value.trim_matches('\'');
        let out = omnitwin()
            .args([
                "run",
                "scenes/thesis/4.7-four-robot-square-lab.toml",
                "--fidelity",
                "full",
            ])
            .args(["--duration", "7", "--no-plot", "--no-mcap", flag, value, "--out"])
            .arg(dir.path().join(k.to_string()))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "`{example}` from run --help: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
