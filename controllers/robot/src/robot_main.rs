//! `omnitwin-robot`'s program: one robot of the lab as its own process, on a robot's
//! computer or beside the twin, running whichever registered controller its configuration
//! names; a user's own robot program is this `main` after registering its laws.

use crate::drive::Drive;
use crate::pwm_servo_drive::{PwmServoDrive, guard_until_closed};
use crate::robot_config::{BodyConfig, RobotConfig};
use crate::robot_process::RobotProcess;
use crate::robot_report::Ending;
use crate::twin_drive::TwinDrive;
use clap::Parser;
use std::io::Write;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};

/// One robot's controller over the lab protocol (docs/protocol.md).
#[derive(Parser, Debug)]
#[command(name = "omnitwin-robot", version)]
struct Args {
    /// The robot's configuration (JSON; `omnitwin robot-config` writes one from a scene).
    #[arg(long)]
    config: PathBuf,
    /// Folder for its `agents.csv` (and `episode-K/agents.csv` after each reset).
    #[arg(long, default_value = "runs/robot")]
    out: PathBuf,
    /// How long to wait for the lab's start (s).
    #[arg(long, default_value_t = 60.0)]
    start_wait: f64,
    /// Stop after this much run time (s); without it the lab's stop ends the run.
    #[arg(long)]
    duration: Option<f64>,
    /// Run as the servos' watchdog of a robot process (it starts one for a PWM body):
    /// wait until standard input ends, then write every servo's neutral pulse.
    #[arg(long, hide = true)]
    guard: bool,
}

fn fail(code: u8, e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(code)
}

/// The robot program: parses the command line, runs the robot, returns its exit status
/// (0 done, 1 failed, 2 bad input, 128 + N ended by signal N). Register a program's own
/// controllers ([`omni_controllers::controller_kind::register`]) before calling it.
pub fn main() -> ExitCode {
    let args = Args::parse();
    for (flag, v) in [
        ("--start-wait", args.start_wait),
        ("--duration", args.duration.unwrap_or(1.0)),
    ] {
        if !(v.is_finite() && v > 0.0 && v <= 86_400.0) {
            return fail(
                2,
                format!(
                    "{flag} {}: give seconds in (0, 86400]",
                    omni_logs::number_text::short(v)
                ),
            );
        }
    }
    let cfg = match RobotConfig::load(&args.config) {
        Ok(c) => c,
        Err(e) => return fail(2, e),
    };
    if args.guard {
        return guard(&cfg);
    }
    // The servos' watchdog starts before the servos do: however this process ends from
    // here on (SIGKILL too), its pipe closes and the watchdog parks them.
    let mut watchdog = match &cfg.body {
        BodyConfig::Pwm { .. } => match start_guard(&args.config) {
            Ok(c) => Some(c),
            Err(e) => return fail(1, format!("{}: the servos' watchdog: {e}", args.config.display())),
        },
        BodyConfig::Twin { .. } => None,
    };
    let code = run(&args, cfg);
    if let Some(mut w) = watchdog.take() {
        drop(w.stdin.take());
        let _ = w.wait();
    }
    code
}

fn run(args: &Args, cfg: RobotConfig) -> ExitCode {
    let limits = cfg.inbox_limits();
    let drive: Result<Box<dyn Drive>, _> = match &cfg.body {
        BodyConfig::Twin { address } => TwinDrive::connect(*address, cfg.agent.robot as u16, limits, cfg.key.clone())
            .map(|d| Box::new(d) as Box<dyn Drive>),
        BodyConfig::Pwm { channels, pulse } => {
            PwmServoDrive::open(channels, *pulse).map(|d| Box::new(d) as Box<dyn Drive>)
        }
    };
    let drive = match drive {
        Ok(d) => d,
        Err(e) => return fail(1, format!("{}: the body: {e}", args.config.display())),
    };
    let process = match RobotProcess::new(cfg, drive, &args.out) {
        Ok(p) => p,
        Err(e) => return fail(1, e),
    };
    let interrupt = process.interrupt();
    for sig in [
        signal_hook::consts::SIGINT,
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGHUP,
    ] {
        if let Err(e) = signal_hook::flag::register_usize(sig, interrupt.clone(), sig as usize) {
            return fail(1, format!("cannot take signal {sig}: {e}"));
        }
    }
    eprintln!("omnitwin-robot: listening on {}", process.local_addr());
    match process.run(args.start_wait, args.duration) {
        Ok(report) => {
            let json = serde_json::to_string_pretty(&report).expect("the report serialises");
            // A reader gone (`| head`) is no reason to fail: the run is over and logged.
            let _ = writeln!(std::io::stdout().lock(), "{json}");
            match (report.ending, interrupt.load(std::sync::atomic::Ordering::Relaxed)) {
                (Ending::Signal, sig) => ExitCode::from((128 + sig.min(127)) as u8),
                _ => ExitCode::SUCCESS,
            }
        }
        Err(e) => fail(1, e),
    }
}

/// This program again as the servos' watchdog, in a process group of its own (a Ctrl-C
/// at the terminal does not reach it), its standard input the pipe this process holds.
fn start_guard(config: &Path) -> std::io::Result<Child> {
    Command::new(std::env::current_exe()?)
        .arg("--config")
        .arg(config)
        .arg("--guard")
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .process_group(0)
        .spawn()
}

/// The watchdog's life: until standard input ends, then the servos parked.
fn guard(cfg: &RobotConfig) -> ExitCode {
    let BodyConfig::Pwm { channels, pulse } = &cfg.body else {
        return ExitCode::SUCCESS;
    };
    match guard_until_closed(channels, *pulse, std::io::stdin().lock()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(1, format!("the servos' watchdog could not park them: {e}")),
    }
}
