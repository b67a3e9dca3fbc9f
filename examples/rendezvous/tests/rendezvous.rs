//! The example crate as a user runs it: its own `omnitwin` knows the law, runs its scene,
//! logs its columns, refuses bad parameters by field; the plain `omnitwin` does not know it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/rendezvous.toml")
}

fn twin(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_omnitwin-rendezvous"))
        .args(args)
        .output()
        .expect("the example's omnitwin starts")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The last row of each robot in `agents.csv`: `(x, y)` of its estimate and its cells.
fn last_rows(agents: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = agents.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(str::to_string).collect()).collect();
    let last = rows[rows.len() - 4..].to_vec();
    (header, last)
}

#[test]
fn the_group_gathers_a_spacing_apart_with_the_law_s_own_columns_in_its_logs() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("run");
    let o = twin(&[
        "run",
        scene().to_str().unwrap(),
        "--fidelity",
        "dynamic",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let agents = std::fs::read_to_string(dir.join("agents.csv")).unwrap();
    let (header, last) = last_rows(&agents);
    for c in omnitwin_rendezvous::COLUMNS {
        assert!(header.iter().any(|h| h == c), "agents.csv has `{c}`: {header:?}");
    }
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let at: Vec<[f64; 2]> = last
        .iter()
        .map(|r| [r[col("est_x")].parse().unwrap(), r[col("est_y")].parse().unwrap()])
        .collect();
    let mut sides = Vec::new();
    for i in 0..4 {
        for j in i + 1..4 {
            sides.push((at[i][0] - at[j][0]).hypot(at[i][1] - at[j][1]));
        }
    }
    let (near, far) = sides.iter().fold((f64::MAX, 0.0f64), |(a, b), &d| (a.min(d), b.max(d)));
    // Four at spacing d = 0.4 m end in a square of side d (1 + sqrt 2) / (2 sqrt 2) = 0.34 m.
    assert!((near - 0.341).abs() < 0.02, "closest pair {near} m");
    assert!((far - 0.341 * 2f64.sqrt()).abs() < 0.03, "farthest pair {far} m");
    for r in &last {
        assert_eq!(r[col("neighbours")], "3", "each hears the other three: {r:?}");
        let spread: f64 = r[col("spread")].parse().unwrap();
        assert!((spread - far).abs() < 0.01, "spread {spread} against {far}");
    }
    let mcap = std::fs::read(dir.join("run.mcap")).unwrap();
    let named = |s: &str| mcap.windows(s.len()).any(|w| w == s.as_bytes());
    assert!(
        named("omnitwin.AgentRecordRendezvous") && named("centroid_x"),
        "run.mcap carries the law's record"
    );
}

#[test]
fn a_bad_parameter_is_named_by_its_field_and_an_unknown_one_too() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(scene()).unwrap();
    for (from, to, field) in [
        ("gain = 0.4 ", "gain = -1.0 ", "controller.params.gain"),
        ("range = 3.0 ", "rnage = 3.0 ", "controller.params.rnage"),
        ("spacing = 0.4 ", "spacing = 1e309 ", "controller.params.spacing"),
    ] {
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, good.replacen(from, to, 1)).unwrap();
        let o = twin(&["check", bad.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(
            text(&o).contains(field) && text(&o).contains("bad.toml"),
            "{field}: {}",
            text(&o)
        );
    }
}

#[test]
fn a_program_that_did_not_register_the_law_names_the_ones_it_knows() {
    // This test process never calls `register()`: it is the plain `omnitwin`'s case.
    let e = omni_scene::Scene::load(&scene()).unwrap_err().to_string();
    assert!(
        e.contains("controller.kind") && e.contains("`rendezvous` is not a controller") && e.contains("thesis"),
        "{e}"
    );
    omnitwin_rendezvous::register();
    let s = omni_scene::Scene::load(&scene()).unwrap();
    assert_eq!(s.controller.kind, "rendezvous");
    assert_eq!(s.controller.columns(), omnitwin_rendezvous::COLUMNS);
}

#[test]
fn the_law_s_own_robot_program_runs_it_in_lockstep_against_the_twin_as_the_twin_runs_it() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("world");
    let robot = env!("CARGO_BIN_EXE_rendezvous-robot");
    let cmd = format!("{robot} --config {{config}} --out {{out}}");
    let scene = scene();
    let o = twin(&[
        "world",
        scene.to_str().unwrap(),
        "--lockstep",
        "--fidelity",
        "dynamic",
        "--external",
        "all",
        "--controller-cmd",
        &cmd,
        "--no-plot",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    // Each robot's program logged the law's own columns; the group gathered as in `run`.
    let mut ends = Vec::new();
    for k in 1..=4 {
        let agents = std::fs::read_to_string(dir.join(format!("robot-{k}/agents.csv"))).unwrap();
        let mut lines = agents.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert!(
            header.contains(&"spread") && header.contains(&"centroid_x"),
            "{header:?}"
        );
        let last: Vec<&str> = lines.last().unwrap().split(',').collect();
        let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
        ends.push([
            last[col("est_x")].parse::<f64>().unwrap(),
            last[col("est_y")].parse::<f64>().unwrap(),
        ]);
    }
    let near = (0..4)
        .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
        .map(|(i, j)| (ends[i][0] - ends[j][0]).hypot(ends[i][1] - ends[j][1]))
        .fold(f64::MAX, f64::min);
    assert!((near - 0.341).abs() < 0.02, "closest pair {near} m");
}
