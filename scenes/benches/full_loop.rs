//! `full` fidelity throughput of the 4.7 lab experiment (four robots, 30 s), headless, one
//! thread (OpenCV capped at one), with the camera at 4 Hz and 30 Hz, and where the time
//! goes: control (the kinematic run), physics (dynamic minus kinematic), rendering and
//! tracking (timed inside the camera and tracker systems), with the fast tracker (the
//! loop's default) and the reference one.
//!
//! Run: `cargo bench --bench full_loop`.

use omni_runner::runner::lab_camera::LabCamera;
use omni_runner::runner::lab_tracker::LabTracker;
use omni_runner::runner::{Fidelity, build_app, run_to_end};
use omni_scenes::Scene;
use std::path::Path;
use std::time::Instant;

/// Best of three: (total, rendering, tracking) wall seconds of a run.
fn wall(scene: &Scene, fidelity: Fidelity) -> (f64, f64, f64) {
    let scene = if fidelity == Fidelity::Kinematic {
        scene.clone()
    } else {
        scene.for_dynamic()
    };
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for _ in 0..3 {
        let mut app = build_app(&scene, fidelity, None).unwrap();
        let start = Instant::now();
        run_to_end(&mut app, |_| {});
        let total = start.elapsed().as_secs_f64();
        let w = app.world();
        let render = w.get_resource::<LabCamera>().map_or(0.0, |c| c.wall_s);
        let track = w.get_resource::<LabTracker>().map_or(0.0, |t| t.wall_s);
        if total < best.0 {
            best = (total, render, track);
        }
    }
    best
}

fn main() {
    omni_vision::set_opencv_threads(1).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut scene = Scene::load(&root.join("thesis/4.7-four-robot-square-lab.toml")).unwrap();
    let kinematic = wall(&scene, Fidelity::Kinematic).0;
    let dynamic = wall(&scene, Fidelity::Dynamic).0;
    println!("4.7 lab experiment, {} s simulated, one thread", scene.duration);
    println!(
        "kinematic (control): {kinematic:.3} s wall, {:.0}x",
        scene.duration / kinematic
    );
    println!(
        "dynamic (control + physics): {dynamic:.3} s wall, {:.0}x",
        scene.duration / dynamic
    );
    for (fast, name) in [(true, "fast"), (false, "reference")] {
        scene.camera.fast_tracker = fast;
        for rate in [4.0, 30.0] {
            scene.camera.rate = rate;
            let (full, rendering, tracking) = wall(&scene, Fidelity::Full);
            println!(
                "full, {name} tracker, camera {rate} Hz: {full:.3} s wall, {:.0}x real time; control {:.1} %, \
                 physics {:.1} %, rendering {:.1} %, tracking {:.1} %, the rest {:.1} %",
                scene.duration / full,
                100.0 * kinematic / full,
                100.0 * (dynamic - kinematic) / full,
                100.0 * rendering / full,
                100.0 * tracking / full,
                100.0 * (full - dynamic - rendering - tracking) / full,
            );
        }
    }
}
