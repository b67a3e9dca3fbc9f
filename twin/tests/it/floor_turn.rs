//! The floor's turn rate (`floor.turn_rate`, what `floor.turn_spread` draws per run) turns
//! a robot at that rate whatever its drive does, clear of everything and in rapier alike.

use omni_twin::{RobotProfile, TwinWorld};

/// Heading gained from 1 s to 5 s (rad) by a robotino held at `commands` with the floor's
/// `turn_rate` (rad/s), `near_wall` putting it inside rapier's solver.
fn turned(turn_rate: f64, commands: [f64; 3], near_wall: bool) -> f64 {
    let mut p = RobotProfile::built_in("robotino").unwrap();
    p.floor.turn_rate = turn_rate;
    let mut w = TwinWorld::new(0.001);
    if near_wall {
        // 2 cm beside the chassis: close enough to be engaged, never touched.
        w.add_walls([-1.0, -1.0], [0.205, 1.0]);
    }
    w.add_robot(&p, 0.0, 0.0, 0.0, [1.0; 3]);
    w.set_commands(0, commands);
    let mut psi = 0.0;
    for i in 0..5000 {
        w.step();
        if i == 999 {
            psi = w.state(0).psi;
        }
    }
    assert_eq!(w.is_free(0), !near_wall);
    w.state(0).psi - psi
}

#[test]
fn a_robot_at_rest_turns_at_the_floors_turn_rate() {
    for near_wall in [false, true] {
        let got = turned(0.05, [0.0; 3], near_wall) / 4.0;
        // The rims meet the floor at the rate's speed with nothing to slip against but
        // the chassis' inertia, gone after the first second: within 0.1 % (measured 3e-5).
        assert!((got / 0.05 - 1.0).abs() < 1e-3, "near wall {near_wall}: {got} rad/s");
        assert_eq!(turned(0.0, [0.0; 3], near_wall), 0.0, "no rate, no turn");
    }
}

#[test]
fn a_driving_robot_turns_by_the_rate_more_than_without_it() {
    // Wheel 2 (at 180 deg) still, 1 and 3 opposite: a straight line along the body's x axis.
    let drive = [-3.0, 0.0, 3.0];
    let straight = turned(0.0, drive, false);
    let with = turned(-0.02, drive, false);
    assert!(straight.abs() < 1e-3, "{straight}");
    // The twist (v, 0, rate) meets every wheel's rim speed with no slip, so the rate comes
    // through whole: within 0.1 % (measured 1e-7).
    assert!(
        ((with - straight) / (-0.08) - 1.0).abs() < 1e-3,
        "{with} against {straight}"
    );
}
