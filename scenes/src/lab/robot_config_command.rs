//! `omnitwin robot-config`: one `omnitwin-robot` configuration per robot of a scene, its
//! controller exactly as the twin builds it, on loopback ports by default.

use super::lab_ports::LabPorts;
use omni_logs::files::write_atomically;
use omni_robot::robot_config::{BodyConfig, RobotConfig};
use omni_scene::Scene;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `omnitwin robot-config`.
#[derive(Debug, clap::Args)]
pub struct RobotConfigArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Output folder: `robot-1.json`, `robot-2.json`, ...
    #[arg(long)]
    pub out: PathBuf,
    /// The lab's addresses and run id.
    #[command(flatten)]
    pub ports: LabPorts,
    /// Where a robot's broadcasts go: to the twin, which carries them through its network
    /// model, or straight to the other robots (a lab without the twin in between).
    #[arg(long, value_enum, default_value_t = Peers::Twin)]
    pub peers: Peers,
}

/// Where the robots' broadcasts go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Peers {
    /// To the twin's socket (`base-port`), which relays them.
    Twin,
    /// Straight to every other robot.
    Direct,
}

/// The configurations of every robot of `scene`, robots counted from 1 in the ports.
pub fn robot_configs(scene: &Scene, ports: &LabPorts, peers: Peers) -> Result<Vec<RobotConfig>, String> {
    let n = scene.robots.len();
    if n > u16::MAX as usize - 1 {
        return Err(format!("{} robots: the protocol numbers at most 65534", n));
    }
    let listen = ports.robots(n)?;
    let (twin, run) = (ports.twin(), ports.run_of(scene));
    Ok((0..n)
        .map(|i| {
            let p = scene.robots[i].pose;
            RobotConfig {
                run,
                robots: n as u16,
                agent: scene.agents[i].clone(),
                start: [p.x, p.y, p.psi],
                listen: listen[i],
                peers: match peers {
                    Peers::Twin => vec![twin],
                    Peers::Direct => (0..n).filter(|&k| k != i).map(|k| listen[k]).collect(),
                },
                body: BodyConfig::Twin { address: twin },
                obstacles: scene.obstacles.iter().map(|o| [o.position.x, o.position.y]).collect(),
                pose_timeout_s: 1.0,
                max_age_s: 5.0,
                max_ahead_s: 0.5,
            }
        })
        .collect())
}

/// Writes the configurations of `args.scene`; exit 2 for a bad scene or flag.
pub fn robot_config_main(args: RobotConfigArgs) -> ExitCode {
    let fail = |e: String| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    let scene = match Scene::load(&args.scene) {
        Ok(s) => s,
        Err(e) => return fail(e.to_string()),
    };
    let configs = match robot_configs(&scene, &args.ports, args.peers) {
        Ok(c) => c,
        Err(e) => return fail(e),
    };
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        return fail(format!("{}: {e}", args.out.display()));
    }
    for (i, c) in configs.iter().enumerate() {
        let path = config_path(&args.out, i + 1);
        let json = serde_json::to_string_pretty(c).expect("a configuration serialises");
        if let Err(e) = write_atomically(&path, json.as_bytes()) {
            return fail(format!("{}: {e}", path.display()));
        }
        println!("{}", path.display());
    }
    ExitCode::SUCCESS
}

/// Where `robot_config_main` writes robot `k`'s file (from 1).
pub fn config_path(out: &Path, k: usize) -> PathBuf {
    out.join(format!("robot-{k}.json"))
}
