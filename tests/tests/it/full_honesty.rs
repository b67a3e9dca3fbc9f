//! The `full` fidelity is honest: the robots know only what the camera and tracker tell
//! them. Each robot starts believing it is 18 cm from where it truly is. With the camera
//! on, the first frames correct the belief and the mission succeeds in truth; with every
//! frame lost, no pose ever arrives, the observers dead-reckon from the wrong start, and
//! the robots end where they believe the target is, 18 cm from where it really is.

use omni_controllers::base_drive::BaseDrive;
use omni_controllers::controller::ControlledRobot;
use omni_controllers::{Agent, Pose2};
use omni_runner::runner::robot::{Controller, RobotIndex};
use omni_runner::runner::{Fidelity, build_app, run_to_end, true_states};
use omni_tests::thesis_scene;

const OFFSET: [f64; 2] = [0.15, 0.1];

/// (worst |belief - truth| at the end, robot 1's true distance to the target).
fn run(blind: bool) -> (f64, f64) {
    let mut scene = thesis_scene("5.8-two-robots-obstacle-target-lab").for_dynamic();
    if blind {
        // Past what a scene file may say (drop_probability < 1): every frame is lost.
        scene.camera.degradations.drop_probability = 1.0;
    }
    let mut app = build_app(&scene, Fidelity::Full, None).unwrap();
    let mut q = app.world_mut().query::<(&RobotIndex, &mut Controller)>();
    for (i, mut c) in q.iter_mut(app.world_mut()) {
        let p = scene.robots[i.0].pose;
        let wrong = Pose2::new(p.x + OFFSET[0], p.y + OFFSET[1], p.psi);
        let agent = Agent::new(scene.agents[i.0].clone(), wrong, 0.0).unwrap();
        let base = BaseDrive::of(&scene.agents[i.0]).unwrap();
        c.robot = ControlledRobot::new(i.0, Box::new(agent), base);
    }
    run_to_end(&mut app, |_| {});
    let truth = true_states(app.world_mut());
    let mut q = app.world_mut().query::<(&RobotIndex, &Controller)>();
    let worst = q
        .iter(app.world())
        .map(|(i, c)| {
            let m = c.robot.controller().last_message();
            (m.position[0] - truth[i.0].x).hypot(m.position[1] - truth[i.0].y)
        })
        .fold(0.0, f64::max);
    let t = scene.target.as_ref().unwrap().position;
    (worst, (truth[0].x - t.x).hypot(truth[0].y - t.y))
}

#[test]
fn robots_know_only_what_the_camera_tells_them() {
    let (seeing, seeing_miss) = run(false);
    let (blind, blind_miss) = run(true);
    eprintln!(
        "belief error at the end: {seeing:.4} m with the camera (target missed by {seeing_miss:.4} m), \
         {blind:.4} m blind (target missed by {blind_miss:.4} m)"
    );
    let offset = OFFSET[0].hypot(OFFSET[1]);
    assert!(seeing < 0.01, "the camera corrects the belief: {seeing} m");
    assert!(
        seeing_miss < 0.05,
        "and the target is reached in truth: {seeing_miss} m"
    );
    assert!(
        (blind - offset).abs() < 0.03,
        "blind, the belief keeps its start error: {blind} m"
    );
    assert!(
        blind_miss > offset - 0.03,
        "blind, the robot misses the real target: {blind_miss} m"
    );
}
