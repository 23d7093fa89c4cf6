"""The exact Dubins step against fine Euler integration and hand-computed arcs."""

import math

import numpy as np
import pytest

from navexp import reference
from navexp.kernels.dubins import dubins_min_distance, dubins_step, path_enters


def test_straight_segment():
    assert dubins_step(1.0, 2.0, math.pi / 2, 0.0, 2.0, 0.5) == pytest.approx(
        (1.0, 3.0, math.pi / 2)
    )


def test_quarter_circle():
    # u = V / R: a quarter turn of radius 1 from the origin heading east ends at (1, 1)
    x, y, th = dubins_step(0.0, 0.0, 0.0, 1.0, 1.0, math.pi / 2)
    assert (x, y, th) == pytest.approx((1.0, 1.0, math.pi / 2))


def test_matches_fine_euler_on_random_inputs(rng):
    for _ in range(25):
        x, y = rng.uniform(-10, 10, 2)
        theta = rng.uniform(-math.pi, math.pi)
        u = rng.uniform(-2, 2)
        speed = rng.uniform(0.2, 3)
        dt = rng.uniform(0.01, 1.0)
        got = np.array(dubins_step(x, y, theta, u, speed, dt))
        want = np.array(reference.dubins_euler(x, y, theta, u, speed, dt))
        assert got[:2] == pytest.approx(want[:2], abs=2e-3 * speed * dt)
        assert reference.wrap(got[2] - want[2]) == pytest.approx(0.0, abs=1e-9)


def test_turning_radius_is_speed_over_turn_rate():
    # a full circle at u = U_max returns to the start; all points at R_m from the centre
    speed, u = 1.5, 0.75
    radius = speed / u
    x, y, th = 0.0, 0.0, 0.0
    for _ in range(100):
        x, y, th = dubins_step(x, y, th, u, speed, 2 * math.pi / u / 100)
        assert math.hypot(x, y - radius) == pytest.approx(radius)
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-9)


def test_min_distance_to_path_matches_dense_sampling(rng):
    for _ in range(200):
        x, y = rng.uniform(-2, 2, 2)
        theta = rng.uniform(-math.pi, math.pi)
        u = rng.choice([0.0, rng.uniform(-3, 3)])
        speed, dt = rng.uniform(0.5, 2), rng.uniform(0.1, 3)
        p = rng.uniform(-4, 4, 2)
        x1, y1, _ = dubins_step(x, y, theta, u, speed, dt)
        got = dubins_min_distance(x, y, theta, u, speed, dt, x1, y1, p[0], p[1])
        want = reference.path_min_distance(x, y, theta, u, speed, dt, p)
        assert got == pytest.approx(want, abs=1e-5)


def test_min_distance_sees_a_target_passed_between_samples():
    # a quarter arc of radius 1 around (0, 1) passes at 0.1 m from (0.7, 0.3) mid-period
    got = dubins_min_distance(
        0.0, 0.0, 0.0, 1.0, 1.0, math.pi / 2, 1.0, 1.0, 0.7071 * 0.9, 1 - 0.7071 * 0.9
    )
    assert got == pytest.approx(0.1, abs=1e-4)


def test_a_path_enters_the_target_exactly_when_its_distance_says_so(rng):
    # path_enters skips the arc for a target farther than the path is long: it must
    # agree with the arc's distance everywhere, most of all where the path heads
    # straight at the target's edge and the bound is tight
    skipped = 0
    for _ in range(400):
        x, y = rng.uniform(-50, 50, 2)
        theta = rng.uniform(-math.pi, math.pi)
        u = rng.choice([0.0, 2e-9, -1e-6, 1e-3, rng.uniform(-3, 3)])
        speed, dt, reach = rng.uniform(0.1, 2), rng.uniform(0.05, 1), rng.uniform(0.1, 1)
        x1, y1, _ = dubins_step(x, y, theta, u, speed, dt)
        for gap in (-1e-3, -1e-9, 0.0, 1e-12, 1e-10, 3e-9, 1e-6, 1e-3, 1.0, 30.0):
            for bearing in (theta, theta + u * dt / 2, rng.uniform(-math.pi, math.pi)):
                out = reach + speed * dt + gap  # from the start, the path's length beyond reach
                px, py = x + out * math.cos(bearing), y + out * math.sin(bearing)
                distance = math.hypot(px - x, py - y)
                want = dubins_min_distance(x, y, theta, u, speed, dt, x1, y1, px, py) <= reach
                got = path_enters(x, y, theta, u, speed, dt, x1, y1, px, py, reach, distance)
                assert got == want, (x, y, theta, u, speed, dt, reach, gap, bearing)
                skipped += distance - speed * dt > reach + 1e-6
    assert skipped > 1000  # most far targets are decided without the arc
