"""Crowd model ``social_force``: the social force model (Helbing & Molnar, Phys. Rev. E 51,
1995) with the agent-agent term of Moussaid et al. (Proc. R. Soc. B 276, 2009), as
PySocialForce 1.1 computes its default force set (``DesiredForce``, ``SocialForce``,
``ObstacleForce``; no group forces).

Each period, agent ``i`` at ``p_i`` with velocity ``v_i``, goal direction ``e_i``
and distance ``d_i`` to its goal feels ``F_i = F_goal + F_social + F_walls``:

- goal: ``(s_i e_i - v_i) / tau`` while ``d_i > 0.2`` m, else ``-v_i / tau``;
- social, summed over the other present agents ``j`` (and the robot, when visible):
  with ``D = lambda (v_j - v_i) + (p_i - p_j) / |p_i - p_j|``, ``t = D / |D|``,
  ``B = gamma |D|`` and ``theta`` the angle from ``p_i - p_j`` to ``t`` (wrapped into
  ``(-pi, pi]`` unless ``sf_wrap_angle`` is false), ``factor (exp(-|p_i - p_j| / B - (n' B theta)^2) t
  - sign(theta) exp(-|p_i - p_j| / B - (n B theta)^2) t_left)``;
- walls, summed over points sampled every 0.1 m along each wall (PySocialForce's
  resolution) whose distance minus the radius ``x`` is below ``threshold``:
  ``factor exp(-x / sigma)`` along the unit vector from the point to the agent.

Then ``v_i' = v_i + dt F_i``, capped at ``multiplier s_i``, zero within 0.5 m of
the goal (PySocialForce's stop rule), and ``p_i += v_i' dt``. Deviations from
PySocialForce, on purpose: ``theta`` is wrapped by default (PySocialForce
subtracts two ``atan2`` values unwrapped, which switches the term off for
bearings across the negative x axis; ``sf_wrap_angle=false`` does the same); the
desired speed is the agent's preferred speed and the cap ``multiplier`` times it
(PySocialForce uses ``1.3 |v_i(0)|`` for both); the wall term uses each agent's
radius (PySocialForce one scene radius).
"""

import math
from typing import NamedTuple

import numpy as np

from navexp.kernels.crowds import agents as crowd_agents
from navexp.kernels.crowds.agents import disc_at, place, robot_agent, speed_bound
from navexp.kernels.jit import jit, jit_borrowing

GOAL_THRESHOLD = 0.2  # m, PySocialForce's DesiredForce goal_threshold
STOP_DISTANCE = 0.5  # m, PySocialForce stops an agent this near its goal
WALL_RESOLUTION = 10.0  # wall points per m (PySocialForce's EnvState resolution)


SEPARATION_TRACKED = True  # crowd_min_separation, crowd_collisions: how well they avoid


@jit
def wall_points(walls, n_walls):
    """Points along each wall as PySocialForce samples them (``int(length * 10)`` points
    from end to end): ``(x, y, first)``, ``first[w]`` the first point of wall ``w``."""
    first = np.zeros(n_walls + 1, dtype=np.int64)
    for w in range(n_walls):
        length = math.hypot(walls[w, 2] - walls[w, 0], walls[w, 3] - walls[w, 1])
        first[w + 1] = first[w] + int(length * WALL_RESOLUTION)
    x = np.empty(first[n_walls])
    y = np.empty(first[n_walls])
    for w in range(n_walls):
        k = first[w + 1] - first[w]
        for m in range(k):
            f = m / (k - 1) if k > 1 else 0.0
            x[first[w] + m] = walls[w, 0] + f * (walls[w, 2] - walls[w, 0])
            y[first[w] + m] = walls[w, 1] + f * (walls[w, 3] - walls[w, 1])
    return x, y, first


class SocialForceState(NamedTuple):
    """A social-force crowd's state: its agents, the sampled wall points and the speed cap."""

    agents: crowd_agents.Agents
    wall_points: np.ndarray  # (P, 2) m, points along the walls (WALL_RESOLUTION per m)
    speed_cap: float  # sf_max_speed_multiplier: speed cap / preferred speed


@jit
def start(crowd, setup, e, seed):
    """The agents' obstacles and state plus the sampled wall points."""
    obs, agents = crowd_agents.start(crowd, setup, e, seed)
    cap = setup.crowd.sf_max_speed_multiplier
    return obs, SocialForceState(agents, wall_points(obs.walls, obs.n_walls), cap)


@jit
def social_term(px, py, vx, vy, ox, oy, ovx, ovy, c):
    """The Moussaid social force on an agent at ``(px, py)`` from one at ``(ox, oy)``."""
    dx, dy = px - ox, py - oy
    d_len = math.sqrt(dx * dx + dy * dy)
    if d_len == 0.0:
        return 0.0, 0.0  # PySocialForce's normalize gives a zero direction
    ex, ey = dx / d_len, dy / d_len
    ix = c.sf_lambda_importance * (ovx - vx) + ex
    iy = c.sf_lambda_importance * (ovy - vy) + ey
    i_len = math.sqrt(ix * ix + iy * iy)
    if i_len == 0.0:
        return 0.0, 0.0
    tx, ty = ix / i_len, iy / i_len
    theta = math.atan2(ty, tx) - math.atan2(ey, ex)
    if c.sf_wrap_angle and theta > math.pi:
        theta -= 2.0 * math.pi
    elif c.sf_wrap_angle and theta <= -math.pi:
        theta += 2.0 * math.pi
    b = c.sf_gamma * i_len
    along = math.exp(-d_len / b - (c.sf_n_prime * b * theta) ** 2)
    side = -math.copysign(1.0, theta) * math.exp(-d_len / b - (c.sf_n * b * theta) ** 2)
    if theta == 0.0:
        side = 0.0  # numpy's sign(0) is 0
    return c.sf_social_factor * (along * tx - side * ty), c.sf_social_factor * (
        along * ty + side * tx
    )


@jit_borrowing
def wall_term(px, py, r, walls, points, c):
    """The wall force on an agent of radius ``r`` at ``(px, py)``."""
    x, y, first = points
    reach = c.sf_obstacle_threshold + r
    fx = fy = 0.0
    for w in range(first.shape[0] - 1):
        ax, ay, bx, by = walls[w, 0], walls[w, 1], walls[w, 2], walls[w, 3]
        sx, sy = bx - ax, by - ay
        s_sq = sx * sx + sy * sy
        f = 0.0 if s_sq == 0.0 else min(max(((px - ax) * sx + (py - ay) * sy) / s_sq, 0.0), 1.0)
        if math.hypot(px - ax - f * sx, py - ay - f * sy) - r >= reach + 1e-9:
            continue  # no point of this wall is near enough
        for m in range(first[w], first[w + 1]):
            dx, dy = px - x[m], py - y[m]
            d = math.sqrt(dx * dx + dy * dy)
            gap = d - r
            if gap < reach and d > 0.0:
                weight = math.exp(-gap / c.sf_obstacle_sigma) / d
                fx += weight * dx
                fy += weight * dy
    return c.sf_obstacle_factor * fx, c.sf_obstacle_factor * fy


@jit_borrowing
def react(state, obs, setup, x, y, robot_vx, robot_vy):
    """Every present agent's velocity for the coming period (``new_v``)."""
    a, points = state.agents, state.wall_points
    px, py, vx, vy, new_vx, new_vy = a.px, a.py, a.vx, a.vy, a.new_vx, a.new_vy
    gx, gy, radius, speed, active, n = a.goal_x, a.goal_y, a.radius, a.speed, a.active, a.n
    c = setup.crowd
    dt = setup.sim.dt
    visible, rx, ry, rvx, rvy, _ = robot_agent(setup, x, y, robot_vx, robot_vy)
    for i in range(n):
        if not active[i]:
            new_vx[i] = 0.0
            new_vy[i] = 0.0
            continue
        dx, dy = gx[i] - px[i], gy[i] - py[i]
        dist = math.sqrt(dx * dx + dy * dy)
        if dist > GOAL_THRESHOLD:
            fx = (speed[i] * dx / dist - vx[i]) / c.sf_relaxation_time
            fy = (speed[i] * dy / dist - vy[i]) / c.sf_relaxation_time
        else:
            fx = -vx[i] / c.sf_relaxation_time
            fy = -vy[i] / c.sf_relaxation_time
        for j in range(n):
            if j != i and active[j]:
                sx, sy = social_term(px[i], py[i], vx[i], vy[i], px[j], py[j], vx[j], vy[j], c)
                fx += sx
                fy += sy
        if visible:
            sx, sy = social_term(px[i], py[i], vx[i], vy[i], rx, ry, rvx, rvy, c)
            fx += sx
            fy += sy
        if obs.n_walls > 0:
            wx, wy = wall_term(px[i], py[i], radius[i], obs.walls, points, c)
            fx += wx
            fy += wy
        ux, uy = vx[i] + dt * fx, vy[i] + dt * fy
        u = math.sqrt(ux * ux + uy * uy)
        cap = c.sf_max_speed_multiplier * speed[i]
        if u == 0.0 or dist < STOP_DISTANCE:
            ux = uy = 0.0
        elif u > cap:
            ux, uy = ux * cap / u, uy * cap / u
        new_vx[i] = ux
        new_vy[i] = uy


@jit_borrowing
def advance(state, dt):
    """Agents one period on; an agent is at its goal within the stop distance."""
    crowd_agents.advance_agents(state.agents, dt, STOP_DISTANCE, False)


@jit_borrowing
def max_speed(state, obs):
    """A bound on every agent's speed (m/s): the cap, ``multiplier`` times the fastest
    preferred speed."""
    return crowd_agents.fastest_preferred(state.agents) * state.speed_cap * (1.0 + 1e-12)


__all__ = ["disc_at", "place", "speed_bound"]
