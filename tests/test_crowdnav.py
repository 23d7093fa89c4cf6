"""CrowdNav's semantics as named options (issue "The field's benchmark, reproduced"):
each against a plain reference of CrowdNav's own rule."""

import dataclasses

import numpy as np
import pytest

from navexp import registry
from navexp.errors import ConfigError
from navexp.kernels.crowds import orca as crowd_orca
from navexp.scenarios import crossing
from navexp.sim.batch import run_batch
from navexp.sim.chunk import episode_seeds, sample_chunk
from navexp.sim.crowd_alone import crowd_positions
from navexp.sim.scenario import build_scenario, scenario_of
from tests.helpers.crowds import (
    agent_sample,
    crossing_cfg,
    crowdnav_preferred,
    preferred,
    random_scene,
    rvo_positions,
    rvo_simulator,
)
from tests.helpers.points import refused


def test_crowdnav_preferred_velocity_is_its_rule(rng):
    for _ in range(500):
        p, goal = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        if rng.random() < 0.3:  # within 1 m: goal - position, unscaled
            goal = p + rng.uniform(-0.7, 0.7, 2)
        ours = crowd_orca.crowdnav_preferred_velocity(*p, *goal)
        np.testing.assert_allclose(ours, crowdnav_preferred(p, goal), rtol=1e-15, atol=1e-15)
    assert crowd_orca.crowdnav_preferred_velocity(0.0, 0.0, 0.3, 0.4) == (0.3, 0.4)  # slows
    assert crowd_orca.crowdnav_preferred_velocity(0.0, 0.0, 3.0, 4.0) == (0.6, 0.8)


@pytest.mark.parametrize("approach", ["one_period", "crowdnav"])
@pytest.mark.parametrize("buffer", [0.0, 0.01])
def test_orca_with_crowdnav_options_matches_rvo2_step_by_step(approach, buffer):
    # RVO2 resynchronised to our state before every step, given CrowdNav's radii
    # (radius + 0.01) and preferred velocities: any difference is ours
    cfg = crossing_cfg(orca_radius_buffer=buffer, orca_goal_approach=approach)
    rng = np.random.default_rng(3)  # the scene of test_orca_each_step_matches_rvo2_...
    pos, vel, goals, radius, speed = random_scene(rng, 40, 3.0)
    steps = 50
    ours = crowd_positions(cfg, [agent_sample(pos, vel, goals, radius, speed)], steps)[0]
    dt = cfg.sim.dt
    errors = []
    for k in range(steps):
        last_velocity = (ours[k] - ours[k - 1]) / dt if k > 0 else vel
        sim = rvo_simulator(ours[k], last_velocity, radius, speed, dt, buffer)
        for i in range(len(pos)):
            pref = (
                crowdnav_preferred(ours[k, i], goals[i])
                if approach == "crowdnav"
                else preferred(ours[k, i], goals[i], speed[i], dt)
            )
            sim.set_agent_pref_velocity(i, tuple(pref))
        sim.do_step()
        errors.append(np.abs(rvo_positions(sim, len(pos)) - ours[k + 1]).max(axis=1))
    errors = np.concatenate(errors)  # 2,000 agent-steps
    # RVO2 computes in single precision: an agent whose linear program is near a tie may
    # take the other vertex (once in 2,000 here, with both options set, 2.6 mm)
    assert np.mean(errors < 2e-6) >= 0.999 and errors.max() < 5e-3


def test_the_options_change_the_crowd_and_only_when_set():
    rng = np.random.default_rng(5)
    scene = agent_sample(*random_scene(rng, 12, 3.0))
    runs = {
        key: crowd_positions(crossing_cfg(**dict([key]) if key else {}), [scene], 60)[0]
        for key in [None, ("orca_radius_buffer", 0.01), ("orca_goal_approach", "crowdnav")]
    }
    default = runs[None]
    assert np.array_equal(default, crowd_positions(crossing_cfg(), [scene], 60)[0])
    for key, xy in runs.items():
        if key:
            assert np.abs(xy - default).max() > 1e-3, key


@pytest.mark.parametrize("argv, match", [
    (["scenario=circle_crossing", "scenario.orca_radius_buffer=-0.01"],
     r"^scenario.orca_radius_buffer=-0.01: must be >= 0$"),
    (["scenario=circle_crossing", "scenario.orca_goal_approach=fast"],
     r"^scenario.orca_goal_approach='fast': must be one of \('one_period', 'crowdnav'\)$"),
    (["sim.timeout_rule=early"], r"^sim.timeout_rule='early': must be one of \('limit', 'crowdnav'\)$"),
    (["sim.timeout_rule=crowdnav", "sim.max_time=1.05"],
     r"^sim.max_time=1.05: must be >= 1 s \+ sim.dt \(0.1\) with sim.timeout_rule=crowdnav$"),
    (["scenario=circle_crossing", "scenario.start_noise_rule=v_pref"],
     r"^scenario.start_noise_rule='v_pref': must be one of \('fixed', 'speed'\)$"),
])  # fmt: skip
def test_bad_crowdnav_keys_are_refused_in_one_line(tmp_path, argv, match):
    refused(argv, tmp_path, match)


def crowdnav_circle_human(rng, radius, v_pref, apart):
    """CrowdNav's circle-crossing start of one human (crowd_sim.py), as it writes it: the
    noise is +-0.5 v_pref; redrawn until ``apart``."""
    while True:
        angle = rng.random() * np.pi * 2
        px_noise = (rng.random() - 0.5) * v_pref
        py_noise = (rng.random() - 0.5) * v_pref
        px = radius * np.cos(angle) + px_noise
        py = radius * np.sin(angle) + py_noise
        if apart(px, py):
            return px, py


@pytest.mark.parametrize("v_pref", [1.0, 1.5, 0.6])
def test_the_speed_start_noise_is_crowdnavs(v_pref):
    cfg = crossing_cfg(humans=1, human_speed=v_pref, start_noise_rule="speed")
    scenario = build_scenario(cfg.scenario, cfg.sim.max_time, cfg.robot.radius)
    s = cfg.scenario
    gap = s.human_radius + cfg.robot.radius + s.discomfort_dist
    r = s.circle_radius

    def apart(x, y):
        return min(np.hypot(x, y + r), np.hypot(x, y - r)) >= gap

    for seed in range(200):
        agents = scenario.sample(np.random.default_rng(seed)).agents
        ref = crowdnav_circle_human(np.random.default_rng(seed), r, v_pref, apart)
        assert tuple(agents[0, :2]) == ref
        assert tuple(agents[0, 4:6]) == (-ref[0], -ref[1])  # the opposite point


def test_the_start_noise_rule_scales_the_same_draws():
    fixed = crossing_cfg(human_speed=1.5)
    speed = crossing_cfg(human_speed=1.5, start_noise_rule="speed")
    assert (
        episode_seeds(fixed, np.arange(3))[2].entropy
        == episode_seeds(speed, np.arange(3))[2].entropy
    )
    same = crossing_cfg(human_speed=1.0, start_noise_rule="speed")
    a = sample_chunk(crossing_cfg(), scenario_of(crossing_cfg()), np.arange(20)).crowd.agents
    b = sample_chunk(same, scenario_of(same), np.arange(20)).crowd.agents
    assert np.array_equal(a, b)  # at v_pref 1 both rules are one


def test_a_crowded_scene_is_drawn_again_and_counted_never_aborting_the_run():
    # 20 humans on the 4 m circle: about 1 scene in 20 has a human with no free start
    # in 10,000 draws (CrowdNav loops for ever on those, navexp used to abort the run)
    cfg = crossing_cfg(humans=20)
    cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, episodes=60, max_time=0.5))
    rows = run_batch(cfg)
    redrawn = rows[rows.scene_redraws > 0]
    assert 0 < len(redrawn) < 10
    # deterministic per episode: the same scenes in chunks of 7
    scenario = scenario_of(cfg)
    whole = sample_chunk(cfg, scenario, np.arange(60))
    parts = [sample_chunk(cfg, scenario, np.arange(k, min(k + 7, 60))) for k in range(0, 60, 7)]
    np.testing.assert_array_equal(whole.redraws, np.concatenate([p.redraws for p in parts]))
    np.testing.assert_array_equal(whole.redraws, rows.scene_redraws)
    # the rule: scenes are drawn from the episode's generator until one completes
    for e in redrawn.episode[:2]:
        rng = np.random.default_rng(episode_seeds(cfg, np.array([e]))[0])
        failed = 0
        while True:
            try:
                scene = scenario.scene(rng)
                break
            except crossing._NoRoom:
                failed += 1
        assert failed == rows.scene_redraws[e]
        np.testing.assert_array_equal(whole.crowd.agents[e, :20], scene.agents)


@pytest.mark.parametrize("name, key, values", [
    ("circle_crossing", "circle_radius", [0.5, 1.0, 2.0]),
    ("square_crossing", "square_width", [1.0, 2.0, 3.0]),
])  # fmt: skip
def test_the_packing_bound_is_never_beaten_by_a_drawn_scene(name, key, values):
    for value in values:
        cfg = crossing_cfg(name=name, humans=0, **{key: value})
        scenario = scenario_of(cfg)
        most = 0
        for seed in range(5):
            greedy = dataclasses.replace(cfg.scenario, humans=200)
            scenario.cfg = greedy  # draw as many as will go
            try:
                scenario.scene(np.random.default_rng(seed))
            except crossing._NoRoom as err:
                most = max(most, err.placed)
        scenario.cfg = cfg.scenario
        assert 0 < most <= scenario.room(), (value, most, scenario.room())
        crossing_cfg(name=name, humans=scenario.room(), **{key: value})  # accepted
        with pytest.raises(ConfigError, match=rf"^scenario.humans={scenario.room() + 1}: no "):
            scenario_of(crossing_cfg(name=name, humans=scenario.room() + 1, **{key: value}))


def timeout_cfg(rule, max_time, controller):
    cfg = crossing_cfg(orca_radius_buffer=0.01)
    sim = dataclasses.replace(
        cfg.sim, dt=0.25, max_time=max_time, timeout_rule=rule, episodes=500, progress=False
    )
    entry = registry.controller(controller)
    robot = dataclasses.replace(cfg.robot, model=entry.robots[0])
    return dataclasses.replace(cfg, sim=sim, robot=robot, controller=entry.config())


def crowdnav_timeout(outcome, steps, dt, time_limit):
    """CrowdNav's step() on an episode that ended in ``outcome`` after ``steps`` periods
    with no limit: its event fell in period ``steps - 1``, which counts only if that
    period began (``global_time``) before ``time_limit - 1``."""
    if outcome == "timeout" or (steps - 1) * dt >= time_limit - 1.0 - 1e-9:
        return "timeout"
    return outcome


@pytest.mark.parametrize("controller", list(registry.CONTROLLERS))
def test_crowdnavs_timeout_is_its_rule(controller):
    time_limit = 8.75  # the straight crossing takes about 7.7 s: many end near the limit
    ours = run_batch(timeout_cfg("crowdnav", time_limit, controller))
    free = run_batch(timeout_cfg("limit", time_limit + 20.0, controller))  # no limit reached
    expected = [
        crowdnav_timeout(o, n, 0.25, time_limit)
        for o, n in zip(free.outcome, free.steps, strict=True)
    ]
    assert list(ours.outcome) == expected
    near = (free.steps >= round((time_limit - 1.0) / 0.25) - 1) & ~free.timeout
    assert near.sum() >= 10  # the rule is exercised at its edge (both sides)
    ended = ~ours.timeout
    assert ours.steps[ended].equals(free.steps[ended])
    assert (ours.steps[ours.timeout] == round((time_limit - 1.0) / 0.25)).all()
    assert ours.time_to_goal[ours.timeout].isna().all()
