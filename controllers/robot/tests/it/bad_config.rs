//! `omnitwin-robot` refuses a configuration that would do harm or nonsense, naming the
//! file and field with exit status 2, before it touches a socket or a servo.

use super::fail_safe::pwm_config;
use omni_robot::robot_config::{BodyConfig, RobotConfig};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// The robot program on `config` (a file), in `cwd`: its exit code and stderr, within 10 s.
fn refused(config: &Path, cwd: &Path) -> (Option<i32>, String) {
    let begun = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_omnitwin-robot"))
        .arg("--config")
        .arg(config)
        .arg("--out")
        .arg(cwd.join("out"))
        .args(["--start-wait", "1"])
        .current_dir(cwd)
        .output()
        .unwrap();
    assert!(
        begun.elapsed() < Duration::from_secs(10),
        "it took {:?}",
        begun.elapsed()
    );
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// One change that spoils a configuration.
type Change = Box<dyn Fn(&mut RobotConfig)>;

#[test]
fn a_harmful_configuration_is_refused_by_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let chip = dir.path().join("pwmchip0");
    std::fs::create_dir(&chip).unwrap();
    let cases: Vec<(&str, Change, &str)> = vec![
        (
            "period",
            Box::new(|c| c.agent.period = 1e-9),
            "field `agent`: period: must be 0.001 to 60 s",
        ),
        (
            "one channel",
            Box::new(|c| {
                if let BodyConfig::Pwm { channels, .. } = &mut c.body {
                    channels[1].channel = 0;
                }
            }),
            "field `body.channels`: wheels 1 and 2 are both on channel 0",
        ),
        (
            "empty chip",
            Box::new(|c| {
                if let BodyConfig::Pwm { channels, .. } = &mut c.body {
                    channels[2].chip = "".into();
                }
            }),
            "field `body.channels`: wheel 3: chip `` must be an absolute path",
        ),
        (
            "span",
            Box::new(|c| {
                if let BodyConfig::Pwm { pulse, .. } = &mut c.body {
                    pulse.span_ns = 0;
                }
            }),
            "field `body.pulse`: span_ns: must be greater than 0",
        ),
        (
            "peer port 0",
            Box::new(|c| c.peers = vec!["127.0.0.1:0".parse().unwrap()]),
            "field `peers`: 127.0.0.1:0 has port 0",
        ),
        (
            "huge timeout",
            Box::new(|c| c.max_run_time_s = 1e308),
            "field `max_run_time_s`: 1.00000e308 must be in (0, 86400] s",
        ),
    ];
    for (name, change, want) in cases {
        let mut cfg = pwm_config(&chip, None);
        change(&mut cfg);
        let path = dir.path().join(format!("{}.json", name.replace(' ', "-")));
        std::fs::write(&path, serde_json::to_string(&cfg).unwrap()).unwrap();
        let (code, err) = refused(&path, dir.path());
        assert_eq!(code, Some(2), "{name}: {err}");
        assert!(
            err.contains(&path.display().to_string()) && err.contains(want),
            "{name}: {err}"
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    // Nothing was written beside it: no `export` in the current folder, no channel set up.
    assert!(!dir.path().join("export").exists());
    assert!(std::fs::read_dir(&chip).unwrap().next().is_none());
}

/// Regression: `--config /dev/zero` read until memory ran out.
#[test]
fn an_endless_or_keyless_configuration_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = refused(Path::new("/dev/zero"), dir.path());
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("/dev/zero") && err.contains("larger than"), "{err}");
    let mut cfg = serde_json::to_value(pwm_config(Path::new("/sys/class/pwm/pwmchip0"), None)).unwrap();
    cfg.as_object_mut().unwrap().remove("key");
    let path = dir.path().join("keyless.json");
    std::fs::write(&path, cfg.to_string()).unwrap();
    let (code, err) = refused(&path, dir.path());
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("field `key`") && err.contains("omnitwin robot-config"),
        "{err}"
    );
}
