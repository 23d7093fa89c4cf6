"""VO's cull of the discs no candidate reaches: never a disc some candidate's time to
collision finds, even at the cull's boundary; and every disc the middle path misses."""

import math

import numba
import numpy as np

from navexp.kernels.controllers.velocity_obstacle import _candidate_rate
from navexp.kernels.controllers.vo_geometry import (
    beyond_every_candidate,
    candidate_spread,
    time_to_collision,
)


@numba.njit
def every_candidate_time(px, py, vx, vy, reach, theta, speed, u_max, dt, m, horizon):
    """The first time to collision of each of ``m`` candidates with one disc, uncut: the
    velocities as the VO baseline's ``decide`` computes them."""
    out = np.empty(m)
    for j in range(m):
        u = _candidate_rate(j, m, u_max)
        wx = speed * math.cos(theta + u * dt) - vx
        wy = speed * math.sin(theta + u * dt) - vy
        out[j] = time_to_collision(px, py, wx, wy, reach, horizon)
    return out


def scene(rng):
    """A robot's speed, turn bound, period, horizon and heading, and a disc's velocity."""
    speed = rng.uniform(0.3, 2.0)
    u_max = rng.uniform(0.2, 3.0)
    dt = rng.choice([0.05, 0.1, 0.25, 1.0])
    horizon = rng.uniform(0.5, 8.0)
    theta = rng.uniform(-math.pi, math.pi)
    v = rng.uniform(-1.5, 1.5, 2)
    return speed, u_max, dt, horizon, theta, v


def cull(p, c, reach, spread, horizon):
    """The cull as ``reachable`` calls it."""
    return beyond_every_candidate(p[0], p[1], c[0], c[1], reach + spread, horizon)


def test_a_culled_disc_is_free_of_every_candidate_even_at_the_boundary(rng):
    # the worst case of the bound |p - w t| >= |p - c t| - rho t: the widest candidate's
    # deviation from the middle velocity points at the disc, whose nearest point on the
    # middle path is the path's end, at reach + spread + eps; the widest candidate then
    # touches the disc's reach at the horizon, within eps. For eps just below 0 it
    # collides; for eps within the rounding above 0 its time may still round into the
    # horizon, which the margin must cover (a larger eps below 0 would start the robot
    # within reach, where moving away is free)
    culled = collided = 0
    for _ in range(4000):
        speed, u_max, dt, horizon, theta, _ = scene(rng)
        m = int(rng.choice([2, 5, 21]))
        j = int(rng.choice([0, m - 1]))
        psi = theta + _candidate_rate(j, m, u_max) * dt
        dev = speed * np.array([math.cos(psi) - math.cos(theta), math.sin(psi) - math.sin(theta)])
        d = dev / np.hypot(*dev)
        v = -rng.uniform(0.2, 1.0) * d - rng.uniform(0.0, 0.5) * np.array([-d[1], d[0]])
        c = speed * np.array([math.cos(theta), math.sin(theta)]) - v
        if d @ c < 0:
            continue  # the middle path's end would not be its nearest point
        reach = rng.uniform(0.05, 1.5)
        spread = candidate_spread(speed, u_max, dt) * horizon
        eps = (
            -(10.0 ** rng.uniform(-17, -3)) if rng.random() < 0.5 else 10.0 ** rng.uniform(-17, -1)
        )
        p = c * horizon + (reach + spread) * (1 + eps) * d
        times = every_candidate_time(*p, *v, reach, theta, speed, u_max, dt, m, horizon)
        if cull(p, c, reach, spread, horizon):
            culled += 1
            assert np.isinf(times).all(), (eps, times)
        if eps < -1e-9:
            assert math.isfinite(times[j])  # the construction touches the disc's reach
            collided += 1
    assert culled > 300 and collided > 500


def middle_path_distance(p, c, horizon, samples=20001):
    """The least distance of ``p - c t`` from the origin, ``t`` sampled on [0, horizon]."""
    t = np.linspace(0.0, horizon, samples)[:, None]
    return np.hypot(*(p - c * t).T).min()


def test_every_disc_the_middle_path_misses_is_culled_and_no_other(rng):
    missed = near = 0
    for _ in range(1500):
        speed, u_max, dt, horizon, theta, v = scene(rng)
        c = speed * np.array([math.cos(theta), math.sin(theta)]) - v
        p = rng.uniform(-8, 8, 2)
        reach = rng.uniform(0.05, 1.5)
        spread = candidate_spread(speed, u_max, dt) * horizon
        distance = middle_path_distance(p, c, horizon)  # no less than the true least
        if distance < reach + spread:
            near += 1
            assert not cull(p, c, reach, spread, horizon)
        elif distance > (reach + spread) * (1 + 1e-3) + 1e-3:
            missed += 1
            assert cull(p, c, reach, spread, horizon)
    assert missed > 300 and near > 300


def test_the_spread_is_the_widest_candidates_chord():
    # a turn of U_max dt = 0.5 rad at speed 2: chord 2 * 2 * sin(0.25); half a circle or
    # more: the diameter
    assert math.isclose(candidate_spread(2.0, 1.0, 0.5), 4.0 * math.sin(0.25))
    assert candidate_spread(2.0, 4.0, 1.0) == 4.0
