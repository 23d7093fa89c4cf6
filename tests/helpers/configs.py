"""Small run configs for tests."""

from navexp import registry
from navexp.config.groups import SimConfig
from navexp.config.scenarios import ScenarioConfig
from navexp.run_config import Config


def make_config(controller="integrated", scenario="crowd", density=0.05, episodes=16, **sim):
    """A small run config for tests (an unknown controller is refused, never swapped)."""
    ctrl = registry.controller(controller).config()
    sim_cfg = SimConfig(episodes=episodes, progress=False, **sim)
    return Config(
        controller=ctrl, scenario=ScenarioConfig(name=scenario, density=density), sim=sim_cfg
    )
