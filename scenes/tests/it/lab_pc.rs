//! `omnitwin lab`, the lab PC, on a video of a twin run: frames rendered by `omnitwin
//! render` and encoded into a Motion-JPEG AVI, read back through OpenCV's video input,
//! tracked, and each robot's pose sent over UDP, against the run's truth.

use super::lab_processes::free_base;
use crate::binary::{key_file, omnitwin, test_key};
use omni_protocol::{LAB, Packet, RunCommand, decode};
use std::net::UdpSocket;
use std::path::Path;
use std::time::Duration;

const SCENE: &str = "scenes/thesis/4.7-four-robot-square-lab.toml";

/// Each frame's truth from `truth.jsonl`: per frame index, the robots' (x, y, psi).
fn truth(dir: &Path) -> Vec<Vec<[f64; 3]>> {
    std::fs::read_to_string(dir.join("truth.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["robots"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| {
                    [
                        r["x"].as_f64().unwrap(),
                        r["y"].as_f64().unwrap(),
                        r["psi"].as_f64().unwrap(),
                    ]
                })
                .collect()
        })
        .collect()
}

#[test]
fn the_lab_pc_tracks_a_video_of_a_twin_run_and_sends_each_robot_its_pose() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("run.avi");
    let out = omnitwin()
        .args(["render", SCENE, "--fidelity", "dynamic", "--frames", "31", "--out"])
        .arg(dir.path().join("frames"))
        .arg("--video")
        .arg(&video)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("at 1.000 frames/s"));
    let truth = truth(&dir.path().join("frames"));
    let base = free_base();
    let robots: Vec<UdpSocket> = (1..=4)
        .map(|k| UdpSocket::bind(("127.0.0.1", base + k)).unwrap())
        .collect();
    let out = omnitwin()
        .args([
            "lab",
            SCENE,
            "--base-port",
            &base.to_string(),
            "--no-pace",
            "--start",
            "--video",
        ])
        .arg(&video)
        .arg("--key-file")
        .arg(key_file(dir.path()))
        .arg("--out")
        .arg(dir.path().join("lab"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["frames"], 31, "{report}");
    assert_eq!(report["rate_hz"], 1.0, "the rate the video declares");
    let (mut position, mut heading) = (Vec::new(), Vec::new());
    for (i, socket) in robots.iter().enumerate() {
        socket.set_read_timeout(Some(Duration::from_millis(200))).unwrap();
        let mut buf = [0u8; 256];
        let mut packets = Vec::new();
        while let Ok(n) = socket.recv(&mut buf) {
            packets.push(decode(&buf[..n], &test_key()).expect("the lab PC speaks the protocol"));
        }
        let control: Vec<RunCommand> = packets
            .iter()
            .filter_map(|p| match p {
                Packet::RunControl(h, r) if h.sender == LAB => Some(r.command),
                _ => None,
            })
            .collect();
        assert_eq!(control, [RunCommand::Start, RunCommand::Stop], "robot {}", i + 1);
        let poses: Vec<_> = packets
            .iter()
            .filter_map(|p| match p {
                Packet::CameraPose(_, c) => Some(*c),
                _ => None,
            })
            .collect();
        assert!(poses.len() >= 29, "robot {}: {} of 31 frames", i + 1, poses.len());
        for c in poses {
            assert_eq!(c.robot as usize, i);
            assert_eq!(c.exposed_at, c.frame as f64, "frame k exposed at k / rate");
            let t = truth[c.frame as usize][i];
            position.push((c.x - t[0]).hypot(c.y - t[1]));
            let d = (c.psi - t[2]).sin().atan2((c.psi - t[2]).cos());
            heading.push(d.abs().to_degrees());
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (p, h) = (median(&mut position), median(&mut heading));
    let worst = position.last().copied().unwrap();
    // The tracker's own error on the twin's frames is about 1.3 mm (median, 4.7); the
    // Motion-JPEG round trip adds its blocks on top.
    assert!(
        p < 0.005 && worst < 0.02,
        "position error median {p:.4} m, worst {worst:.4} m"
    );
    assert!(h < 3.0, "heading error median {h:.2} deg");
    let log = std::fs::read_to_string(dir.path().join("lab/tracker.csv")).unwrap();
    assert_eq!(log.lines().count() - 1, position.len(), "one row per pose sent");
}

#[test]
fn the_lab_pc_paces_a_file_at_its_rate_and_names_a_missing_source() {
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin()
        .args(["render", SCENE, "--frames", "3", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // An image sequence through OpenCV, paced at 10 frames a second.
    let pattern = dir.path().join("frame_%05d.png");
    let out = omnitwin()
        .args([
            "lab",
            SCENE,
            "--base-port",
            &free_base().to_string(),
            "--rate",
            "10",
            "--video",
        ])
        .arg(&pattern)
        .arg("--key-file")
        .arg(key_file(dir.path()))
        .arg("--out")
        .arg(dir.path().join("lab"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let log = std::fs::read_to_string(dir.path().join("lab/tracker.csv")).unwrap();
    let sent: Vec<(u64, f64)> = log
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[2].parse().unwrap())
        })
        .collect();
    let last = sent.iter().filter(|s| s.0 == 2).map(|s| s.1).next().unwrap();
    let first = sent.iter().filter(|s| s.0 == 0).map(|s| s.1).next().unwrap();
    assert!(
        (last - first - 0.2).abs() < 0.05,
        "frames 0 and 2 sent {:.3} s apart",
        last - first
    );
    let missing = omnitwin()
        .args(["lab", SCENE, "--video", "no-such-video.avi", "--key-file"])
        .arg(key_file(dir.path()))
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(err.contains("--video no-such-video.avi: no such file"), "{err}");
}
