//! The example scenes a new user starts from (`scenes/examples`: the first scene of
//! `docs/scenes.md`, a hexagon led past obstacles, two triangles crossing through each
//! other), with the defaults a new scene gets, at every fidelity and ten seeds (two below
//! full, where the seed draws nothing: checked): no pair
//! closer than `d_c` less 5 mm, no robot closer to an obstacle than `d_o` less 5 mm, no
//! contact, the target reached; the hexagon at rest holds its shape to a millimetre with
//! no robot's command changing its sign. Checked on `summary.json` and `poses.csv`.

use omni_controllers::Vec2;
use omni_scenes::Scene;
use omni_tests::{Fidelity, RunArtifacts, min_obstacle_distance, min_robot_distance, repo_root, run_with};
use rayon::prelude::*;

/// How far a safety distance may be breached (m): the camera's and the servos' lag.
const BREACH: f64 = 0.005;

const SEEDS: std::ops::Range<u64> = 1..11;

fn example(stem: &str) -> Scene {
    Scene::load(&repo_root().join("scenes/examples").join(format!("{stem}.toml"))).unwrap_or_else(|e| panic!("{e}"))
}

/// Every run of `stem` at every fidelity and seed, checked; the runs, for more checks.
fn every_run_is_safe(stem: &str) -> Vec<(Fidelity, u64, RunArtifacts)> {
    let base = example(stem);
    // Below full fidelity the seed draws nothing in these scenes (no camera, network or
    // faults): two seeds stand for all ten, and must give the same poses.
    let plan: Vec<(Fidelity, u64)> = [
        (Fidelity::Kinematic, 1..3),
        (Fidelity::Dynamic, 1..3),
        (Fidelity::Full, SEEDS),
    ]
    .into_iter()
    .flat_map(|(f, seeds)| seeds.map(move |s| (f, s)))
    .collect();
    let runs: Vec<_> = plan
        .into_par_iter()
        .map(|(fidelity, seed)| {
            let mut scene = base.clone();
            scene.seed = seed;
            (fidelity, seed, run_with(&scene, fidelity, false))
        })
        .collect();
    for pair in runs.windows(2).filter(|w| w[0].0 == w[1].0 && w[0].0 != Fidelity::Full) {
        assert!(
            pair[0].2.poses == pair[1].2.poses,
            "{stem} {}: seeds {} and {} differ, so every seed needs its run",
            pair[0].0.name(),
            pair[0].1,
            pair[1].1
        );
    }
    for (fidelity, seed, run) in &runs {
        let what = format!("{stem} {} seed {seed}", fidelity.name());
        let s = &run.summary;
        if let Some(d_c) = base.collision_distance() {
            let closest = min_robot_distance(&run.poses);
            assert!(
                closest >= d_c - BREACH,
                "{what}: robots {closest:.4} m apart, d_c {d_c}"
            );
        }
        if let Some(d_o) = base.obstacle_distance() {
            let obstacles: Vec<[f64; 2]> = base.obstacles.iter().map(|o| [o.position.x, o.position.y]).collect();
            let closest = min_obstacle_distance(&run.poses, &obstacles);
            assert!(
                closest >= d_o - BREACH,
                "{what}: {closest:.4} m from an obstacle, d_o {d_o}"
            );
        }
        if *fidelity != Fidelity::Kinematic {
            for kind in ["robot_robot", "robot_obstacle", "robot_wall"] {
                assert_eq!(s["contacts"][kind], 0, "{what}: {kind} contacts: {}", s["contacts"]);
            }
        }
        if base.target.is_some() {
            assert_eq!(s["target"]["reached"], true, "{what}: {}", s["target"]);
        }
    }
    runs
}

#[test]
fn the_first_scene_is_safe_and_reaches_its_target_at_every_fidelity_and_seed() {
    every_run_is_safe("first-scene");
}

#[test]
fn two_triangles_crossing_keep_d_c_with_many_robots_close_at_once() {
    let runs = every_run_is_safe("crossing-triangles");
    for (fidelity, seed, run) in &runs {
        let error = run.summary["final_formation"]["error_m"].as_f64().unwrap();
        assert!(
            error < 0.005,
            "{} seed {seed}: the triangles end {error:.4} m off their shape",
            fidelity.name()
        );
    }
}

/// Regression: the thesis' task pulled resting neighbours (0.498 m apart, inside the
/// 0.525 m sensing range) towards `d_c` at full speed, and the trailing robots' sideways
/// commands flipped sign every tick.
#[test]
fn the_hexagon_passes_its_obstacles_and_rests_without_chatter() {
    let scene = example("hexagon-past-obstacles");
    let runs = every_run_is_safe("hexagon-past-obstacles");
    let (_, shape) = scene.final_shape().unwrap();
    let graph = &scene.formation.as_ref().unwrap().graph;
    for (fidelity, seed, run) in runs.iter().filter(|r| r.0 != Fidelity::Full) {
        let what = format!("{} seed {seed}", fidelity.name());
        let end = run.last_time();
        // The shape at every logged instant of the last 20 s, from the true poses.
        let mut worst: f64 = 0.0;
        for k in 0..=40 {
            // Logged to the microsecond: the instants as poses.csv writes them.
            let t = ((end - 20.0 + k as f64 * 0.5) * 1e6).round() / 1e6;
            let x: Vec<Vec2> = run.positions_at(t).iter().map(|p| Vec2::from(*p)).collect();
            worst = worst.max(shape.error(graph, &x));
        }
        assert!(worst < 0.001, "{what}: formation error up to {worst:.5} m at rest");
        for (robot, flips) in command_sign_flips(run, end - 20.0) {
            assert_eq!(
                flips, 0,
                "{what}: robot {robot}'s command changed sign {flips} times at rest"
            );
        }
    }
    // Through the camera the shape rests within the tracker's millimetres.
    for (_, seed, run) in runs.iter().filter(|r| r.0 == Fidelity::Full) {
        let error = run.summary["final_formation"]["tail_max_error_m"].as_f64().unwrap();
        assert!(error < 0.005, "full seed {seed}: {error:.4} m over the last tenth");
    }
}

/// Per robot (from 1), how often a component of its commanded velocity changed sign from
/// `from` (s) on, in `agents.csv`.
fn command_sign_flips(run: &RunArtifacts, from: f64) -> Vec<(usize, usize)> {
    let text = std::fs::read_to_string(run.file("agents.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, robot, vx, vy) = (col("t"), col("robot"), col("vx"), col("vy"));
    let mut last: std::collections::BTreeMap<usize, [f64; 2]> = Default::default();
    let mut flips: std::collections::BTreeMap<usize, usize> = Default::default();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        if f[t].parse::<f64>().unwrap() < from {
            continue;
        }
        let r: usize = f[robot].parse().unwrap();
        let v = [f[vx].parse::<f64>().unwrap(), f[vy].parse::<f64>().unwrap()];
        let count = flips.entry(r).or_default();
        if let Some(p) = last.insert(r, v) {
            *count += (0..2).filter(|&k| p[k] * v[k] < 0.0).count();
        }
    }
    flips.into_iter().collect()
}
