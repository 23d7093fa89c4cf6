"""Exact Dubins-car step (paper eq. 1-3): a circular arc, or a straight segment for u = 0.

With ``u`` held over ``dt`` the solution of ``x' = V cos(theta)``,
``y' = V sin(theta)``, ``theta' = u`` is closed-form; no Euler steps.
"""

import math

from navexp.kernels.geometry import wrap_angle
from navexp.kernels.jit import jit

STRAIGHT_EPS = 1e-9  # rad/s: below this |u| the arc is integrated as a segment
REACH_MARGIN = 1e-9  # relative: path_enters decides without the arc this far from the edge


@jit
def dubins_step(x, y, theta, u, speed, dt):
    """Advance the pose by one period with constant turn rate.

    Parameters
    ----------
    x, y : float
        Position, m.
    theta : float
        Heading, rad.
    u : float
        Turn rate, rad/s, held over the period.
    speed : float
        V, m/s.
    dt : float
        Period, s.

    Returns
    -------
    (float, float, float)
        The new ``x``, ``y`` and ``theta`` (wrapped to (-pi, pi]).
    """
    if abs(u) < STRAIGHT_EPS:
        return x + speed * dt * math.cos(theta), y + speed * dt * math.sin(theta), theta
    theta1 = theta + u * dt
    rad = speed / u
    x1 = x + rad * (math.sin(theta1) - math.sin(theta))
    y1 = y - rad * (math.cos(theta1) - math.cos(theta))
    return x1, y1, wrap_angle(theta1)


@jit
def dubins_min_distance(x, y, theta, u, speed, dt, x1, y1, px, py):
    """Smallest distance (m) from point ``p`` to the path of one :func:`dubins_step`
    from ``(x, y, theta)`` that ends at ``(x1, y1)`` (the step's result, passed in
    so that it is not computed twice).

    Exact: point-segment distance for a straight step; for an arc, the distance
    to the circle where the nearest circle point lies inside the swept angle,
    else the nearer end point.
    """
    end = min(math.hypot(px - x, py - y), math.hypot(px - x1, py - y1))
    if abs(u) < STRAIGHT_EPS:
        ex = x1 - x
        ey = y1 - y
        len2 = ex * ex + ey * ey
        s = min(1.0, max(0.0, ((px - x) * ex + (py - y) * ey) / len2)) if len2 > 0.0 else 0.0
        return math.hypot(x + s * ex - px, y + s * ey - py)
    rad = speed / u  # signed radius: centre to the left for u > 0
    cx = x - rad * math.sin(theta)
    cy = y + rad * math.cos(theta)
    # angle of the robot around the centre: start a0, swept by u * dt
    a0 = math.atan2(y - cy, x - cx)
    ap = math.atan2(py - cy, px - cx)
    swept = u * dt
    rel = wrap_angle(ap - a0)
    if swept < 0.0:
        rel = -rel
    if rel < 0.0:
        rel += 2.0 * math.pi
    if rel <= abs(swept):
        return min(end, abs(abs(rad) - math.hypot(px - cx, py - cy)))
    return end


@jit
def path_enters(x, y, theta, u, speed, dt, x1, y1, px, py, reach, distance):
    """Whether one :func:`dubins_step` from ``(x, y, theta)`` to ``(x1, y1)`` comes within
    ``reach`` of ``p``: ``dubins_min_distance(...) <= reach``, ``distance`` being
    ``hypot(px - x, py - y)``.

    The path (``|speed| dt`` long) keeps within that length of its start, so a point
    farther than ``reach`` plus the length is not entered, and the arc is not computed.
    The margin, relative to the lengths and coordinates at hand and to the arc's radius
    (whose rounding the arc's distance carries), is far above any rounding of either.
    """
    scale = 1.0 + distance + abs(x) + abs(y) + abs(px) + abs(py)
    if abs(u) >= STRAIGHT_EPS:
        scale += abs(speed / u)
    if distance - abs(speed) * dt > reach + REACH_MARGIN * scale:
        return False
    return dubins_min_distance(x, y, theta, u, speed, dt, x1, y1, px, py) <= reach


@jit
def first_entry(x, y, theta, u, speed, dt, px, py, reach):
    """The first time (s, in ``[0, dt]``) at which one :func:`dubins_step` comes within
    ``reach`` of point ``p``; ``inf`` if it never does.

    Along one period (an arc of less than half a turn) the distance to a point falls
    and then rises, so the first entry is found by bisection before the nearest
    point (60 halvings: exact to rounding).
    """
    if math.hypot(px - x, py - y) <= reach:
        return 0.0
    x1, y1, _ = dubins_step(x, y, theta, u, speed, dt)
    if dubins_min_distance(x, y, theta, u, speed, dt, x1, y1, px, py) > reach:
        return math.inf
    lo, hi = 0.0, dt  # distance > reach at lo; find the nearest time, then the crossing
    a, b = 0.0, dt
    for _ in range(60):  # ternary search of the (unimodal) distance for its minimum
        m1 = a + (b - a) / 3.0
        m2 = b - (b - a) / 3.0
        d1 = _distance_after(x, y, theta, u, speed, m1, px, py)
        d2 = _distance_after(x, y, theta, u, speed, m2, px, py)
        if d1 <= reach:
            b = m1
        elif d1 < d2:
            b = m2
        else:
            a = m1
    hi = b if _distance_after(x, y, theta, u, speed, b, px, py) <= reach else dt
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _distance_after(x, y, theta, u, speed, mid, px, py) <= reach:
            hi = mid
        else:
            lo = mid
    return hi


@jit
def _distance_after(x, y, theta, u, speed, tau, px, py):
    """Distance from ``p`` to the robot ``tau`` s into a step."""
    xt, yt, _ = dubins_step(x, y, theta, u, speed, tau)
    return math.hypot(px - xt, py - yt)


@jit
def heading_velocity(speed, theta):
    """The velocity (m/s) of a robot moving at ``speed`` along heading ``theta``."""
    return speed * math.cos(theta), speed * math.sin(theta)
