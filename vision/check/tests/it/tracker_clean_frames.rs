//! The OpenCV tracker on clean rendered frames of the default lab camera: over 1000 random
//! placements of 4 robots and 2 obstacles, both the reference and the fast tracker (every
//! full-fidelity run's default) against the true poses, position and heading, within about
//! 2.5 times what is measured; every robot and obstacle detected, nothing invented, and the
//! fast tracker within 0.1 px of the reference.

use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::degradation::Degradations;
use omni_vision::{Calibration, TrackerConfig};
use omni_vision_check::check;

#[test]
fn clean_frames_meet_the_accuracy_budget() {
    let cal: Calibration = Calibration::default_lab();
    let r = check(
        &CameraCalibration::default_lab(),
        &cal,
        &TrackerConfig::default(),
        "clean",
        &Degradations::default(),
        1000,
        42,
    )
    .unwrap();
    eprintln!(
        "clean frames: position median {:.3} mm, p95 {:.3} mm, max {:.3} mm; heading median {:.3} deg, max {:.3} deg; \
         found {:.1} %, false positives {}, fast vs reference {:.4} px",
        r.position_mm[0],
        r.position_mm[1],
        r.position_mm[2],
        r.heading_deg[0],
        r.heading_deg[2],
        r.detection_rate * 100.0,
        r.false_positives,
        r.fast_vs_reference_px
    );
    assert_eq!(r.delivered, 1000);
    assert_eq!(r.detection_rate, 1.0, "detection rate 100 %");
    assert_eq!(r.obstacle_rate, 1.0, "every obstacle seen");
    assert_eq!(r.false_positives, 0, "no false positives");
    // Measured (seed 42): position median 0.197 mm, p95 0.659 mm, max 1.49 mm; heading
    // median 0.176 deg, max 1.19 deg, the same for both trackers. Held to about 2.5 times
    // the median and p95 and 2 times the max (one frame decides it), not to the library's
    // budget (`vision_check::budget`), so loosening the budget does not loosen this test.
    const POSITION_MM: [f64; 3] = [0.5, 1.6, 3.0];
    const HEADING_MEDIAN_DEG: f64 = 0.45;
    const HEADING_MAX_DEG: f64 = 2.4;
    eprintln!(
        "fast tracker against the truth: position {:?} mm, heading {:?} deg, found {}",
        r.fast_position_mm, r.fast_heading_deg, r.fast_detection_rate
    );
    for (who, position, heading) in [
        ("reference", r.position_mm, r.heading_deg),
        ("fast", r.fast_position_mm, r.fast_heading_deg),
    ] {
        for (k, bound) in POSITION_MM.iter().enumerate() {
            assert!(position[k] <= *bound, "{who} tracker: position {position:?} mm");
        }
        assert!(
            heading[0] <= HEADING_MEDIAN_DEG && heading[2] <= HEADING_MAX_DEG,
            "{who} tracker: heading {heading:?} deg"
        );
    }
    assert_eq!(r.fast_detection_rate, 1.0, "the fast tracker finds every robot");
    assert!(
        r.fast_vs_reference_px <= 0.1,
        "fast tracker off by {} px",
        r.fast_vs_reference_px
    );
}

/// Marker patterns: twelve robots, six blue and six red, numbered by their dots (codes
/// using every digit, 0 to 80), at random places and headings in 200 clean lab frames:
/// both trackers read every code right and place and turn every robot as it is.
#[test]
fn patterns_number_robots_that_share_a_centre_colour() {
    use omni_scene::Colour;
    use omni_scene::marker_layout::{pattern_dots, pattern_layout};
    use omni_twin::frame_renderer::{FrameScene, RobotMarkers, render};
    use omni_vision::{FastTracker, PixelFormat, Tracker};
    let cam = CameraCalibration::default_lab();
    let cal: Calibration = Calibration::default_lab();
    let config = TrackerConfig {
        robot_colours: vec!["blue".into(), "red".into()],
        pattern: Some(pattern_layout()),
        ..Default::default()
    };
    config.validate().unwrap();
    let reference = Tracker::new(cal.clone(), config.clone());
    let mut fast = FastTracker::new(cal, config).unwrap();
    let codes = [0u32, 5, 26, 40, 77, 80];
    let mut seed = 11u64;
    let mut uniform = |lo: f64, hi: f64| {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let (mut worst, mut worst_heading): (f64, f64) = (0.0, 0.0);
    for frame in 0..200 {
        // A 4 x 3 grid 0.5 m apart, each robot jittered and turned at random.
        let robots: Vec<RobotMarkers> = (0..12)
            .map(|i| {
                let colour = if i % 2 == 0 { Colour::Blue } else { Colour::Red };
                RobotMarkers {
                    robot: i,
                    pose: [
                        (i % 4) as f64 * 0.5 - 0.75 + uniform(-0.08, 0.08),
                        (i / 4) as f64 * 0.5 - 0.5 + uniform(-0.08, 0.08),
                        uniform(-std::f64::consts::PI, std::f64::consts::PI),
                    ],
                    height: 0.12,
                    colour: colour.camera_rgb(),
                    centre_size: 0.06,
                    heading_offset: 0.08,
                    heading_diameter: 0.04,
                    heading_colour: Colour::Yellow.camera_rgb(),
                    velocity: [0.0; 3],
                    dots: pattern_dots(codes[i / 2]),
                }
            })
            .collect();
        let f = render(
            &cam,
            &FrameScene {
                robots: robots.clone(),
                discs: Vec::new(),
            },
        );
        let by_reference = reference.track(&f.rgb, f.width, f.height, PixelFormat::Rgb8).unwrap();
        let by_fast = fast.track(&f.rgb, f.width, f.height, PixelFormat::Rgb8).unwrap();
        for d in [&by_reference, &by_fast] {
            assert_eq!(d.robots.len(), 12, "frame {frame}: {:?}", d.robots);
            assert!(d.objects.is_empty(), "frame {frame}: {:?}", d.objects);
            for (i, m) in robots.iter().enumerate() {
                let colour = if i % 2 == 0 { "blue" } else { "red" };
                let found = d
                    .robots
                    .iter()
                    .find(|r| r.colour == colour && r.pattern == Some(codes[i / 2]))
                    .unwrap_or_else(|| panic!("frame {frame}: robot {i} ({colour} {}) not read", codes[i / 2]));
                let e = (found.x - m.pose[0]).hypot(found.y - m.pose[1]);
                worst = worst.max(e);
                let turn = (found.psi - m.pose[2]).sin().asin().abs().to_degrees();
                worst_heading = worst_heading.max(turn);
            }
        }
    }
    eprintln!(
        "patterns: 200 frames of 12 robots, worst position error {:.2} mm, heading {worst_heading:.2} deg",
        worst * 1e3
    );
    // Measured at worst over both trackers: 1.80 mm and 1.40 deg; held to 1.4 and 2 times
    // that (a worst case, where the median tests above leave 2.5 times).
    assert!(worst <= 2.5e-3, "{worst} m");
    assert!(worst_heading <= 2.8, "{worst_heading} deg");
}
