"""Value rules of navexp.config.validate: each broken rule names its key."""

import dataclasses

import pytest

from navexp.config.scenarios import PedestrianScenarioConfig
from navexp.config.vo import VOControllerConfig
from navexp.errors import ConfigError
from navexp.run_config import Config, config_from_dict, flatten, validate

BASE = Config()
VO = dataclasses.replace(BASE, controller=VOControllerConfig())
PED = dataclasses.replace(BASE, scenario=PedestrianScenarioConfig())

CASES = [
    (BASE, "robot", "radius", -0.1),
    (BASE, "controller", "gain", 0.0),
    (BASE, "controller", "fallback", "stop"),
    (BASE, "controller", "look_ahead", 0.0),
    (VO, "controller", "horizon", 0.0),
    (VO, "controller", "candidates", 1),
    (VO, "controller", "shape", "box"),
    (VO, "controller", "velocity_noise_std", -1.0),
    (BASE, "scenario", "obstacle_speed_max", -1.0),
    (BASE, "scenario", "radius_max", 0.1),
    (BASE, "scenario", "walls", "maze"),
    (BASE, "scenario", "group_size_max", 1),
    (BASE, "scenario", "width", 0.0),
    (PED, "scenario", "dataset", "mall"),
    (PED, "scenario", "max_distance", 5.0),
    (PED, "scenario", "pedestrian_radius", 0.0),
    (VO, "sensor", "range", 0.0),
    (BASE, "sensor", "fov", 7.0),
    (BASE, "sensor", "dropout", 1.0),
    (BASE, "sensor", "noise_std", -0.1),
    (BASE, "sim", "seed", -1),
    (BASE, "sim", "chunk_size", 0),
    (BASE, "sim", "trace_episodes", -1),
]


@pytest.mark.parametrize("base,group,key,value", CASES)
def test_each_rule_names_its_key(base, group, key, value):
    bad = dataclasses.replace(
        base, **{group: dataclasses.replace(getattr(base, group), **{key: value})}
    )
    with pytest.raises(ConfigError, match=rf"^{group}\.{key}={value!r}: must be"):
        validate(bad)


def test_defaults_are_valid():
    for cfg in (BASE, VO, PED):
        assert validate(cfg) is cfg


def test_config_from_dict_round_trip_and_unknown_keys():
    data = {
        "controller": {"name": "vo", "horizon": 3.0},
        "scenario": {"name": "groups", "density": 0.1},
    }
    cfg = config_from_dict(data)
    assert cfg.controller.horizon == 3.0 and cfg.scenario.name == "groups"
    assert flatten(cfg)["scenario.density"] == 0.1
    with pytest.raises(ConfigError, match=r"controller\.look_ahead: unknown key"):
        config_from_dict({"controller": {"name": "vo", "look_ahead": 2.0}})
    with pytest.raises(ConfigError, match="controller.name='pid'"):
        config_from_dict({"controller": {"name": "pid"}})
