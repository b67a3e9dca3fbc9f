//! Mutation fuzzing of every loader users feed by hand: the scene loader, the camera
//! calibration, calibrated parameters and tracker settings, and both log readers. Each
//! gets valid seed files mutated at random (bytes flipped, cut, spliced, numbers replaced
//! by extremes, TOML/JSON/CSV tokens and bytes that are not UTF-8 inserted); every result
//! must be a value or an error with a message, never a panic. A mutant that is not UTF-8
//! text goes to the loader as a file, as a user's would, and must be refused naming the
//! file and UTF-8. `OMNI_FUZZ_EXECS` sets the executions per loader (default 3000;
//! `make fuzz` runs 10^6 each).

use omni_scene::Scene;
use omni_scenes::lab_log::calibration::CalibratedParams;
use omni_scenes::lab_log::{read_any, robotino_log, twin_log};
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

/// Byte sequences that are not UTF-8: a lone continuation byte, a cut two-byte sequence,
/// an overlong encoding, a UTF-16 surrogate, a byte no UTF-8 has, a Latin-1 `é`.
const NOT_UTF8: &[&[u8]] = &[&[0x80], &[0xC3], &[0xC0, 0xAF], &[0xED, 0xA0, 0x80], &[0xFF], &[0xE9]];

/// One to four random edits of `seed`.
fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len() + 1);
        match rng.below(9) {
            0 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                // ASCII: bytes that are not UTF-8 come from the edit below, in a share of
                // the mutants that keeps the file round trips they need affordable.
                b[i] = rng.next() as u8 & 0x7F;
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
    // One mutant in 16 gets a sequence that is not UTF-8.
    if rng.below(16) == 0 {
        let t = NOT_UTF8[rng.below(NOT_UTF8.len())];
        let at = rng.below(b.len() + 1);
        b.splice(at..at, t.iter().copied());
    }
    b
}

fn execs() -> usize {
    std::env::var("OMNI_FUZZ_EXECS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000)
}

thread_local! {
    /// Whether this thread is feeding a loader, whose own panics are what the fuzzer looks
    /// for and are kept out of the log.
    static FUZZING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Installs, once per process, a panic hook that is quiet on a fuzzing thread only: the
/// other tests of this binary, running beside it, still print their failures.
fn quiet_while_fuzzing() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !FUZZING.with(|f| f.get()) {
                default(info);
            }
        }));
    });
}

/// Fails the test with `message`, shown: the thread is no longer quiet.
fn fail(message: String) -> ! {
    FUZZING.with(|f| f.set(false));
    panic!("{message}")
}

/// How a loader is fed: text (the parser) and a file (what the CLI calls with a path).
struct Loader<T, F> {
    text: T,
    file: F,
}

/// Feeds `execs()` mutants of `seeds` to `loader`: UTF-8 text to its parser, anything else
/// as a file, which must be refused naming the file and UTF-8. A panic fails with the
/// input written out.
fn fuzz<T, F>(name: &str, seeds: &[Vec<u8>], loader: Loader<T, F>)
where
    T: Fn(&str) -> Result<(), String> + std::panic::RefUnwindSafe,
    F: Fn(&Path) -> Result<(), String> + std::panic::RefUnwindSafe,
{
    // A loader's own panics are what this looks for; keep their messages out of the log.
    quiet_while_fuzzing();
    FUZZING.with(|f| f.set(true));
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join(format!("{name}.input"));
    let mut rng = Rng::new(0x0f22_0000 ^ name.len() as u64);
    let (mut ok, mut refused, mut not_text) = (0usize, 0usize, 0usize);
    for k in 0..execs() {
        let input = mutate(&seeds[k % seeds.len()], &mut rng);
        let outcome = match std::str::from_utf8(&input) {
            Ok(text) => std::panic::catch_unwind(|| (loader.text)(text)),
            Err(_) => {
                std::fs::write(&file, &input).unwrap();
                not_text += 1;
                let shown = file.display().to_string();
                match std::panic::catch_unwind(|| (loader.file)(&file)) {
                    Ok(Ok(())) => fail(format!("{name}: execution {k}: a file that is not UTF-8 was accepted")),
                    Ok(Err(m)) if !(m.contains(&shown) && m.contains("UTF-8")) => fail(format!(
                        "{name}: execution {k}: a file that is not UTF-8 refused without naming it and UTF-8: {m:?}"
                    )),
                    other => other,
                }
            }
        };
        match outcome {
            Ok(Ok(())) => ok += 1,
            Ok(Err(message)) if message.trim().is_empty() => fail(format!("{name}: an error without a message")),
            Ok(Err(_)) => refused += 1,
            Err(_) => {
                let out = std::env::temp_dir().join(format!("omnitwin-fuzz-{name}-{k}"));
                std::fs::write(&out, &input).unwrap();
                fail(format!(
                    "{name}: the loader panicked on execution {k}; input in {}",
                    out.display()
                ));
            }
        }
    }
    FUZZING.with(|f| f.set(false));
    println!(
        "{name}: {} executions, {ok} accepted, {refused} refused with a message ({not_text} not UTF-8, as files)",
        execs()
    );
    assert!(refused > 0, "{name}: the mutations never broke the input");
    assert!(not_text > 0, "{name}: no input that is not UTF-8 was tried");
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
    let text = |t: &str| {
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
    };
    let file = |p: &Path| Scene::load(p).map(|_| ()).map_err(|e| e.to_string());
    fuzz("scene", &seeds, Loader { text, file });
}

#[test]
fn camera_calibration_loader_never_panics() {
    let text = |t: &str| {
        CameraCalibration::parse(t, "cam.json")
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    let file = |p: &Path| CameraCalibration::load(p).map(|_| ()).map_err(|e| e.to_string());
    fuzz(
        "camera-calibration",
        &[read("twin/camera-model/cameras/lab.json")],
        Loader { text, file },
    );
}

#[test]
fn calibrated_parameters_loader_never_panics() {
    let profile = omni_twin::profile::RobotProfile::built_in("robotino").unwrap();
    let text = |t: &str| {
        let p = CalibratedParams::parse(t, Path::new("params.json")).map_err(|e| e.to_string())?;
        p.apply(&mut profile.clone())
    };
    let file = |p: &Path| CalibratedParams::load(p).map(|_| ()).map_err(|e| e.to_string());
    let seeds = [read("docs/calibration/robotino-gray-surface.json")];
    fuzz("calibrated-parameters", &seeds, Loader { text, file });
}

#[test]
fn tracker_settings_loader_never_panics() {
    let full = serde_json::to_vec_pretty(&TrackerConfig::default()).unwrap();
    let text = |t: &str| TrackerConfig::parse(t, "tracker.json").map(|_| ());
    let file = |p: &Path| TrackerConfig::load(p).map(|_| ());
    let seeds = [full, read("tests/data/bad/tracker-hue-out-of-range.json")];
    fuzz("tracker-settings", &seeds, Loader { text, file });
}

#[test]
fn robotino_log_reader_never_panics() {
    let seeds = [
        head("tests/data/robotino/exp144.csv", 12),
        head("tests/data/robotino/exp156.csv", 8),
    ];
    let text = |t: &str| {
        let run = robotino_log::parse(Path::new("exp.csv"), t).map_err(|e| e.to_string())?;
        let span = run.duration();
        assert!(span > 0.0 && span <= robotino_log::MAX_LOG_SPAN_S, "span {span}");
        Ok(())
    };
    let file = |p: &Path| read_any(p, 1).map(|_| ()).map_err(|e| e.to_string());
    fuzz("robotino-log", &seeds, Loader { text, file });
}

#[test]
fn agents_log_reader_never_panics() {
    // A valid agents.csv (the first 24 rows of the 4.7 lab experiment at full fidelity,
    // camera columns empty where no frame arrived), so that mutants start from what the
    // twin writes.
    let seed = read("tests/data/agents-4.7-lab.csv");
    let valid = twin_log::parse(Path::new("agents.csv"), std::str::from_utf8(&seed).unwrap(), 1).unwrap();
    assert!(valid.duration() > 0.0);
    let text = |t: &str| {
        let run = twin_log::parse(Path::new("agents.csv"), t, 1).map_err(|e| e.to_string())?;
        assert!(run.duration() > 0.0);
        Ok(())
    };
    let file = |p: &Path| read_any(p, 1).map(|_| ()).map_err(|e| e.to_string());
    fuzz("agents-log", &[seed], Loader { text, file });
}
