"""Crowd model ``linear``: anchors on straight lines reflecting off the region, member
discs jittering around them (the ``crowd`` and ``groups`` scenarios).

Anchor ``a`` moves as ``p_a(t + dt) = p_a(t) + v_a dt``, mirrored into
``[x_min, x_max] x [y_min, y_max]`` at the edges (the velocity component normal to
the edge flips). Member disc ``i`` of anchor ``a`` sits at

    c_i(t) = p_a(t) + o_i + A_i (cos(w_i t + phi_i), sin(w_i t + phi_i))

with velocity ``v_a + A_i w_i (-sin(w_i t + phi_i), cos(w_i t + phi_i))``. A plain
crowd disc is a group of one member with no offset and no jitter; a group of
several is one non-convex obstacle whose shape changes smoothly over time.

The hooks (``start``, ``place``, ``react``, ``advance``, ``disc_at``, ``speed_bound``,
``max_speed``) are those of the crowd-model contract, :data:`navexp.contracts.CROWD_MODEL`;
the state is a :class:`LinearState`.
"""

import math
from typing import NamedTuple

import numpy as np

from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.records import (
    A_VX,
    A_VY,
    A_X,
    A_Y,
    C_ANCHORS,
    D_AMP,
    D_FREQ,
    D_OFF_X,
    D_OFF_Y,
    D_PHASE,
    D_RADIUS,
    obstacles_for,
)

SEPARATION_TRACKED = False  # members pass through each other by construction: no
# crowd_min_separation / crowd_collisions (tracking them cost 15-27% of the speed)


@jit
def reflect(p, v, lo, hi):
    """Reflect position ``p`` and velocity ``v`` into ``[lo, hi]`` (mirror at the edges)."""
    if hi <= lo:
        return p, v
    for _ in range(64):  # bounded: one or two reflections per step in practice
        if p < lo:
            p = 2.0 * lo - p
            v = -v
        elif p > hi:
            p = 2.0 * hi - p
            v = -v
        else:
            break
    return p, v


class LinearState(NamedTuple):
    """A linear crowd's state: its anchors (A of them) and member discs."""

    ax: np.ndarray  # (A,) m, anchor positions at clock[0]
    ay: np.ndarray
    avx: np.ndarray  # (A,) m/s, anchor velocities (reflected at the edges)
    avy: np.ndarray
    discs: np.ndarray  # (D, N_DISC) the member discs (offset, jitter, radius)
    n_anchors: int
    region: tuple  # (x_min, x_max, y_min, y_max), m: the anchors reflect off its edges
    clock: np.ndarray  # (1,) s, the time the anchors are at (set by place)


@jit
def start(crowd, setup, e, seed):
    """Obstacles and state of episode ``e``: copies of the anchors, the disc array, the
    anchor count and the region."""
    ax = crowd.anchors[e, :, A_X].copy()
    ay = crowd.anchors[e, :, A_Y].copy()
    avx = crowd.anchors[e, :, A_VX].copy()
    avy = crowd.anchors[e, :, A_VY].copy()
    world = setup.world
    region = (world.x_min, world.x_max, world.y_min, world.y_max)
    clock = np.zeros(1)  # the time the anchors are at (set by place)
    state = LinearState(ax, ay, avx, avy, crowd.discs[e], crowd.counts[e, C_ANCHORS], region, clock)
    return obstacles_for(crowd, e, avx, avy), state


@jit_borrowing
def place(state, obs, t):
    """Positions, velocities and radii of the member discs at time ``t`` (s) into ``obs``."""
    ax, ay, avx, avy, discs = state.ax, state.ay, state.avx, state.avy, state.discs
    state.clock[0] = t
    for i in range(obs.count):
        a = obs.group[i]
        amp = discs[i, D_AMP]
        obs.radius[i] = discs[i, D_RADIUS]
        if amp == 0.0:  # a rigid disc (the plain crowd): no jitter to evaluate
            obs.x[i] = ax[a] + discs[i, D_OFF_X]
            obs.y[i] = ay[a] + discs[i, D_OFF_Y]
            obs.vx[i] = avx[a]
            obs.vy[i] = avy[a]
            continue
        freq = discs[i, D_FREQ]
        arg = freq * t + discs[i, D_PHASE]
        c = math.cos(arg)
        s = math.sin(arg)
        obs.x[i] = ax[a] + discs[i, D_OFF_X] + amp * c
        obs.y[i] = ay[a] + discs[i, D_OFF_Y] + amp * s
        obs.vx[i] = avx[a] - amp * freq * s
        obs.vy[i] = avy[a] + amp * freq * c


@jit_borrowing
def react(state, obs, setup, x, y, robot_vx, robot_vy):
    """Nothing to choose: this crowd does not react to the robot or to each other."""


@jit_borrowing
def advance(state, dt):
    """Anchors one period on, along straight lines, reflecting off the region edges:
    every anchor moves on (a loop the compiler vectorises), then those now outside the
    region are reflected (what :func:`reflect` does to those inside is nothing)."""
    ax, ay, avx, avy, n = state.ax, state.ay, state.avx, state.avy, state.n_anchors
    x_min, x_max, y_min, y_max = state.region
    for i in range(n):
        ax[i] += avx[i] * dt
        ay[i] += avy[i] * dt
    for i in range(n):
        if not x_min <= ax[i] <= x_max:
            ax[i], avx[i] = reflect(ax[i], avx[i], x_min, x_max)
        if not y_min <= ay[i] <= y_max:
            ay[i], avy[i] = reflect(ay[i], avy[i], y_min, y_max)


@jit_borrowing
def disc_at(state, obs, i, t):
    """Disc ``i`` at time ``t`` of the period that began at the last :func:`place`
    (its anchor moved on as :func:`advance` would): ``(x, y, radius)``."""
    ax, ay, avx, avy, discs = state.ax, state.ay, state.avx, state.avy, state.discs
    x_min, x_max, y_min, y_max = state.region
    a = obs.group[i]
    tau = t - state.clock[0]
    x = reflect(ax[a] + avx[a] * tau, avx[a], x_min, x_max)[0] + discs[i, D_OFF_X]
    y = reflect(ay[a] + avy[a] * tau, avy[a], y_min, y_max)[0] + discs[i, D_OFF_Y]
    amp = discs[i, D_AMP]
    if amp != 0.0:
        arg = discs[i, D_FREQ] * t + discs[i, D_PHASE]
        x += amp * math.cos(arg)
        y += amp * math.sin(arg)
    return x, y, discs[i, D_RADIUS]


@jit_borrowing
def speed_bound(state, obs, i, t, dt):
    """The largest speed of disc ``i`` during ``[t, t + dt]``: its anchor's speed plus
    its jitter's (m/s)."""
    avx, avy, discs = state.avx, state.avy, state.discs
    a = obs.group[i]
    return math.sqrt(avx[a] * avx[a] + avy[a] * avy[a]) + abs(discs[i, D_AMP] * discs[i, D_FREQ])


@jit_borrowing
def max_speed(state, obs):
    """A bound on every disc's speed for the whole episode (m/s): anchor speeds do not
    change (reflections flip components), jitter adds ``amplitude * frequency``."""
    avx, avy, discs, n = state.avx, state.avy, state.discs, state.n_anchors
    fastest = 0.0
    for a in range(n):
        fastest = max(fastest, math.sqrt(avx[a] * avx[a] + avy[a] * avy[a]))
    jitter = 0.0
    for i in range(obs.count):
        jitter = max(jitter, abs(discs[i, D_AMP] * discs[i, D_FREQ]))
    return fastest + jitter
