//! Faults at run time: each scene fault's own random stream (so one fault's draws never
//! shift another's), what acts at each step, and `faults.csv`, a row when a fault starts
//! and when it ends.

use super::clock::{SimClock, SimSet};
use super::robot::{Removed, RobotIndex};
use super::run_scene::RunScene;
use bevy::prelude::*;
use omni_controllers::Pose2;
use omni_logs::csv_writer::CsvWriter;
use omni_scene::Scene;
use omni_scene::fault::{Fault, FaultKind};
use omni_twin::seed::SplitMix64;
use std::io;
use std::path::Path;

pub use omni_logs::log_headers::FAULTS_HEADER;

/// The scene's faults and their state.
#[derive(Resource, Debug)]
pub struct FaultInjector {
    faults: Vec<Fault>,
    rngs: Vec<SplitMix64>,
    /// Per fault: acting now.
    active: Vec<bool>,
    /// Per `frame-drops` fault: inside a burst.
    in_burst: Vec<bool>,
    /// Per `servo-stuck` fault: the commands held since it stuck.
    held: Vec<Option<[f64; 3]>>,
    duration: f64,
    log: Option<CsvWriter>,
    /// Starts and ends so far: (time, started, fault index).
    pub events: Vec<(f64, bool, usize)>,
    /// The first write error, reported at the end of the run.
    pub error: Option<io::Error>,
}

impl FaultInjector {
    /// The faults of `scene`, seeded from its seed.
    pub fn new(scene: &Scene) -> Self {
        let n = scene.faults.len();
        Self {
            faults: scene.faults.clone(),
            rngs: (0..n)
                .map(|k| SplitMix64::new(scene.seed ^ 0xfa17_0000_0000_0000 ^ (k as u64).wrapping_mul(0x9E37_79B9)))
                .collect(),
            active: vec![false; n],
            in_burst: vec![false; n],
            held: vec![None; n],
            duration: scene.duration,
            log: None,
            events: Vec::new(),
            error: None,
        }
    }

    /// Writes `faults.csv` into `dir` from now on.
    pub fn open_log(&mut self, dir: &Path) -> io::Result<()> {
        self.log = Some(CsvWriter::create(&dir.join("faults.csv"), FAULTS_HEADER)?);
        Ok(())
    }

    /// Flushes `faults.csv` under its final name; faults still acting end with the run.
    pub fn finish(&mut self, t: f64) -> io::Result<()> {
        for k in 0..self.faults.len() {
            if self.active[k] {
                self.transition(t, k, false);
            }
        }
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if let Some(w) = self.log.take() {
            w.finish()?;
        }
        Ok(())
    }

    fn transition(&mut self, t: f64, k: usize, started: bool) {
        self.active[k] = started;
        self.events.push((t, started, k));
        if !started {
            self.held[k] = None;
        }
        if let Some(w) = self.log.as_mut() {
            w.f(t);
            w.s(if started { "start" } else { "end" });
            w.s(&self.faults[k].name());
            w.u(k as u64 + 1);
            w.text(&self.faults[k].detail());
            if let Err(e) = w.end() {
                self.error.get_or_insert(e);
            }
        }
    }

    /// Starts and ends the faults due at time `t` (s).
    pub fn update(&mut self, t: f64) {
        for k in 0..self.faults.len() {
            let now = self.faults[k].active(t);
            if now != self.active[k] {
                self.transition(t, k, now);
            }
        }
    }

    fn acting(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.faults.len()).filter(|&k| self.active[k])
    }

    /// Whether the camera loses the frame it would take now (blackout or drops). Each
    /// `frame-drops` fault is a two-state burst chain whose long-run share of lost frames
    /// is its `probability` and whose bursts last `burst` frames on average.
    pub fn frame_lost(&mut self) -> bool {
        let mut lost = false;
        for k in 0..self.faults.len() {
            if !self.active[k] {
                continue;
            }
            match self.faults[k].kind {
                FaultKind::CameraBlackout => lost = true,
                FaultKind::FrameDrops { probability: p, burst } => {
                    let u = self.rngs[k].uniform(0.0, 1.0);
                    let bad = if p >= 1.0 {
                        true
                    } else if self.in_burst[k] {
                        u >= 1.0 / burst
                    } else {
                        u < p / (burst * (1.0 - p))
                    };
                    self.in_burst[k] = bad;
                    lost |= bad;
                }
                _ => {}
            }
        }
        lost
    }

    /// The room's light at `t` relative to the scene's (1 without a drift).
    pub fn light(&self, t: f64) -> f64 {
        self.acting()
            .filter_map(|k| match self.faults[k].kind {
                FaultKind::LightingDrift { gain } => {
                    let f = &self.faults[k];
                    let span = (f.end.min(self.duration) - f.start).max(1e-9);
                    Some(1.0 + (gain - 1.0) * ((t - f.start) / span).clamp(0.0, 1.0))
                }
                _ => None,
            })
            .product()
    }

    /// What the tracker reports, faults applied: `seen[i]` the pose found for robot i,
    /// `truth[i]` where robot i really is (for ghosts near it).
    pub fn corrupt_detections(&mut self, seen: &mut [Option<Pose2>], truth: &[Option<[f64; 2]>]) {
        for k in 0..self.faults.len() {
            if !self.active[k] {
                continue;
            }
            let rng = &mut self.rngs[k];
            match self.faults[k].kind {
                FaultKind::MissedDetections { probability } => {
                    for s in seen.iter_mut() {
                        if rng.uniform(0.0, 1.0) < probability {
                            *s = None;
                        }
                    }
                }
                FaultKind::TrackerGhosts { probability, offset } => {
                    for (s, t) in seen.iter_mut().zip(truth) {
                        let (u, r, a) = (rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0));
                        if u < probability
                            && let Some(t) = t
                        {
                            let (r, a) = (offset * r.sqrt(), std::f64::consts::TAU * a);
                            let psi = s.map_or(0.0, |p| p.psi);
                            *s = Some(Pose2::new(t[0] + r * a.cos(), t[1] + r * a.sin(), psi));
                        }
                    }
                }
                FaultKind::ColourSwap { robots: [a, b] } if a < seen.len() && b < seen.len() => seen.swap(a, b),
                FaultKind::PositionNoise { sigma, heading_sigma } => {
                    for s in seen.iter_mut() {
                        let (dx, dy, dpsi) = (rng.normal() * sigma, rng.normal() * sigma, rng.normal() * heading_sigma);
                        if let Some(p) = s {
                            *p = Pose2::new(p.x + dx, p.y + dy, p.psi + dpsi);
                        }
                    }
                }
                _ => {}
            }
        }
    }

    /// For a packet sent now from robot `from` (`None`: the lab PC) to robot `to`: the
    /// extra delay (s) and whether the faults lose it.
    pub fn packet(&mut self, from: Option<usize>, to: usize) -> (f64, bool) {
        let (mut delay, mut lost) = (0.0, false);
        for k in 0..self.faults.len() {
            if !self.active[k] {
                continue;
            }
            match &self.faults[k].kind {
                FaultKind::NetworkDelay { delay: d, jitter } => {
                    delay += d + if *jitter > 0.0 {
                        self.rngs[k].uniform(0.0, *jitter)
                    } else {
                        0.0
                    };
                }
                FaultKind::NetworkLoss { probability } => {
                    lost |= self.rngs[k].uniform(0.0, 1.0) < *probability;
                }
                FaultKind::NetworkPartition { robots } => {
                    lost |= from.is_some_and(|f| robots.contains(&f) != robots.contains(&to));
                }
                _ => {}
            }
        }
        (delay, lost)
    }

    /// Whether a stuck or dead drive acts now (otherwise [`Self::drive`] changes nothing).
    pub fn drives_faulted(&self) -> bool {
        (0..self.faults.len()).any(|k| {
            self.active[k]
                && matches!(
                    self.faults[k].kind,
                    FaultKind::ServoDead { .. } | FaultKind::ServoStuck { .. }
                )
        })
    }

    /// The wheel commands robot `robot`'s drives carry out, given what its controller asks;
    /// with `whole` (a kinematic base: `asked` is a body velocity) a stuck wheel holds all.
    pub fn drive(&mut self, robot: usize, asked: [f64; 3], whole: bool) -> [f64; 3] {
        let mut out = asked;
        for k in 0..self.faults.len() {
            if !self.active[k] {
                continue;
            }
            match self.faults[k].kind {
                FaultKind::ServoDead { robot: r } if r == robot => out = [0.0; 3],
                FaultKind::ServoStuck { robot: r, wheel } if r == robot => {
                    let held = *self.held[k].get_or_insert(asked);
                    match wheel {
                        Some(w) if !whole => out[w] = held[w],
                        _ => out = held,
                    }
                }
                _ => {}
            }
        }
        out
    }

    /// The floor friction under a robot at `(x, y)` (m) if a low-friction patch acts there.
    pub fn floor_mu(&self, x: f64, y: f64) -> Option<f64> {
        self.acting()
            .filter_map(|k| match self.faults[k].kind {
                FaultKind::LowFriction { area, mu } if x >= area[0] && x <= area[2] && y >= area[1] && y <= area[3] => {
                    Some(mu)
                }
                _ => None,
            })
            .reduce(f64::min)
    }
}

fn start_and_end_faults(
    clock: Res<SimClock>,
    mut faults: ResMut<FaultInjector>,
    mut commands: Commands,
    robots: Query<(Entity, &RobotIndex), Without<Removed>>,
    dynamic: Option<ResMut<super::dynamic_world::DynamicWorld>>,
) {
    faults.update(clock.time());
    let lifted: Vec<usize> = faults
        .acting()
        .filter_map(|k| match faults.faults[k].kind {
            FaultKind::RobotRemoved { robot } => Some(robot),
            _ => None,
        })
        .collect();
    if lifted.is_empty() {
        return;
    }
    let mut dynamic = dynamic;
    for (entity, index) in &robots {
        if lifted.contains(&index.0) {
            commands.entity(entity).insert(Removed);
            if let Some(d) = dynamic.as_mut() {
                d.world.lift_robot(index.0);
            }
        }
    }
}

/// Installs the [`FaultInjector`] of the [`RunScene`] (when it has faults) and starts and
/// ends them at the top of each step.
pub struct FaultPlugin;

impl Plugin for FaultPlugin {
    fn build(&self, app: &mut App) {
        let scene = RunScene::of(app);
        if scene.faults.is_empty() {
            return;
        }
        app.insert_resource(FaultInjector::new(&scene)).add_systems(
            FixedUpdate,
            start_and_end_faults
                .before(SimSet::Sense)
                .run_if(super::clock::recording),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::super::plugin_test_app::{app_for, at, spawn_robot, steps, thesis_scene};
    use super::*;

    #[test]
    fn a_scene_without_faults_installs_no_injector() {
        let scene = thesis_scene("4.7-four-robot-square-lab", &[]);
        let mut app = app_for(&scene);
        app.add_plugins(FaultPlugin);
        assert!(app.world().get_resource::<FaultInjector>().is_none());
    }

    #[test]
    fn a_removed_robot_is_lifted_when_its_fault_starts_and_the_others_stay() {
        let scene = thesis_scene(
            "4.7-four-robot-square-lab",
            &[r#"{kind = "robot-removed", robot = 2, start = 0.05}"#],
        );
        let mut app = app_for(&scene);
        app.add_plugins(FaultPlugin);
        let robots: Vec<Entity> = (0..scene.robots.len())
            .map(|i| spawn_robot(&mut app, &scene, i, at(i as f64, 0.0, 0.0), 10))
            .collect();
        let removed = |app: &App| -> Vec<bool> {
            robots
                .iter()
                .map(|&e| app.world().get::<Removed>(e).is_some())
                .collect()
        };
        steps(&mut app, 5); // t = 0 .. 0.04
        assert_eq!(removed(&app), [false; 4]);
        steps(&mut app, 1); // t = 0.05: the fault starts
        assert_eq!(removed(&app), [false, true, false, false]);
        assert!(app.world().resource::<FaultInjector>().acting().next().is_some());
    }
}
