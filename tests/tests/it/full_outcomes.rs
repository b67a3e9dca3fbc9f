//! The thesis' lab experiments at `full` fidelity: the robots see themselves only through
//! the rendered camera and the OpenCV tracker, over the lab network. Each reaches its
//! outcome (formation within 3 cm, no robot-robot or robot-obstacle contact, target within
//! 5 cm) with the camera at 4 Hz and 30 Hz, and the network ideal or at 50 ms delay with
//! 5 % loss.

use omni_runner::runner::Fidelity;
use omni_scene::SceneNetwork;
use omni_tests::{run_with, thesis_scene};

const LAB_SCENES: [&str; 4] = [
    "3.7-single-robot-obstacle-lab",
    "4.7-four-robot-square-lab",
    "5.4-two-robot-collision-lab",
    "5.8-two-robots-obstacle-target-lab",
];

fn check(stem: &str, rate: f64, network: SceneNetwork) {
    let mut scene = thesis_scene(stem);
    assert_eq!(
        scene.fidelity,
        Fidelity::Full,
        "{stem} runs at full fidelity by default"
    );
    scene.camera.rate = rate;
    scene.network = network;
    let run = run_with(&scene, Fidelity::Full, false);
    let s = &run.summary;
    let what = format!("{stem} at {rate} Hz, network {network:?}");
    eprintln!(
        "{what}: formation {} target {} tracker {} network {}",
        s["final_formation"], s["target"], s["tracker"], s["network"]
    );
    assert_eq!(s["fidelity"], "full");
    assert_eq!(s["contacts"]["robot_robot"], 0, "{what}: {}", s["contacts"]);
    assert_eq!(s["contacts"]["robot_obstacle"], 0, "{what}: {}", s["contacts"]);
    if let Some(e) = s["final_formation"]["error_m"].as_f64() {
        assert!(e <= 0.03, "{what}: formation error {e} m");
    }
    if let Some(d) = s["target"]["final_distance_m"].as_f64() {
        assert!(d <= 0.05, "{what}: target {d} m away");
    }
    let frames = s["tracker"]["frames_tracked"].as_f64().unwrap();
    assert!(
        (frames - rate * scene.duration).abs() <= 2.0,
        "{what}: {frames} frames tracked"
    );
    assert!(
        s["tracker"]["position_error_m"][1].as_f64().unwrap() < 0.01,
        "{what}: {}",
        s["tracker"]
    );
    if network.loss > 0.0 {
        let n = &s["network"];
        let lost = n["lost"].as_f64().unwrap() / n["sent"].as_f64().unwrap();
        assert!((0.03..0.07).contains(&lost), "{what}: {lost} of packets lost");
        assert!(n["mean_delay_s"].as_f64().unwrap() >= 0.0499, "{what}: {n}");
    }
}

const LOSSY: SceneNetwork = SceneNetwork {
    delay: 0.05,
    jitter: 0.0,
    loss: 0.05,
};

macro_rules! full_tests {
    ($($name:ident: $scene:literal,)*) => {
        mod at_4_hz {
            use super::*;
            $(#[test]
            fn $name() {
                check($scene, 4.0, SceneNetwork::default());
                check($scene, 4.0, LOSSY);
            })*
        }
        mod at_30_hz {
            use super::*;
            $(#[test]
            fn $name() {
                check($scene, 30.0, SceneNetwork::default());
                check($scene, 30.0, LOSSY);
            })*
        }
    };
}

full_tests! {
    single_robot_passes_the_obstacle: "3.7-single-robot-obstacle-lab",
    four_robots_form_the_square: "4.7-four-robot-square-lab",
    two_robots_avoid_each_other: "5.4-two-robot-collision-lab",
    two_robots_reach_the_target: "5.8-two-robots-obstacle-target-lab",
}

#[test]
fn every_lab_scene_is_tested() {
    let dir = omni_tests::repo_root().join("scenes/thesis");
    for f in std::fs::read_dir(dir).unwrap().flatten() {
        let name = f.file_name().to_string_lossy().into_owned();
        if name.ends_with("-lab.toml") {
            assert!(LAB_SCENES.contains(&name.trim_end_matches(".toml")), "{name} untested");
        }
    }
}

/// Marker patterns at full fidelity: 50 robots sharing two centre colours under the
/// 1920x1080 camera, seen only through it. Every robot is found in every frame, each by its
/// own code (a misread code would hand a robot another's pose and break the formation),
/// and the ring spreads with no contact.
#[test]
fn fifty_patterned_robots_are_told_apart_by_the_camera() {
    let scene = omni_scene::scene_family::camera_grid(50, 8.0).unwrap();
    assert_eq!(scene.markers, omni_scene::MarkerLayout::Pattern);
    let run = run_with(&scene, Fidelity::Full, false);
    let s = &run.summary;
    let tracker = &s["tracker"];
    assert!(tracker["frames_tracked"].as_u64().unwrap() >= 30, "{tracker}");
    assert_eq!(tracker["detection_rate"].as_f64().unwrap(), 1.0, "{tracker}");
    assert!(tracker["position_error_m"][1].as_f64().unwrap() < 0.005, "{tracker}");
    assert_eq!(s["contacts"]["robot_robot"], 0, "{}", s["contacts"]);
    // From 0.5 m to 0.55 m apart: the ring is within 3 cm of it after 8 s.
    assert!(
        s["final_formation"]["error_m"].as_f64().unwrap() < 0.03,
        "{}",
        s["final_formation"]
    );
}
