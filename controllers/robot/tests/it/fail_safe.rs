//! `omnitwin-robot` with servos on Linux PWM (a sysfs tree under a temporary folder),
//! driving on the lab's poses, then stopped by SIGINT, SIGTERM or SIGHUP (the servos
//! neutral, the channels disabled and `agents.csv` whole once it has exited) or killed
//! by SIGKILL (its watchdog parks the servos).

use super::robot_process::{RUN, agent, key};
use omni_protocol::{CameraPose, Header, LAB, Outgoing, Packet, RunCommand, RunControl};
use omni_robot::pwm_servo_drive::PwmChannel;
use omni_robot::robot_config::{BodyConfig, RobotConfig};
use omni_robot::servo_pulse::ServoPulse;
use std::io::{BufRead, BufReader};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A folder laid out like `/sys/class/pwm/pwmchip0`, its three channels exported.
fn sysfs() -> tempfile::TempDir {
    let root = tempfile::tempdir().unwrap();
    std::fs::write(root.path().join("export"), "").unwrap();
    for m in 0..3 {
        let dir = root.path().join(format!("pwm{m}"));
        std::fs::create_dir(&dir).unwrap();
        for f in ["period", "duty_cycle", "enable"] {
            std::fs::write(dir.join(f), "0").unwrap();
        }
    }
    root
}

fn read(chip: &Path, m: u32, f: &str) -> String {
    std::fs::read_to_string(chip.join(format!("pwm{m}")).join(f)).unwrap()
}

/// Whether every servo stands at its neutral pulse with its channel disabled.
fn parked(chip: &Path) -> bool {
    (0..3).all(|m| read(chip, m, "duty_cycle") == "1500000" && read(chip, m, "enable") == "0")
}

/// A robot alone whose servos are channels 0 to 2 of `chip`, taking the lab's packets
/// from `lab` when given.
pub fn pwm_config(chip: &Path, lab: Option<SocketAddr>) -> RobotConfig {
    RobotConfig {
        run: RUN,
        key: key(),
        robots: 1,
        agent: agent(),
        start: [0.0; 3],
        listen: "127.0.0.1:0".parse().unwrap(),
        peers: Vec::new(),
        lab,
        arena: Some([-2.0, -2.0, 2.0, 2.0]),
        max_run_time_s: 600.0,
        controller: Default::default(),
        body: BodyConfig::Pwm {
            channels: std::array::from_fn(|m| PwmChannel {
                chip: chip.to_path_buf(),
                channel: m as u32,
                direction: 1.0,
            }),
            pulse: ServoPulse::default(),
        },
        obstacles: Vec::new(),
        pose_timeout_s: 1.0,
        max_age_s: 5.0,
        max_ahead_s: 0.5,
    }
}

/// The robot's configuration (its lab the test's socket `lab`), written to `dir`.
fn config(dir: &Path, chip: &Path, lab: SocketAddr) -> PathBuf {
    let path = dir.join("robot.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&pwm_config(chip, Some(lab))).unwrap(),
    )
    .unwrap();
    path
}

/// The robot program on `config`, and the address it said it listens on.
fn start(config: &Path, out: &Path) -> (Child, SocketAddr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_omnitwin-robot"))
        .arg("--config")
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(["--start-wait", "20"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let line = lines.next().expect("the robot says where it listens").unwrap();
    let addr = line
        .strip_prefix("omnitwin-robot: listening on ")
        .unwrap_or_else(|| panic!("{line}"))
        .parse()
        .unwrap();
    std::thread::spawn(move || lines.for_each(drop));
    (child, addr)
}

/// The lab: a start, then a pose of the robot at the origin every 0.1 s (its target at
/// 0.5 m makes it drive) until every servo is off neutral.
fn drive_until_moving(lab: &UdpSocket, robot: SocketAddr, chip: &Path) {
    let mut out = Outgoing::new(RUN, LAB, key());
    let begun = Instant::now();
    let start = Packet::RunControl(
        Header::default(),
        RunControl {
            command: RunCommand::Start,
            at: 0.0,
        },
    );
    lab.send_to(&out.frame(start), robot).unwrap();
    loop {
        assert!(begun.elapsed() < Duration::from_secs(10), "the servos never moved");
        let t = begun.elapsed().as_secs_f64();
        let pose = CameraPose {
            robot: 0,
            frame: 0,
            exposed_at: t,
            x: 0.0,
            y: 0.0,
            psi: 0.0,
            sent_at: t,
        };
        lab.send_to(&out.frame(Packet::CameraPose(Header::default(), pose)), robot)
            .unwrap();
        if (0..3).all(|m| read(chip, m, "duty_cycle") != "1500000") && read(chip, 0, "enable") == "1" {
            return;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn wait(child: &mut Child, limit: Duration) -> std::process::ExitStatus {
    let begun = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        assert!(begun.elapsed() < limit, "still running after {limit:?}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Regression: SIGTERM or Ctrl-C left the servos driving and `agents.csv` a 0-byte
/// `.partial`.
#[test]
fn a_signal_leaves_the_servos_neutral_and_the_log_whole() {
    for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        let (chip, dir) = (sysfs(), tempfile::tempdir().unwrap());
        let lab = UdpSocket::bind("127.0.0.1:0").unwrap();
        let cfg = config(dir.path(), chip.path(), lab.local_addr().unwrap());
        let out = dir.path().join("out");
        let (mut child, robot) = start(&cfg, &out);
        drive_until_moving(&lab, robot, chip.path());
        assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
        let status = wait(&mut child, Duration::from_secs(5));
        assert_eq!(status.code(), Some(128 + sig), "signal {sig}");
        assert!(parked(chip.path()), "signal {sig}: servos not parked");
        let mut report = String::new();
        std::io::Read::read_to_string(&mut child.stdout.take().unwrap(), &mut report).unwrap();
        let report: serde_json::Value = serde_json::from_str(&report).unwrap();
        assert_eq!(report["ending"], "signal", "{report}");
        let log = std::fs::read_to_string(out.join("agents.csv")).expect("agents.csv under its own name");
        let ticks = report["ticks"].as_u64().unwrap();
        assert!(
            ticks >= 1 && log.lines().count() as u64 == ticks + 1,
            "{ticks} ticks: {log}"
        );
        let leftovers: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(leftovers, ["agents.csv"], "signal {sig}");
    }
}

#[test]
fn a_robot_killed_outright_has_its_servos_parked_by_its_watchdog() {
    let (chip, dir) = (sysfs(), tempfile::tempdir().unwrap());
    let lab = UdpSocket::bind("127.0.0.1:0").unwrap();
    let cfg = config(dir.path(), chip.path(), lab.local_addr().unwrap());
    let (mut child, robot) = start(&cfg, &dir.path().join("out"));
    drive_until_moving(&lab, robot, chip.path());
    child.kill().unwrap();
    wait(&mut child, Duration::from_secs(5));
    let begun = Instant::now();
    while !parked(chip.path()) {
        assert!(
            begun.elapsed() < Duration::from_secs(5),
            "the watchdog did not park the servos"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}
