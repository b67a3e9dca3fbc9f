//! The lab's processes in a test: robot configurations for loopback ports, `omnitwin-robot`
//! and `omnitwin world` started and always killed at the end, and their logs read back.

use serde_json::Value;
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Waits (at most `limit`) for the line `text` among `lines`; returns when it came.
pub fn wait_line(lines: &mpsc::Receiver<(String, Instant)>, text: &str, limit: Duration) -> Instant {
    let give_up = Instant::now() + limit;
    loop {
        let left = give_up.saturating_duration_since(Instant::now());
        match lines.recv_timeout(left) {
            Ok((line, at)) if line == text => return at,
            Ok(_) => {}
            Err(e) => panic!("no `{text}` within {limit:?}: {e}"),
        }
    }
}

pub const SCENE: &str = "scenes/thesis/4.7-four-robot-square-lab.toml";

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn omnitwin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_omnitwin"));
    c.current_dir(repo());
    c
}

/// The robot program, built beside `omnitwin` by the workspace's test build.
pub fn robot_program() -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_omnitwin")).with_file_name("omnitwin-robot")
}

/// A base port whose next eight ports are free too, from the OS (all bound together while
/// checked, then let go): a lab's twin, robots and lab PC sit on base + k, and two test
/// runs on one host no longer meet on fixed numbers.
pub fn free_base() -> u16 {
    loop {
        let first = UdpSocket::bind("127.0.0.1:0").unwrap();
        let base = first.local_addr().unwrap().port();
        if base > u16::MAX - 8 {
            continue;
        }
        let rest: Result<Vec<UdpSocket>, _> = (1..=8).map(|k| UdpSocket::bind(("127.0.0.1", base + k))).collect();
        if rest.is_ok() {
            return base;
        }
    }
}

/// A lab on loopback ports from `base`: the robots' configurations written, processes
/// started as asked, every one killed when the test ends however it ends.
pub struct Lab {
    pub dir: tempfile::TempDir,
    pub scene: &'static str,
    pub base: u16,
    /// The world's base port: the robots' own unless a test puts something between.
    pub world_base: u16,
    pub children: Vec<Child>,
}

impl Lab {
    pub fn new(base: u16) -> Self {
        Self::of(SCENE, base)
    }

    pub fn of(scene: &'static str, base: u16) -> Self {
        let dir = tempfile::tempdir().unwrap();
        let out = omnitwin()
            .args(["robot-config", scene, "--base-port", &base.to_string(), "--out"])
            .arg(dir.path().join("robots"))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        Self {
            dir,
            scene,
            base,
            world_base: base,
            children: Vec::new(),
        }
    }

    pub fn path(&self, p: &str) -> PathBuf {
        self.dir.path().join(p)
    }

    /// Starts robot `k` (from 1); returns its index in `children`.
    pub fn robot(&mut self, k: usize, extra: &[&str]) -> usize {
        let child = Command::new(robot_program())
            .arg("--config")
            .arg(self.path(&format!("robots/robot-{k}.json")))
            .arg("--out")
            .arg(self.path(&format!("robot-{k}")))
            .args(["--start-wait", "30"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("omnitwin-robot is built with the workspace's tests");
        self.children.push(child);
        self.children.len() - 1
    }

    /// Starts `examples/python/robot.py` as robot 1 with `extra` flags.
    pub fn python_robot(&mut self, extra: &[&str]) -> usize {
        let python = Command::new("python3")
            .arg(repo().join("examples/python/robot.py"))
            .arg("--config")
            .arg(self.path("robots/robot-1.json"))
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("python3 runs the example client");
        self.children.push(python);
        self.children.len() - 1
    }

    /// Robot `k`'s (from 1) belief at the last row of its own `agents.csv` against the
    /// twin's `truth` nearest that time: (t, the gap in m, the truth's x and y).
    pub fn belief_gap(&self, k: usize, truth: &[(f64, usize, f64, f64)]) -> (f64, f64, f64, f64) {
        let log = std::fs::read_to_string(self.path(&format!("robot-{k}/agents.csv"))).unwrap();
        let header: Vec<&str> = log.lines().next().unwrap().split(',').collect();
        let last: Vec<&str> = log.lines().last().unwrap().split(',').collect();
        let get = |n: &str| -> f64 { last[header.iter().position(|h| *h == n).unwrap()].parse().unwrap() };
        let t = get("t");
        let (_, _, tx, ty) = *truth
            .iter()
            .filter(|p| p.1 == k)
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap();
        (t, (get("est_x") - tx).hypot(get("est_y") - ty), tx, ty)
    }

    /// Starts the world for `seconds` with every robot outside.
    pub fn world(&mut self, seconds: f64, extra: &[&str]) -> usize {
        self.world_with("all", seconds, extra)
    }

    /// Starts the world for `seconds` with robots `external` (as `--external` takes them)
    /// outside.
    pub fn world_with(&mut self, external: &str, seconds: f64, extra: &[&str]) -> usize {
        let child = omnitwin()
            .args(["world", self.scene, "--external", external, "--no-plot", "--base-port"])
            .arg(self.world_base.to_string())
            .arg("--key-file")
            .arg(self.path("robots/lab.key"))
            .args(["--duration", &seconds.to_string(), "--out"])
            .arg(self.path("world"))
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        self.children.push(child);
        self.children.len() - 1
    }

    /// Process `i`'s stdout, line by line as it comes, with when each came.
    /// Waits until robots `ks` (from 1) hold their sockets, as the system's table of UDP
    /// sockets shows (no packet sent: a robot counts every stray one).
    pub fn await_listening(&self, ks: &[usize]) {
        let ports: Vec<u16> = ks
            .iter()
            .map(|k| {
                let listen = self.json(&format!("robots/robot-{k}.json"))["listen"]
                    .as_str()
                    .unwrap()
                    .to_string();
                listen.rsplit(':').next().unwrap().parse().unwrap()
            })
            .collect();
        let give_up = Instant::now() + Duration::from_secs(30);
        loop {
            let table: String = ["/proc/net/udp", "/proc/net/udp6"]
                .iter()
                .filter_map(|t| std::fs::read_to_string(t).ok())
                .collect();
            let bound = |port: u16| {
                let hex = format!(":{port:04X} ");
                table.lines().skip(1).any(|l| {
                    l.split_whitespace()
                        .nth(1)
                        .is_some_and(|a| format!("{a} ").ends_with(&hex))
                })
            };
            if ports.iter().all(|&p| bound(p)) {
                return;
            }
            assert!(
                Instant::now() < give_up,
                "robots {ks:?} not listening on {ports:?} within 30 s"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    pub fn lines(&mut self, i: usize) -> mpsc::Receiver<(String, Instant)> {
        use std::io::BufRead;
        let stdout = self.children[i].stdout.take().unwrap();
        let (send, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stdout).lines() {
                let Ok(line) = line else { return };
                if send.send((line, Instant::now())).is_err() {
                    return;
                }
            }
        });
        lines
    }

    /// Waits until world process `i` says its run began (its run time 0).
    pub fn started(&mut self, i: usize) -> Instant {
        use std::io::BufRead;
        let stdout = self.children[i].stdout.take().unwrap();
        let mut lines = std::io::BufReader::new(stdout).lines();
        for line in lines.by_ref() {
            if line.unwrap() == "world: started" {
                let at = Instant::now();
                // The rest of its output, drained so that it never blocks on a full pipe.
                std::thread::spawn(move || lines.for_each(drop));
                return at;
            }
        }
        panic!("the world ended before its run began");
    }

    /// Waits for process `i` (at most `limit`), returning its exit code, stdout, stderr.
    pub fn wait(&mut self, i: usize, limit: Duration) -> (Option<i32>, String, String) {
        let begun = Instant::now();
        let child = &mut self.children[i];
        while child.try_wait().unwrap().is_none() {
            assert!(begun.elapsed() < limit, "process {i} still running after {limit:?}");
            std::thread::sleep(Duration::from_millis(20));
        }
        let out = std::mem::replace(child, Command::new("true").spawn().unwrap())
            .wait_with_output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }

    pub fn summary(&self) -> Value {
        self.json("world/summary.json")
    }

    /// A JSON file of the lab's folder.
    pub fn json(&self, p: &str) -> Value {
        serde_json::from_str(&std::fs::read_to_string(self.path(p)).unwrap()).unwrap()
    }
}

impl Drop for Lab {
    fn drop(&mut self) {
        for c in &mut self.children {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// The resident memory of process `pid` (KiB), from `/proc`.
pub fn resident_kib(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

/// A robot's JSON report from its stdout.
pub fn report(stdout: &str) -> Value {
    serde_json::from_str(stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

/// `poses.csv` rows as (t, robot, x, y).
pub fn poses(path: &Path) -> Vec<(f64, usize, f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, r, x, y) = (col("t"), col("robot"), col("x"), col("y"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[t].parse().unwrap(),
                f[r].parse().unwrap(),
                f[x].parse().unwrap(),
                f[y].parse().unwrap(),
            )
        })
        .collect()
}

/// `examples/python/lab_operator.py COMMAND` for the lab's run, as its robot 1 knows it.
pub fn operator(lab: &Lab, command: &str) {
    let out = Command::new("python3")
        .arg(repo().join("examples/python/lab_operator.py"))
        .arg(command)
        .arg("--config")
        .arg(lab.path("robots/robot-1.json"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// Sleeps until `at`.
pub fn sleep_until(at: Instant) {
    std::thread::sleep(at.saturating_duration_since(Instant::now()));
}
