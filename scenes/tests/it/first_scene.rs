//! `docs/scenes.md`'s "Your first scene", as a new user follows it: its scene is the
//! shipped `scenes/examples/first-scene.toml` byte for byte, and every command of the
//! section runs as written (from a folder holding the repository's `scenes/`), each run
//! keeping `d_o` and `d_c` and reaching its target. And the sweep of a safety distance on
//! the crossing triangles that breached `d_c` with one partner at a time.

use crate::binary::omnitwin;
use std::path::Path;

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// The fenced blocks of `lang` in the section of `chapter` under `heading`.
fn blocks(chapter: &str, heading: &str, lang: &str) -> Vec<String> {
    let text = std::fs::read_to_string(repo().join(chapter)).unwrap();
    let start = text
        .find(heading)
        .unwrap_or_else(|| panic!("{chapter} has no {heading}"));
    let section = &text[start + heading.len()..];
    let section = &section[..section.find("\n## ").unwrap_or(section.len())];
    let mut out = Vec::new();
    let mut rest = section;
    let open = format!("```{lang}\n");
    while let Some(i) = rest.find(&open) {
        let body = &rest[i + open.len()..];
        let end = body.find("```").unwrap();
        out.push(body[..end].to_string());
        rest = &body[end..];
    }
    out
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn every_command_of_your_first_scene_runs_as_written_and_keeps_its_distances() {
    let toml = blocks("docs/scenes.md", "## Your first scene", "toml");
    let shipped = std::fs::read_to_string(repo().join("scenes/examples/first-scene.toml")).unwrap();
    assert_eq!(toml.first(), Some(&shipped), "the chapter shows the shipped scene");
    let commands = blocks("docs/scenes.md", "## Your first scene", "sh");
    let commands: Vec<&str> = commands
        .iter()
        .flat_map(|b| b.lines())
        .filter(|l| !l.trim().is_empty())
        .collect();
    assert!(commands.len() >= 5, "{commands:?}");
    let here = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(repo().join("scenes"), here.path().join("scenes")).unwrap();
    for line in &commands {
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(words[0], "omnitwin", "{line}");
        let out = omnitwin().current_dir(here.path()).args(&words[1..]).output().unwrap();
        assert!(out.status.success(), "{line}: {}", String::from_utf8_lossy(&out.stderr));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("warning"), "{line}: {err}");
    }
    for fidelity in ["kinematic", "dynamic", "full"] {
        let s = summary(&here.path().join(format!("runs/first-{fidelity}")));
        let margin = |k: &str| s[k]["margin_m"].as_f64().unwrap();
        assert!(
            margin("min_obstacle_distance") >= -0.005,
            "{fidelity}: {}",
            s["min_obstacle_distance"]
        );
        assert!(
            margin("min_robot_distance") >= -0.005,
            "{fidelity}: {}",
            s["min_robot_distance"]
        );
        assert_eq!(s["target"]["reached"], true, "{fidelity}: {}", s["target"]);
        if fidelity != "kinematic" {
            assert_eq!(s["contacts"]["robot_obstacle"], 0, "{fidelity}");
        }
    }
    let results = std::fs::read_to_string(here.path().join("runs/first-sweep/results.csv")).unwrap();
    let rows: Vec<&str> = results.lines().skip(1).collect();
    assert_eq!(rows.len(), 6, "{results}");
    assert!(rows.iter().all(|r| r.contains(",ok,")), "{results}");
}

/// Regression: with one partner at a time, every `d_c` from 0.30 to 0.40 m was breached
/// by 9-29 mm in the crossing, and at 0.30 m robots touched; and contacts were counted
/// for rapier's speculative contacts with robots 2 cm apart.
#[test]
fn a_sweep_of_d_c_on_the_crossing_triangles_breaches_nothing_and_touches_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin()
        .args([
            "sweep",
            "scenes/examples/crossing-triangles.toml",
            "--set",
            "fidelity=\"kinematic\",\"dynamic\",\"full\"",
            "--set",
            "controller.collision.distance=0.3:0.4:6",
            "--runs",
            "2",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let results = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    let mut lines = results.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 36);
    for r in &rows {
        let margin: f64 = r[col("min_robot_margin_m")].parse().unwrap();
        assert!(margin >= -0.005, "{r:?}");
        assert!(r[col("robot_robot_contacts")].parse::<u64>().unwrap_or(0) == 0, "{r:?}");
        assert_eq!(r[col("outcome")], "ok", "{r:?}");
    }
}
