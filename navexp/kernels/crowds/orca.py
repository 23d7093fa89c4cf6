"""Crowd model ``orca``: Optimal Reciprocal Collision Avoidance (van den Berg, Guy, Lin &
Manocha, "Reciprocal n-body collision avoidance", ISRR 2011), as the RVO2 library
computes it (``Agent::computeNeighbors``, ``Agent::computeNewVelocity``).

Each period, for each present agent ``i``: its neighbours are the other present
agents (and the robot, when visible) nearer than ``orca_neighbor_dist``, at
most ``orca_max_neighbors``, nearest first; each neighbour ``j`` gives one ORCA
half-plane of velocities, from the velocity obstacle of horizon
``orca_time_horizon`` (or of one period when the two already overlap), taking
half of the avoidance (``line.point = v_i + u / 2``); the new velocity is the one
nearest the preferred velocity within ``|v| <= s_i`` that satisfies every half-plane
(RVO2's 2-D linear program), or, when none does, the one that least violates
the most violated (the 3-D program). Radii include ``orca_safety_space``. The
robot, when visible, is a neighbour with its true position and velocity; as in
CrowdNav, agents share the avoidance with it (it does not reciprocate).
Static obstacles (RVO2's polygons) are not modelled: this model refuses walls.

RVO2 computes in single precision; this kernel in double.
"""

from typing import NamedTuple

import numpy as np

from navexp.config.scenarios import ORCA_GOAL_APPROACHES
from navexp.kernels.crowds import agents as crowd_agents
from navexp.kernels.crowds.agents import disc_at, place, robot_agent, speed_bound
from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.orca_geometry import (
    LINE_COLUMNS,
    crowdnav_preferred_velocity,
    linear_program2,
    linear_program3,
    neighbours,
    orca_line,
)

APPROACH_CROWDNAV = ORCA_GOAL_APPROACHES.index("crowdnav")


SEPARATION_TRACKED = True  # crowd_min_separation, crowd_collisions: how well they avoid


class OrcaState(NamedTuple):
    """An ORCA crowd's state: its agents and the buffers of one agent's update
    (M = orca_max_neighbors + 1 rows)."""

    agents: crowd_agents.Agents
    dist: np.ndarray  # (M,) squared distances of the neighbours found
    index: np.ndarray  # (M,) int64, their indices (n, the agent count: the robot)
    lines: np.ndarray  # (M, LINE_COLUMNS) the ORCA half-planes
    proj: np.ndarray  # (M, LINE_COLUMNS) linear_program3's projected lines


@jit
def start(crowd, setup, e, seed):
    """The agents' obstacles and state (:func:`navexp.kernels.crowds.agents.start`) plus the
    buffers of the neighbour search and the linear programs."""
    obs, agents = crowd_agents.start(crowd, setup, e, seed)
    size = max(setup.crowd.orca_max_neighbors, 0) + 1
    return obs, OrcaState(
        agents,
        np.empty(size),
        np.empty(size, dtype=np.int64),
        np.empty((size, LINE_COLUMNS)),
        np.empty((size, LINE_COLUMNS)),
    )


@jit_borrowing
def react(state, obs, setup, x, y, robot_vx, robot_vy):
    """Every present agent's ORCA velocity for the coming period (``new_v``)."""
    a = state.agents
    dist, index, lines, proj = state.dist, state.index, state.lines, state.proj
    px, py, vx, vy, new_vx, new_vy = a.px, a.py, a.vx, a.vy, a.new_vx, a.new_vy
    gx, gy, radius, speed, active, n = a.goal_x, a.goal_y, a.radius, a.speed, a.active, a.n
    c = setup.crowd
    dt = setup.sim.dt
    visible, rx, ry, rvx, rvy, rr = robot_agent(setup, x, y, robot_vx, robot_vy)
    inv_horizon = 1.0 / c.orca_time_horizon
    pad = c.orca_safety_space + c.orca_radius_buffer  # CrowdNav: radius + 0.01 + safety
    range_sq = c.orca_neighbor_dist * c.orca_neighbor_dist
    for i in range(n):
        if not active[i]:
            new_vx[i] = 0.0
            new_vy[i] = 0.0
            continue
        count = neighbours(
            px, py, active, n, i, rx, ry, visible, range_sq, c.orca_max_neighbors, dist, index
        )
        for m in range(count):
            j = index[m]
            if j < n:
                ox, oy, ovx, ovy, o_r = px[j], py[j], vx[j], vy[j], radius[j]
            else:  # the robot
                ox, oy, ovx, ovy, o_r = rx, ry, rvx, rvy, rr
            orca_line(
                px[i],
                py[i],
                vx[i],
                vy[i],
                radius[i] + pad,
                ox,
                oy,
                ovx,
                ovy,
                o_r + pad,
                inv_horizon,
                dt,
                lines,
                m,
            )
        if c.orca_goal_approach == APPROACH_CROWDNAV:
            pref_x, pref_y = crowdnav_preferred_velocity(px[i], py[i], gx[i], gy[i])
        else:
            pref_x, pref_y = crowd_agents.preferred_velocity(
                px[i], py[i], gx[i], gy[i], speed[i], dt
            )
        fail, res_x, res_y = linear_program2(lines, count, speed[i], pref_x, pref_y, False)
        if fail < count:
            res_x, res_y = linear_program3(lines, count, fail, speed[i], res_x, res_y, proj)
        new_vx[i] = res_x
        new_vy[i] = res_y


@jit_borrowing
def advance(state, dt):
    """Agents one period on; an agent is at its goal within its radius (CrowdNav)."""
    crowd_agents.advance_agents(state.agents, dt, 0.0, True)


@jit_borrowing
def max_speed(state, obs):
    """A bound on every agent's speed (m/s): ORCA keeps ``|v| <= s_i``."""
    return crowd_agents.fastest_preferred(state.agents) * (1.0 + 1e-12)


__all__ = ["crowdnav_preferred_velocity", "disc_at", "place", "speed_bound"]
