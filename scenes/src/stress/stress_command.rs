//! `omnitwin stress`: grows the stress family in each fidelity until real time is lost or
//! the size limit is reached; every point runs in a child process of its own, so peak
//! memory is the point's own and a crash ends only that fidelity.

use super::{StressPoint, StressRow, stress_row};
use omni_logs::files::write_atomically;
use omni_runner::runner::Fidelity;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Arguments of `omnitwin stress`.
#[derive(Debug, clap::Args)]
pub struct StressArgs {
    /// Fidelities to measure, in this order.
    #[arg(long, value_parser = crate::fidelity_arg::fidelity_parser(), value_delimiter = ',', default_value = "kinematic,dynamic,full")]
    pub fidelity: Vec<omni_scene::Fidelity>,
    /// Robot counts to measure [default: 2, 5, 10, 20, 50, ... up to --max-robots, each
    /// fidelity until it falls below real time].
    #[arg(long, value_delimiter = ',')]
    pub sizes: Vec<usize>,
    /// The largest robot count tried.
    #[arg(long, default_value_t = 100_000)]
    pub max_robots: usize,
    /// Simulated seconds per point.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Threads for the parallel figure [default: the machine's cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Skip the single-thread figure.
    #[arg(long)]
    pub no_single_thread: bool,
    /// Keep growing past real time (stop only at --max-robots).
    #[arg(long)]
    pub past_real_time: bool,
    /// Output folder: `stress.md`, `stress.csv`, `stress.json` (rewritten after each point).
    #[arg(long, default_value = "runs/stress")]
    pub out: PathBuf,
    /// Measure one point (`fidelity:robots:threads:seconds`) in this process and print it
    /// as JSON (what the parent runs in each child).
    #[arg(long, hide = true)]
    pub point: Option<String>,
}

fn fail(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}

/// The 1-2-5 series from 5 up to `max` (a ring needs at least 3 robots).
pub fn default_sizes(max: usize) -> Vec<usize> {
    let mut sizes = vec![5];
    let mut decade = 1usize;
    while let Some(d) = decade.checked_mul(10) {
        decade = d;
        for m in [decade / 2, decade, decade * 2] {
            if m <= max && m > *sizes.last().expect("non-empty") {
                sizes.push(m);
            }
        }
        if decade > max {
            break;
        }
    }
    sizes
}

fn parse_point(text: &str) -> Result<StressPoint, String> {
    let parts: Vec<&str> = text.split(':').collect();
    let [fidelity, robots, threads, seconds] = parts[..] else {
        return Err(format!("--point {text}: expected fidelity:robots:threads:seconds"));
    };
    let fidelity = match fidelity {
        "kinematic" => Fidelity::Kinematic,
        "dynamic" => Fidelity::Dynamic,
        "full" => Fidelity::Full,
        f => return Err(format!("--point {text}: unknown fidelity {f}")),
    };
    let number = |s: &str, what: &str| {
        s.parse::<f64>()
            .map_err(|_| format!("--point {text}: {what} {s} is not a number"))
    };
    Ok(StressPoint {
        fidelity,
        robots: number(robots, "robots")? as usize,
        threads: number(threads, "threads")? as usize,
        seconds: number(seconds, "seconds")?,
    })
}

/// Runs `omnitwin stress`.
pub fn stress_main(args: StressArgs) -> ExitCode {
    if let Some(p) = &args.point {
        return match parse_point(p).and_then(|p| p.measure()) {
            Ok(row) => {
                crate::outln!("{}", serde_json::to_string(&row).expect("a row serialises"));
                ExitCode::SUCCESS
            }
            Err(e) => fail(e),
        };
    }
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return fail(format!(
            "--seconds {}: give a positive number of simulated seconds",
            args.seconds
        ));
    }
    if args.sizes.iter().any(|&n| n < 3) {
        return fail("--sizes: each size needs at least 3 robots (a ring formation)");
    }
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads == 0 {
        return fail("--threads 0: give at least 1");
    }
    let sizes = if args.sizes.is_empty() {
        default_sizes(args.max_robots)
    } else {
        args.sizes.clone()
    };
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        return fail(format!("{}: {e}", args.out.display()));
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => return fail(format!("cannot find the omnitwin executable: {e}")),
    };
    let mut rows: Vec<StressRow> = Vec::new();
    let mut limits = Vec::new();
    for fidelity in args.fidelity.iter().copied() {
        let mut at_real_time = None;
        let mut why_stopped = format!("reached the largest size asked ({})", sizes.last().unwrap_or(&0));
        for &robots in &sizes {
            let mut counts = vec![threads];
            if threads > 1 && !args.no_single_thread {
                counts.push(1);
            }
            let mut parallel = None;
            for t in counts {
                let point = StressPoint {
                    fidelity,
                    robots,
                    threads: t,
                    seconds: args.seconds,
                };
                match run_child(&exe, &point) {
                    Ok(row) => {
                        eprintln!(
                            "{} {} robots, {} thread(s): {:.4} wall s per simulated s",
                            row.fidelity, row.robots, row.threads, row.wall_per_sim_s
                        );
                        if t == threads {
                            parallel = Some(row.real_time_factor);
                        }
                        rows.push(row);
                    }
                    Err(e) => {
                        why_stopped = format!("{robots} robots failed: {e}");
                        break;
                    }
                }
            }
            if let Err(e) = write_tables(&args.out, &rows, &limits) {
                return fail(e);
            }
            match parallel {
                None => break,
                Some(f) if f >= 1.0 => at_real_time = Some(robots),
                Some(f) => {
                    why_stopped = format!("{robots} robots ran at {f:.2}x real time");
                    if !args.past_real_time {
                        break;
                    }
                }
            }
        }
        let line = match at_real_time {
            Some(n) => format!(
                "{}: {n} robots at real time or faster on {threads} thread(s); stopped: {why_stopped}",
                fidelity.name()
            ),
            None => format!("{}: no size ran at real time; stopped: {why_stopped}", fidelity.name()),
        };
        eprintln!("{line}");
        limits.push(line);
    }
    if let Err(e) = write_tables(&args.out, &rows, &limits) {
        return fail(e);
    }
    crate::outln!("{}", stress_row::markdown(&rows));
    for l in &limits {
        crate::outln!("- {l}");
    }
    ExitCode::SUCCESS
}

/// Measures `point` in a child process and reads its row.
fn run_child(exe: &Path, point: &StressPoint) -> Result<StressRow, String> {
    let spec = format!(
        "{}:{}:{}:{}",
        point.fidelity.name(),
        point.robots,
        point.threads,
        point.seconds
    );
    let out = Command::new(exe)
        .args(["stress", "--point", &spec])
        .output()
        .map_err(|e| format!("could not start {}: {e}", exe.display()))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        // A panic's message follows its `panicked at` line; an error is the last line.
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
        let panic = lines.iter().position(|l| l.contains("panicked at"));
        let last = match panic {
            Some(i) => lines.get(i + 1).copied().unwrap_or(lines[i]),
            None => lines.last().copied().unwrap_or("no message"),
        };
        return Err(format!("{} ({})", last.trim_start_matches("error: "), out.status));
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().rev().find(|l| l.starts_with('{')).unwrap_or("");
    serde_json::from_str(line).map_err(|e| format!("unreadable measurement ({e}): {stdout}"))
}

fn write_tables(dir: &Path, rows: &[StressRow], limits: &[String]) -> Result<(), String> {
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        write_atomically(&path, text.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))
    };
    let mut md = stress_row::markdown(rows);
    for l in limits {
        md.push_str(&format!("\n- {l}"));
    }
    md.push('\n');
    write("stress.md", md)?;
    let mut csv = String::from(stress_row::STRESS_HEADER);
    csv.push('\n');
    for r in rows {
        csv.push_str(&r.csv());
        csv.push('\n');
    }
    write("stress.csv", csv)?;
    write(
        "stress.json",
        serde_json::to_string_pretty(rows).expect("rows serialise"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_follow_one_two_five_up_to_the_limit() {
        assert_eq!(default_sizes(1000), vec![5, 10, 20, 50, 100, 200, 500, 1000]);
        assert_eq!(default_sizes(100_000).last(), Some(&100_000));
        assert_eq!(default_sizes(3), vec![5]);
    }

    #[test]
    fn a_point_reads_back_what_the_parent_wrote() {
        let p = parse_point("dynamic:100:2:0.5").unwrap();
        assert_eq!(
            (p.fidelity, p.robots, p.threads, p.seconds),
            (Fidelity::Dynamic, 100, 2, 0.5)
        );
        assert!(parse_point("fast:1:1:1").unwrap_err().contains("unknown fidelity fast"));
        assert!(parse_point("dynamic:1").unwrap_err().contains("expected"));
    }
}
