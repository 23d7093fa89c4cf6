"""Small run configs for tests."""

from navexp import registry
from navexp.config.groups import RobotConfig, SimConfig
from navexp.config.scenarios import ScenarioConfig
from navexp.run_config import Config

DUBINS_CONTROLLERS = [n for n, e in registry.CONTROLLERS.items() if "dubins" in e.robots]
"""The controllers that drive the Dubins car (the reference episode and laws are its)."""


def make_config(controller="integrated", scenario="crowd", density=0.05, episodes=16, **sim):
    """A small run config for tests (an unknown controller is refused, never swapped), with
    the first robot model the controller drives."""
    entry = registry.controller(controller)
    sim_cfg = SimConfig(episodes=episodes, progress=False, **sim)
    return Config(
        robot=RobotConfig(model=entry.robots[0]),
        controller=entry.config(),
        scenario=ScenarioConfig(name=scenario, density=density),
        sim=sim_cfg,
    )
