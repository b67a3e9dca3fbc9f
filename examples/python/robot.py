#!/usr/bin/env python3
"""One robot of the omnitwin lab in plain Python: the `omnitwin` package's `GoToGoal`
law (proportional to a goal, heading held at 0) in the package's robot program.

It waits for the lab's start (or, in lockstep, the world's first step), takes the camera
poses the lab PC (or `omnitwin world`) sends it, ticks the law, allocates its velocity to
the wheel shaft speeds and servo commands with the robot's geometry and servo curve,
sends them to its body and broadcasts its estimate to the others. Stop ends it; reset
takes it back to the start. The configuration is the one `omnitwin robot-config` writes:

    omnitwin robot-config scenes/thesis/3.7-single-robot-obstacle-lab.toml --out runs/robots
    python3 examples/python/robot.py --config runs/robots/robot-1.json --goal -0.6,0.3

It prints a JSON report at the end (ticks, poses taken, episodes, packets dropped by
reason). Run from the checkout it finds the package in python/omnitwin; installed
(`pip install ./python/omnitwin`) it takes that one.
"""

import os
import sys

try:
    import omnitwin
except ImportError:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python", "omnitwin", "src"))
    import omnitwin

from omnitwin.laws import GoToGoal

if __name__ == "__main__":
    sys.exit(omnitwin.run(GoToGoal, description=__doc__.split("\n")[0]))
