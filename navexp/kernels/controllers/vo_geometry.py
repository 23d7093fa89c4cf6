"""The VO baseline's geometry: a candidate's time to collision with a moving disc, and
the test that tells a disc no candidate can reach within the horizon.

The robot moves from the origin at a candidate's velocity ``w_j``; a disc of centre ``p``
(relative to the robot) moves at ``v_i``. In the disc's frame the robot's path is
``p - w t`` with ``w = w_j - v_i``, and the candidate collides with the disc at the first
``t`` in ``[0, tau]`` with ``|p - w t| < reach`` (:func:`time_to_collision`). The
candidates' headings lie within ``U_max dt`` of the robot's, so their velocities lie
within ``rho = 2 V sin(U_max dt / 2)`` of the middle one, ``c = V e(theta) - v_i``, and
``|p - w t| >= |p - c t| - rho t``. A disc whose distance from the middle path
``p - c t`` exceeds ``reach + rho tau`` over the whole horizon, by a margin far above the
rounding of :func:`time_to_collision`, is therefore reached by no candidate
(:func:`beyond_every_candidate`).
"""

import math

from navexp.kernels.jit import jit

MISS_MARGIN = 1e-6  # relative to the scene's lengths: how far beyond reach a culled disc is


@jit
def time_to_collision(px, py, wx, wy, reach, horizon):
    """First time in [0, horizon] at which ``|p - w t| < reach``; ``inf`` if none.

    Parameters
    ----------
    px, py : float
        Obstacle centre relative to the robot, m.
    wx, wy : float
        Robot velocity relative to the obstacle, m/s.
    reach : float
        r_i + d_safe, m.
    horizon : float
        tau, s.

    Notes
    -----
    Already inside the inflated disc, a candidate collides at ``t = 0`` only if it
    closes the distance (``p . w > 0``); moving away is allowed, as in the
    integrated controller's rule for points within ``d_safe``.
    """
    p2 = px * px + py * py
    b = px * wx + py * wy
    c = p2 - reach * reach
    if c < 0.0:
        return 0.0 if b > 0.0 else math.inf
    if b <= 0.0:
        return math.inf
    a = wx * wx + wy * wy
    disc = b * b - a * c
    if disc < 0.0:
        return math.inf
    t = (b - math.sqrt(disc)) / a
    return t if t <= horizon else math.inf


@jit
def candidate_spread(speed, max_turn_rate, dt):
    """``rho`` (m/s): how far any candidate's velocity lies from the middle one,
    ``V e(theta)``: the chord ``2 V sin(U_max dt / 2)`` of the widest turn (``2 V`` for a
    turn of half a circle or more)."""
    return 2.0 * speed * math.sin(min(max_turn_rate * dt, math.pi) / 2.0)


@jit
def beyond_every_candidate(px, py, cx, cy, reach, horizon):
    """Whether the middle path ``p - c t``, ``t`` in ``[0, horizon]``, stays farther than
    ``reach`` from the origin by more than ``MISS_MARGIN`` times the test's lengths (a
    bound on ``|p| + |c| horizon + reach``, plus 1 m): with ``reach`` the disc's reach
    plus ``rho * horizon`` (:func:`candidate_spread`), then no candidate collides with
    the disc within the horizon, as :func:`time_to_collision` computes it.

    The margin covers the rounding of :func:`time_to_collision`, at worst about
    ``3e-8 |p|`` near a grazing path, and of this test. False when unsure (and when
    ``c = 0``). The nearest point of the path is at ``t = p.c / |c|^2`` clipped to the
    horizon; the test is the same with every length times ``|c|^2``, so it has neither a
    division nor a branch, and a loop over discs computes four at once.
    """
    scale = abs(px) + abs(py) + (abs(cx) + abs(cy)) * horizon + reach + 1.0
    bound = reach + MISS_MARGIN * scale
    pc = px * cx + py * cy
    c2 = cx * cx + cy * cy
    k = min(max(pc, 0.0), horizon * c2)  # the nearest point's time, times c2
    ex = px * c2 - cx * k
    ey = py * c2 - cy * k
    return ex * ex + ey * ey > (bound * c2) * (bound * c2)
