"""Exact events between sampling times: contacts no sampling instant sees, and the
order of a target entry and a contact within one period."""

import dataclasses

import numpy as np
import pytest
from conftest import make_config
from kernel_records import run_kernel

from navexp.kernels import records as R
from navexp.scenarios import EpisodeSample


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
