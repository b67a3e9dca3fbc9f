"""The package frames the golden packets of docs/protocol.md byte for byte and drops what
a receiver must drop, counted by reason."""

import socket

from omnitwin.config import RobotConfig
from omnitwin.protocol import HEADER, LAB, LISTENING, POSE, RUN_CONTROL, START, STEP, Link, SeqWindow, frame, tag

KEY = bytes(range(32))
RUN, EPOCH, SEQ = 0x01020304, 0x65000000, 7


def test_the_golden_pose_start_and_step_of_the_protocol_chapter():
    pose = frame(KEY, POSE, RUN, LAB, EPOCH, SEQ, 3, 0, 42, 1.0, -0.5, 0.25, 2.0, 1.5)
    assert pose[:-16].hex() == (
        "4f54020104030201ffff30000000006507000000030000002a000000"
        "000000000000f03f000000000000e0bf000000000000d03f0000000000000040000000000000f83f"
    )
    assert pose[-16:].hex() == "c115808e036dbc98a7df58952875d938"
    start = frame(KEY, RUN_CONTROL, RUN, LAB, EPOCH, SEQ, START, 0.0)
    assert start.hex() == (
        "4f54020504030201ffff1000000000650700000001000000000000000000000000000000"
        "8c56582cd815fe7cea1a972ed5ab6f3b"
    )
    step = frame(KEY, RUN_CONTROL, RUN, LAB, EPOCH, SEQ, STEP, 0.5)
    assert step[-16:].hex() == "1f690bf962eb33d98a304b117c7e0128"
    assert tag(KEY, step[:-16]) == step[-16:]


def test_repeats_are_told_from_reordering_and_an_old_epoch_is_refused():
    w = SeqWindow(1, 10)
    assert w.admit(1, 12) == "new"
    assert w.admit(1, 11) == "new"
    assert w.admit(1, 11) == "duplicate"
    assert w.admit(1, 12) == "duplicate"
    assert w.admit(0, 99) == "old_epoch"
    assert w.admit(2, 1) == "new"
    assert w.admit(2, 0xFFFFFFFF) == "new", "the numbers wrap"


def held_address():
    """A loopback address the OS gave, held by this process while the tests run, so that
    no other program's packets come from it."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    _HELD.append(s)
    return s.getsockname()


_HELD = []
# The lab (the twin's socket), a peer, and a stranger's address.
LAB_ADDR, PEER_ADDR, ELSEWHERE = held_address(), held_address(), held_address()


def text(address):
    return f"{address[0]}:{address[1]}"


def config(tmp_path):
    raw = {
        "run": RUN,
        "key": KEY.hex(),
        "robots": 4,
        "agent": {
            "robot": 2,
            "period": 0.1,
            "geometry": {"wheel_angles": [0.0, 4.18879, 2.0944], "centre_to_wheel": 0.1, "wheel_radius": 0.0177},
            "servo": {"points": [[0, 0], [4, 0], [10, 2.75], [20, 4.8]]},
            "max_shaft_speed": 4.8,
            "speed_limit": 0.085,
            "heading_gain": 5.0,
        },
        "start": [0.0, 0.0, 0.0],
        "listen": "127.0.0.1:0",
        "peers": [text(PEER_ADDR)],
        "lab": text(LAB_ADDR),
        "arena": [-1.0, -1.0, 1.0, 1.0],
        "body": {"kind": "twin", "address": text(LAB_ADDR)},
    }
    return RobotConfig(raw, tmp_path / "robot-3.json")


def test_strangers_other_runs_and_other_addresses_are_counted_and_dropped(tmp_path):
    link = Link(config(tmp_path))
    lab = LAB_ADDR
    good = frame(KEY, POSE, RUN, LAB, 5, 1, 2, 0, 1, 1.0, 0.1, 0.2, 0.3, 1.0)
    assert link.check(good, lab)[2][4:7] == (0.1, 0.2, 0.3)
    assert link.check(good, lab) is None  # the same again
    stranger = frame(bytes(32), POSE, RUN, LAB, 5, 2, 2, 0, 1, 1.0, 0.1, 0.2, 0.3, 1.0)
    assert link.check(stranger, lab) is None
    other_run = frame(KEY, POSE, RUN + 1, LAB, 5, 3, 2, 0, 1, 1.0, 0.1, 0.2, 0.3, 1.0)
    assert link.check(other_run, lab) is None
    elsewhere = frame(KEY, POSE, RUN, LAB, 5, 4, 2, 0, 1, 1.0, 0.1, 0.2, 0.3, 1.0)
    assert link.check(elsewhere, ELSEWHERE) is None
    off_floor = frame(KEY, POSE, RUN, LAB, 5, 5, 2, 0, 1, 1.0, 9.0, 0.2, 0.3, 1.0)
    assert link.check(off_floor, lab) is None
    assert link.check(good[:-1], lab) is None
    assert link.dropped == {
        "duplicate": 1,
        "unauthenticated": 2,
        "other_run": 1,
        "wrong_address": 1,
        "out_of_range": 1,
    }
    link.close()


def test_a_robot_on_a_port_of_the_os_s_choice_tells_the_lab_where_it_listens(tmp_path):
    lab = _HELD[0]
    lab.settimeout(2.0)
    link = Link(config(tmp_path))
    link.say_listening()
    link.say_listening()  # within 0.1 s of the first: not sent again
    data, source = lab.recvfrom(2048)
    assert source == link.sock.getsockname()
    _, _, kind, run, sender, _, _, _ = HEADER.unpack_from(data)
    assert (kind, run, sender) == (RUN_CONTROL, RUN, 2)
    assert data[HEADER.size] == LISTENING
    assert tag(KEY, data[:-16]) == data[-16:]
    lab.settimeout(0.3)
    try:
        extra = lab.recvfrom(2048)
    except socket.timeout:
        extra = None
    assert extra is None, "said once per 0.1 s"
    link.close()
    # Without a lab to tell there is no one to say it to.
    alone = config(tmp_path)
    alone.lab = None
    quiet = Link(alone)
    quiet.say_listening()
    try:
        said = lab.recvfrom(2048)
    except socket.timeout:
        said = None
    assert said is None
    quiet.close()
