//! The thesis' lab experiments at `full` fidelity: the robots see themselves only through
//! the rendered camera and the OpenCV tracker, over the lab network. Each reaches its
//! outcome (formation and target within about 2.5 times what is measured, no robot-robot or
//! robot-obstacle contact, the safety margins of [`omni_tests::lab_margins`]) with the
//! camera at 4 Hz and 30 Hz, and the network ideal or at 50 ms delay with 5 % loss; once
//! with the reference tracker instead of the fast one.

use omni_runner::runner::Fidelity;
use omni_scene::SceneNetwork;
use omni_tests::{assert_at_most, assert_margins, figure, lab_margins, run_with, thesis_scene};

/// Bounds on a lab experiment's final formation error and target distance at full fidelity
/// (m), about 2.5 times the largest measured over the four camera and network settings:
/// 4.7 formation 0.9-2.8 mm; 5.4 1.0-2.3 mm; 5.8 2.5-5.9 mm, its target 1.8-2.9 mm; 3.7's
/// target 1.0-1.2 mm. `None`: the scene has no formation or target, and its summary must
/// say so (`null`), not carry a figure nobody checks.
fn bounds(stem: &str) -> (Option<f64>, Option<f64>) {
    match stem {
        "3.7-single-robot-obstacle-lab" => (None, Some(0.003)),
        "4.7-four-robot-square-lab" => (Some(0.007), None),
        "5.4-two-robot-collision-lab" => (Some(0.006), None),
        "5.8-two-robots-obstacle-target-lab" => (Some(0.015), Some(0.007)),
        _ => panic!("{stem} is not a lab experiment"),
    }
}

const LAB_SCENES: [&str; 4] = [
    "3.7-single-robot-obstacle-lab",
    "4.7-four-robot-square-lab",
    "5.4-two-robot-collision-lab",
    "5.8-two-robots-obstacle-target-lab",
];

fn check(stem: &str, rate: f64, network: SceneNetwork) {
    check_with(stem, rate, network, true);
}

fn check_with(stem: &str, rate: f64, network: SceneNetwork, fast_tracker: bool) {
    let mut scene = thesis_scene(stem);
    assert_eq!(
        scene.fidelity,
        Fidelity::Full,
        "{stem} runs at full fidelity by default"
    );
    assert!(scene.camera.fast_tracker, "{stem}: the fast tracker is the default");
    scene.camera.rate = rate;
    scene.network = network;
    scene.camera.fast_tracker = fast_tracker;
    let run = run_with(&scene, Fidelity::Full, false);
    let s = &run.summary;
    let what = format!("{stem} at {rate} Hz, network {network:?}, fast tracker {fast_tracker}");
    eprintln!(
        "{what}: formation {} target {} robots {} obstacles {} tracker {} network {}",
        s["final_formation"],
        s["target"],
        s["min_robot_distance"],
        s["min_obstacle_distance"],
        s["tracker"],
        s["network"]
    );
    assert_eq!(s["fidelity"], "full");
    assert_eq!(s["contacts"]["robot_robot"], 0, "{what}: {}", s["contacts"]);
    assert_eq!(s["contacts"]["robot_obstacle"], 0, "{what}: {}", s["contacts"]);
    let (formation, target) = bounds(stem);
    assert_eq!(
        formation.is_some(),
        scene.final_shape().is_some(),
        "{stem}: bounds table"
    );
    assert_eq!(target.is_some(), scene.target.is_some(), "{stem}: bounds table");
    assert_at_most(s, "final_formation", "error_m", formation, &what);
    if assert_at_most(s, "target", "final_distance_m", target, &what).is_some() {
        assert_eq!(s["target"]["reached"], true, "{what}: {}", s["target"]);
    }
    assert_margins(s, lab_margins(stem), &what);
    let frames = figure(s, "tracker.frames_tracked");
    assert!(
        (frames - rate * scene.duration).abs() <= 2.0,
        "{what}: {frames} frames tracked"
    );
    assert!(
        figure(s, "tracker.position_error_m.1") < 0.01,
        "{what}: {}",
        s["tracker"]
    );
    if network.loss > 0.0 {
        let lost = figure(s, "network.lost") / figure(s, "network.sent");
        assert!((0.03..0.07).contains(&lost), "{what}: {lost} of packets lost");
        assert!(figure(s, "network.mean_delay_s") >= 0.0499, "{what}: {}", s["network"]);
    }
}

/// One loop closed through the reference pipeline (the fast tracker is every full run's
/// default): the four-robot square and the obstacle-and-target run at 4 Hz over the lossy
/// network meet the same bounds.
#[test]
fn the_reference_tracker_closes_the_loop_too() {
    check_with("4.7-four-robot-square-lab", 4.0, LOSSY, false);
    check_with("5.8-two-robots-obstacle-target-lab", 4.0, LOSSY, false);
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
    assert!(figure(s, "tracker.position_error_m.1") < 0.005, "{tracker}");
    assert_eq!(s["contacts"]["robot_robot"], 0, "{}", s["contacts"]);
    // From 0.5 m to 0.55 m apart: the ring is within 3 cm of it after 8 s.
    assert!(figure(s, "final_formation.error_m") < 0.03, "{}", s["final_formation"]);
}
