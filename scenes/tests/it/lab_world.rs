//! The twin as the world of robot processes outside it, on loopback and the wall clock:
//! four `omnitwin-robot` processes run 4.7 against `omnitwin world`; a robot killed is
//! taken off the floor and kept clear of, a robot started late joins, a flood of 10^5
//! strays in a second is counted and changes nothing (nor the world's memory), and robots whose twin is killed stop their wheels.

use super::lab_processes::{Lab, free_base, poses, report, resident_kib};
use std::time::Duration;

#[test]
fn four_robot_processes_run_the_square_against_the_world() {
    let mut lab = Lab::new(free_base());
    let robots: Vec<usize> = (1..=4).map(|k| lab.robot(k, &[])).collect();
    lab.await_listening(&[1, 2, 3, 4]);
    let world = lab.world(4.0, &[]);
    let (code, out, err) = lab.wait(world, Duration::from_secs(60));
    assert_eq!(code, Some(0), "{out}\n{err}");
    let s = lab.summary();
    let x = &s["external"];
    for (k, r) in x["robots"].as_array().unwrap().iter().enumerate() {
        // 10 Hz for 4 s, and a pose from each of 16 frames (a few missed detections).
        assert_eq!(r["robot"], k + 1);
        assert!(r["commands"].as_u64().unwrap() >= 35, "{r}");
        assert!(r["broadcasts"].as_u64().unwrap() >= 35, "{r}");
        assert!(r["poses_sent"].as_u64().unwrap() >= 12, "{r}");
        assert!(r["first_command_s"].as_f64().unwrap() < 0.5, "{r}");
        assert!(r["removed_s"].is_null(), "{r}");
    }
    assert_eq!(x["packets"]["malformed"], 0, "{x}");
    assert_eq!(x["ignored"], 0, "{x}");
    assert_eq!(s["contacts"]["robot_robot"], 0, "{s}");
    let closest = s["min_robot_distance"]["distance_m"].as_f64().unwrap();
    assert!(
        closest > 0.25,
        "closest robots {closest} m: {}",
        s["min_robot_distance"]
    );
    let truth = poses(&lab.path("world/poses.csv"));
    for (k, i) in robots.into_iter().enumerate() {
        let (code, out, err) = lab.wait(i, Duration::from_secs(10));
        assert_eq!(code, Some(0), "robot {}: {err}", k + 1);
        let r = report(&out);
        assert_eq!(r["ending"], "stopped", "{r}");
        assert!(r["ticks"].as_u64().unwrap() >= 38, "{r}");
        assert_eq!(r["pose_timeouts"], 0, "{r}");
        assert!(r["poses"].as_u64().unwrap() >= 12, "{r}");
        assert!(r["broadcasts"].as_u64().unwrap() >= 100, "three others at 10 Hz: {r}");
        // Measured per fresh pose through the twin's wheel states: more than nothing, less
        // than a period (which no answer may take).
        let [median, p99, max] = [0, 1, 2].map(|i| r["round_trip_ms"][i].as_f64().unwrap());
        assert!(median > 0.0 && median <= p99 && p99 <= max && max < 100.0, "{r}");
        // The robot's own log: its estimate at its last row against the twin's truth then.
        let (t, gap, _, _) = lab.belief_gap(k + 1, &truth);
        assert!(
            gap < 0.03,
            "robot {}: estimate {gap:.3} m from the truth at {t} s",
            k + 1
        );
    }
    // The robots moved: the truth at the end is not where they began.
    let start = &truth[..4];
    let end = &truth[truth.len() - 4..];
    let moved: f64 = start.iter().zip(end).map(|(a, b)| (a.2 - b.2).hypot(a.3 - b.3)).sum();
    assert!(moved > 0.05, "the robots moved {moved:.3} m in all");
}

#[test]
fn a_killed_robot_is_lifted_and_kept_clear_of_a_late_one_joins_and_strays_change_nothing() {
    let mut lab = Lab::of("scenes/tests/it/data/4.7-square-lab-avoiding.toml", free_base());
    let early: Vec<usize> = [1, 2, 4].iter().map(|&k| lab.robot(k, &[])).collect();
    lab.await_listening(&[1, 2, 4]);
    let world = lab.world(5.0, &[]);
    let begun = lab.started(world);
    let until = |t: f64| std::thread::sleep(Duration::from_secs_f64(t).saturating_sub(begun.elapsed()));
    until(0.5);
    let world_pid = lab.children[world].id();
    let twin = format!("127.0.0.1:{}", lab.base);
    let key = omni_protocol::LabKey::load(&lab.path("robots/lab.key")).unwrap();
    // A stray process floods the world's port on a thread of its own: 10^5 malformed
    // packets in a second (100 a millisecond), then a wheel command of another run 100
    // times; the world's memory before and after.
    let flood = std::thread::spawn(move || {
        let stray = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        let before = resident_kib(world_pid);
        for i in 0..100_000u32 {
            let _ = stray.send_to(&i.to_le_bytes(), &twin);
            if i % 100 == 99 {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        let other_run = omni_protocol::encode(
            &omni_protocol::Packet::WheelCommand(
                omni_protocol::Header {
                    run: 0xDEAD_BEEF,
                    sender: 0,
                    epoch: 1,
                    seq: 1,
                },
                omni_protocol::WheelCommand {
                    stamp: 1.0,
                    wheel_speeds: [9.0; 3],
                    servo_commands: [20.0; 3],
                },
            ),
            &key,
        );
        // Paced, so that the flood's backlog in the kernel's buffer does not drop them.
        std::thread::sleep(Duration::from_millis(20));
        for _ in 0..100 {
            let _ = stray.send_to(&other_run, &twin);
            std::thread::sleep(Duration::from_micros(500));
        }
        (before, resident_kib(world_pid))
    });
    until(1.5);
    let late = lab.robot(3, &[]);
    until(2.5);
    let killed_at = begun.elapsed().as_secs_f64();
    lab.children[early[1]].kill().unwrap();
    let (rss_before, rss_after) = flood.join().unwrap();
    let (code, out, err) = lab.wait(world, Duration::from_secs(60));
    assert_eq!(code, Some(0), "{out}\n{err}");
    assert!(err.contains("robot 2: no wheel command for 1.0 s"), "{err}");
    let s = lab.summary();
    let x = &s["external"];
    // Counted, bar what the kernel drops when the receiving thread waits for a core; the
    // inbox keeps no state for them.
    assert!(
        x["packets"]["malformed"].as_u64().unwrap() >= 90_000,
        "the strays counted: {x}"
    );
    assert!(
        rss_after < rss_before + 4096,
        "the world's memory grew from {rss_before} to {rss_after} KiB under the flood"
    );
    assert_eq!(x["packets"]["other_run"], 100, "{x}");
    let removed = x["robots"][1]["removed_s"]
        .as_f64()
        .expect("robot 2 taken off the floor");
    assert!(
        removed > killed_at + 0.8 && removed < killed_at + 1.3,
        "killed at {killed_at:.2} s, lifted at {removed:.2} s (1 s of silence)"
    );
    let joined = x["robots"][2]["first_command_s"].as_f64().unwrap();
    assert!(
        joined > 1.5 && joined < 2.2,
        "robot 3 started at 1.5 s joins at the next start (every 0.5 s): first command at {joined} s"
    );
    assert!(x["robots"][2]["commands"].as_u64().unwrap() >= 25, "{x}");
    assert_eq!(s["contacts"]["robot_robot"], 0, "{s}");
    // The others keep d_c to where robot 2 was lifted (its last broadcast).
    let d_c = s["min_robot_distance"]["safety_distance_m"].as_f64().unwrap();
    let truth = poses(&lab.path("world/poses.csv"));
    let lifted = *truth.iter().rfind(|p| p.1 == 2 && p.0 <= removed).unwrap();
    let closest = truth
        .iter()
        .filter(|p| p.0 > removed && p.1 != 2)
        .map(|p| (p.2 - lifted.2).hypot(p.3 - lifted.3))
        .fold(f64::INFINITY, f64::min);
    assert!(closest > d_c - 0.01, "{closest:.3} m from the lifted robot, d_c {d_c}");
    let (code, out, _) = lab.wait(late, Duration::from_secs(10));
    assert_eq!(code, Some(0));
    assert_eq!(report(&out)["ending"], "stopped");
}

#[test]
fn robots_whose_twin_is_killed_stop_their_wheels_and_say_why() {
    let mut lab = Lab::new(free_base());
    let robot = lab.robot(1, &["--duration", "4.5"]);
    lab.await_listening(&[1]);
    let world = lab.world(30.0, &[]);
    let begun = lab.started(world);
    std::thread::sleep(Duration::from_secs(2).saturating_sub(begun.elapsed()));
    lab.children[world].kill().unwrap();
    let killed_at = begun.elapsed().as_secs_f64();
    let (code, out, err) = lab.wait(robot, Duration::from_secs(20));
    assert_eq!(code, Some(0), "{err}");
    let r = report(&out);
    assert_eq!(r["ending"], "duration", "{r}");
    assert!(r["pose_timeouts"].as_u64().unwrap() >= 10, "{r}");
    assert!(err.contains("no camera pose for"), "{err}");
    // The last tick that drove the wheels came within the pose timeout and a period.
    let log = std::fs::read_to_string(lab.path("robot-1/agents.csv")).unwrap();
    let last: f64 = log.lines().last().unwrap().split(',').next().unwrap().parse().unwrap();
    assert!(
        last > killed_at - 0.5 && last < killed_at + 1.0 + 0.1 + 0.05,
        "killed at {killed_at:.2} s, last driving tick at {last} s"
    );
}

#[test]
fn the_python_robot_drives_its_body_in_the_world() {
    let mut lab = Lab::of("scenes/thesis/3.7-single-robot-obstacle-lab.toml", free_base());
    lab.python_robot(&["--goal=-0.6,0.3", "--start-wait", "30"]);
    lab.await_listening(&[1]);
    let world = lab.world(8.0, &[]);
    let (code, out, err) = lab.wait(world, Duration::from_secs(60));
    assert_eq!(code, Some(0), "{out}\n{err}");
    let (code, out, err) = lab.wait(0, Duration::from_secs(10));
    assert_eq!(code, Some(0), "{err}");
    let r = report(&out);
    assert_eq!(r["ending"], "stopped", "{r}");
    assert!(r["ticks"].as_u64().unwrap() >= 65, "{r}");
    assert!(r["poses"].as_u64().unwrap() >= 25, "{r}");
    let x = &lab.summary()["external"];
    assert_eq!(x["packets"]["malformed"], 0, "its packets are the protocol's: {x}");
    assert!(x["robots"][0]["commands"].as_u64().unwrap() >= 65, "{x}");
    // 0.42 m at the top speed of 0.085 m/s, then the proportional approach.
    let truth = poses(&lab.path("world/poses.csv"));
    let last = truth.last().unwrap();
    let miss = (last.2 + 0.6).hypot(last.3 - 0.3);
    assert!(
        miss < 0.05,
        "ended {miss:.3} m from the goal at ({:.3}, {:.3})",
        last.2,
        last.3
    );
}
