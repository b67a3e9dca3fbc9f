//! Calibration of the `ntnu-omni` profile in the rapier world: top speed, dead band, servo
//! lag, rotation, and speed against direction, from wheel commands alone.

use omni_twin::TwinWorld;
use omni_twin::profile::{ActuatorParams, RobotProfile};
use omni_twin::servo_table::ServoTable;

fn ntnu() -> (RobotProfile, ServoTable, f64) {
    let p = RobotProfile::built_in("ntnu-omni").unwrap();
    let ActuatorParams::Servo(s) = &p.actuator else {
        panic!("servo profile")
    };
    (p.clone(), ServoTable::new(s.curve.clone()).unwrap(), s.time_constant)
}

/// The command giving `speed` (rad/s), by bisection on the physical table.
fn command_for(t: &ServoTable, speed: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 20.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if t.speed(mid, 1.0) < speed.abs() {
            lo = mid
        } else {
            hi = mid
        }
    }
    hi.copysign(speed)
}

/// Wheel commands for body velocity direction `theta` (rad) at full speed, or a yaw rate.
fn commands(p: &RobotProfile, t: &ServoTable, theta: f64, scale: f64) -> [f64; 3] {
    let w: [f64; 3] = p.wheels.angles_deg.map(|a| (theta - a.to_radians()).sin());
    let peak = w.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    w.map(|x| command_for(t, 4.8 * scale * x / peak))
}

fn run(world: &mut TwinWorld, seconds: f64) {
    for _ in 0..(seconds / world.dt()).round() as usize {
        world.step();
    }
}

#[test]
fn saturated_straight_line_settles_within_5_percent_of_85_mm_s() {
    let (p, t, _) = ntnu();
    let mut w = TwinWorld::new(0.001);
    w.add_robot(&p, 0.0, 0.0, 0.0, [1.0; 3]);
    w.set_commands(0, commands(&p, &t, std::f64::consts::FRAC_PI_2, 1.0));
    run(&mut w, 1.0);
    let s = w.state(0);
    let speed = s.vx.hypot(s.vy);
    eprintln!("saturated straight line: {speed:.5} m/s");
    assert!((speed - 0.085).abs() < 0.05 * 0.085, "{speed} m/s");
}

#[test]
fn below_the_dead_band_the_robot_does_not_move() {
    let (p, _, _) = ntnu();
    let mut w = TwinWorld::new(0.001);
    w.add_robot(&p, 0.0, 0.0, 0.0, [1.0; 3]);
    w.set_commands(0, [3.9, -3.9, 3.9]);
    run(&mut w, 2.0);
    let s = w.state(0);
    assert!(s.x.abs() < 1e-9 && s.y.abs() < 1e-9 && s.psi.abs() < 1e-9, "{s:?}");
}

#[test]
fn command_step_reaches_63_percent_at_the_servo_time_constant() {
    let (p, t, tau) = ntnu();
    let mut w = TwinWorld::new(0.001);
    w.add_robot(&p, 0.0, 0.0, 0.0, [1.0; 3]);
    w.set_commands(0, commands(&p, &t, 0.3, 1.0));
    let mut speeds = Vec::new();
    for _ in 0..1000 {
        w.step();
        let s = w.state(0);
        speeds.push(s.vx.hypot(s.vy));
    }
    let steady = speeds[999];
    let at_tau = speeds[(tau / 0.001).round() as usize - 1];
    let frac = at_tau / steady;
    eprintln!("step response: {frac:.3} of steady speed at tau = {tau} s");
    // Traction adds a few milliseconds of its own lag on top of the servo's.
    assert!((frac - 0.632).abs() < 0.04, "{:.3} of steady at tau = {tau} s", frac);
}

#[test]
fn pure_rotation_at_the_allocated_yaw_rate() {
    let (p, t, _) = ntnu();
    let mut w = TwinWorld::new(0.001);
    w.add_robot(&p, 0.0, 0.0, 0.0, [1.0; 3]);
    w.set_commands(0, [10.0; 3]);
    run(&mut w, 1.0);
    let s = w.state(0);
    let expected = t.speed(10.0, 1.0) * p.wheels.radius / p.wheels.centre_to_wheel;
    eprintln!("pure rotation: {:.4} rad/s, allocation predicts {expected:.4}", s.r);
    assert!((s.r - expected).abs() < 0.02 * expected, "{} vs {expected} rad/s", s.r);
    assert!(s.x.hypot(s.y) < 1e-3, "turns on the spot: {s:?}");
}

#[test]
fn travel_speed_against_direction_follows_the_geometry() {
    let (p, t, _) = ntnu();
    // Measured: speed within 0.125 % of the geometry's (docs/physics.md), held to 2.4 times
    // that; the direction of travel is the commanded one to rounding (0.0000 deg), held to
    // 0.01 deg.
    const SPEED: f64 = 0.003;
    const DIRECTION_DEG: f64 = 0.01;
    let (mut worst, mut worst_dir) = (0.0f64, 0.0f64);
    for deg in (0..360).step_by(15) {
        let theta = (deg as f64).to_radians();
        let mut w = TwinWorld::new(0.001);
        w.add_robot(&p, 0.0, 0.0, 0.0, [1.0; 3]);
        w.set_commands(0, commands(&p, &t, theta, 1.0));
        run(&mut w, 0.8);
        let s = w.state(0);
        let speed = s.vx.hypot(s.vy);
        let peak = p
            .wheels
            .angles_deg
            .iter()
            .map(|a| (theta - a.to_radians()).sin().abs())
            .fold(0.0, f64::max);
        let predicted = 4.8 * p.wheels.radius / peak;
        worst = worst.max((speed - predicted).abs() / predicted);
        assert!(
            (speed - predicted).abs() < SPEED * predicted,
            "{deg} deg: {speed} vs {predicted}"
        );
        let dir = s.vy.atan2(s.vx);
        let off = (dir - theta).sin().asin().to_degrees().abs();
        worst_dir = worst_dir.max(off);
        assert!(off < DIRECTION_DEG, "{deg} deg: heading of travel {}", dir.to_degrees());
    }
    eprintln!(
        "speed against direction: worst relative deviation from the geometry {worst:.5}, \
         direction {worst_dir:.4} deg"
    );
}

#[test]
fn robotino_follows_a_body_velocity_through_its_speed_loops() {
    let p = RobotProfile::built_in("robotino").unwrap();
    let mut w = TwinWorld::new(0.001);
    w.add_robot(&p, 0.0, 0.0, 0.0, [1.0; 3]);
    // Wheel speeds for 0.2 m/s along body x (the study's inverse kinematics).
    let omega = p
        .wheels
        .angles_deg
        .map(|a| -a.to_radians().sin() * 0.2 / p.wheels.radius);
    w.set_commands(0, omega);
    run(&mut w, 2.0);
    let s = w.state(0);
    eprintln!(
        "robotino at 0.2 m/s commanded: {:.4} m/s, heading of travel {:.2} deg",
        s.vx.hypot(s.vy),
        s.vy.atan2(s.vx).to_degrees()
    );
    assert!((s.vx - 0.2).abs() < 0.01 && s.vy.abs() < 0.01, "{s:?}");
    let wheels = w.wheels(0);
    assert!(
        wheels
            .iter()
            .all(|x| x.actuator.voltage.abs() < 24.0 && x.actuator.current.abs() < 5.0),
        "{wheels:?}"
    );
}

#[test]
fn servo_variation_is_drawn_per_servo_and_changes_the_motion() {
    let (p, t, _) = ntnu();
    let run_with = |gains: [f64; 3]| {
        let mut w = TwinWorld::new(0.001);
        w.add_robot(&p, 0.0, 0.0, 0.0, gains);
        w.set_commands(0, commands(&p, &t, 0.0, 0.8));
        run(&mut w, 2.0);
        w.state(0)
    };
    let (nominal, uneven) = (run_with([1.0; 3]), run_with([1.1, 0.9, 1.0]));
    assert!((nominal.psi).abs() < 1e-6, "nominal servos keep the heading");
    assert!(
        (uneven.x - nominal.x).hypot(uneven.y - nominal.y) > 0.005,
        "uneven servos drift: {uneven:?}"
    );
}
