//! `omnitwin robot-config`: one `omnitwin-robot` configuration per robot of a scene, its
//! controller exactly as the twin builds it, on loopback ports by default, and the lab's
//! key (`lab.key`, made once and kept) that every program of the lab is given.

use super::lab_ports::LabPorts;
use omni_logs::files::{PartialFile, write_atomically};
use omni_protocol::LabKey;
use omni_robot::robot_config::{BodyConfig, RobotConfig};
use omni_runner::external::RUN_TIME_SLACK_S;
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
    /// The lab's key (64 hexadecimal digits in a file) [default: OUT/lab.key, made with
    /// the system's random source if it is not there yet].
    #[arg(long, value_name = "FILE")]
    pub key_file: Option<PathBuf>,
    /// The run's length as the world runs it (s) [default: the scene's]: the robots refuse
    /// times more than a minute after it.
    #[arg(long)]
    pub duration: Option<f64>,
}

/// Where the robots' broadcasts go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Peers {
    /// To the twin's socket (`base-port`), which relays them.
    Twin,
    /// Straight to every other robot.
    Direct,
}

/// The configurations of every robot of `scene` in the lab keyed by `key`, robots counted
/// from 1 in the ports.
pub fn robot_configs(scene: &Scene, ports: &LabPorts, peers: Peers, key: &LabKey) -> Result<Vec<RobotConfig>, String> {
    let n = scene.robots.len();
    if n > u16::MAX as usize - 1 {
        return Err(format!("{} robots: the protocol numbers at most 65534", n));
    }
    let listen = ports.robots(n)?;
    let (twin, run) = (ports.twin(), ports.run_of(scene));
    // The lab's packets come from the twin, or (without it) from the lab PC's port.
    let lab = match peers {
        Peers::Twin => twin,
        Peers::Direct => ports.lab_pc(n)?,
    };
    Ok((0..n)
        .map(|i| {
            let p = scene.robots[i].pose;
            RobotConfig {
                run,
                key: key.clone(),
                robots: n as u16,
                agent: scene.agents[i].clone(),
                controller: scene.controller.clone(),
                start: [p.x, p.y, p.psi],
                listen: listen[i],
                peers: match peers {
                    Peers::Twin => vec![twin],
                    Peers::Direct => (0..n).filter(|&k| k != i).map(|k| listen[k]).collect(),
                },
                lab: Some(lab),
                arena: scene.arena,
                max_run_time_s: (scene.duration + RUN_TIME_SLACK_S).min(86_400.0),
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
    let scene = match crate::scene_args::load_scene(&args.scene, &[], &[], args.duration) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    // Everything is checked before anything is written: a refused flag leaves no folder.
    let (key, fresh) = match lab_key(&args.out, args.key_file.as_deref()) {
        Ok(k) => k,
        Err(e) => return fail(e),
    };
    let mut configs = match robot_configs(&scene, &args.ports, args.peers, &key) {
        Ok(c) => c,
        Err(e) => return fail(e),
    };
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        return fail(format!("{}: {e}", args.out.display()));
    }
    if fresh {
        match keep_key(&args.out, &key) {
            Ok(None) => {}
            // Another robot-config made the folder's key first: this lab's key is that one.
            Ok(Some(theirs)) => configs.iter_mut().for_each(|c| c.key = theirs.clone()),
            Err(e) => return fail(e),
        }
    }
    for (i, c) in configs.iter().enumerate() {
        let path = config_path(&args.out, i + 1);
        let json = serde_json::to_string_pretty(c).expect("a configuration serialises");
        if let Err(e) = write_atomically(&path, json.as_bytes()) {
            return fail(format!("{}: {e}", path.display()));
        }
        crate::outln!("{}", path.display());
    }
    ExitCode::SUCCESS
}

/// Where `robot_config_main` keeps the lab's key.
pub fn key_path(out: &Path) -> PathBuf {
    out.join("lab.key")
}

/// The lab's key: `given`'s, else `out`'s `lab.key`, else a new one (true: not yet kept),
/// so that configurations written again keep the lab's key.
fn lab_key(out: &Path, given: Option<&Path>) -> Result<(LabKey, bool), String> {
    if let Some(path) = given {
        return LabKey::load(path)
            .map(|k| (k, false))
            .map_err(|e| format!("--key-file {e}"));
    }
    let path = key_path(out);
    if path.exists() {
        return LabKey::load(&path).map(|k| (k, false)).map_err(|e| e.to_string());
    }
    LabKey::generate().map(|k| (k, true)).map_err(|e| e.to_string())
}

/// Keeps a new `key` in `out`'s `lab.key`, readable by its owner only from its first
/// byte; the key already there if another process kept one first.
fn keep_key(out: &Path, key: &LabKey) -> Result<Option<LabKey>, String> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let path = key_path(out);
    let named = |e: std::io::Error| format!("{}: {e}", path.display());
    let partial = PartialFile::new(&path);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(partial.partial())
        .and_then(|mut f| writeln!(f, "{}", key.to_hex()))
        .map_err(named)?;
    // A hard link fails if the name exists: exactly one of two racing processes keeps its key.
    match std::fs::hard_link(partial.partial(), &path) {
        Ok(()) => Ok(None),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            LabKey::load(&path).map(Some).map_err(|e| e.to_string())
        }
        Err(e) => Err(named(e)),
    }
}

/// Where `robot_config_main` writes robot `k`'s file (from 1).
pub fn config_path(out: &Path, k: usize) -> PathBuf {
    out.join(format!("robot-{k}.json"))
}
