//! `agents.csv`: one row per controller tick, what the robot received and computed; the
//! same file whether the controller ran in the twin or on a robot. Every controller's rows
//! have the common columns ([`AGENTS_HEAD`], [`AGENTS_TAIL`]); its own columns sit between.

use crate::csv_writer::CsvWriter;
use omni_controllers::{LogValue, TickRecord};
use std::io;

/// The first common columns: tick time, robot (from 1), the camera pose received (flag,
/// pose, when its frame was exposed, s) and the estimate.
pub const AGENTS_HEAD: &str = "t,robot,camera,camera_x,camera_y,camera_psi,camera_exposed,est_x,est_y,est_psi";

/// The last common columns: the commanded velocity (m/s) and yaw rate (rad/s) after
/// saturation, shaft speeds (rad/s) and servo commands.
pub const AGENTS_TAIL: &str = "vx,vy,r,w1,w2,w3,servo1,servo2,servo3";

/// Header of the thesis controller's `agents.csv`. Robots, obstacles and
/// `collision_with` count from 1; 0 means none.
pub const AGENTS_HEADER: &str = "t,robot,camera,camera_x,camera_y,camera_psi,camera_exposed,est_x,est_y,est_psi,neighbours,\
mission_state,formation,mission_vx,mission_vy,lowest_vx,lowest_vy,obstacle_active,collision_with,\
group_obstacle_active,vx,vy,r,w1,w2,w3,servo1,servo2,servo3";

/// The header of `agents.csv` for a controller whose own columns are `columns`.
pub fn agents_header(columns: &[&str]) -> String {
    let mut h = String::from(AGENTS_HEAD);
    for c in columns {
        h.push(',');
        h.push_str(c);
    }
    h.push(',');
    h.push_str(AGENTS_TAIL);
    h
}

/// Writes the row of `r` (`exposed_at`: when the frame of its camera pose was exposed, s).
pub fn write_tick(w: &mut CsvWriter, r: &TickRecord, exposed_at: Option<f64>) -> io::Result<()> {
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
    for cell in r.values.cells() {
        match *cell {
            LogValue::Number(v) => w.f(v),
            LogValue::Count(n) => w.u(n),
            LogValue::Text(s) => w.s(s),
        }
    }
    for v in [r.velocity[0], r.velocity[1], r.yaw_rate] {
        w.f(v);
    }
    for v in r.wheel_speeds.iter().chain(&r.servo_commands) {
        w.f(*v);
    }
    w.end()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_header_is_the_common_columns_round_its_own() {
        assert_eq!(
            agents_header(&omni_controllers::thesis_controller::THESIS_COLUMNS),
            AGENTS_HEADER
        );
        assert_eq!(agents_header(&[]), format!("{AGENTS_HEAD},{AGENTS_TAIL}"));
    }
}
