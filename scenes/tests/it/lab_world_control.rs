//! The world under the lab's control and with a real lab PC, on loopback: an operator in
//! Python holds, resets and stops it; packets duplicated and reordered both ways by a
//! relay between a robot and the world change nothing; the twin's robots see through a
//! lab PC tracking a video.

use super::lab_processes::{Lab, SCENE, free_base, omnitwin, operator, poses, report, sleep_until, wait_line};
use std::net::{SocketAddr, UdpSocket};
use std::process::Stdio;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

const SINGLE: &str = "scenes/thesis/3.7-single-robot-obstacle-lab.toml";

#[test]
fn the_lab_holds_resets_and_stops_the_world_and_its_python_robot() {
    let mut lab = Lab::of(SINGLE, free_base());
    lab.python_robot(&["--goal=-0.6,0.3", "--start-wait", "60"]);
    let world = lab.world_with("1", 30.0, &["--hold"]);
    let lines = lab.lines(world);
    let minute = Duration::from_secs(60);
    let holding = wait_line(&lines, "world: holding for the lab's start", minute);
    sleep_until(holding + Duration::from_secs(1));
    operator(&lab, "start");
    let first = wait_line(&lines, "world: started", Duration::from_secs(5));
    sleep_until(first + Duration::from_secs(2));
    operator(&lab, "reset");
    let holding = wait_line(&lines, "world: holding for the lab's start", minute);
    sleep_until(holding + Duration::from_millis(500));
    operator(&lab, "start");
    let second = wait_line(&lines, "world: started", Duration::from_secs(5));
    sleep_until(second + Duration::from_secs(2));
    operator(&lab, "stop");
    let (code, _, err) = lab.wait(world, Duration::from_secs(30));
    assert_eq!(code, Some(0), "{err}");

    let one = lab.summary()["external"].clone();
    assert_eq!(one["episode"], 1, "{one}");
    assert_eq!(one["ended_by"], "reset", "{one}");
    let held = one["held_s"].as_f64().unwrap();
    assert!((0.9..3.0).contains(&held), "held {held} s for a start sent after 1 s");
    assert_eq!(
        one["run_control"], 2,
        "start and reset, each taken once of three: {one}"
    );
    assert!(one["robots"][0]["commands"].as_u64().unwrap() >= 15, "{one}");
    let two = lab.json("world/episode-2/summary.json")["external"].clone();
    // The reset's two repeats may reach the world after it has begun episode 2.
    let duplicates = one["packets"]["duplicate"].as_u64().unwrap() + two["packets"]["duplicate"].as_u64().unwrap();
    assert!(duplicates >= 4, "{one}\n{two}");
    assert_eq!(two["episode"], 2, "{two}");
    assert_eq!(two["ended_by"], "stop", "{two}");
    assert!(two["held_s"].as_f64().unwrap() >= 0.4, "{two}");
    assert!(two["robots"][0]["commands"].as_u64().unwrap() >= 15, "{two}");
    // Each episode ran until the lab's command, not its 30 s, and the second began where
    // the scene begins, not where the first left the robot.
    let (p1, p2) = (
        poses(&lab.path("world/poses.csv")),
        poses(&lab.path("world/episode-2/poses.csv")),
    );
    for p in [&p1, &p2] {
        let end = p.last().unwrap().0;
        // The command comes 2 s in; a loaded machine (both cores compiling) delays the
        // operator's process by up to a second or two, never by the run's 30 s.
        assert!((1.7..4.5).contains(&end), "an episode ended at {end} s");
    }
    assert_eq!(p1[0], p2[0], "both episodes start at the scene's start");
    let moved = |p: &[(f64, usize, f64, f64)]| {
        let (a, b) = (p[0], p[p.len() - 1]);
        (a.2 - b.2).hypot(a.3 - b.3)
    };
    assert!(moved(&p1) > 0.05 && moved(&p2) > 0.05, "{} {}", moved(&p1), moved(&p2));
    let (code, out, err) = lab.wait(0, Duration::from_secs(10));
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(report(&out)["ending"], "stopped", "{out}");
}

/// Relays every datagram arriving at `inbound` to `to` from `outbound`, twice, and every
/// third one 150 ms late (after a later one of its kind: a controller ticks at 10 Hz).
fn relay(inbound: UdpSocket, outbound: UdpSocket, to: SocketAddr, stop: Arc<AtomicBool>) {
    inbound.set_read_timeout(Some(Duration::from_millis(1))).unwrap();
    let mut late: Vec<(Instant, Vec<u8>)> = Vec::new();
    let mut buf = [0u8; 2048];
    let mut n = 0u64;
    while !stop.load(Ordering::Relaxed) {
        if let Ok(len) = inbound.recv(&mut buf) {
            n += 1;
            let due = Instant::now() + Duration::from_millis(if n.is_multiple_of(3) { 150 } else { 0 });
            late.push((due, buf[..len].to_vec()));
        }
        let now = Instant::now();
        for (_, p) in late.iter().filter(|(due, _)| *due <= now) {
            let _ = outbound.send_to(p, to);
            let _ = outbound.send_to(p, to);
        }
        late.retain(|(due, _)| *due > now);
    }
}

/// A socket on a port from the OS whose neighbour `port + side` was free too (checked by
/// binding it, then let go for the process that takes it), and its port.
fn held_beside(side: i32) -> (UdpSocket, u16) {
    loop {
        let s = UdpSocket::bind("127.0.0.1:0").unwrap();
        let port = s.local_addr().unwrap().port();
        let Ok(next) = u16::try_from(port as i32 + side) else {
            continue;
        };
        if next > 0 && UdpSocket::bind(("127.0.0.1", next)).is_ok() {
            return (s, port);
        }
    }
}

#[test]
fn duplicated_and_reordered_packets_both_ways_are_counted_and_change_nothing() {
    // The relay stands between: the robot's body and peers are its robot side (the robot
    // listens on the port after it), the world's robot address is its world side (the
    // world listens on the port before it); every port from the OS.
    let (robot_side, base) = held_beside(1);
    let (world_side, world_port) = held_beside(-1);
    let mut lab = Lab::of(SINGLE, base);
    lab.world_base = world_port - 1;
    let (to_world, to_robot) = (
        format!("127.0.0.1:{}", world_port - 1),
        format!("127.0.0.1:{}", base + 1),
    );
    let stop = Arc::new(AtomicBool::new(false));
    let relays = [
        (
            robot_side.try_clone().unwrap(),
            world_side.try_clone().unwrap(),
            to_world,
        ),
        (world_side, robot_side, to_robot),
    ]
    .map(|(from, via, to)| {
        let stop = stop.clone();
        std::thread::spawn(move || relay(from, via, to.parse().unwrap(), stop))
    });
    let robot = lab.robot(1, &[]);
    lab.await_listening(&[1]);
    let world = lab.world(4.0, &[]);
    let (code, out, err) = lab.wait(world, Duration::from_secs(60));
    stop.store(true, Ordering::Relaxed);
    relays.into_iter().for_each(|r| r.join().unwrap());
    assert_eq!(code, Some(0), "{out}\n{err}");
    let x = lab.summary()["external"].clone();
    let r = &x["robots"][0];
    let (taken, overtaken) = (r["commands"].as_u64().unwrap(), r["out_of_order"].as_u64().unwrap());
    assert!(taken + overtaken >= 38, "10 Hz for 4 s: {r}");
    assert!(overtaken >= 5, "a third of the commands came late: {r}");
    assert!(
        x["packets"]["duplicate"].as_u64().unwrap() >= taken + overtaken,
        "every packet came twice: {x}"
    );
    assert_eq!(x["packets"]["malformed"], 0, "{x}");
    let (code, out, err) = lab.wait(robot, Duration::from_secs(10));
    assert_eq!(code, Some(0), "{err}");
    let rr = report(&out);
    assert_eq!(rr["ending"], "stopped", "{rr}");
    assert_eq!(rr["pose_timeouts"], 0, "{rr}");
    assert!(rr["packets"]["duplicate"].as_u64().unwrap() >= 12, "poses twice: {rr}");
    // No effect on the run: the robot's belief at its end is where the twin has it.
    let truth = poses(&lab.path("world/poses.csv"));
    let (t, gap, tx, ty) = lab.belief_gap(1, &truth);
    assert!(gap < 0.03, "estimate {gap:.3} m from the truth at {t} s");
    let moved = (truth[0].2 - tx).hypot(truth[0].3 - ty);
    assert!(moved > 0.05, "the robot moved {moved:.3} m");
}

#[test]
fn the_twin_s_robots_see_through_a_lab_pc_tracking_a_video() {
    let base = free_base();
    let mut lab = Lab::new(base);
    let video = lab.path("run.avi");
    let out = omnitwin()
        .args([
            "render",
            SCENE,
            "--fidelity",
            "full",
            "--duration",
            "6",
            "--frames",
            "25",
            "--out",
        ])
        .arg(lab.path("frames"))
        .arg("--video")
        .arg(&video)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("at 4.000 frames/s"));
    let pc = omnitwin()
        .args(["lab", SCENE, "--world", "--base-port", &base.to_string(), "--video"])
        .arg(&video)
        .arg("--key-file")
        .arg(lab.path("robots/lab.key"))
        .arg("--out")
        .arg(lab.path("lab"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    lab.children.push(pc);
    let world = lab.world_with("none", 6.0, &["--camera", "outside"]);
    let (code, out, err) = lab.wait(world, Duration::from_secs(60));
    assert_eq!(code, Some(0), "{out}\n{err}");
    let (code, out, err) = lab.wait(0, Duration::from_secs(10));
    assert_eq!(code, Some(0), "{err}");
    let r = report(&out);
    assert_eq!(r["episodes"], 1, "{r}");
    assert!(r["frames"].as_u64().unwrap() >= 22, "{r}");
    let s = lab.summary();
    let x = &s["external"];
    assert!(x["lab_pc_poses"].as_u64().unwrap() >= 4 * 20, "{x}");
    assert_eq!(s["tracker"]["frames_exposed"], 0, "the twin's own camera is off: {s}");
    assert_eq!(s["contacts"]["robot_robot"], 0, "{s}");
    // The robots, steered by what the lab PC saw of the video's run, end where that run's
    // robots did.
    let frames = std::fs::read_to_string(lab.path("frames/truth.jsonl")).unwrap();
    let seen: serde_json::Value = serde_json::from_str(frames.lines().last().unwrap()).unwrap();
    let truth = poses(&lab.path("world/poses.csv"));
    let end = &truth[truth.len() - 4..];
    for (k, v) in seen["robots"].as_array().unwrap().iter().enumerate() {
        let (_, robot, x, y) = end[k];
        assert_eq!(robot, k + 1);
        let gap = (x - v["x"].as_f64().unwrap()).hypot(y - v["y"].as_f64().unwrap());
        assert!(gap < 0.05, "robot {robot} ended {gap:.3} m from the video's");
    }
}

/// Regression: after the lab's reset, `omnitwin-robot` dropped the reset, every pose and
/// the stop as duplicates of the last episode's (the world's counters started again) and
/// the world dropped its commands as from the future. Two resets: three episodes, each
/// with every robot's commands taken and the square formed.
#[test]
fn four_robot_processes_follow_two_resets_into_three_episodes() {
    let mut lab = Lab::new(free_base());
    let robots: Vec<usize> = (1..=4).map(|k| lab.robot(k, &[])).collect();
    // Episodes of 5 s (the last runs its whole 6 s): the square forms in each.
    let world = lab.world(6.0, &[]);
    let lines = lab.lines(world);
    for episode in 1..=3 {
        let started = wait_line(&lines, "world: started", Duration::from_secs(60));
        if episode < 3 {
            sleep_until(started + Duration::from_secs(5));
            operator(&lab, "reset");
        }
    }
    let (code, out, err) = lab.wait(world, Duration::from_secs(60));
    assert_eq!(code, Some(0), "{out}\n{err}");
    for (k, folder) in ["world", "world/episode-2", "world/episode-3"].iter().enumerate() {
        let s = lab.json(&format!("{folder}/summary.json"));
        let x = &s["external"];
        assert_eq!(x["episode"], k + 1, "{x}");
        assert_eq!(x["ended_by"], if k < 2 { "reset" } else { "end" }, "{x}");
        let error = s["final_formation"]["error_m"].as_f64().unwrap();
        assert!(error < 0.03, "episode {}: formation error {error:.4} m: {x}", k + 1);
        for r in x["robots"].as_array().unwrap() {
            let commands = r["commands"].as_u64().unwrap();
            assert!(
                commands >= 40,
                "episode {}: robot {}: {commands} commands: {x}",
                k + 1,
                r["robot"]
            );
            assert!(r["removed_s"].is_null(), "{x}");
        }
        // What a robot sent in the episode before and arrived as this one began is of an
        // old epoch, never taken for this one's and never from its future; the robots
        // follow the reset within a second (four robots send about 80 packets a second;
        // 16-24 arrive late on a loaded 2-core machine).
        assert_eq!(x["packets"]["future"], 0, "episode {}: {x}", k + 1);
        assert!(
            x["packets"]["old_epoch"].as_u64().unwrap() <= 80,
            "episode {}: {x}",
            k + 1
        );
    }
    for (i, &r) in robots.iter().enumerate() {
        let (code, out, err) = lab.wait(r, Duration::from_secs(10));
        assert_eq!(code, Some(0), "{err}");
        let rep = report(&out);
        assert_eq!(
            (rep["episodes"].as_u64(), rep["ending"].as_str()),
            (Some(3), Some("stopped")),
            "{rep}"
        );
        // Each episode's own log.
        for folder in ["", "episode-2/", "episode-3/"] {
            let log = lab.path(&format!("robot-{}/{folder}agents.csv", i + 1));
            let rows = std::fs::read_to_string(&log).unwrap().lines().count();
            assert!(rows > 40, "{}: {rows} rows", log.display());
        }
    }
}
