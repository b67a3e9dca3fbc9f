"""A robot's program around a `Controller`: its configuration, the lab's run control
(start, stop, reset; in lockstep a step per tick), the camera poses and the others'
broadcasts taken, the controller ticked on either clock, its command allocated to the
wheels and sent with the broadcast; a JSON report at the end (ticks, poses, episodes,
packets dropped by reason)."""

import argparse
import json
import math
import sys
import time

from .config import ConfigError, RobotConfig
from .controller import Neighbour, Observation
from .drive import BaseDrive
from .protocol import BROADCAST, LAB, POSE, RESET, RUN_CONTROL, START, STEP, STOP, Link

# Packets kept from before the first step of a lockstep run (they are its first tick's).
EARLY_LIMIT = 1024


class Robot:
    """One robot: its link, its base, its controller's class and what it has heard."""

    def __init__(self, controller_class, config, args):
        self.controller_class = controller_class
        self.config = config
        self.args = args
        self.link = Link(config)
        self.base = BaseDrive(config)
        self.report = {
            "robot": config.robot,
            "ending": "never-started",
            "episodes": 0,
            "ticks": 0,
            "poses": 0,
            "pose_timeouts": 0,
        }
        self.new_episode(0.0)

    def new_episode(self, now):
        self.controller = self.controller_class(self.config, self.args)
        self.pose, self.pose_at, self.newest = None, now, -math.inf
        self.neighbours = {}

    def take(self, packet, now):
        """Takes a pose or a broadcast that arrived at run time `now` (s)."""
        kind, sender, f = packet
        if kind == POSE and sender == LAB and f[0] == self.config.robot and f[3] > self.newest:
            self.newest, self.pose, self.pose_at = f[3], (f[4], f[5], f[6]), now
            self.report["poses"] += 1
        elif kind == BROADCAST and sender != self.config.robot:
            old = self.neighbours.get(sender)
            if old is None or f[0] >= old.stamp:
                self.neighbours[sender] = Neighbour(sender, f[0], f[1], f[2], f[3], f[4], f[5], f[6])

    def tick(self, t):
        """Ticks the controller at run time `t` and sends the broadcast and the wheel
        command; without a pose (or with one older than --pose-timeout) the wheels stop."""
        if self.pose is None or t - self.pose_at > self.args.pose_timeout:
            self.report["pose_timeouts"] += self.pose is not None
            self.link.send_wheels(t, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
            return
        age = t - self.pose_at
        command = self.controller.tick(Observation(t, self.pose, age, dict(self.neighbours)))
        estimate = command.estimate or self.pose
        psi = estimate[2]
        if command.wheels is not None:
            omega, servo, velocity, yaw = self.base.wheels(psi, list(command.wheels))
        else:
            omega, servo, velocity, yaw = self.base.drive(psi, (command.vx, command.vy), command.yaw_rate)
        self.link.send_broadcast(t, estimate, velocity, yaw)
        self.link.send_wheels(t, omega, servo)
        self.report["ticks"] += 1

    def wait_for_start(self, wait):
        """("wall", the monotonic time of the lab's run time 0), or in lockstep ("step",
        the first step's run time, the packets that came before it), or None if no start
        came within `wait` s."""
        begun, early = time.monotonic(), []
        while time.monotonic() - begun < wait:
            self.link.say_listening()
            p = self.link.receive(0.1)
            if p is None:
                continue
            kind, sender, f = p
            if kind == RUN_CONTROL and sender == LAB and f[0] == START:
                # Run time counts from the start's `at`, so a robot started late joins.
                return "wall", time.monotonic() - f[1]
            if kind == RUN_CONTROL and sender == LAB and f[0] == STEP:
                # A world in lockstep starts with its first step, after that tick's packets.
                return "step", (f[1], early)
            if kind in (POSE, BROADCAST) and len(early) < EARLY_LIMIT:
                early.append(p)
        return None

    def lockstep_episode(self, first):
        """One episode in lockstep: a tick at each step's run time as it comes, with what
        came before the step; 'stopped' or 'reset'."""
        at, early = first
        for p in early:
            self.take(p, at)
        while True:
            self.tick(at)
            waited = time.monotonic()
            while True:
                p = self.link.receive(0.05)
                if p is None:
                    if time.monotonic() - waited > self.args.start_wait:
                        return "stopped"
                    continue
                kind, sender, f = p
                if kind == RUN_CONTROL and sender == LAB:
                    if f[0] == STEP and f[1] > at:
                        at = f[1]
                        break
                    if f[0] in (STOP, RESET):
                        return "stopped" if f[0] == STOP else "reset"
                    continue
                self.take(p, at)

    def wall_episode(self, started):
        """One episode on the wall clock from run time 0 at `started`: a tick every period;
        'stopped' or 'reset'."""
        period = self.config.period

        def now():
            return time.monotonic() - started

        k = math.floor(now() / period) + 1
        while True:
            due = k * period
            while now() < due:
                p = self.link.receive(due - now())
                if p is None:
                    continue
                kind, sender, f = p
                if kind == RUN_CONTROL and sender == LAB and f[0] in (STOP, RESET):
                    self.link.send_wheels(now(), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
                    return "stopped" if f[0] == STOP else "reset"
                self.take(p, now())
            t = now()
            k = max(k + 1, math.floor(t / period) + 1)
            self.tick(t)

    def run(self):
        """Episodes until a stop, or until no start comes within --start-wait; the report."""
        while True:
            start = self.wait_for_start(self.args.start_wait)
            if start is None:
                break
            self.report["episodes"] += 1
            clock, at = start
            self.new_episode(at[0] if clock == "step" else 0.0)
            ending = self.lockstep_episode(at) if clock == "step" else self.wall_episode(at)
            if ending == "stopped":
                self.report["ending"] = "stopped"
                break
            self.link.next_epoch()
        self.report["dropped"] = self.link.dropped
        return self.report


def run(controller_class, argv=None, description=None):
    """The program of one robot driven by `controller_class` (a `Controller`): parses the
    command line (`--config` and the law's own flags), runs until the lab's stop, prints
    the report; the exit status (2 for a bad configuration or flag)."""
    ap = argparse.ArgumentParser(description=description or f"One omnitwin robot driven by {controller_class.name}")
    ap.add_argument("--config", required=True, help="the robot's JSON (omnitwin robot-config)")
    ap.add_argument("--start-wait", type=float, default=60.0, help="how long to wait for each start (s)")
    ap.add_argument("--pose-timeout", type=float, default=1.0, help="stop the wheels without a pose this long (s)")
    ap.add_argument("--out", help="accepted for omnitwin-robot's command line; unused")
    controller_class.add_arguments(ap)
    args = ap.parse_args(argv)
    try:
        config = RobotConfig.load(args.config)
        robot = Robot(controller_class, config, args)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (OSError, ValueError) as e:
        print(f"error: {args.config}: {e}", file=sys.stderr)
        return 2
    report = robot.run()
    print(json.dumps(report))
    return 0
