"""What the reactive crowd models (``orca``, ``social_force``) share: agents that walk
to goals, and the crowd-model interface around a model's velocity rule.

Agent ``i`` has a position ``p_i``, the velocity ``v_i`` it moved with during
the last period, a goal ``g_i``, a radius and a preferred speed ``s_i``. Each
period the model's ``react`` chooses every agent's velocity ``v_i'`` from the
state at the sample (positions, last velocities and, when the robot is
visible, the robot's position and velocity); then every agent moves
``p_i += v_i' dt`` (a straight segment, as RVO2 and PySocialForce integrate).
At its goal (within ``arrival`` of it, a model's own distance) an agent stays
(``GOAL_STOP``), walks on to a new goal drawn uniformly in the region
(``GOAL_REDRAW``, from the episode seed) or leaves the scene (``GOAL_LEAVE``);
an agent with an entry time ``> 0`` appears at the first sample at or after it.
Absent agents have radius 0 in the obstacles. Disc ``i`` is agent ``i`` (a group
of its own).

The velocities the controllers are given are the ``v_i`` of the last period
(what a sensor would measure); a model's new velocities are used only to move.
"""

import math
from typing import NamedTuple

import numpy as np

from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.records import (
    G_ENTER,
    G_GOAL_X,
    G_GOAL_Y,
    G_RADIUS,
    G_SPEED,
    G_VX,
    G_VY,
    G_X,
    G_Y,
    GOAL_LEAVE,
    GOAL_REDRAW,
    GOAL_STOP,
    Obstacles,
)
from navexp.kernels.rng import uniform

STREAM_GOAL = 4  # counter-based stream of redrawn goals (kernels.rng)
ENTER_EPS = 1e-9  # s: an entry this close to a sample is on it


class Agents(NamedTuple):
    """The reactive agents of one episode (N agents; agent ``i`` is disc ``i``)."""

    px: np.ndarray  # (N,) m, positions at clock[0]
    py: np.ndarray
    vx: np.ndarray  # (N,) m/s, the velocities of the period that ended at clock[0]
    vy: np.ndarray
    new_vx: np.ndarray  # (N,) m/s, the velocities chosen for the coming period (react)
    new_vy: np.ndarray
    goal_x: np.ndarray  # (N,) m
    goal_y: np.ndarray
    radius: np.ndarray  # (N,) m
    speed: np.ndarray  # (N,) m/s, preferred speeds
    enter: np.ndarray  # (N,) s, entry times (inf: left for good)
    active: np.ndarray  # (N,) bool, present
    goals_drawn: np.ndarray  # (N,) int64, goals redrawn so far (the goal stream's counter)
    n: int  # agents in use
    region: tuple  # (x_min, x_max, y_min, y_max), m: where redrawn goals lie
    clock: np.ndarray  # (1,) s, the time the positions are at
    seed: int  # the episode's kernel seed
    goal_mode: int  # GOAL_STOP | GOAL_REDRAW | GOAL_LEAVE


@jit
def start(crowd, setup, e, seed):
    """Obstacles and agents of episode ``e`` from its agent rows (see module docstring).

    A model's state is a NamedTuple whose ``agents`` field is the :class:`Agents`:
    :func:`place`, :func:`disc_at` and :func:`speed_bound` take the model's state."""
    n = crowd.counts[e, 1]  # C_DISCS: agent i is disc i
    rows = crowd.agents[e]
    size = crowd.agents.shape[1]
    px = rows[:, G_X].copy()
    py = rows[:, G_Y].copy()
    vx = rows[:, G_VX].copy()
    vy = rows[:, G_VY].copy()
    gx = rows[:, G_GOAL_X].copy()
    gy = rows[:, G_GOAL_Y].copy()
    radius = rows[:, G_RADIUS].copy()
    speed = rows[:, G_SPEED].copy()
    enter = rows[:, G_ENTER].copy()
    active = np.zeros(size, dtype=np.bool_)
    for i in range(n):
        active[i] = enter[i] <= ENTER_EPS
    goals_drawn = np.zeros(size, dtype=np.int64)
    new_vx = vx.copy()
    new_vy = vy.copy()
    w = setup.world
    clock = np.zeros(1)  # the time the positions are at
    agents = Agents(
        px,
        py,
        vx,
        vy,
        new_vx,
        new_vy,
        gx,
        gy,
        radius,
        speed,
        enter,
        active,
        goals_drawn,
        n,
        (w.x_min, w.x_max, w.y_min, w.y_max),
        clock,
        seed,
        setup.crowd.goal_mode,
    )
    group = np.arange(size)
    obs = Obstacles(
        np.empty(size),
        np.empty(size),
        np.empty(size),
        np.empty(size),
        np.zeros(size),
        group,
        n,
        np.zeros(1),
        np.zeros(1),
        crowd.walls[e],
        crowd.counts[e, 2],
        crowd.wall_discs[e],
        crowd.counts[e, 3],
    )
    return obs, agents


@jit_borrowing
def place(state, obs, t):
    """The agents at time ``t``: positions, last velocities, radius 0 where absent."""
    a = state.agents
    px, py, vx, vy, radius, active, n, clock = (
        a.px,
        a.py,
        a.vx,
        a.vy,
        a.radius,
        a.active,
        a.n,
        a.clock,
    )
    clock[0] = t
    for i in range(n):
        obs.x[i] = px[i]
        obs.y[i] = py[i]
        obs.vx[i] = vx[i]
        obs.vy[i] = vy[i]
        obs.radius[i] = radius[i] if active[i] else 0.0


@jit
def preferred_velocity(x, y, goal_x, goal_y, speed, dt):
    """The preferred velocity of an agent at ``(x, y)``: towards its goal at its preferred
    speed, slowing to arrive in one period when nearer than ``speed dt``; zero there."""
    dx = goal_x - x
    dy = goal_y - y
    dist = math.sqrt(dx * dx + dy * dy)
    if dist == 0.0:
        return 0.0, 0.0
    if dist < speed * dt:
        return dx / dt, dy / dt
    return speed * dx / dist, speed * dy / dist


@jit_borrowing
def advance_agents(agents, dt, arrival, by_radius):
    """Move every present agent one period with its new velocity, then apply the goal
    rule (within ``arrival`` m of its goal, or its radius when ``by_radius``) and let
    agents whose time has come enter."""
    px, py, vx, vy, new_vx, new_vy = (
        agents.px,
        agents.py,
        agents.vx,
        agents.vy,
        agents.new_vx,
        agents.new_vy,
    )
    gx, gy, radius, enter, active, drawn = (
        agents.goal_x,
        agents.goal_y,
        agents.radius,
        agents.enter,
        agents.active,
        agents.goals_drawn,
    )
    n, region, clock, seed, mode = (
        agents.n,
        agents.region,
        agents.clock,
        agents.seed,
        agents.goal_mode,
    )
    t_next = clock[0] + dt
    for i in range(n):
        if not active[i]:
            active[i] = enter[i] <= t_next + ENTER_EPS
            continue
        vx[i] = new_vx[i]
        vy[i] = new_vy[i]
        px[i] += vx[i] * dt
        py[i] += vy[i] * dt
        reach = radius[i] if by_radius else arrival
        if mode == GOAL_STOP or math.hypot(gx[i] - px[i], gy[i] - py[i]) > reach:
            continue
        if mode == GOAL_REDRAW:
            drawn[i] += 1
            x_min, x_max, y_min, y_max = region
            gx[i] = x_min + (x_max - x_min) * uniform(seed, drawn[i], STREAM_GOAL, 2 * i)
            gy[i] = y_min + (y_max - y_min) * uniform(seed, drawn[i], STREAM_GOAL, 2 * i + 1)
        elif mode == GOAL_LEAVE:
            active[i] = False
            enter[i] = math.inf  # left: never enters again


@jit_borrowing
def disc_at(state, obs, i, t):
    """Agent ``i`` at time ``t`` of the period begun at the last :func:`place`, moving
    with its new velocity: ``(x, y, radius)``, radius 0 where absent."""
    a = state.agents
    px, py, new_vx, new_vy, radius, active, clock = (
        a.px,
        a.py,
        a.new_vx,
        a.new_vy,
        a.radius,
        a.active,
        a.clock,
    )
    tau = t - clock[0]
    return px[i] + new_vx[i] * tau, py[i] + new_vy[i] * tau, radius[i] if active[i] else 0.0


@jit_borrowing
def speed_bound(state, obs, i, t, dt):
    """Agent ``i``'s speed during the period (m/s; constant on the segment)."""
    new_vx, new_vy = state.agents.new_vx, state.agents.new_vy
    return math.sqrt(new_vx[i] * new_vx[i] + new_vy[i] * new_vy[i]) * (1.0 + 1e-12)


@jit_borrowing
def fastest_preferred(agents):
    """The largest preferred speed of the episode's agents (m/s)."""
    speed, n = agents.speed, agents.n
    fastest = 0.0
    for i in range(n):
        fastest = max(fastest, speed[i])
    return fastest


@jit
def robot_agent(setup, x, y, vx, vy):
    """The robot as the crowd sees it: ``(visible, x, y, vx, vy, radius)`` (its velocity
    as the episode loop gives it, ``scenario.robot_velocity_rule``)."""
    return setup.crowd.robot_visible, x, y, vx, vy, setup.robot.radius
