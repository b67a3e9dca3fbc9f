//! Robots driven into walls, obstacles and each other stop against them without
//! tunnelling, at 1 kHz and at the coarsest physics step allowed (500 Hz: at 200 Hz the
//! saturated traction already pushes the chassis 13 mm into a wall); contacts are events.

use omni_twin::world::{ContactPhase, Party};
use omni_twin::{RobotProfile, TwinWorld};

/// Full-speed servo commands along body +y (wheel A drives +y).
const FORWARD: [f64; 3] = [20.0, -8.0, -8.0];

fn ntnu() -> RobotProfile {
    RobotProfile::built_in("ntnu-omni").unwrap()
}

/// Highest world y of the chassis outline of a robot at `(y, psi)`.
fn top(p: &RobotProfile, y: f64, psi: f64) -> f64 {
    let (s, c) = psi.sin_cos();
    p.chassis
        .outline
        .iter()
        .map(|v| y + s * v[0] + c * v[1])
        .fold(f64::MIN, f64::max)
}

/// Radius of the largest centred disc inside the chassis (m).
fn inradius(p: &RobotProfile) -> f64 {
    let o = &p.chassis.outline;
    (0..o.len())
        .map(|i| {
            let (a, b) = (o[i], o[(i + 1) % o.len()]);
            ((b[0] - a[0]) * a[1] - (b[1] - a[1]) * a[0]).abs() / (b[0] - a[0]).hypot(b[1] - a[1])
        })
        .fold(f64::MAX, f64::min)
}

/// Regression: at 500 Hz a robot that turned while sliding along the wall lost its contact
/// when an edge came parallel to the wall, and drove 13 mm into it, for some start points
/// a micrometre apart (before the robots' 1 mm contact skin). Several starts are tried.
#[test]
fn robot_stops_against_a_wall_without_tunnelling() {
    for (dt, x0) in [0.001, 0.002]
        .into_iter()
        .flat_map(|dt| [0.0, 2e-6, 1e-4, 1e-3].map(|x| (dt, x)))
    {
        let p = ntnu();
        let mut w = TwinWorld::new(dt);
        w.add_walls([-1.0, -1.0], [1.0, 0.5]);
        w.add_robot(&p, x0, 0.0, 0.0, [1.0; 3]);
        w.set_commands(0, FORWARD);
        let mut highest = f64::MIN;
        for _ in 0..(12.0 / dt) as usize {
            w.step();
            let s = w.state(0);
            highest = highest.max(top(&p, s.y, s.psi));
        }
        // The chassis may turn against the wall; its outline never crosses it.
        assert!(
            highest < 0.5 + 0.003,
            "dt {dt}, x0 {x0}: the chassis reached y = {highest}, the wall is at 0.5"
        );
        assert!(highest > 0.5 - 0.01, "dt {dt}: it got there: {highest}");
        let events = w.take_events();
        let hit = events
            .iter()
            .find(|e| e.phase == ContactPhase::Started && e.b == Party::Wall)
            .expect("a wall contact");
        assert_eq!(hit.a, Party::Robot(0));
        let open = w.open_contacts();
        assert!(
            open.iter().any(|e| e.b == Party::Wall && e.peak_force_n > 1.0),
            "pressed against the wall: {open:?}"
        );
        assert!(hit.impact_speed > 0.01 && hit.impact_speed < 0.1, "{hit:?}");
    }
}

#[test]
fn robot_stops_against_an_obstacle() {
    for dt in [0.001, 0.002] {
        let p = ntnu();
        let mut w = TwinWorld::new(dt);
        w.add_obstacle(0.0, 0.6, 0.1);
        w.add_robot(&p, 0.0, 0.0, 0.0, [1.0; 3]);
        w.set_commands(0, FORWARD);
        let mut closest = f64::MAX;
        for _ in 0..(12.0 / dt) as usize {
            w.step();
            let s = w.state(0);
            closest = closest.min(s.x.hypot(s.y - 0.6));
        }
        // The top edge (0.087 m from the centre along the wheel-A axis... here +y meets a
        // vertex region at 0.136 m) keeps the centre well outside the disc.
        assert!(closest > 0.1 + 0.08, "dt {dt}: {closest}");
        let e = w.take_events();
        assert!(
            e.iter().any(|e| e.a == Party::Robot(0) && e.b == Party::Obstacle(0)),
            "{e:?}"
        );
    }
}

#[test]
fn two_robots_pushed_head_on_do_not_pass_through_each_other() {
    for dt in [0.001, 0.002] {
        let p = ntnu();
        let mut w = TwinWorld::new(dt);
        w.add_robot(&p, 0.0, -0.4, 0.0, [1.0; 3]);
        w.add_robot(&p, 0.0, 0.4, std::f64::consts::PI, [1.0; 3]);
        w.set_commands(0, FORWARD);
        w.set_commands(1, FORWARD);
        let (mut closest, mut swapped) = (f64::MAX, false);
        for _ in 0..(15.0 / dt) as usize {
            w.step();
            let (a, b) = (w.state(0), w.state(1));
            closest = closest.min((b.x - a.x).hypot(b.y - a.y));
            swapped |= b.y < a.y;
        }
        // Convex chassis overlap as soon as their inscribed discs do.
        let floor = 2.0 * inradius(&p);
        assert!(
            closest > floor - 0.005,
            "dt {dt}: centres {closest} m apart, chassis need {floor}"
        );
        // Nose to nose is unstable: the robots may slide round each other, never through.
        let _ = swapped;
        let mut e = w.take_events();
        e.extend(w.open_contacts());
        let peak = e
            .iter()
            .filter(|e| e.a == Party::Robot(0) && e.b == Party::Robot(1))
            .map(|e| e.peak_force_n)
            .fold(0.0, f64::max);
        assert!(peak > 1.0, "dt {dt}: the robots pushed each other: peak {peak} N");
    }
}

/// A robot clear of everything is stepped outside rapier's solver; it is handed to rapier
/// before it reaches the wall and taken out again once it has backed away.
#[test]
fn robots_near_something_are_stepped_by_rapier_and_the_others_outside_it() {
    let p = ntnu();
    let mut w = TwinWorld::new(0.001);
    w.add_walls([-1.0, -1.0], [1.0, 0.5]);
    w.add_robot(&p, 0.0, 0.0, 0.0, [1.0; 3]);
    w.step();
    assert!(w.is_free(0), "1 m from every wall");
    w.set_commands(0, FORWARD);
    let mut engaged_at = None;
    for _ in 0..8000 {
        w.step();
        let s = w.state(0);
        if !w.is_free(0) && engaged_at.is_none() {
            engaged_at = Some(top(&p, s.y, s.psi));
        }
    }
    let gap = 0.5 - engaged_at.expect("handed to rapier before the wall");
    assert!(gap > 0.0 && gap < 0.06, "handed over {gap} m from the wall");
    let events = w.take_events();
    assert!(
        events.iter().any(|e| e.b == Party::Wall),
        "rapier stopped it at the wall"
    );
    w.set_commands(0, [-20.0, 8.0, 8.0]);
    for _ in 0..5000 {
        w.step();
    }
    assert!(w.state(0).y < 0.0 && w.is_free(0), "{:?}", w.state(0));
}
