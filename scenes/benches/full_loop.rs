//! `full` fidelity throughput of the 4.7 lab experiment (four robots, 30 s), headless, one
//! thread (OpenCV capped at one), with the camera at 4 Hz and 30 Hz, and where the time
//! goes: control (the kinematic run), physics (dynamic minus kinematic), rendering (the
//! camera's per-frame cost, measured here, times the frames) and tracking (the rest),
//! with the fast tracker (the loop's default) and the reference one.
//!
//! Run: `cargo bench --bench full_loop`.

use omni_scenes::Scene;
use omni_scenes::camera::view::frame_scene;
use omni_scenes::runner::lab_tracker::tracker_config;
use omni_scenes::runner::{Fidelity, build_app, run_to_end};
use omni_twin::camera_stream::{CameraStream, Exposure};
use omni_vision::{Calibration, PixelFormat, Tracker};
use std::path::Path;
use std::time::Instant;

fn wall(scene: &Scene, fidelity: Fidelity) -> f64 {
    let scene = if fidelity == Fidelity::Kinematic {
        scene.clone()
    } else {
        scene.for_dynamic()
    };
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let mut app = build_app(&scene, fidelity, None).unwrap();
        let start = Instant::now();
        run_to_end(&mut app, |_| {});
        best = best.min(start.elapsed().as_secs_f64());
    }
    best
}

/// Seconds to render and to track one frame of the scene's start, averaged over 200.
fn per_frame(scene: &Scene) -> (f64, f64) {
    let states: Vec<_> = scene
        .robots
        .iter()
        .map(|r| omni_twin::PlanarState {
            x: r.pose.x,
            y: r.pose.y,
            psi: r.pose.psi,
            ..Default::default()
        })
        .collect();
    let view = frame_scene(scene, &states);
    let mut cam = CameraStream::new(scene.camera.calibration.clone(), scene.camera.degradations.clone(), 1);
    let n = 200;
    let start = Instant::now();
    let mut frames = Vec::new();
    for k in 0..n {
        assert_eq!(cam.expose(k as f64, &view), Exposure::Queued);
        frames.push(cam.deliver(k as f64 + 10.0).unwrap());
    }
    let render = start.elapsed().as_secs_f64() / n as f64;
    let calib: Calibration = serde_json::from_str(&serde_json::to_string(&scene.camera.calibration).unwrap()).unwrap();
    let tracker = Tracker::new(calib, tracker_config(scene));
    let start = Instant::now();
    for f in &frames {
        tracker
            .track(&f.frame.rgb, f.frame.width, f.frame.height, PixelFormat::Rgb8)
            .unwrap();
    }
    (render, start.elapsed().as_secs_f64() / n as f64)
}

fn main() {
    omni_vision::set_opencv_threads(1).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut scene = Scene::load(&root.join("thesis/4.7-four-robot-square-lab.toml")).unwrap();
    let kinematic = wall(&scene, Fidelity::Kinematic);
    let dynamic = wall(&scene, Fidelity::Dynamic);
    let (render, track) = per_frame(&scene);
    println!("4.7 lab experiment, {} s simulated, one thread", scene.duration);
    println!(
        "kinematic (control): {kinematic:.3} s wall, {:.0}x",
        scene.duration / kinematic
    );
    println!(
        "dynamic (control + physics): {dynamic:.3} s wall, {:.0}x",
        scene.duration / dynamic
    );
    println!(
        "per frame: render + degrade {:.3} ms, reference tracker {:.3} ms",
        render * 1e3,
        track * 1e3
    );
    for (fast, name) in [(true, "fast"), (false, "reference")] {
        scene.camera.fast_tracker = fast;
        for rate in [4.0, 30.0] {
            scene.camera.rate = rate;
            let full = wall(&scene, Fidelity::Full);
            let frames = rate * scene.duration;
            let rendering = frames * render;
            println!(
                "full, {name} tracker, camera {rate} Hz: {full:.3} s wall, {:.0}x real time; control {:.1} %, \
                 physics {:.1} %, rendering {:.1} %, tracking {:.1} %",
                scene.duration / full,
                100.0 * kinematic / full,
                100.0 * (dynamic - kinematic) / full,
                100.0 * rendering / full,
                100.0 * (full - dynamic - rendering) / full,
            );
        }
    }
}
