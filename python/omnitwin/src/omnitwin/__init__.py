"""omnitwin in Python: write a robot's control law as a `Controller`, and run it against
the twin (`omnitwin world`, on the wall clock or in lockstep) or on a robot of the lab
with `run`. The standard library alone.

    from omnitwin import Command, Controller, run

    class Still(Controller):
        def tick(self, observation):
            return Command(0.0, 0.0, 0.0)

    raise SystemExit(run(Still))
"""

from .config import ConfigError, RobotConfig
from .controller import Command, Controller, Neighbour, Observation, held_heading
from .drive import BaseDrive, wrap_angle
from .protocol import Link
from .runner import Robot, run

__all__ = [
    "BaseDrive",
    "Command",
    "ConfigError",
    "Controller",
    "Link",
    "Neighbour",
    "Observation",
    "Robot",
    "RobotConfig",
    "held_heading",
    "run",
    "wrap_angle",
]
