"""Plane geometry for range sensing and clearance: rays, discs, segments.

References: ray-circle and ray-segment intersection as in Ericson,
*Real-Time Collision Detection* (2005), sections 5.3.2 and 5.1.9.
All lengths in metres, angles in radians.
"""

import math

from navexp.kernels.jit import jit

TWO_PI = 2.0 * math.pi
BEYOND_MARGIN = 1e-9  # relative and in m: squared culls keep this far from their boundary
ATAN2_ERROR = 2e-5  # rad: bound on |bounded_atan2(y, x) - atan2(y, x)| (tested; 1.3e-5 found)
# atan(z) ~ z (A1 + A3 z^2 + ... + A9 z^8) on [0, 1]: a least-squares fit at 4,000 Chebyshev nodes
ATAN_COEFFICIENTS = (
    0.9998787288884124,
    -0.33040531687016417,
    0.1804115509412638,
    -0.08540652844222102,
    0.02093090360529898,
)


@jit
def wrap_angle(a):
    """Wrap an angle to (-pi, pi]: ``a - 2 pi floor((a + pi) / (2 pi))``, then ``-pi`` to
    ``pi``. Most angles are in ``[-pi, pi)`` already, where the floor is 0 (a correctly
    rounded quotient of ``0 <= q < 2 pi`` by ``2 pi`` is below 1), so they skip the
    division; the result is the same to the bit."""
    q = a + math.pi
    w = a if 0.0 <= q < TWO_PI else a - TWO_PI * math.floor(q / TWO_PI)
    return math.pi if w <= -math.pi else w


@jit
def bounded_atan2(y, x):
    """``atan2(y, x)`` within ``ATAN2_ERROR`` (rad), in [-pi, pi]; 0 at the origin.

    For culls that widen their interval by the error (the scan's beam windows): about a
    third of the cost of ``math.atan2``. The octant's ratio ``z <= 1`` goes through an
    odd polynomial of degree 9 (``ATAN_COEFFICIENTS``).
    """
    ax = abs(x)
    ay = abs(y)
    big = max(ax, ay)
    if big == 0.0:
        return 0.0
    z = min(ax, ay) / big
    z2 = z * z
    a1, a3, a5, a7, a9 = ATAN_COEFFICIENTS
    a = z * (a1 + z2 * (a3 + z2 * (a5 + z2 * (a7 + z2 * a9))))
    if ay > ax:
        a = 0.5 * math.pi - a
    if x < 0.0:
        a = math.pi - a
    return -a if y < 0.0 else a


ASIN_BOUND_TOP = 0.9  # asin_upper_bound gives pi/2 from here up
# asin(z) = z + z^3/6 + z^5 q(z), q increasing on [0, 1) (every Taylor coefficient is > 0):
# q(z) <= q(ASIN_BOUND_TOP) below the top
ASIN_Z5 = (math.asin(ASIN_BOUND_TOP) - ASIN_BOUND_TOP - ASIN_BOUND_TOP**3 / 6.0) / ASIN_BOUND_TOP**5


@jit
def asin_upper_bound(z):
    """An upper bound on ``asin(z)`` for ``0 <= z < 1`` (rad): ``z + z^3/6 + ASIN_Z5 z^5``
    below ``ASIN_BOUND_TOP``, ``pi/2`` above. As computed it may fall short of ``asin(z)``
    by its rounding (about 1e-16 rad); it exceeds it by at most 0.003 rad for ``z <=
    0.5`` (0.013 rad below the top). The half-width ``asin(r / d)`` of a disc's beam
    window, which is widened by far more than the rounding: cheaper than ``asin`` or an
    angle from the tangent's length (a square root and a division)."""
    if z >= ASIN_BOUND_TOP:
        return 0.5 * math.pi
    z2 = z * z
    return z * (1.0 + z2 * (1.0 / 6.0 + z2 * ASIN_Z5))


@jit
def surely_beyond(dx, dy, distance):
    """Whether ``|(dx, dy)|`` exceeds ``distance`` (m) by more than ``BEYOND_MARGIN``, from
    squares alone: then ``hypot(dx, dy)`` (or ``sqrt(dx * dx + dy * dy)``) less any parts
    of ``distance`` exceeds the rest, as computed in floating point (the margin is far
    above its rounding), so a cull by this test decides as the square root would. False
    when unsure. The culls of the scan, the clearance, the contact search and VO's
    reachable discs."""
    bound = distance * (1.0 + BEYOND_MARGIN) + BEYOND_MARGIN
    return distance >= 0.0 and dx * dx + dy * dy > bound * bound


@jit
def ray_disc_distance(ox, oy, dx, dy, cx, cy, r):
    """Distance along the unit ray ``o + t d`` to the disc ``|p - c| <= r``.

    Returns 0 when ``o`` is inside the disc and ``inf`` when the ray misses.
    """
    mx = cx - ox
    my = cy - oy
    c2 = mx * mx + my * my - r * r
    if c2 <= 0.0:
        return 0.0
    b = mx * dx + my * dy
    if b <= 0.0:
        return math.inf
    disc = b * b - c2
    if disc < 0.0:
        return math.inf
    return b - math.sqrt(disc)


@jit
def ray_segment_distance(ox, oy, dx, dy, ax, ay, bx, by):
    """Distance along the unit ray ``o + t d`` to the segment ``[a, b]`` (``inf`` if none)."""
    ex = bx - ax
    ey = by - ay
    denom = dx * ey - dy * ex
    if denom == 0.0:
        return math.inf
    wx = ax - ox
    wy = ay - oy
    t = (wx * ey - wy * ex) / denom
    s = (wx * dy - wy * dx) / denom
    if t < 0.0 or s < 0.0 or s > 1.0:
        return math.inf
    return t


@jit
def nearest_on_segment(px, py, ax, ay, bx, by):
    """The point of the segment ``[a, b]`` nearest to ``p``."""
    ex = bx - ax
    ey = by - ay
    len2 = ex * ex + ey * ey
    s = 0.0
    if len2 > 0.0:
        s = ((px - ax) * ex + (py - ay) * ey) / len2
        s = min(1.0, max(0.0, s))
    return ax + s * ex, ay + s * ey


@jit
def point_segment_distance(px, py, ax, ay, bx, by):
    """Euclidean distance from point ``p`` to the segment ``[a, b]``."""
    nx, ny = nearest_on_segment(px, py, ax, ay, bx, by)
    qx = nx - px
    qy = ny - py
    return math.sqrt(qx * qx + qy * qy)
