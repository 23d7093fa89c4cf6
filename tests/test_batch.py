"""run_batch: outcomes, properties of whole episodes, common random numbers,
determinism across thread counts, and the episode kernel against the NumPy reference."""

import dataclasses
import math
import time

import numba
import numpy as np
import pandas as pd
import pytest

from navexp import reference, run_batch, run_batch_with_traces
from navexp.errors import ConfigError
from navexp.kernels import records as R
from navexp.kernels.pcg64 import stream_of
from navexp.metrics import METRICS as DECLARED
from navexp.registry import CONTROLLERS
from navexp.sim.chunk import episode_seeds, episode_streams, kernel_seed, sample_chunk
from navexp.sim.scenario import scenario_of
from tests.helpers.configs import DUBINS_CONTROLLERS, make_config
from tests.helpers.kernel_records import run_kernel

METRICS = [m.name for m in DECLARED]  # every declared metric is a column of the frame


@pytest.mark.parametrize("controller", list(CONTROLLERS))
@pytest.mark.parametrize("scenario", ["crowd", "groups"])
def test_outcomes_are_exclusive_and_sum_to_batch(controller, scenario):
    df = run_batch(make_config(controller, scenario, density=0.1, episodes=40))
    assert len(df) == 40
    assert set(df["outcome"]) <= {"success", "collision", "timeout"}
    # each outcome agrees with the metrics it implies (computed apart from the outcome code)
    steps = round(df["sim.max_time"].iloc[0] / df["sim.dt"].iloc[0])
    assert (df.timeout == ((df.steps == steps) & (df.min_clearance > 0.25))).all()
    assert (
        df.outcome
        == np.where(df.collision, "collision", np.where(df.success, "success", "timeout"))
    ).all()
    assert df.loc[df.success, "time_to_goal"].notna().all()
    assert df.loc[~df.success, "time_to_goal"].isna().all()
    assert (df.loc[df.collision, "min_clearance"] <= 0.25).all()
    assert (df.loc[~df.collision, "min_clearance"] > 0.25).all()
    assert list(df.columns[:5]) == ["study", "controller", "scenario", "episode", "seed"]
    assert set(METRICS) <= set(df.columns)


@pytest.mark.parametrize("controller", list(CONTROLLERS))
def test_no_obstacles_reaches_target_in_time(controller):
    cfg = make_config(controller, density=0.0, episodes=4)
    df = run_batch(cfg)
    r_m = cfg.robot.speed / cfg.robot.max_turn_rate
    bound = (cfg.scenario.length + math.pi * r_m) / cfg.robot.speed + cfg.sim.dt
    assert df.success.all()
    assert (df.time_to_goal <= bound).all()
    assert (df.path_efficiency > 0.99).all()
    assert (df.min_clearance == np.inf).all()


@pytest.mark.parametrize("controller", DUBINS_CONTROLLERS)
def test_no_obstacles_from_a_bad_heading_turns_round(controller):
    # start facing away: the robot must turn (radius R_m) and still arrive within the bound
    cfg = make_config(controller, density=0.0, episodes=1)
    scenario = scenario_of(cfg)
    sample = scenario.sample(np.random.default_rng(0))
    sample.pose[2] = math.pi
    outcome, metrics = run_kernel(cfg, [sample])
    r_m = cfg.robot.speed / cfg.robot.max_turn_rate
    bound = (cfg.scenario.length + math.pi * r_m) / cfg.robot.speed + cfg.sim.dt
    assert outcome[0] == R.OUTCOME_SUCCESS
    assert metrics[0, R.M_STEPS] * cfg.sim.dt <= bound
    assert metrics[0, R.M_STEPS] * cfg.sim.dt > cfg.scenario.length  # it did turn round
    assert metrics[0, R.M_STEPS] == reference.run_episode(cfg, sample, scenario.bounds)["steps"]


def test_same_crowd_for_both_controllers():
    a = make_config("integrated", episodes=8)
    b = make_config("vo", episodes=8)
    sa = [scenario_of(a).sample(np.random.default_rng(s)) for s in episode_seeds(a, np.arange(8))]
    sb = [scenario_of(b).sample(np.random.default_rng(s)) for s in episode_seeds(b, np.arange(8))]
    for x, y in zip(sa, sb, strict=True):
        np.testing.assert_array_equal(x.anchors, y.anchors)
        np.testing.assert_array_equal(x.discs, y.discs)
    da, db = run_batch(a), run_batch(b)
    np.testing.assert_array_equal(da.seed, db.seed)
    # and different episodes differ
    assert not np.array_equal(sa[0].anchors, sa[1].anchors)


def test_episode_seed_depends_on_scenario_not_controller_gain():
    a = make_config("integrated", episodes=4)
    b = dataclasses.replace(a, controller=dataclasses.replace(a.controller, look_ahead=2.0))
    c = dataclasses.replace(a, scenario=dataclasses.replace(a.scenario, density=0.06))
    assert (run_batch(a).seed == run_batch(b).seed).all()
    assert not (run_batch(a).seed == run_batch(c).seed).any()


@pytest.mark.parametrize("controller", list(CONTROLLERS))
def test_same_rows_for_one_and_two_threads(controller):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one numba thread here: a threads test cannot fail on it")
    cfg = make_config(controller, "groups", density=0.08, episodes=24, chunk_size=10)
    numba.set_num_threads(1)
    one = run_batch(cfg)
    numba.set_num_threads(2)
    assert numba.get_num_threads() == 2
    two = run_batch(cfg)
    pd.testing.assert_frame_equal(one, two)


def test_orbit_escape_reaches_a_target_inside_the_turning_circle():
    # target 0.9 m to the left, robot turning radius 2 m: pure pursuit orbits it for ever
    cfg = make_config("integrated", density=0.0, episodes=1, max_time=60.0)
    cfg = dataclasses.replace(cfg, robot=dataclasses.replace(cfg.robot, max_turn_rate=0.5))
    sample = scenario_of(cfg).sample(np.random.default_rng(0))
    sample.pose[:] = [0.0, 0.0, 0.0, 0.0, 0.9]
    escape, _ = run_kernel(cfg, [sample])
    orbit = dataclasses.replace(
        cfg, controller=dataclasses.replace(cfg.controller, orbit_escape=False)
    )
    circling, _ = run_kernel(orbit, [sample])
    assert escape[0] == R.OUTCOME_SUCCESS and circling[0] == R.OUTCOME_TIMEOUT


@pytest.mark.parametrize("controller", ["integrated", "vo"])  # their noise keys
def test_noise_changes_episodes_reproducibly(controller):
    cfg = make_config(controller, density=0.1, episodes=30, max_time=30.0)
    if controller == "integrated":
        noisy = dataclasses.replace(
            cfg, sensor=dataclasses.replace(cfg.sensor, noise_std=0.3, dropout=0.2)
        )
    else:
        noisy = dataclasses.replace(
            cfg, controller=dataclasses.replace(cfg.controller, velocity_noise_std=0.5)
        )
    a, b = run_batch(noisy), run_batch(noisy)
    pd.testing.assert_frame_equal(a, b)
    clean = run_batch(cfg)
    assert (a.steps != clean.steps).any() or (a.min_clearance != clean.min_clearance).any()


def test_without_stop_on_collision_episodes_run_on():
    cfg = make_config("integrated", density=0.15, episodes=30, max_time=30.0)
    stop = run_batch(cfg)
    on = run_batch(
        dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, stop_on_collision=False))
    )
    assert stop.collision.any()
    pd.testing.assert_series_equal(stop.collision, on.collision)  # a contact is still a collision
    hit = stop.collision.to_numpy()
    assert (on.steps[hit] >= stop.steps[hit]).all() and (on.steps[hit] > stop.steps[hit]).any()
    same = [c for c in stop.columns if c != "sim.stop_on_collision"]
    pd.testing.assert_frame_equal(stop.loc[~hit, same], on.loc[~hit, same])


def test_chunking_does_not_change_rows():
    a = run_batch(make_config("vo", episodes=20, chunk_size=7))
    b = run_batch(make_config("vo", episodes=20, chunk_size=256))
    pd.testing.assert_frame_equal(a, b)


@pytest.mark.parametrize(
    "controller,scenario,walls,rule",
    [
        ("integrated", "crowd", "none", "nearest"),
        ("vo", "crowd", "none", None),
        ("integrated", "groups", "corridor", "nearest"),
        ("integrated", "crowd", "none", "keep_side"),
        ("integrated", "groups", "corridor", "keep_side"),
        ("integrated", "crowd", "none", "reachable"),
        ("integrated", "groups", "corridor", "reachable"),
    ],
)
def test_kernel_trajectory_matches_numpy_reference(controller, scenario, walls, rule):
    cfg = make_config(
        controller, scenario, density=0.08, episodes=6, trace_episodes=6, max_time=30.0
    )
    cfg = dataclasses.replace(
        cfg, scenario=dataclasses.replace(cfg.scenario, walls=walls, width=8.0)
    )
    if rule is not None:
        cfg = dataclasses.replace(
            cfg, controller=dataclasses.replace(cfg.controller, heading_rule=rule)
        )
    result = run_batch_with_traces(cfg)
    scenario = scenario_of(cfg)
    seeds = episode_seeds(cfg, np.arange(6))
    for e, seq in enumerate(seeds):
        sample = scenario.sample(np.random.default_rng(seq))
        ref = reference.run_episode(cfg, sample, scenario.bounds)
        row = result.episodes.iloc[e]
        trace = result.robot_trace[result.robot_trace.episode == e]
        assert row.steps == ref["steps"]
        assert row.outcome == ["success", "collision", "timeout"][ref["outcome"]]
        np.testing.assert_allclose(trace[["x", "y"]].to_numpy(), ref["xy"], atol=1e-5)
        # a contact's clearance: exact in the kernel, the first sampled one in the reference
        assert row.min_clearance == pytest.approx(ref["min_clearance"], abs=1e-4)


def test_traces_have_robot_and_obstacles():
    cfg = make_config("integrated", "groups", episodes=5, trace_episodes=2, max_time=5.0)
    result = run_batch_with_traces(cfg)
    assert set(result.robot_trace.episode) == {0, 1}
    steps0 = result.episodes.steps[0]
    assert len(result.robot_trace[result.robot_trace.episode == 0]) == steps0 + 1
    obs = result.obstacle_trace
    assert {"episode", "step", "obstacle", "x", "y", "radius"} <= set(obs.columns)
    assert obs.x.notna().all()


def test_too_dense_crowd_fails_with_reached_density():
    with pytest.raises(ConfigError, match=r"scenario.density=3.0.*density"):
        run_batch(make_config("integrated", density=3.0, episodes=1))


def test_groups_are_non_convex_and_deform():
    cfg = make_config("integrated", "groups", episodes=1)
    sample = scenario_of(cfg).sample(np.random.default_rng(3))
    sizes = np.bincount(sample.disc_group)
    assert sizes.min() >= 2 and sizes.max() <= 6
    at0 = reference.member_discs(0.0, sample.anchors, sample.discs, sample.disc_group)
    at1 = reference.member_discs(1.0, sample.anchors, sample.discs, sample.disc_group)
    # relative positions within a group change over time (the shape deforms)
    g = sample.disc_group == 0
    rel0 = at0[g, :2] - at0[g, :2].mean(axis=0)
    rel1 = at1[g, :2] - at1[g, :2].mean(axis=0)
    assert np.abs(rel0 - rel1).max() > 0.01


def test_corridor_walls_are_seen():
    cfg = make_config("integrated", density=0.0, episodes=2)
    cfg = dataclasses.replace(
        cfg, scenario=dataclasses.replace(cfg.scenario, walls="corridor", width=4.0)
    )
    df = run_batch(cfg)
    assert df.success.all()
    assert df.min_clearance.max() == pytest.approx(2.0 + cfg.scenario.radius_max)


def test_the_clock_splits_a_batch_into_its_stages():
    # the end-to-end benchmark's split: every stage is counted over every chunk, each
    # stage takes no more than the whole (sampling overlaps the kernel's calls, which
    # with the result frame take no more than the whole), and timing changes no row
    cfg = make_config(episodes=48, chunk_size=16)
    clock = {}
    began = time.perf_counter()
    timed = run_batch_with_traces(cfg, clock=clock).episodes
    wall = time.perf_counter() - began
    assert set(clock) == {"sample_s", "kernel_s", "rows_s"}
    assert all(seconds > 0 for seconds in clock.values())
    assert clock["kernel_s"] + clock["rows_s"] <= wall
    assert clock["sample_s"] <= wall
    pd.testing.assert_frame_equal(timed, run_batch(cfg))
    again = dict(clock)
    run_batch_with_traces(cfg, clock=clock)  # a second batch adds to the same clock
    assert all(clock[key] > again[key] for key in again)


def test_episode_streams_are_the_episodes_seed_sequences():
    # the chunk's generators and kernel seeds come from one kernel call, not from
    # SeedSequence objects: they must be exactly what those objects give
    cfg = dataclasses.replace(
        make_config("integrated", density=0.05, episodes=4),
        sim=dataclasses.replace(make_config("integrated").sim, seed=2**40 + 9),
    )
    episodes = np.array([0, 1, 5, 2**32 + 3])
    streams, seeds = episode_streams(cfg, episodes)
    for words, seed, seq in zip(streams, seeds, episode_seeds(cfg, episodes), strict=True):
        np.testing.assert_array_equal(words, stream_of(np.random.default_rng(seq)))
        assert seed == kernel_seed(seq)
    chunk = sample_chunk(cfg, scenario_of(cfg), episodes)
    scenario = scenario_of(cfg)
    for e, seq in enumerate(episode_seeds(cfg, episodes)):
        want = scenario.sample(np.random.default_rng(seq))
        n = len(want.anchors)
        np.testing.assert_array_equal(chunk.crowd.anchors[e, :n], want.anchors)
    np.testing.assert_array_equal(chunk.seeds, seeds)
