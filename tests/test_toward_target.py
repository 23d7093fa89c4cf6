"""The benchmark's floor controller (:mod:`navexp.bench.toward_target`): it keeps the
controller contract, is no controller a study can run, and turns toward the target; the
floor's kernel is the run's with that controller in its place."""

import math

import numpy as np
import pytest

from navexp import contracts, registry
from navexp.bench import crowd_benchmark, toward_target
from navexp.kernels.episode import episode_kernel
from navexp.sim.batch import batch_kernel
from navexp.sim.scenario import scenario_of
from tests.helpers.kernel_records import setup as kernel_setup


def test_it_keeps_the_controller_contract_and_is_not_registered():
    contracts.check_plugin(contracts.CONTROLLER, "toward_target", toward_target)
    assert all(entry.kernel is not toward_target for entry in registry.CONTROLLERS.values())


def test_it_turns_toward_the_target_across_the_wrap(rng):
    dt = 0.1
    setup = kernel_setup(dt=dt)
    p = toward_target.params(crowd_benchmark.crossing_run("vo", 5, 1))[0]
    ws = toward_target.workspace(p, setup, None, None)
    tried = 0
    while tried < 400:
        x, y, tx, ty = rng.uniform(-5, 5, 4)
        theta = rng.uniform(-math.pi, math.pi)
        error = math.atan2(ty - y, tx - x) - theta  # in (-2 pi, 2 pi)
        if abs(abs(error) - math.pi) < 1e-6:
            continue  # the target right behind: turning either way is right
        tried += 1
        wrapped = error - 2 * math.pi * round(error / (2 * math.pi))  # in (-pi, pi)
        u = toward_target.decide(p, setup, x, y, theta, tx, ty, 0, 0, ws)
        assert u == pytest.approx(wrapped / dt, abs=1e-9)
    # a target across the wrap, 19 degrees to the left: turn left, not the long way right
    assert toward_target.decide(p, setup, 0.0, 0.0, 3.0, -1.0, -0.2, 0, 0, ws) > 0


def test_the_floor_kernel_is_the_runs_with_the_controller_replaced():
    cfg = crowd_benchmark.crossing_run("vo", 5, 4)
    scenario = scenario_of(cfg)
    run, floor = batch_kernel(cfg, scenario), crowd_benchmark.floor_kernel(cfg, scenario)
    assert floor.kernel is episode_kernel(
        toward_target,
        registry.CROWD_MODELS["orca"].kernel,
        registry.ROBOT_MODELS[cfg.robot.model].kernel,
    )
    assert floor.params.dtype == toward_target.PARAMS
    assert floor.params[0]["d_safe"] == cfg.controller.d_safe
    np.testing.assert_array_equal(floor.setup, run.setup)
    np.testing.assert_array_equal(floor.offsets, run.offsets)
