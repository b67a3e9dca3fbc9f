//! The corpus of hand-written bad files (`tests/data/bad`): each gives exactly its
//! documented error, naming the file, where and the fix. Paths in the messages are shown
//! relative to the repository.

use omni_scene::Scene;
use omni_scenes::lab_log::calibration::CalibratedParams;
use omni_scenes::lab_log::{read_any, robotino_log, twin_log};
use omni_tests::repo_root;
use omni_twin::camera_calibration::CameraCalibration;
use omni_twin::profile::RobotProfile;
use omni_vision::TrackerConfig;

/// The error the loader for `name` gives (by its prefix), paths relative to the repo.
pub fn error_of(name: &str) -> String {
    let path = repo_root().join("tests/data/bad").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let e = match name.split('-').next().unwrap() {
        "scene" => Scene::load(&path).err().map(|e| e.to_string()),
        "robotino" => robotino_log::parse(&path, &text).err().map(|e| e.to_string()),
        "agents" => twin_log::parse(&path, &text, 1).err().map(|e| e.to_string()),
        "camera" => CameraCalibration::parse(&text, &path.display().to_string())
            .err()
            .map(|e| e.to_string()),
        "params" => match CalibratedParams::parse(&text, &path) {
            Err(e) => Some(e.to_string()),
            // As `--profile ntnu-omni --params <file>` reports it.
            Ok(p) => p
                .apply(&mut RobotProfile::built_in("ntnu-omni").unwrap())
                .err()
                .map(|e| format!("{}: {e}", path.display())),
        },
        "tracker" => TrackerConfig::parse(&text, &path.display().to_string()).err(),
        other => panic!("no loader for `{other}` files"),
    };
    let root = format!("{}/", repo_root().display());
    e.unwrap_or_else(|| panic!("{name} loads without an error"))
        .replace(&root, "")
}

#[test]
fn every_bad_file_gives_its_documented_error() {
    let dir = repo_root().join("tests/data/bad");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "README.md")
        .collect();
    names.sort();
    let mut report = String::new();
    for n in &names {
        report.push_str(&format!("{n}\n    {}\n", error_of(n)));
    }
    println!("{report}");
    let expected = std::fs::read_to_string(dir.join("README.md")).unwrap();
    let listed: String = expected
        .split("<!-- corpus -->\n")
        .nth(1)
        .expect("README.md lists the corpus after <!-- corpus -->")
        .to_string();
    assert_eq!(report, listed.trim_end_matches("```\n").trim_start_matches("```\n"));
    // `read_any` tells the formats apart and gives the same errors.
    let robotino = dir.join("robotino-wrong-unit.csv");
    assert_eq!(
        read_any(&robotino, 1)
            .unwrap_err()
            .to_string()
            .replace(&format!("{}/", repo_root().display()), ""),
        error_of("robotino-wrong-unit.csv")
    );
}
