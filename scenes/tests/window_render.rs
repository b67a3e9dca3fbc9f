//! `--render window` on a real X server: Xvfb, with Mesa's software Vulkan drawing the
//! window's surface. The run is paced at real time, its logs are complete, and the
//! window's last frame shows each robot where its true pose says. Without a display the
//! command says why and exits 2.
#![cfg(feature = "window")]

mod common;

use omni_scenes::scene::Scene;
use std::path::Path;
use std::process::{Child, Command};
use std::time::{Duration, Instant};

/// An Xvfb server on a free display, stopped when dropped.
struct VirtualDisplay {
    server: Child,
    display: String,
}

impl VirtualDisplay {
    fn start() -> Self {
        let n = (100..200)
            .find(|n| !Path::new(&format!("/tmp/.X11-unix/X{n}")).exists())
            .expect("a free X display number");
        let server = Command::new("Xvfb")
            .args([
                format!(":{n}").as_str(),
                "-screen",
                "0",
                "1024x768x24",
                "-nolisten",
                "tcp",
            ])
            .spawn()
            .expect("Xvfb runs (install the xvfb package: `make setup`)");
        let socket = format!("/tmp/.X11-unix/X{n}");
        let started = Instant::now();
        while !Path::new(&socket).exists() {
            assert!(started.elapsed() < Duration::from_secs(20), "Xvfb did not start");
            std::thread::sleep(Duration::from_millis(50));
        }
        Self {
            server,
            display: format!(":{n}"),
        }
    }
}

impl Drop for VirtualDisplay {
    fn drop(&mut self) {
        let _ = self.server.kill();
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
    let x = VirtualDisplay::start();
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
    assert!(out.status.success(), "omnitwin failed: {stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["duration_s"].as_f64(), Some(2.0));
    let factor = summary["performance"]["real_time_factor"].as_f64().unwrap();
    assert!(factor < 1.3, "the window is paced at real time, not {factor}x");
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
