//! One robot process driven by a lab and a body that the test plays on loopback: it
//! starts on the lab's start, ticks at its rate on the poses it is sent, drives the twin's
//! body with what its agent computes, stops the wheels when the poses stop, drops
//! strays, and writes `agents.csv` as the twin does.

use omni_controllers::AgentConfig;
use omni_controllers::agent_config::TargetParams;
use omni_controllers::allocation::OmniGeometry;
use omni_controllers::mission::MissionPlan;
use omni_controllers::observer::ObserverGains;
use omni_controllers::servo_curve::ServoCurve;
use omni_protocol::{CameraPose, Header, LAB, LabKey, Packet, RunCommand, RunControl, decode, encode};
use omni_robot::robot_config::{BodyConfig, RobotConfig};
use omni_robot::robot_process::RobotProcess;
use omni_robot::robot_report::Ending;
use omni_robot::twin_drive::TwinDrive;
use std::net::UdpSocket;
use std::time::{Duration, Instant};

pub const RUN: u32 = 4242;

/// The lab's key in these tests.
pub fn key() -> LabKey {
    LabKey::new([0x42; 32])
}

/// The thesis' robot going to (0.5, 0) at 10 Hz, alone.
pub fn agent() -> AgentConfig {
    AgentConfig {
        robot: 0,
        period: 0.1,
        geometry: OmniGeometry {
            wheel_angles: [
                0.0,
                2.0 * std::f64::consts::FRAC_PI_3,
                4.0 * std::f64::consts::FRAC_PI_3,
            ],
            centre_to_wheel: 0.1,
            wheel_radius: 0.025,
        },
        servo: ServoCurve::new(vec![[0.0, 0.0], [4.0, 0.0], [10.0, 2.75], [20.0, 4.8]]).unwrap(),
        max_shaft_speed: 4.8,
        speed_limit: 0.085,
        heading_gain: 5.0,
        observer: ObserverGains {
            k_pos: 5.0,
            k_heading: 5.0,
        },
        obstacle: None,
        collision: None,
        avoidance: omni_controllers::agent_config::AvoidanceMode::Repel,
        target: Some(TargetParams {
            position: [0.5, 0.0],
            gain: 1.0,
            speed_limit: 0.085,
        }),
        formation: None,
        mission: MissionPlan::Hold,
        leader: 0,
    }
}

/// Robot 1 of a run of `robots`, its body played by `body`, telling `peers`, taking the
/// lab's packets from `lab` only when it is given.
fn process(
    robots: u16,
    body: &UdpSocket,
    (peers, lab): (Vec<std::net::SocketAddr>, Option<std::net::SocketAddr>),
    pose_timeout_s: f64,
    dir: &std::path::Path,
) -> RobotProcess {
    let cfg = RobotConfig {
        run: RUN,
        key: key(),
        robots,
        agent: agent(),
        start: [0.0; 3],
        listen: "127.0.0.1:0".parse().unwrap(),
        peers,
        lab,
        arena: Some([-2.0, -2.0, 2.0, 2.0]),
        max_run_time_s: 600.0,
        controller: Default::default(),
        body: BodyConfig::Twin {
            address: body.local_addr().unwrap(),
        },
        obstacles: Vec::new(),
        pose_timeout_s,
        max_age_s: 5.0,
        max_ahead_s: 0.5,
    };
    let drive = TwinDrive::connect(body.local_addr().unwrap(), 0, cfg.inbox_limits(), key()).unwrap();
    RobotProcess::new(cfg, Box::new(drive), dir).unwrap()
}

fn socket() -> UdpSocket {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.set_read_timeout(Some(Duration::from_millis(5))).unwrap();
    s
}

#[test]
fn the_robot_drives_its_body_on_the_lab_s_poses_and_stops_when_they_stop() {
    let (lab, body, peer) = (socket(), socket(), socket());
    let dir = tempfile::tempdir().unwrap();
    let lab_at = Some(lab.local_addr().unwrap());
    let process = process(2, &body, (vec![peer.local_addr().unwrap()], lab_at), 0.3, dir.path());
    let robot = process.local_addr();
    let running = std::thread::spawn(move || process.run(5.0, None).unwrap());

    let lab_header = |seq| Header {
        run: RUN,
        sender: LAB,
        epoch: 1,
        seq,
    };
    let send = |p: Packet| lab.send_to(&encode(&p, &key()), robot).unwrap();
    // Strays: another run's start, a malformed packet, a pose for a robot the run lacks.
    send(Packet::RunControl(
        Header {
            run: RUN + 1,
            ..lab_header(1)
        },
        RunControl {
            command: RunCommand::Start,
            at: 0.0,
        },
    ));
    lab.send_to(b"not a packet", robot).unwrap();
    send(Packet::RunControl(
        lab_header(2),
        RunControl {
            command: RunCommand::Start,
            at: 0.0,
        },
    ));
    let started = Instant::now();
    let pose = |seq: u32, t: f64| {
        Packet::CameraPose(
            lab_header(seq),
            CameraPose {
                robot: 0,
                frame: seq,
                exposed_at: t,
                x: 0.0,
                y: 0.0,
                psi: 0.0,
                sent_at: t,
            },
        )
    };
    let mut commands = Vec::new();
    let mut broadcasts = 0;
    let mut seq = 10;
    let mut stray_sent = false;
    let mut buf = [0u8; 256];
    // 1 s of poses at 4 Hz (the robot stands at the origin), then none for 0.6 s.
    while started.elapsed() < Duration::from_millis(1600) {
        let t = started.elapsed().as_secs_f64();
        if t < 1.0 && t >= (seq - 10) as f64 * 0.25 {
            send(pose(seq, t));
            seq += 1;
        }
        if seq == 12 && !stray_sent {
            stray_sent = true;
            // A pose for robot 5 of a two-robot run: dropped.
            let mut p = pose(99, t);
            if let Packet::CameraPose(_, c) = &mut p {
                c.robot = 5;
            }
            send(p);
        }
        if let Ok(n) = body.recv(&mut buf)
            && let Ok(Packet::WheelCommand(h, c)) = decode(&buf[..n], &key())
        {
            assert_eq!((h.run, h.sender), (RUN, 0));
            commands.push((started.elapsed().as_secs_f64(), c));
        }
        if let Ok(n) = peer.recv(&mut buf)
            && let Ok(Packet::Broadcast(h, b)) = decode(&buf[..n], &key())
        {
            assert_eq!(h.sender, 0);
            assert!(b.stamp >= 0.0 && b.stamp < 3.0, "{b:?}");
            broadcasts += 1;
        }
    }
    send(Packet::RunControl(
        lab_header(3),
        RunControl {
            command: RunCommand::Stop,
            at: 2.5,
        },
    ));
    let report = running.join().unwrap();
    assert_eq!(report.ending, Ending::Stopped);
    // Ticks at 10 Hz while the poses came, and the wheels driving towards the target.
    let driving: Vec<_> = commands.iter().filter(|(t, _)| *t < 1.0).collect();
    assert!(driving.len() >= 8, "{} commands in 1 s", driving.len());
    let last_driving = driving.last().unwrap().1;
    assert!(
        last_driving.wheel_speeds.iter().any(|w| w.abs() > 0.5),
        "{last_driving:?}"
    );
    assert!(broadcasts >= 8, "{broadcasts} broadcasts");
    // The last pose came at 0.75 s: within the timeout and a tick the wheels are told to stop.
    let stopped: Vec<_> = commands.iter().filter(|(t, _)| *t > 0.75 + 0.3 + 0.1 + 0.05).collect();
    assert!(
        !stopped.is_empty() && stopped.iter().all(|(_, c)| c.wheel_speeds == [0.0; 3]),
        "{stopped:?}"
    );
    assert!(report.pose_timeouts > 0);
    assert!(report.tick_lateness_ms[1] < 20.0, "{report:?}");
    assert_eq!(report.before_start, 2, "{report:?}");
    assert_eq!(report.packets.unknown_robot, 1, "{report:?}");
    // agents.csv: the twin's header and a row per tick that drove.
    let log = std::fs::read_to_string(dir.path().join("agents.csv")).unwrap();
    let mut lines = log.lines();
    assert_eq!(lines.next(), Some(omni_logs::agent_log::AGENTS_HEADER));
    assert_eq!(lines.count() as u64, report.ticks);
}

#[test]
fn a_robot_that_is_never_started_ends_without_moving() {
    let body = socket();
    let dir = tempfile::tempdir().unwrap();
    let report = process(1, &body, (Vec::new(), None), 1.0, dir.path())
        .run(0.3, None)
        .unwrap();
    assert_eq!((report.ending, report.ticks), (Ending::NeverStarted, 0));
    let mut buf = [0u8; 256];
    let n = body.recv(&mut buf).unwrap();
    let Ok(Packet::WheelCommand(_, c)) = decode(&buf[..n], &key()) else {
        panic!("a stop command")
    };
    assert_eq!(c.wheel_speeds, [0.0; 3]);
}

/// Regression: the world reserved each robot's port, let it go and started the program,
/// and another socket could take the port in between (`Address already in use`). A
/// robot on a port of the OS's choice now tells its lab where it listens, until the run
/// starts, and the world waits for that word.
#[test]
fn a_robot_on_a_port_of_the_os_s_choice_says_where_it_listens_until_the_start() {
    let (lab, body) = (socket(), socket());
    let dir = tempfile::tempdir().unwrap();
    let process = process(1, &body, (Vec::new(), Some(lab.local_addr().unwrap())), 5.0, dir.path());
    let robot = process.local_addr();
    let running = std::thread::spawn(move || process.run(5.0, None).unwrap());
    let mut buf = [0u8; 256];
    let listening = |buf: &mut [u8], within: Duration| {
        let until = Instant::now() + within;
        while Instant::now() < until {
            if let Ok((n, from)) = lab.recv_from(buf)
                && let Ok(Packet::RunControl(h, r)) = decode(&buf[..n], &key())
                && r.command == RunCommand::Listening
            {
                assert_eq!((from, h.run, h.sender), (robot, RUN, 0));
                return Some(Instant::now());
            }
        }
        None
    };
    let first = listening(&mut buf, Duration::from_secs(2)).expect("a word that it listens");
    let second = listening(&mut buf, Duration::from_secs(2)).expect("said again until the start");
    assert!(
        second - first >= Duration::from_millis(60),
        "{:?} apart",
        second - first
    );
    let header = |seq| Header {
        run: RUN,
        sender: LAB,
        epoch: 1,
        seq,
    };
    let control = |command| RunControl { command, at: 0.0 };
    lab.send_to(
        &encode(&Packet::RunControl(header(1), control(RunCommand::Start)), &key()),
        robot,
    )
    .unwrap();
    // Its first tick's wheel command says it started: what it said before is queued by
    // then, and after it the robot says nothing more.
    let until = Instant::now() + Duration::from_secs(2);
    while !matches!(
        body.recv(&mut buf).map(|n| decode(&buf[..n], &key())),
        Ok(Ok(Packet::WheelCommand(..)))
    ) {
        assert!(Instant::now() < until, "no tick after the start");
    }
    while lab.recv(&mut buf).is_ok() {}
    assert_eq!(
        listening(&mut buf, Duration::from_millis(400)).map(|_| ()),
        None,
        "nothing after the start"
    );
    lab.send_to(
        &encode(&Packet::RunControl(header(2), control(RunCommand::Stop)), &key()),
        robot,
    )
    .unwrap();
    assert_eq!(running.join().unwrap().ending, Ending::Stopped);
}
