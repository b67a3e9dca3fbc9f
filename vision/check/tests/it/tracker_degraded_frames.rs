//! Every degradation preset against its stated error budget (the README's table) and
//! against this test's own bounds near what is measured: 300 random placements each
//! through the degraded lab camera, tracked by the reference and the fast tracker, each
//! scored against the true poses; the two must agree within 0.1 px.

use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::degradation_preset::{PRESET_NAMES, preset};
use omni_vision::{Calibration, TrackerConfig};
use omni_vision_check::{VisionReport, budget, check};

/// Measured per preset (seed 1, 300 placements; docs/camera.md): position median, p95 and
/// max (mm), heading median (deg), robots found, false positives. The same for both
/// trackers.
const MEASURED: [(&str, [f64; 4], f64, usize); 11] = [
    ("lab", [0.22, 0.60, 1.43, 0.14], 1.0, 0),
    ("dim", [0.33, 1.03, 11.24, 0.21], 1.0, 0),
    ("bright", [0.21, 0.59, 1.43, 0.14], 1.0, 0),
    ("warm", [0.25, 0.66, 1.70, 0.19], 1.0, 0),
    ("glare", [0.23, 0.78, 18.47, 0.15], 0.986, 1),
    ("defocus", [0.24, 0.59, 1.09, 0.17], 1.0, 0),
    ("motion", [0.21, 0.60, 1.86, 0.14], 1.0, 0),
    ("noisy", [0.29, 0.69, 1.22, 0.21], 1.0, 0),
    ("jpeg", [0.46, 1.07, 2.23, 0.39], 1.0, 0),
    ("dropped", [0.21, 0.58, 1.43, 0.14], 1.0, 0),
    ("latency", [4.11, 8.15, 9.44, 1.39], 1.0, 0),
];

/// Medians and 95th percentiles may grow to 2.5 times what is measured, the max (one frame
/// decides it) to 1.5 times; a robot fewer found or a false positive more fails.
const TYPICAL: f64 = 2.5;
const WORST: f64 = 1.5;

fn within_measured(name: &str, r: &VisionReport) {
    let (_, m, found, false_positives) = MEASURED
        .iter()
        .find(|(n, ..)| *n == name)
        .unwrap_or_else(|| panic!("{name} has no measured row"));
    let bounds = [m[0] * TYPICAL, m[1] * TYPICAL, m[2] * WORST];
    for (who, position, heading, rate) in [
        ("reference", r.position_mm, r.heading_deg, r.detection_rate),
        ("fast", r.fast_position_mm, r.fast_heading_deg, r.fast_detection_rate),
    ] {
        for k in 0..3 {
            assert!(
                position[k] <= bounds[k],
                "{name}, {who} tracker: position {position:?} mm against {bounds:?}"
            );
        }
        assert!(
            heading[0] <= m[3] * TYPICAL,
            "{name}, {who} tracker: heading {heading:?} deg against {}",
            m[3] * TYPICAL
        );
        assert!(
            rate >= found - 1e-9,
            "{name}, {who} tracker: found {rate} against {found}"
        );
    }
    assert!(
        r.false_positives <= *false_positives,
        "{name}: {} false positives",
        r.false_positives
    );
}

/// The preset's report, checked; made once per preset (the latency test reads two again).
fn run(name: &'static str) -> VisionReport {
    type Reports = std::collections::HashMap<&'static str, std::sync::Arc<std::sync::OnceLock<VisionReport>>>;
    static REPORTS: std::sync::LazyLock<std::sync::Mutex<Reports>> = std::sync::LazyLock::new(Default::default);
    let cell = REPORTS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .entry(name)
        .or_default()
        .clone();
    cell.get_or_init(|| checked(name)).clone()
}

fn checked(name: &str) -> VisionReport {
    let cal: Calibration = Calibration::default_lab();
    let d = preset(name).unwrap();
    let r = check(
        &CameraCalibration::default_lab(),
        &cal,
        &TrackerConfig::default(),
        name,
        &d,
        300,
        1,
    )
    .unwrap();
    let b = budget(name).unwrap();
    eprintln!("{name}: {r:?}\n  budget {b:?}");
    assert!(r.within(&b), "{name} misses its budget: {r:?} vs {b:?}");
    within_measured(name, &r);
    r
}

macro_rules! preset_tests {
    ($($test:ident: $name:literal,)*) => {
        $(#[test]
        fn $test() {
            run($name);
        })*

        #[test]
        fn every_preset_has_a_test_and_a_budget() {
            let tested = [$($name),*];
            for p in PRESET_NAMES {
                // `clean` has the 1000-placement test, `dropped` its own below.
                assert!(tested.contains(&p) || p == "clean" || p == "dropped", "preset {p} has no test");
                assert!(budget(p).is_some(), "preset {p} has no budget");
            }
        }
    };
}

preset_tests! {
    lab_preset_meets_its_budget: "lab",
    dim_preset_meets_its_budget: "dim",
    bright_preset_meets_its_budget: "bright",
    warm_preset_meets_its_budget: "warm",
    glare_preset_meets_its_budget: "glare",
    defocus_preset_meets_its_budget: "defocus",
    motion_preset_meets_its_budget: "motion",
    noisy_preset_meets_its_budget: "noisy",
    jpeg_preset_meets_its_budget: "jpeg",
    latency_preset_meets_its_budget: "latency",
}

#[test]
fn dropped_frames_are_not_counted_as_misses() {
    let r = run("dropped");
    assert!(
        r.delivered < r.frames && r.delivered > r.frames * 7 / 10,
        "{} of {}",
        r.delivered,
        r.frames
    );
    assert_eq!(r.detection_rate, 1.0);
}

#[test]
fn latency_costs_what_the_robots_move_meanwhile() {
    let lab = run("lab");
    let late = run("latency");
    // Speeds are uniform up to 85 mm/s, so 0.1 s of latency costs about 4 mm at the median.
    assert!(
        late.position_mm[0] > lab.position_mm[0] + 2.0,
        "{:?} vs {:?}",
        late.position_mm,
        lab.position_mm
    );
    assert!(late.position_mm[2] <= 8.5 + lab.position_mm[2] + 1.0);
}
