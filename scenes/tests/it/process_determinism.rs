//! Determinism across processes: two separate `omnitwin run` processes of one scene and
//! seed write the same files byte for byte (every log, the MCAP file, the figure) and the
//! same `summary.json` less its wall-clock `performance` block; at full fidelity with the
//! fast tracker (the default) and with the reference tracker.

use crate::binary::omnitwin;
use std::path::Path;

const SCENE: &str = "scenes/thesis/4.7-four-robot-square-lab.toml";

/// Runs the lab square for 4 s (16 camera frames) into `out` with `extra` arguments.
fn run_into(out: &Path, extra: &[&str]) {
    let status = omnitwin()
        .args([
            "run",
            SCENE,
            "--fidelity",
            "full",
            "--duration",
            "4",
            "--quiet",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .status()
        .unwrap();
    assert!(status.success(), "omnitwin run {extra:?} failed");
}

/// The files of a run folder, by name, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn summary_without_performance(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let performance = v.as_object_mut().unwrap().remove("performance");
    assert!(performance.is_some(), "summary.json has its performance block");
    v
}

fn two_processes_agree(extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run_into(&a, extra);
    run_into(&b, extra);
    let names = files(&a);
    assert_eq!(names, files(&b), "{extra:?}: the same files");
    for must in [
        "agents.csv",
        "poses.csv",
        "tracker.csv",
        "wheels.csv",
        "run.mcap",
        "trajectories.png",
    ] {
        assert!(names.iter().any(|n| n == must), "{extra:?}: {must} written: {names:?}");
    }
    for name in names.iter().filter(|n| *n != "summary.json") {
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        assert!(!x.is_empty() || name == "contacts.csv", "{extra:?}: {name} is empty");
        assert!(x == y, "{extra:?}: {name} differs between two processes");
    }
    assert_eq!(
        summary_without_performance(&a),
        summary_without_performance(&b),
        "{extra:?}"
    );
}

#[test]
fn two_processes_write_the_same_files_with_the_fast_tracker() {
    two_processes_agree(&[]);
}

#[test]
fn two_processes_write_the_same_files_with_the_reference_tracker() {
    two_processes_agree(&["--set", "camera.tracker=\"reference\""]);
}
