//! The camera and the tracker per frame, on one core (OpenCV capped at one thread): rendering 6 robots with the default
//! (`lab`) degradations, and the reference and fast trackers with the six lab colours, at
//! 640x480 (the lab camera) and 1920x1080 (a full-HD camera at the same place).

use criterion::{Criterion, criterion_group, criterion_main};
use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::degradation_preset::lab;
use omni_twin::frame_degrader::FrameDegrader;
use omni_twin::frame_renderer::{FrameScene, RenderedFrame, render_exposure};
use omni_twin::seed::SplitMix64;
use omni_vision::{Calibration, FastTracker, PixelFormat, TrackerConfig};
use omni_vision_check::placement;
use std::hint::black_box;

/// Six robots (the four robot colours, two of them twice) and two obstacles.
fn six_robots() -> FrameScene {
    let mut rng = SplitMix64::new(5);
    let mut scene = placement(&mut rng);
    let extra = placement(&mut rng);
    for (k, mut m) in extra.robots.into_iter().take(2).enumerate() {
        m.robot = 4 + k;
        m.pose[0] = -0.9 + 1.8 * k as f64;
        m.pose[1] = 0.0;
        scene.robots.push(m);
    }
    scene
}

/// The lab camera, or a 1920x1080 one at the same place that still sees the whole
/// placement area (2.25x the lab camera's pixels per metre).
fn camera(full_hd: bool) -> CameraCalibration {
    let mut c = CameraCalibration::default_lab();
    if full_hd {
        c.image_size = [1920, 1080];
        c.camera_matrix = [[1350.0, 0.0, 959.5], [0.0, 1350.0, 539.5], [0.0, 0.0, 1.0]];
    }
    c
}

fn frame(calib: &CameraCalibration) -> RenderedFrame {
    let d = lab();
    let mut f = render_exposure(calib, &six_robots(), d.exposure, d.exposure_samples);
    FrameDegrader::new(d, calib.image_size[0], calib.image_size[1]).degrade(&mut f, 1, 0);
    f
}

fn bench(c: &mut Criterion) {
    omni_vision::set_opencv_threads(1).unwrap();
    let mut group = c.benchmark_group("camera");
    for full_hd in [false, true] {
        let calib = camera(full_hd);
        let [w, h] = calib.image_size;
        let scene = six_robots();
        let d = lab();
        let mut degrader = FrameDegrader::new(d.clone(), w, h);
        group.bench_function(format!("render_6_robots_lab_{w}x{h}"), |b| {
            b.iter(|| {
                let mut f = render_exposure(&calib, black_box(&scene), d.exposure, d.exposure_samples);
                degrader.degrade(&mut f, 1, 0);
                f
            })
        });
        group.bench_function(format!("render_6_robots_clean_{w}x{h}"), |b| {
            b.iter(|| render_exposure(&calib, black_box(&scene), 0.0, 1))
        });
        let clean = render_exposure(&calib, &scene, 0.0, 1);
        group.bench_function(format!("degrade_lab_{w}x{h}"), |b| {
            b.iter(|| {
                let mut f = clean.clone();
                degrader.degrade(&mut f, 1, 0);
                f
            })
        });
        let tracker_calib: Calibration = serde_json::from_str(&serde_json::to_string(&calib).unwrap()).unwrap();
        let mut fast = FastTracker::new(tracker_calib, TrackerConfig::default()).unwrap();
        let f = frame(&calib);
        let found = fast.reference().track(&f.rgb, w, h, PixelFormat::Rgb8).unwrap();
        assert_eq!(found.robots.len(), 6, "{w}x{h}: {found:?}");
        group.bench_function(format!("track_reference_{w}x{h}"), |b| {
            b.iter(|| {
                fast.reference()
                    .track(black_box(&f.rgb), w, h, PixelFormat::Rgb8)
                    .unwrap()
            })
        });
        group.bench_function(format!("track_fast_{w}x{h}"), |b| {
            b.iter(|| fast.track(black_box(&f.rgb), w, h, PixelFormat::Rgb8).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
