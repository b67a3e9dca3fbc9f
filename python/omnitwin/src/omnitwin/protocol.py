"""The lab protocol of docs/protocol.md: packets framed and tagged under the lab's key
(HMAC-SHA-256 cut to 16 bytes), and a robot's socket that checks what arrives (tag, run,
sender and its address, values, repeats) before it is read, counting what it drops."""

import hmac
import math
import socket
import struct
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
START, STOP, RESET, STEP, LISTENING = 1, 2, 3, 4, 5
# How often (s) a robot on a port of the OS's choice tells the lab it listens, until the start.
LISTENING_EVERY = 0.1
# How many sequence numbers behind the newest are still told apart from duplicates.
WINDOW = 64
# Poses this far (m) beyond the arena's walls are still taken (a camera's noise at a wall).
ARENA_MARGIN = 0.5


def lab_key(text):
    """The lab's key from its 64 hexadecimal digits."""
    key = bytes.fromhex(text.strip())
    if len(key) != 32:
        raise ValueError("the lab key is 64 hexadecimal digits (32 bytes)")
    return key


def tag(key, data):
    """The 16-byte tag of `data`: HMAC-SHA-256 under the lab's key, cut to 16 bytes."""
    return hmac.digest(key, data, "sha256")[:TAG_LEN]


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
    """The robot's socket, bound where its configuration says: packets framed with the
    run's header and tagged; what arrives checked before it is read."""

    def __init__(self, cfg):
        self.run = cfg.run
        self.key = cfg.key
        self.robots = cfg.robots
        self.me = cfg.robot
        self.sock = socket.socket(socket.AF_INET6 if ":" in cfg.listen[0] else socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(cfg.listen)
        # A port of the OS's choice is known to nobody else: the lab hears it from us.
        self.announce = cfg.listen[1] == 0 and cfg.lab is not None
        self._said = -math.inf
        self.body = cfg.body
        self.peers = cfg.peers
        self.lab = cfg.lab
        x0, y0, x1, y1 = cfg.arena
        m = ARENA_MARGIN if cfg.has_arena else 0.0
        self.arena = (x0 - m, y0 - m, x1 + m, y1 + m)
        self.max_run_time = cfg.max_run_time
        # A new epoch for each start of this program: receivers forget the last one's numbers.
        self.epoch = max(1, int(time.time()))
        self.seq = {}
        self.windows = {}
        self.dropped = {}
        self._timeout = None

    def next_epoch(self):
        """The next episode's packets in a new epoch, told from this one's."""
        self.epoch, self.seq = max(int(time.time()), self.epoch + 1), {}

    def send(self, kind, to, *fields):
        """A packet of `kind` with `fields` to `to` (lost, as UDP would, if nobody listens)."""
        self.seq[kind] = seq = (self.seq.get(kind, 0) + 1) & 0xFFFFFFFF
        packet = frame(self.key, kind, self.run, self.me, self.epoch, seq, *fields)
        try:
            self.sock.sendto(packet, to)
        except OSError:
            pass

    def send_wheels(self, stamp, wheel_speeds, servo_commands):
        """A wheel command stamped `stamp` (s of run time) to the body."""
        self.send(WHEEL_COMMAND, self.body, stamp, *wheel_speeds, *servo_commands)

    def say_listening(self):
        """Tells the lab where this socket listens, when its configured port was 0 (a world
        that started this program waits for it before the run)."""
        now = time.monotonic()
        if self.announce and now - self._said >= LISTENING_EVERY:
            self.send(RUN_CONTROL, self.lab, LISTENING, 0.0)
            self._said = now

    def send_broadcast(self, stamp, pose, velocity, yaw_rate):
        """This robot's estimate and commanded velocity to every peer."""
        fields = (stamp, *pose, *velocity, yaw_rate, 0, 0, 0, 0, 0.0, 0.0)
        for peer in self.peers:
            self.send(BROADCAST, peer, *fields)

    def receive(self, timeout):
        """The next packet for this robot as (kind, sender, fields), or None by `timeout`
        s (or when what came was dropped)."""
        # The kernel's receive timeout, not Python's (which polls before every read): one
        # system call a packet.
        us = max(int(timeout * 1e6), 100)
        if us != self._timeout:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, struct.pack("ll", us // 1000000, us % 1000000))
            self._timeout = us
        try:
            data, source = self.sock.recvfrom(2048)
        except (BlockingIOError, socket.timeout, ConnectionRefusedError):
            return None
        return self.check(data, source)

    def check(self, data, source):
        """(kind, sender, fields) of a datagram from `source`, or None when it is dropped
        (counted in `dropped` under docs/protocol.md's reason)."""
        if len(data) < HEADER.size + TAG_LEN or data[:2] != MAGIC:
            return self.drop("malformed")
        if data[2] != VERSION:
            return self.drop("wrong_version")
        signed, got = data[:-TAG_LEN], data[-TAG_LEN:]
        if not hmac.compare_digest(tag(self.key, signed), got):
            return self.drop("unauthenticated")
        _, _, kind, run, sender, length, epoch, seq = HEADER.unpack_from(signed)
        body = BODIES.get(kind)
        if body is None or length != body.size or len(signed) != HEADER.size + length:
            return self.drop("malformed")
        if run != self.run:
            return self.drop("other_run")
        if sender != LAB and sender >= self.robots:
            return self.drop("unknown_robot")
        fields = body.unpack_from(signed, HEADER.size)
        if not all(map(math.isfinite, fields)):
            return self.drop("malformed")
        if sender == LAB and self.lab and source[:2] != self.lab:
            return self.drop("wrong_address")
        if kind == BROADCAST and source[:2] not in self.peers:
            return self.drop("wrong_address")
        if not self.in_range(kind, fields):
            return self.drop("out_of_range")
        window = self.windows.get((sender, kind))
        if window is None:
            window = self.windows[(sender, kind)] = SeqWindow(epoch, seq)
        verdict = window.admit(epoch, seq)
        if verdict != "new":
            return self.drop(verdict)
        return kind, sender, fields

    def in_range(self, kind, fields):
        """Whether a pose is on the floor and a time within the run (docs/protocol.md)."""
        lo, hi = -1.0, self.max_run_time
        x0, y0, x1, y1 = self.arena
        if kind == POSE:
            return lo <= fields[3] <= hi and lo <= fields[7] <= hi and x0 <= fields[4] <= x1 and y0 <= fields[5] <= y1
        if kind == BROADCAST:
            return lo <= fields[0] <= hi and x0 <= fields[1] <= x1 and y0 <= fields[2] <= y1
        if kind == RUN_CONTROL:
            return 0.0 <= fields[1] <= hi
        return lo <= fields[0] <= hi

    def drop(self, why):
        self.dropped[why] = self.dropped.get(why, 0) + 1
        return None

    def close(self):
        self.sock.close()
