//! `omnitwin sweep`: checks every combination first, then runs what is not done yet on
//! `--jobs` threads; each finished run leaves `runs/<id>/row.json`, so an interrupted or
//! sharded sweep loses nothing and a rerun skips what is done.

use super::sweep_plan::derived_seed;
use super::sweep_row::results_csv;
use super::{PlannedRun, Shard, SweepAxis, SweepPlan, SweepRow};
use crate::runner::{Fidelity, RunOptions, run_scene, write_atomically};
use crate::scene::Scene;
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
    /// Runs at a time (threads).
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Run only slice i of N (`i/N`, from 1): every N-th run, for array jobs.
    #[arg(long)]
    pub shard: Option<String>,
    /// Fidelity [default: the scene's].
    #[arg(long, value_enum)]
    pub fidelity: Option<crate::cli::Fidelity>,
    /// Simulated seconds per run [default: the scene's].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Output folder: `sweep.json`, `results.csv`, `sweep.png`, `runs/<id>/`.
    #[arg(long)]
    pub out: PathBuf,
}

fn fail(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}

/// Runs the sweep; exit 0, 1 when some runs failed, 2 for bad arguments.
pub fn sweep_main(args: SweepArgs) -> ExitCode {
    let axes = match args
        .set
        .iter()
        .map(|a| SweepAxis::parse(a))
        .collect::<Result<Vec<_>, _>>()
    {
        Ok(a) => a,
        Err(e) => return fail(e),
    };
    if args.runs == 0 || args.jobs == 0 {
        return fail("--runs and --jobs must be at least 1");
    }
    if let Some(d) = args.duration
        && !(d.is_finite() && d > 0.0)
    {
        return fail(format_args!("--duration must be a positive number of seconds, got {d}"));
    }
    let shard = match args.shard.as_deref().map(Shard::parse).transpose() {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    let plan = SweepPlan {
        scene: args.scene.clone(),
        axes,
        runs: args.runs,
        fidelity: args.fidelity.map(|f| Fidelity::from(f).name().to_string()),
        duration: args.duration,
    };
    let all = plan.all_runs();
    // Check every combination before running any: a bad value fails now, not in an hour.
    let mut scenes: BTreeMap<usize, (Scene, Fidelity)> = BTreeMap::new();
    for r in all.iter().filter(|r| r.repeat == 0) {
        let mut scene = match Scene::load_with(&plan.scene, &r.overrides) {
            Ok(s) => s,
            Err(e) => return fail(e),
        };
        if let Some(d) = plan.duration {
            scene.duration = d;
        }
        let fidelity = args.fidelity.map_or(scene.fidelity, Into::into);
        if fidelity == Fidelity::Full
            && let Some(why) = crate::camera::view::out_of_view(&scene)
        {
            return fail(format_args!("{}: {why}; sweep it at --fidelity dynamic", r.id));
        }
        scenes.insert(r.point, (scene, fidelity));
    }
    let manifest = serde_json::to_string_pretty(&plan).expect("plan serialises");
    if let Err(e) = std::fs::create_dir_all(args.out.join("runs")) {
        return fail(format_args!("{}: cannot create: {e}", args.out.display()));
    }
    let manifest_path = args.out.join("sweep.json");
    match std::fs::read_to_string(&manifest_path) {
        Ok(old) if old != manifest => {
            return fail(format_args!(
                "{} holds another sweep (its sweep.json differs): use another --out, or delete the folder to start again",
                args.out.display()
            ));
        }
        Ok(_) => {}
        Err(_) => {
            if let Err(e) = write_atomically(&manifest_path, manifest.as_bytes()) {
                return fail(format_args!("{}: {e}", manifest_path.display()));
            }
        }
    }
    let mine: Vec<&PlannedRun> = all.iter().filter(|r| shard.is_none_or(|s| s.owns(r.index))).collect();
    let todo: Vec<&PlannedRun> = mine
        .iter()
        .copied()
        .filter(|r| !row_path(&args.out, r).exists())
        .collect();
    println!(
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
        args.jobs
    );
    let fields: Vec<String> = plan.axes.iter().map(|a| a.field.clone()).collect();
    let bar = indicatif::ProgressBar::new(todo.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} runs ({elapsed}, ~{eta} left)")
            .expect("static template")
            .progress_chars("=> "),
    );
    let next = AtomicUsize::new(0);
    // results.csv is rebuilt from every row.json; at most every CSV_EVERY, so that a large
    // sweep does not reread all its rows after each run (the rows are what counts).
    let csv_written = Mutex::new(Instant::now());
    let started = Instant::now();
    let worker = || {
        while let Some(run) = todo.get(next.fetch_add(1, Ordering::Relaxed)) {
            let (base, fidelity) = &scenes[&run.point];
            let mut scene = base.clone();
            scene.seed = derived_seed(base.seed, run.repeat);
            let opts = RunOptions {
                fidelity: *fidelity,
                out_dir: args.out.join("runs").join(&run.id),
                progress: false,
                plot: false,
                video: None,
                window: false,
            };
            let row = match run_scene(&scene, &opts) {
                Ok(report) => SweepRow::from_summary(run, &report.summary),
                Err(e) => SweepRow::failed(run, scene.seed, e.to_string()),
            };
            let json = serde_json::to_string_pretty(&row).expect("row serialises");
            if let Err(e) = write_atomically(&row_path(&args.out, run), json.as_bytes()) {
                bar.println(format!("error: {}: {e}", row_path(&args.out, run).display()));
            }
            let mut last = csv_written.lock().unwrap_or_else(|p| p.into_inner());
            if last.elapsed() >= CSV_EVERY {
                write_results(&args.out, &fields, &all);
                *last = Instant::now();
            }
            drop(last);
            bar.inc(1);
        }
    };
    std::thread::scope(|s| {
        for _ in 0..args.jobs.min(todo.len().max(1)) {
            s.spawn(worker);
        }
    });
    bar.finish_and_clear();
    let minutes = started.elapsed().as_secs_f64() / 60.0;
    let rows = write_results(&args.out, &fields, &all);
    let plot = args.out.join("sweep.png");
    if let Err(e) = super::sweep_plot::draw(&plot, fields.first().map(String::as_str), &rows) {
        eprintln!("warning: {e}");
    }
    let mut outcomes: BTreeMap<&str, usize> = BTreeMap::new();
    for r in &rows {
        *outcomes.entry(r.outcome.as_str()).or_default() += 1;
    }
    let counts: Vec<String> = outcomes.iter().map(|(k, v)| format!("{v} {k}")).collect();
    println!(
        "{} of {} runs in results.csv ({}); ran {} in {:.2} min ({:.1} runs/min); wrote {}",
        rows.len(),
        all.len(),
        counts.join(", "),
        todo.len(),
        minutes,
        if minutes > 0.0 {
            todo.len() as f64 / minutes
        } else {
            0.0
        },
        args.out.display()
    );
    if rows.iter().any(|r| r.outcome == "failed") {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

/// How often a running sweep refreshes `results.csv`; it is always written at the end.
const CSV_EVERY: std::time::Duration = std::time::Duration::from_secs(2);

fn row_path(out: &Path, run: &PlannedRun) -> PathBuf {
    out.join("runs").join(&run.id).join("row.json")
}

/// Rewrites `results.csv` from every finished run's row (any shard's), in run order.
fn write_results(out: &Path, fields: &[String], all: &[PlannedRun]) -> Vec<SweepRow> {
    let rows: Vec<SweepRow> = all
        .iter()
        .filter_map(|r| {
            let text = std::fs::read_to_string(row_path(out, r)).ok()?;
            serde_json::from_str(&text).ok()
        })
        .collect();
    let path = out.join("results.csv");
    // A name of this process's own, so that shards sharing the folder do not clobber a
    // half-written file; the rename is atomic.
    let partial = out.join(format!("results.csv.{}.partial", std::process::id()));
    let written = std::fs::write(&partial, results_csv(fields, &rows)).and_then(|_| std::fs::rename(&partial, &path));
    if let Err(e) = written {
        eprintln!("error: {}: {e}", path.display());
    }
    rows
}
