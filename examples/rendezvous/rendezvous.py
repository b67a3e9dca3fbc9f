#!/usr/bin/env python3
"""The consensus rendezvous of this crate (src/lib.rs) in Python, on the `omnitwin`
package: each robot moves toward the robots it hears, v_i = k sum_j (|p_j - p_i| - d) u_ij
over the neighbours j within its range, u_ij the unit vector toward j, so that the group
gathers with its members d apart; its heading held at 0. Its parameters are the scene's
[controller.params] (gain, spacing, range), read from the robot's configuration:

    omnitwin-rendezvous world examples/rendezvous/scenes/rendezvous.toml --lockstep \\
      --fidelity dynamic --external all \\
      --controller-cmd 'python3 examples/rendezvous/rendezvous.py --config {config}'
"""

import math
import os
import sys

try:
    import omnitwin
except ImportError:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python", "omnitwin", "src"))
    import omnitwin

from omnitwin import Command, Controller, held_heading


class Rendezvous(Controller):
    """One robot's rendezvous: the observed pose, the neighbours heard within range."""

    name = "a consensus rendezvous"

    def __init__(self, config, args):
        super().__init__(config, args)
        self.gain = config.param("gain", lo=1e-9, hi=10.0)
        self.spacing = config.param("spacing", lo=0.0, hi=10.0)
        self.range = config.param("range", default=math.inf, lo=1e-9)

    def tick(self, observation):
        x, y, psi = observation.pose
        t = observation.time
        vx = vy = 0.0
        for n in observation.neighbours.values():
            nx, ny = n.position_at(t)
            dx, dy = nx - x, ny - y
            dist = math.hypot(dx, dy)
            if dist > self.range or dist < 1e-9:
                continue
            pull = self.gain * (dist - self.spacing) / dist
            vx, vy = vx + pull * dx, vy + pull * dy
        return Command(vx, vy, held_heading(self.config, psi))


if __name__ == "__main__":
    sys.exit(omnitwin.run(Rendezvous, description=__doc__.split("\n")[0]))
