//! The lab commands on bad input: numbers at the edge of a float, endless files, folders
//! for files, port 0, a reader that goes away; each a clear error with exit status 2, or
//! a quiet end, never a panic or a hang.

use crate::binary::{key_file, omnitwin};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

const SCENE: &str = "scenes/thesis/3.7-single-robot-obstacle-lab.toml";

/// The command's output, asserting it ended within `limit`.
fn within(cmd: &mut std::process::Command, limit: Duration) -> Output {
    let begun = Instant::now();
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    while child.try_wait().unwrap().is_none() {
        if begun.elapsed() > limit {
            let _ = child.kill();
            panic!("still running after {limit:?}: {cmd:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn refused(out: &Output, want: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(want), "wanted `{want}` in: {err}");
    assert!(!err.contains("panicked"), "{err}");
    // Numbers are echoed short: never the 309 digits of 1e308.
    assert!(!err.contains("0000000000000000000000"), "{err}");
}

/// Regression: `lab --rate 1e-20` panicked, `--rate 1e-10` hung; `world --body-timeout
/// 1e308` panicked; `--base-port 0` was taken.
#[test]
fn rates_timeouts_and_ports_outside_their_ranges_are_refused_by_flag() {
    let dir = tempfile::tempdir().unwrap();
    let key = key_file(dir.path());
    let frames = dir.path().join("frame_%05d.png");
    for rate in ["1e-20", "1e-10", "1e308", "-1", "NaN"] {
        let out = within(
            omnitwin()
                .args(["lab", SCENE, &format!("--rate={rate}"), "--video"])
                .arg(&frames)
                .arg("--key-file")
                .arg(&key),
            Duration::from_secs(20),
        );
        refused(&out, "--rate");
    }
    let out = within(
        omnitwin()
            .args([
                "world",
                SCENE,
                "--external",
                "1",
                "--body-timeout",
                "1e308",
                "--key-file",
            ])
            .arg(&key),
        Duration::from_secs(20),
    );
    refused(&out, "--body-timeout 1.00000e308: give seconds in (0, 3600]");
    let out = within(
        omnitwin()
            .args(["robot-config", SCENE, "--base-port", "0", "--out"])
            .arg(dir.path().join("robots")),
        Duration::from_secs(20),
    );
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let out = within(
        omnitwin().args(["world", SCENE, "--key-file", "no-such.key"]),
        Duration::from_secs(20),
    );
    refused(&out, "--key-file no-such.key");
}

/// Regression: `run /dev/zero`, `check /dev/zero` and `lab --calib /dev/zero` read until
/// memory ran out; `--video DIR` said "no such file".
#[test]
fn endless_files_and_folders_for_files_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let key = key_file(dir.path());
    for args in [vec!["run", "/dev/zero"], vec!["check", "/dev/zero"]] {
        let out = within(omnitwin().args(&args), Duration::from_secs(20));
        refused(&out, "larger than");
    }
    let out = within(
        omnitwin()
            .args(["lab", SCENE, "--calib", "/dev/zero", "--video", "x.avi", "--key-file"])
            .arg(&key),
        Duration::from_secs(20),
    );
    refused(&out, "larger than");
    let out = within(
        omnitwin()
            .args(["lab", SCENE, "--video"])
            .arg(dir.path())
            .arg("--key-file")
            .arg(&key),
        Duration::from_secs(20),
    );
    refused(
        &out,
        "is a folder; give a video file in it, or its frames as an image sequence",
    );
}

/// Regression: `run ... | head -1` and `robot-config ... | head -1` panicked on the
/// broken pipe.
#[test]
fn a_reader_that_goes_away_ends_the_output_quietly_and_the_files_are_written() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        vec!["robot-config", SCENE, "--out"],
        vec!["run", SCENE, "--fidelity", "kinematic", "--duration", "2", "--out"],
    ] {
        let out_dir = dir.path().join(args[0]);
        let mut child = omnitwin()
            .args(&args)
            .arg(&out_dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes at once, as `head -0` would.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        let written = if args[0] == "run" {
            "summary.json"
        } else {
            "robot-1.json"
        };
        assert!(out_dir.join(written).is_file(), "{args:?}");
    }
}
