//! `omnitwin render`: frames of a run as PNG files with `truth.jsonl` beside them.

use crate::runner::{Fidelity, RunError, build_app, run_until};
use omni_scene::Scene;
use omni_scene::camera_view::frame_scene;
use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::camera_stream::{CameraStream, Exposure};
use omni_twin::degradation::Degradations;
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Renders `frames` frames evenly spaced over the run of `scene` (first at t = 0) through
/// a camera with `degradations` seeded by the scene's seed. A dropped frame has no PNG and a
/// truth line with `"dropped": true`; a delivered one records when it arrives.
pub fn render_run(
    scene: &Scene,
    fidelity: Fidelity,
    calib: &CameraCalibration,
    degradations: &Degradations,
    frames: usize,
    dir: &Path,
) -> Result<Vec<PathBuf>, RunError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RunError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    // As `run` does: every fidelity with physics takes the scene's `[dynamic]` adjustments.
    let scene = if fidelity != Fidelity::Kinematic {
        scene.for_dynamic()
    } else {
        scene.clone()
    };
    let mut app = build_app(&scene, fidelity, None)?;
    let steps = scene.steps();
    let mut truth = String::new();
    let mut written = Vec::new();
    let mut camera = CameraStream::new(calib.clone(), degradations.clone(), scene.seed);
    for k in 0..frames {
        let tick = if frames > 1 {
            steps * k as u64 / (frames as u64 - 1)
        } else {
            0
        };
        run_until(&mut app, tick);
        let states = crate::runner::true_states(app.world_mut());
        let t = tick as f64 * scene.step;
        if camera.expose(t, &frame_scene(&scene, &states)) == Exposure::Dropped {
            truth.push_str(&json!({"frame": null, "index": k, "t": t, "dropped": true}).to_string());
            truth.push('\n');
            continue;
        }
        let shot = camera
            .deliver(t + degradations.latency)
            .expect("a queued frame arrives after its latency");
        let frame = &shot.frame;
        let name = format!("frame_{k:05}.png");
        let path = dir.join(&name);
        image::save_buffer(&path, &frame.rgb, frame.width, frame.height, image::ColorType::Rgb8).map_err(|e| {
            RunError::Io {
                path: path.clone(),
                source: std::io::Error::other(e),
            }
        })?;
        written.push(path);
        let robots: Vec<_> = frame
            .robots
            .iter()
            .map(|m| {
                json!({"robot": m.index + 1, "colour": scene.robots[m.index].colour.name(), "x": m.world[0], "y": m.world[1],
                       "z": m.world[2], "psi": m.psi, "u": m.pixel[0], "v": m.pixel[1]})
            })
            .collect();
        let objects: Vec<_> = frame
            .discs
            .iter()
            .map(|m| json!({"index": m.index + 1, "x": m.world[0], "y": m.world[1], "z": m.world[2], "u": m.pixel[0], "v": m.pixel[1]}))
            .collect();
        let line = json!({"frame": name, "index": k, "t": t, "delivered_at": shot.delivered_at, "robots": robots, "objects": objects});
        truth.push_str(&line.to_string());
        truth.push('\n');
    }
    let path = dir.join("truth.jsonl");
    std::fs::File::create(&path)
        .and_then(|mut f| f.write_all(truth.as_bytes()))
        .map_err(io(&path))?;
    written.push(path);
    Ok(written)
}
