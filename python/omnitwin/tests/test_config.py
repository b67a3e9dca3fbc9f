"""A bad configuration or parameter is an error naming the file and the field."""

import json

import pytest

from omnitwin.config import ConfigError, RobotConfig
from test_protocol import config


def test_a_missing_field_and_a_bad_address_are_named(tmp_path):
    path = tmp_path / "robot-1.json"
    path.write_text(json.dumps({"run": 1}))
    with pytest.raises(ConfigError, match="robot-1.json: missing field agent"):
        RobotConfig.load(path)
    path.write_text("{not json")
    with pytest.raises(ConfigError, match="robot-1.json: not JSON"):
        RobotConfig.load(path)
    with pytest.raises(ConfigError, match="no-such.json"):
        RobotConfig.load(tmp_path / "no-such.json")
    raw = config(tmp_path).raw
    raw["listen"] = "nowhere"
    with pytest.raises(ConfigError, match="listen: 'nowhere' is not host:port"):
        RobotConfig(raw, path)


def test_a_law_s_parameter_is_checked_by_its_field(tmp_path):
    cfg = config(tmp_path)
    cfg.params = {"gain": -1.0, "spacing": "far"}
    with pytest.raises(ConfigError, match=r"controller.params.gain: -1.0: give a number in \[0.0, 10.0\]"):
        cfg.param("gain", lo=0.0, hi=10.0)
    with pytest.raises(ConfigError, match="controller.params.spacing: 'far' is not a number"):
        cfg.param("spacing")
    with pytest.raises(ConfigError, match="controller.params.range: missing"):
        cfg.param("range")
    assert cfg.param("range", default=3.0) == 3.0
