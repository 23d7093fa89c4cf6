"""Reactive crowds (ORCA, social force) against their reference libraries (RVO2 through
pyrvo, PySocialForce), their properties, and the crossing scenarios."""

import logging
import math

import numba
import numpy as np
import pandas as pd
import pyrvo
import pysocialforce
import pytest

from navexp.kernels import records as R
from navexp.kernels.crowds import orca as crowd_orca
from navexp.kernels.crowds import social_force as crowd_social_force
from navexp.kernels.records import Obstacles
from navexp.kernels.separation import crowd_separation, group_leads
from navexp.run_config import config_from_dict, validate
from navexp.scenarios import EpisodeSample
from navexp.sim.batch import crowd_record, run_batch, run_batch_with_traces
from navexp.sim.crowd_alone import crowd_positions
from navexp.sim.scenario import build_scenario, scenario_of

logging.getLogger("root").setLevel(logging.WARNING)  # PySocialForce sets its logger to DEBUG
RVO_PARAMS = (10.0, 10, 5.0, 5.0)  # neighbor_dist, max_neighbors, time_horizon, time_horizon_obst


def crossing_cfg(model="orca", **scenario):
    return validate(
        config_from_dict(
            {
                "scenario": {"name": "circle_crossing", "crowd_model": model, **scenario},
                "sim": {"max_time": 25.0, "progress": False},
            }
        )
    )


def agent_sample(pos, vel, goals, radius, speed, walls=None):
    """An episode of hand-placed agents (the robot's pose is the crossing's)."""
    n = len(pos)
    agents = np.zeros((n, R.N_AGENT))
    agents[:, [R.G_X, R.G_Y]] = pos
    agents[:, [R.G_VX, R.G_VY]] = vel
    agents[:, [R.G_GOAL_X, R.G_GOAL_Y]] = goals
    agents[:, R.G_RADIUS] = radius
    agents[:, R.G_SPEED] = speed
    discs = np.zeros((n, R.N_DISC))
    discs[:, R.D_RADIUS] = radius
    return EpisodeSample(
        pose=np.array([0.0, -4.0, math.pi / 2, 0.0, 4.0]),
        discs=discs,
        disc_group=np.arange(n),
        agents=agents,
        walls=np.zeros((0, 4)) if walls is None else walls,
    )


def random_scene(rng, n, half=5.0):
    """``n`` agents without overlaps in a square, heading across it, moving already."""
    pos = np.empty((0, 2))
    while len(pos) < n:
        p = rng.uniform(-half, half, 2)
        if len(pos) == 0 or np.hypot(*(pos - p).T).min() > 0.75:
            pos = np.vstack([pos, p])
    goals = -pos + rng.normal(0.0, 0.5, (n, 2))
    return (
        pos,
        rng.uniform(-0.5, 0.5, (n, 2)),
        goals,
        rng.uniform(0.2, 0.35, n),
        rng.uniform(0.8, 1.5, n),
    )


def preferred(p, goal, speed, dt):
    d = goal - p
    dist = math.hypot(*d)
    return d / dt if dist < speed * dt else speed * d / dist


def rvo_simulator(pos, vel, radius, speed, dt):
    sim = pyrvo.RVOSimulator(dt, *RVO_PARAMS, 0.3, 1.0)
    for i in range(len(pos)):
        sim.add_agent(tuple(pos[i]), *RVO_PARAMS, float(radius[i]), float(speed[i]), tuple(vel[i]))
    return sim


def rvo_positions(sim, n):
    return np.array([sim.get_agent_position(i).to_tuple() for i in range(n)])


def rvo_trajectory(pos, vel, goals, radius, speed, steps, dt):
    """RVO2's positions with our preferred-velocity rule (from its own positions)."""
    sim = rvo_simulator(pos, vel, radius, speed, dt)
    out = [rvo_positions(sim, len(pos))]
    for _ in range(steps):
        for i, p in enumerate(out[-1]):
            sim.set_agent_pref_velocity(i, tuple(preferred(p, goals[i], speed[i], dt)))
        sim.do_step()
        out.append(rvo_positions(sim, len(pos)))
    return np.array(out)


@pytest.mark.parametrize("half", [5.0, 3.0])  # 3 m: crowded, infeasible programs (3-D LP)
def test_orca_follows_rvo2_over_the_first_steps(half):
    cfg = crossing_cfg()
    rng = np.random.default_rng(7)
    worst = {1: 0.0, 10: 0.0}
    for _ in range(12):
        scene = random_scene(rng, int(rng.integers(2, 51 if half > 4 else 40)), half)
        ours = crowd_positions(cfg, [agent_sample(*scene)], 10)[0]
        ref = rvo_trajectory(*scene, 10, cfg.sim.dt)
        for k in worst:
            worst[k] = max(worst[k], np.abs(ours[k, : len(ref[k])] - ref[k]).max())
    # RVO2 is single precision: one step agrees to its rounding (~1e-7 relative);
    # the difference grows with the steps as chaotic encounters amplify it
    assert worst[1] < 2e-6
    assert worst[10] < 1e-3


def test_orca_each_step_matches_rvo2_from_the_same_state():
    # resynchronise RVO2 to our state before every step: no chaotic growth, so any
    # difference is the algorithm's (neighbours, half-planes, linear programs)
    cfg = crossing_cfg()
    rng = np.random.default_rng(3)
    pos, vel, goals, radius, speed = random_scene(rng, 40, 3.0)
    steps = 50
    ours = crowd_positions(cfg, [agent_sample(pos, vel, goals, radius, speed)], steps)[0]
    dt = cfg.sim.dt
    worst = 0.0
    for k in range(steps):
        last_velocity = (ours[k] - ours[k - 1]) / dt if k > 0 else vel
        sim = rvo_simulator(ours[k], last_velocity, radius, speed, dt)
        for i in range(len(pos)):
            sim.set_agent_pref_velocity(i, tuple(preferred(ours[k, i], goals[i], speed[i], dt)))
        sim.do_step()
        worst = max(worst, np.abs(rvo_positions(sim, len(pos)) - ours[k + 1]).max())
    assert worst < 2e-6


def test_visible_robot_is_a_neighbour_as_in_crowdnav():
    # CrowdNav adds the robot to RVO2 as an agent whose velocity it sets each step
    cfg = crossing_cfg(robot_visible=True)
    rng = np.random.default_rng(11)
    pos, vel, goals, radius, speed = random_scene(rng, 8, 3.0)
    steps = 10
    v = cfg.robot.speed
    robot = np.array([[0.0, -3.0 + v * cfg.sim.dt * k, math.pi / 2] for k in range(steps)])
    ours = crowd_positions(
        cfg, [agent_sample(pos, vel, goals, radius, speed)], steps, robot_poses=robot[None]
    )[0]
    sim = rvo_simulator(pos, vel, radius, speed, cfg.sim.dt)
    me = sim.add_agent(tuple(robot[0, :2]), *RVO_PARAMS, cfg.robot.radius, v, (0.0, v))
    for k in range(steps):
        for i in range(len(pos)):
            p = np.array(sim.get_agent_position(i).to_tuple())
            sim.set_agent_pref_velocity(i, tuple(preferred(p, goals[i], speed[i], cfg.sim.dt)))
        sim.set_agent_position(me, tuple(robot[k, :2]))
        sim.set_agent_velocity(me, (0.0, v))
        sim.set_agent_pref_velocity(me, (0.0, v))
        sim.do_step()
    assert np.abs(rvo_positions(sim, len(pos)) - ours[steps]).max() < 1e-3
    blind = crowd_positions(
        crossing_cfg(),
        [agent_sample(pos, vel, goals, radius, speed)],
        steps,
        robot_poses=robot[None],
    )[0]
    assert np.abs(blind[steps] - ours[steps]).max() > 1e-2  # the robot did matter


def test_invisible_crowd_walks_through_the_robot_as_if_absent():
    cfg = crossing_cfg(humans=5)
    scenario = scenario_of(cfg)
    samples = [scenario.sample(np.random.default_rng(i)) for i in range(20)]
    steps = 250
    in_the_way = np.tile([0.0, 0.0, 0.0], (20, steps, 1))  # parked where every path crosses
    far = crowd_positions(cfg, samples, steps)
    near = crowd_positions(cfg, samples, steps, robot_poses=in_the_way)
    np.testing.assert_array_equal(far, near)
    seen = crowd_positions(
        crossing_cfg(humans=5, robot_visible=True), samples, steps, robot_poses=in_the_way
    )
    assert np.abs(seen - far).max() > 0.1


def pairwise_min_separation(xy, radius):
    """Smallest |c_i - c_j| - r_i - r_j over agents and samples (plain NumPy)."""
    d = np.linalg.norm(xy[:, :, None, :] - xy[:, None, :, :], axis=-1)
    d -= radius[None, :, None] + radius[None, None, :]
    n = xy.shape[1]
    d[:, np.arange(n), np.arange(n)] = np.inf
    return np.nanmin(d)


@pytest.mark.parametrize("name", ["circle_crossing", "square_crossing"])
def test_orca_crossings_reach_every_goal_without_overlaps(name):
    cfg = crossing_cfg(name=name, humans=10)
    scenario = scenario_of(cfg)
    samples = [scenario.sample(np.random.default_rng(i)) for i in range(1000)]
    xy = crowd_positions(cfg, samples, 500)  # 50 s; a few of 10,000 need more than 25 s
    radius = cfg.scenario.human_radius * np.ones(10)
    worst = [pairwise_min_separation(xy[e], radius) for e in range(len(samples))]
    # ORCA in discrete time lets agents overlap slightly where the linear program is
    # infeasible: at most 5 mm here (2.2 mm measured), and RVO2 overlaps alike
    assert min(worst) > -5e-3
    for e in np.argsort(worst)[:3]:  # the three worst scenes: RVO2's overlap is the same
        a = samples[e].agents
        ref = rvo_trajectory(
            a[:, :2], a[:, 2:4], a[:, 4:6], a[:, R.G_RADIUS], a[:, R.G_SPEED], 500, cfg.sim.dt
        )
        assert pairwise_min_separation(ref, radius) == pytest.approx(worst[e], abs=2e-4)
    goals = np.stack([s.agents[:, [R.G_GOAL_X, R.G_GOAL_Y]] for s in samples])
    assert np.hypot(*(xy[:, -1] - goals).transpose(2, 0, 1)).max() <= cfg.scenario.human_radius


def test_social_force_crossing_agents_arrive():
    cfg = crossing_cfg("social_force", humans=5)
    scenario = scenario_of(cfg)
    samples = [scenario.sample(np.random.default_rng(i)) for i in range(500)]
    xy = crowd_positions(cfg, samples, 500)
    goals = np.stack([s.agents[:, [R.G_GOAL_X, R.G_GOAL_Y]] for s in samples])
    # PySocialForce stops an agent once within 0.5 m of its goal
    left = np.hypot(*(xy[:, -1] - goals).transpose(2, 0, 1))
    assert left.max() <= crowd_social_force.STOP_DISTANCE


def social_force_record(**keys):
    cfg = config_from_dict(
        {"scenario": {"name": "circle_crossing", "crowd_model": "social_force", **keys}}
    )
    return crowd_record(cfg.scenario, scenario_of(cfg))[0]


def psf_config(tmp_path, dt):
    """PySocialForce's settings for our step: its pedestrians read ``step_width`` (0.4 s
    unless given) and ``agent_radius`` from the top level of the file, not ``[scene]``."""
    path = tmp_path / "psf.toml"
    path.write_text(f"step_width = {dt}\nagent_radius = 0.35\n[scene]\nenable_group = false\n")
    return str(path)


WALLS = np.array([[-6.0, -3.0, 6.0, -3.0], [-6.0, 3.0, 6.0, 3.0]])  # ours: x0, y0, x1, y1
PSF_WALLS = [(w[0], w[2], w[1], w[3]) for w in WALLS]  # PySocialForce: x0, x1, y0, y1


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


def test_orca_infeasible_case_takes_the_3d_program_as_rvo2():
    # an agent hemmed in by six closing in: no velocity satisfies every half-plane
    # (irregular: equal distances would let RVO2's k-d tree order tied neighbours its way)
    angles = np.linspace(0, 2 * np.pi, 6, endpoint=False) + [0.0, 0.05, -0.04, 0.03, 0.0, 0.02]
    ring = np.array([0.65, 0.66, 0.67, 0.655, 0.675, 0.665])
    pos = np.vstack([[0.0, 0.0], ring[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])])
    vel = np.vstack([[0.3, 0.0], -0.8 * pos[1:] / ring[:, None]])
    goals = np.vstack([[5.0, 0.0], -pos[1:] * 5])
    radius, speed = np.full(7, 0.3), np.full(7, 1.0)
    cfg = crossing_cfg()
    lines = np.empty((6, 4))
    for m in range(6):
        crowd_orca.orca_line(
            0.0, 0.0, 0.3, 0.0, 0.3, *pos[m + 1], *vel[m + 1], 0.3, 1 / 5.0, cfg.sim.dt, lines, m
        )
    fail, _, _ = crowd_orca.linear_program2(lines, 6, 1.0, 1.0, 0.0, False)
    assert fail < 6  # the 2-D program is infeasible: the 3-D one decides
    ours = crowd_positions(cfg, [agent_sample(pos, vel, goals, radius, speed)], 1)[0]
    ref = rvo_trajectory(pos, vel, goals, radius, speed, 1, cfg.sim.dt)
    # the 3-D program amplifies RVO2's single-precision rounding (4e-6 m measured)
    np.testing.assert_allclose(ours, ref, atol=1e-5)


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
