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


def test_the_python_chapter_runs_as_written(tmp_path):
    text = section((REPO / "docs/controllers.md").read_text(), "## In Python")
    blocks = re.findall(r"```(sh|python)\n(.*?)```", text, re.S)
    assert [kind for kind, _ in blocks] == ["sh", "python", "sh"], "the chapter's shape changed: update this test"
    for name in ("python", "scenes", "examples"):
        (tmp_path / name).symlink_to(REPO / name)
    (tmp_path / "target").mkdir()
    (tmp_path / "target" / "debug").symlink_to(program("omnitwin").parent)
    for kind, body in blocks:
        if kind == "python":
            path = re.match(r"# (\S+):", body).group(1)
            (tmp_path / path).write_text(body)
            continue
        for command in body.replace("\\\n", " ").strip().splitlines():
            p = subprocess.run(["bash", "-c", command], cwd=tmp_path, capture_output=True, text=True, timeout=600)
            assert p.returncode == 0, f"{command}\n{p.stdout}{p.stderr}"
    runs = tmp_path / "runs" / "my-law"
    lockstep = json.loads((runs / "lockstep" / "summary.json").read_text())
    assert all(r["commands"] == 301 for r in lockstep["external"]["robots"])
    results = (runs / "sweep" / "results.csv").read_text().splitlines()
    assert len(results) == 5 and all(",ok," in r for r in results[1:]), results
    wall = json.loads((runs / "wall" / "summary.json").read_text())
    assert wall["external"]["lockstep"] is False and all(r["commands"] > 10 for r in wall["external"]["robots"])
    assert os.path.isfile(runs / "follow.py")
