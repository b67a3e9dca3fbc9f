//! The same scene and seed give byte-identical logs.

use omni_tests::{run, thesis_scene};

#[test]
fn same_scene_same_seed_gives_identical_logs() {
    for stem in ["6-search-and-rescue", "5.8-two-robots-obstacle-target-lab"] {
        let scene = thesis_scene(stem);
        let (a, b) = (run(&scene), run(&scene));
        for file in ["poses.csv", "agents.csv"] {
            let (x, y) = (
                std::fs::read(a.file(file)).unwrap(),
                std::fs::read(b.file(file)).unwrap(),
            );
            assert!(x.len() > 1000, "{stem}/{file} has content");
            assert!(x == y, "{stem}/{file} differs between two identical runs");
        }
        // summary.json is identical except for its wall-clock `performance` block.
        let strip = |mut v: serde_json::Value| {
            v.as_object_mut().unwrap().remove("performance");
            v
        };
        assert_eq!(strip(a.summary.clone()), strip(b.summary.clone()));
    }
}
