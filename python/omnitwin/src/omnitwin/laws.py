"""Small laws shipped with the package: `GoToGoal`, proportional to a goal with the
heading held at 0 (what `examples/python/robot.py` runs)."""

import math

from .controller import Command, Controller
from .drive import wrap_angle


class GoToGoal(Controller):
    """Drives to `--goal` (default the configuration's target, else its start) at a speed
    proportional to the distance (`--gain`, 1/s), limited to the robot's top speed; the
    heading turned back to 0 at 2 rad/s per rad."""

    name = "a proportional controller to a goal"

    @classmethod
    def add_arguments(cls, parser):
        parser.add_argument("--goal", help="x,y in m [default: the configuration's target]")
        parser.add_argument("--gain", type=float, default=0.5, help="proportional gain (1/s)")

    def __init__(self, config, args):
        super().__init__(config, args)
        if args.goal:
            try:
                goal = [float(v) for v in args.goal.split(",")]
            except ValueError:
                goal = []
        else:
            goal = list(config.target or config.start[:2])
        if len(goal) != 2 or not all(math.isfinite(g) for g in goal):
            raise ValueError(f"--goal {args.goal}: give x,y in m")
        if not (math.isfinite(args.gain) and args.gain > 0.0):
            raise ValueError(f"--gain {args.gain}: give a positive gain (1/s)")
        self.goal = goal

    def tick(self, observation):
        x, y, psi = observation.pose
        k = self.args.gain
        return Command(
            vx=k * (self.goal[0] - x),
            vy=k * (self.goal[1] - y),
            yaw_rate=-2.0 * wrap_angle(psi),
        )
