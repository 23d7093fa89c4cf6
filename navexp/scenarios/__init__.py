"""Scenario samplers (Python side): initial states of one episode as arrays.

:func:`build_scenario` turns a scenario config into a :class:`Scenario`, whose
``sample(rng)`` draws one episode (:class:`EpisodeSample`) from a NumPy
``Generator`` seeded per episode. Which sampler a scenario name uses is said
once, in :data:`navexp.config.SCENARIOS`.
"""

from navexp.scenarios.base import EpisodeSample, Scenario


def build_scenario(cfg, horizon: float, robot_radius: float) -> Scenario:
    """The :class:`Scenario` of a scenario config (its registered sampler); most callers
    have a whole run and use :func:`scenario_of`.

    Parameters
    ----------
    cfg : a scenario config dataclass
        Its ``sampler`` names the class (from the registry).
    horizon : float
        The episode's ``sim.max_time``, s: bounds which recorded pedestrians an
        episode needs; it never changes what an episode sees.
    robot_radius : float
        ``robot.radius``, m: crossing scenarios keep agents' starts this far (plus
        their own radius and spacing) from the robot's start and target.
    """
    return cfg.sampler(cfg, horizon, robot_radius)


def scenario_of(run) -> Scenario:
    """The :class:`Scenario` of a run (a :class:`navexp.config.Config`): its scenario
    config with the run's ``sim.max_time`` and ``robot.radius`` (there is no default
    robot radius: the robot's config is the one source)."""
    return build_scenario(run.scenario, run.sim.max_time, run.robot.radius)


__all__ = ["EpisodeSample", "Scenario", "build_scenario", "scenario_of"]
