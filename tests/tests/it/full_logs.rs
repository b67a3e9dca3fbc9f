//! The robots' log says which camera pose each tick used and when its frame was exposed,
//! so a user can see the pipeline's age of information as a robot would.

use omni_runner::runner::Fidelity;
use omni_scene::SceneNetwork;
use omni_tests::{run_with, thesis_scene};

/// (tick time, exposure time) of every row that received a camera pose; checks that every
/// row has as many fields as the header.
fn camera_rows(agents: &str) -> Vec<(f64, f64)> {
    let mut lines = agents.lines();
    let header: Vec<_> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, camera, exposed) = (col("t"), col("camera"), col("camera_exposed"));
    let mut rows = Vec::new();
    for line in lines {
        let f: Vec<_> = line.split(',').collect();
        assert_eq!(f.len(), header.len(), "row {line:?}");
        if f[camera] == "1" {
            rows.push((f[t].parse().unwrap(), f[exposed].parse().unwrap()));
        } else {
            assert_eq!(f[exposed], "", "no pose, no exposure time");
        }
    }
    rows
}

#[test]
fn agents_log_says_when_each_camera_pose_was_exposed() {
    let mut scene = thesis_scene("4.7-four-robot-square-lab");
    scene.duration = 5.0;
    scene.camera.degradations.latency = 0.1;
    scene.network = SceneNetwork {
        delay: 0.05,
        jitter: 0.0,
        loss: 0.0,
    };
    let full = run_with(&scene, Fidelity::Full, false);
    let rows = camera_rows(&std::fs::read_to_string(full.file("agents.csv")).unwrap());
    // 4 robots at a 4 Hz camera for 5 s: about 80 poses, each used by one tick.
    assert!(rows.len() > 60, "{} camera rows", rows.len());
    for &(t, exposed) in &rows {
        let age = t - exposed;
        // Camera latency and network delay, then up to one 10 Hz tick's wait.
        assert!(
            (0.15 - 1e-6..0.15 + 0.1 + 1e-6).contains(&age),
            "pose aged {age} s at t = {t}"
        );
    }

    // Ideal sensing: exposed the moment the robot ticks.
    let dynamic = run_with(&scene.for_dynamic(), Fidelity::Dynamic, false);
    let rows = camera_rows(&std::fs::read_to_string(dynamic.file("agents.csv")).unwrap());
    assert!(rows.len() > 150);
    assert!(rows.iter().all(|&(t, e)| t == e));
}
