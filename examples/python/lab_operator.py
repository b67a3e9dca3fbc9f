#!/usr/bin/env python3
"""Start, stop or reset a run of `omnitwin world` in the lab's name (standard library only).

The run control of docs/protocol.md, tagged with the lab's key and sent to the twin's
socket: what a user of another simulator scripts around episodes, or a test harness
between trials. The world started with `--hold` waits for `start`; `stop` ends the run
(logs written); `reset` ends the episode and starts the scene anew (the next episode's
logs in `episode-K/`).

    omnitwin robot-config scenes/thesis/3.7-single-robot-obstacle-lab.toml --out runs/robots
    omnitwin world scenes/thesis/3.7-single-robot-obstacle-lab.toml --external 1 --hold \\
        --key-file runs/robots/lab.key &
    python3 examples/python/lab_operator.py start --config runs/robots/robot-1.json

Any robot's configuration gives the run id, the lab's key and the twin's address; `--twin`,
`--run` and `--key-file` give them without one.
"""

import argparse
import json
import os
import socket
import sys
import time

try:
    import omnitwin  # noqa: F401
except ImportError:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python", "omnitwin", "src"))

from omnitwin.config import parse_address
from omnitwin.protocol import LAB, RESET, RUN_CONTROL, START, STOP, frame, lab_key


COMMANDS = {"start": START, "stop": STOP, "reset": RESET}

# UDP may lose one: each command goes out this often, with one sequence number, so that
# the world takes it once and counts the others as duplicates.
REPEATS = 3


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("command", choices=COMMANDS)
    ap.add_argument("--config", help="a robot's JSON (omnitwin robot-config): the run id, key and twin's address")
    ap.add_argument("--twin", help="host:port of the twin [default: the configuration's body]")
    ap.add_argument("--run", type=int, help="the run id [default: the configuration's]")
    ap.add_argument("--key-file", help="the lab's key, 64 hexadecimal digits [default: the configuration's]")
    args = ap.parse_args()
    twin, run, key = args.twin, args.run, None
    try:
        if args.config:
            with open(args.config) as f:
                cfg = json.load(f)
            twin = twin or cfg["body"]["address"]
            run = cfg["run"] if run is None else run
            key = lab_key(cfg["key"])
        if args.key_file:
            with open(args.key_file) as f:
                key = lab_key(f.read(1024))
        if twin is None or run is None or key is None:
            raise ValueError("give --config, or --twin, --run and --key-file")
        to = parse_address(twin, "--twin")
        if not 0 <= run <= 0xFFFFFFFF:
            raise ValueError(f"--run {run}: a run id is 0 to 4294967295")
    except (OSError, KeyError, TypeError, ValueError) as e:
        print(f"error: {args.config or args.key_file or 'operator'}: {e}", file=sys.stderr)
        return 2
    # Each command is an epoch of its own (the wall clock's second) numbered by its
    # microsecond: a later operator's command is never taken for a repeat of an earlier one's.
    now = time.time()
    epoch, seq = int(now), int((now % 1.0) * 1e6) + 1
    packet = frame(key, RUN_CONTROL, run, LAB, epoch, seq, COMMANDS[args.command], 0.0)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for _ in range(REPEATS):
            try:
                s.sendto(packet, to)
            except OSError as e:
                print(f"error: {twin}: {e}", file=sys.stderr)
                return 1
    print(f"sent {args.command} to {twin} (run {run})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
