"""The base drive: what the wheels give is what was asked within the limits, the limits
hold beyond them, and the servo curve's dead band is skipped."""

import math

from omnitwin.drive import BaseDrive
from test_protocol import config


def test_a_velocity_within_the_limits_is_what_the_wheels_give(tmp_path):
    base = BaseDrive(config(tmp_path))
    omega, servo, velocity, yaw = base.drive(0.4, (0.03, -0.02), 0.1)
    assert math.hypot(velocity[0] - 0.03, velocity[1] + 0.02) < 1e-9
    assert abs(yaw - 0.1) < 1e-9
    assert all(abs(c) >= 4.0 for c in servo if c != 0.0), "past the dead band"
    assert all(math.copysign(1, c) == math.copysign(1, w) for c, w in zip(servo, omega))


def test_too_fast_is_limited_first_in_travel_then_at_the_shafts(tmp_path):
    base = BaseDrive(config(tmp_path))
    _, _, velocity, _ = base.drive(0.0, (1.0, 0.0), 0.0)
    assert abs(math.hypot(*velocity) - 0.085) < 1e-9
    omega, servo, _, _ = base.drive(0.0, (0.0, 0.0), 100.0)
    assert max(abs(w) for w in omega) <= 4.8 + 1e-12
    assert max(abs(c) for c in servo) <= 20.0 + 1e-12


def test_a_stop_is_no_servo_command(tmp_path):
    base = BaseDrive(config(tmp_path))
    omega, servo, velocity, yaw = base.drive(1.0, (0.0, 0.0), 0.0)
    assert omega == [0.0, 0.0, 0.0] and servo == [0.0, 0.0, 0.0]
    assert base.servo_command(float("nan")) == 0.0
