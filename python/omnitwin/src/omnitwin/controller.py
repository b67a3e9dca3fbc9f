"""The robot's code contract, as the Rust `Controller` trait: each tick a controller
takes an `Observation` (its clock, its camera pose, the others' broadcasts) and returns a
`Command` (a world velocity and yaw rate that the library allocates to the wheels, or
shaft speeds of its own); the library sends the wheel command and the broadcast."""

from .drive import wrap_angle

# A neighbour's position is carried forward by its velocity at most this long (s).
EXTRAPOLATION_LIMIT = 1.0


class Neighbour:
    """Another robot's latest broadcast: its estimate at `stamp` (s of run time) and its
    commanded velocity (m/s, rad/s)."""

    __slots__ = ("robot", "stamp", "x", "y", "psi", "vx", "vy", "yaw_rate")

    def __init__(self, robot, stamp, x, y, psi, vx, vy, yaw_rate):
        self.robot, self.stamp = robot, stamp
        self.x, self.y, self.psi = x, y, psi
        self.vx, self.vy, self.yaw_rate = vx, vy, yaw_rate

    def position_at(self, t):
        """Where it is at `t` (s): its position carried forward by its velocity, at most
        `EXTRAPOLATION_LIMIT` after the stamp."""
        age = min(max(t - self.stamp, 0.0), EXTRAPOLATION_LIMIT)
        return self.x + self.vx * age, self.y + self.vy * age

    def __repr__(self):
        return f"Neighbour(robot={self.robot}, stamp={self.stamp}, x={self.x}, y={self.y})"


class Observation:
    """What a robot knows at a tick: `time` (s of run time), `pose` (its newest camera
    pose, x m, y m, psi rad), `pose_age` (how old that pose is, s), `neighbours` (the
    others' latest broadcasts as `Neighbour`s, by robot from 0)."""

    __slots__ = ("time", "pose", "pose_age", "neighbours")

    def __init__(self, time, pose, pose_age, neighbours=None):
        self.time, self.pose, self.pose_age = time, pose, pose_age
        self.neighbours = neighbours if neighbours is not None else {}


class Command:
    """A tick's answer: a world velocity `vx`, `vy` (m/s) and `yaw_rate` (rad/s) for the
    library to allocate, or `wheels` (three shaft speeds, rad/s) of the controller's own.
    The broadcast carries `estimate` (x, y, psi) [default: the pose observed]."""

    __slots__ = ("vx", "vy", "yaw_rate", "wheels", "estimate")

    def __init__(self, vx=0.0, vy=0.0, yaw_rate=0.0, wheels=None, estimate=None):
        self.vx, self.vy, self.yaw_rate = vx, vy, yaw_rate
        self.wheels, self.estimate = wheels, estimate

    def __repr__(self):
        return f"Command(vx={self.vx}, vy={self.vy}, yaw_rate={self.yaw_rate}, wheels={self.wheels})"


class Controller:
    """A control law: subclass it and write `tick`. One instance drives one robot for one
    episode (a reset builds a new one)."""

    #: The law's name in `--help`.
    name = "controller"

    def __init__(self, config, args):
        """For the robot of `config` (`RobotConfig`), with the command line's `args`."""
        self.config = config
        self.args = args

    @classmethod
    def add_arguments(cls, parser):
        """Adds the law's own flags to the program's `argparse` parser."""

    def tick(self, observation):
        """The `Command` for this tick's `Observation`."""
        raise NotImplementedError("a Controller writes tick(observation) -> Command")


def held_heading(config, psi):
    """The yaw rate (rad/s) that turns heading `psi` (rad) back to 0 at the configuration's
    heading gain, as the thesis' robots hold theirs."""
    return -config.heading_gain * wrap_angle(psi)
