"""Shared fixtures: small configs and random-state helpers."""

import numpy as np
import pytest

from navexp.config import (
    Config,
    IntegratedControllerConfig,
    ScenarioConfig,
    SimConfig,
    VOControllerConfig,
)


def make_config(controller="integrated", scenario="crowd", density=0.05, episodes=16, **sim):
    """A small run config for tests."""
    ctrl = IntegratedControllerConfig() if controller == "integrated" else VOControllerConfig()
    sim_cfg = SimConfig(episodes=episodes, progress=False, **sim)
    return Config(
        controller=ctrl, scenario=ScenarioConfig(name=scenario, density=density), sim=sim_cfg
    )


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
