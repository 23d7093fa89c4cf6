"""A crowd without a controller: positions of a crowd model's agents over time, with the
robot on given poses (what the checks against RVO2 and PySocialForce and the crowd
benchmark run)."""

from __future__ import annotations

import numpy as np

from navexp.kernels.crowd_run import crowd_kernel
from navexp.registry import CROWD_MODELS
from navexp.run_config import Config, validate
from navexp.scenarios import EpisodeSample, Scenario
from navexp.sim.batch import kernel_setup
from navexp.sim.chunk import stack_samples
from navexp.sim.scenario import scenario_of


def crowd_positions(
    cfg: Config,
    samples: list[EpisodeSample],
    steps: int,
    robot_poses: np.ndarray | None = None,
    scenario: Scenario | None = None,
    record: bool = True,
) -> np.ndarray:
    """Disc positions of ``samples`` moved by ``cfg.scenario.crowd_model`` for ``steps``
    periods of ``sim.dt``.

    Parameters
    ----------
    cfg : Config
        The run whose scenario, crowd model, robot and ``sim.dt`` apply.
    samples : list of EpisodeSample
        Initial states (e.g. from ``scenario.sample`` or built by hand).
    steps : int
    robot_poses : ndarray, shape (E, steps, 3), optional
        The robot's ``x, y, theta`` at each period (it moves at ``robot.speed`` along
        its heading, as the crowd sees it); default: parked far away.
    scenario : Scenario, optional
        The sampler (default: built from ``cfg``).
    record : bool
        False keeps only the start positions (for timing).

    Returns
    -------
    ndarray, shape (E, steps + 1, D, 2)
        ``x, y`` (m) of each disc, NaN where absent (``(E, 1, D, 2)`` unless ``record``).
    """
    validate(cfg)
    scenario = scenario or scenario_of(cfg)
    crowd = stack_samples(samples, cfg, scenario)
    n = len(samples)
    if robot_poses is None:
        robot_poses = np.tile([1e6, 1e6, 0.0], (n, steps, 1))
    out = np.full((n, steps + 1 if record else 1, crowd.discs.shape[1], 2), np.nan)
    kernel = crowd_kernel(CROWD_MODELS[cfg.scenario.crowd_model].kernel)
    seeds = np.arange(1, n + 1, dtype=np.uint64)
    kernel(
        kernel_setup(cfg, scenario),
        *crowd,
        seeds,
        np.ascontiguousarray(robot_poses, float),
        steps,
        out,
    )
    return out
