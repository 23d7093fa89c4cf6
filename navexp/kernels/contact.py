"""Exact contacts between sampling times: the first time within a period at which the
robot, moving on its exact arc, touches an obstacle moving on its crowd model.

For each obstacle the gap ``g(tau) = |x(tau) - c(tau)| - r - radius`` (for a wall
the point-segment distance less ``radius``) changes no faster than ``L = V + s``,
with ``s`` a bound on the obstacle's speed during the period. Conservative
advancement steps ``tau += g / L``, which cannot step over a contact; once the
gap is within ``CONTACT_TOL`` (1 mm), a short window ahead is searched for the
gap's minimum: a contact is reported only where the gap reaches 0 (found by
bisection, exact to rounding), so a near miss by less than 1 mm is not a
collision and a collision is never missed. Obstacles that cannot reach the robot
within the period (``g(0) > L dt``) are skipped at the cost of one distance; the
discs that may are listed by the sample's clearance pass
(:func:`navexp.kernels.sensing.clearance_and_near`), so the search does not loop over
the whole crowd a second time.

Reference: conservative advancement, B. Mirtich, "Impulse-based dynamic
simulation of rigid body systems", PhD thesis, UC Berkeley, 1996, ch. 2.

The contact's attribution (the ``contact_bearing``, ``obstacle_closing_speed`` and
``robot_closing_speed`` columns) is :func:`closing` at the contact.

The kernels :func:`_first_contact` and :func:`_attribute_contact` are templates: ``crowd_disc_at`` and
``crowd_speed_bound`` are bound to the crowd model's kernels by
:func:`navexp.kernels.episode.episode_kernel`. Measured cost (50 obstacles, 360
beams, 1 thread): see the closing note of the exact-events change.
"""

import math

from navexp.kernels.binding import unbound
from navexp.kernels.dubins import dubins_step
from navexp.kernels.geometry import (
    nearest_on_segment,
    point_segment_distance,
    surely_beyond,
    wrap_angle,
)
from navexp.kernels.jit import jit, jit_borrowing

CONTACT_TOL = 1e-3  # m: below this gap the window ahead is searched for a contact
FINITE_DIFFERENCE = 1e-6  # s: an obstacle's velocity at a contact, from its positions
MAX_ADVANCES = 10_000  # per obstacle and period; each advance is at least CONTACT_TOL / L


# the crowd model's hooks the templates below call (bound by episode.contact_kernels)
crowd_disc_at = crowd_speed_bound = unbound


def _gap(state, obs, i, x, y, theta, u, speed, radius, t, tau):
    """The gap (m) between the robot and obstacle ``i`` (discs first, then walls)
    ``tau`` s into the period that began at ``t``; ``inf`` for an absent disc."""
    xr, yr, _ = dubins_step(x, y, theta, u, speed, tau)
    if i < obs.count:
        cx, cy, r = crowd_disc_at(state, obs, i, t + tau)
        return math.hypot(xr - cx, yr - cy) - r - radius if r > 0.0 else math.inf
    w = obs.walls[i - obs.count]
    return point_segment_distance(xr, yr, w[0], w[1], w[2], w[3]) - radius


def _contact_with(state, obs, i, x, y, theta, u, speed, radius, t, dt, gap0, lipschitz):
    """The first contact time with obstacle ``i`` in ``[0, dt]`` and the gap there."""
    tau, g = 0.0, gap0
    for _ in range(MAX_ADVANCES):
        if g <= 0.0:
            return tau, g
        if g <= CONTACT_TOL:  # near: look for the gap's minimum in a short window ahead
            a, b = tau, min(dt, tau + 4.0 * CONTACT_TOL / lipschitz)
            for _ in range(50):
                m1 = a + (b - a) / 3.0
                m2 = b - (b - a) / 3.0
                g1 = _gap(state, obs, i, x, y, theta, u, speed, radius, t, m1)
                if g1 <= 0.0:
                    b = m1
                    break
                if g1 < _gap(state, obs, i, x, y, theta, u, speed, radius, t, m2):
                    b = m2
                else:
                    a = m1
            g_min = _gap(state, obs, i, x, y, theta, u, speed, radius, t, b)
            if g_min <= 0.0:  # touches: the first crossing lies between tau and b
                lo, hi = tau, b
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if _gap(state, obs, i, x, y, theta, u, speed, radius, t, mid) <= 0.0:
                        hi = mid
                    else:
                        lo = mid
                return hi, _gap(state, obs, i, x, y, theta, u, speed, radius, t, hi)
            tau = min(dt, tau + 4.0 * CONTACT_TOL / lipschitz)
        else:
            tau += g / lipschitz
        if tau >= dt:
            return math.inf, math.inf
        g = _gap(state, obs, i, x, y, theta, u, speed, radius, t, tau)
    return math.inf, math.inf


def _first_contact(state, obs, x, y, theta, u, speed, radius, t, dt, speed_cap, near):
    """The first time (s into the period that began at ``t``) at which the robot
    touches an obstacle, the clearance ``d`` then (``<= radius``) and the obstacle's
    index (discs, then walls); ``(inf, inf, -1)`` when it touches none. ``speed_cap`` bounds every obstacle's speed in the episode:
    obstacles farther than ``(V + speed_cap) dt`` are skipped at the cost of one
    distance (from the positions placed at ``t``). ``near`` is ``(reach, n, indices)``
    from :func:`navexp.kernels.sensing.clearance_and_near` at this sample: when
    ``(V + speed_cap) dt <= reach`` only those ``n`` discs can pass that first test,
    and only they are looked at (else every disc)."""
    first, clear, hit = math.inf, math.inf, -1
    reach = (speed + speed_cap) * dt
    listed = reach <= near[0]
    n_discs = near[1] if listed else obs.count
    indices = near[2]
    for k in range(n_discs + obs.n_walls):
        if k < n_discs:
            i = indices[k] if listed else k
            if obs.radius[i] <= 0.0:
                continue
            dx = obs.x[i] - x
            dy = obs.y[i] - y
            if surely_beyond(dx, dy, reach + obs.radius[i] + radius):
                continue  # gap0 > reach as computed below, without its hypot
            gap0 = math.hypot(dx, dy) - obs.radius[i] - radius
            if gap0 > reach:
                continue
            lipschitz = speed + crowd_speed_bound(state, obs, i, t, dt)
        else:
            i = obs.count + k - n_discs  # a wall's index follows the discs'
            w = obs.walls[k - n_discs]
            gap0 = point_segment_distance(x, y, w[0], w[1], w[2], w[3]) - radius
            lipschitz = speed
        if gap0 > lipschitz * dt:
            continue
        tau, g = _contact_with(state, obs, i, x, y, theta, u, speed, radius, t, dt, gap0, lipschitz)
        if tau < first:
            first, clear, hit = tau, radius + g, i
    return first, clear, hit


@jit
def every_disc(obs):
    """The ``near`` of :func:`_first_contact` that has it look at every disc (its index
    array, any int64 array, is then never read)."""
    return -math.inf, 0, obs.group


@jit
def closing(rx, ry, heading, speed, cx, cy, cvx, cvy):
    """Attribution of a contact: the obstacle's bearing from the robot relative to its
    heading (rad, front 0, behind pi), the obstacle's velocity component towards the
    robot and the robot's towards the obstacle (m/s, positive when closing)."""
    dx, dy = cx - rx, cy - ry
    dist = math.hypot(dx, dy)
    if dist == 0.0:
        return math.nan, math.nan, math.nan
    nx, ny = dx / dist, dy / dist
    bearing = wrap_angle(math.atan2(ny, nx) - heading)
    robot = speed * (math.cos(heading) * nx + math.sin(heading) * ny)
    return bearing, -(cvx * nx + cvy * ny), robot


def _attribute_contact(state, obs, hit, x, y, theta, u, speed, t, tau):
    """:func:`closing` at a contact ``tau`` s into the period begun at ``t`` with obstacle
    ``hit`` (a disc's velocity by a 1 us finite difference of its position; a wall's
    nearest point, at rest)."""
    rx, ry, heading = dubins_step(x, y, theta, u, speed, tau)
    if hit >= obs.count:
        w = obs.walls[hit - obs.count]
        cx, cy = nearest_on_segment(rx, ry, w[0], w[1], w[2], w[3])
        return closing(rx, ry, heading, speed, cx, cy, 0.0, 0.0)
    cx, cy, _ = crowd_disc_at(state, obs, hit, t + tau)
    h = FINITE_DIFFERENCE if tau >= FINITE_DIFFERENCE else -FINITE_DIFFERENCE
    bx, by, _ = crowd_disc_at(state, obs, hit, t + tau - h)
    return closing(rx, ry, heading, speed, cx, cy, (cx - bx) / h, (cy - by) / h)


@jit_borrowing
def attribute_sample(obs, x, y, theta, speed, radius):
    """:func:`closing` for an overlap found at a sample: the nearest obstacle as placed
    (a disc with its velocity, a wall's nearest point at rest)."""
    best, cx, cy, cvx, cvy = math.inf, math.nan, math.nan, 0.0, 0.0
    for i in range(obs.count):
        if obs.radius[i] > 0.0:
            g = math.hypot(obs.x[i] - x, obs.y[i] - y) - obs.radius[i]
            if g < best:
                best, cx, cy, cvx, cvy = g, obs.x[i], obs.y[i], obs.vx[i], obs.vy[i]
    for k in range(obs.n_walls):
        w = obs.walls[k]
        px, py = nearest_on_segment(x, y, w[0], w[1], w[2], w[3])
        g = math.hypot(px - x, py - y)
        if g < best:
            best, cx, cy, cvx, cvy = g, px, py, 0.0, 0.0
    return closing(x, y, theta, speed, cx, cy, cvx, cvy)


@jit_borrowing
def crowdnav_contact(obs, x, y, x1, y1, radius, dt):
    """CrowdNav's collision check of one period (its ``CrowdSim.step``): each present
    disc moving on with its velocity at the sample, against the robot's straight move
    from ``(x, y)`` to ``(x1, y1)``; a collision where the closest distance of the
    relative motion is less than the sum of the radii. The first such disc (in order),
    ``-1`` if none. Walls are not checked (CrowdNav has none)."""
    rvx = (x1 - x) / dt
    rvy = (y1 - y) / dt
    for i in range(obs.count):
        r = obs.radius[i]
        if r <= 0.0:
            continue
        px = obs.x[i] - x
        py = obs.y[i] - y
        ex = px + (obs.vx[i] - rvx) * dt
        ey = py + (obs.vy[i] - rvy) * dt
        if point_segment_distance(0.0, 0.0, px, py, ex, ey) - r - radius < 0.0:
            return i
    return -1
