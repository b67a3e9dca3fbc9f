//! Every degradation preset against its stated error budget (the README's table): 300
//! random placements each through the degraded lab camera, tracked by the reference and
//! the fast tracker, which must agree within 0.1 px.

use omni_scene::vision_check::{VisionReport, budget, check};
use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::degradation_preset::{PRESET_NAMES, preset};
use omni_vision::{Calibration, TrackerConfig};

fn run(name: &str) -> VisionReport {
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
