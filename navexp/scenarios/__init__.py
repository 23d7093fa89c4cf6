"""Scenario samplers (Python side): initial states of one episode as arrays.

:func:`build_scenario` turns a scenario config into a :class:`Scenario`, whose
``sample(rng)`` draws one episode (:class:`EpisodeSample`) from a NumPy
``Generator`` seeded per episode (ALGORITHM.md section 7).
"""

from navexp.scenarios.base import EpisodeSample, Scenario, build_scenario

__all__ = ["EpisodeSample", "Scenario", "build_scenario"]
