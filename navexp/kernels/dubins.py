"""Exact Dubins-car step (paper eq. 1-3): a circular arc, or a straight segment for u = 0.

With ``u`` held over ``dt`` the solution of ``x' = V cos(theta)``,
``y' = V sin(theta)``, ``theta' = u`` is closed-form; no Euler steps.
"""

import math

from navexp.kernels.geometry import wrap_angle
from navexp.kernels.jit import jit

STRAIGHT_EPS = 1e-9  # rad/s: below this |u| the arc is integrated as a segment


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
