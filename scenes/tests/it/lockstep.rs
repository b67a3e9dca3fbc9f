//! `omnitwin world --lockstep`: the robots' programs started by the world, the run on
//! simulated time, byte-identical twice (with network loss too), in Rust and in Python;
//! a program that exits or never answers fails the run by name, its logs kept.

use super::lab_processes::{SCENE, omnitwin, repo, robot_program};
use std::path::Path;
use std::process::Output;

fn world(out: &Path, fidelity: &str, cmd: &str, extra: &[&str]) -> Output {
    omnitwin()
        .args([
            "world",
            SCENE,
            "--lockstep",
            "--external",
            "all",
            "--no-plot",
            "--fidelity",
            fidelity,
        ])
        .args(["--controller-cmd", cmd, "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Every file under `dir` (relative path, bytes), `summary.json` less its `performance`.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let mut bytes = std::fs::read(&p).unwrap();
            if p.file_name().unwrap() == "summary.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                v.as_object_mut().unwrap().remove("performance");
                bytes = serde_json::to_vec(&v).unwrap();
            }
            out.push((p.strip_prefix(dir).unwrap().display().to_string(), bytes));
        }
    }
    out.sort();
    out
}

fn twice_alike(fidelity: &str, cmd: &str, extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let runs: Vec<_> = ["run-1", "run-2"]
        .iter()
        .map(|r| {
            let out = dir.path().join(r);
            let o = world(&out, fidelity, cmd, extra);
            assert!(o.status.success(), "{}", text(&o));
            files(&out)
        })
        .collect();
    let names: Vec<&String> = runs[0].iter().map(|f| &f.0).collect();
    for k in 1..=4 {
        let own = format!("robot-{k}/agents.csv");
        assert!(cmd.contains("robot.py") || names.contains(&&own), "{own} in {names:?}");
    }
    assert_eq!(names, runs[1].iter().map(|f| &f.0).collect::<Vec<_>>());
    for (a, b) in runs[0].iter().zip(&runs[1]) {
        assert!(a.1 == b.1, "{} differs between two lockstep runs", a.0);
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&runs[0].iter().find(|f| f.0 == "summary.json").unwrap().1).unwrap();
    let x = &summary["external"];
    assert_eq!(x["lockstep"], true);
    for r in x["robots"].as_array().unwrap() {
        assert!(r["commands"].as_u64().unwrap() >= 50, "{r}");
    }
}

#[test]
fn two_lockstep_runs_of_four_robot_programs_are_alike_byte_for_byte() {
    let cmd = format!("{} --config {{config}} --out {{out}}", robot_program().display());
    twice_alike("dynamic", &cmd, &["--duration", "10"]);
}

#[test]
fn two_lockstep_runs_at_full_fidelity_with_five_percent_loss_are_alike() {
    let cmd = format!("{} --config {{config}} --out {{out}}", robot_program().display());
    twice_alike("full", &cmd, &["--duration", "6", "--set", "network.loss=0.05"]);
}

#[test]
fn two_lockstep_runs_of_python_robots_are_alike() {
    let cmd = format!(
        "python3 {} --config {{config}} --goal 0,0",
        repo().join("examples/python/robot.py").display()
    );
    twice_alike("dynamic", &cmd, &["--duration", "6"]);
}

/// Regression: the world reserved each robot's port from the OS, let it go and started
/// the program, and under load another socket took it first (`Address already in use`).
#[test]
fn the_world_s_own_programs_bind_ports_of_the_os_s_choice_and_say_which() {
    let dir = tempfile::tempdir().unwrap();
    let seen = dir.path().join("configs");
    std::fs::create_dir(&seen).unwrap();
    let cmd = format!(
        "cp {{config}} {}/robot-{{robot}}.json && exec {} --config {{config}} --out {{out}}",
        seen.display(),
        robot_program().display()
    );
    let o = world(&dir.path().join("run"), "dynamic", &cmd, &["--duration", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    for k in 1..=4 {
        let c: serde_json::Value =
            serde_json::from_slice(&std::fs::read(seen.join(format!("robot-{k}.json"))).unwrap()).unwrap();
        let listen = c["listen"].as_str().unwrap();
        assert!(
            listen.ends_with(":0"),
            "robot {k} is given {listen}, not a port of its own choice"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("run/summary.json")).unwrap()).unwrap();
    for r in summary["external"]["robots"].as_array().unwrap() {
        assert!(r["commands"].as_u64().unwrap() >= 5, "every robot was reached: {r}");
    }
}

#[test]
fn a_controller_that_exits_fails_the_run_with_its_status_and_last_words_and_the_logs_stay() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = world(
        &out,
        "dynamic",
        "echo {config} >/dev/null; echo 'no such law' >&2; exit 3",
        &[],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("exited (exit status: 3)") && t.contains("no such law"),
        "{t}"
    );
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["external"]["ended_by"], "failed");
    assert!(out.join("poses.csv").is_file());
}

/// Runs `cmd` in lockstep with `wait` (a flag and its seconds) and checks that the run
/// fails saying `says`, its programs killed rather than waited for, its logs kept.
fn fails_in_time(cmd: &str, wait: [&str; 2], says: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let began = std::time::Instant::now();
    let o = world(&out, "dynamic", cmd, &wait);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains(says), "{}", text(&o));
    assert!(
        began.elapsed().as_secs_f64() < 20.0,
        "the programs were killed, not waited for"
    );
    assert!(out.join("summary.json").is_file());
}

#[test]
fn a_controller_that_never_answers_times_out_naming_the_robot_and_the_tick() {
    // Listens where its configuration says, tells the world so, and never answers.
    let mute = format!(
        "python3 -c \"import sys, time; sys.path.insert(0, sys.argv[2]); from omnitwin.config import RobotConfig; from omnitwin.protocol import Link; link = Link(RobotConfig.load(sys.argv[1])); [(link.say_listening(), time.sleep(0.1)) for _ in range(300)]\" {{config}} {}",
        repo().join("python/omnitwin/src").display()
    );
    let says = "gave no wheel command for its tick at t = 0.000 s within 0.5 s";
    fails_in_time(&mute, ["--tick-timeout", "0.5"], says);
}

/// The bug: a program that never said where it listens held the run for a fixed 60 s,
/// which no test could wait for and no user could shorten.
#[test]
fn a_controller_that_never_says_where_it_listens_fails_the_run_naming_the_robot() {
    // Runs, but never tells the world its port.
    let silent = "python3 -c 'import sys, time; time.sleep(30)' {config}";
    let says = "robot 1 did not say where it listens within 0.5 s (--listen-timeout)";
    fails_in_time(silent, ["--listen-timeout", "0.5"], says);
    // A wait that is no wait is refused before anything starts.
    let dir = tempfile::tempdir().unwrap();
    let refused = dir.path().join("refused");
    let o = world(&refused, "dynamic", silent, &["--listen-timeout", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("--listen-timeout 0: give seconds in (0, 3600]"),
        "{}",
        text(&o)
    );
    assert!(!refused.exists());
}

#[test]
fn a_command_without_its_config_and_a_lockstep_at_kinematic_fidelity_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let o = world(&dir.path().join("a"), "dynamic", "omnitwin-robot", &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("has no {config}"), "{}", text(&o));
    let o = world(&dir.path().join("b"), "kinematic", "x {config}", &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("give --fidelity dynamic or full"), "{}", text(&o));
    assert!(
        !dir.path().join("b").exists(),
        "refused before anything started or was written"
    );
}

/// `omnitwin sweep` of `SCENE` at dynamic fidelity with every robot outside, into `out`.
fn outside_sweep(out: &Path, extra: &[&str]) -> Output {
    let cmd = format!("{} --config {{config}} --out {{out}}", robot_program().display());
    omnitwin()
        .args([
            "sweep",
            SCENE,
            "--set",
            "network.loss=0,0.05",
            "--runs",
            "2",
            "--duration",
            "3",
        ])
        .args([
            "--fidelity",
            "dynamic",
            "--external",
            "all",
            "--controller-cmd",
            &cmd,
            "--out",
        ])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn two_shards_of_a_sweep_of_robot_programs_side_by_side_run_each_run_once_on_ports_of_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let shards: Vec<_> = ["1/2", "2/2"]
        .iter()
        .map(|s| {
            let out = out.clone();
            let s = s.to_string();
            std::thread::spawn(move || outside_sweep(&out, &["--shard", &s, "--jobs", "2"]))
        })
        .collect();
    for s in shards {
        let o = s.join().unwrap();
        assert!(o.status.success(), "{}", text(&o));
    }
    let results = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let ids: Vec<&str> = results.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(ids, ["p0-r0", "p0-r1", "p1-r0", "p1-r1"], "{results}");
    assert!(!results.contains("failed"), "{results}");
    for id in &ids {
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("runs").join(id).join("summary.json")).unwrap()).unwrap();
        let robots = summary["external"]["robots"].as_array().unwrap();
        assert!(robots.iter().all(|r| r["commands"] == 31), "{id}: {robots:?}");
        assert!(out.join("runs").join(id).join("robot-4/agents.csv").is_file());
    }
    let again = outside_sweep(&out, &[]);
    assert!(text(&again).contains("4 done already, 0 to run"), "{}", text(&again));
}

/// `omnitwin <args> --out <out>`, refused with exit 2 and a message holding `says`.
fn refused(args: &[&str], out: &Path, says: &str) {
    let o = omnitwin().args(args).arg("--out").arg(out).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains(says), "{}", text(&o));
    assert!(!out.exists(), "refused before anything was written");
}

#[test]
fn a_sweep_with_robots_outside_but_no_program_or_a_program_but_none_outside_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let says = "give the program that plays them with --controller-cmd";
    refused(&["sweep", SCENE, "--external", "all"], &dir.path().join("a"), says);
    let says = "name them with --external";
    refused(
        &["soak", SCENE, "--controller-cmd", "x {config}"],
        &dir.path().join("b"),
        says,
    );
    let args = [
        "sweep",
        SCENE,
        "--fidelity",
        "kinematic",
        "--external",
        "all",
        "--controller-cmd",
        "x {config}",
    ];
    refused(&args, &dir.path().join("c"), "give --fidelity dynamic or full");
}
