//! Every thesis scene in `dynamic` fidelity (rapier chassis, traction, servos) ends with
//! the kinematic outcomes: formation within 2 cm, no robot-robot or robot-obstacle
//! contact events, targets reached, mission states as in kinematic mode. The scenes with
//! point-agent distances say in their `[dynamic]` table what they use with bodies. The lab
//! experiments keep the safety margins of [`omni_tests::lab_margins`].

use omni_controllers::Vec2;
use omni_tests::{Fidelity, RunArtifacts, assert_margins, lab_margins, run_with, thesis_scene};

fn check(stem: &str) -> RunArtifacts {
    let scene = thesis_scene(stem);
    let run = run_with(&scene, Fidelity::Dynamic, false);
    let s = &run.summary;
    assert_eq!(s["fidelity"], "dynamic");
    let contacts = &s["contacts"];
    assert_eq!(contacts["robot_robot"], 0, "{stem}: {contacts}");
    assert_eq!(contacts["robot_obstacle"], 0, "{stem}: {contacts}");
    let rows = std::fs::read_to_string(run.file("contacts.csv")).unwrap();
    assert_eq!(
        rows.lines().count(),
        1,
        "{stem}: contacts.csv has only its header: {rows}"
    );
    let end = run.positions_at(run.last_time());
    if let Some((name, shape)) = scene.final_shape() {
        let x: Vec<Vec2> = end.iter().map(|p| Vec2::from(*p)).collect();
        let err = shape.error(&scene.formation.as_ref().unwrap().graph, &x);
        assert!(err < 0.02, "{stem}: formation '{name}' error {err:.4} m");
    }
    if scene.target.is_some() {
        assert_eq!(s["target"]["reached"], true, "{stem}: {}", s["target"]);
    }
    if stem.ends_with("-lab") {
        // The lab experiments keep their safety distances by the margins they keep at full
        // fidelity (the bodies and drives are the same; only the sensing differs).
        assert_margins(s, lab_margins(stem), &format!("{stem} at dynamic fidelity"));
    }
    let wheels = std::fs::read_to_string(run.file("wheels.csv")).unwrap();
    assert!(
        wheels.starts_with("t,robot,wheel,command,shaft_speed,slip"),
        "wheel states logged"
    );
    run
}

#[test]
fn dynamic_3_6() {
    check("3.6-single-agent-obstacle");
}

#[test]
fn dynamic_3_7() {
    check("3.7-single-robot-obstacle-lab");
}

#[test]
fn dynamic_4_6_1() {
    check("4.6.1-ring-square");
}

#[test]
fn dynamic_4_6_2() {
    check("4.6.2-full-square");
}

#[test]
fn dynamic_4_7() {
    check("4.7-four-robot-square-lab");
}

#[test]
fn dynamic_5_3() {
    check("5.3-two-agent-collision");
}

#[test]
fn dynamic_5_4() {
    check("5.4-two-robot-collision-lab");
}

#[test]
fn dynamic_5_7() {
    assert_eq!(
        check("5.7-four-agents-obstacles-mission").mission_states(),
        ["init", "move"]
    );
}

#[test]
fn dynamic_5_8() {
    assert_eq!(
        check("5.8-two-robots-obstacle-target-lab").mission_states(),
        ["init", "move"]
    );
}

#[test]
fn dynamic_6() {
    assert_eq!(
        check("6-search-and-rescue").mission_states(),
        ["init", "move", "init-search", "search", "enclose"]
    );
}

#[test]
fn dynamic_runs_repeat_byte_for_byte() {
    let scene = thesis_scene("5.8-two-robots-obstacle-target-lab");
    let (a, b) = (
        run_with(&scene, Fidelity::Dynamic, false),
        run_with(&scene, Fidelity::Dynamic, false),
    );
    for f in ["poses.csv", "agents.csv", "wheels.csv", "contacts.csv"] {
        assert!(
            std::fs::read(a.file(f)).unwrap() == std::fs::read(b.file(f)).unwrap(),
            "{f} differs"
        );
    }
}
