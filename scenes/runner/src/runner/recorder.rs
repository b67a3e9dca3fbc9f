//! The run's logs: `poses.csv` (truth every log period) and `agents.csv` (every tick).

use super::agents::{AgentRecords, RecordAgents};
use super::clock::{SimClock, SimSet};
use super::robot::{Controller, RobotIndex, TrueState};
pub use crate::output::track_point::TrackPoint;
use bevy::prelude::*;
use omni_logs::agent_log::{agents_header, write_tick};
use omni_logs::csv_writer::CsvWriter;
use std::io;
use std::path::Path;

pub use omni_logs::log_headers::POSES_HEADER;

/// Open log files and the paths kept for plotting.
#[derive(Resource, Debug)]
pub struct Recorder {
    poses: Option<CsvWriter>,
    agents: Option<CsvWriter>,
    log_every: u64,
    /// Each robot's path at the log period.
    pub tracks: Vec<Vec<TrackPoint>>,
    /// The first write error, reported at the end of the run.
    pub error: Option<io::Error>,
}

impl Recorder {
    /// Opens `poses.csv` and `agents.csv` in `dir`.
    pub fn create(dir: &Path, robots: usize, log_every: u64, columns: &[&str]) -> io::Result<Self> {
        Ok(Self {
            poses: Some(CsvWriter::create(&dir.join("poses.csv"), POSES_HEADER)?),
            agents: Some(CsvWriter::create(&dir.join("agents.csv"), &agents_header(columns))?),
            log_every,
            tracks: vec![Vec::new(); robots],
            error: None,
        })
    }

    /// Flushes both files under their final names.
    pub fn finish(&mut self) -> io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        for w in [self.poses.take(), self.agents.take()].into_iter().flatten() {
            w.finish()?;
        }
        Ok(())
    }
}

fn record(
    clock: Res<SimClock>,
    mut recorder: ResMut<Recorder>,
    mut records: ResMut<AgentRecords>,
    robots: Query<(&RobotIndex, &TrueState, Option<&Controller>)>,
) {
    let rec = &mut *recorder;
    let result = (|| -> io::Result<()> {
        if let Some(w) = rec.agents.as_mut() {
            records.0.sort_by_key(|r| r.0.robot);
            for (r, exposed_at) in records.0.drain(..) {
                write_tick(w, &r, exposed_at)?;
            }
        }
        if !clock.tick.is_multiple_of(rec.log_every) {
            return Ok(());
        }
        let t = clock.time();
        let mut rows: Vec<_> = robots.iter().collect();
        rows.sort_by_key(|r| r.0);
        for (index, truth, controller) in rows {
            if let Some(w) = rec.poses.as_mut() {
                w.f(t);
                w.u(index.0 as u64 + 1);
                w.f(truth.0.x);
                w.f(truth.0.y);
                w.f(truth.0.psi);
                w.end()?;
            }
            let avoiding = controller.and_then(|c| c.last).is_some_and(|r| r.avoiding);
            if let Some(track) = rec.tracks.get_mut(index.0) {
                track.push(TrackPoint {
                    x: truth.0.x,
                    y: truth.0.y,
                    avoiding,
                });
            }
        }
        Ok(())
    })();
    if let Err(e) = result
        && rec.error.is_none()
    {
        rec.error = Some(e);
    }
}

/// Writes the logs every step.
pub struct RecorderPlugin;

impl Plugin for RecorderPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<RecordAgents>()
            .add_systems(FixedUpdate, record.in_set(SimSet::Record));
    }
}

#[cfg(test)]
mod tests {
    use super::super::agents::{AgentsPlugin, Network};
    use super::super::plugin_test_app::{app_for, at, spawn_robot, steps, thesis_scene};
    use super::*;
    use omni_controllers::thesis_controller::THESIS_COLUMNS;

    #[test]
    fn poses_are_logged_at_the_log_period_and_every_controller_tick_in_agents_csv() {
        let scene = thesis_scene("4.6.1-ring-square", &[]);
        let dir = tempfile::tempdir().unwrap();
        let n = scene.robots.len();
        let mut app = app_for(&scene);
        app.add_plugins((AgentsPlugin, RecorderPlugin))
            .insert_resource(Recorder::create(dir.path(), n, 2, &THESIS_COLUMNS).unwrap());
        let mut messages = Vec::new();
        for (i, r) in scene.robots.iter().enumerate() {
            let e = spawn_robot(&mut app, &scene, i, at(r.pose.x, r.pose.y, r.pose.psi), 1);
            messages.push(
                app.world()
                    .get::<Controller>(e)
                    .unwrap()
                    .robot
                    .controller()
                    .last_message(),
            );
        }
        app.world_mut().resource_mut::<Network>().latest = messages;
        steps(&mut app, 5); // ticks 0 to 4: poses at 0, 2 and 4, agents at every tick
        let mut recorder = app.world_mut().remove_resource::<Recorder>().unwrap();
        assert_eq!(recorder.tracks.iter().map(Vec::len).collect::<Vec<_>>(), vec![3; n]);
        recorder.finish().unwrap();
        let read = |name: &str| std::fs::read_to_string(dir.path().join(name)).unwrap();
        let poses = read("poses.csv");
        let lines: Vec<&str> = poses.lines().collect();
        assert_eq!(lines[0], POSES_HEADER);
        assert_eq!(lines.len(), 1 + 3 * n);
        let p = scene.robots[0].pose;
        let first: Vec<f64> = lines[1].split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(first[..2], [0.0, 1.0]);
        for (got, want) in first[2..].iter().zip([p.x, p.y, p.psi]) {
            assert!((got - want).abs() <= 5e-7, "{} against {p:?}", lines[1]);
        }
        assert!(
            lines[1 + n].starts_with(&format!("{},1,", 2.0 * scene.step)),
            "{}",
            lines[1 + n]
        );
        let agents = read("agents.csv");
        assert_eq!(agents.lines().next(), Some(omni_logs::agent_log::AGENTS_HEADER));
        assert_eq!(agents.lines().count(), 1 + 5 * n);
        // Rows come in robot order within each tick.
        let robots: Vec<&str> = agents
            .lines()
            .skip(1)
            .take(n)
            .map(|l| l.split(',').nth(1).unwrap())
            .collect();
        assert_eq!(robots, ["1", "2", "3", "4"]);
    }
}
