//! `omnitwin world`: the twin as the lab's world, on the wall clock or in lockstep on
//! simulated time, playing the bodies, the camera, the lab PC and the network for robots
//! whose controllers run outside it (started by the lab, or by the world itself with
//! `--controller-cmd`), or taking a real lab PC's poses; started, stopped and reset by
//! the lab if it asks.

use super::lab_key_arg::LabKeyArg;
use super::lab_ports::LabPorts;
use super::outside_controllers::{OwnLab, parse_robots};
use omni_runner::external::{ExternalOptions, WorldEvent, bind_world, run_external_watched};
use omni_runner::runner::external_stats::{Ending, ExternalStats};
use omni_runner::runner::{RunOptions, RunReport};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `omnitwin world`.
#[derive(Debug, clap::Args)]
pub struct WorldArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Fidelity: `full` (the camera, the lab PC and the network), or `dynamic` (ideal
    /// sensing and network; lockstep only).
    #[arg(long, value_parser = crate::fidelity_arg::fidelity_parser(), default_value_t = omni_scene::Fidelity::Full)]
    pub fidelity: omni_scene::Fidelity,
    /// Run in lockstep on simulated time: at each tick of a robot outside, send it what
    /// it would receive and a step, and wait for its wheel command before stepping on; as
    /// fast as the controllers answer, and reproducible byte for byte.
    #[arg(long)]
    pub lockstep: bool,
    /// The robots outside and the program that plays them.
    #[command(flatten)]
    pub outside: super::outside_controllers::OutsideArgs,
    /// The camera and lab PC: the twin's own, or an `omnitwin lab --world` outside that
    /// listens on the port after the last robot's and sends its poses to the twin.
    #[arg(long, value_enum, default_value_t = CameraSide::Twin)]
    pub camera: CameraSide,
    /// Wait for the lab's start (run control to the twin's port, as
    /// `examples/python/lab_operator.py start` sends it) before running; stop and reset are
    /// heard either way.
    #[arg(long)]
    pub hold: bool,
    /// The lab's addresses and run id (as `omnitwin robot-config` was given them).
    #[command(flatten)]
    pub ports: LabPorts,
    /// The lab's key.
    #[command(flatten)]
    pub key: LabKeyArg,
    /// A robot silent this long after its first wheel command is taken off the floor (s).
    #[arg(long, default_value_t = 1.0)]
    pub body_timeout: f64,
    /// Simulated (and wall) seconds to run [default: the scene's].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Output folder [default: runs/<scene name>-world].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scene field (`network.loss=0.05`); repeatable.
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub set: Vec<String>,
    /// Skip trajectories.png.
    #[arg(long)]
    pub no_plot: bool,
    /// The robot processes run on this machine too: step the world on one core at nice
    /// 10, so that a robot's tick and a packet's arrival never wait for the world's frame.
    #[arg(long)]
    pub share_cpu: bool,
}

/// Where the world's camera and lab PC are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CameraSide {
    /// The twin renders and tracks its own camera.
    Twin,
    /// A lab PC outside the twin tracks a camera (or a video) and sends the poses.
    Outside,
}

/// Runs the world; exit 2 for a bad scene or flag, 1 when the run failed.
pub fn world_main(args: WorldArgs) -> ExitCode {
    let fail = |e: String| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    let scene = match crate::scene_args::load_scene(&args.scene, &args.set, &[], args.duration) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    let n = scene.robots.len();
    let robots = match parse_robots(&args.outside.external, n) {
        Ok(r) => r,
        Err(e) => return fail(e),
    };
    let tick_timeout = args.outside.tick_timeout;
    // Before any program starts or anything is written.
    if let Err(why) = omni_runner::external::check_clock(args.fidelity, args.lockstep.then_some(tick_timeout)) {
        return fail(why);
    }
    let command = args.outside.controller_cmd.as_deref();
    if command.is_some() && robots.is_empty() {
        return fail("--controller-cmd starts the robots outside: name them with --external (`all`, or 1,3)".into());
    }
    if let Some(why) = omni_scene::camera_view::cannot_run_at(&scene, args.fidelity) {
        return fail(why);
    }
    let lab_pc = match args.camera {
        CameraSide::Twin => None,
        CameraSide::Outside => match args.ports.lab_pc(n) {
            Ok(a) => Some(a),
            Err(e) => return fail(e),
        },
    };
    // The world's own programs get ports from the OS and a key of this run's alone.
    let own = match command {
        Some(cmd) => match OwnLab::open(&scene, args.ports.host) {
            Ok(o) => Some((o, cmd)),
            Err(e) => return fail(e),
        },
        None => None,
    };
    let (robot_addresses, key) = match &own {
        Some((o, _)) => (o.robot_addresses.clone(), o.key.clone()),
        None => match args.ports.robots(n).and_then(|a| args.key.load().map(|k| (a, k))) {
            Ok(ak) => ak,
            Err(e) => return fail(e),
        },
    };
    let waits = [
        ("--body-timeout", args.body_timeout),
        ("--listen-timeout", args.outside.listen_timeout),
    ];
    if let Err(why) = waits
        .iter()
        .try_for_each(|(flag, s)| omni_runner::external::check_seconds(flag, *s))
    {
        return fail(why);
    }
    let mut ext = ExternalOptions {
        robots,
        listen: match own {
            Some(_) => std::net::SocketAddr::new(args.ports.host, 0),
            None => args.ports.twin(),
        },
        robot_addresses,
        run: args.ports.run_of(&scene),
        body_timeout_s: args.body_timeout,
        share_cpu: args.share_cpu,
        hold: args.hold,
        lab_pc,
        episode: 1,
        lockstep: args.lockstep.then_some(tick_timeout),
        listen_timeout_s: args.outside.listen_timeout,
    };
    let out_dir = args
        .out
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("{}-world", scene.name)));
    let mut opts = RunOptions {
        fidelity: args.fidelity,
        out_dir: out_dir.clone(),
        progress: false,
        plot: !args.no_plot,
        video: None,
        window: false,
        camera_images: false,
    };
    crate::outln!(
        "world: {} on {} for {:.0} s{}, robots {} outside, camera {} (run {})",
        scene.name,
        ext.listen,
        scene.duration,
        if args.lockstep { " in lockstep" } else { "" },
        numbered(&ext.robots),
        lab_pc.map_or_else(|| "the twin's".to_string(), |a| format!("outside (lab PC at {a})")),
        ext.run
    );
    let mut socket = match bind_world(&scene, &ext, key.clone()) {
        Ok(s) => s,
        Err(e) => return fail(e.to_string()),
    };
    let mut programs = match own {
        Some((own, cmd)) => match own.start(cmd, &scene, &ext, &socket, &out_dir) {
            Ok(p) => Some(p),
            Err(e) => return fail(e),
        },
        None => None,
    };
    let code = run_episodes(&scene, &mut opts, &mut ext, &mut socket, &mut programs, &out_dir);
    let Some(p) = programs else { return code };
    let failed = p.finish();
    for f in &failed {
        eprintln!("error: {f}");
    }
    if failed.is_empty() { code } else { ExitCode::FAILURE }
}

/// Runs the world's episodes (each reset ends one; the next runs the scene anew into
/// `episode-K/`, on the same socket in a new epoch).
fn run_episodes(
    scene: &omni_scene::Scene,
    opts: &mut RunOptions,
    ext: &mut ExternalOptions,
    socket: &mut omni_runner::external::WorldSocket,
    programs: &mut Option<super::controller_processes::ControllerProcesses>,
    out_dir: &std::path::Path,
) -> ExitCode {
    loop {
        let mut watch = || programs.as_mut().and_then(|p| p.exited());
        let report = match run_external_watched(scene, opts, ext, socket, say, &mut watch) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        print_world_report(&report);
        crate::outln!("wrote {}", opts.out_dir.display());
        if report
            .summary
            .external
            .as_ref()
            .is_none_or(|x| x.ended_by != Ending::Reset)
        {
            return ExitCode::SUCCESS;
        }
        ext.episode += 1;
        opts.out_dir = out_dir.join(format!("episode-{}", ext.episode));
    }
}

/// Robots from 0 as the user counts them, from 1.
fn numbered(robots: &[usize]) -> String {
    if robots.is_empty() {
        return "none".into();
    }
    robots.iter().map(|r| (r + 1).to_string()).collect::<Vec<_>>().join(",")
}

/// Tells whoever watches the world's output (a script starting robots) where it is.
fn say(event: WorldEvent) {
    use std::io::Write;
    match event {
        WorldEvent::Holding => crate::outln!("world: holding for the lab's start"),
        WorldEvent::Started => crate::outln!("world: started"),
    }
    let _ = std::io::stdout().flush();
}

fn print_world_report(report: &RunReport) {
    crate::output::run_summary::print_report(&report.summary);
    let Some(x) = &report.summary.external else { return };
    for r in &x.robots {
        crate::outln!(
            "  robot {} outside: {} wheel commands, {} broadcasts, {} poses sent{}",
            r.robot,
            r.commands,
            r.broadcasts,
            r.poses_sent,
            r.removed_s
                .map(|t| format!(", silent and taken off the floor at {t:.2} s"))
                .unwrap_or_default()
        );
    }
    let [m, p99, _, max] = x.command_transit_ms;
    let [lm, lp, lmax] = x.step_lateness_ms;
    crate::outln!(
        "  wheel command transit {m:.3} / {p99:.3} / {max:.3} ms (median / p99 / max); step lateness {lm:.3} / {lp:.3} / {lmax:.3} ms; packets dropped {}",
        x.packets.dropped()
    );
    crate::outln!("  {}", ending(x));
}

fn ending(x: &ExternalStats) -> String {
    let held = if x.held_s > 0.0 {
        format!(", held {:.2} s for the lab's start", x.held_s)
    } else {
        String::new()
    };
    let pc = if x.lab_pc_poses > 0 {
        format!(", {} poses from the lab PC", x.lab_pc_poses)
    } else {
        String::new()
    };
    let how = match x.ended_by {
        Ending::End => "ran its duration",
        Ending::Stop => "stopped by the lab",
        Ending::Reset => "reset by the lab: the next episode starts",
        Ending::Failed => "failed: a robot outside exited or did not answer",
    };
    format!("episode {} {how}{held}{pc}", x.episode)
}
