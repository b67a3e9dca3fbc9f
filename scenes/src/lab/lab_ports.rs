//! Where the lab's programs find each other: one host, the twin on a base port, robot k
//! on the base port + k and the lab PC after the last robot, and the run id they all
//! take, as every lab command is told them.

use omni_scene::Scene;
use std::net::{IpAddr, SocketAddr};

/// The lab's addresses and run id, as flags (`--host`, `--base-port`, `--run`).
#[derive(Clone, Debug, clap::Args)]
pub struct LabPorts {
    /// The address of the twin and the robots.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: IpAddr,
    /// Robot k (from 1) listens on `base-port + k`; the twin (`omnitwin world`) on
    /// `base-port`, where it plays the bodies and relays the broadcasts.
    #[arg(long, default_value_t = 47000, value_parser = clap::value_parser!(u16).range(1..))]
    pub base_port: u16,
    /// The run id [default: the scene's seed folded to 32 bits].
    #[arg(long)]
    pub run: Option<u32>,
}

impl LabPorts {
    /// The run id for `scene`: the one given, else its seed folded to 32 bits, so that
    /// every lab command agrees without being told.
    pub fn run_of(&self, scene: &Scene) -> u32 {
        self.run.unwrap_or_else(|| run_id_of(scene))
    }

    /// The twin's socket.
    pub fn twin(&self) -> SocketAddr {
        SocketAddr::new(self.host, self.base_port)
    }

    /// Where each of `robots` robots listens (from robot 1).
    pub fn robots(&self, robots: usize) -> Result<Vec<SocketAddr>, String> {
        self.port(robots, &format!("robot {robots}'s"))?;
        Ok((1..=robots)
            .map(|k| SocketAddr::new(self.host, self.base_port + k as u16))
            .collect())
    }

    /// Where the lab PC (`omnitwin lab --world`) of a scene of `robots` robots listens
    /// for the world's start and stop: the port after the last robot's.
    pub fn lab_pc(&self, robots: usize) -> Result<SocketAddr, String> {
        Ok(SocketAddr::new(self.host, self.port(robots + 1, "the lab PC's")?))
    }

    /// The base port + `k`, or what to do when it passes the last port.
    fn port(&self, k: usize, whose: &str) -> Result<u16, String> {
        u16::try_from(self.base_port as usize + k).map_err(|_| {
            format!(
                "--base-port {}: {whose} port would pass 65535; give a lower one",
                self.base_port
            )
        })
    }
}

/// The run id every lab command derives from `scene` when none is given: its seed folded
/// to 32 bits.
pub fn run_id_of(scene: &Scene) -> u32 {
    (scene.seed ^ (scene.seed >> 32)) as u32
}
