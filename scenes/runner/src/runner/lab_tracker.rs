//! The lab PC of the `full` fidelity: the OpenCV tracker on every frame that arrives, its
//! poses sent to the robots over the lab network. What the robots get is what the tracker
//! saw, never the ground truth; the truth only goes to `tracker.csv` and the summary.

use super::clock::{SimClock, SimSet};
use super::fault_injector::FaultInjector;
use super::lab_camera::ArrivedFrames;
use super::lab_network::{LabNetwork, LabPcSet, Packet};
pub use crate::output::lab_stats::TrackerStats;
use bevy::prelude::*;
use omni_controllers::Pose2;
use omni_controllers::geometry::wrap_angle;
use omni_logs::csv_writer::CsvWriter;
use omni_logs::quantiles::percentiles;
use omni_scene::{Colour, Scene};
use omni_vision::{Calibration, FastTracker, PixelFormat, TrackError, Tracker, TrackerConfig};
use std::collections::BTreeMap;
use std::io;
use std::path::Path;

pub use omni_logs::log_headers::TRACKER_HEADER;

/// Which pipeline runs on the lab PC.
enum Pipeline {
    Reference(Box<Tracker>),
    Fast(Box<FastTracker>),
}

/// The lab PC's tracker and what it has seen.
#[derive(Resource)]
pub struct LabTracker {
    pipeline: Pipeline,
    /// Robot index of each centre colour and pattern code (`None` without patterns).
    robots: BTreeMap<(String, Option<u32>), usize>,
    log: Option<CsvWriter>,
    expected: u64,
    found: u64,
    position_errors: Vec<f64>,
    heading_errors: Vec<f64>,
    latency_sum: f64,
    tracked: u64,
    /// The first write error, reported at the end of the run.
    pub error: Option<io::Error>,
    /// Wall time spent tracking (s), for performance reports only.
    pub wall_s: f64,
}

/// The tracker settings for `scene`: its robots' colours are robots, obstacles sit at the
/// obstacle height and a target on the floor.
pub fn tracker_config(scene: &Scene) -> TrackerConfig {
    let mut robot_colours: Vec<String> = Vec::new();
    for r in &scene.robots {
        if !robot_colours.iter().any(|c| c == r.colour.name()) {
            robot_colours.push(r.colour.name().to_string());
        }
    }
    let mut config = TrackerConfig {
        robot_colours,
        pattern: (scene.markers == omni_scene::MarkerLayout::Pattern).then(omni_scene::marker_layout::pattern_layout),
        robot_height: scene.profile.physical.chassis.height,
        object_height: omni_scene::camera_view::OBSTACLE_HEIGHT,
        ..Default::default()
    };
    if let Some(c) = scene.target.as_ref().and_then(|t| t.colour) {
        config.object_heights.insert(c.name().into(), 0.0);
    }
    config
}

impl LabTracker {
    /// The tracker for `scene`'s camera.
    pub fn new(scene: &Scene) -> Result<Self, String> {
        let colours: Vec<Colour> = scene.robots.iter().map(|r| r.colour).collect();
        omni_scene::marker_layout::robots_told_apart(&colours, scene.markers)
            .map_err(|(i, why)| format!("{}: field `robots[{}].colour`: {why}", scene.file.display(), i + 1))?;
        let mut robots = BTreeMap::new();
        let patterned = scene.markers == omni_scene::MarkerLayout::Pattern;
        let codes = omni_scene::marker_layout::robot_codes(&colours);
        for (i, r) in scene.robots.iter().enumerate() {
            let code = patterned.then_some(codes[i]);
            robots.insert((r.colour.name().to_string(), code), i);
        }
        let calib: Calibration = scene.camera.calibration.clone();
        let config = tracker_config(scene);
        let pipeline = if scene.camera.fast_tracker {
            Pipeline::Fast(Box::new(
                FastTracker::new(calib, config).map_err(|e: TrackError| e.to_string())?,
            ))
        } else {
            Pipeline::Reference(Box::new(Tracker::new(calib, config)))
        };
        Ok(Self {
            pipeline,
            robots,
            log: None,
            expected: 0,
            found: 0,
            position_errors: Vec::new(),
            heading_errors: Vec::new(),
            latency_sum: 0.0,
            tracked: 0,
            error: None,
            wall_s: 0.0,
        })
    }

    /// Each robot's pose (from 0) in one frame (`width` x `height` pixels of `format`),
    /// `None` for a robot not found; an error for a frame the tracker refuses.
    pub fn poses(
        &mut self,
        pixels: &[u8],
        width: u32,
        height: u32,
        format: PixelFormat,
    ) -> Result<Vec<Option<Pose2>>, String> {
        let started = std::time::Instant::now();
        let detections = match &mut self.pipeline {
            Pipeline::Reference(t) => t.track(pixels, width, height, format),
            Pipeline::Fast(t) => t.track(pixels, width, height, format),
        };
        self.wall_s += started.elapsed().as_secs_f64();
        let d = detections.map_err(|e| e.to_string())?;
        let mut seen: Vec<Option<Pose2>> = vec![None; self.robots.len()];
        for r in &d.robots {
            if let Some(&i) = self.robots.get(&(r.colour.clone(), r.pattern)) {
                seen[i] = Some(Pose2::new(r.x, r.y, r.psi));
            }
        }
        Ok(seen)
    }

    /// Writes `tracker.csv` into `dir` from now on.
    pub fn open_log(&mut self, dir: &Path) -> io::Result<()> {
        self.log = Some(CsvWriter::create(&dir.join("tracker.csv"), TRACKER_HEADER)?);
        Ok(())
    }

    /// Statistics so far; `exposed` and `dropped` come from the camera.
    pub fn stats(&self, exposed: u64, dropped: u64) -> TrackerStats {
        let med_max = |v: &[f64]| {
            let p = percentiles(v.to_vec());
            [p[0], p[2]]
        };
        TrackerStats {
            frames_exposed: exposed,
            frames_dropped: dropped,
            frames_tracked: self.tracked,
            detection_rate: if self.expected == 0 {
                0.0
            } else {
                self.found as f64 / self.expected as f64
            },
            position_error_m: med_max(&self.position_errors),
            heading_error_rad: med_max(&self.heading_errors),
            mean_latency_s: if self.tracked == 0 {
                0.0
            } else {
                self.latency_sum / self.tracked as f64
            },
        }
    }

    /// Flushes `tracker.csv` under its final name.
    pub fn finish(&mut self) -> io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if let Some(w) = self.log.take() {
            w.finish()?;
        }
        Ok(())
    }
}

fn track(
    clock: Res<SimClock>,
    arrived: Res<ArrivedFrames>,
    mut tracker: ResMut<LabTracker>,
    mut network: ResMut<LabNetwork>,
    mut faults: Option<ResMut<FaultInjector>>,
) {
    let tracker = &mut *tracker;
    for shot in &arrived.0 {
        let f = &shot.frame;
        // A frame the tracker refuses is a frame lost; the robots dead-reckon meanwhile.
        let Ok(mut seen) = tracker.poses(&f.rgb, f.width, f.height, PixelFormat::Rgb8) else {
            continue;
        };
        tracker.tracked += 1;
        tracker.latency_sum += clock.time() - shot.exposed_at;
        if let Some(faults) = faults.as_mut() {
            let truth: Vec<Option<[f64; 2]>> = (0..seen.len())
                .map(|i| f.robots.iter().find(|m| m.index == i).map(|m| [m.world[0], m.world[1]]))
                .collect();
            faults.corrupt_detections(&mut seen, &truth);
        }
        for (i, pose) in seen.iter().enumerate() {
            tracker.expected += 1;
            let truth = f.robots.iter().find(|m| m.index == i);
            if let Some(p) = pose {
                tracker.found += 1;
                let (delay, lost) = faults.as_mut().map_or((0.0, false), |f| f.packet(None, i));
                network.send_faulted(
                    &clock,
                    Packet::Pose {
                        to: i,
                        pose: *p,
                        exposed_at: shot.exposed_at,
                    },
                    delay,
                    lost,
                );
            }
            let error = pose.zip(truth).map(|(p, t)| {
                let e = (p.x - t.world[0]).hypot(p.y - t.world[1]);
                let dpsi = t.psi.map(|psi| wrap_angle(p.psi - psi).abs());
                tracker.position_errors.push(e);
                if let Some(h) = dpsi {
                    tracker.heading_errors.push(h);
                }
                e
            });
            if let Some(w) = tracker.log.as_mut() {
                w.u(shot.index);
                w.f(shot.exposed_at);
                w.f(clock.time());
                w.u(i as u64 + 1);
                match pose {
                    Some(p) => {
                        w.f(p.x);
                        w.f(p.y);
                        w.f(p.psi);
                    }
                    None => (0..3).for_each(|_| w.empty()),
                }
                match truth {
                    Some(t) => {
                        w.f(t.world[0]);
                        w.f(t.world[1]);
                        w.f(t.psi.unwrap_or(0.0));
                    }
                    None => (0..3).for_each(|_| w.empty()),
                }
                match error {
                    Some(e) => w.f(e),
                    None => w.empty(),
                }
                if let Err(e) = w.end()
                    && tracker.error.is_none()
                {
                    tracker.error = Some(e);
                }
            }
        }
    }
}

/// Tracks arrived frames and sends poses; install [`LabTracker`] with it.
pub struct LabTrackerPlugin;

impl Plugin for LabTrackerPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, track.in_set(LabPcSet::Track).in_set(SimSet::Sense));
    }
}

#[cfg(test)]
mod tests {
    use super::super::lab_camera::{LabCamera, LabCameraPlugin};
    use super::super::plugin_test_app::{app_for, at, steps, thesis_scene};
    use super::super::robot::{RobotIndex, TrueState};
    use super::*;

    #[test]
    fn every_arrived_frame_is_tracked_and_each_robot_found_is_sent_its_pose() {
        let scene = thesis_scene("4.7-four-robot-square-lab", &[]);
        let n = scene.robots.len();
        let dir = tempfile::tempdir().unwrap();
        let mut tracker = LabTracker::new(&scene).unwrap();
        tracker.open_log(dir.path()).unwrap();
        let mut app = app_for(&scene);
        app.add_plugins((LabCameraPlugin, LabTrackerPlugin))
            .insert_resource(tracker)
            .insert_resource(LabNetwork::new(scene.network, n, scene.seed));
        for (i, r) in scene.robots.iter().enumerate() {
            app.world_mut()
                .spawn((RobotIndex(i), TrueState(at(r.pose.x, r.pose.y, r.pose.psi))));
        }
        steps(&mut app, 200); // 2 s at 4 Hz
        let camera = app.world().resource::<LabCamera>();
        let (exposed, dropped) = (camera.exposed, camera.dropped);
        let stats = app.world().resource::<LabTracker>().stats(exposed, dropped);
        assert!(stats.frames_tracked >= 5, "{stats:?}");
        assert_eq!(stats.detection_rate, 1.0, "{stats:?}");
        assert!(stats.position_error_m[1] < 0.01, "{stats:?}");
        assert!(stats.heading_error_rad[1] < 0.1, "{stats:?}");
        // One pose packet per robot found; nothing else goes out from the lab PC.
        let sent = app.world().resource::<LabNetwork>().stats.sent;
        assert_eq!(sent, n as u64 * stats.frames_tracked);
        app.world_mut().resource_mut::<LabTracker>().finish().unwrap();
        let log = std::fs::read_to_string(dir.path().join("tracker.csv")).unwrap();
        assert_eq!(log.lines().next(), Some(TRACKER_HEADER));
        assert_eq!(log.lines().count() as u64, 1 + n as u64 * stats.frames_tracked);
    }
}
