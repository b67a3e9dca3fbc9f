"""A robot's configuration: the JSON `omnitwin robot-config` writes for `omnitwin-robot`
(and `omnitwin world --controller-cmd` for each robot it starts), read once and checked,
each error naming the file and the field."""

import json
import math

from .protocol import lab_key


class ConfigError(ValueError):
    """A configuration that cannot be used: the message names the file and the field."""


def parse_address(text, field):
    """`host:port` (an IPv6 host in brackets) as a socket address; a bad one is a
    `ValueError` naming `field`."""
    try:
        host, port = text.rsplit(":", 1)
        host = host.strip("[]")
        port = int(port)
    except (AttributeError, ValueError):
        raise ValueError(f"{field}: {text!r} is not host:port") from None
    if not 0 <= port <= 65535:
        raise ValueError(f"{field}: port {port} is not in 0 to 65535")
    return host, port


class RobotConfig:
    """What a robot's program needs: who it is, its lab (run, key, addresses), its body's
    geometry, servo curve and limits, its start, target and obstacles, and the scene's
    `[controller]` (`kind`, `params`) for a law that takes parameters."""

    def __init__(self, raw, path="<config>"):
        self.path = str(path)
        self.raw = raw
        try:
            self._read(raw)
        except KeyError as e:
            raise ConfigError(f"{self.path}: missing field {e.args[0]}: write it with `omnitwin robot-config`") from None
        except (TypeError, ValueError) as e:
            raise ConfigError(f"{self.path}: {e}") from None

    @classmethod
    def load(cls, path):
        """The configuration in the JSON file `path`."""
        try:
            with open(path) as f:
                raw = json.load(f)
        except OSError as e:
            raise ConfigError(f"{path}: {e.strerror or e}") from None
        except json.JSONDecodeError as e:
            raise ConfigError(f"{path}: not JSON ({e})") from None
        if not isinstance(raw, dict):
            raise ConfigError(f"{path}: not a robot's configuration (a JSON object)")
        return cls(raw, path)

    def _read(self, raw):
        agent = raw["agent"]
        self.run = int(raw["run"])
        self.key = lab_key(raw["key"])
        self.robots = int(raw["robots"])
        self.robot = int(agent["robot"])
        if not 0 <= self.robot < self.robots:
            raise ValueError(f"agent.robot {self.robot}: the lab has robots 0 to {self.robots - 1}")
        self.period = _positive(agent["period"], "agent.period")
        geometry = agent["geometry"]
        self.wheel_angles = [float(a) for a in geometry["wheel_angles"]]
        if len(self.wheel_angles) != 3:
            raise ValueError("agent.geometry.wheel_angles: give three angles (rad)")
        self.centre_to_wheel = _positive(geometry["centre_to_wheel"], "agent.geometry.centre_to_wheel")
        self.wheel_radius = _positive(geometry["wheel_radius"], "agent.geometry.wheel_radius")
        self.servo_points = [(float(c), float(s)) for c, s in agent["servo"]["points"]]
        if len(self.servo_points) < 2:
            raise ValueError("agent.servo.points: give at least two [command, speed] points")
        self.max_shaft_speed = _positive(agent["max_shaft_speed"], "agent.max_shaft_speed")
        self.speed_limit = _positive(agent["speed_limit"], "agent.speed_limit")
        self.heading_gain = float(agent.get("heading_gain", 0.0))
        target = agent.get("target")
        self.target = tuple(float(v) for v in target["position"]) if target else None
        self.start = tuple(float(v) for v in raw["start"])
        self.listen = parse_address(raw["listen"], "listen")
        self.body = parse_address(raw["body"]["address"], "body.address")
        self.peers = [parse_address(p, "peers") for p in raw["peers"]]
        self.lab = parse_address(raw["lab"], "lab") if raw.get("lab") else None
        self.has_arena = bool(raw.get("arena"))
        self.arena = tuple(float(v) for v in (raw.get("arena") or [-100.0, -100.0, 100.0, 100.0]))
        self.max_run_time = float(raw.get("max_run_time_s", 86400.0))
        self.obstacles = raw.get("obstacles") or []
        controller = raw.get("controller") or {}
        self.kind = controller.get("kind", "thesis")
        self.params = controller.get("params") or {}

    def param(self, name, default=None, lo=-math.inf, hi=math.inf):
        """The scene's `[controller.params]` field `name` as a number in [lo, hi], else
        `default` when it is left out; a bad one is a `ConfigError` naming it."""
        value = self.params.get(name, default)
        if value is None:
            raise ConfigError(f"{self.path}: controller.params.{name}: missing; give it in the scene's [controller.params]")
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ConfigError(f"{self.path}: controller.params.{name}: {value!r} is not a number") from None
        if not (lo <= value <= hi):
            raise ConfigError(f"{self.path}: controller.params.{name}: {value}: give a number in [{lo}, {hi}]")
        return value


def _positive(value, field):
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{field}: {value}: give a positive number")
    return value
