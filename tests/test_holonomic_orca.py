"""CrowdNav's robot and its ORCA policy (issue "The field's benchmark, reproduced"): the
holonomic robot model against closed-form motion, controller=orca against pyrvo,
CrowdNav's collision check and the robot's velocity as its humans see it against plain
references of CrowdNav's rules, and CrowdNav's published ORCA row."""

import dataclasses
import math

import numpy as np
import pytest

from navexp.kernels.dubins import dubins_step
from navexp.kernels.robots import holonomic
from navexp.run_config import config_from_dict, validate
from navexp.sim.batch import run_batch, run_batch_with_traces
from tests.helpers.crowds import RVO_PARAMS, crowdnav_preferred
from tests.helpers.kernel_records import setup as kernel_setup
from tests.helpers.points import refused

DT = 0.25


def crowdnav_cfg(controller="orca", visible=False, episodes=200, **sim):
    """experiment=crowdnav's settings, as a config (CrowdNav's ORCA humans and robot)."""
    robot = {"model": "holonomic"} if controller == "orca" else {}
    return validate(
        config_from_dict(
            {
                "robot": {**robot, "radius": 0.3},
                "controller": {"name": controller},
                "scenario": {
                    "name": "circle_crossing",
                    "crowd_model": "orca",
                    "robot_visible": visible,
                    "target_radius": 0.3,
                    "orca_radius_buffer": 0.01,
                    "orca_goal_approach": "crowdnav",
                    "start_noise_rule": "speed",
                    "robot_velocity_rule": "last_period",
                },
                "sim": {
                    "dt": DT,
                    "max_time": 25.0,
                    "timeout_rule": "crowdnav",
                    "collision_rule": "crowdnav",
                    "episodes": episodes,
                    "progress": False,
                    **sim,
                },
            }
        )
    )


def test_the_holonomic_motion_is_the_closed_form_segment(rng):
    setup = kernel_setup(speed=1.0)
    for _ in range(300):
        x, y, theta = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-math.pi, math.pi)
        v = rng.normal(0.0, 0.8, 2)
        heading, speed, u = holonomic.motion(setup, theta, 0.5, (v[0], v[1]))
        assert u == 0.0
        x1, y1, theta1 = dubins_step(x, y, heading, u, speed, DT)
        expected = v * min(1.0, 1.0 / np.hypot(*v))  # |v| <= v_pref = 1: longer is scaled
        np.testing.assert_allclose(
            [x1, y1], [x + expected[0] * DT, y + expected[1] * DT], rtol=0, atol=1e-14
        )
        assert theta1 == pytest.approx(math.atan2(v[1], v[0]), abs=1e-15)
    assert holonomic.motion(setup, 0.7, 1.0, (0.0, 0.0)) == (0.7, 0.0, 0.0)  # stays, keeps heading


def test_an_empty_crossing_is_crowdnavs_orca_approach_in_closed_form():
    # no humans: ORCA's velocity is the preferred one, goal - position (unit length beyond
    # 1 m): 1 m/s straight to the goal, then the gap shrinks by (1 - dt) each period
    cfg = crowdnav_cfg(episodes=3, trace_episodes=3)
    cfg = dataclasses.replace(cfg, scenario=dataclasses.replace(cfg.scenario, humans=0))
    result = run_batch_with_traces(cfg)
    for _e, trace in result.robot_trace.groupby("episode"):
        xy = trace[["x", "y"]].to_numpy()
        goal = trace[["target_x", "target_y"]].to_numpy()[0]
        gap = np.hypot(*(goal - xy[0]))
        expected = []
        for _ in range(len(xy)):
            expected.append(gap)
            gap = gap - DT if gap > 1.0 + DT else (gap - DT if gap > 1.0 else gap * (1 - DT))
        # the first periods close 1 m/s x dt; within 1 m the rule is geometric
        direct = np.hypot(*(goal - xy).T)
        close = np.array(expected)
        far = close > 1.0
        np.testing.assert_allclose(direct[far], close[far], atol=1e-12)
        first_near = np.flatnonzero(~far)[0]
        np.testing.assert_allclose(
            direct[first_near + 1 :],
            direct[first_near] * (1 - DT) ** np.arange(1, len(xy) - first_near),
            rtol=1e-12,
        )
        assert direct[-1] <= cfg.scenario.target_radius < direct[-2]  # ends on arrival
    rows = result.episodes
    assert (rows.outcome == "success").all()
    assert rows.mean_abs_turn_rate.isna().all()  # no turn rate
    # the path length is the sum of the speeds, not periods x v_pref
    trace = result.robot_trace[result.robot_trace.episode == 0][["x", "y"]].to_numpy()
    walked = np.hypot(*np.diff(trace, axis=0).T).sum()
    assert rows.path_length[0] == pytest.approx(walked, rel=1e-12)
    assert rows.path_length[0] < rows.steps[0] * cfg.robot.speed * DT - 0.1


def rvo_robot_velocity(robot, robot_v, goal, humans, buffer=0.01):
    """CrowdNav's ORCA policy (policy/orca.py) for one step, on pyrvo: the robot first,
    every human with radius + 0.01, the robot's preferred velocity CrowdNav's rule."""
    import pyrvo

    sim = pyrvo.RVOSimulator(DT, *RVO_PARAMS, 0.3, 1.0)
    sim.add_agent(tuple(robot), *RVO_PARAMS, 0.3 + buffer, 1.0, tuple(robot_v))
    for h in humans:
        sim.add_agent((h[0], h[1]), *RVO_PARAMS, 0.3 + buffer, 1.0, (h[2], h[3]))
        sim.set_agent_pref_velocity(sim.get_num_agents() - 1, (0.0, 0.0))
    sim.set_agent_pref_velocity(0, tuple(crowdnav_preferred(robot, goal)))
    sim.do_step()
    return np.array(sim.get_agent_velocity(0).to_tuple())


@pytest.mark.parametrize("visible", [False, True])
def test_the_orca_robot_matches_pyrvo_step_by_step(visible):
    # pyrvo given each traced state (humans' positions and last velocities, the robot's
    # last command): its velocity for the robot is the one our robot drove
    cfg = crowdnav_cfg(visible=visible, episodes=12, trace_episodes=12)
    result = run_batch_with_traces(cfg)
    errors, wrong_buffer = [], []
    for e, trace in result.robot_trace.groupby("episode"):
        xy = trace[["x", "y"]].to_numpy()
        goal = trace[["target_x", "target_y"]].to_numpy()[0]
        humans = result.obstacle_trace[result.obstacle_trace.episode == e]
        for k in range(len(xy) - 1):
            state = humans[humans.step == k][["x", "y", "vx", "vy"]].to_numpy()
            last = (xy[k] - xy[k - 1]) / DT if k > 0 else np.zeros(2)
            ours = (xy[k + 1] - xy[k]) / DT
            errors.append(np.abs(rvo_robot_velocity(xy[k], last, goal, state) - ours).max())
            wrong_buffer.append(
                np.abs(rvo_robot_velocity(xy[k], last, goal, state, 0.0) - ours).max()
            )
    errors, wrong_buffer = np.array(errors), np.array(wrong_buffer)
    assert len(errors) >= 300
    # RVO2 computes in single precision: near a tie of its linear program it may take
    # the other vertex
    assert np.mean(errors < 1e-5) >= 0.995 and np.median(errors) < 1e-6
    assert np.mean(wrong_buffer < 1e-5) < 0.95  # the check can fail: without the 0.01 m


def crowdnav_outcome(trace, humans, goal, robot_r, dt, last):
    """CrowdNav's step() on a traced episode (periods 0 .. last - 1): each period, each
    human moving on with its velocity at the sample against the robot's move to its next
    position (closest distance < r_h + r_r: collision, checked first), then the end point
    within robot_r of the goal: ``(outcome, periods)``."""
    xy = trace[["x", "y"]].to_numpy()
    for k in range(min(len(xy) - 1, last)):
        move = xy[k + 1] - xy[k]
        state = humans[humans.step == k]
        for h in state.itertuples():
            p = np.array([h.x, h.y]) - xy[k]
            e = p + (np.array([h.vx, h.vy]) - move / dt) * dt
            s = np.clip(-p @ (e - p) / max((e - p) @ (e - p), 1e-300), 0.0, 1.0)
            if np.hypot(*(p + s * (e - p))) - h.radius - robot_r < 0:
                return "collision", k + 1
        if np.hypot(*(xy[k + 1] - goal)) < robot_r:
            return "success", k + 1
    return "timeout", None


@pytest.mark.parametrize("controller", ["orca", "vo"])
def test_crowdnavs_collision_check_is_its_rule(controller):
    # the episodes run on past contacts (stop_on_collision=false) so that every period
    # is traced; CrowdNav's rule on the traces gives each episode's outcome and length
    # with stop_on_collision=true
    cfg = crowdnav_cfg(controller, visible=False, episodes=60, trace_episodes=60)
    traced = run_batch_with_traces(
        dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, stop_on_collision=False))
    )
    rows = run_batch(cfg)
    last = round((cfg.sim.max_time - 1.0) / DT)
    expected = []
    for e, trace in traced.robot_trace.groupby("episode"):
        humans = traced.obstacle_trace[traced.obstacle_trace.episode == e]
        goal = trace[["target_x", "target_y"]].to_numpy()[0]
        expected.append(crowdnav_outcome(trace, humans, goal, cfg.robot.radius, DT, last))
    outcomes = [o for o, _ in expected]
    assert outcomes.count("collision") >= 10 and outcomes.count("success") >= 10
    assert list(rows.outcome) == outcomes
    ended = [i for i, (o, _) in enumerate(expected) if o != "timeout"]
    assert list(rows.steps[ended]) == [expected[i][1] for i in ended]
    more = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, episodes=1000))
    exact = run_batch(
        dataclasses.replace(more, sim=dataclasses.replace(more.sim, collision_rule="exact"))
    )
    crowdnav = run_batch(more)
    differ = (exact.outcome != crowdnav.outcome) | (exact.steps != crowdnav.steps)
    assert differ.sum() >= 1  # the rules differ on these scenes (the check can fail)


def crowd_velocity_seen(robot_xy, dt):
    """CrowdNav's robot.get_observable_state() velocity at each sample: its last action's,
    (x_k - x_{k-1}) / dt, zero at the start."""
    v = np.zeros_like(robot_xy)
    v[1:] = np.diff(robot_xy, axis=0) / dt
    return v


def rvo_human_velocities(humans, goals, robot, robot_v):
    """CrowdNav's ORCA humans for one step, on pyrvo: each human with radius + 0.01 and
    CrowdNav's preferred velocity, the visible robot an agent with ``robot_v``."""
    import pyrvo

    sim = pyrvo.RVOSimulator(DT, *RVO_PARAMS, 0.3, 1.0)
    for h, goal in zip(humans, goals, strict=True):
        i = sim.add_agent((h[0], h[1]), *RVO_PARAMS, 0.31, 1.0, (h[2], h[3]))
        sim.set_agent_pref_velocity(i, tuple(crowdnav_preferred(h[:2], goal)))
    sim.add_agent(tuple(robot), *RVO_PARAMS, 0.31, 1.0, tuple(robot_v))
    sim.do_step()
    return np.array([sim.get_agent_velocity(i).to_tuple() for i in range(len(humans))])


def test_the_visible_humans_see_the_robots_last_period_velocity():
    # pyrvo given each traced state and the robot's velocity by CrowdNav's rule: its
    # humans' velocities are the moves of ours; with the Dubins car's heading velocity
    # (the sample rule) they are not
    cfg = crowdnav_cfg("integrated", visible=True, episodes=6, trace_episodes=6)
    result = run_batch_with_traces(cfg)
    errors, heading_errors = [], []
    for e, trace in result.robot_trace.groupby("episode"):
        xy = trace[["x", "y"]].to_numpy()
        seen = crowd_velocity_seen(xy, DT)
        heading = cfg.robot.speed * np.column_stack([np.cos(trace.theta), np.sin(trace.theta)])
        humans = result.obstacle_trace[result.obstacle_trace.episode == e]
        goals = -humans[humans.step == 0][["x", "y"]].to_numpy()  # circle crossing: -start
        for k in range(len(xy) - 1):
            now = humans[humans.step == k][["x", "y", "vx", "vy"]].to_numpy()
            moved = (humans[humans.step == k + 1][["x", "y"]].to_numpy() - now[:, :2]) / DT
            for robot_v, out in ((seen[k], errors), (heading[k], heading_errors)):
                got = rvo_human_velocities(now, goals, xy[k], robot_v)
                out.extend(np.abs(got - moved).max(axis=1))
    errors, heading_errors = np.array(errors), np.array(heading_errors)
    assert len(errors) >= 500
    assert np.mean(errors < 1e-5) >= 0.995
    assert np.mean(heading_errors < 1e-5) < 0.95


def test_the_robot_velocity_rule_changes_nothing_the_humans_do_not_see():
    cfg = crowdnav_cfg("integrated", visible=False, episodes=100)
    scenario = dataclasses.replace(cfg.scenario, robot_velocity_rule="sample")
    keys = ["outcome", "steps", "min_clearance"]
    assert run_batch(cfg)[keys].equals(run_batch(dataclasses.replace(cfg, scenario=scenario))[keys])


@pytest.mark.parametrize("argv, match", [
    (["robot.model=boat"], r"^robot.model='boat': must be one of \('dubins', 'holonomic'\)$"),
    (["robot=holonomic"], r"^controller=integrated does not drive robot=holonomic \(it drives dubins\)$"),
    (["controller=orca"], r"^controller=orca does not drive robot=dubins \(it drives holonomic\)$"),
    (["sim.collision_rule=late"], r"^sim.collision_rule='late': must be one of \('exact', 'crowdnav'\)$"),
    (["scenario=circle_crossing", "scenario.robot_velocity_rule=now"],
     r"^scenario.robot_velocity_rule='now': must be one of \('sample', 'last_period'\)$"),
    (["controller=orca", "robot=holonomic", "controller.max_neighbors=0"],
     r"^controller.max_neighbors=0: must be >= 1$"),
    (["controller=orca", "robot=holonomic", "controller.goal_approach=fast"],
     r"^controller.goal_approach='fast': must be one of \('one_period', 'crowdnav'\)$"),
    (["controller=orca", "robot=holonomic", "scenario.walls=corridor"],
     r"^scenario.walls='corridor': must be none with controller=orca"),
])  # fmt: skip
def test_bad_robot_and_orca_keys_are_refused_in_one_line(tmp_path, argv, match):
    refused(argv, tmp_path, match)


def test_a_holonomic_robot_s_max_turn_rate_names_no_other_part():
    from navexp.study.store import part_key

    cfg = crowdnav_cfg()
    turned = dataclasses.replace(cfg, robot=dataclasses.replace(cfg.robot, max_turn_rate=2.0))
    assert part_key(turned) == part_key(cfg)
    dubins = crowdnav_cfg("vo")
    faster = dataclasses.replace(dubins, robot=dataclasses.replace(dubins.robot, max_turn_rate=2.0))
    assert part_key(faster) != part_key(dubins)


def test_crowdnavs_published_orca_row_is_reproduced():
    # Chen et al., ICRA 2019, Table I: the ORCA robot among 5 humans that do not see it,
    # success 0.43, collision 0.57, time to goal 10.86 s (500 test cases)
    rows = run_batch(crowdnav_cfg(episodes=10_000))
    half = 1.96 * math.sqrt(0.43 * 0.57 / 500)
    assert abs(rows.success.mean() - 0.43) <= half
    assert abs(rows.collision.mean() - 0.57) <= half
    assert abs(rows.time_to_goal.mean() - 10.86) <= 0.3
