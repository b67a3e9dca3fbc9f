//! The `dynamic` fidelity: the rapier world of the twin, stepped at the physics rate within
//! each world step; contacts and wheel states are logged.

use super::clock::{SimClock, SimSet};
pub use super::dynamic_world::DynamicWorld;
use super::fault_injector::FaultInjector;
use super::robot::{BaseCommand, RobotIndex, TrueState};
use bevy::prelude::*;
use omni_logs::csv_writer::CsvWriter;
use omni_twin::world::{ContactEvent, ContactPhase, Party};
use std::io;
use std::path::Path;

pub use omni_logs::log_headers::CONTACTS_HEADER;

pub use omni_logs::log_headers::WHEELS_HEADER;

/// Wall time spent in physics steps, for `omnitwin stress`: insert it to have the world's
/// steps timed.
#[derive(Resource, Debug, Clone, Copy, Default)]
pub struct PhysicsStepTime {
    /// Physics steps timed.
    pub steps: u64,
    /// Their total wall time (s).
    pub wall_s: f64,
}

/// Open dynamic logs.
#[derive(Resource)]
pub struct DynamicLogs {
    contacts: Option<CsvWriter>,
    wheels: Option<CsvWriter>,
    log_every: u64,
    /// The first write error.
    pub error: Option<io::Error>,
}

impl DynamicLogs {
    /// Opens `contacts.csv` and `wheels.csv` in `dir`.
    pub fn create(dir: &Path, log_every: u64) -> io::Result<Self> {
        Ok(Self {
            contacts: Some(CsvWriter::create(&dir.join("contacts.csv"), CONTACTS_HEADER)?),
            wheels: Some(CsvWriter::create(&dir.join("wheels.csv"), WHEELS_HEADER)?),
            log_every,
            error: None,
        })
    }

    /// Writes the contacts still open at the end, flushes, renames.
    pub fn finish(&mut self, open: &[ContactEvent]) -> io::Result<()> {
        if let Some(w) = self.contacts.as_mut() {
            for e in open {
                write_contact(w, e)?;
            }
        }
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        for w in [self.contacts.take(), self.wheels.take()].into_iter().flatten() {
            w.finish()?;
        }
        Ok(())
    }
}

/// A party as written in the logs: `robot 3`, `obstacle 1`, `wall`.
pub fn party_name(p: Party) -> String {
    match p {
        Party::Robot(i) => format!("robot {}", i + 1),
        Party::Obstacle(i) => format!("obstacle {}", i + 1),
        Party::Wall => "wall".into(),
    }
}

fn write_contact(w: &mut CsvWriter, e: &ContactEvent) -> io::Result<()> {
    w.f(e.time);
    w.s(match e.phase {
        ContactPhase::Started => "start",
        ContactPhase::Ended => "end",
    });
    w.s(&party_name(e.a));
    w.s(&party_name(e.b));
    w.f(e.peak_force_n);
    w.f(e.impact_speed);
    w.end()
}

fn step_world(
    mut dynamic: ResMut<DynamicWorld>,
    mut logs: Option<ResMut<DynamicLogs>>,
    mut faults: Option<ResMut<FaultInjector>>,
    mut robots: Query<(&RobotIndex, &BaseCommand, &mut TrueState)>,
    timing: Option<ResMut<PhysicsStepTime>>,
) {
    let d = &mut *dynamic;
    for (index, command, truth) in &robots {
        let mut c = if d.speed_commanded {
            command.wheel_speeds
        } else {
            command.servo_commands
        };
        if let Some(f) = faults.as_mut() {
            c = f.drive(index.0, c, false);
            let mu = f.floor_mu(truth.0.x, truth.0.y).unwrap_or(d.floor_mu);
            d.world.set_floor_mu(index.0, mu);
        }
        d.world.set_commands(index.0, c);
    }
    let started = timing.is_some().then(std::time::Instant::now);
    for _ in 0..d.substeps {
        d.world.step();
    }
    if let (Some(mut timing), Some(started)) = (timing, started) {
        timing.steps += d.substeps;
        timing.wall_s += started.elapsed().as_secs_f64();
    }
    for (index, _, mut truth) in &mut robots {
        truth.0 = d.world.state(index.0);
    }
    let events = d.world.take_events();
    if let Some(logs) = logs.as_mut()
        && let Some(w) = logs.contacts.as_mut()
    {
        let r = events.iter().try_for_each(|e| write_contact(w, e));
        if let Err(e) = r {
            logs.error.get_or_insert(e);
        }
    }
    d.contacts.extend(events);
}

fn log_wheels(clock: Res<SimClock>, dynamic: Res<DynamicWorld>, logs: Option<ResMut<DynamicLogs>>) {
    let Some(mut logs) = logs else { return };
    if !clock.tick.is_multiple_of(logs.log_every) {
        return;
    }
    let t = clock.time();
    let Some(w) = logs.wheels.as_mut() else { return };
    let mut r = Ok(());
    for robot in 0..dynamic.world.robots() {
        for (k, s) in dynamic.world.wheels(robot).iter().enumerate() {
            w.f(t);
            w.u(robot as u64 + 1);
            w.u(k as u64 + 1);
            for v in [
                s.actuator.command,
                s.actuator.shaft_speed,
                s.slip,
                s.drive_force,
                s.normal_load,
                s.actuator.current,
                s.actuator.voltage,
            ] {
                w.f(v);
            }
            r = r.and(w.end());
        }
    }
    if let Err(e) = r {
        logs.error.get_or_insert(e);
    }
}

/// Steps the rapier world as the plant.
pub struct DynamicPlantPlugin;

impl Plugin for DynamicPlantPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            FixedUpdate,
            (step_world.in_set(SimSet::Physics), log_wheels.in_set(SimSet::Record)),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::super::plugin_test_app::{app_for, at, steps, thesis_scene};
    use super::*;
    use omni_twin::TwinWorld;

    #[test]
    fn the_commanded_robot_turns_in_place_the_idle_one_stays_and_wheels_are_logged() {
        let scene = thesis_scene("4.7-four-robot-square-lab", &[]).for_dynamic();
        let dir = tempfile::tempdir().unwrap();
        let mut world = TwinWorld::new(scene.step / scene.physics_substeps as f64);
        for x in [0.0, 0.5] {
            world.add_robot(&scene.profile.physical, x, 0.0, 0.0, [1.0; 3]);
        }
        let mut app = app_for(&scene);
        app.add_plugins(DynamicPlantPlugin)
            .insert_resource(DynamicWorld {
                world,
                substeps: scene.physics_substeps,
                speed_commanded: scene.profile.speed_commanded,
                floor_mu: scene.profile.physical.floor.mu,
                contacts: Vec::new(),
            })
            .insert_resource(DynamicLogs::create(dir.path(), 10).unwrap());
        // Equal wheel commands (servo command 10 is 2.75 rad/s on this curve): a pure turn.
        let turning = BaseCommand {
            wheel_speeds: [2.75; 3],
            servo_commands: [10.0; 3],
            ..Default::default()
        };
        let a = app
            .world_mut()
            .spawn((RobotIndex(0), turning, TrueState(at(0.0, 0.0, 0.0))))
            .id();
        let b = app
            .world_mut()
            .spawn((RobotIndex(1), BaseCommand::default(), TrueState(at(0.5, 0.0, 0.0))))
            .id();
        steps(&mut app, 50); // 0.5 s
        let state = |e| app.world().get::<TrueState>(e).unwrap().0;
        let (turned, idle) = (state(a), state(b));
        assert!(turned.psi > 0.05 && turned.r > 0.3, "{turned:?}");
        assert!(turned.x.hypot(turned.y) < 2e-3, "{turned:?}");
        assert!(
            (idle.x - 0.5).abs() < 1e-9 && idle.y.abs() < 1e-9 && idle.psi.abs() < 1e-9,
            "{idle:?}"
        );
        let mut logs = app.world_mut().remove_resource::<DynamicLogs>().unwrap();
        logs.finish(&[]).unwrap();
        let wheels = std::fs::read_to_string(dir.path().join("wheels.csv")).unwrap();
        // Ticks 0, 10, .., 40 of two robots with three wheels each.
        assert_eq!(wheels.lines().count(), 1 + 5 * 2 * 3);
        assert_eq!(wheels.lines().next(), Some(WHEELS_HEADER));
        let contacts = std::fs::read_to_string(dir.path().join("contacts.csv")).unwrap();
        assert_eq!(
            contacts.lines().collect::<Vec<_>>(),
            [CONTACTS_HEADER],
            "nothing touched"
        );
    }
}
