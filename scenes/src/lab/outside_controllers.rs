//! Robots whose controllers run as programs outside the twin, in lockstep: the flags
//! `world`, `sweep` and `soak` share, and one run of a scene with those programs started
//! on ports of its own, so that runs side by side (`--jobs`, shards) never meet.

use super::controller_processes::ControllerProcesses;
use omni_protocol::LabKey;
use omni_runner::external::{ExternalOptions, WorldSocket, bind_world, run_external_watched};
use omni_runner::runner::{Fidelity, RunOptions, RunReport};
use omni_scene::Scene;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::Path;

/// Which robots run outside and the program that plays them.
#[derive(Clone, Debug, clap::Args)]
pub struct OutsideArgs {
    /// Robots whose controllers run outside (from 1, comma-separated, `all` or `none`):
    /// their processes take the poses and broadcasts and send wheel commands.
    #[arg(long, default_value = "none")]
    pub external: String,
    /// Start each robot outside with this shell command (`{config}` its configuration,
    /// `{robot}` its number, `{out}` its folder OUT/robot-K), on ports the OS chooses and
    /// a key of the run's own: `'omnitwin-robot --config {config} --out {out}'`.
    #[arg(long, value_name = "COMMAND")]
    pub controller_cmd: Option<String>,
    /// In lockstep, how long one tick waits for the robots' answers (s of wall time)
    /// before the run fails naming the robot and the tick.
    #[arg(long, default_value_t = omni_runner::external::DEFAULT_TICK_TIMEOUT_S)]
    pub tick_timeout: f64,
    /// In lockstep, how long the first tick waits for every robot outside to listen (s
    /// of wall time) before the run fails naming the robot.
    #[arg(long, default_value_t = omni_runner::external::DEFAULT_LISTEN_TIMEOUT_S)]
    pub listen_timeout: f64,
}

/// Robots outside, each run in lockstep with its own programs (for `sweep` and `soak`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OutsidePlan {
    /// `--external` as given (resolved against each scene's robots).
    pub external: String,
    /// `--controller-cmd`.
    pub controller_cmd: String,
    /// `--tick-timeout` (s).
    pub tick_timeout: f64,
    /// `--listen-timeout` (s).
    pub listen_timeout: f64,
}

impl OutsideArgs {
    /// The plan for commands that run many scenes (`sweep`, `soak`): none when no robot
    /// is outside; an error names the flag to add or fix.
    pub fn plan(&self) -> Result<Option<OutsidePlan>, String> {
        omni_runner::external::check_clock(Fidelity::Full, Some(self.tick_timeout))?;
        omni_runner::external::check_seconds("--listen-timeout", self.listen_timeout)?;
        match (self.external.trim(), &self.controller_cmd) {
            ("none", None) => Ok(None),
            ("none", Some(_)) => {
                Err("--controller-cmd starts the robots outside: name them with --external (`all`, or 1,3)".into())
            }
            (_, None) => Err(format!(
                "--external {}: give the program that plays them with --controller-cmd '<command with {{config}}>'",
                self.external
            )),
            (_, Some(cmd)) => {
                ControllerProcesses::check_command(cmd)?;
                Ok(Some(OutsidePlan {
                    external: self.external.clone(),
                    controller_cmd: cmd.clone(),
                    tick_timeout: self.tick_timeout,
                    listen_timeout: self.listen_timeout,
                }))
            }
        }
    }
}

impl OutsidePlan {
    /// The robots (from 0) of `scene` that run outside at `fidelity`, or why it cannot run
    /// so (prefixed by nothing: the caller names the run).
    pub fn check(&self, scene: &Scene, fidelity: Fidelity) -> Result<Vec<usize>, String> {
        omni_runner::external::check_clock(fidelity, Some(self.tick_timeout))?;
        parse_robots(&self.external, scene.robots.len())
    }

    /// One lockstep run of `scene` into `opts.out_dir`, the programs started on loopback
    /// ports the OS gives, under a key of this run's alone, and stopped at its end.
    pub fn run(&self, scene: &Scene, opts: &RunOptions) -> Result<RunReport, String> {
        let robots = self.check(scene, opts.fidelity)?;
        let host = IpAddr::V4(Ipv4Addr::LOCALHOST);
        let own = OwnLab::open(scene, host)?;
        let ext = ExternalOptions {
            robots,
            listen: SocketAddr::new(host, 0),
            robot_addresses: own.robot_addresses.clone(),
            run: super::lab_ports::run_id_of(scene),
            body_timeout_s: 1.0,
            share_cpu: false,
            hold: false,
            lab_pc: None,
            episode: 1,
            lockstep: Some(self.tick_timeout),
            listen_timeout_s: self.listen_timeout,
        };
        let mut socket = own.bind(scene, &ext)?;
        let mut programs = own.start(&self.controller_cmd, scene, &ext, &socket, &opts.out_dir)?;
        let mut watch = || programs.exited();
        let report = run_external_watched(scene, opts, &ext, &mut socket, |_| {}, &mut watch);
        let failed = programs.finish();
        let report = report.map_err(|e| e.to_string())?;
        match failed.first() {
            Some(f) => Err(f.clone()),
            None => Ok(report),
        }
    }
}

/// The ports and key of a run whose robots' programs the world starts itself.
pub struct OwnLab {
    /// Where each robot of the scene listens (from 0): port 0 on the lab's host, the OS's
    /// choice, which each robot's program tells the world when it is up.
    pub robot_addresses: Vec<SocketAddr>,
    /// This run's own key.
    pub key: LabKey,
}

impl OwnLab {
    /// Ports of the OS's choice on `host` for `scene`'s robots and a fresh key. No port
    /// is reserved for a robot and let go: another socket could take it before the robot
    /// binds it.
    pub fn open(scene: &Scene, host: IpAddr) -> Result<Self, String> {
        let robot_addresses = vec![SocketAddr::new(host, 0); scene.robots.len()];
        let key = LabKey::generate().map_err(|e| e.to_string())?;
        Ok(Self { robot_addresses, key })
    }

    /// The world's socket under this lab's key.
    pub fn bind(&self, scene: &Scene, ext: &ExternalOptions) -> Result<WorldSocket, String> {
        bind_world(scene, ext, self.key.clone()).map_err(|e| e.to_string())
    }

    /// Starts `command` for each robot outside of `ext`, pointed at `socket`.
    pub fn start(
        &self,
        command: &str,
        scene: &Scene,
        ext: &ExternalOptions,
        socket: &WorldSocket,
        out: &Path,
    ) -> Result<ControllerProcesses, String> {
        let world = socket.local_addr().map_err(|e| format!("the world's socket: {e}"))?;
        ControllerProcesses::start(
            command,
            scene,
            &ext.robots,
            (world, &ext.robot_addresses),
            &self.key,
            ext.run,
            out,
        )
    }
}

/// The robots of `spec` (from 1, comma-separated, `all` or `none`) as indices from 0.
pub fn parse_robots(spec: &str, robots: usize) -> Result<Vec<usize>, String> {
    match spec.trim() {
        "all" => return Ok((0..robots).collect()),
        "none" => return Ok(Vec::new()),
        _ => {}
    }
    let mut out = Vec::new();
    for part in spec.split(',') {
        let k: usize = part
            .trim()
            .parse()
            .map_err(|_| format!("--external: `{part}` is not a robot number (robots count from 1)"))?;
        if k == 0 || k > robots {
            return Err(format!(
                "--external: robot {k} is not in the scene, which has robots 1 to {robots}"
            ));
        }
        if !out.contains(&(k - 1)) {
            out.push(k - 1);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_are_counted_from_one_and_a_bad_one_is_named() {
        assert_eq!(parse_robots("1,3", 4), Ok(vec![0, 2]));
        assert_eq!(parse_robots("all", 3), Ok(vec![0, 1, 2]));
        assert_eq!(parse_robots("2, 2", 4), Ok(vec![1]));
        assert_eq!(parse_robots("none", 4), Ok(vec![]));
        assert!(
            parse_robots("0", 4)
                .unwrap_err()
                .contains("robot 0 is not in the scene")
        );
        assert!(parse_robots("5", 4).unwrap_err().contains("robots 1 to 4"));
        assert!(parse_robots("x", 4).unwrap_err().contains("`x` is not a robot number"));
    }
}
