//! The values a robot of the lab can take: a pose on its floor, speeds its wheels reach,
//! times within its run. A packet outside them is refused whoever sent it, so that a
//! buggy lab PC or controller never feeds the physics or a controller 10^308.

use super::message::Packet;

/// Headings and yaw angles beyond this (rad) are refused: a robot that turned 1600 times.
pub const MAX_ANGLE: f64 = 1e4;

/// Times this far before run time 0 (s) are still taken: a frame exposed as the run began.
pub const EARLIEST_S: f64 = 1.0;

/// What a packet's numbers must lie within.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValueRanges {
    /// Where a robot can be: x_min, y_min, x_max, y_max (m, floor frame).
    pub arena: [f64; 4],
    /// The fastest travel a robot commands or reports (m/s).
    pub max_speed: f64,
    /// The fastest turn (rad/s).
    pub max_yaw_rate: f64,
    /// The largest shaft speed (rad/s), commanded or measured.
    pub max_wheel_speed: f64,
    /// The largest servo command (the servo curve's units).
    pub max_servo_command: f64,
    /// The longest run (s): a later time, or a start that joins later, is refused.
    pub max_run_time_s: f64,
}

/// What one robot can reach, as its geometry and controller limits give it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reach {
    /// Wheel radius (m).
    pub wheel_radius: f64,
    /// Centre to wheel contact (m).
    pub centre_to_wheel: f64,
    /// The largest shaft speed its allocation commands (rad/s).
    pub max_shaft_speed: f64,
    /// Its controller's travel speed limit (m/s; infinite for none).
    pub speed_limit: f64,
    /// Its servo curve's largest command.
    pub max_servo_command: f64,
}

/// Beyond the arena's walls a pose is still taken this far (m): a robot at the wall seen
/// through a camera's noise.
pub const ARENA_MARGIN_M: f64 = 0.5;

impl ValueRanges {
    /// The ranges of a run on `arena` (without its margin; `None`: [`Self::LOOSE`]'s
    /// floor) of robots that reach `robots`, at most `max_run_time_s` long: twice the
    /// speed the wheels (or a higher speed limit) allow, one and a half times the largest
    /// shaft speed and servo command, twice the yaw rate the wheels allow.
    pub fn of(arena: Option<[f64; 4]>, robots: &[Reach], max_run_time_s: f64) -> Self {
        let fold = |f: &dyn Fn(&Reach) -> f64| robots.iter().map(f).fold(0.0, f64::max);
        let wheel_speed = |r: &Reach| r.max_shaft_speed * r.wheel_radius * 2.0 / 3f64.sqrt();
        let limit = |r: &Reach| if r.speed_limit.is_finite() { r.speed_limit } else { 0.0 };
        let m = ARENA_MARGIN_M;
        Self {
            arena: arena.map_or(Self::LOOSE.arena, |[x0, y0, x1, y1]| [x0 - m, y0 - m, x1 + m, y1 + m]),
            max_speed: 2.0 * fold(&|r| wheel_speed(r).max(limit(r))),
            max_yaw_rate: 2.0 * fold(&|r| r.max_shaft_speed * r.wheel_radius / r.centre_to_wheel),
            max_wheel_speed: 1.5 * fold(&|r| r.max_shaft_speed),
            max_servo_command: 1.5 * fold(&|r| r.max_servo_command),
            max_run_time_s,
        }
    }

    /// Loose ranges for a small lab robot when nothing tighter is known: a floor of
    /// 200 m x 200 m about the origin, 10 m/s, 100 rad/s of yaw, 1000 rad/s at the shaft,
    /// servo commands to 10^4, runs of a day.
    pub const LOOSE: Self = Self {
        arena: [-100.0, -100.0, 100.0, 100.0],
        max_speed: 10.0,
        max_yaw_rate: 100.0,
        max_wheel_speed: 1000.0,
        max_servo_command: 1e4,
        max_run_time_s: 86_400.0,
    };

    /// The field of `packet` outside its range, if one is.
    pub fn violation(&self, packet: &Packet) -> Option<&'static str> {
        let time = |t: f64| (-EARLIEST_S..=self.max_run_time_s).contains(&t);
        let on_floor = |x: f64, y: f64| {
            let [x0, y0, x1, y1] = self.arena;
            (x0..=x1).contains(&x) && (y0..=y1).contains(&y)
        };
        let angle = |a: f64| a.abs() <= MAX_ANGLE;
        let speed = |v: [f64; 2]| v[0].hypot(v[1]) <= self.max_speed;
        let wheels = |w: &[f64; 3]| w.iter().all(|v| v.abs() <= self.max_wheel_speed);
        let first = |checks: &[(bool, &'static str)]| checks.iter().find(|c| !c.0).map(|c| c.1);
        match packet {
            Packet::CameraPose(_, p) => first(&[
                (time(p.exposed_at), "exposed_at"),
                (time(p.sent_at), "sent_at"),
                (on_floor(p.x, p.y), "x, y (off the arena)"),
                (angle(p.psi), "psi"),
            ]),
            Packet::Broadcast(_, b) => first(&[
                (time(b.stamp), "stamp"),
                (on_floor(b.position[0], b.position[1]), "position (off the arena)"),
                (angle(b.heading), "heading"),
                (speed(b.velocity), "velocity"),
                (b.yaw_rate.abs() <= self.max_yaw_rate, "yaw_rate"),
                (b.mission.is_none_or(|m| speed(m.velocity)), "mission velocity"),
            ]),
            Packet::WheelCommand(_, c) => first(&[
                (time(c.stamp), "stamp"),
                (wheels(&c.wheel_speeds), "wheel speed"),
                (
                    c.servo_commands.iter().all(|v| v.abs() <= self.max_servo_command),
                    "servo command",
                ),
            ]),
            Packet::WheelState(_, s) => {
                let turned = self.max_wheel_speed * (self.max_run_time_s + EARLIEST_S) + MAX_ANGLE;
                first(&[
                    (time(s.stamp), "stamp"),
                    (wheels(&s.shaft_speeds), "shaft speed"),
                    (s.angles.iter().all(|a| a.abs() <= turned), "wheel angle"),
                ])
            }
            Packet::RunControl(_, r) => first(&[((0.0..=self.max_run_time_s).contains(&r.at), "at")]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::tests::one_of_each;
    use crate::message::{CameraPose, Header, LAB, RunCommand, RunControl, WheelCommand, WheelState};

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn the_ranges_are_the_fastest_robot_s_with_their_margins() {
        let thesis = Reach {
            wheel_radius: 0.025,
            centre_to_wheel: 0.1,
            max_shaft_speed: 4.8,
            speed_limit: 0.085,
            max_servo_command: 20.0,
        };
        // A second robot: a speed limit above what its wheels allow, no speed limit at all.
        let fast = Reach {
            wheel_radius: 0.05,
            centre_to_wheel: 0.2,
            max_shaft_speed: 6.0,
            speed_limit: 0.5,
            max_servo_command: 10.0,
        };
        let r = ValueRanges::of(Some([-1.0, -2.0, 3.0, 4.0]), &[thesis, fast], 90.0);
        assert_eq!(r.arena, [-1.5, -2.5, 3.5, 4.5]);
        assert!(close(r.max_speed, 2.0 * 0.5), "{}", r.max_speed);
        assert!(close(r.max_yaw_rate, 2.0 * 6.0 * 0.05 / 0.2), "{}", r.max_yaw_rate);
        assert!(
            close(r.max_wheel_speed, 9.0) && close(r.max_servo_command, 30.0),
            "{r:?}"
        );
        assert_eq!(r.max_run_time_s, 90.0);
        let unlimited = Reach {
            speed_limit: f64::INFINITY,
            ..thesis
        };
        let r = ValueRanges::of(None, &[unlimited], 10.0);
        assert_eq!(r.arena, ValueRanges::LOOSE.arena);
        assert!(
            close(r.max_speed, 2.0 * 4.8 * 0.025 * 2.0 / 3f64.sqrt()),
            "{}",
            r.max_speed
        );
    }

    #[test]
    fn wheel_angles_may_grow_with_the_run_but_no_further() {
        let r = ValueRanges {
            max_wheel_speed: 10.0,
            max_run_time_s: 100.0,
            ..ValueRanges::LOOSE
        };
        let turned = 10.0 * (100.0 + EARLIEST_S) + MAX_ANGLE;
        let state = |a: f64| {
            Packet::WheelState(
                H,
                WheelState {
                    stamp: 1.0,
                    shaft_speeds: [1.0; 3],
                    angles: [a, 0.0, -a],
                },
            )
        };
        assert_eq!(r.violation(&state(turned - 1.0)), None);
        assert_eq!(r.violation(&state(turned + 1.0)), Some("wheel angle"));
    }

    const H: Header = Header {
        run: 1,
        sender: LAB,
        epoch: 1,
        seq: 1,
    };

    #[test]
    fn the_golden_packets_lie_within_loose_ranges_and_absurd_values_do_not() {
        for p in one_of_each() {
            assert_eq!(ValueRanges::LOOSE.violation(&p), None, "{p:?}");
        }
        let pose = |x: f64, exposed_at: f64| {
            Packet::CameraPose(
                H,
                CameraPose {
                    robot: 0,
                    frame: 0,
                    exposed_at,
                    x,
                    y: 0.0,
                    psi: 0.0,
                    sent_at: exposed_at,
                },
            )
        };
        let r = ValueRanges {
            arena: [-1.0, -1.0, 1.0, 1.0],
            max_run_time_s: 60.0,
            ..ValueRanges::LOOSE
        };
        assert_eq!(r.violation(&pose(0.9, 1.0)), None);
        assert_eq!(r.violation(&pose(1e308, 1.0)), Some("x, y (off the arena)"));
        assert_eq!(r.violation(&pose(0.0, 61.0)), Some("exposed_at"));
        let command = |w: f64| {
            Packet::WheelCommand(
                Header { sender: 0, ..H },
                WheelCommand {
                    stamp: 0.0,
                    wheel_speeds: [w, 0.0, 0.0],
                    servo_commands: [0.0; 3],
                },
            )
        };
        assert_eq!(r.violation(&command(-1000.0)), None);
        assert_eq!(r.violation(&command(-1e308)), Some("wheel speed"));
        let start = |at: f64| {
            Packet::RunControl(
                H,
                RunControl {
                    command: RunCommand::Start,
                    at,
                },
            )
        };
        assert_eq!(r.violation(&start(59.0)), None);
        assert_eq!(r.violation(&start(1000.0)), Some("at"));
        assert_eq!(r.violation(&start(-0.1)), Some("at"));
    }
}
