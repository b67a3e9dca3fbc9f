//! `agents.csv`: one row per controller tick, what the robot received and computed; the
//! same file whether the agent ran in the twin or on a robot.

use crate::csv_writer::CsvWriter;
use omni_controllers::AgentRecord;
use std::io;

/// Header of `agents.csv`. Robots, obstacles and `collision_with` count from 1; 0 means none.
/// `camera_exposed` is when the frame of the received camera pose was exposed (s).
pub const AGENTS_HEADER: &str = "t,robot,camera,camera_x,camera_y,camera_psi,camera_exposed,est_x,est_y,est_psi,neighbours,\
mission_state,formation,mission_vx,mission_vy,lowest_vx,lowest_vy,obstacle_active,collision_with,\
group_obstacle_active,vx,vy,r,w1,w2,w3,servo1,servo2,servo3";

/// Writes the row of `r` (`exposed_at`: when the frame of its camera pose was exposed, s).
pub fn write_agent(w: &mut CsvWriter, r: &AgentRecord, exposed_at: Option<f64>) -> io::Result<()> {
    w.f(r.time);
    w.u(r.robot as u64 + 1);
    match r.camera {
        Some(c) => {
            w.u(1);
            w.f(c.x);
            w.f(c.y);
            w.f(c.psi);
            match exposed_at {
                Some(e) => w.f(e),
                None => w.empty(),
            }
        }
        None => {
            w.u(0);
            for _ in 0..4 {
                w.empty();
            }
        }
    }
    for v in [r.estimate.x, r.estimate.y, r.estimate.psi] {
        w.f(v);
    }
    w.u(r.neighbours_heard as u64);
    w.s(r.mission_state.name());
    w.u(r.formation as u64 + 1);
    for v in [
        r.mission_velocity[0],
        r.mission_velocity[1],
        r.lowest_velocity[0],
        r.lowest_velocity[1],
    ] {
        w.f(v);
    }
    w.u(r.obstacle_active.map_or(0, |o| o as u64 + 1));
    w.u(r.collision_with.map_or(0, |o| o as u64 + 1));
    w.u(r.group_obstacle_active as u64);
    for v in [r.velocity[0], r.velocity[1], r.yaw_rate] {
        w.f(v);
    }
    for v in r.wheel_speeds.iter().chain(&r.servo_commands) {
        w.f(*v);
    }
    w.end()
}
