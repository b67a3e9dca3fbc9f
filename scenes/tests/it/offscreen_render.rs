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
            camera_images: false,
        },
    )
    .unwrap();
    assert!(dir.path().join("video.gif").metadata().unwrap().len() > 1000);
    common::robots_drawn_where_they_are(&scene, dir.path(), 1.0, 640, 480);
    assert!(report.files.iter().any(|f| f.ends_with("video.gif")));
    // H.264 through FFmpeg: every frame of the GIF, and byte for byte the same from a
    // second run of the same scene and seed.
    let mp4 = std::fs::read(dir.path().join("video.mp4")).expect("make setup installs ffmpeg");
    let probe = |file: &str| {
        let out = std::process::Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
            .args([
                "-show_entries",
                "stream=codec_name,nb_read_frames,width,height",
                "-of",
                "csv=p=0",
            ])
            .arg(dir.path().join(file))
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    };
    let (gif, h264) = (probe("video.gif"), probe("video.mp4"));
    let frames = gif.rsplit(',').next().unwrap().to_string();
    assert!(frames.parse::<u32>().unwrap() >= 5, "{gif}");
    assert_eq!(h264, format!("h264,640,480,{frames}"), "the GIF: {gif}");
    let again = tempfile::tempdir().unwrap();
    run_scene(
        &scene,
        &RunOptions {
            fidelity: Fidelity::Full,
            out_dir: again.path().to_path_buf(),
            progress: false,
            plot: false,
            video: Some(video),
            window: false,
            camera_images: false,
        },
    )
    .unwrap();
    assert!(
        std::fs::read(again.path().join("video.mp4")).unwrap() == mp4,
        "video.mp4 differs between two runs"
    );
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
        camera_images: false,
    };
    run_scene(&scene, &options).unwrap();
    common::robots_drawn_where_they_are(&scene, dir.path(), 0.5, 800, 640);
    common::pattern_dots_drawn_where_they_are(&scene, dir.path(), 0.5, 800, 640);
}

/// Regression: `--render offscreen` held every frame for the GIF: the 60 s hexagon took
/// 2.2 GB, about 3.1 MB a frame over a streaming run's 316 MB. Its first 12 s (121 frames,
/// so about 690 MB if held) encoded as they come peak far below 500 MB (the process's own
/// high-water mark, read from /proc while it runs).
#[test]
fn a_long_rendered_run_streams_its_frames_and_keeps_its_memory() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = crate::binary::omnitwin()
        .args([
            "run",
            "scenes/examples/hexagon-past-obstacles.toml",
            "--render",
            "offscreen",
            "--no-mcap",
            "--duration",
            "12",
            "--out",
        ])
        .arg(dir.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak_kib = 0u64;
    while child.try_wait().unwrap().is_none() {
        if let Some(kib) = std::fs::read_to_string(&status).ok().and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?.to_string();
            line.split_whitespace().nth(1)?.parse::<u64>().ok()
        }) {
            peak_kib = peak_kib.max(kib);
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(peak_kib > 0, "the process was seen");
    assert!(peak_kib < 500 * 1024, "peak resident memory {} MB", peak_kib / 1024);
    // 121 frames, each in the GIF and the MP4; the report's wall time includes encoding.
    assert!(dir.path().join("video.gif").metadata().unwrap().len() > 200_000);
    assert!(dir.path().join("video.mp4").metadata().unwrap().len() > 100_000);
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(
        report.contains("video.gif") && report.contains("encoded in"),
        "{report}"
    );
}
