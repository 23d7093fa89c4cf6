"""Reactive crowds' properties and the crossing scenarios: separation columns, goals,
CrowdNav's scenes, reproducibility."""

import math

import numba
import numpy as np
import pandas as pd
import pytest

from navexp.kernels import records as R
from navexp.kernels.records import Obstacles
from navexp.kernels.separation import crowd_separation, group_leads
from navexp.run_config import config_from_dict, validate
from navexp.sim.batch import run_batch, run_batch_with_traces
from navexp.sim.crowd_alone import crowd_positions
from navexp.sim.scenario import build_scenario, scenario_of
from tests.helpers.crowds import (
    crossing_cfg,
)


def test_crowd_separation_matches_brute_force():
    rng = np.random.default_rng(2)
    for _ in range(50):
        n = int(rng.integers(0, 30))
        x, y = rng.uniform(0, 4, n), rng.uniform(0, 4, n)
        radius = np.where(rng.random(n) < 0.2, 0.0, rng.uniform(0.2, 0.5, n))  # some absent
        group = np.sort(rng.integers(0, max(n // 2, 1), n))  # consecutive groups
        obs = Obstacles(
            x,
            y,
            np.zeros(n),
            np.zeros(n),
            radius,
            group,
            n,
            np.zeros(1),
            np.zeros(1),
            np.zeros((0, 4)),
            0,
            np.zeros((0, 2)),
            0,
        )
        last = np.full((n, n), -2, dtype=np.int32)
        order, lead = rng.permutation(n), group_leads(obs)  # any start order
        best, begun = crowd_separation(obs, last, 0, order, lead)
        sep = np.hypot(x[:, None] - x, y[:, None] - y) - radius[:, None] - radius
        valid = (radius[:, None] > 0) & (radius > 0) & (group[:, None] != group)
        expect = sep[valid].min() if valid.any() else np.inf
        assert best == pytest.approx(expect, abs=1e-12)
        touching_groups = {
            (group[i], group[j])
            for i, j in zip(*np.nonzero(valid & (sep <= 0)), strict=True)
            if i < j
        }
        assert begun == len(touching_groups)
        assert crowd_separation(obs, last, 1, order, lead)[1] == 0  # the same contacts go on
        assert crowd_separation(obs, last, 3, order, lead)[1] == begun  # after a gap: anew
        present = order[: int((radius > 0).sum())]
        assert np.all(np.diff(x[present]) >= 0) and np.all(radius[present] > 0)  # sorted by x


def test_reactive_crowd_redraws_goals_inside_the_region():
    cfg = validate(config_from_dict({"scenario": {"crowd_model": "orca", "density": 0.02}}))
    scenario = scenario_of(cfg)
    samples = [scenario.sample(np.random.default_rng(i)) for i in range(10)]
    xy = crowd_positions(cfg, samples, 2000)  # 200 s: every moving agent reaches goals
    first_goal = np.stack([s.agents[:, [R.G_GOAL_X, R.G_GOAL_Y]] for s in samples])
    moving = np.stack([s.agents[:, R.G_SPEED] for s in samples]) > 0.2
    walked = np.nansum(np.hypot(*np.diff(xy, axis=1).transpose(3, 0, 1, 2)), axis=1)
    to_first = np.hypot(*(first_goal - xy[:, 0]).transpose(2, 0, 1))
    assert (walked[moving] > to_first[moving] + 5.0).mean() > 0.9  # walked on past it
    x_min, x_max, y_min, y_max = scenario.bounds
    assert np.nanmin(xy[..., 0]) > x_min - 1 and np.nanmax(xy[..., 0]) < x_max + 1
    assert np.nanmin(xy[..., 1]) > y_min - 1 and np.nanmax(xy[..., 1]) < y_max + 1


@pytest.mark.parametrize("name", ["circle_crossing", "square_crossing"])
def test_crossing_scenarios_follow_crowdnav(name):
    cfg = crossing_cfg(name=name, humans=8)
    scenario = build_scenario(cfg.scenario, cfg.sim.max_time, 0.3)
    gap = 2 * 0.3 + 0.2
    for seed in range(200):
        a = scenario.sample(np.random.default_rng(seed)).agents
        start, goal = a[:, [R.G_X, R.G_Y]], a[:, [R.G_GOAL_X, R.G_GOAL_Y]]
        with_robot_s = np.vstack([[0.0, -4.0], start])
        with_robot_g = np.vstack([[0.0, 4.0], goal])
        d_s = np.hypot(*(with_robot_s[:, None] - with_robot_s).transpose(2, 0, 1))
        d_g = np.hypot(*(with_robot_g[:, None] - with_robot_g).transpose(2, 0, 1))
        np.fill_diagonal(d_s, np.inf)
        np.fill_diagonal(d_g, np.inf)
        assert d_s.min() >= gap and d_g.min() >= gap
        assert np.all(a[:, [R.G_VX, R.G_VY]] == 0) and np.all(a[:, R.G_SPEED] == 1.0)
        if name == "circle_crossing":
            np.testing.assert_array_equal(goal, -start)
            assert np.all(np.abs(start - 4.0 * start / np.hypot(*start.T)[:, None]) <= 0.5 * 2)
            assert np.all(np.abs(np.hypot(*start.T) - 4.0) <= 0.5 * math.sqrt(2))
        else:
            assert np.all(np.sign(start[:, 0]) == -np.sign(goal[:, 0]))
            assert np.abs(np.vstack([start, goal])).max() <= 5.0


def test_crossing_rows_are_reproducible_and_every_model_starts_alike():
    one = run_batch(crossing_cfg(**{"humans": 5}))
    cfg = config_from_dict(
        {
            "scenario": {"name": "circle_crossing", "crowd_model": "social_force"},
            "sim": {"max_time": 25.0, "progress": False},
        }
    )
    other = run_batch(cfg)
    assert one.seed.tolist() == other.seed.tolist()  # same starts for every crowd model
    again = run_batch(crossing_cfg(**{"humans": 5}))
    assert one.equals(again)
    assert one.crowd_min_separation.notna().all() and (one.crowd_collisions >= 0).all()


@pytest.mark.parametrize(
    "scenario",
    [
        {"name": "crowd", "crowd_model": "social_force", "density": 0.08, "robot_visible": True},
        {"name": "circle_crossing", "crowd_model": "orca", "robot_visible": True},
    ],
)
def test_reactive_rows_same_for_one_and_two_threads(scenario):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one numba thread here: a threads test cannot fail on it")
    cfg = validate(
        config_from_dict(
            {
                "scenario": scenario,
                "sim": {"episodes": 40, "chunk_size": 16, "max_time": 40.0, "progress": False},
            }
        )
    )
    numba.set_num_threads(1)
    one = run_batch(cfg)
    numba.set_num_threads(2)
    two = run_batch(cfg)
    pd.testing.assert_frame_equal(one, two)
    assert one.steps.nunique() > 1  # episodes that differ: a mix-up would show


def test_crowd_columns_agree_with_the_traced_positions():
    # the kernel's crowd_min_separation and crowd_collisions against the obstacle trace
    cfg = validate(
        config_from_dict(
            {
                "scenario": {"name": "circle_crossing", "humans": 8, "robot_visible": True},
                "sim": {
                    "episodes": 30,
                    "trace_episodes": 30,
                    "max_time": 25.0,
                    "progress": False,
                    "stop_on_collision": False,
                },
            }
        )
    )
    result = run_batch_with_traces(cfg)
    rows = result.episodes.set_index("episode")
    for e, trace in result.obstacle_trace.groupby("episode"):
        xy = trace.pivot(index="step", columns="obstacle", values=["x", "y"])
        pos = np.stack([xy["x"].to_numpy(), xy["y"].to_numpy()], axis=-1)  # (steps, n, 2)
        d = np.linalg.norm(pos[:, :, None] - pos[:, None], axis=-1) - 2 * 0.3
        upper = np.triu(np.ones(d.shape[1:], dtype=bool), 1)
        touching = d[:, upper] <= 0
        begun = touching[0].sum() + (touching[1:] & ~touching[:-1]).sum()
        assert rows.loc[e, "crowd_min_separation"] == pytest.approx(d[:, upper].min(), abs=1e-12)
        assert rows.loc[e, "crowd_collisions"] == begun
    assert rows.crowd_collisions.sum() > 0  # contacts happened: their count was checked
