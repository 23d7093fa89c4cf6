"""CrowdNav's ORCA robot policy (its ``crowd_sim/envs/policy/orca.py``): each period the
robot is an ORCA agent among the humans it sees and drives the velocity RVO2 gives it.

The robot sees every present disc with its position, radius and the velocity of its
last period (CrowdNav's observable state). Its neighbours are those nearer than
``neighbor_dist``, at most ``max_neighbors``, nearest first; each gives one ORCA
half-plane of horizon ``time_horizon`` with every radius (the robot's included)
grown by ``radius_buffer + safety_space`` (CrowdNav: 0.01 m + 0); its own velocity
is its last command (zero at the start); its preferred velocity is CrowdNav's
(``goal - position``, scaled to unit length beyond 1 m) or navexp's one-period rule;
the new velocity is RVO2's linear program within ``|v| <= robot.speed`` (its
``v_pref``). It takes half the avoidance (ORCA's reciprocity), whether or not the
humans see it. A holonomic-robot controller: the action is ``(vx, vy)``.
Hooks: the controller contract, :data:`navexp.contracts.CONTROLLER`.
"""

from typing import NamedTuple

import numpy as np

from navexp.config.scenarios import ORCA_GOAL_APPROACHES
from navexp.kernels.crowds.agents import preferred_velocity
from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.orca_geometry import (
    LINE_COLUMNS,
    crowdnav_preferred_velocity,
    linear_program2,
    linear_program3,
    neighbours,
    orca_line,
)
from navexp.kernels.records import record

APPROACH_CROWDNAV = ORCA_GOAL_APPROACHES.index("crowdnav")

PARAMS = np.dtype(
    [
        ("d_safe", np.float64),  # m
        ("neighbor_dist", np.float64),  # m
        ("max_neighbors", np.int64),
        ("time_horizon", np.float64),  # s
        ("pad", np.float64),  # m, radius_buffer + safety_space
        ("goal_approach", np.int64),  # index in ORCA_GOAL_APPROACHES
    ],
    align=True,
)
"""The ORCA robot's parameter record (:func:`navexp.kernels.records.record`)."""


class Workspace(NamedTuple):
    """One episode's scratch arrays (D discs and the robot in row D; M = max_neighbors + 1)."""

    px: np.ndarray  # (D + 1,) m, the discs' positions as seen, then the robot's
    py: np.ndarray
    vx: np.ndarray  # (D + 1,) m/s, their velocities of the last period
    vy: np.ndarray
    radius: np.ndarray  # (D + 1,) m
    active: np.ndarray  # (D + 1,) bool, present
    dist: np.ndarray  # (M,) squared distances of the neighbours found
    index: np.ndarray  # (M,) int64, their rows
    lines: np.ndarray  # (M, LINE_COLUMNS) the ORCA half-planes
    proj: np.ndarray  # (M, LINE_COLUMNS) linear_program3's projected lines
    velocity: np.ndarray  # (2,) m/s, the robot's last command
    count: np.ndarray  # (1,) int64, the discs in use


def params(run) -> np.ndarray:
    """The kernel's record of a validated run (enums as their codes)."""
    c = run.controller
    return record(
        PARAMS,
        d_safe=c.d_safe,
        neighbor_dist=c.neighbor_dist,
        max_neighbors=c.max_neighbors,
        time_horizon=c.time_horizon,
        pad=c.radius_buffer + c.safety_space,
        goal_approach=ORCA_GOAL_APPROACHES.index(c.goal_approach),
    )


@jit
def workspace(p, setup, beams, obs):
    """Scratch of one episode (:class:`Workspace`); the robot starts at rest."""
    size = obs.x.shape[0] + 1
    rows = max(p.max_neighbors, 0) + 1
    return Workspace(
        np.zeros(size),
        np.zeros(size),
        np.zeros(size),
        np.zeros(size),
        np.zeros(size),
        np.zeros(size, dtype=np.bool_),
        np.empty(rows),
        np.empty(rows, dtype=np.int64),
        np.empty((rows, LINE_COLUMNS)),
        np.empty((rows, LINE_COLUMNS)),
        np.zeros(2),
        np.zeros(1, dtype=np.int64),
    )


@jit_borrowing
def observe(p, setup, x, y, theta, obs, seed, step, ws):
    """What the robot sees: every disc's position, velocity and radius (absent: inactive)."""
    n = obs.count
    for i in range(n):
        ws.px[i] = obs.x[i]
        ws.py[i] = obs.y[i]
        ws.vx[i] = obs.vx[i]
        ws.vy[i] = obs.vy[i]
        ws.radius[i] = obs.radius[i]
        ws.active[i] = obs.radius[i] > 0.0
    ws.count[0] = n


@jit_borrowing
def decide(p, setup, x, y, theta, target_x, target_y, seed, step, ws):
    """The velocity ``(vx, vy)`` (m/s) ORCA gives the robot for the coming period.

    Arguments and return: the ``decide`` hook of :data:`navexp.contracts.CONTROLLER`;
    ``ws`` is this module's :class:`Workspace`.
    """
    n = ws.count[0]
    px, py, vx, vy, radius, lines = ws.px, ws.py, ws.vx, ws.vy, ws.radius, ws.lines
    px[n] = x
    py[n] = y
    range_sq = p.neighbor_dist * p.neighbor_dist
    count = neighbours(
        px, py, ws.active, n, n, 0.0, 0.0, False, range_sq, p.max_neighbors, ws.dist, ws.index
    )
    own_vx, own_vy = ws.velocity[0], ws.velocity[1]
    own_r = setup.robot.radius + p.pad
    inv_horizon = 1.0 / p.time_horizon
    dt = setup.sim.dt
    for m in range(count):
        j = ws.index[m]
        orca_line(
            x,
            y,
            own_vx,
            own_vy,
            own_r,
            px[j],
            py[j],
            vx[j],
            vy[j],
            radius[j] + p.pad,
            inv_horizon,
            dt,
            lines,
            m,
        )
    speed = setup.robot.speed
    if p.goal_approach == APPROACH_CROWDNAV:
        pref_x, pref_y = crowdnav_preferred_velocity(x, y, target_x, target_y)
    else:
        pref_x, pref_y = preferred_velocity(x, y, target_x, target_y, speed, dt)
    fail, res_x, res_y = linear_program2(lines, count, speed, pref_x, pref_y, False)
    if fail < count:
        res_x, res_y = linear_program3(lines, count, fail, speed, res_x, res_y, ws.proj)
    ws.velocity[0] = res_x
    ws.velocity[1] = res_y
    return res_x, res_y
