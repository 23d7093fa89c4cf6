"""Scenario samplers (Python side): initial states of one episode as arrays.

A sampler class takes ``(config, horizon, robot_radius)`` and is a
:class:`Scenario`, whose ``sample(rng)`` draws one episode (:class:`EpisodeSample`)
from a NumPy ``Generator`` seeded per episode. Which sampler a scenario name
uses is said once, in :data:`navexp.registry.SCENARIOS`
(:func:`navexp.registry.scenario_of` builds the one of a run).
"""

from navexp.scenarios.base import EpisodeSample, Scenario

__all__ = ["EpisodeSample", "Scenario"]
