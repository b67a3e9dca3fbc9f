//! Off-screen rendering on whatever Vulkan adapter there is (Mesa's software llvmpipe in
//! CI): a few frames of the 4.7 lab experiment come back from bevy's renderer, and each
//! robot's colour is drawn where its true pose says.
#![cfg(feature = "render")]

use omni_scenes::render::top_view::ViewMapping;
use omni_scenes::runner::{Fidelity, RunOptions, VideoSettings, run_scene};
use omni_scenes::scene::Scene;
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
        },
    )
    .unwrap();
    let img = image::open(dir.path().join("last_frame.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (640, 480));
    assert!(dir.path().join("video.gif").metadata().unwrap().len() > 1000);
    // Robot positions at the end of the run, from poses.csv.
    let poses = std::fs::read_to_string(dir.path().join("poses.csv")).unwrap();
    let last: Vec<Vec<f64>> = poses
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|f| f.parse().unwrap()).collect())
        .filter(|r: &Vec<f64>| (r[0] - 1.0).abs() < 1e-9)
        .collect();
    assert_eq!(last.len(), 4, "{last:?}");
    let map = ViewMapping::fit(&scene, 640, 480);
    for row in &last {
        let robot = &scene.robots[row[1] as usize - 1];
        let p = map.px(row[2], row[3]);
        let (cx, cy) = (320.0 + p.x, 240.0 - p.y);
        let want = robot.colour.camera_rgb();
        let near = |x: u32, y: u32| {
            let q = img.get_pixel(x, y).0;
            (0..3).all(|c| (q[c] as i32 - want[c] as i32).abs() < 40)
        };
        let r = map.len(0.05) as i32;
        let found = (-r..=r)
            .flat_map(|dx| (-r..=r).map(move |dy| (dx, dy)))
            .filter(|(dx, dy)| near((cx as i32 + dx) as u32, (cy as i32 + dy) as u32))
            .count();
        assert!(
            found >= 10,
            "robot {} ({:?}) not drawn at ({cx:.0}, {cy:.0}): {found} pixels",
            row[1],
            robot.colour
        );
    }
    assert!(report.files.iter().any(|f| f.ends_with("video.gif")));
}
