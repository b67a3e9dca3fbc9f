//! Cost of `--render offscreen` per output frame: the 4.7 lab experiment (30 s, `full`
//! fidelity, one frame per 0.1 s simulated, 800x640) rendered by bevy's 2-D renderer on
//! whatever Vulkan adapter there is (Mesa's llvmpipe without a GPU), against the same run
//! headless; and the GIF encoding of those frames.
//!
//! Run: `cargo bench --features omni-scenes/render --bench offscreen_render`.

use omni_runner::run::{build_render_app, run_rendered};
use omni_runner::runner::{Fidelity, VideoSettings, build_app, run_to_end};
use omni_scenes::Scene;
use std::path::Path;
use std::time::Instant;

fn main() {
    omni_vision::set_opencv_threads(1).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(&root.join("thesis/4.7-four-robot-square-lab.toml"))
        .unwrap()
        .for_dynamic();
    let video = VideoSettings::default();
    let every = (video.every / scene.step).round() as u64;
    let (mut headless, mut rendered, mut frames) = (f64::INFINITY, f64::INFINITY, Vec::new());
    for _ in 0..2 {
        let mut app = build_app(&scene, Fidelity::Full, None).unwrap();
        let t = Instant::now();
        run_to_end(&mut app, |_| {});
        headless = headless.min(t.elapsed().as_secs_f64());

        let mut app = build_render_app(&scene, Fidelity::Full, None, video).unwrap();
        let t = Instant::now();
        frames.clear();
        run_rendered(
            &mut app,
            every,
            |_| {},
            |f| {
                frames.push(f);
                Ok(())
            },
        )
        .unwrap();
        rendered = rendered.min(t.elapsed().as_secs_f64());
    }
    let n = frames.len() as f64;
    let dir = tempfile::tempdir().unwrap();
    let t = Instant::now();
    omni_runner::output::video::write(dir.path(), &frames, video.size[0], video.size[1], 100).unwrap();
    let encode = t.elapsed().as_secs_f64();
    println!(
        "4.7, {} s simulated, full fidelity, {} frames of {}x{}",
        scene.duration, n, video.size[0], video.size[1]
    );
    println!("headless: {headless:.3} s wall; rendered: {rendered:.3} s wall");
    println!(
        "rendering per output frame: {:.2} ms; GIF encoding per frame: {:.2} ms",
        (rendered - headless) / n * 1e3,
        encode / n * 1e3
    );
}
