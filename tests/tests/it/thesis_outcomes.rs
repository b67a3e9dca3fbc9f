//! Every thesis scene, with the thesis' speed saturation, ends as the thesis describes:
//! formations reached (link error < 1 cm), no pair closer than d_c - 1 cm, no robot
//! closer to an obstacle than d_o - 1 cm, targets reached; search and rescue passes
//! through its five states in order and ends enclosing the target. Checked on
//! `summary.json` and, independently, on `poses.csv`.

use omni_controllers::Vec2;
use omni_tests::{Fidelity, RunArtifacts, min_obstacle_distance, min_robot_distance, run_with, thesis_scene};

const TOLERANCE: f64 = 0.01;

/// What a thesis scene is to end with; each test names its scene's, so that a scene that
/// loses one (a formation, a target) fails rather than being checked less.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    /// Its final formation reached.
    Formation,
    /// No pair closer than `d_c`.
    Collision,
    /// No robot closer to an obstacle than `d_o`.
    Obstacle,
    /// Its target reached.
    Target,
}
use Outcome::*;

fn check(stem: &str, expected: &[Outcome]) -> RunArtifacts {
    let scene = thesis_scene(stem);
    let has = [
        (Formation, scene.final_shape().is_some()),
        (Collision, scene.collision_distance().is_some()),
        (Obstacle, scene.obstacle_distance().is_some()),
        (Target, scene.target.is_some()),
    ];
    let present: Vec<Outcome> = has.iter().filter(|h| h.1).map(|h| h.0).collect();
    assert_eq!(present, expected, "{stem}: the outcomes the scene has to check");
    let run = run_with(&scene, Fidelity::Kinematic, true);
    let s = &run.summary;
    assert!(
        run.file("trajectories.png").metadata().unwrap().len() > 10_000,
        "{stem}: figure written"
    );
    assert!(
        (run.last_time() - scene.duration).abs() < 1e-9,
        "{stem}: poses up to the end"
    );
    let end = run.positions_at(run.last_time());

    if let Some((name, shape)) = scene.final_shape() {
        let graph = &scene.formation.as_ref().unwrap().graph;
        let x: Vec<Vec2> = end.iter().map(|p| Vec2::from(*p)).collect();
        let err = shape.error(graph, &x);
        assert!(
            err < TOLERANCE,
            "{stem}: formation '{name}' error {err:.4} m from poses.csv"
        );
        let reported = s["final_formation"]["error_m"].as_f64().unwrap();
        assert!(
            (reported - err).abs() < 3e-6,
            "{stem}: summary agrees with poses.csv (written to 1e-6 m)"
        );
    }
    let closest = min_robot_distance(&run.poses);
    if let Some(d_c) = scene.collision_distance() {
        assert!(
            closest >= d_c - TOLERANCE,
            "{stem}: robots came {closest:.4} m close, d_c = {d_c}"
        );
        let reported = s["min_robot_distance"]["distance_m"].as_f64().unwrap();
        assert!(
            reported <= closest + 2e-6,
            "{stem}: the summary sees every step, poses.csv every 10 ms"
        );
    }
    if let Some(d_o) = scene.obstacle_distance() {
        let obstacles: Vec<[f64; 2]> = scene.obstacles.iter().map(|o| [o.position.x, o.position.y]).collect();
        let closest = min_obstacle_distance(&run.poses, &obstacles);
        assert!(
            closest >= d_o - TOLERANCE,
            "{stem}: a robot came {closest:.4} m from an obstacle, d_o = {d_o}"
        );
    }
    if let Some(t) = &scene.target {
        assert_eq!(s["target"]["reached"], true, "{stem}: target reached: {}", s["target"]);
        let from = if s["target"]["measured_from"] == "formation centroid" {
            end.iter().map(|p| Vec2::from(*p)).sum::<Vec2>() / end.len() as f64
        } else {
            Vec2::from(end[0])
        };
        let d = (from - t.position).norm();
        assert!(d <= t.tolerance, "{stem}: {d:.4} m from the target in poses.csv");
    }
    run
}

#[test]
fn single_agent_obstacle_3_6() {
    let run = check("3.6-single-agent-obstacle", &[Obstacle, Target]);
    assert_eq!(run.mission_states(), ["run"]);
}

#[test]
fn single_robot_obstacle_lab_3_7() {
    check("3.7-single-robot-obstacle-lab", &[Obstacle, Target]);
}

#[test]
fn ring_square_4_6_1() {
    check("4.6.1-ring-square", &[Formation]);
}

#[test]
fn full_square_4_6_2() {
    check("4.6.2-full-square", &[Formation]);
}

#[test]
fn four_robot_square_lab_4_7() {
    let run = check("4.7-four-robot-square-lab", &[Formation]);
    // No collision avoidance in chapter 4, yet the 0.3 m chassis never touch.
    assert!(min_robot_distance(&run.poses) > 0.3);
}

#[test]
fn two_agent_collision_5_3() {
    let run = check("5.3-two-agent-collision", &[Formation, Collision]);
    // The agents swapped sides: agent 1 ends 1 m to the right of agent 2.
    let end = run.positions_at(run.last_time());
    assert!((end[0][0] - end[1][0] - 1.0).abs() < TOLERANCE);
}

#[test]
fn two_robot_collision_lab_5_4() {
    check("5.4-two-robot-collision-lab", &[Formation, Collision]);
}

#[test]
fn four_agents_obstacles_mission_5_7() {
    let run = check(
        "5.7-four-agents-obstacles-mission",
        &[Formation, Collision, Obstacle, Target],
    );
    assert_eq!(run.mission_states(), ["init", "move"]);
}

#[test]
fn two_robots_obstacle_target_lab_5_8() {
    let run = check(
        "5.8-two-robots-obstacle-target-lab",
        &[Formation, Collision, Obstacle, Target],
    );
    assert_eq!(run.mission_states(), ["init", "move"]);
}

#[test]
fn search_and_rescue_6() {
    let run = check("6-search-and-rescue", &[Formation, Collision, Obstacle, Target]);
    assert_eq!(
        run.mission_states(),
        ["init", "move", "init-search", "search", "enclose"]
    );
    let times: Vec<f64> = run.summary["mission_states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["entered_s"].as_f64().unwrap())
        .collect();
    assert!(
        times.windows(2).all(|w| w[0] < w[1]),
        "states entered in increasing time: {times:?}"
    );
    // Enclosed: every robot on the 1 m circle around the target.
    let target = Vec2::new(18.0, 0.0);
    for (i, p) in run.positions_at(run.last_time()).iter().enumerate() {
        let r = (Vec2::from(*p) - target).norm();
        assert!(
            (r - 1.0).abs() < TOLERANCE,
            "robot {} is {r:.4} m from the target",
            i + 1
        );
    }
}
