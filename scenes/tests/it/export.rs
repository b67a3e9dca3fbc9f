//! `omnitwin run` writing run.mcap and `omnitwin export` rebuilding it from the CSV logs:
//! the same bytes for a run with overrides, every run of a sweep, and bad folders.

use std::path::Path;
use std::process::Output;

fn omnitwin(args: &[&str], dirs: &[&Path]) -> Output {
    crate::binary::omnitwin().args(args).args(dirs).output().unwrap()
}

/// A 1 s run of 5.3 into `dir` without run.mcap.
fn run_without_mcap(dir: &Path) {
    let args = [
        "run",
        "scenes/thesis/5.3-two-agent-collision.toml",
        "--duration",
        "1",
        "--no-mcap",
        "--out",
    ];
    let run = omnitwin(&args, &[dir]);
    assert!(run.status.success(), "{}", text(&run));
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn export_of_a_run_with_overrides_gives_the_runs_own_file_and_keeps_it_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let run = omnitwin(
        &[
            "run",
            "scenes/thesis/5.3-two-agent-collision.toml",
            "--set",
            "controller.collision.distance=0.45",
            "--seed",
            "9",
            "--duration",
            "4",
            "--no-plot",
            "--out",
        ],
        &[dir.path()],
    );
    assert!(run.status.success(), "{}", text(&run));
    assert!(text(&run).contains("run.mcap: "), "{}", text(&run));
    let written = std::fs::read(dir.path().join("run.mcap")).unwrap();
    let summary = std::fs::read_to_string(dir.path().join("summary.json")).unwrap();
    assert!(summary.contains("\"controller.collision.distance=0.45\""), "{summary}");

    let kept = omnitwin(&["export"], &[dir.path()]);
    assert!(kept.status.success() && text(&kept).contains("kept"), "{}", text(&kept));
    let forced = omnitwin(&["export", "--force"], &[dir.path()]);
    assert!(forced.status.success(), "{}", text(&forced));
    assert!(text(&forced).contains("messages on"), "{}", text(&forced));
    assert_eq!(std::fs::read(dir.path().join("run.mcap")).unwrap(), written);

    run_without_mcap(dir.path());
    assert!(
        !dir.path().join("run.mcap").exists(),
        "a run without MCAP leaves no older one beside its logs"
    );
}

#[test]
fn export_of_a_sweep_writes_every_finished_run() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = omnitwin(
        &[
            "sweep",
            "scenes/thesis/5.3-two-agent-collision.toml",
            "--set",
            "controller.collision.distance=0.3:0.5:2",
            "--duration",
            "2",
            "--out",
        ],
        &[dir.path()],
    );
    assert!(sweep.status.success(), "{}", text(&sweep));
    let out = omnitwin(&["export"], &[dir.path()]);
    assert!(out.status.success(), "{}", text(&out));
    let runs: Vec<_> = std::fs::read_dir(dir.path().join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(runs.len(), 2);
    for r in runs {
        let bytes = std::fs::read(r.join("run.mcap")).unwrap();
        assert_eq!(&bytes[..8], b"\x89MCAP0\r\n");
    }
}

#[test]
fn export_of_a_folder_that_is_no_run_fails_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin(&["export"], &[dir.path()]);
    assert_eq!(out.status.code(), Some(1));
    let t = text(&out);
    assert!(
        t.contains("not a run folder") && t.contains(&dir.path().display().to_string()),
        "{t}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    let moved = tempfile::tempdir().unwrap();
    run_without_mcap(moved.path());
    // A summary whose scene file is gone: the fix is --scene.
    let summary = moved.path().join("summary.json");
    let s = std::fs::read_to_string(&summary).unwrap();
    std::fs::write(
        &summary,
        s.replace("scenes/thesis/5.3-two-agent-collision.toml", "gone/5.3.toml"),
    )
    .unwrap();
    let out = omnitwin(&["export"], &[moved.path()]);
    let t = text(&out);
    assert!(
        !out.status.success() && t.contains("field `file`") && t.contains("--scene"),
        "{t}"
    );
    assert!(!moved.path().join("run.mcap").exists());
    let out = omnitwin(
        &["export", "--scene", "scenes/thesis/5.3-two-agent-collision.toml"],
        &[moved.path()],
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(moved.path().join("run.mcap").exists());
}
