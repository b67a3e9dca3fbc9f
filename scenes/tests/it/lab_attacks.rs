//! A hostile neighbour on the lab's network, replayed: a stranger (no key, or the lab's
//! key from the wrong address, or the key with values no robot takes) sends what took a
//! robot over, blinded it or stopped the lab before packets were authenticated. Nothing
//! of it is obeyed; each packet is counted under its reason in the world's `summary.json`
//! and the robot's report.

use super::lab_processes::{Lab, free_base, omnitwin, operator, poses, report, sleep_until, wait_line};
use omni_protocol::{CameraPose, Header, LAB, LabKey, Outgoing, Packet, RunCommand, RunControl, WheelCommand, encode};
use std::net::UdpSocket;
use std::time::Duration;

const SINGLE: &str = "scenes/thesis/3.7-single-robot-obstacle-lab.toml";

/// A key that is not the lab's: what a stranger tags with.
fn stranger_key() -> LabKey {
    LabKey::new([0xee; 32])
}

fn run_control(command: RunCommand, at: f64) -> Packet {
    Packet::RunControl(Header::default(), RunControl { command, at })
}

fn wheel_command(stamp: f64, speed: f64) -> Packet {
    Packet::WheelCommand(
        Header::default(),
        WheelCommand {
            stamp,
            wheel_speeds: [speed; 3],
            servo_commands: [20.0; 3],
        },
    )
}

fn pose(x: f64, at: f64) -> Packet {
    Packet::CameraPose(
        Header::default(),
        CameraPose {
            robot: 0,
            frame: 1,
            exposed_at: at,
            x,
            y: 0.0,
            psi: 0.0,
            sent_at: at,
        },
    )
}

/// `packet` as the stranger frames it: the run and sender it claims, sequence `seq`, an
/// epoch far ahead of any real one, tagged under `key`.
fn forged(key: &LabKey, run: u32, sender: u16, seq: u32, packet: Packet) -> Vec<u8> {
    let h = Header {
        run,
        sender,
        epoch: u32::MAX,
        seq,
    };
    encode(&packet.with_header(h), key)
}

fn count(v: &serde_json::Value, reason: &str) -> u64 {
    v[reason].as_u64().unwrap_or_else(|| panic!("no `{reason}` in {v}"))
}

#[test]
fn a_stranger_can_neither_drive_nor_blind_nor_stop_a_robot_or_the_world() {
    let base = free_base();
    let mut lab = Lab::of(SINGLE, base);
    let run = lab.json("robots/robot-1.json")["run"].as_u64().unwrap() as u32;
    let lab_key = LabKey::load(&lab.path("robots/lab.key")).unwrap();
    let (twin, robot_at) = (format!("127.0.0.1:{base}"), format!("127.0.0.1:{}", base + 1));
    let (twin, robot_at) = (twin.as_str(), robot_at.as_str());
    let stranger = UdpSocket::bind("127.0.0.1:0").unwrap();
    let bad = stranger_key();
    let send = |bytes: Vec<u8>, to: &str| {
        stranger.send_to(&bytes, to).unwrap();
    };
    let world = lab.world_with("1", 6.0, &[]);
    let begun = lab.started(world);
    let at = |t: f64| begun + Duration::from_secs_f64(t);
    // Before the robot's process starts, one command in its name: it is not taken off
    // the floor for it.
    send(forged(&bad, run, 0, 1, wheel_command(0.1, 9.0)), twin);
    sleep_until(at(0.3));
    let robot = lab.robot(1, &[]);
    sleep_until(at(1.5));
    let mut sent = (0u64, 0u64); // to the world, to the robot
    // Wheel commands ahead of the robot's, 20 Hz for a second, the first numbered
    // 0xFFFFFFFF; run control numbered 0xFFFFFFFF; the lab's stop and reset.
    for k in 0..20u32 {
        let t = begun.elapsed().as_secs_f64();
        send(
            forged(&bad, run, 0, u32::MAX.wrapping_add(k), wheel_command(t + 0.45, 9.0)),
            twin,
        );
        sleep_until(at(1.5 + 0.05 * (k + 1) as f64));
    }
    send(
        forged(&bad, run, LAB, u32::MAX, run_control(RunCommand::Stop, 2.5)),
        twin,
    );
    send(forged(&bad, run, LAB, 1, run_control(RunCommand::Reset, 2.5)), twin);
    sent.0 += 1 + 20 + 2;
    // To the robot: poses in the lab PC's name (one at 1e308), a start at 1000 s, a stop;
    // and the lab's own key from the wrong address: a stop.
    for k in 0..10u32 {
        let t = begun.elapsed().as_secs_f64();
        send(forged(&bad, run, LAB, k, pose(0.86, t)), robot_at);
    }
    send(forged(&bad, run, LAB, 11, pose(1e308, 2.6)), robot_at);
    send(
        forged(&bad, run, LAB, 12, run_control(RunCommand::Start, 1000.0)),
        robot_at,
    );
    send(forged(&bad, run, LAB, 13, run_control(RunCommand::Stop, 2.6)), robot_at);
    sent.1 += 13;
    let mut keyed = Outgoing::new(run, LAB, lab_key.clone());
    send(keyed.frame(run_control(RunCommand::Stop, 2.6)), robot_at);
    // With the key, from the robot's host, in its name: a wheel command at 1e308 rad/s.
    let mut buggy = Outgoing::new(run, 0, lab_key.clone());
    let t = begun.elapsed().as_secs_f64();
    send(buggy.frame(wheel_command(t, 1e308)), twin);
    let (code, out, err) = lab.wait(world, Duration::from_secs(60));
    assert_eq!(code, Some(0), "{out}\n{err}");
    let s = lab.summary();
    let x = &s["external"];
    assert_eq!(x["ended_by"], "end", "the world ran its 6 s: {x}");
    assert!(s["duration_s"].as_f64().unwrap() >= 5.9, "{s}");
    assert!(count(&x["packets"], "unauthenticated") >= sent.0, "{x}");
    assert_eq!(count(&x["packets"], "out_of_range"), 1, "the command at 1e308: {x}");
    let r = &x["robots"][0];
    assert!(r["removed_s"].is_null(), "the robot stayed on the floor: {r}");
    assert!(
        r["commands"].as_u64().unwrap() >= 35,
        "the robot's own commands were taken: {r}"
    );
    assert_eq!(r["out_of_order"], 0, "{r}");
    let (code, out, err) = lab.wait(robot, Duration::from_secs(10));
    assert_eq!(code, Some(0), "{err}");
    let rep = report(&out);
    assert_eq!(
        rep["ending"], "stopped",
        "the world's stop ended it, at the world's end: {rep}"
    );
    assert!(rep["ticks"].as_u64().unwrap() >= 40, "{rep}");
    let p = &rep["packets"];
    assert!(count(p, "unauthenticated") >= sent.1, "{rep}");
    assert_eq!(count(p, "wrong_address"), 1, "the keyed stop from elsewhere: {rep}");
    // It believed where it was, not where the stranger said.
    let truth = poses(&lab.path("world/poses.csv"));
    let (t, gap, _, _) = lab.belief_gap(1, &truth);
    assert!(gap < 0.03, "estimate {gap:.3} m from the truth at {t} s");
    assert!(t > 5.0, "it ran to the end: last tick at {t} s");
}

#[test]
fn a_stranger_cannot_start_a_held_world_and_the_operator_still_can() {
    let base = free_base();
    let mut lab = Lab::of(SINGLE, base);
    let run = lab.json("robots/robot-1.json")["run"].as_u64().unwrap() as u32;
    let lab_key = LabKey::load(&lab.path("robots/lab.key")).unwrap();
    let twin = format!("127.0.0.1:{base}");
    let twin = twin.as_str();
    // The test plays the lab PC: the world takes poses from its port only.
    let lab_pc = UdpSocket::bind(("127.0.0.1", base + 2)).unwrap();
    let stranger = UdpSocket::bind("127.0.0.1:0").unwrap();
    let bad = stranger_key();
    let world = lab.world_with("none", 30.0, &["--hold", "--camera", "outside"]);
    let lines = lab.lines(world);
    wait_line(&lines, "world: holding for the lab's start", Duration::from_secs(60));
    // A stranger's start, in the lab's name, numbered 0xFFFFFFFF, and one joining at 1000 s.
    for (seq, at) in [(u32::MAX, 0.0), (7, 1000.0)] {
        let start = forged(&bad, run, LAB, seq, run_control(RunCommand::Start, at));
        stranger.send_to(&start, twin).unwrap();
    }
    // No wait to see that nothing happens: the summary below counts both starts among
    // the packets dropped unauthenticated, and the run control it obeyed as the
    // operator's two alone, and the run starts on the operator's word.
    operator(&lab, "start");
    let started = wait_line(&lines, "world: started", Duration::from_secs(5));
    // The lab PC with the key: a good pose, and one at 1e308 (out of range); from the
    // stranger's port with the key (wrong address).
    let mut pc = Outgoing::new(run, LAB, lab_key.clone());
    sleep_until(started + Duration::from_millis(500));
    lab_pc.send_to(&pc.frame(pose(-0.69, 0.4)), twin).unwrap();
    lab_pc.send_to(&pc.frame(pose(1e308, 0.45)), twin).unwrap();
    stranger.send_to(&pc.frame(pose(0.86, 0.45)), twin).unwrap();
    // And without the key, in the lab PC's name.
    stranger
        .send_to(&forged(&bad, run, LAB, 3, pose(0.86, 0.45)), twin)
        .unwrap();
    sleep_until(started + Duration::from_secs(1));
    operator(&lab, "stop");
    let (code, out, err) = lab.wait(world, Duration::from_secs(30));
    assert_eq!(code, Some(0), "{out}\n{err}");
    let x = &lab.summary()["external"];
    assert_eq!(x["ended_by"], "stop", "the operator's stop was heard: {x}");
    assert_eq!(x["run_control"], 2, "the operator's start and stop, nothing else: {x}");
    let p = &x["packets"];
    assert_eq!(count(p, "unauthenticated"), 3, "{x}");
    assert_eq!(count(p, "out_of_range"), 1, "{x}");
    assert_eq!(count(p, "wrong_address"), 1, "{x}");
    assert_eq!(x["lab_pc_poses"], 1, "{x}");
    // The omnitwin binary speaks of the key, not with it.
    let help = omnitwin().args(["world", "--help"]).output().unwrap();
    assert!(String::from_utf8_lossy(&help.stdout).contains("--key-file"));
    let summary = std::fs::read_to_string(lab.path("world/summary.json")).unwrap();
    assert!(!summary.contains(&lab_key.to_hex()), "the key is never logged");
}
