"""docs/controllers.md's Python section as a user follows it: its law written into the
file it names and every shell command run as written, in a folder of its own where the
checkout's `python`, `scenes`, `examples` and built programs are at hand."""

import json
import os
import re
import subprocess
from pathlib import Path

from conftest import REPO, program


def section(text, heading):
    start = text.index(heading)
    end = text.find("\n## ", start + len(heading))
    return text[start:end if end >= 0 else None]


def blocks_of(heading):
    text = section((REPO / "docs/controllers.md").read_text(), heading)
    return re.findall(r"```(sh|python|rust|toml)\n(.*?)```", text, re.S)


def follow(blocks, folder):
    """Writes each Python block into the file its first line names and runs each shell
    command in `folder` (but `cargo build`: the programs are the test build's)."""
    for name in ("python", "scenes", "examples"):
        (folder / name).symlink_to(REPO / name)
    (folder / "target").mkdir()
    (folder / "target" / "debug").symlink_to(program("omnitwin").parent)
    for kind, body in blocks:
        if kind == "python":
            path = re.match(r"# (\S+):", body).group(1)
            (folder / path).write_text(body)
            continue
        if kind != "sh":
            continue
        for command in body.replace("\\\n", " ").strip().splitlines():
            if command.startswith(("#", "cargo build")):
                continue
            p = subprocess.run(["bash", "-c", command], cwd=folder, capture_output=True, text=True, timeout=600)
            assert p.returncode == 0, f"{command}\n{p.stdout}{p.stderr}"


def test_the_rust_chapter_runs_as_written(tmp_path):
    blocks = blocks_of("## In Rust")
    assert [kind for kind, _ in blocks] == ["rust", "toml", "sh"], "the chapter's shape changed: update this test"
    follow(blocks, tmp_path)
    runs = tmp_path / "runs"
    assert json.loads((runs / "rendezvous" / "summary.json").read_text())["duration_s"] == 30.0
    results = (runs / "rendezvous-sweep" / "results.csv").read_text().splitlines()
    assert len(results) == 7 and all(",ok," in r for r in results[1:]), results
    world = json.loads((runs / "rendezvous-world" / "summary.json").read_text())
    assert all(r["commands"] == 301 for r in world["external"]["robots"])
    assert (runs / "rendezvous-world" / "robot-4" / "agents.csv").is_file()
    robot = json.loads((runs / "rendezvous-robots" / "robot-1.json").read_text())
    assert robot["controller"]["kind"] == "rendezvous"


def test_the_python_chapter_runs_as_written(tmp_path):
    blocks = blocks_of("## In Python")
    assert [kind for kind, _ in blocks] == ["sh", "python", "sh"], "the chapter's shape changed: update this test"
    follow(blocks, tmp_path)
    runs = tmp_path / "runs" / "my-law"
    lockstep = json.loads((runs / "lockstep" / "summary.json").read_text())
    assert all(r["commands"] == 301 for r in lockstep["external"]["robots"])
    results = (runs / "sweep" / "results.csv").read_text().splitlines()
    assert len(results) == 5 and all(",ok," in r for r in results[1:]), results
    wall = json.loads((runs / "wall" / "summary.json").read_text())
    assert wall["external"]["lockstep"] is False and all(r["commands"] > 10 for r in wall["external"]["robots"])
    assert os.path.isfile(runs / "follow.py")
