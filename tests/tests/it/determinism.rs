//! The same scene and seed give byte-identical logs, at every fidelity, whatever the
//! number of OpenCV worker threads (bevy runs single-threaded: no `multi_threaded`).

use omni_tests::{run, thesis_scene};

#[test]
fn same_scene_same_seed_gives_identical_logs() {
    for stem in ["6-search-and-rescue", "5.8-two-robots-obstacle-target-lab"] {
        let scene = thesis_scene(stem);
        let (a, b) = (run(&scene), run(&scene));
        for file in ["poses.csv", "agents.csv"] {
            let (x, y) = (
                std::fs::read(a.file(file)).unwrap(),
                std::fs::read(b.file(file)).unwrap(),
            );
            assert!(x.len() > 1000, "{stem}/{file} has content");
            assert!(x == y, "{stem}/{file} differs between two identical runs");
        }
        // summary.json is identical except for its wall-clock `performance` block.
        let strip = |mut v: serde_json::Value| {
            v.as_object_mut().unwrap().remove("performance");
            v
        };
        assert_eq!(strip(a.summary.clone()), strip(b.summary.clone()));
    }
}

#[test]
fn full_fidelity_logs_are_identical_across_runs_and_opencv_thread_counts() {
    use omni_runner::runner::Fidelity;
    let mut scene = thesis_scene("4.7-four-robot-square-lab");
    scene.duration = 10.0;
    scene.network = omni_scene::SceneNetwork {
        delay: 0.05,
        jitter: 0.03,
        loss: 0.05,
    };
    let mut runs = Vec::new();
    for threads in [1, 2, 2] {
        omni_vision::set_opencv_threads(threads).unwrap();
        runs.push(omni_tests::run_with(&scene, Fidelity::Full, false));
    }
    for file in ["poses.csv", "agents.csv", "tracker.csv", "contacts.csv", "wheels.csv"] {
        let first = std::fs::read(runs[0].file(file)).unwrap();
        assert!(first.len() > 100 || file == "contacts.csv", "{file} has content");
        for r in &runs[1..] {
            assert!(first == std::fs::read(r.file(file)).unwrap(), "{file} differs");
        }
    }
    assert!(
        runs[0].summary["network"]["reordered"].as_u64().unwrap() > 0,
        "jitter reorders packets"
    );
}
