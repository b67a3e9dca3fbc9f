"""A robot's base as its controller drives it (docs/control.md): a world velocity and yaw
rate limited to the robot's top speed, turned to the body frame and allocated to the
three wheels through its geometry, scaled down together so that no shaft passes its
limit, each shaft speed turned into a servo command through the servo curve's inverse;
and the velocity those wheels give, for the broadcast and the observer."""

import math


def wrap_angle(a):
    """`a` (rad) in (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def _inverse3(m):
    """The inverse of the 3x3 matrix `m` (rows)."""
    (a, b, c), (d, e, f), (g, h, i) = m
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if abs(det) < 1e-12:
        raise ValueError("the wheel angles give no allocation: two wheels drive alike")
    return [
        [(e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det],
        [(f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det],
        [(d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det],
    ]


class BaseDrive:
    """The wheels of one robot, from its configuration (`RobotConfig`)."""

    def __init__(self, cfg):
        l, radius = cfg.centre_to_wheel, cfg.wheel_radius
        # Shaft speed of wheel i from the body velocity (vx, vy, r): its rolling direction.
        self.to_wheels = [[-math.sin(a) / radius, math.cos(a) / radius, l / radius] for a in cfg.wheel_angles]
        self.to_body = _inverse3(self.to_wheels)
        self.points = cfg.servo_points
        self.max_shaft = cfg.max_shaft_speed
        self.speed_limit = cfg.speed_limit
        # The servo curve is searched past its dead band only, where speed grows strictly.
        self.live_from = max((i for i, p in enumerate(self.points) if p[1] == 0.0), default=0)

    def drive(self, psi, velocity, yaw_rate):
        """(shaft speeds, servo commands, achieved world velocity, achieved yaw rate) for
        world velocity `velocity` (m/s) and `yaw_rate` (rad/s) of a robot heading `psi`."""
        vx, vy = velocity
        speed = math.hypot(vx, vy)
        if speed > self.speed_limit:
            vx, vy = vx * self.speed_limit / speed, vy * self.speed_limit / speed
        c, s = math.cos(psi), math.sin(psi)
        body = (c * vx + s * vy, -s * vx + c * vy, yaw_rate)
        omega = [row[0] * body[0] + row[1] * body[1] + row[2] * body[2] for row in self.to_wheels]
        return self.wheels(psi, omega)

    def wheels(self, psi, omega):
        """The same for shaft speeds `omega` (rad/s) a controller chose itself, saturated
        at the shaft limit first."""
        peak = max(abs(w) for w in omega)
        if peak > self.max_shaft:
            omega = [w * self.max_shaft / peak for w in omega]
        servo = [self.servo_command(w) for w in omega]
        bx, by, r = (sum(row[k] * omega[k] for k in range(3)) for row in self.to_body)
        c, s = math.cos(psi), math.sin(psi)
        return omega, servo, (c * bx - s * by, s * bx + c * by), r

    def servo_command(self, speed):
        """The servo command for a shaft speed (rad/s): the servo curve's inverse, past its
        dead band."""
        if speed == 0.0 or not math.isfinite(speed):
            return 0.0
        pts = self.points[self.live_from:]
        s = min(abs(speed), self.points[-1][1])
        for (c0, s0), (c1, s1) in zip(pts, pts[1:]):
            if s <= s1:
                t = (s - s0) / (s1 - s0) if s1 > s0 else 1.0
                return math.copysign(c0 + min(max(t, 0.0), 1.0) * (c1 - c0), speed)
        return math.copysign(pts[-1][0], speed)
