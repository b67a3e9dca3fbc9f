//! The OpenCV tracker on clean rendered frames of the default lab camera: over 1000 random
//! placements of 4 robots and 2 obstacles, position error median <= 1 mm and max <= 3 mm,
//! heading error median <= 0.5 deg, every robot detected.

use omni_scenes::runner::seed::SplitMix64;
use omni_scenes::scene::Colour;
use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::frame_renderer::{DiscMarker, FrameScene, RobotMarkers, render};
use omni_vision::{Calibration, PixelFormat, Tracker, TrackerConfig};

const ROBOT_COLOURS: [Colour; 4] = [Colour::Green, Colour::Magenta, Colour::Blue, Colour::Cyan];

fn placement(rng: &mut SplitMix64) -> FrameScene {
    let mut taken: Vec<[f64; 2]> = Vec::new();
    let mut spot = |rng: &mut SplitMix64, clearance: f64| loop {
        let p = [rng.uniform(-1.0, 1.0), rng.uniform(-0.7, 0.7)];
        if taken.iter().all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > clearance) {
            taken.push(p);
            return p;
        }
    };
    let robots = ROBOT_COLOURS
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let p = spot(rng, 0.35);
            RobotMarkers {
                robot: i,
                pose: [p[0], p[1], rng.uniform(-std::f64::consts::PI, std::f64::consts::PI)],
                height: 0.12,
                colour: c.camera_rgb(),
                centre_size: 0.06,
                heading_offset: 0.08,
                heading_diameter: 0.04,
                heading_colour: Colour::Yellow.camera_rgb(),
            }
        })
        .collect();
    let discs = (0..2)
        .map(|_| DiscMarker {
            centre: spot(rng, 0.35),
            radius: 0.08,
            height: 0.1,
            colour: Colour::Red.camera_rgb(),
        })
        .collect();
    FrameScene { robots, discs }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn clean_frames_meet_the_accuracy_budget() {
    let render_cal = CameraCalibration::default_lab();
    let cal: Calibration = serde_json::from_str(include_str!("../../twin/cameras/lab.json")).unwrap();
    let tracker = Tracker::new(cal, TrackerConfig::default());
    let mut rng = SplitMix64::new(42);
    let (mut pos, mut head, mut missed, mut ghosts) = (Vec::new(), Vec::new(), 0, 0);
    for _ in 0..1000 {
        let scene = placement(&mut rng);
        let frame = render(&render_cal, &scene);
        let d = tracker
            .track(&frame.rgb, frame.width, frame.height, PixelFormat::Rgb8)
            .unwrap();
        for m in &scene.robots {
            let name = ROBOT_COLOURS[m.robot].name();
            match d.robots.iter().find(|r| r.colour == name) {
                Some(r) => {
                    pos.push((r.x - m.pose[0]).hypot(r.y - m.pose[1]));
                    let e = (r.psi - m.pose[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                        - std::f64::consts::PI;
                    head.push(e.abs().to_degrees());
                }
                None => missed += 1,
            }
        }
        ghosts += d.robots.len().saturating_sub(4);
        assert_eq!(
            d.objects.iter().filter(|o| o.colour == "red").count(),
            2,
            "both obstacles seen: {d:?}"
        );
    }
    let max = pos.iter().copied().fold(0.0, f64::max);
    let (pm, hm) = (median(&mut pos), median(&mut head));
    let hmax = head.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "clean frames: position median {:.3} mm, max {:.3} mm; heading median {hm:.3} deg, max {hmax:.3} deg; missed {missed}, ghosts {ghosts}",
        pm * 1e3,
        max * 1e3
    );
    assert_eq!(missed, 0, "detection rate 100 %");
    assert_eq!(ghosts, 0, "no false positives");
    assert!(pm <= 1e-3 && max <= 3e-3, "position median {pm} max {max}");
    assert!(hm <= 0.5, "heading median {hm} deg");
}
