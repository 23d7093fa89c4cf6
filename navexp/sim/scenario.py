"""The scenario of a run: its registered sampler built from the run's config."""

from __future__ import annotations

from navexp.registry import SCENARIOS
from navexp.scenarios.base import Scenario


def build_scenario(cfg, horizon: float, robot_radius: float) -> Scenario:
    """The :class:`Scenario` of a scenario config (its registered
    sampler); most callers have a whole run and use :func:`scenario_of`.

    Parameters
    ----------
    cfg : a scenario config dataclass
        Its ``name`` picks the sampler.
    horizon : float
        The episode's ``sim.max_time``, s: bounds which recorded pedestrians an
        episode needs; it never changes what an episode sees.
    robot_radius : float
        ``robot.radius``, m: crossing scenarios keep agents' starts this far (plus
        their own radius and spacing) from the robot's start and target.
    """
    return SCENARIOS[cfg.name].sampler(cfg, horizon, robot_radius)


def scenario_of(run) -> Scenario:
    """The :class:`Scenario` of a run (a
    :class:`navexp.run_config.Config`): its scenario config with the run's
    ``sim.max_time`` and ``robot.radius`` (there is no default robot radius: the
    robot's config is the one source)."""
    return build_scenario(run.scenario, run.sim.max_time, run.robot.radius)
