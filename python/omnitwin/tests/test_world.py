"""The package against the real twin: the Python rendezvous in lockstep (alike twice, the
group a spacing apart as the Rust law leaves it) and on the wall clock, a law answering
NaN refused and counted, and a sweep of twenty runs with two jobs, each run once."""

import csv
import math

from conftest import RENDEZVOUS_PY, RENDEZVOUS_SCENE, program, python_cmd, run, summary


def world(out, *flags, lockstep=True, cmd=None):
    args = [program("omnitwin-rendezvous"), "world", RENDEZVOUS_SCENE, "--external", "all", "--no-plot"]
    args += ["--lockstep", "--fidelity", "dynamic"] if lockstep else []
    args += ["--controller-cmd", cmd or python_cmd(RENDEZVOUS_PY), "--out", out, *flags]
    return run(args)


def last_poses(out):
    """Each robot's last true position (m), from poses.csv."""
    rows = list(csv.DictReader(open(out / "poses.csv")))
    last = {}
    for r in rows:
        last[r["robot"]] = (float(r["x"]), float(r["y"]))
    return list(last.values())


def test_the_python_rendezvous_in_lockstep_gathers_a_spacing_apart_alike_twice(tmp_path):
    outs = [tmp_path / "run-1", tmp_path / "run-2"]
    for out in outs:
        code, text = world(out)
        assert code == 0, text
    one, two = (sorted(p.relative_to(o) for p in o.rglob("*") if p.is_file()) for o in outs)
    assert one == two
    for rel in one:
        if rel.name != "summary.json":
            assert (outs[0] / rel).read_bytes() == (outs[1] / rel).read_bytes(), f"{rel} differs"
    robots = summary(outs[0])["external"]["robots"]
    assert all(r["commands"] == 301 and r["refused"] == 0 for r in robots), robots
    at = last_poses(outs[0])
    near = min(math.dist(a, b) for i, a in enumerate(at) for b in at[i + 1:])
    # The Rust law of the same scene ends with its closest pair 0.341 m apart.
    assert abs(near - 0.341) < 0.02, f"closest pair {near} m"


def test_the_python_rendezvous_runs_on_the_wall_clock_too(tmp_path):
    out = tmp_path / "wall"
    code, text = world(out, "--duration", "3", lockstep=False)
    assert code == 0, text
    robots = summary(out)["external"]["robots"]
    assert all(r["commands"] >= 20 for r in robots), robots


NAN_LAW = '''
import math, sys
from omnitwin import Command, Controller, run
class NotANumber(Controller):
    def tick(self, observation):
        return Command(wheels=[math.nan, 0.0, 0.0])
sys.exit(run(NotANumber))
'''


def test_a_law_answering_nan_is_refused_and_counted_and_the_run_goes_on(tmp_path):
    law = tmp_path / "nan_law.py"
    law.write_text(NAN_LAW)
    out = tmp_path / "nan"
    code, text = world(out, "--duration", "2", cmd=python_cmd(law))
    assert code == 0, text
    robots = summary(out)["external"]["robots"]
    # Each tick's answer refused (counted as an answer, so the run went on), none taken.
    assert all(r["refused"] == 21 and r["commands"] == 0 for r in robots), robots
    # The bodies kept their last good command: none, so they stayed where they started.
    starts = {"1": (-0.8, -0.6), "2": (0.8, -0.6), "3": (0.8, 0.6), "4": (-0.8, 0.6)}
    rows = list(csv.DictReader(open(out / "poses.csv")))
    assert all(math.dist((float(r["x"]), float(r["y"])), starts[r["robot"]]) < 1e-3 for r in rows)


def test_a_sweep_of_twenty_python_runs_on_two_jobs_runs_each_once_with_the_built_in_columns(tmp_path):
    def sweep(runs, *flags):
        args = [program("omnitwin-rendezvous"), "sweep", RENDEZVOUS_SCENE, "--set", "controller.params.spacing=0.3:0.6:4"]
        return run(args + ["--runs", runs, "--duration", "5", "--fidelity", "dynamic", *flags])

    outside = ["--jobs", "2", "--external", "all", "--controller-cmd", python_cmd(RENDEZVOUS_PY), "--out", tmp_path / "py"]
    code, text = sweep("5", *outside)
    assert code == 0, text
    code, text = sweep("1", "--out", tmp_path / "built-in")
    assert code == 0, text
    rows = list(csv.reader(open(tmp_path / "py" / "results.csv")))
    built_in = list(csv.reader(open(tmp_path / "built-in" / "results.csv")))
    assert rows[0] == built_in[0], "the same columns as a built-in sweep"
    ids = [r[0] for r in rows[1:]]
    assert len(ids) == 20 and len(set(ids)) == 20
    assert all(r[rows[0].index("outcome")] == "ok" for r in rows[1:]), rows
    # Each run had its own four programs, which answered every one of its ticks.
    for i in ids:
        robots = summary(tmp_path / "py" / "runs" / i)["external"]["robots"]
        assert [r["commands"] for r in robots] == [51] * 4, (i, robots)
    # A rerun runs nothing again.
    code, text = sweep("5", *outside)
    assert code == 0 and "20 done already, 0 to run" in text, text
