//! `omnitwin-robot`: one robot of the lab as its own process, on a robot's computer or
//! beside the twin.

use clap::Parser;
use omni_robot::drive::Drive;
use omni_robot::pwm_servo_drive::PwmServoDrive;
use omni_robot::robot_config::{BodyConfig, RobotConfig};
use omni_robot::robot_process::RobotProcess;
use omni_robot::twin_drive::TwinDrive;
use std::path::PathBuf;
use std::process::ExitCode;

/// One robot's controller over the lab protocol (docs/protocol.md).
#[derive(Parser, Debug)]
#[command(name = "omnitwin-robot", version)]
struct Args {
    /// The robot's configuration (JSON; `omnitwin robot-config` writes one from a scene).
    #[arg(long)]
    config: PathBuf,
    /// Folder for its `agents.csv`.
    #[arg(long, default_value = "runs/robot")]
    out: PathBuf,
    /// How long to wait for the lab's start (s).
    #[arg(long, default_value_t = 60.0)]
    start_wait: f64,
    /// Stop after this much run time (s); without it the lab's stop ends the run.
    #[arg(long)]
    duration: Option<f64>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    for (flag, v) in [
        ("--start-wait", args.start_wait),
        ("--duration", args.duration.unwrap_or(1.0)),
    ] {
        if !(v.is_finite() && v > 0.0 && v <= 86_400.0) {
            eprintln!("error: {flag} {v}: give seconds in (0, 86400]");
            return ExitCode::from(2);
        }
    }
    let cfg = match RobotConfig::load(&args.config) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let limits = cfg.inbox_limits();
    let drive: Result<Box<dyn Drive>, _> = match &cfg.body {
        BodyConfig::Twin { address } => {
            TwinDrive::connect(*address, cfg.agent.robot as u16, limits).map(|d| Box::new(d) as Box<dyn Drive>)
        }
        BodyConfig::Pwm { channels, pulse } => {
            PwmServoDrive::open(channels, *pulse).map(|d| Box::new(d) as Box<dyn Drive>)
        }
    };
    let drive = match drive {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {}: the body: {e}", args.config.display());
            return ExitCode::from(1);
        }
    };
    let process = match RobotProcess::new(cfg, drive, &args.out) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    eprintln!("omnitwin-robot: listening on {}", process.local_addr());
    match process.run(args.start_wait, args.duration) {
        Ok(report) => {
            println!(
                "{}",
                serde_json::to_string_pretty(&report).expect("the report serialises")
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
