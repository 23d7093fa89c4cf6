"""The benchmark's stage variants (each stage run twice per period) compute the same
rows as the episode kernel, so that their extra time is the stage's alone."""

import numpy as np
import pytest

from navexp.kernels import records as R
from navexp.kernels.episode import episode_kernel
from navexp.registry import CONTROLLERS, CROWD_MODELS, ROBOT_MODELS
from navexp.run_config import max_steps
from navexp.sim.batch import batch_kernel, run_chunk
from navexp.sim.chunk import sample_chunk
from navexp.sim.scenario import scenario_of
from tests.helpers.crowds import crossing_cfg


def rows(bk, cfg, chunk):
    n = cfg.sim.episodes
    outcome, metrics = np.empty(n, dtype=np.int64), np.empty((n, R.N_METRICS))
    steps = max_steps(cfg)
    run_chunk(
        bk, chunk, outcome, metrics, np.empty((0, steps + 1, R.N_TRACE)),
        np.empty((0, steps + 1, chunk.crowd.discs.shape[1], 2)),
    )  # fmt: skip
    return outcome, metrics


@pytest.mark.slow
@pytest.mark.parametrize("stage", ["react", "contact"])  # the subtle two: idempotent, pure
def test_a_stage_run_twice_leaves_the_rows_as_they_are(stage):
    cfg = crossing_cfg(robot_visible=True)  # ORCA reacts: every stage has work
    scenario = scenario_of(cfg)
    bk = batch_kernel(cfg, scenario)
    chunk = sample_chunk(cfg, scenario, np.arange(cfg.sim.episodes))
    modules = (
        CONTROLLERS[cfg.controller.name].kernel,
        CROWD_MODELS[scenario.motion].kernel,
        ROBOT_MODELS[cfg.robot.model].kernel,
    )
    variant = bk._replace(kernel=episode_kernel(*modules, twice=stage))
    assert variant.kernel is not bk.kernel
    full, twice = rows(bk, cfg, chunk), rows(variant, cfg, chunk)
    np.testing.assert_array_equal(twice[0], full[0])
    np.testing.assert_array_equal(twice[1], full[1])
