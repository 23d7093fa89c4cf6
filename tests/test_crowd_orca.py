"""ORCA against RVO2 (through pyrvo): first steps, single steps, the visible robot, crossings
without overlaps, the infeasible case."""

import math

import numpy as np
import pytest

from navexp.kernels import orca_geometry
from navexp.kernels import records as R
from navexp.sim.crowd_alone import crowd_positions
from navexp.sim.scenario import scenario_of
from tests.helpers.crowds import (
    RVO_PARAMS,
    agent_sample,
    crossing_cfg,
    pairwise_min_separation,
    preferred,
    random_scene,
    rvo_positions,
    rvo_simulator,
    rvo_trajectory,
)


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
        orca_geometry.orca_line(
            0.0, 0.0, 0.3, 0.0, 0.3, *pos[m + 1], *vel[m + 1], 0.3, 1 / 5.0, cfg.sim.dt, lines, m
        )
    fail, _, _ = orca_geometry.linear_program2(lines, 6, 1.0, 1.0, 0.0, False)
    assert fail < 6  # the 2-D program is infeasible: the 3-D one decides
    ours = crowd_positions(cfg, [agent_sample(pos, vel, goals, radius, speed)], 1)[0]
    ref = rvo_trajectory(pos, vel, goals, radius, speed, 1, cfg.sim.dt)
    # the 3-D program amplifies RVO2's single-precision rounding (4e-6 m measured)
    np.testing.assert_allclose(ours, ref, atol=1e-5)
