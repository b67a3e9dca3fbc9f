//! `omnitwin robot-config`: one `omnitwin-robot` configuration per robot of a scene, its
//! controller exactly as the twin builds it, on loopback ports by default.

use omni_logs::files::write_atomically;
use omni_robot::robot_config::{BodyConfig, RobotConfig};
use omni_scene::Scene;
use std::net::{IpAddr, SocketAddr};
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
    /// The run id the robots take packets of [default: the scene's seed, folded to 32 bits].
    #[arg(long)]
    pub run: Option<u32>,
    /// The address the robots and the twin's bodies are on.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: IpAddr,
    /// Robot k listens on `base-port + k`, its body (the twin's) on `base-port + 100 + k`.
    #[arg(long, default_value_t = 47000)]
    pub base_port: u16,
}

/// The configurations of every robot of `scene`, robots counted from 1 in the ports.
pub fn robot_configs(scene: &Scene, run: u32, host: IpAddr, base_port: u16) -> Result<Vec<RobotConfig>, String> {
    let n = scene.robots.len();
    if n > u16::MAX as usize - 1 {
        return Err(format!("{} robots: the protocol numbers at most 65534", n));
    }
    if base_port as usize + 100 + n > u16::MAX as usize {
        return Err(format!(
            "--base-port {base_port}: the bodies' ports would pass 65535 with {n} robots; give a lower one"
        ));
    }
    let listen = |k: usize| SocketAddr::new(host, base_port + 1 + k as u16);
    Ok((0..n)
        .map(|i| {
            let p = scene.robots[i].pose;
            RobotConfig {
                run,
                robots: n as u16,
                agent: scene.agents[i].clone(),
                start: [p.x, p.y, p.psi],
                listen: listen(i),
                peers: (0..n).filter(|&k| k != i).map(listen).collect(),
                body: BodyConfig::Twin {
                    address: SocketAddr::new(host, base_port + 101 + i as u16),
                },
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
    let run = args.run.unwrap_or((scene.seed ^ (scene.seed >> 32)) as u32);
    let configs = match robot_configs(&scene, run, args.host, args.base_port) {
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
