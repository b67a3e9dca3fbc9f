"""What the tests share: the repository, the built `omnitwin` programs (`OMNITWIN_BIN`,
default the checkout's target/debug), and a run of `omnitwin world` by its command line."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
RENDEZVOUS_SCENE = REPO / "examples/rendezvous/scenes/rendezvous.toml"
RENDEZVOUS_PY = REPO / "examples/rendezvous/rendezvous.py"


def program(name):
    """The path of the built program `name`; a clear failure when it is not built."""
    bin_dir = Path(os.environ.get("OMNITWIN_BIN", REPO / "target" / "debug"))
    # Relative to the checkout, as `make test` gives it.
    path = (bin_dir if bin_dir.is_absolute() else REPO / bin_dir).resolve() / name
    if not path.is_file():
        pytest.fail(f"{path} is not built: run `cargo build --workspace` (or set OMNITWIN_BIN to its folder)")
    return path


def python_cmd(script, *flags):
    """A --controller-cmd running `script` with this interpreter (the package installed)."""
    return " ".join([sys.executable, str(script), "--config", "{config}", *flags])


def run(args, timeout=300):
    """Runs a command line to its end; (exit status, stdout and stderr together)."""
    p = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=timeout, cwd=REPO)
    return p.returncode, p.stdout + p.stderr


def summary(out):
    return json.loads((Path(out) / "summary.json").read_text())
