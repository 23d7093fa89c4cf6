"""The velocity-obstacle baseline (Fiorini & Shiller, IJRR 17(7), 1998).

Unlike the integrated controller it is given each obstacle as a disc with known
centre ``c_i``, radius ``r_i`` and velocity ``v_i``. The candidates are the
``M`` turn rates ``u_j = -U_max + 2 U_max j / (M - 1)``, each giving the heading
``psi_j = theta + u_j dt`` and velocity ``w_j = V (cos psi_j, sin psi_j)``. With
``p = c_i - x`` and relative velocity ``w = w_j - v_i``, candidate ``j`` collides
with disc ``i`` at the first ``t`` in ``[0, tau]`` with ``|p - w t| < r_i + d_safe``:

    t = (p.w - sqrt((p.w)^2 - |w|^2 (|p|^2 - (r_i + d_safe)^2))) / |w|^2.

Inside the inflated disc a candidate collides at ``t = 0`` only if it closes the
distance (``p.w > 0``). The controller takes the free candidate whose heading
is nearest the target direction; if none is free, the one that collides latest
(ties: nearer the target direction). Groups are given as their minimal enclosing
circle moving with the group (or as their member discs), walls as discs of
``wall_disc_radius`` along them (:func:`observe`). Hooks: the controller
contract, :data:`navexp.contracts.CONTROLLER`.
"""

import math
from typing import NamedTuple

import numpy as np

from navexp.config.vo import SHAPES as SHAPE_NAMES
from navexp.kernels.controllers.given_discs import group_discs, present_discs, single_discs
from navexp.kernels.controllers.vo_geometry import (
    beyond_every_candidate,
    candidate_spread,
    time_to_collision,
)
from navexp.kernels.geometry import wrap_angle
from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.records import record
from navexp.kernels.rng import STREAM_VELOCITY_NOISE, normal

SHAPES = {name: code for code, name in enumerate(SHAPE_NAMES)}
SHAPE_ENCLOSING = SHAPES["enclosing"]
SHAPE_MEMBERS = SHAPES["members"]
NEAR_FRACTION = 0.2  # reachable: discs that could reach the robot this early in the horizon first
WORK_COLUMNS = 6  # Workspace.work: x, y, vx, vy, r + d_safe (relative), how near


PARAMS = np.dtype(
    [
        ("d_safe", np.float64),  # m, added to each obstacle radius
        ("horizon", np.float64),  # tau, s
        ("candidates", np.int64),  # M
        ("shape", np.int64),  # SHAPE_ENCLOSING | SHAPE_MEMBERS
        ("velocity_noise_std", np.float64),  # m/s, Gaussian noise on the given velocities
        ("wall_disc_radius", np.float64),  # m
    ],
    align=True,
)
"""The VO baseline's parameter record (:func:`navexp.kernels.records.record`)."""


class Workspace(NamedTuple):
    """One episode's scratch arrays (D discs and wall discs, M candidates)."""

    discs: np.ndarray  # (5, D) the discs observe gives, by column: x, y, vx, vy, r (m, m/s)
    work: np.ndarray  # (D, WORK_COLUMNS) those within reach: relative x, y, vx, vy, r + d_safe
    cand_d: np.ndarray  # (M,) candidates' angular distances to the target direction, rad
    cand_done: np.ndarray  # (M,) bool, candidates taken (:func:`nearest_first`)
    cand_order: np.ndarray  # (M,) int64, candidates in the order they are tried
    count: np.ndarray  # (1,) int64, the number of discs in use
    cand_v: np.ndarray  # (M, 2) candidates' velocities (m/s), as each is tried
    cand_at: np.ndarray  # (M,) rad, the heading each one's cand_v is of (NaN: none yet)
    cand_hit: np.ndarray  # (M,) int64, the first disc of work each tried candidate collides with
    cand_t: np.ndarray  # (M,) s, its time to collision with that disc
    single: np.ndarray  # (1,) bool, every group of the episode is one disc (:func:`single_discs`)
    spread: np.ndarray  # (1,) m, rho * horizon (:func:`candidate_spread`), for :func:`reachable`
    noisy: np.ndarray  # (2, D) m/s, the discs' velocities with noise (:func:`reachable`)
    keep: np.ndarray  # (D,) bool, the discs some candidate may reach (:func:`reachable`)
    cand_u: np.ndarray  # (M,) rad/s, the candidates' turn rates (:func:`candidate_turns`)
    cand_turn: np.ndarray  # (M,) rad, each one's turn in a period, u dt


def params(run) -> np.ndarray:
    """The kernel's record of a validated run (enums as their codes)."""
    c = run.controller
    return record(
        PARAMS,
        d_safe=c.d_safe,
        horizon=c.horizon,
        candidates=c.candidates,
        shape=SHAPES[c.shape],
        velocity_noise_std=c.velocity_noise_std,
        wall_disc_radius=c.wall_disc_radius,
    )


@jit_borrowing
def observe(p, setup, x, y, theta, obs, seed, step, ws):
    """What the VO baseline is given: the obstacles as discs (columns ``x, y, vx, vy, r``
    of ``ws.discs``), their number in ``ws.count[0]``.

    Discs of one group are consecutive and share ``obs.group[i]``; with
    ``shape == SHAPE_MEMBERS`` each disc is kept, else each group becomes its
    enclosing circle moving with the group's velocity. Walls come as discs of
    ``wall_disc_radius``. When every group is one disc (``ws.single``) the present
    discs are copied as they are (:func:`present_discs`): what the walk over groups
    (:func:`group_discs`) gives then, at a fraction of its cost.
    """
    out = ws.discs
    members = p.shape == SHAPE_MEMBERS
    n = present_discs(obs, out) if ws.single[0] else group_discs(members, obs, out)
    for w in range(obs.n_wall_discs):
        out[0, n] = obs.wall_discs[w, 0]
        out[1, n] = obs.wall_discs[w, 1]
        out[2, n] = 0.0
        out[3, n] = 0.0
        out[4, n] = p.wall_disc_radius
        n += 1
    ws.count[0] = n


@jit
def _candidate_rate(j, m, u_max):
    """Turn rate of candidate ``j`` of ``m``, evenly spaced in [-U_max, U_max] (rad/s)."""
    return -u_max + 2.0 * u_max * j / (m - 1)


@jit_borrowing
def candidate_turns(m, u_max, dt, rates, turns):
    """The ``m`` candidates' turn rates (rad/s) into ``rates`` and their turns in a period,
    ``u dt`` (rad), into ``turns``: once per episode, the same values each step."""
    for j in range(m):
        rates[j] = _candidate_rate(j, m, u_max)
        turns[j] = rates[j] * dt


@jit_borrowing
def reachable(p, setup, x, y, theta, seed, step, ws):
    """The observed discs that some candidate could come within reach of inside the
    horizon, relative to the robot and with their (noisy) velocities, into ``ws``'s
    ``work`` (``x, y, vx, vy, r + d_safe``, and how far beyond ``NEAR_FRACTION`` of the
    horizon's reach it is); their number.

    A disc is culled when every candidate's path surely misses it
    (:func:`~navexp.kernels.controllers.vo_geometry.beyond_every_candidate`): every
    candidate's time to collision with it would be ``inf``, so no choice changes.

    The discs that could come within reach in the first ``NEAR_FRACTION`` of the horizon
    at the closing speed ``V + |v_i|`` come first: a candidate that collides is most often
    told so by one of them, which ends :func:`decide`'s look at it. That changes no time
    to collision or choice.
    """
    discs, work, count, keep = ws.discs, ws.work, ws.count[0], ws.keep
    speed = setup.robot.speed
    horizon = p.horizon
    noise = p.velocity_noise_std
    spread = ws.spread[0]
    heading_x = speed * math.cos(theta)
    heading_y = speed * math.sin(theta)
    vx, vy = discs[2], discs[3]
    if noise > 0.0:
        vx, vy = ws.noisy[0], ws.noisy[1]
        for i in range(count):
            vx[i] = discs[2, i] + noise * normal(seed, step, STREAM_VELOCITY_NOISE, 2 * i)
            vy[i] = discs[3, i] + noise * normal(seed, step, STREAM_VELOCITY_NOISE, 2 * i + 1)
    for i in range(count):  # no branch: the compiler tests four discs at once
        px = discs[0, i] - x
        py = discs[1, i] - y
        reach = discs[4, i] + p.d_safe
        cx = heading_x - vx[i]  # the middle candidate's velocity relative to the disc
        cy = heading_y - vy[i]
        keep[i] = not beyond_every_candidate(px, py, cx, cy, reach + spread, horizon)
    n = 0
    for i in range(count):
        if not keep[i]:
            continue  # no candidate's path comes within reach inside the horizon
        px = discs[0, i] - x
        py = discs[1, i] - y
        reach = discs[4, i] + p.d_safe
        closing = (speed + math.sqrt(vx[i] * vx[i] + vy[i] * vy[i])) * horizon
        gap = math.sqrt(px * px + py * py) - reach
        work[n, 0] = px
        work[n, 1] = py
        work[n, 2] = vx[i]
        work[n, 3] = vy[i]
        work[n, 4] = reach
        work[n, 5] = gap - NEAR_FRACTION * closing  # <= 0: near
        n += 1
    front = 0
    for i in range(n):
        if work[i, 5] <= 0.0:
            for c in range(WORK_COLUMNS):
                work[i, c], work[front, c] = work[front, c], work[i, c]
            front += 1
    return n


@jit_borrowing
def first_collision(work, n, vx, vy, horizon):
    """The first time (s) the robot moving at ``(vx, vy)`` collides with one of the ``n``
    reachable discs of ``work`` within the horizon; inf if none."""
    t_min = math.inf
    for i in range(n):
        t_min = min(
            t_min,
            time_to_collision(
                work[i, 0], work[i, 1], vx - work[i, 2], vy - work[i, 3], work[i, 4], horizon
            ),
        )
    return t_min


@jit_borrowing
def candidate_times(p, setup, x, y, theta, seed, step, ws, out):
    """Every candidate's first time to collision within the horizon into ``out`` (s, inf
    when free): what :func:`decide` weighs, for replays (after :func:`observe`)."""
    work = ws.work
    n = reachable(p, setup, x, y, theta, seed, step, ws)
    for j in range(p.candidates):
        vx = setup.robot.speed * math.cos(theta + ws.cand_turn[j])
        vy = setup.robot.speed * math.sin(theta + ws.cand_turn[j])
        out[j] = first_collision(work, n, vx, vy, p.horizon)


@jit_borrowing
def nearest_first(d, done, order):
    """The indices of ``d`` from its least value up, equal values in index order, into
    ``order``: the order in which taking, again and again, the first least value not yet
    taken visits them (``done``: scratch flags).

    The candidates' headings are evenly spaced, so their distances to the target
    direction mostly fall strictly to one least value and rise strictly after it. The
    order is then a merge of the two sides outwards (on equal values the left one, of
    the lower index), in O(M). Otherwise (a target behind, equal or NaN distances) it is
    that taking itself, in O(M^2).
    """
    m = d.shape[0]
    low = 0
    for k in range(1, m):
        if d[k] < d[low]:
            low = k
    v_shaped = True
    for k in range(1, m):
        if not (d[k] < d[k - 1] if k <= low else d[k] > d[k - 1]):
            v_shaped = False
            break
    if v_shaped:
        order[0] = low
        left, right = low - 1, low + 1
        for q in range(1, m):
            if right == m or (left >= 0 and d[left] <= d[right]):
                order[q] = left
                left -= 1
            else:
                order[q] = right
                right += 1
        return
    done[:] = False
    for q in range(m):
        j = -1
        for k in range(m):
            if not done[k] and (j < 0 or d[k] < d[j]):
                j = k
        done[j] = True
        order[q] = j


@jit_borrowing
def decide(p, setup, x, y, theta, target_x, target_y, seed, step, ws):
    """Turn rate u (rad/s) chosen by the velocity-obstacle baseline.

    Candidates are tried from the one nearest the target direction outwards; the
    first that collides with nothing within the horizon is taken (ties: lower
    ``u``). Only if all collide is the one colliding latest taken (ties: nearer the
    target direction; :func:`latest_collision`).

    A candidate's velocity is computed once for each heading (``ws.cand_at``): after a
    straight period the last period's velocities serve again (the same numbers).

    Arguments and return: the ``decide`` hook of :data:`navexp.contracts.CONTROLLER`;
    ``ws`` is this module's :class:`Workspace`.
    """
    work, cand_d, cand_v = ws.work, ws.cand_d, ws.cand_v
    cand_hit, cand_t, rates, turns = ws.cand_hit, ws.cand_t, ws.cand_u, ws.cand_turn
    speed = setup.robot.speed
    horizon = p.horizon
    m = p.candidates
    n = reachable(p, setup, x, y, theta, seed, step, ws)
    target = math.atan2(target_y - y, target_x - x)
    for j in range(m):
        cand_d[j] = abs(wrap_angle(theta + turns[j] - target))
    nearest_first(cand_d, ws.cand_done, ws.cand_order)
    for q in range(m):
        j = ws.cand_order[q]
        if ws.cand_at[j] != theta:  # not kept from an earlier period at this heading
            # both before either is stored, so that LLVM makes them one sincos call
            vx = speed * math.cos(theta + turns[j])
            vy = speed * math.sin(theta + turns[j])
            cand_v[j, 0] = vx
            cand_v[j, 1] = vy
            ws.cand_at[j] = theta
        else:
            vx = cand_v[j, 0]
            vy = cand_v[j, 1]
        hit = n
        for i in range(n):
            w = time_to_collision(
                work[i, 0], work[i, 1], vx - work[i, 2], vy - work[i, 3], work[i, 4], horizon
            )
            if w < math.inf:
                hit = i
                cand_t[j] = w
                break
        if hit == n:
            return rates[j]  # free
        cand_hit[j] = hit
    return rates[latest_collision(work, n, horizon, cand_d, cand_v, cand_hit, cand_t)]


@jit_borrowing
def latest_collision(work, n, horizon, cand_d, cand_v, cand_hit, cand_t):
    """The candidate whose first collision within the horizon comes latest (ties: nearer
    the target direction, then the lower ``u``), when every candidate collides: after
    :func:`decide`'s first pass, which left each candidate's velocity, first colliding
    disc and its time in ``cand_v``, ``cand_hit`` and ``cand_t`` (``ws``'s arrays; passed
    apart, as a call with the workspace costs more than this one).

    What comparing every candidate's :func:`first_collision` gives, with less of it
    computed. The discs before a candidate's first colliding one are free of it, so its
    first collision comes no later than its ``cand_t``. The candidate of the latest
    ``cand_t`` is computed in full first: its time, ``bound``, is no later than the
    latest. A candidate whose minimum so far falls below ``bound`` or below the best so
    far cannot be chosen and is not computed further; nor is one whose minimum is 0,
    the earliest a time can be.
    """
    m = cand_d.shape[0]
    top = 0
    for j in range(1, m):
        if cand_t[j] > cand_t[top]:
            top = j
    bound = -1.0  # below every time: the first candidate below is computed in full
    best = 0
    best_t = -1.0
    for q in range(m + 1):  # top (for the bound), then every candidate in order
        j = top if q == 0 else q - 1
        below = max(bound, best_t)
        t_min = cand_t[j]
        for i in range(cand_hit[j] + 1, n):
            if t_min < below or t_min == 0.0:
                break
            t_min = min(
                t_min,
                time_to_collision(
                    work[i, 0],
                    work[i, 1],
                    cand_v[j, 0] - work[i, 2],
                    cand_v[j, 1] - work[i, 3],
                    work[i, 4],
                    horizon,
                ),
            )
        if q == 0:
            bound = t_min
        elif t_min >= below and (t_min > best_t or (t_min == best_t and cand_d[j] < cand_d[best])):
            best, best_t = j, t_min
    return best


@jit
def workspace(p, setup, beams, obs):
    """Scratch of one episode (:class:`Workspace`)."""
    discs = np.empty((5, obs.x.shape[0] + obs.wall_discs.shape[0]))
    cand_d = np.empty(max(p.candidates, 1))
    done = np.empty(cand_d.shape[0], dtype=np.bool_)
    order = np.empty(cand_d.shape[0], dtype=np.int64)
    velocities = np.empty((cand_d.shape[0], 2))
    count = np.zeros(1, dtype=np.int64)
    hit = np.empty(cand_d.shape[0], dtype=np.int64)
    work = np.empty((discs.shape[1], WORK_COLUMNS))
    single = np.full(1, single_discs(obs))
    rates = np.empty(cand_d.shape[0])
    turns = np.empty(cand_d.shape[0])
    candidate_turns(p.candidates, setup.robot.max_turn_rate, setup.sim.dt, rates, turns)
    rho = candidate_spread(setup.robot.speed, setup.robot.max_turn_rate, setup.sim.dt)
    spread = np.full(1, rho * p.horizon)
    return Workspace(
        discs,
        work,
        cand_d,
        done,
        order,
        count,
        velocities,
        np.full(cand_d.shape[0], np.nan),
        hit,
        np.empty_like(cand_d),
        single,
        spread,
        np.empty((2, discs.shape[1])),
        np.empty(discs.shape[1], dtype=np.bool_),
        rates,
        turns,
    )
