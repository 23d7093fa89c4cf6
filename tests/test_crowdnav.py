"""CrowdNav's semantics as named options (issue "The field's benchmark, reproduced"):
each against a plain reference of CrowdNav's own rule."""

import numpy as np
import pytest

from navexp.kernels.crowds import orca as crowd_orca
from navexp.sim.batch import episode_seeds, sample_chunk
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
