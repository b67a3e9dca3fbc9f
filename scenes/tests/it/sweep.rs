//! `omnitwin sweep` end to end: the grid, resuming, shards, an interrupted sweep and bad
//! arguments; and `omnitwin run --set`.

use crate::binary::omnitwin;
use std::path::Path;
use std::process::{Command, Output};

const SCENE: &str = "scenes/thesis/5.3-two-agent-collision.toml";

fn sweep(out: &Path, extra: &[&str]) -> Output {
    sweep_command(out, extra).output().unwrap()
}

/// The small sweep's command line (3 points x 2 runs of 3 s).
fn sweep_command(out: &Path, extra: &[&str]) -> Command {
    let mut c = omnitwin();
    c.args([
        "sweep",
        SCENE,
        "--set",
        "controller.collision.distance=0.3:0.5:3",
        "--runs",
        "2",
    ])
    .args(["--duration", "3", "--out"])
    .arg(out)
    .args(extra);
    c
}

/// The results without the wall-clock column (real-time factor), which differs run to run.
fn results(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let rtf = header.iter().position(|h| *h == "real_time_factor").unwrap();
    text.lines()
        .map(|l| {
            let mut c: Vec<&str> = l.split(',').collect();
            c.remove(rtf);
            c.join(",")
        })
        .collect()
}

#[test]
fn sweep_writes_one_row_per_run_and_a_rerun_skips_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = sweep(dir.path(), &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("3 combinations x 2 runs = 6 runs; 0 done already, 6 to run"),
        "{text}"
    );
    let rows = results(dir.path());
    assert_eq!(rows.len(), 7, "{rows:?}");
    assert!(rows[0].starts_with("run,point,repeat,seed,controller.collision.distance,outcome,min_robot_distance_m"));
    // The swept value is in its column, and a larger d_c keeps the robots further apart.
    let col = |r: &str, k: usize| r.split(',').nth(k).unwrap().to_string();
    assert_eq!(col(&rows[1], 4), "0.3");
    assert_eq!(col(&rows[6], 4), "0.5");
    let dist = |r: &str| col(r, 6).parse::<f64>().unwrap();
    assert!(dist(&rows[5]) > dist(&rows[1]) + 0.1, "{rows:?}");
    // Two repeats: two seeds, the same at every point.
    assert_ne!(col(&rows[1], 3), col(&rows[2], 3));
    assert_eq!(col(&rows[1], 3), col(&rows[3], 3));
    assert!(dir.path().join("sweep.png").metadata().unwrap().len() > 0);
    assert!(dir.path().join("runs/p0-r0/poses.csv").exists());

    let again = sweep(dir.path(), &[]);
    assert!(again.status.success());
    let text = String::from_utf8_lossy(&again.stdout);
    assert!(text.contains("6 done already, 0 to run"), "{text}");
    assert_eq!(results(dir.path()), rows);
}

#[test]
fn shards_together_give_the_whole_sweep() {
    let (whole, parts) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    assert!(sweep(whole.path(), &["--jobs", "1"]).status.success());
    for shard in ["1/2", "2/2"] {
        let out = sweep(parts.path(), &["--shard", shard]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("(shard {shard}: 3)")));
    }
    assert_eq!(results(parts.path()), results(whole.path()));
}

/// [`sweep`] as task `id` of a Slurm array `min-max:step` would run it, with `cpus` CPUs.
fn slurm_task(out: &Path, id: usize, (min, max, step): (usize, usize, usize), cpus: &str, extra: &[&str]) -> Output {
    sweep_command(out, extra)
        .env("SLURM_ARRAY_TASK_ID", id.to_string())
        .env("SLURM_ARRAY_TASK_MIN", min.to_string())
        .env("SLURM_ARRAY_TASK_MAX", max.to_string())
        .env("SLURM_ARRAY_TASK_STEP", step.to_string())
        .env("SLURM_ARRAY_TASK_COUNT", ((max - min) / step + 1).to_string())
        .env("SLURM_CPUS_PER_TASK", cpus)
        .output()
        .unwrap()
}

#[test]
fn slurm_array_tasks_shard_the_sweep_from_their_environment() {
    let (whole, parts) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    assert!(sweep(whole.path(), &["--jobs", "1"]).status.success());
    // An array 0-4:2 (tasks 0, 2, 4), one with `--shard slurm`, the others with no --shard.
    for (id, extra) in [(0, &["--shard", "slurm"][..]), (2, &[]), (4, &[])] {
        let out = slurm_task(parts.path(), id, (0, 4, 2), "1", extra);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.contains(&format!("(shard {}/3: 2)", id / 2 + 1)) && stdout.contains("to run on 1 jobs"),
            "{stdout}"
        );
    }
    assert_eq!(results(parts.path()), results(whole.path()));
    // Variables that make no shard, and --shard slurm outside an array: exit 2, saying why.
    let other = tempfile::tempdir().unwrap();
    let out = slurm_task(other.path(), 3, (0, 4, 2), "1", &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not a task of the array 0-4:2"));
    let out = slurm_task(other.path(), 0, (0, 4, 2), "none", &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("SLURM_CPUS_PER_TASK=`none`"));
    let out = sweep(other.path(), &["--shard", "slurm"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a Slurm array job"));
}

/// How many runs a sweep's closing line says it ran itself.
fn ran(out: &Output) -> usize {
    let text = String::from_utf8_lossy(&out.stdout);
    let after = text
        .split("; ran ")
        .nth(1)
        .unwrap_or_else(|| panic!("no closing line: {text}"));
    after.split(' ').next().unwrap().parse().unwrap()
}

#[test]
fn two_shards_and_two_whole_sweeps_sharing_a_folder_run_every_run_exactly_once() {
    let (alone, shared) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    // Dynamic runs of 10 s, long enough (tens of ms each) for the four processes to meet.
    let args = [
        "sweep",
        SCENE,
        "--set",
        "controller.collision.distance=0.3:0.5:3",
        "--runs",
        "4",
        "--duration",
        "10",
        "--fidelity",
        "dynamic",
        "--jobs",
        "1",
        "--out",
    ];
    let out = omnitwin().args(args).arg(alone.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Started together: two shards (the cluster use) and two unsharded sweeps, all into
    // one folder, one job each.
    let started: Vec<std::process::Child> = [&["--shard", "1/2"][..], &["--shard", "2/2"], &[], &[]]
        .iter()
        .map(|extra| {
            let mut c = omnitwin();
            c.args(args)
                .arg(shared.path())
                .args(*extra)
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped());
            c.spawn().unwrap()
        })
        .collect();
    let outs: Vec<Output> = started.into_iter().map(|c| c.wait_with_output().unwrap()).collect();
    for o in &outs {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let ran: Vec<usize> = outs.iter().map(ran).collect();
    println!("runs each process ran: {ran:?}");
    assert_eq!(
        ran.iter().sum::<usize>(),
        12,
        "each of the 12 runs ran once in all: {ran:?}"
    );
    let rows = results(shared.path());
    assert_eq!(rows, results(alone.path()), "the same rows as the sweep run alone");
    assert!(rows.iter().all(|r| !r.contains("failed")), "{rows:?}");
    let leftovers: Vec<_> = walk(shared.path())
        .into_iter()
        .filter(|p| p.ends_with(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

fn walk(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p.display().to_string());
        }
    }
    out
}

#[test]
fn a_failed_run_is_retried_by_a_rerun() {
    let dir = tempfile::tempdir().unwrap();
    assert!(sweep(dir.path(), &["--jobs", "1"]).status.success());
    // Mark one run failed, as a crash of its process would have left it.
    let row_path = dir.path().join("runs/p1-r0/row.json");
    let row = std::fs::read_to_string(&row_path).unwrap();
    let mut failed: serde_json::Value = serde_json::from_str(&row).unwrap();
    failed["outcome"] = "failed".into();
    std::fs::write(&row_path, failed.to_string()).unwrap();
    let out = sweep(dir.path(), &["--jobs", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(ran(&out), 1, "{}", String::from_utf8_lossy(&out.stdout));
    let without_clock = |text: &str| {
        let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
        v["real_time_factor"] = serde_json::Value::Null;
        v
    };
    assert_eq!(
        without_clock(&std::fs::read_to_string(&row_path).unwrap()),
        without_clock(&row)
    );
}

#[test]
fn an_interrupted_sweep_keeps_its_finished_runs_and_a_rerun_completes_it() {
    let dir = tempfile::tempdir().unwrap();
    let long_sweep = |jobs: &str| {
        let mut c = omnitwin();
        c.args(["sweep", SCENE, "--set", "controller.collision.distance=0.3:0.5:40"])
            .args(["--jobs", jobs, "--duration", "20", "--fidelity", "dynamic", "--out"])
            .arg(dir.path());
        c
    };
    let mut child = long_sweep("1")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let first = dir.path().join("runs/p00-r0/row.json");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while !first.exists() && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = std::fs::read(&first).expect("the first run finished before the kill");
    let done_before = (0..40)
        .filter(|k| dir.path().join(format!("runs/p{k:02}-r0/row.json")).exists())
        .count();
    assert!((1..40).contains(&done_before), "killed after {done_before} runs");

    let out = long_sweep("2").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!("{done_before} done already, {} to run", 40 - done_before)),
        "{text}"
    );
    assert_eq!(std::fs::read(&first).unwrap(), kept, "a finished run is not redone");
    assert_eq!(results(dir.path()).len(), 41);
}

#[test]
fn bad_sweeps_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    for (args, says) in [
        (
            &["--set", "controller.collision.distance=0.3,-1"][..],
            "field `controller.collision.distance`: must be greater than 0",
        ),
        (
            &["--set", "controller.colision.distance=0.3"],
            "unknown field `colision`",
        ),
        (&["--set", "network.loss=0:1:0"], "count must be 1 to"),
        (&["--shard", "3/2"], "expected i/N with 1 <= i <= N"),
        (&["--runs", "0"], "--runs and --jobs must be at least 1"),
        (
            &["--set", "network.loss=0:0.1:1000", "--set", "network.delay=0:0.1:1000"],
            "1000 values x 1000 values x 1 runs is more than 100000 runs",
        ),
        (&["--runs", "1000000"], "1000000 runs is more than 100000 runs"),
        (
            &["--set", "network.loss=0,0.1", "--set", "network.loss=0.2"],
            "the field is swept twice",
        ),
    ] {
        let out = omnitwin()
            .args(["sweep", SCENE, "--duration", "1", "--out"])
            .arg(dir.path().join("bad"))
            .args(args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!dir.path().join("bad").exists(), "{args:?} ran something");
    }
    // A folder that holds another sweep is not mixed into.
    assert!(sweep(dir.path(), &[]).status.success());
    let other = omnitwin()
        .args([
            "sweep",
            SCENE,
            "--set",
            "controller.collision.distance=0.3,0.4",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(other.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&other.stderr).contains("holds another sweep"));
}

#[test]
fn run_set_changes_a_field_and_names_a_bad_one() {
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        omnitwin()
            .args(["run", SCENE, "--duration", "2", "--no-plot", "-q", "--out"])
            .arg(dir.path())
            .args(extra)
            .output()
            .unwrap()
    };
    let out = run(&["--set", "seed=42"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = std::fs::read_to_string(dir.path().join("summary.json")).unwrap();
    assert!(summary.contains("\"seed\": 42"), "{summary}");
    // --fault adds a `[[faults]]` entry, logged when it starts and ends.
    let faulted = run(&[
        "--fidelity",
        "dynamic",
        "--fault",
        r#"{kind = "servo-dead", robot = 2, start = 0.5}"#,
    ]);
    assert!(faulted.status.success(), "{}", String::from_utf8_lossy(&faulted.stderr));
    let log = std::fs::read_to_string(dir.path().join("faults.csv")).unwrap();
    assert_eq!(
        log,
        "t,event,fault,index,detail\n0.5,start,servo-dead,1,robot 2\n2,end,servo-dead,1,robot 2\n"
    );
    for (args, says) in [
        (
            ["--set", "robots.3.start=[0.0,0.0]"],
            "--set robots.3.start: `robots.3` element 3 does not exist: this array has 2",
        ),
        (["--fault", "camera-blackout"], "is not a fault: write an inline table"),
        (
            ["--fault", r#"{kind = "servo-dead", robot = 5}"#],
            // Quoted as given (it was once reported as `with --set faults+=...`).
            "with --fault '{ kind = \"servo-dead\", robot = 5 }': field `faults[1].robot`: robot 5 does not exist",
        ),
    ] {
        let bad = run(&args);
        assert_eq!(bad.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&bad.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn results_come_from_the_shard_files_and_fall_back_to_each_run_s_row() {
    let dir = tempfile::tempdir().unwrap();
    assert!(sweep(dir.path(), &["--jobs", "2"]).status.success());
    let whole = results(dir.path());
    let shards: Vec<_> = std::fs::read_dir(dir.path().join("shards"))
        .unwrap()
        .flatten()
        .collect();
    assert_eq!(shards.len(), 1, "one file for the one process");
    // A row.json the merge does not need: results.csv is built from the shard file.
    let runs: Vec<_> = std::fs::read_dir(dir.path().join("runs")).unwrap().flatten().collect();
    let spoiled = runs[0].path().join("row.json");
    std::fs::write(&spoiled, "not a row").unwrap();
    assert!(sweep(dir.path(), &[]).status.success());
    assert_eq!(results(dir.path()), whole);
    // No shard files (a process killed between its rows and its file): the rows are read.
    std::fs::remove_dir_all(dir.path().join("shards")).unwrap();
    std::fs::remove_file(&spoiled).unwrap();
    let out = sweep(dir.path(), &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        results(dir.path()),
        whole,
        "the removed row's run ran again, the rest read from their rows"
    );
}

/// A sweep killed part-way and resumed gives the `results.csv` an uninterrupted sweep
/// gives (less its wall-clock column), with several runs per point and two jobs at a time
/// in both: which runs were finished, and in what order they finished, leaves no trace.
#[test]
fn a_resumed_sweep_gives_the_results_of_an_uninterrupted_one() {
    let command = |dir: &Path| {
        let mut c = omnitwin();
        c.args(["sweep", SCENE, "--set", "controller.collision.distance=0.3:0.5:12"])
            .args([
                "--runs",
                "3",
                "--jobs",
                "2",
                "--duration",
                "12",
                "--fidelity",
                "dynamic",
                "--out",
            ])
            .arg(dir);
        c
    };
    let whole = tempfile::tempdir().unwrap();
    let out = command(whole.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    let resumed = tempfile::tempdir().unwrap();
    let mut child = command(resumed.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let finished = || {
        (0..12)
            .flat_map(|k| (0..3).map(move |r| format!("runs/p{k:02}-r{r}/row.json")))
            .filter(|f| resumed.path().join(f).exists())
            .count()
    };
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while finished() < 3 && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done_before = finished();
    assert!((3..36).contains(&done_before), "killed after {done_before} of 36 runs");
    let out = command(resumed.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!("{done_before} done already, {} to run", 36 - done_before)),
        "{text}"
    );
    let (a, b) = (results(whole.path()), results(resumed.path()));
    assert_eq!(a.len(), 37, "a header and 36 rows");
    assert_eq!(a, b, "the resumed sweep's results differ from the uninterrupted one's");
}
