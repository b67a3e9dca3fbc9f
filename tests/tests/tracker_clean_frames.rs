//! The OpenCV tracker on clean rendered frames of the default lab camera: over 1000 random
//! placements of 4 robots and 2 obstacles, position error median <= 1 mm and max <= 3 mm,
//! heading error median <= 0.5 deg, every robot and obstacle detected, nothing invented,
//! and the fast tracker within 0.1 px of the reference.

use omni_scenes::camera::vision_check::check;
use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::degradation::Degradations;
use omni_vision::{Calibration, TrackerConfig};

#[test]
fn clean_frames_meet_the_accuracy_budget() {
    let cal: Calibration = serde_json::from_str(include_str!("../../twin/cameras/lab.json")).unwrap();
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
    assert!(
        r.position_mm[0] <= 1.0 && r.position_mm[2] <= 3.0,
        "position {:?} mm",
        r.position_mm
    );
    assert!(r.heading_deg[0] <= 0.5, "heading {:?} deg", r.heading_deg);
    assert!(
        r.fast_vs_reference_px <= 0.1,
        "fast tracker off by {} px",
        r.fast_vs_reference_px
    );
}
