//! Frames the tracker must survive, each with its documented result (never a panic), the
//! same from the reference and the fast tracker:
//! - empty buffer or zero size: `TrackError::Empty`;
//! - a buffer that is not width x height x 3 (wrong size or channel count): `BufferSize`;
//! - a frame of another size than the calibration: `WrongSize`;
//! - all black, or all one colour: no robots and no objects (a frame-sized blob is larger
//!   than `max_area_px`);
//! - two robots of the same colour: both reported, each with its own heading marker;
//! - a marker cut by the image border: what is visible is reported, nothing panics.

use omni_scene::Colour;
use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::frame_renderer::{FrameScene, RobotMarkers, render};
use omni_vision::{Calibration, Detections, FastTracker, PixelFormat, TrackError, Tracker, TrackerConfig};
use omni_vision_check::difference;
use std::sync::{Mutex, OnceLock};

/// The reference and the fast tracker; every frame goes through both, which must agree.
struct Both(&'static Mutex<FastTracker>);

impl Both {
    fn track(&self, pixels: &[u8], w: u32, h: u32, format: PixelFormat) -> Result<Detections, TrackError> {
        let mut fast = self.0.lock().unwrap();
        let reference = fast.reference().track(pixels, w, h, format);
        let quick = fast.track(pixels, w, h, format);
        match (&reference, &quick) {
            (Ok(a), Ok(b)) => assert!(difference(a, b) <= 0.1, "fast {b:?} vs reference {a:?}"),
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
            _ => panic!("fast {quick:?} vs reference {reference:?}"),
        }
        reference
    }
}

fn tracker() -> Both {
    static FAST: OnceLock<Mutex<FastTracker>> = OnceLock::new();
    Both(FAST.get_or_init(|| {
        let cal: Calibration = Calibration::default_lab();
        Mutex::new(FastTracker::new(cal, TrackerConfig::default()).unwrap())
    }))
}

fn robot(x: f64, y: f64, colour: Colour) -> RobotMarkers {
    RobotMarkers {
        robot: 0,
        pose: [x, y, 0.5],
        height: 0.12,
        colour: colour.camera_rgb(),
        centre_size: 0.06,
        heading_offset: 0.08,
        heading_diameter: 0.04,
        heading_colour: Colour::Yellow.camera_rgb(),
        velocity: [0.0; 3],
        dots: [None; omni_twin::frame_renderer::MAX_PATTERN_DOTS],
    }
}

#[test]
fn malformed_buffers_are_errors() {
    let t = tracker();
    assert!(matches!(t.track(&[], 0, 0, PixelFormat::Rgb8), Err(TrackError::Empty)));
    let rgba = vec![0u8; 640 * 480 * 4];
    assert!(matches!(
        t.track(&rgba, 640, 480, PixelFormat::Rgb8),
        Err(TrackError::BufferSize { .. })
    ));
    let small = vec![0u8; 320 * 240 * 3];
    assert!(matches!(
        t.track(&small, 320, 240, PixelFormat::Rgb8),
        Err(TrackError::WrongSize { .. })
    ));
}

#[test]
fn blank_frames_have_no_detections() {
    let t = tracker();
    for colour in [[0, 0, 0], [0, 210, 0], [235, 235, 0], [255, 255, 255]] {
        let frame: Vec<u8> = std::iter::repeat_n(colour, 640 * 480).flatten().collect();
        let d = t.track(&frame, 640, 480, PixelFormat::Rgb8).unwrap();
        assert!(d.robots.is_empty() && d.objects.is_empty(), "{colour:?}: {d:?}");
    }
}

#[test]
fn two_robots_of_one_colour_are_both_reported() {
    let cal = CameraCalibration::default_lab();
    let f = render(
        &cal,
        &FrameScene {
            robots: vec![robot(-0.4, 0.0, Colour::Green), robot(0.4, 0.2, Colour::Green)],
            discs: vec![],
        },
    );
    let d = tracker().track(&f.rgb, f.width, f.height, PixelFormat::Rgb8).unwrap();
    assert_eq!(d.robots.len(), 2, "{d:?}");
    assert!(
        d.robots
            .iter()
            .all(|r| r.colour == "green" && (r.psi - 0.5).abs() < 0.05),
        "{d:?}"
    );
}

#[test]
fn markers_cut_by_the_border_do_not_panic() {
    let cal = CameraCalibration::default_lab();
    // The centre square straddles the left image edge.
    let left = cal.project([-1.3, 0.0, 0.12]).unwrap();
    assert!(left[0] < 10.0, "{left:?}");
    let f = render(
        &cal,
        &FrameScene {
            robots: vec![robot(-1.3, 0.0, Colour::Blue)],
            discs: vec![],
        },
    );
    let d = tracker().track(&f.rgb, f.width, f.height, PixelFormat::Rgb8).unwrap();
    assert!(d.robots.len() + d.objects.len() <= 2, "at most the two markers: {d:?}");
}

#[test]
fn floor_targets_use_their_own_plane_height() {
    let cal = CameraCalibration::default_lab();
    let target = omni_twin::frame_renderer::DiscMarker {
        centre: [0.9, 0.6],
        radius: 0.05,
        height: 0.0,
        colour: Colour::Red.camera_rgb(),
    };
    let f = render(
        &cal,
        &FrameScene {
            robots: vec![],
            discs: vec![target],
        },
    );
    let json: Calibration = Calibration::default_lab();
    let mut config = TrackerConfig::default();
    let at_default = Tracker::new(json.clone(), config.clone())
        .track(&f.rgb, f.width, f.height, PixelFormat::Rgb8)
        .unwrap();
    config.object_heights.insert("red".into(), 0.0);
    let on_floor = Tracker::new(json, config)
        .track(&f.rgb, f.width, f.height, PixelFormat::Rgb8)
        .unwrap();
    let err = |d: &omni_vision::Detections| (d.objects[0].x - 0.9).hypot(d.objects[0].y - 0.6);
    eprintln!(
        "floor target: {:.1} mm mapped at 0.1 m, {:.2} mm on its own plane",
        err(&at_default) * 1e3,
        err(&on_floor) * 1e3
    );
    assert!(err(&on_floor) < 2e-3 && err(&at_default) > 20e-3);
}

#[test]
fn tall_robot_near_the_corner_needs_the_marker_plane() {
    let cal = CameraCalibration::default_lab();
    let mut r = robot(1.05, 0.75, Colour::Green);
    r.height = 0.1;
    let f = render(
        &cal,
        &FrameScene {
            robots: vec![r],
            discs: vec![],
        },
    );
    let json: Calibration = Calibration::default_lab();
    let at = |h: f64| {
        let config = TrackerConfig {
            robot_height: h,
            ..TrackerConfig::default()
        };
        let d = Tracker::new(json.clone(), config)
            .track(&f.rgb, f.width, f.height, PixelFormat::Rgb8)
            .unwrap();
        (d.robots[0].x - 1.05).hypot(d.robots[0].y - 0.75)
    };
    let (floor, plane) = (at(0.0), at(0.1));
    eprintln!(
        "tall robot at the corner: floor-plane mapping {:.1} mm off, marker-plane mapping {:.2} mm",
        floor * 1e3,
        plane * 1e3
    );
    assert!(
        floor > 0.04,
        "a floor homography puts tall robots tens of mm off: {floor}"
    );
    assert!(plane < 2e-3, "{plane}");
}
