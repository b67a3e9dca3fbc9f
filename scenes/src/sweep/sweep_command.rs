//! `omnitwin sweep`: checks every combination first, then runs what is not done yet on
//! `--jobs` threads; each finished run leaves `runs/<id>/row.json`, so an interrupted or
//! sharded sweep loses nothing and a rerun skips what is done.

use super::sweep_plan::derived_seed;
use super::sweep_row::results_csv;
use super::{PlannedRun, Shard, SweepAxis, SweepPlan, SweepRow};
use crate::lab::outside_controllers::OutsidePlan;
use omni_logs::files::write_atomically;
use omni_runner::run::run_scene;
use omni_runner::runner::{Fidelity, RunOptions};
use omni_scene::Scene;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Arguments of `omnitwin sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// A swept field: `field=v1,v2,...` or `field=lo:hi:count` (repeatable; every
    /// combination runs; fields as `omnitwin run --set` takes them).
    #[arg(long = "set", value_name = "FIELD=VALUES")]
    pub set: Vec<String>,
    /// Runs per combination, each with its own seed derived from the scene's.
    #[arg(long, default_value_t = 1)]
    pub runs: usize,
    /// Runs at a time (threads) [default: `SLURM_CPUS_PER_TASK` inside a Slurm job, else 2].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only slice i of N (`i/N`, from 1): every N-th run, for array jobs; `slurm`
    /// takes it from a Slurm array job's environment, as does no `--shard` inside one.
    #[arg(long)]
    pub shard: Option<String>,
    /// Fidelity [default: the scene's].
    #[arg(long, value_parser = crate::fidelity_arg::fidelity_parser())]
    pub fidelity: Option<omni_scene::Fidelity>,
    /// Simulated seconds per run [default: the scene's].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Output folder: `sweep.json`, `results.csv`, `sweep.png`, `runs/<id>/`.
    #[arg(long)]
    pub out: PathBuf,
    /// Robots whose controllers are programs outside: each run in lockstep, its own
    /// programs on ports of its own.
    #[command(flatten)]
    pub outside: crate::lab::outside_controllers::OutsideArgs,
}

fn fail(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}

/// The plan `args` ask for, and the shard of it this process runs; an error says which
/// argument is wrong and how.
fn plan_from(args: &SweepArgs) -> Result<(SweepPlan, Option<Shard>, usize), String> {
    let axes = args
        .set
        .iter()
        .map(|a| SweepAxis::parse(a))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let env = |name: &str| std::env::var(name).ok();
    let jobs = match args.jobs {
        Some(j) => j,
        None => super::slurm_array::jobs_from(env)?.unwrap_or(2),
    };
    if args.runs == 0 || jobs == 0 {
        return Err("--runs and --jobs must be at least 1".into());
    }
    let total = axes
        .iter()
        .try_fold(args.runs, |n, a: &SweepAxis| n.checked_mul(a.values.len()))
        .filter(|&n| n <= MAX_RUNS);
    if total.is_none() {
        let sizes: String = axes.iter().map(|a| format!("{} values x ", a.values.len())).collect();
        return Err(format!(
            "{sizes}{} runs is more than {MAX_RUNS} runs: sweep fewer values or fewer --runs, or split the sweep",
            args.runs
        ));
    }
    let mut fields_seen = std::collections::BTreeSet::new();
    if let Some(a) = axes.iter().find(|a| !fields_seen.insert(a.field.as_str())) {
        return Err(format!(
            "--set {}: the field is swept twice; give all its values in one --set",
            a.field
        ));
    }
    let shard = match args.shard.as_deref() {
        Some("slurm") => Some(super::slurm_array::shard_from(env)?.ok_or(
            "--shard slurm: SLURM_ARRAY_TASK_ID is not set, so this is not a Slurm array job: submit it with sbatch --array, or give --shard i/N",
        )?),
        Some(s) => Some(Shard::parse(s)?),
        None => super::slurm_array::shard_from(env)?,
    };
    let plan = SweepPlan {
        scene: args.scene.clone(),
        axes,
        runs: args.runs,
        fidelity: args.fidelity.map(|f| f.name().to_string()),
        duration: args.duration,
        outside: args.outside.plan()?,
    };
    Ok((plan, shard, jobs))
}

/// Every combination of values loaded and checked before any runs: a bad value fails now,
/// not in an hour. The scene and fidelity of each point.
fn checked_points(
    plan: &SweepPlan,
    all: &[PlannedRun],
    fidelity: Option<Fidelity>,
) -> Result<BTreeMap<usize, (Scene, Fidelity)>, String> {
    let mut scenes = BTreeMap::new();
    for r in all.iter().filter(|r| r.repeat == 0) {
        let mut scene = Scene::load_with(&plan.scene, &r.overrides).map_err(|e| e.to_string())?;
        if let Some(d) = plan.duration {
            scene.set_duration(d).map_err(|why| format!("--duration: {why}"))?;
        }
        let fidelity = fidelity.unwrap_or(scene.fidelity);
        if let Some(why) = omni_scene::camera_view::cannot_run_at(&scene, fidelity) {
            return Err(format!("{}: {why}", r.id));
        }
        if let Some(outside) = &plan.outside {
            outside
                .check(&scene, fidelity)
                .map_err(|why| format!("{}: {why}", r.id))?;
        }
        scenes.insert(r.point, (scene, fidelity));
    }
    Ok(scenes)
}

/// Runs the sweep; exit 0, 1 when some runs failed, 2 for bad arguments.
pub fn sweep_main(args: SweepArgs) -> ExitCode {
    let (plan, shard, jobs) = match plan_from(&args) {
        Ok(p) => p,
        Err(e) => return fail(e),
    };
    let all = plan.all_runs();
    let scenes = match checked_points(&plan, &all, args.fidelity) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    let manifest = serde_json::to_string_pretty(&plan).expect("plan serialises");
    if let Err(e) = std::fs::create_dir_all(args.out.join("runs")) {
        return fail(format_args!("{}: cannot create: {e}", args.out.display()));
    }
    if let Err(e) = claim_folder(&args.out, &manifest) {
        return fail(e);
    }
    let mine: Vec<&PlannedRun> = all.iter().filter(|r| shard.is_none_or(|s| s.owns(r.index))).collect();
    let (failed_before, todo) = runs_to_do(&args.out, &mine);
    crate::outln!(
        "{} combinations x {} runs = {} runs{}; {} done already, {} to run on {} jobs",
        plan.points(),
        plan.runs,
        all.len(),
        shard.map_or(String::new(), |s| format!(
            " (shard {}/{}: {})",
            s.index,
            s.count,
            mine.len()
        )),
        mine.len() - todo.len(),
        todo.len(),
        jobs
    );
    let fields: Vec<String> = plan.axes.iter().map(|a| a.field.clone()).collect();
    let bar = indicatif::ProgressBar::new(todo.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} runs ({elapsed}, ~{eta} left)")
            .expect("static template")
            .progress_chars("=> "),
    );
    let next = AtomicUsize::new(0);
    let ran = AtomicUsize::new(0);
    // This process's rows go to its own file in `shards/` (at most every CSV_EVERY, and at
    // the end), never rereading the others' rows while it runs: on a network file system
    // a thousand-run sweep would otherwise read every row.json every few seconds.
    let own = ShardResults::new(&args.out);
    let mine_done: Mutex<(Vec<SweepRow>, Instant)> = Mutex::new((Vec::new(), Instant::now()));
    let started = Instant::now();
    let worker = || {
        while let Some(run) = todo.get(next.fetch_add(1, Ordering::Relaxed)) {
            match claim_and_run(&args.out, run, (&scenes, plan.outside.as_ref()), &failed_before) {
                Ok(Some(row)) => {
                    ran.fetch_add(1, Ordering::Relaxed);
                    let mut done = mine_done.lock().unwrap_or_else(|p| p.into_inner());
                    done.0.push(row);
                    if done.1.elapsed() >= CSV_EVERY {
                        own.write(&done.0);
                        done.1 = Instant::now();
                    }
                }
                Ok(None) => {}
                Err(e) => bar.println(format!("error: {e}")),
            }
            bar.inc(1);
        }
    };
    std::thread::scope(|s| {
        for _ in 0..jobs.min(todo.len().max(1)) {
            s.spawn(worker);
        }
    });
    bar.finish_and_clear();
    let minutes = started.elapsed().as_secs_f64() / 60.0;
    own.write(&mine_done.lock().unwrap_or_else(|p| p.into_inner()).0);
    let rows = write_results(&args.out, &fields, &all);
    let plot = args.out.join("sweep.png");
    if let Err(e) = super::sweep_plot::draw(&plot, fields.first().map(String::as_str), &rows) {
        eprintln!("warning: {e}");
    }
    let ran = ran.load(Ordering::Relaxed);
    report(&rows, all.len(), ran, todo.len(), minutes, &args.out);
    if rows.iter().any(|r| r.outcome == "failed") {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

/// Which of `mine` are to run: those without a row, and those whose row says `failed`
/// (a rerun retries failures). The failed ones at the start are noted, so that a run
/// another process has just tried and failed is not tried again by this one.
fn runs_to_do<'a>(out: &Path, mine: &[&'a PlannedRun]) -> (std::collections::BTreeSet<&'a str>, Vec<&'a PlannedRun>) {
    let failed_before: std::collections::BTreeSet<&str> = mine
        .iter()
        .filter(|r| matches!(read_row(out, r), Some(row) if row.outcome == "failed"))
        .map(|r| r.id.as_str())
        .collect();
    let todo = mine
        .iter()
        .copied()
        .filter(|r| failed_before.contains(r.id.as_str()) || !row_path(out, r).exists())
        .collect();
    (failed_before, todo)
}

/// The closing line: rows by outcome, runs done by this process and their rate.
fn report(rows: &[SweepRow], planned: usize, ran: usize, todo: usize, minutes: f64, out: &Path) {
    let mut outcomes: BTreeMap<&str, usize> = BTreeMap::new();
    for r in rows {
        *outcomes.entry(r.outcome.as_str()).or_default() += 1;
    }
    let counts: Vec<String> = outcomes.iter().map(|(k, v)| format!("{v} {k}")).collect();
    crate::outln!(
        "{} of {} runs in results.csv ({}); ran {} in {:.2} min ({:.1} runs/min){}; wrote {}",
        rows.len(),
        planned,
        counts.join(", "),
        ran,
        minutes,
        if minutes > 0.0 { ran as f64 / minutes } else { 0.0 },
        if ran < todo {
            format!(", {} run or done by another process", todo - ran)
        } else {
            String::new()
        },
        out.display()
    );
}

/// The most runs one sweep may plan (all shards together).
pub const MAX_RUNS: usize = 100_000;

/// How often a running sweep refreshes `results.csv`; it is always written at the end.
const CSV_EVERY: std::time::Duration = std::time::Duration::from_secs(2);

/// Runs `run` if this process can claim it and nobody has done it meanwhile; its row
/// when it ran here. The claim is a lock on the run's own file: another process (another
/// shard, a second sweep into this folder) holding it runs it, and the lock goes when its
/// process ends, however it ends, so a killed sweep's runs are free for a rerun. A `failed`
/// row is run again only if it was there when this process started.
fn claim_and_run(
    out: &Path,
    run: &PlannedRun,
    (scenes, outside): (&BTreeMap<usize, (Scene, Fidelity)>, Option<&OutsidePlan>),
    failed_before: &std::collections::BTreeSet<&str>,
) -> Result<Option<SweepRow>, String> {
    let Some(_claim) = RunClaim::take(out, run)? else {
        return Ok(None);
    };
    if read_row(out, run).is_some_and(|row| row.outcome != "failed" || !failed_before.contains(run.id.as_str())) {
        return Ok(None);
    }
    let (base, fidelity) = &scenes[&run.point];
    let mut scene = base.clone();
    scene.seed = derived_seed(base.seed, run.repeat);
    let opts = RunOptions {
        fidelity: *fidelity,
        out_dir: out.join("runs").join(&run.id),
        progress: false,
        plot: false,
        video: None,
        window: false,
        camera_images: false,
    };
    let report = match outside {
        Some(o) => o.run(&scene, &opts),
        None => run_scene(&scene, &opts).map_err(|e| e.to_string()),
    };
    let row = match report {
        Ok(report) => SweepRow::from_summary(run, &report.summary),
        Err(e) => SweepRow::failed(run, scene.seed, e),
    };
    let json = serde_json::to_string_pretty(&row).expect("row serialises");
    let path = row_path(out, run);
    write_atomically(&path, json.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Some(row))
}

fn row_path(out: &Path, run: &PlannedRun) -> PathBuf {
    out.join("runs").join(&run.id).join("row.json")
}

fn read_row(out: &Path, run: &PlannedRun) -> Option<SweepRow> {
    let text = omni_logs::files::read_capped(&row_path(out, run), 1 << 20).ok()?;
    serde_json::from_str(&text).ok()
}

/// Makes `out` this sweep's folder: `sweep.json` is created once, atomically, by whichever
/// process comes first; every other process checks it holds the same plan.
fn claim_folder(out: &Path, manifest: &str) -> Result<(), String> {
    let path = out.join("sweep.json");
    omni_logs::files::create_atomically(&path, manifest.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
    let old = omni_logs::files::read_capped(&path, 64 << 20).map_err(|e| format!("{}: {e}", path.display()))?;
    if old != manifest {
        return Err(format!(
            "{} holds another sweep (its sweep.json differs): use another --out, or delete the folder to start again",
            out.display()
        ));
    }
    Ok(())
}

/// This process's claim on one run: an exclusive lock on `runs/<id>/claim.lock`, released
/// when dropped or when the process ends (a `SIGKILL` included).
struct RunClaim {
    /// Held, not read: the lock lives as long as the open file.
    _lock: std::fs::File,
}

impl RunClaim {
    /// The claim, or `None` when another process holds it.
    fn take(out: &Path, run: &PlannedRun) -> Result<Option<Self>, String> {
        let dir = out.join("runs").join(&run.id);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let path = dir.join("claim.lock");
        let file = omni_logs::files::lock_file(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        match file.try_lock() {
            Ok(()) => {
                // Whoever held the run before died in it (any host: a live holder would
                // still have the lock): its temporary files are garbage now.
                for e in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
                    if e.file_name().to_string_lossy().ends_with(".partial") {
                        let _ = std::fs::remove_file(e.path());
                    }
                }
                Ok(Some(Self { _lock: file }))
            }
            Err(std::fs::TryLockError::WouldBlock) => Ok(None),
            Err(std::fs::TryLockError::Error(e)) => Err(format!("{}: cannot lock: {e}", path.display())),
        }
    }
}

/// Rewrites `results.csv` from every finished run's row (any shard's), in run order: the
/// rows of every process's file in `shards/` (a handful of files, however many runs), and
/// `runs/<id>/row.json` only for planned runs those lack (a process killed between a row
/// and its shard file). Under a lock on `results.lock`, so that of several processes
/// finishing together the last to write has every row the others wrote.
fn write_results(out: &Path, fields: &[String], all: &[PlannedRun]) -> Vec<SweepRow> {
    let lock_path = out.join("results.lock");
    let lock = omni_logs::files::lock_file(&lock_path).and_then(|f| f.lock().map(|()| f));
    if let Err(e) = &lock {
        eprintln!(
            "warning: {}: {e}; results.csv written without the lock",
            lock_path.display()
        );
    }
    let mut by_id: BTreeMap<String, SweepRow> = BTreeMap::new();
    for row in ShardResults::read_all(out) {
        // A run retried after a failure has both rows: the one that did not fail counts.
        let keep = by_id.get(&row.run).is_none_or(|old| old.outcome == "failed");
        if keep {
            by_id.insert(row.run.clone(), row);
        }
    }
    let rows: Vec<SweepRow> = all
        .iter()
        .filter_map(|r| by_id.remove(&r.id).or_else(|| read_row(out, r)))
        .collect();
    let path = out.join("results.csv");
    if let Err(e) = write_atomically(&path, results_csv(fields, &rows).as_bytes()) {
        eprintln!("error: {}: {e}", path.display());
    }
    drop(lock);
    rows
}

/// One process's rows, in `shards/<host>-<pid>-<start>.json`: written whole and
/// atomically by that process alone, read by whichever process merges `results.csv`.
struct ShardResults {
    path: PathBuf,
}

impl ShardResults {
    /// This process's file in `out`.
    fn new(out: &Path) -> Self {
        let start = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let name = format!("{}-{}-{start}.json", omni_logs::files::host_name(), std::process::id());
        Self {
            path: out.join("shards").join(name),
        }
    }

    /// Replaces the file with `rows` (nothing when there are none).
    fn write(&self, rows: &[SweepRow]) {
        if rows.is_empty() {
            return;
        }
        let json = serde_json::to_string(rows).expect("rows serialise");
        let written = self
            .path
            .parent()
            .map_or(Ok(()), std::fs::create_dir_all)
            .and_then(|()| write_atomically(&self.path, json.as_bytes()));
        if let Err(e) = written {
            // results.csv then falls back to the runs' own row.json.
            eprintln!("warning: {}: {e}", self.path.display());
        }
    }

    /// Every process's rows in `out` (unreadable files said and skipped).
    fn read_all(out: &Path) -> Vec<SweepRow> {
        let dir = out.join("shards");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        files.sort();
        let mut rows = Vec::new();
        for f in files {
            match omni_logs::files::read_capped(&f, 1 << 30)
                .map_err(|e| e.to_string())
                .and_then(|t| serde_json::from_str::<Vec<SweepRow>>(&t).map_err(|e| e.to_string()))
            {
                Ok(r) => rows.extend(r),
                Err(e) => eprintln!("warning: {}: {e}; its runs' row.json are read instead", f.display()),
            }
        }
        rows
    }
}
