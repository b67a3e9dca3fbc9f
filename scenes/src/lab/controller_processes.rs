//! The programs of the robots outside the twin, started by the world itself
//! (`--controller-cmd`): each robot's configuration on a port the OS chooses (the robot
//! says which when it is up: no port is reserved and let go for it), under a key of
//! the run's own, the command started once per robot, watched (an exit before the run's
//! end is the run's failure, with its status and the last lines it wrote) and stopped at
//! the end.

use omni_protocol::LabKey;
use omni_robot::robot_config::BodyConfig;
use omni_scene::Scene;
use std::io::{Read, Seek, SeekFrom};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Lines of a failed program's standard error that its error shows.
const STDERR_LINES: usize = 12;

/// How long the programs are given to end after the world's stop before they are killed.
const STOP_GRACE: Duration = Duration::from_secs(5);

/// The robots' programs of one run.
pub struct ControllerProcesses {
    children: Vec<(usize, Child, PathBuf)>,
    command: String,
    /// Holds the configurations, the key and the programs' output while they run.
    scratch: tempfile::TempDir,
}

impl ControllerProcesses {
    /// Whether `command` can start a robot's program, or why not.
    pub fn check_command(command: &str) -> Result<(), String> {
        if command.contains("{config}") {
            return Ok(());
        }
        Err(format!(
            "--controller-cmd `{command}` has no {{config}}: the program must be given its robot's configuration, as in `omnitwin-robot --config {{config}} --out {{out}}`"
        ))
    }

    /// Starts `command` (a shell command; `{config}` its robot's configuration file,
    /// `{robot}` its number from 1, `{out}` its output folder `out/robot-K`) for each of
    /// `robots` (from 0) of `scene`, talking to the world at `world` under `key`, robot
    /// `k` listening at `listen[k]` (port 0: the OS's choice, which the robot tells the
    /// world).
    pub fn start(
        command: &str,
        scene: &Scene,
        robots: &[usize],
        (world, listen): (SocketAddr, &[SocketAddr]),
        key: &LabKey,
        run: u32,
        out: &Path,
    ) -> Result<Self, String> {
        Self::check_command(command)?;
        let scratch = tempfile::Builder::new()
            .prefix("omnitwin-controllers-")
            .tempdir()
            .map_err(|e| format!("a scratch folder for the robots' configurations: {e}"))?;
        let ports = crate::lab::lab_ports::LabPorts {
            host: world.ip(),
            base_port: 1,
            run: Some(run),
        };
        let mut configs = crate::lab::robot_config_command::robot_configs(
            scene,
            &ports,
            crate::lab::robot_config_command::Peers::Twin,
            key,
        )?;
        let mut procs = Self {
            children: Vec::new(),
            command: command.to_string(),
            scratch,
        };
        for &r in robots {
            let c = &mut configs[r];
            c.listen = listen[r];
            c.peers = vec![world];
            c.lab = Some(world);
            c.body = BodyConfig::Twin { address: world };
            let k = r + 1;
            let config = procs.scratch.path().join(format!("robot-{k}.json"));
            let json = serde_json::to_string_pretty(c).expect("a configuration serialises");
            std::fs::write(&config, json).map_err(|e| format!("{}: {e}", config.display()))?;
            let robot_out = out.join(format!("robot-{k}"));
            let line = command
                .replace("{config}", &config.display().to_string())
                .replace("{robot}", &k.to_string())
                .replace("{out}", &robot_out.display().to_string());
            let stderr_path = procs.scratch.path().join(format!("robot-{k}.stderr"));
            let stderr = std::fs::File::create(&stderr_path).map_err(|e| format!("{}: {e}", stderr_path.display()))?;
            let child = Command::new("sh")
                .arg("-c")
                .arg(&line)
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(stderr)
                .spawn()
                .map_err(|e| format!("--controller-cmd for robot {k}: `{line}` did not start: {e}"))?;
            procs.children.push((k, child, stderr_path));
        }
        Ok(procs)
    }

    /// Why the run cannot go on, if a program has exited (the world's run is not over).
    pub fn exited(&mut self) -> Option<String> {
        for (k, child, stderr) in &mut self.children {
            if let Ok(Some(status)) = child.try_wait() {
                return Some(format!(
                    "robot {k}'s controller (`{}`) exited ({status}) before the run's end{}",
                    self.command,
                    last_lines(stderr)
                ));
            }
        }
        None
    }

    /// Waits for the programs to end after the world's stop, killing any still running
    /// after a grace; the programs that failed, with why.
    pub fn finish(mut self) -> Vec<String> {
        let until = Instant::now() + STOP_GRACE;
        let mut failed = Vec::new();
        for (k, child, stderr) in &mut self.children {
            let status = loop {
                match child.try_wait() {
                    Ok(Some(s)) => break Some(s),
                    Ok(None) if Instant::now() < until => std::thread::sleep(Duration::from_millis(5)),
                    _ => {
                        let _ = child.kill();
                        let _ = child.wait();
                        break None;
                    }
                }
            };
            match status {
                Some(s) if s.success() => {}
                Some(s) => failed.push(format!("robot {k}'s controller ended with {s}{}", last_lines(stderr))),
                None => failed.push(format!(
                    "robot {k}'s controller did not end within {} s of the stop: killed",
                    STOP_GRACE.as_secs()
                )),
            }
        }
        self.children.clear();
        failed
    }
}

impl Drop for ControllerProcesses {
    /// However the world ends, no program of its robots is left running.
    fn drop(&mut self) {
        for (_, child, _) in &mut self.children {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// The last lines of a program's standard error, for its error (at most 64 kB read).
fn last_lines(path: &Path) -> String {
    let mut text = String::new();
    if let Ok(mut f) = std::fs::File::open(path) {
        let len = f.metadata().map_or(0, |m| m.len());
        let _ = f.seek(SeekFrom::Start(len.saturating_sub(64 << 10)));
        let _ = f.take(64 << 10).read_to_string(&mut text);
    }
    let lines: Vec<&str> = text.lines().collect();
    if lines.is_empty() {
        return "; it wrote nothing on standard error".into();
    }
    let tail = &lines[lines.len().saturating_sub(STDERR_LINES)..];
    format!("; the last lines of its standard error:\n    {}", tail.join("\n    "))
}
