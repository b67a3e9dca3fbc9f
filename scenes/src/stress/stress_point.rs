//! One point of `omnitwin stress`: a family scene of some size at one fidelity on some
//! threads, run with the agents and the physics timed.

use super::StressRow;
use omni_runner::runner::dynamic_plant::PhysicsStepTime;
use omni_runner::runner::lab_camera::LabCamera;
use omni_runner::runner::lab_tracker::LabTracker;
use omni_runner::runner::tick_latency::TickLatency;
use omni_runner::runner::{Fidelity, build_app, run_to_end};
use omni_scene::scene_family;
use std::time::Instant;

/// A size, fidelity and thread count to measure for some simulated seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StressPoint {
    /// Fidelity.
    pub fidelity: Fidelity,
    /// Robots (>= 2).
    pub robots: usize,
    /// Threads the run may use (>= 1).
    pub threads: usize,
    /// Simulated seconds (> 0).
    pub seconds: f64,
}

impl StressPoint {
    /// Builds the family scene, runs it on a pool of `threads` and measures it.
    pub fn measure(&self) -> Result<StressRow, String> {
        let setup = Instant::now();
        let scene = match self.fidelity {
            Fidelity::Full => scene_family::camera_grid(self.robots, self.seconds)?,
            _ => scene_family::ring_grid(self.robots, self.seconds),
        };
        let scene = match self.fidelity {
            Fidelity::Kinematic => scene,
            _ => scene.for_dynamic(),
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads.max(1))
            .build()
            .map_err(|e| format!("a pool of {} threads: {e}", self.threads))?;
        pool.install(|| {
            let mut app = build_app(&scene, self.fidelity, None).map_err(|e| e.to_string())?;
            app.insert_resource(TickLatency::default());
            if self.fidelity != Fidelity::Kinematic {
                app.insert_resource(PhysicsStepTime::default());
            }
            let setup_s = setup.elapsed().as_secs_f64();
            let started = Instant::now();
            run_to_end(&mut app, |_| {});
            let wall = started.elapsed().as_secs_f64();
            let world = app.world();
            let ticks = world.resource::<TickLatency>();
            let physics = world.get_resource::<PhysicsStepTime>();
            let frames = world
                .get_resource::<LabTracker>()
                .zip(world.get_resource::<LabCamera>())
                .map(|(t, c)| t.stats(c.exposed, c.dropped).frames_tracked as f64 / wall);
            Ok(StressRow {
                robots: self.robots,
                fidelity: self.fidelity.name().into(),
                threads: self.threads,
                simulated_s: scene.duration,
                wall_per_sim_s: wall / scene.duration,
                real_time_factor: scene.duration / wall,
                setup_s,
                peak_memory_mib: crate::process_memory::memory_mib("VmHWM:"),
                ticks: ticks.count(),
                tick_median_us: ticks.quantile_us(0.5),
                tick_p99_us: ticks.quantile_us(0.99),
                tick_max_us: ticks.max_us(),
                physics_step_ms: physics.filter(|p| p.steps > 0).map(|p| p.wall_s / p.steps as f64 * 1e3),
                frames_tracked_per_s: frames,
            })
        })
    }
}
