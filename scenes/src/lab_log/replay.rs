//! Replays a lab run three ways from its first camera pose: through the twin (the logged
//! wheel commands into the profile's actuators, traction and rapier: `dynamic` fidelity's
//! world), kinematically (the commanded body velocity integrated), and by wheel odometry
//! (the logged encoder angles through the forward kinematics).

use super::lab_run::LabRun;
use omni_controllers::Pose2;
use omni_controllers::geometry::wrap_angle;
use omni_twin::profile::{ActuatorParams, RobotProfile};
use omni_twin::traction::wheel_geometry;
use omni_twin::world::TwinWorld;

/// Physics step of a replay (s); the DC motor substeps itself within it.
pub const REPLAY_STEP: f64 = 0.005;

/// A predicted trajectory at the run's samples, from the first camera pose on.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    /// Index of the run's first sample it covers.
    pub start: usize,
    /// Pose at each sample from `start` on.
    pub poses: Vec<Pose2>,
    /// Wheel shaft speeds (rad/s) at each sample, where the predictor has them.
    pub shaft_speeds: Vec<[f64; 3]>,
}

/// Why a run cannot be replayed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReplayError {
    /// No camera pose to start from.
    #[error("no camera pose in the log: the replay starts from the first one")]
    NoCameraPose,
    /// The profile's actuators take commands the log does not have.
    #[error("the profile has servos but the log has no servo commands")]
    NoServoCommands,
}

/// The twin's trajectory: the logged commands drive `profile`'s wheels.
pub fn twin(run: &LabRun, profile: &RobotProfile) -> Result<Trajectory, ReplayError> {
    let (start, p0) = run.first_pose().ok_or(ReplayError::NoCameraPose)?;
    twin_from(run, profile, start, p0)
}

/// [`twin`] from sample `start` at pose `p0`: also for logs without a camera (the motor
/// identification runs, where only the wheel speeds matter).
pub fn twin_from(run: &LabRun, profile: &RobotProfile, start: usize, p0: Pose2) -> Result<Trajectory, ReplayError> {
    let servo = matches!(profile.actuator, ActuatorParams::Servo(_));
    let mut world = TwinWorld::new(REPLAY_STEP);
    world.add_robot(profile, p0.x, p0.y, p0.psi, [1.0; 3]);
    let t0 = run.samples[start].t;
    let mut out = Trajectory {
        start,
        ..Default::default()
    };
    for (i, s) in run.samples.iter().enumerate().skip(start) {
        // Step up to this sample's time, under the previous sample's commands.
        while world.time() + REPLAY_STEP / 2.0 <= s.t - t0 {
            world.step();
        }
        let st = world.state(0);
        out.poses.push(Pose2::new(st.x, st.y, st.psi));
        out.shaft_speeds.push(world.wheels(0).map(|w| w.actuator.shaft_speed));
        let command = if servo {
            s.servo_commands.ok_or(ReplayError::NoServoCommands)?
        } else {
            s.shaft_commands
        };
        world.set_commands(0, command);
        if i + 1 == run.samples.len() {
            break;
        }
    }
    Ok(out)
}

/// The commanded body velocity integrated exactly as commanded (robot frame).
pub fn kinematic(run: &LabRun) -> Result<Trajectory, ReplayError> {
    let (start, p0) = run.first_pose().ok_or(ReplayError::NoCameraPose)?;
    Ok(dead_reckon(run, start, p0, |a, b| {
        let dt = b.t - a.t;
        let [vx, vy, r] = a.body_command;
        Some([vx * dt, vy * dt, r * dt])
    })
    .expect("every step has a command"))
}

/// Integrates robot-frame displacements between consecutive samples from `p0` at `start`;
/// `None` where a step has none.
fn dead_reckon(
    run: &LabRun,
    start: usize,
    p0: Pose2,
    step: impl Fn(&super::LabSample, &super::LabSample) -> Option<[f64; 3]>,
) -> Option<Trajectory> {
    let mut p = p0;
    let mut out = Trajectory {
        start,
        ..Default::default()
    };
    out.poses.push(p);
    for w in run.samples[start..].windows(2) {
        p = advance(p, step(&w[0], &w[1])?);
        out.poses.push(p);
    }
    Some(out)
}

/// Moves `p` by a robot-frame displacement (dx, dy, dpsi), along the arc's mid heading.
fn advance(p: Pose2, d: [f64; 3]) -> Pose2 {
    let mid = p.psi + d[2] / 2.0;
    let (s, c) = mid.sin_cos();
    Pose2::new(
        p.x + c * d[0] - s * d[1],
        p.y + s * d[0] + c * d[1],
        wrap_angle(p.psi + d[2]),
    )
}

/// Wheel odometry: encoder angle increments through the forward kinematics of `profile`'s
/// wheels; `None` when the log has no encoders.
pub fn odometry(run: &LabRun, profile: &RobotProfile) -> Option<Trajectory> {
    let (start, p0) = run.first_pose()?;
    let wheels = wheel_geometry(&profile.wheels);
    // Rim speed of wheel i = d_i . v + (p_i x d_i) w: invert that 3x3 map.
    let m = nalgebra::Matrix3::from_fn(|i, k| match k {
        0 => wheels[i].drive[0],
        1 => wheels[i].drive[1],
        _ => wheels[i].position[0] * wheels[i].drive[1] - wheels[i].position[1] * wheels[i].drive[0],
    });
    let inverse = m.try_inverse()?;
    let r = profile.wheels.radius;
    dead_reckon(run, start, p0, |a, b| {
        let (a, b) = (a.wheel_angles?, b.wheel_angles?);
        let d = inverse * nalgebra::Vector3::from_fn(|i, _| (b[i] - a[i]) * r);
        Some([d[0], d[1], d[2]])
    })
}
