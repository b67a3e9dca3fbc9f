//! The `omnitwin` binary as a user meets it: help, a run, and bad input.

use std::process::Command;

fn omnitwin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_omnitwin"));
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    c
}

#[test]
fn every_subcommand_has_help() {
    for sub in [&[][..], &["run"], &["check"], &["list"], &["fidelity-compare"]] {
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
            .contains("--duration must be a positive number")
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
