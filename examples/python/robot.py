#!/usr/bin/env python3
"""One robot of the omnitwin lab in plain Python (standard library only).

It speaks the lab protocol of docs/protocol.md over UDP, every packet tagged with the
lab's key (HMAC-SHA-256): it waits for the lab's start, takes the camera poses the lab PC
(or `omnitwin world`) sends it, drives to a goal with a proportional controller, turns
that into wheel shaft speeds and servo commands with the robot's geometry and servo
curve, sends them to its body, and broadcasts its pose to the others. Stop ends it; reset
takes it back to the start, where it waits for the next start. The configuration is the
one `omnitwin robot-config` writes for `omnitwin-robot`, the lab's key in it:

    omnitwin robot-config scenes/thesis/3.7-single-robot-obstacle-lab.toml --out runs/robots
    python3 examples/python/robot.py --config runs/robots/robot-1.json --goal -0.6,0.3

It prints a JSON report at the end (ticks, poses taken, episodes, packets dropped by reason).
"""

import argparse
import hashlib
import hmac
import json
import math
import socket
import struct
import sys
import time

MAGIC = b"OT"
VERSION = 2
LAB = 0xFFFF
# magic, version, kind, run, sender, body length, epoch, sequence
HEADER = struct.Struct("<2sBBIHHII")
TAG_LEN = 16
POSE, BROADCAST, WHEEL_COMMAND, WHEEL_STATE, RUN_CONTROL = 1, 2, 3, 4, 5
BODIES = {
    POSE: struct.Struct("<HHIddddd"),  # robot, reserved, frame, exposed at, x, y, psi, sent at
    BROADCAST: struct.Struct("<dddddddBBHIdd"),  # stamp, x, y, psi, vx, vy, r, mission..., v(t)
    WHEEL_COMMAND: struct.Struct("<ddddddd"),  # stamp, 3 shaft speeds, 3 servo commands
    WHEEL_STATE: struct.Struct("<ddddddd"),  # stamp, 3 shaft speeds, 3 wheel angles
    RUN_CONTROL: struct.Struct("<B7xd"),  # command, reserved, at
}
START, STOP, RESET, STEP = 1, 2, 3, 4
# How many sequence numbers behind the newest are still told apart from duplicates.
WINDOW = 64
# Poses this far (m) beyond the arena's walls are still taken (a camera's noise at a wall).
ARENA_MARGIN = 0.5


def address(text):
    host, port = text.rsplit(":", 1)
    return host, int(port)


def lab_key(text):
    """The lab's key from its 64 hexadecimal digits."""
    key = bytes.fromhex(text.strip())
    if len(key) != 32:
        raise ValueError("the lab key is 64 hexadecimal digits (32 bytes)")
    return key


def tag(key, data):
    """The 16-byte tag of `data`: HMAC-SHA-256 under the lab's key, cut to 16 bytes."""
    return hmac.new(key, data, hashlib.sha256).digest()[:TAG_LEN]


def frame(key, kind, run, sender, epoch, seq, *fields):
    """One packet: header, body and tag (docs/protocol.md)."""
    body = BODIES[kind].pack(*fields)
    head = HEADER.pack(MAGIC, VERSION, kind, run, sender, len(body), epoch, seq)
    return head + body + tag(key, head + body)


class SeqWindow:
    """The newest (epoch, sequence) of one sender and kind and the 64 numbers before it."""

    def __init__(self, epoch, seq):
        self.epoch, self.newest, self.seen = epoch, seq, 0

    def admit(self, epoch, seq):
        """'new', 'duplicate' or 'old_epoch'; numbers wrap past 0xFFFFFFFF."""
        if epoch < self.epoch:
            return "old_epoch"
        if epoch > self.epoch:
            self.epoch, self.newest, self.seen = epoch, seq, 0
        ahead = (seq - self.newest) & 0xFFFFFFFF
        if ahead != 0 and ahead < 1 << 31:
            self.seen = ((self.seen << ahead) | 1) & ((1 << WINDOW) - 1) if ahead < WINDOW else 1
            self.newest = seq
            return "new"
        behind = (self.newest - seq) & 0xFFFFFFFF
        if behind >= WINDOW or self.seen >> behind & 1:
            return "duplicate"
        self.seen |= 1 << behind
        return "new"


class Link:
    """The robot's socket: packets framed with the run's header and tagged; what arrives
    checked (tag, run, sender and its address, values, repeats) before it is read."""

    def __init__(self, cfg):
        self.run = cfg["run"]
        self.key = lab_key(cfg["key"])
        self.robots = cfg["robots"]
        self.me = cfg["agent"]["robot"]
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(address(cfg["listen"]))
        self.body = address(cfg["body"]["address"])
        self.peers = [address(p) for p in cfg["peers"]]
        self.lab = address(cfg["lab"]) if cfg.get("lab") else None
        arena = cfg.get("arena") or [-100.0, -100.0, 100.0, 100.0]
        m = ARENA_MARGIN if cfg.get("arena") else 0.0
        self.arena = [arena[0] - m, arena[1] - m, arena[2] + m, arena[3] + m]
        self.max_run_time = cfg.get("max_run_time_s", 86400.0)
        # A new epoch for each start of this program: receivers forget the last one's numbers.
        self.epoch = max(1, int(time.time()))
        self.seq = {}
        self.windows = {}
        self.dropped = {}

    def send(self, kind, to, *fields):
        self.seq[kind] = (self.seq.get(kind, 0) + 1) & 0xFFFFFFFF
        packet = frame(self.key, kind, self.run, self.me, self.epoch, self.seq[kind], *fields)
        try:
            self.sock.sendto(packet, to)
        except OSError:
            pass  # a peer or body not listening yet: the packet is lost, as UDP would

    def receive(self, timeout):
        """The next packet for this robot as (kind, sender, fields), or None by `timeout` s."""
        self.sock.settimeout(max(timeout, 1e-4))
        try:
            data, source = self.sock.recvfrom(2048)
        except (socket.timeout, ConnectionRefusedError):
            return None
        if len(data) < HEADER.size + TAG_LEN or data[:2] != MAGIC:
            return self.drop("malformed")
        if data[2] != VERSION:
            return self.drop("wrong_version")
        signed, got = data[:-TAG_LEN], data[-TAG_LEN:]
        if not hmac.compare_digest(tag(self.key, signed), got):
            return self.drop("unauthenticated")
        _, _, kind, run, sender, length, epoch, seq = HEADER.unpack_from(signed)
        if kind not in BODIES or length != BODIES[kind].size or len(signed) != HEADER.size + length:
            return self.drop("malformed")
        if run != self.run:
            return self.drop("other_run")
        if sender != LAB and sender >= self.robots:
            return self.drop("unknown_robot")
        fields = BODIES[kind].unpack_from(signed, HEADER.size)
        if any(isinstance(f, float) and not math.isfinite(f) for f in fields):
            return self.drop("malformed")
        if sender == LAB and self.lab and source != self.lab:
            return self.drop("wrong_address")
        if kind == BROADCAST and source not in self.peers:
            return self.drop("wrong_address")
        if not self.in_range(kind, fields):
            return self.drop("out_of_range")
        window = self.windows.setdefault((sender, kind), SeqWindow(epoch, seq))
        verdict = window.admit(epoch, seq)
        if verdict != "new":
            return self.drop(verdict)
        return kind, sender, fields

    def in_range(self, kind, fields):
        """Whether a pose is on the floor and a time within the run (docs/protocol.md)."""
        def time_ok(t):
            return -1.0 <= t <= self.max_run_time

        x0, y0, x1, y1 = self.arena
        if kind == POSE:
            return time_ok(fields[3]) and time_ok(fields[7]) and x0 <= fields[4] <= x1 and y0 <= fields[5] <= y1
        if kind == BROADCAST:
            return time_ok(fields[0]) and x0 <= fields[1] <= x1 and y0 <= fields[2] <= y1
        if kind == RUN_CONTROL:
            return 0.0 <= fields[1] <= self.max_run_time
        return time_ok(fields[0])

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


def wait_for_start(link, wait):
    """("wall", the monotonic time of the lab's run time 0), or in lockstep ("step", the
    first step's run time, the packets that came before it), or None if no start came
    within `wait` s."""
    begun, early = time.monotonic(), []
    while time.monotonic() - begun < wait:
        p = link.receive(0.1)
        if p and p[0] == RUN_CONTROL and p[1] == LAB and p[2][0] == START:
            # Run time counts from the start's `at`, so a robot started late joins.
            return "wall", time.monotonic() - p[2][1]
        if p and p[0] == RUN_CONTROL and p[1] == LAB and p[2][0] == STEP:
            # A world in lockstep starts with its first step, after that tick's pose.
            return "step", (p[2][1], early)
        if p and p[0] in (POSE, BROADCAST) and len(early) < 1024:
            early.append(p)
    return None


def control(args, cfg, pose):
    """One tick's wheel speeds, servo commands and body velocity for a pose (x, y, psi)."""
    agent = cfg["agent"]
    geometry, points = agent["geometry"], agent["servo"]["points"]
    speed_limit, max_shaft = agent["speed_limit"], agent["max_shaft_speed"]
    goal = args.goal_xy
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
    return w, servo, (vx, vy, r)


def lockstep_episode(link, args, cfg, first, report):
    """Drives one episode in lockstep: a tick at each step's run time as it comes, the
    broadcast before the wheel command that answers it; 'stopped' or 'reset'."""
    at, early = first
    pose, newest, last_pose_at = None, -math.inf, at
    pending = list(early)
    while True:
        for kind, sender, fields in pending:
            if kind == POSE and sender == LAB and fields[0] == link.me and fields[3] > newest:
                newest, pose, last_pose_at = fields[3], fields[4:7], at
                report["poses"] += 1
        pending = []
        if pose is None or at - last_pose_at > args.pose_timeout:
            report["pose_timeouts"] += pose is not None
            link.send(WHEEL_COMMAND, link.body, at, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        else:
            w, servo, (vx, vy, r) = control(args, cfg, pose)
            for peer in link.peers:
                link.send(BROADCAST, peer, at, *pose, vx, vy, r, 0, 0, 0, 0, 0.0, 0.0)
            link.send(WHEEL_COMMAND, link.body, at, *w, *servo)
            report["ticks"] += 1
        # What comes until the next step is for its tick.
        waited = time.monotonic()
        while True:
            p = link.receive(0.05)
            if p is None:
                if time.monotonic() - waited > args.start_wait:
                    return "stopped"
                continue
            kind, sender, fields = p
            if kind == RUN_CONTROL and sender == LAB and fields[0] == STEP and fields[1] > at:
                at = fields[1]
                break
            if kind == RUN_CONTROL and sender == LAB and fields[0] in (STOP, RESET):
                return "stopped" if fields[0] == STOP else "reset"
            pending.append(p)


def episode(link, args, cfg, started, report):
    """Drives one episode from its start; 'stopped' or 'reset'."""
    period = cfg["agent"]["period"]

    def now():
        return time.monotonic() - started

    def stop():
        link.send(WHEEL_COMMAND, link.body, now(), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    pose, last_pose_at, newest = None, now(), -math.inf
    k = math.floor(now() / period) + 1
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
            elif kind == RUN_CONTROL and sender == LAB and fields[0] in (STOP, RESET):
                stop()
                return "stopped" if fields[0] == STOP else "reset"
        t = now()
        k = max(k + 1, math.floor(t / period) + 1)
        if pose is None or t - last_pose_at > args.pose_timeout:
            report["pose_timeouts"] += pose is not None
            stop()
            continue
        w, servo, (vx, vy, r) = control(args, cfg, pose)
        link.send(WHEEL_COMMAND, link.body, t, *w, *servo)
        for peer in link.peers:
            link.send(BROADCAST, peer, t, *pose, vx, vy, r, 0, 0, 0, 0, 0.0, 0.0)
        report["ticks"] += 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", required=True, help="the robot's JSON (omnitwin robot-config)")
    ap.add_argument("--goal", help="x,y in m [default: the configuration's target]")
    ap.add_argument("--gain", type=float, default=0.5, help="proportional gain (1/s)")
    ap.add_argument("--start-wait", type=float, default=60.0, help="how long to wait for each start (s)")
    ap.add_argument("--pose-timeout", type=float, default=1.0, help="stop the wheels without a pose this long (s)")
    args = ap.parse_args()
    try:
        with open(args.config) as f:
            cfg = json.load(f)
        agent = cfg["agent"]
        if args.goal:
            goal = [float(v) for v in args.goal.split(",")]
        elif agent.get("target"):
            goal = agent["target"]["position"]
        else:
            goal = cfg["start"][:2]
        if len(goal) != 2 or not all(math.isfinite(g) for g in goal):
            raise ValueError(f"--goal {args.goal}: give x,y in m")
        args.goal_xy = goal
        link = Link(cfg)
    except (OSError, KeyError, TypeError, ValueError) as e:
        print(f"error: {args.config}: {e}", file=sys.stderr)
        return 2
    report = {"robot": link.me, "ending": "never-started", "episodes": 0, "ticks": 0, "poses": 0, "pose_timeouts": 0}
    # Each reset ends an episode and waits for the next start.
    while True:
        start = wait_for_start(link, args.start_wait)
        if start is None:
            break
        report["episodes"] += 1
        clock, started = start
        run = lockstep_episode if clock == "step" else episode
        if run(link, args, cfg, started, report) == "stopped":
            report["ending"] = "stopped"
            break
        # The next episode's packets in a new epoch, told from this one's.
        link.epoch, link.seq = max(int(time.time()), link.epoch + 1), {}
    report["dropped"] = link.dropped
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
