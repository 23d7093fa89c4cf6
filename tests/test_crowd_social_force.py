"""The social force model against PySocialForce: its terms and a trajectory; crossing
agents arrive."""

import numpy as np
import pysocialforce
import pytest

from navexp.kernels import records as R
from navexp.kernels.crowds import social_force as crowd_social_force
from navexp.run_config import config_from_dict, validate
from navexp.sim.crowd_alone import crowd_positions
from navexp.sim.scenario import scenario_of
from tests.helpers.crowds import (
    PSF_WALLS,
    WALLS,
    agent_sample,
    crossing_cfg,
    psf_config,
    social_force_record,
)


def test_social_force_crossing_agents_arrive():
    cfg = crossing_cfg("social_force", humans=5)
    scenario = scenario_of(cfg)
    samples = [scenario.sample(np.random.default_rng(i)) for i in range(500)]
    xy = crowd_positions(cfg, samples, 500)
    goals = np.stack([s.agents[:, [R.G_GOAL_X, R.G_GOAL_Y]] for s in samples])
    # PySocialForce stops an agent once within 0.5 m of its goal
    left = np.hypot(*(xy[:, -1] - goals).transpose(2, 0, 1))
    assert left.max() <= crowd_social_force.STOP_DISTANCE


@pytest.mark.parametrize("wrap", [False, True])
def test_social_force_terms_match_pysocialforce(tmp_path, wrap):
    c = social_force_record(sf_wrap_angle=wrap)
    rng = np.random.default_rng(0)
    points = crowd_social_force.wall_points(WALLS, len(WALLS))
    checked = wrapped = 0
    for _ in range(40):
        n = int(rng.integers(2, 20))
        state = np.column_stack(
            [rng.uniform(-5, 5, (n, 2)), rng.uniform(-1, 1, (n, 2)), rng.uniform(-5, 5, (n, 2))]
        )
        sim = pysocialforce.Simulator(
            state.copy(), obstacles=PSF_WALLS, config_file=psf_config(tmp_path, 0.1)
        )
        social = sim.forces[1].get_force()  # SocialForce (Moussaid et al. 2009)
        walls = sim.forces[2].get_force()  # ObstacleForce
        for i in range(n):
            ours = np.zeros(2)
            crosses = False  # PySocialForce's unwrapped angle leaves (-pi, pi] for a pair
            for j in range(n):
                if j != i:
                    ours += crowd_social_force.social_term(*state[i, :4], *state[j, :4], c)
                    d = state[i, :2] - state[j, :2]
                    t = 2.0 * (state[j, 2:4] - state[i, 2:4]) + d / np.hypot(*d)
                    crosses |= abs(np.arctan2(t[1], t[0]) - np.arctan2(d[1], d[0])) > np.pi
            wall = crowd_social_force.wall_term(state[i, 0], state[i, 1], 0.35, WALLS, points, c)
            np.testing.assert_allclose(wall, walls[i], rtol=1e-9, atol=1e-12)
            if wrap and crosses:
                wrapped += 1
                continue
            np.testing.assert_allclose(ours, social[i], rtol=1e-9, atol=1e-12)
            checked += 1
    assert checked > 100 and (wrapped > 50 or not wrap)


def test_social_force_trajectory_matches_pysocialforce(tmp_path):
    # PySocialForce's desired speed and cap are both 1.3 |v(0)|: ours with multiplier 1
    cfg = validate(
        config_from_dict(
            {
                "scenario": {
                    "name": "circle_crossing",
                    "crowd_model": "social_force",
                    "sf_wrap_angle": False,
                    "sf_max_speed_multiplier": 1.0,
                },
                "sim": {"dt": 0.1},
            }
        )
    )
    rng = np.random.default_rng(5)
    n, steps = 12, 40
    state = np.column_stack(
        [rng.uniform(-2.5, 2.5, (n, 2)), rng.uniform(-1, 1, (n, 2)), rng.uniform(-5, 5, (n, 2))]
    )
    sim = pysocialforce.Simulator(
        state.copy(), obstacles=PSF_WALLS, config_file=psf_config(tmp_path, 0.1)
    )
    sim.step(steps)
    ref = sim.get_states()[0][:, :, :2]
    speed = 1.3 * np.hypot(*state[:, 2:4].T)
    sample = agent_sample(state[:, :2], state[:, 2:4], state[:, 4:6], 0.35, speed, walls=WALLS)
    ours = crowd_positions(cfg, [sample], steps)[0]
    np.testing.assert_allclose(ours, ref, atol=1e-9)
