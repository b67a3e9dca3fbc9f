//! Mutation fuzzing of every loader users feed by hand: the scene loader, the camera
//! calibration, calibrated parameters and tracker settings, and both log readers. Each
//! gets valid seed files mutated at random (bytes flipped, cut, spliced, numbers replaced
//! by extremes, TOML/JSON/CSV tokens inserted); every result must be a value or an error
//! with a message, never a panic. `OMNI_FUZZ_EXECS` sets the executions per loader
//! (default 3000; `make fuzz` runs 10^6 each).

use omni_scene::Scene;
use omni_scenes::lab_log::calibration::CalibratedParams;
use omni_scenes::lab_log::{robotino_log, twin_log};
use omni_tests::repo_root;
use omni_twin::camera_calibration::CameraCalibration;
use omni_vision::TrackerConfig;
use std::path::Path;

/// Tokens that break parsers in interesting ways.
const TOKENS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e309",
    "-1",
    "0",
    "-0.0",
    "1e-320",
    "99999999999999999999",
    "\"",
    "'",
    "[",
    "]",
    "{",
    "}",
    "=",
    ",",
    ";",
    ":",
    "\n",
    "\r\n",
    "\t",
    "#",
    "[[faults]]\nkind = \"servo-dead\"\n",
    "[[robots]]\n",
    "kind = \"colour-swap\"",
    "robots = [1, 1]",
    "true",
    "null",
    "\u{0}",
    "é",
    "🦀",
    "..",
    "+",
    "e",
];

/// Numbers at the edge of what a float holds, and of what a scene may hold.
const EXTREMES: &[&str] = &[
    "1e19",
    "-1e19",
    "1e200",
    "1e307",
    "-1e307",
    "1.7976931348623157e308",
    "4e-324",
    "1e6",
    "1000.001",
    "86400.01",
];

/// The fuzzer's own stream (the twin's SplitMix64), so a failure is replayed from its seed.
struct Rng(omni_twin::seed::SplitMix64);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(omni_twin::seed::SplitMix64::new(seed))
    }

    fn next(&mut self) -> u64 {
        self.0.next_u64()
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One to four random edits of `seed`.
fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len() + 1);
        match rng.below(9) {
            0 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] = rng.next() as u8;
            }
            1 => {
                let end = (at + 1 + rng.below(24)).min(b.len());
                b.drain(at.min(end)..end);
            }
            2 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                b.splice(at..at, t.iter().copied());
            }
            3 => b.truncate(at),
            4 => {
                // Replace the number starting near `at` with an extreme.
                let start = (at..b.len()).find(|&i| b[i].is_ascii_digit()).unwrap_or(b.len());
                let end = (start..b.len())
                    .find(|&i| !(b[i].is_ascii_digit() || b[i] == b'.'))
                    .unwrap_or(b.len());
                let t = TOKENS[rng.below(10)].as_bytes();
                b.splice(start..end, t.iter().copied());
            }
            5 => {
                // Duplicate a line elsewhere.
                let text = b.clone();
                let lines: Vec<&[u8]> = text.split(|&c| c == b'\n').collect();
                let line = lines[rng.below(lines.len())].to_vec();
                b.splice(at..at, line.into_iter().chain([b'\n']));
            }
            6 => {
                // Replace the number starting near `at` with one at the edge of a float.
                let start = (at..b.len()).find(|&i| b[i].is_ascii_digit()).unwrap_or(b.len());
                let end = (start..b.len())
                    .find(|&i| !(b[i].is_ascii_digit() || b[i] == b'.'))
                    .unwrap_or(b.len());
                let t = EXTREMES[rng.below(EXTREMES.len())].as_bytes();
                b.splice(start..end, t.iter().copied());
            }
            7 => {
                // Every row at one time: the first field of each line after the first
                // (the time column of both log formats) set equal.
                let text = String::from_utf8_lossy(&b).into_owned();
                let lines: Vec<String> = text
                    .split('\n')
                    .enumerate()
                    .map(|(i, l)| match l.find([',', ';']) {
                        Some(cut) if i > 0 && l.starts_with(|c: char| c.is_ascii_digit()) => {
                            format!("1000{}", &l[cut..])
                        }
                        _ => l.to_string(),
                    })
                    .collect();
                b = lines.join("\n").into_bytes();
            }
            _ => {
                let end = (at + rng.below(8)).min(b.len());
                for c in &mut b[at..end] {
                    *c = b"0123456789-.e,;=[]{}\" \n"[rng.below(23)];
                }
            }
        }
    }
    b
}

fn execs() -> usize {
    std::env::var("OMNI_FUZZ_EXECS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000)
}

/// Feeds `execs()` mutants of `seeds` to `load`; a panic fails with the input written out.
fn fuzz(name: &str, seeds: &[Vec<u8>], load: impl Fn(&str) -> Result<(), String> + std::panic::RefUnwindSafe) {
    // A loader's own panics are what this looks for; keep their messages out of the log.
    std::panic::set_hook(Box::new(|_| {}));
    let mut rng = Rng::new(0x0f22_0000 ^ name.len() as u64);
    let (mut ok, mut refused) = (0usize, 0usize);
    for k in 0..execs() {
        let input = mutate(&seeds[k % seeds.len()], &mut rng);
        let text = String::from_utf8_lossy(&input);
        match std::panic::catch_unwind(|| load(&text)) {
            Ok(Ok(())) => ok += 1,
            Ok(Err(message)) => {
                assert!(!message.trim().is_empty(), "{name}: an error without a message");
                refused += 1;
            }
            Err(_) => {
                let _ = std::panic::take_hook();
                let out = std::env::temp_dir().join(format!("omnitwin-fuzz-{name}-{k}"));
                std::fs::write(&out, &input).unwrap();
                panic!(
                    "{name}: the loader panicked on execution {k}; input in {}",
                    out.display()
                );
            }
        }
    }
    let _ = std::panic::take_hook();
    println!(
        "{name}: {} executions, {ok} accepted, {refused} refused with a message",
        execs()
    );
    assert!(refused > 0, "{name}: the mutations never broke the input");
}

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(repo_root().join(rel)).unwrap()
}

/// The first `n` lines of a file.
fn head(rel: &str, n: usize) -> Vec<u8> {
    let text = String::from_utf8(read(rel)).unwrap();
    text.lines().take(n).collect::<Vec<_>>().join("\n").into_bytes()
}

#[test]
fn scene_loader_never_panics() {
    let seeds: Vec<Vec<u8>> = [
        "scenes/thesis/4.7-four-robot-square-lab.toml",
        "scenes/thesis/5.7-four-agents-obstacles-mission.toml",
        "scenes/thesis/6-search-and-rescue.toml",
        "tests/data/bad/scene-fault-wrong-field.toml",
    ]
    .iter()
    .map(|f| read(f))
    .collect();
    let path = repo_root().join("scenes/thesis/fuzz.toml");
    fuzz("scene", &seeds, |t| {
        let s = Scene::parse(t, &path).map_err(|e| e.to_string())?;
        // What the loader promises of every scene it accepts.
        let far = s
            .robots
            .iter()
            .map(|r| r.pose.position())
            .chain(s.obstacles.iter().map(|o| o.position));
        for p in far.chain(s.target.iter().map(|t| t.position)) {
            assert!(p.x.abs() <= omni_scene::MAX_COORDINATE && p.y.abs() <= omni_scene::MAX_COORDINATE);
        }
        assert!(s.duration > 0.0 && s.duration <= omni_scene::MAX_DURATION && s.steps() >= 1);
        Ok(())
    });
}

#[test]
fn camera_calibration_loader_never_panics() {
    fuzz("camera-calibration", &[read("twin/cameras/lab.json")], |t| {
        CameraCalibration::parse(t, "cam.json")
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
}

#[test]
fn calibrated_parameters_loader_never_panics() {
    let profile = omni_twin::profile::RobotProfile::built_in("robotino").unwrap();
    fuzz(
        "calibrated-parameters",
        &[read("docs/calibration/robotino-gray-surface.json")],
        |t| {
            let p = CalibratedParams::parse(t, Path::new("params.json")).map_err(|e| e.to_string())?;
            p.apply(&mut profile.clone())
        },
    );
}

#[test]
fn tracker_settings_loader_never_panics() {
    let full = serde_json::to_vec_pretty(&TrackerConfig::default()).unwrap();
    fuzz(
        "tracker-settings",
        &[full, read("tests/data/bad/tracker-hue-out-of-range.json")],
        |t| TrackerConfig::parse(t, "tracker.json").map(|_| ()),
    );
}

#[test]
fn robotino_log_reader_never_panics() {
    let seeds = [
        head("tests/data/robotino/exp144.csv", 12),
        head("tests/data/robotino/exp156.csv", 8),
    ];
    fuzz("robotino-log", &seeds, |t| {
        let run = robotino_log::parse(Path::new("exp.csv"), t).map_err(|e| e.to_string())?;
        let span = run.duration();
        assert!(span > 0.0 && span <= robotino_log::MAX_LOG_SPAN_S, "span {span}");
        Ok(())
    });
}

#[test]
fn agents_log_reader_never_panics() {
    fuzz(
        "agents-log",
        &[head("tests/data/bad/agents-not-a-number.csv", 12)],
        |t| {
            let run = twin_log::parse(Path::new("agents.csv"), t, 1).map_err(|e| e.to_string())?;
            assert!(run.duration() > 0.0);
            Ok(())
        },
    );
}
