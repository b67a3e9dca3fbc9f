#!/usr/bin/env python3
"""One robot of the omnitwin lab in plain Python (standard library only).

It speaks the lab protocol of docs/protocol.md over UDP: it waits for the lab's start,
takes the camera poses the lab PC (or `omnitwin world`) sends it, drives to a goal with a
proportional controller, turns that into wheel shaft speeds and servo commands with the
robot's geometry and servo curve, sends them to its body, and broadcasts its pose to the
others. Stop ends it; reset takes it back to the start. The configuration is the one
`omnitwin robot-config` writes for `omnitwin-robot`:

    omnitwin robot-config scenes/thesis/3.7-single-robot-obstacle-lab.toml --out runs/robots
    python3 examples/python/robot.py --config runs/robots/robot-1.json --goal -0.6,0.3

It prints a JSON report at the end (ticks, poses taken, packets dropped by reason).
"""

import argparse
import json
import math
import socket
import struct
import sys
import time

MAGIC = b"OT"
VERSION = 1
LAB = 0xFFFF
HEADER = struct.Struct("<2sBBIHHI")  # magic, version, kind, run, sender, body length, sequence
POSE, BROADCAST, WHEEL_COMMAND, WHEEL_STATE, RUN_CONTROL = 1, 2, 3, 4, 5
BODIES = {
    POSE: struct.Struct("<HHIddddd"),  # robot, reserved, frame, exposed at, x, y, psi, sent at
    BROADCAST: struct.Struct("<dddddddBBHIdd"),  # stamp, x, y, psi, vx, vy, r, mission..., v(t)
    WHEEL_COMMAND: struct.Struct("<ddddddd"),  # stamp, 3 shaft speeds, 3 servo commands
    WHEEL_STATE: struct.Struct("<ddddddd"),  # stamp, 3 shaft speeds, 3 wheel angles
    RUN_CONTROL: struct.Struct("<B7xd"),  # command, reserved, at
}
START, STOP, RESET = 1, 2, 3


def address(text):
    host, port = text.rsplit(":", 1)
    return host, int(port)


class Link:
    """The robot's socket: packets framed with the run's header, and checked on arrival."""

    def __init__(self, cfg):
        self.run = cfg["run"]
        self.robots = cfg["robots"]
        self.me = cfg["agent"]["robot"]
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(address(cfg["listen"]))
        self.body = address(cfg["body"]["address"])
        self.peers = [address(p) for p in cfg["peers"]]
        self.seq = {}
        self.dropped = {}

    def send(self, kind, to, *fields):
        self.seq[kind] = (self.seq.get(kind, 0) + 1) & 0xFFFFFFFF
        body = BODIES[kind].pack(*fields)
        head = HEADER.pack(MAGIC, VERSION, kind, self.run, self.me, len(body), self.seq[kind])
        try:
            self.sock.sendto(head + body, to)
        except OSError:
            pass  # a peer or body not listening yet: the packet is lost, as UDP would

    def receive(self, timeout):
        """The next packet for this robot as (kind, sender, fields), or None by `timeout` s."""
        self.sock.settimeout(max(timeout, 1e-4))
        try:
            data, _ = self.sock.recvfrom(2048)
        except (socket.timeout, ConnectionRefusedError):
            return None
        if len(data) < HEADER.size:
            return self.drop("malformed")
        magic, version, kind, run, sender, length, _ = HEADER.unpack_from(data)
        if magic != MAGIC or kind not in BODIES or length != BODIES[kind].size or len(data) != HEADER.size + length:
            return self.drop("malformed")
        if version != VERSION:
            return self.drop("wrong_version")
        if run != self.run:
            return self.drop("other_run")
        if sender != LAB and sender >= self.robots:
            return self.drop("unknown_robot")
        fields = BODIES[kind].unpack_from(data, HEADER.size)
        if any(isinstance(f, float) and not math.isfinite(f) for f in fields):
            return self.drop("malformed")
        return kind, sender, fields

    def drop(self, why):
        self.dropped[why] = self.dropped.get(why, 0) + 1
        return None


def servo_command(points, speed):
    """The servo command for a shaft speed (rad/s): the servo curve's inverse, past its dead band."""
    if speed == 0.0:
        return 0.0
    s = min(abs(speed), points[-1][1])
    start = max(i for i, p in enumerate(points) if p[1] == 0.0)
    for (c0, s0), (c1, s1) in zip(points[start:], points[start + 1:]):
        if s <= s1:
            return math.copysign(c0 + (s - s0) / (s1 - s0) * (c1 - c0), speed)
    return math.copysign(points[-1][0], speed)


def wheel_speeds(geometry, vx, vy, r):
    """Shaft speeds (rad/s) for a body velocity (m/s, rad/s): docs/control.md's allocation."""
    l, radius = geometry["centre_to_wheel"], geometry["wheel_radius"]
    return [(-math.sin(a) * vx + math.cos(a) * vy + l * r) / radius for a in geometry["wheel_angles"]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", required=True, help="the robot's JSON (omnitwin robot-config)")
    ap.add_argument("--goal", help="x,y in m [default: the configuration's target]")
    ap.add_argument("--gain", type=float, default=0.5, help="proportional gain (1/s)")
    ap.add_argument("--start-wait", type=float, default=60.0, help="how long to wait for the start (s)")
    ap.add_argument("--pose-timeout", type=float, default=1.0, help="stop the wheels without a pose this long (s)")
    args = ap.parse_args()
    try:
        with open(args.config) as f:
            cfg = json.load(f)
        agent = cfg["agent"]
        geometry, points, period = agent["geometry"], agent["servo"]["points"], agent["period"]
        speed_limit, max_shaft = agent["speed_limit"], agent["max_shaft_speed"]
        if args.goal:
            goal = [float(v) for v in args.goal.split(",")]
        elif agent.get("target"):
            goal = agent["target"]["position"]
        else:
            goal = cfg["start"][:2]
        if len(goal) != 2 or not all(math.isfinite(g) for g in goal):
            raise ValueError(f"--goal {args.goal}: give x,y in m")
    except (OSError, KeyError, TypeError, ValueError) as e:
        print(f"error: {args.config}: {e}", file=sys.stderr)
        return 2
    link = Link(cfg)
    report = {"robot": link.me, "ending": "never-started", "ticks": 0, "poses": 0, "pose_timeouts": 0}

    # Wait for the lab's start: run time counts from the start's `at`, so a late robot joins.
    begun = time.monotonic()
    started = None
    while started is None and time.monotonic() - begun < args.start_wait:
        p = link.receive(0.1)
        if p and p[0] == RUN_CONTROL and p[1] == LAB and p[2][0] == START:
            started = time.monotonic() - p[2][1]
    if started is None:
        print(json.dumps(report))
        return 0

    def now():
        return time.monotonic() - started

    pose, last_pose_at, newest = None, now(), -math.inf
    k = math.floor(now() / period) + 1
    stop = lambda: link.send(WHEEL_COMMAND, link.body, now(), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    while True:
        due = k * period
        while now() < due:
            p = link.receive(due - now())
            if p is None:
                continue
            kind, sender, fields = p
            if kind == POSE and sender == LAB and fields[0] == link.me and fields[3] > newest:
                newest = fields[3]
                pose, last_pose_at = fields[4:7], now()
                report["poses"] += 1
            elif kind == RUN_CONTROL and sender == LAB and fields[0] == STOP:
                stop()
                report["ending"] = "stopped"
                report["dropped"] = link.dropped
                print(json.dumps(report))
                return 0
            elif kind == RUN_CONTROL and sender == LAB and fields[0] == RESET:
                started, pose, newest = time.monotonic(), None, -math.inf
                last_pose_at, k = 0.0, 1
                due = k * period  # the next tick on the new clock, not the old one's
        t = now()
        k = max(k + 1, math.floor(t / period) + 1)
        if pose is None or t - last_pose_at > args.pose_timeout:
            report["pose_timeouts"] += pose is not None
            stop()
            continue
        x, y, psi = pose
        # Proportional to the goal, limited to the robot's top speed; heading held at 0.
        vx, vy = args.gain * (goal[0] - x), args.gain * (goal[1] - y)
        speed = math.hypot(vx, vy)
        if speed > speed_limit:
            vx, vy = vx * speed_limit / speed, vy * speed_limit / speed
        r = -2.0 * math.atan2(math.sin(psi), math.cos(psi))
        # World velocity to the body frame, then to the wheels.
        c, s = math.cos(psi), math.sin(psi)
        w = wheel_speeds(geometry, c * vx + s * vy, -s * vx + c * vy, r)
        scale = max(1.0, max(abs(v) for v in w) / max_shaft)
        w = [v / scale for v in w]
        servo = [servo_command(points, v) for v in w]
        link.send(WHEEL_COMMAND, link.body, t, *w, *servo)
        for peer in link.peers:
            link.send(BROADCAST, peer, t, x, y, psi, vx, vy, r, 0, 0, 0, 0, 0.0, 0.0)
        report["ticks"] += 1


if __name__ == "__main__":
    sys.exit(main())
