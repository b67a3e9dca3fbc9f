//! `omnitwin soak <scene> --hours H --restart-every S`: the scene run again and again (a
//! new seed each time) on `--jobs` threads of one process until H simulated hours are
//! done. After each run its logs are checked complete and the process's resident memory
//! is noted in `soak.csv`; the verdict (memory flat, every run complete) in `soak.json`.

use super::check_logs;
use crate::lab::outside_controllers::OutsidePlan;
use crate::sweep::sweep_plan::derived_seed;
use omni_logs::files::write_atomically;
use omni_runner::run::run_scene;
use omni_runner::runner::{Fidelity, RunOptions};
use omni_scene::Scene;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Arguments of `omnitwin soak`.
#[derive(Debug, clap::Args)]
pub struct SoakArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Simulated hours in all.
    #[arg(long, default_value_t = 24.0)]
    pub hours: f64,
    /// Simulated seconds of each run before the mission restarts from the scene's start.
    #[arg(long, default_value_t = 180.0)]
    pub restart_every: f64,
    /// Runs at a time (threads of this one process).
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Fidelity [default: the scene's].
    #[arg(long, value_parser = crate::fidelity_arg::fidelity_parser())]
    pub fidelity: Option<omni_scene::Fidelity>,
    /// Output folder: `soak.csv`, `soak.json`, and `job-<j>/` with each job's latest run.
    #[arg(long, default_value = "runs/soak")]
    pub out: PathBuf,
    /// Robots whose controllers are programs outside: each run in lockstep, with
    /// programs of its own.
    #[command(flatten)]
    pub outside: crate::lab::outside_controllers::OutsideArgs,
}

/// The most runs one soak makes.
pub const MAX_RUNS: usize = 1_000_000;

/// Header of `soak.csv`: one row per run, in the order they finished.
pub const SOAK_HEADER: &str =
    "run,job,seed,simulated_h,wall_s,rss_mib,poses_rows,agents_rows,tracker_rows,robot_contacts,outcome";

/// The verdict of a soak, as written to `soak.json`.
#[derive(Clone, Debug, Serialize)]
pub struct SoakVerdict {
    /// Runs done.
    pub runs: usize,
    /// Simulated hours done.
    pub simulated_h: f64,
    /// Wall seconds.
    pub wall_s: f64,
    /// Runs that failed or left incomplete logs.
    pub failed: usize,
    /// The first failure.
    pub first_failure: Option<String>,
    /// The highest resident memory sampled over the first tenth of the runs (MiB).
    pub start_rss_mib: f64,
    /// The highest over the last tenth (MiB).
    pub end_rss_mib: f64,
    /// The process's peak resident memory (MiB).
    pub peak_rss_mib: f64,
    /// Memory stayed flat: the end within 10 % plus 16 MiB of the start.
    pub memory_flat: bool,
}

fn fail(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}

struct Progress {
    csv: std::fs::File,
    done: usize,
    simulated_s: f64,
    failed: usize,
    first_failure: Option<String>,
    /// Resident memory after each run, in the order they finished (MiB).
    rss: Vec<f64>,
}

/// Runs the soak; exit 0 when every run completed with its logs and memory stayed flat,
/// 1 otherwise, 2 for bad arguments.
pub fn soak_main(args: SoakArgs) -> ExitCode {
    let plan = match SoakPlan::of(&args) {
        Ok(p) => p,
        Err(why) => return fail(why),
    };
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        return fail(format!("{}: {e}", args.out.display()));
    }
    let csv_path = args.out.join("soak.csv");
    let csv = match std::fs::File::create(&csv_path).and_then(|mut f| writeln!(f, "{SOAK_HEADER}").map(|_| f)) {
        Ok(f) => f,
        Err(e) => return fail(format!("{}: {e}", csv_path.display())),
    };
    eprintln!(
        "soak: {} runs of {} s of {} at {} fidelity on {} thread(s)",
        plan.runs,
        args.restart_every,
        plan.base.name,
        plan.fidelity.name(),
        args.jobs
    );
    let started = Instant::now();
    let progress = Mutex::new(Progress {
        csv,
        done: 0,
        simulated_s: 0.0,
        failed: 0,
        first_failure: None,
        rss: Vec::new(),
    });
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for job in 0..args.jobs.min(plan.runs) {
            let (plan, next, progress, out) = (&plan, &next, &progress, &args.out);
            s.spawn(move || {
                loop {
                    let run = next.fetch_add(1, Ordering::SeqCst);
                    if run >= plan.runs {
                        break;
                    }
                    let seconds = plan.run_seconds(run);
                    let one = soak_run(plan, run, seconds, &out.join(format!("job-{job}")));
                    let rss = crate::process_memory::memory_mib("VmRSS:").unwrap_or(0.0);
                    let mut p = progress.lock().expect("no job panics holding it");
                    p.note(plan, run, job, seconds, rss, one, started);
                }
            });
        }
    });
    let p = progress.into_inner().expect("no job panicked holding it");
    let verdict = p.verdict(args.jobs, started);
    let json = serde_json::to_string_pretty(&verdict).expect("the verdict serialises");
    let path = args.out.join("soak.json");
    if let Err(e) = write_atomically(&path, json.as_bytes()) {
        return fail(format!("{}: {e}", path.display()));
    }
    crate::outln!("{json}");
    if verdict.failed == 0 && verdict.memory_flat {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// What a soak runs: the scene, at which fidelity, how many runs.
struct SoakPlan {
    base: Scene,
    fidelity: Fidelity,
    runs: usize,
    /// Simulated seconds in all (`--hours`).
    total_s: f64,
    /// Seconds per run (`--restart-every`).
    restart_every: f64,
    /// Robots outside and their program, if any.
    outside: Option<OutsidePlan>,
}

impl SoakPlan {
    /// The plan of `args`, or why they are refused.
    fn of(args: &SoakArgs) -> Result<Self, String> {
        let base = Scene::load(&args.scene).map_err(|e| e.to_string())?;
        if !(args.hours.is_finite() && args.hours > 0.0) {
            return Err(format!(
                "--hours {}: give a positive number of simulated hours",
                args.hours
            ));
        }
        omni_scene::duration_in_steps(args.restart_every, base.step)
            .map_err(|why| format!("--restart-every: {why}"))?;
        let total_s = args.hours * 3600.0;
        // Runs of `--restart-every`, the last one cut to what is left of `--hours`.
        let runs = (total_s / args.restart_every - 1e-9).ceil().max(1.0);
        if runs > MAX_RUNS as f64 {
            return Err(format!(
                "--hours {} with --restart-every {} makes {} runs, more than {MAX_RUNS}: restart less often",
                omni_scene::number(args.hours),
                args.restart_every,
                omni_scene::number(runs)
            ));
        }
        if args.jobs == 0 {
            return Err("--jobs 0: give at least 1".into());
        }
        let mut fidelity = args.fidelity.unwrap_or(base.fidelity);
        if let Some(why) = omni_scene::camera_view::cannot_run_at(&base, fidelity) {
            return Err(why);
        }
        if fidelity == Fidelity::Full && base.robots.is_empty() {
            fidelity = Fidelity::Dynamic;
        }
        let outside = args.outside.plan()?;
        if let Some(o) = &outside {
            o.check(&base, fidelity)?;
        }
        Ok(Self {
            base,
            fidelity,
            runs: runs as usize,
            total_s,
            restart_every: args.restart_every,
            outside,
        })
    }

    /// Simulated seconds of run `run` (a whole number of steps; the last run is cut).
    fn run_seconds(&self, run: usize) -> f64 {
        let left = self.total_s - run as f64 * self.restart_every;
        let steps = (left.min(self.restart_every) / self.base.step).round().max(1.0);
        steps * self.base.step
    }
}

impl Progress {
    /// Notes run `run` of job `job` (`seconds` simulated, `rss` MiB resident after it) in
    /// `soak.csv` and, every 20 runs, on stderr.
    #[allow(clippy::too_many_arguments)]
    fn note(
        &mut self,
        plan: &SoakPlan,
        run: usize,
        job: usize,
        seconds: f64,
        rss: f64,
        outcome: Result<RunRows, String>,
        started: Instant,
    ) {
        self.done += 1;
        self.simulated_s += seconds;
        self.rss.push(rss);
        let (outcome, rows) = match outcome {
            Ok(r) => ("ok".to_string(), r),
            Err(e) => {
                self.failed += 1;
                eprintln!("run {run}: {e}");
                self.first_failure.get_or_insert(format!("run {run}: {e}"));
                (e.replace(',', ";"), RunRows::default())
            }
        };
        let line = format!(
            "{run},{job},{},{:.4},{:.3},{rss:.1},{},{},{},{},{outcome}",
            derived_seed(plan.base.seed, run),
            self.simulated_s / 3600.0,
            started.elapsed().as_secs_f64(),
            rows.poses,
            rows.agents,
            rows.tracker,
            rows.contacts
        );
        let _ = writeln!(self.csv, "{line}");
        if self.done.is_multiple_of(20) || self.done == plan.runs {
            eprintln!(
                "{}/{} runs, {:.2} h simulated in {:.0} s, resident {rss:.1} MiB",
                self.done,
                plan.runs,
                self.simulated_s / 3600.0,
                started.elapsed().as_secs_f64()
            );
        }
    }

    /// The verdict: every run's outcome and whether memory stayed flat. Memory is sampled
    /// while the other `jobs` are mid-run, so the highest sample of the first tenth of the
    /// runs (after warm-up) is held against that of the last tenth.
    fn verdict(self, jobs: usize, started: Instant) -> SoakVerdict {
        let window = (self.rss.len() / 10).max(jobs).min(self.rss.len());
        let highest = |s: &[f64]| s.iter().copied().fold(0.0, f64::max);
        let (start_rss, end_rss) = (
            highest(&self.rss[..window]),
            highest(&self.rss[self.rss.len() - window..]),
        );
        SoakVerdict {
            runs: self.done,
            simulated_h: self.simulated_s / 3600.0,
            wall_s: started.elapsed().as_secs_f64(),
            failed: self.failed,
            first_failure: self.first_failure,
            start_rss_mib: start_rss,
            end_rss_mib: end_rss,
            // The kernel updates its high-water mark lazily: a later sample can exceed it.
            peak_rss_mib: crate::process_memory::memory_mib("VmHWM:")
                .unwrap_or(0.0)
                .max(highest(&self.rss)),
            memory_flat: end_rss <= start_rss * 1.1 + 16.0,
        }
    }
}

#[derive(Default)]
struct RunRows {
    poses: usize,
    agents: usize,
    tracker: usize,
    contacts: usize,
}

/// One run of the soak into `dir`, its logs checked.
fn soak_run(plan: &SoakPlan, run: usize, seconds: f64, dir: &Path) -> Result<RunRows, String> {
    let (base, fidelity) = (&plan.base, plan.fidelity);
    let mut scene = base.clone();
    scene.duration = seconds;
    scene.seed = derived_seed(base.seed, run);
    let opts = RunOptions {
        fidelity,
        out_dir: dir.to_path_buf(),
        progress: false,
        plot: false,
        video: None,
        window: false,
        camera_images: false,
    };
    let report = match &plan.outside {
        Some(o) => o.run(&scene, &opts)?,
        None => run_scene(&scene, &opts).map_err(|e| e.to_string())?,
    };
    let check = check_logs(
        dir,
        scene.robots.len(),
        scene.log_every as f64 * scene.step,
        scene.agent_every as f64 * scene.step,
    )?;
    Ok(RunRows {
        poses: check.poses,
        agents: check.agents,
        tracker: check.tracker,
        contacts: report.summary.contacts.map_or(0, |c| c.robot_robot + c.robot_obstacle),
    })
}
