//! `--render window` on a real X server: Xvfb, with Mesa's software Vulkan drawing the
//! window's surface. The run is paced at real time, its logs are complete, and the
//! window's last frame shows each robot where its true pose says. Without a display the
//! command says why and exits 2.

use super::common;

use omni_scene::Scene;
use std::path::Path;
use std::process::{Child, Command};

/// An Xvfb server on a free display, stopped when dropped.
struct VirtualDisplay {
    server: Child,
    display: String,
    /// Xvfb's own messages, shown when a run on it fails.
    log: tempfile::NamedTempFile,
}

impl VirtualDisplay {
    fn start() -> Self {
        let log = tempfile::NamedTempFile::new().unwrap();
        // `-displayfd 1`: Xvfb picks a free display itself and writes its number on
        // stdout once it accepts clients, so neither a stale lock nor another test's
        // server can be mistaken for ours. `-noreset`: the readiness greeting below is a
        // whole client, and a server resets when its last client leaves.
        let mut server = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-noreset",
                "-screen",
                "0",
                "1024x768x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(std::process::Stdio::piped())
            .stderr(log.reopen().unwrap())
            .spawn()
            .expect("Xvfb runs (install the xvfb package: `make setup`)");
        let mut line = String::new();
        let stdout = server.stdout.take().expect("piped");
        std::io::BufRead::read_line(&mut std::io::BufReader::new(stdout), &mut line).expect("Xvfb reports its display");
        let n: u32 = line
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("Xvfb did not start: {line:?}"));
        let mut display = Self {
            server,
            display: format!(":{n}"),
            log,
        };
        // Ready when it completes an X11 connection setup, as the run's Xlib will (at
        // most 10 s: under load the announced server has been seen refusing its first).
        let socket = omni_runner::render::x11_display::local_socket(&display.display).expect("a local display");
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        loop {
            match omni_runner::render::x11_display::greet(&socket) {
                Ok(omni_runner::render::x11_display::Setup::Accepted(_)) => break,
                other => assert!(
                    std::time::Instant::now() < deadline,
                    "Xvfb :{n} never completed a connection ({other:?}); {}",
                    display.state()
                ),
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        display
    }

    /// Whether the server still runs, and what it said.
    fn state(&mut self) -> String {
        let alive = match self.server.try_wait() {
            Ok(None) => "Xvfb still runs".to_string(),
            Ok(Some(status)) => format!("Xvfb ended: {status}"),
            Err(e) => format!("Xvfb's state unknown: {e}"),
        };
        let said = std::fs::read_to_string(self.log.path()).unwrap_or_default();
        format!("{alive}; it said:\n{said}")
    }
}

impl Drop for VirtualDisplay {
    fn drop(&mut self) {
        // SIGTERM, so that Xvfb removes its socket and lock file.
        let _ = Command::new("kill").arg(self.server.id().to_string()).status();
        let _ = self.server.wait();
    }
}

fn omnitwin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_omnitwin"))
}

#[test]
fn window_shows_the_run_at_real_time() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene_path = root.join("thesis/4.7-four-robot-square-lab.toml");
    let scene = Scene::load(&scene_path).unwrap();
    let mut x = VirtualDisplay::start();
    let dir = tempfile::tempdir().unwrap();
    let out = omnitwin()
        .arg("run")
        .arg(&scene_path)
        .args(["--render", "window", "--duration", "2", "--quiet", "--no-plot", "--out"])
        .arg(dir.path())
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "omnitwin failed: {stderr}\n{}", x.state());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["duration_s"].as_f64(), Some(2.0));
    let factor = summary["performance"]["real_time_factor"].as_f64().unwrap();
    // Paced, not free-running (a 2 s run takes about 0.3 s unpaced), and not held back
    // either: the software renderer keeps up with real time on two cores.
    eprintln!("window run at {factor:.3}x real time");
    assert!(
        (0.5..1.3).contains(&factor),
        "the window is paced at real time, not {factor}x"
    );
    for f in ["poses.csv", "agents.csv", "tracker.csv"] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
    common::robots_drawn_where_they_are(&scene, dir.path(), 2.0, 800, 640);
}

#[test]
fn window_without_a_display_says_why() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("thesis/5.4-two-robot-collision-lab.toml");
    for (display, why) in [
        (None, "there is no display here"),
        (Some(":177"), "no X server answers on DISPLAY=:177"),
    ] {
        let mut cmd = omnitwin();
        cmd.arg("run").arg(&scene).args(["--render", "window"]);
        cmd.env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY");
        if let Some(d) = display {
            cmd.env("DISPLAY", d);
        }
        let out = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(why), "{stderr}");
        assert!(stderr.contains("--render offscreen"), "{stderr}");
    }
}
