//! Every shipped scene at every fidelity it can run at gives the logs pinned in
//! `tests/data/pinned-logs.txt`, byte for byte (a 64-bit FNV-1a hash of each file), and
//! the `run.mcap` written from them (with the camera's frames at full fidelity). A
//! restructure must leave them as they are; a change that means to change them rewrites
//! the file with `OMNI_PIN_LOGS=1 cargo test ... pinned_logs` and says why in its commit.

use omni_runner::run::run_scene;
use omni_runner::runner::{Fidelity, RUN_FILES, RunOptions};
use omni_scene::Scene;
use omni_tests::repo_root;
use omni_twin::seed::fnv1a;
use std::path::Path;

/// Simulated seconds of each pinned run: long enough for every plugin to act (camera
/// frames, the network, contacts), short enough for the suite.
const PINNED_SECONDS: f64 = 2.0;

/// One line per scene, fidelity and log: `<scene file> <fidelity> <log> <hash>`.
fn hashes() -> String {
    let mut files: Vec<_> = ["scenes/thesis", "scenes/examples"]
        .iter()
        .flat_map(|d| {
            std::fs::read_dir(repo_root().join(d))
                .unwrap()
                .flatten()
                .map(|e| e.path())
        })
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let mut out = String::new();
    for file in files {
        let rel = file.strip_prefix(repo_root()).unwrap().display().to_string();
        // Loaded by its path from the test's folder (tests/), not the checkout's absolute
        // one: run.mcap holds the summary, which names the scene file as it was given.
        let mut scene = Scene::load(&Path::new("..").join(&rel)).unwrap_or_else(|e| panic!("{e}"));
        scene.set_duration(PINNED_SECONDS.min(scene.duration)).unwrap();
        for fidelity in [Fidelity::Kinematic, Fidelity::Dynamic, Fidelity::Full] {
            if fidelity == Fidelity::Full && scene.fidelity != Fidelity::Full {
                continue;
            }
            let dir = tempfile::tempdir().unwrap();
            let opts = RunOptions {
                fidelity,
                out_dir: dir.path().to_path_buf(),
                progress: false,
                plot: false,
                video: None,
                window: false,
                camera_images: true,
            };
            let report = run_scene(&scene, &opts).unwrap_or_else(|e| panic!("{rel} {}: {e}", fidelity.name()));
            omni_mcap::write_run_mcap(dir.path(), &scene.as_run_at(fidelity), &report.camera_images)
                .unwrap_or_else(|e| panic!("{rel} {}: {e}", fidelity.name()));
            // Every log a run writes; the summary holds wall times.
            for log in RUN_FILES.iter().filter(|f| f.ends_with(".csv") || f.ends_with(".mcap")) {
                if let Ok(bytes) = std::fs::read(dir.path().join(log)) {
                    out.push_str(&format!("{rel} {} {log} {:016x}\n", fidelity.name(), fnv1a(&bytes)));
                }
            }
        }
    }
    out
}

#[test]
fn every_shipped_scene_gives_its_pinned_logs() {
    let path = repo_root().join("tests/data/pinned-logs.txt");
    let now = hashes();
    if std::env::var_os("OMNI_PIN_LOGS").is_some() {
        std::fs::write(&path, &now).unwrap();
        return;
    }
    let pinned = std::fs::read_to_string(&path).expect("tests/data/pinned-logs.txt: pin with OMNI_PIN_LOGS=1");
    let differ: Vec<String> = now
        .lines()
        .zip(pinned.lines())
        .filter(|(a, b)| a != b)
        .map(|(a, b)| format!("now    {a}\npinned {b}"))
        .collect();
    assert!(
        differ.is_empty() && now.lines().count() == pinned.lines().count(),
        "logs differ from the pinned ones:\n{}",
        differ.join("\n")
    );
}

#[test]
fn the_hash_tells_one_byte_apart() {
    assert_ne!(fnv1a(b"t,robot,x\n0,1,0.5\n"), fnv1a(b"t,robot,x\n0,1,0.6\n"));
    assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
}
