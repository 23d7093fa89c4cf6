"""Exact events between sampling times: contacts no sampling instant sees, and the
order of a target entry and a contact within one period."""

import dataclasses

import numpy as np
import pytest

from navexp.kernels import records as R
from navexp.scenarios import EpisodeSample
from tests.helpers.configs import make_config
from tests.helpers.kernel_records import run_kernel


def one_obstacle(x, y, vx, vy, radius, target=(20.0, 0.0), speed=1.0):
    """The robot at the origin heading +x (1 m/s), one rigid disc moving linearly."""
    return EpisodeSample(
        pose=np.array([0.0, 0.0, 0.0, *target]),
        anchors=np.array([[x, y, vx, vy]]),
        discs=np.array([[0.0, 0.0, 0.0, 0.0, 0.0, radius]]),
        disc_group=np.zeros(1, dtype=np.int64),
    )


def config():
    """The integrated controller with a 0.5 m scan: the discs below start farther away,
    so in the first period the robot drives straight at 1 m/s (x = t, y = 0)."""
    cfg = make_config("integrated", density=0.0, episodes=1, max_time=5.0)
    ctrl = dataclasses.replace(cfg.controller, d_safe=0.26, look_ahead=0.5)
    return dataclasses.replace(
        cfg, controller=ctrl, sensor=dataclasses.replace(cfg.sensor, range=0.5)
    )


def closest_x(distance, y0=1.0):
    """Start x of a disc moving at (0, -20) m/s from y0 whose centre passes ``distance``
    from the robot's centre (relative motion (-1, -20) m/s: a line at that distance)."""
    return (distance * np.sqrt(401.0) + y0) / 20.0


def test_a_contact_between_samples_is_a_collision():
    # a small fast disc crosses the robot's path at t = 0.05 s: 1.05 m and 1.03 m away at
    # the samples t = 0 and t = 0.1 s, overlapping by 2 cm in between
    sample = one_obstacle(0.33, 1.0, 0.0, -20.0, 0.05)
    outcome, metrics = run_kernel(config(), [sample])
    assert outcome[0] == R.OUTCOME_COLLISION
    assert metrics[0, R.M_STEPS] == 1
    assert metrics[0, R.M_MIN_CLEARANCE] == pytest.approx(0.25, abs=1e-9)  # the contact


@pytest.mark.parametrize("miss,collides", [(0.0005, False), (-0.0005, True)])
def test_a_pass_half_a_millimetre_away_is_no_contact_and_half_a_millimetre_in_is(miss, collides):
    # closest approach at t = 0.05 s: at the samples t = 0, 0.1 s the disc is 1 m away
    sample = one_obstacle(closest_x(0.30 + miss), 1.0, 0.0, -20.0, 0.05)
    outcome, metrics = run_kernel(config(), [sample])
    assert (outcome[0] == R.OUTCOME_COLLISION) == collides
    if not collides:
        assert metrics[0, R.M_MIN_CLEARANCE] > 0.25


def test_a_target_entered_before_a_contact_in_the_same_period_is_a_success():
    # target circle (0.5 m) entered at t = 0.05 s; a disc touches the robot from t = 0.076 s
    target = (0.55, 0.0)
    sample = one_obstacle(0.19, 1.8, 0.0, -20.0, 0.05, target=target)
    outcome, _ = run_kernel(config(), [sample])
    assert outcome[0] == R.OUTCOME_SUCCESS
    earlier = one_obstacle(0.19, 1.0, 0.0, -20.0, 0.05, target=target)  # touches from 0.037 s
    outcome, _ = run_kernel(config(), [earlier])
    assert outcome[0] == R.OUTCOME_COLLISION


@pytest.mark.parametrize(
    "robot_x,start,velocity,bearing,obstacle_closing,robot_closing",
    [
        # head-on: centres 0.45 m apart at t = 0.3667 s, on the x axis
        (0.0, (1.0, 0.0), (-0.5, 0.0), 0.0, 0.5, 1.0),
        # from behind (the robot starts at x = 2): contact at t = 0.275 s
        (2.0, (1.0, 0.0), (3.0, 0.0), np.pi, 3.0, -1.0),
        # from the left, across the path: |(0.5 - t, 1 - 2t)| = 0.45 at t = 0.29875 s,
        # where that vector is along (1, 2) / sqrt(5): bearing atan(2), closing speeds
        # 2 * 2 / sqrt(5) (it) and 1 / sqrt(5) (the robot)
        (0.0, (0.5, 1.0), (0.0, -2.0), np.arctan(2.0), 4.0 / np.sqrt(5.0), 1.0 / np.sqrt(5.0)),
    ],
)
def test_a_collision_says_who_closed_the_gap(
    robot_x, start, velocity, bearing, obstacle_closing, robot_closing
):
    # the robot drives straight along +x at 1 m/s (a 0.3 m scan sees the disc of radius
    # 0.2 only within the period of the contact, too late to turn)
    cfg = dataclasses.replace(config(), sensor=dataclasses.replace(config().sensor, range=0.3))
    cfg = dataclasses.replace(cfg, controller=dataclasses.replace(cfg.controller, look_ahead=0.3))
    sample = one_obstacle(*start, *velocity, 0.2)
    sample.pose[0] = robot_x
    outcome, metrics = run_kernel(cfg, [sample])
    assert outcome[0] == R.OUTCOME_COLLISION
    got = metrics[0, [R.M_CONTACT_BEARING, R.M_OBSTACLE_CLOSING_SPEED, R.M_ROBOT_CLOSING_SPEED]]
    assert abs(got[0]) == pytest.approx(bearing, abs=1e-6)
    assert got[1:] == pytest.approx([obstacle_closing, robot_closing], abs=1e-6)


def test_no_collision_no_attribution():
    outcome, metrics = run_kernel(config(), [one_obstacle(5.0, 5.0, 0.0, 0.0, 0.2)])
    assert outcome[0] != R.OUTCOME_COLLISION
    assert np.isnan(
        metrics[0, [R.M_CONTACT_BEARING, R.M_OBSTACLE_CLOSING_SPEED, R.M_ROBOT_CLOSING_SPEED]]
    ).all()
