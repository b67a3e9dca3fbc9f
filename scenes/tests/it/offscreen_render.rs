//! Off-screen rendering on whatever Vulkan adapter there is (Mesa's software llvmpipe in
//! CI): a few frames of the 4.7 lab experiment come back from bevy's renderer, and each
//! robot's colour is drawn where its true pose says.

use super::common;

use omni_runner::run::run_scene;
use omni_runner::runner::{Fidelity, RunOptions, VideoSettings};
use omni_scene::Scene;
use std::path::Path;

#[test]
fn four_robots_are_drawn_where_they_are() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut scene = Scene::load(&root.join("thesis/4.7-four-robot-square-lab.toml")).unwrap();
    scene.duration = 1.0;
    let dir = tempfile::tempdir().unwrap();
    let video = VideoSettings {
        size: [640, 480],
        every: 0.25,
    };
    let report = run_scene(
        &scene,
        &RunOptions {
            fidelity: Fidelity::Full,
            out_dir: dir.path().to_path_buf(),
            progress: false,
            plot: false,
            video: Some(video),
            window: false,
        },
    )
    .unwrap();
    assert!(dir.path().join("video.gif").metadata().unwrap().len() > 1000);
    common::robots_drawn_where_they_are(&scene, dir.path(), 1.0, 640, 480);
    assert!(report.files.iter().any(|f| f.ends_with("video.gif")));
}

/// Marker patterns: the top view draws each robot's dots, not only its centre colour.
#[test]
fn pattern_dots_are_drawn_where_they_are() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut scene = Scene::load(&root.join("examples/eight-patterned-robots-ring.toml")).unwrap();
    scene.duration = 0.5;
    let dir = tempfile::tempdir().unwrap();
    let video = VideoSettings {
        size: [800, 640],
        every: 0.25,
    };
    let options = RunOptions {
        fidelity: Fidelity::Kinematic,
        out_dir: dir.path().to_path_buf(),
        progress: false,
        plot: false,
        video: Some(video),
        window: false,
    };
    run_scene(&scene, &options).unwrap();
    common::robots_drawn_where_they_are(&scene, dir.path(), 0.5, 800, 640);
    common::pattern_dots_drawn_where_they_are(&scene, dir.path(), 0.5, 800, 640);
}
