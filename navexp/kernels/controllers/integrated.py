"""The integrated-representation controller (Savkin & Wang 2014), from the current scan only.

Let the scan return points ``q_k = rho_k (cos a_k, sin a_k)`` in the robot frame
(beams with ``rho_k < R_s``). A heading ``psi`` is *blocked* when the straight
look-ahead segment ``{s (cos psi, sin psi) : 0 <= s <= C}`` passes within
``d_safe`` of some ``q_k``, or some ``q_k`` with ``rho_k <= d_safe`` lies less than
90 degrees off ``psi``. Return point ``k`` blocks the interval ``|psi - a_k| <
h(rho_k)`` with

    h(rho) = pi / 2                                   rho <= d_safe
           = asin(d_safe / rho)                       rho^2 <= C^2 + d_safe^2
           = acos((rho^2 + C^2 - d_safe^2) / (2 rho C))  rho < C + d_safe
           = 0                                        otherwise,

and the blocked set is the union of these intervals over the heading grid (one
heading per beam, marked run by run). The controller:

1. heads for the target when its direction is inside the field of view and free
   for a segment of length ``min(C, distance to target)``;
2. else for a free grid heading chosen by ``heading_rule``
   (:mod:`navexp.kernels.controllers.heading_rules`; default ``reachable``: the nearest to the
   target among those the turn reaches without crossing a blocked heading);
3. else falls back (``longest_range``: the longest beam; ``turn``: full rate
   towards the side with the larger mean range);
4. turns with the saturated law ``u = clip(k * wrap(psi* - theta), -U_max, U_max)``.

With ``orbit_escape`` the robot goes straight for a period when it heads for a
free target that lies inside the full-rate turning circle (radius ``V / U_max``),
which it would otherwise orbit for ever.

Reference: A. V. Savkin and C. Wang, "Seeking a path through the crowd: robot
navigation in unknown dynamic environments with moving obstacles based on an
integrated environment representation", Robotics and Autonomous Systems 62(10),
2014.

The hooks (``params``, ``workspace``, ``observe``, ``decide``) are those of the
controller contract, :data:`navexp.contracts.CONTROLLER`. Two hooks for a period
rather than one, so that the episode loop calls each directly (a wrapper around both
costs about 6% of the VO baseline's speed).
"""

import math
from typing import NamedTuple

import numpy as np

from navexp.config.integrated import FALLBACKS as FALLBACK_NAMES
from navexp.kernels.controllers.blocked_set import (
    GRID_EPS,
    blocked_half_width,
    blocked_headings,
    half_steps_table,
    no_table,
)
from navexp.kernels.controllers.heading_rules import (
    HEADING_RULES,
    TIE_EPS,
    ahead_index,
    choose_free_heading,
    rule_heading,
)
from navexp.kernels.geometry import TWO_PI, wrap_angle
from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.records import record
from navexp.kernels.sensing import corrupt_scan, scan_exact

FALLBACKS = {name: code for code, name in enumerate(FALLBACK_NAMES)}
FALLBACK_LONGEST_RANGE = FALLBACKS["longest_range"]
FALLBACK_TURN = FALLBACKS["turn"]


PARAMS = np.dtype(
    [
        ("d_safe", np.float64),  # m, safety distance
        ("look_ahead", np.float64),  # C, m
        ("gain", np.float64),  # k, 1/s (the gain in effect)
        ("fallback", np.int64),  # FALLBACK_LONGEST_RANGE | FALLBACK_TURN
        ("orbit_escape", np.bool_),
        ("heading_rule", np.int64),  # RULE_NEAREST | RULE_KEEP_SIDE | RULE_REACHABLE
    ],
    align=True,
)
"""The integrated controller's parameter record (:func:`navexp.kernels.records.record`)."""


class Workspace(NamedTuple):
    """One episode's scratch arrays (K beams)."""

    ranges: np.ndarray  # (K,) m, the scan
    blocked: np.ndarray  # (K,) bool, blocked grid headings
    offsets: np.ndarray  # (K,) rad, beam directions relative to the heading
    beam_cos: np.ndarray  # (K,) their cosines
    beam_sin: np.ndarray  # (K,) their sines
    side: np.ndarray  # (1,) int64, the side keep_side holds: +1 left, -1 right, 0 none
    ahead: int  # the grid heading nearest the current one (heading_rules.ahead_index)
    lookup: object  # blocked_set.HalfSteps of the blocked set (no_table: none)
    seen: np.ndarray  # (D,) int64, the scan's scratch (sensing.scan_exact)


def params(run) -> np.ndarray:
    """The kernel's record of a validated run (the gain in effect, enums as their codes)."""
    c = run.controller
    return record(
        PARAMS,
        d_safe=c.d_safe,
        look_ahead=c.look_ahead,
        gain=c.gain_in_effect(run),
        fallback=FALLBACKS[c.fallback],
        orbit_escape=c.orbit_escape,
        heading_rule=HEADING_RULES[c.heading_rule],
    )


@jit
def heading_is_free(rel, length, ranges, beam_cos, beam_sin, max_range, d_safe, fov):
    """Whether the heading ``rel`` (rad, relative to the robot's heading, within the
    field of view ``fov``) is clear for a look-ahead segment of ``length`` m: no return
    point within ``d_safe`` of the segment, and none within ``d_safe`` of the robot less
    than 90 degrees off it.

    Only a return point ahead of the heading (``s > 0`` in :func:`blocks_any`) can
    block it, so only the beams less than a quarter turn off it are tested: ``reach``
    beams to each side of the beam nearest ``rel`` cover a quarter turn with a beam to
    spare beyond the rounding of ``c``; past the field's edges the indices wrap, which in
    a partial field of view reaches beams nearer, not farther, behind the robot.
    """
    hx = math.cos(rel)
    hy = math.sin(rel)
    beams = ranges.shape[0]
    step = fov / beams
    c = min(max(int((rel + 0.5 * fov) / step), 0), beams - 1)  # the beam whose cell holds rel
    reach = int(0.5 * math.pi / step) + 2
    if 2 * reach + 1 >= beams:  # the quarter turns hold every beam
        left, right = (beams - 1) // 2, beams // 2
    else:
        left, right = reach, reach
    lo, hi = c - left, c + right + 1  # the beams lo, ..., hi - 1 around the circle
    if lo < 0:  # the same beams, from an index in [0, K)
        lo += beams
        hi += beams
    args = (ranges, beam_cos, beam_sin, hx, hy, length, max_range, d_safe)
    if hi <= beams:
        return not blocks_any(lo, hi, *args)
    return not (blocks_any(lo, beams, *args) or blocks_any(0, hi - beams, *args))


@jit
def blocks_any(lo, hi, ranges, beam_cos, beam_sin, hx, hy, length, max_range, d_safe):
    """Whether a return of beams ``lo, ..., hi - 1`` (``0 <= lo``) blocks the heading
    ``(hx, hy)`` for :func:`heading_is_free`: one within ``d_safe`` of the robot lies
    ahead of it, or one ahead lies within ``d_safe`` of the segment of ``length`` m.

    Every beam is tested, without a branch, so that the compiler tests four at once
    (about twice as fast as stopping at the first blocking return). ``lo`` is clipped
    at 0 so that LLVM sees the indices are not negative and drops numba's wrap.
    """
    d2 = d_safe * d_safe
    near = min(length + d_safe, max_range)  # nearer returns only: farther ones block nothing
    lo = max(lo, 0)
    hits = 0
    for j in range(hi - lo):
        k = lo + j
        rho = ranges[k]
        s = rho * (beam_cos[k] * hx + beam_sin[k] * hy)  # return point along the heading
        if s <= length:
            q = rho * rho - s * s  # its squared distance from the segment
        else:
            q = rho * rho + length * length - 2.0 * s * length  # from the segment's end
        hits += (rho < near) & (s > 0.0) & ((rho <= d_safe) | (q < d2))
    return hits > 0


@jit
def target_inside_turn(x, y, theta, target_x, target_y, turn_sign, turn_radius, target_radius):
    """Whether turning at full rate toward ``turn_sign`` circles without entering the target.

    The full-rate circle has centre ``c`` at ``turn_radius`` to that side; the robot
    on it enters the target only if ``|target - c| >= turn_radius - target_radius``.
    """
    cx = x - turn_sign * turn_radius * math.sin(theta)
    cy = y + turn_sign * turn_radius * math.cos(theta)
    return math.hypot(target_x - cx, target_y - cy) < turn_radius - target_radius


@jit_borrowing
def desired_heading(p, setup, x, y, theta, target_x, target_y, ws):
    """Steps 1-3 of the law: ``(desired, target, turn)``, the heading to steer for and the
    target's direction (rad, relative to ``theta``), or ``turn = +-U_max`` when the
    ``turn`` fallback decides (then ``desired`` is NaN). When the target is not free,
    ``ws``'s ``blocked`` holds the blocked set on return."""
    ranges, blocked, offsets = ws.ranges, ws.blocked, ws.offsets
    beam_cos, beam_sin, side = ws.beam_cos, ws.beam_sin, ws.side
    max_range = setup.sensor.range
    fov = setup.sensor.fov
    look_ahead = p.look_ahead
    d_safe = p.d_safe
    u_max = setup.robot.max_turn_rate
    dist = math.hypot(target_x - x, target_y - y)
    target_rel = wrap_angle(math.atan2(target_y - y, target_x - x) - theta)
    in_view = abs(target_rel) <= 0.5 * fov
    length = min(look_ahead, dist)
    if in_view and heading_is_free(
        target_rel, length, ranges, beam_cos, beam_sin, max_range, d_safe, fov
    ):
        side[0] = 0  # keep_side: the target is free, the side is released
        return target_rel, target_rel, 0.0
    blocked_headings(ranges, max_range, fov, look_ahead, d_safe, blocked, ws.lookup)
    k = rule_heading(p, setup, target_rel, offsets, blocked, side, ws.ahead)
    if k >= 0:
        return offsets[k], target_rel, 0.0
    if p.fallback == FALLBACK_TURN:
        left = 0.0
        n_left = 0
        right = 0.0
        n_right = 0
        for j in range(offsets.shape[0]):
            if offsets[j] > 0.0:
                left += ranges[j]
                n_left += 1
            elif offsets[j] < 0.0:
                right += ranges[j]
                n_right += 1
        mean_left = left / max(n_left, 1)
        mean_right = right / max(n_right, 1)
        return math.nan, target_rel, u_max if mean_left >= mean_right else -u_max
    best = 0
    for j in range(ranges.shape[0]):
        if ranges[j] > ranges[best]:
            best = j
    return offsets[best], target_rel, 0.0


@jit_borrowing
def decide(p, setup, x, y, theta, target_x, target_y, seed, step, ws):
    """Turn rate u (rad/s) of the integrated-representation controller.

    Arguments and return: the ``decide`` hook of :data:`navexp.contracts.CONTROLLER`;
    ``ws`` is this module's :class:`Workspace`.
    """
    desired_rel, target_rel, turn = desired_heading(p, setup, x, y, theta, target_x, target_y, ws)
    if turn != 0.0:
        return turn
    u_max = setup.robot.max_turn_rate
    u = min(max(p.gain * wrap_angle(desired_rel), -u_max), u_max)
    if (
        p.orbit_escape
        and desired_rel == target_rel
        and abs(u) == u_max
        and target_inside_turn(
            x,
            y,
            theta,
            target_x,
            target_y,
            math.copysign(1.0, u),
            setup.robot.speed / u_max,
            setup.world.target_radius,
        )
    ):
        return 0.0  # the target is inside the turning circle: straighten out to reach it
    return u


@jit
def workspace(p, setup, beams, obs):
    """Scratch of one episode (:class:`Workspace`)."""
    offsets, beam_cos, beam_sin = beams
    k = offsets.shape[0]
    return Workspace(
        np.empty(k),
        np.zeros(k, dtype=np.bool_),
        offsets,
        beam_cos,
        beam_sin,
        np.zeros(1, dtype=np.int64),
        ahead_index(offsets),
        blocked_lookup(p, setup, k),
        np.empty(0 if obs is None else obs.x.shape[0], dtype=np.int64),
    )


@jit
def blocked_lookup(p, setup, beams):
    """The blocked set's lookup of half-widths (:func:`blocked_set.half_steps_table`): with
    a full field of view; none otherwise (the lookup would not be used)."""
    fov = setup.sensor.fov
    if fov >= TWO_PI - 1e-12:
        return half_steps_table(p.look_ahead, p.d_safe, fov / beams)
    return no_table()


@jit_borrowing
def observe(p, setup, x, y, theta, obs, seed, step, ws):
    """Scan the obstacles into ``ws.ranges``: exact ranges, then noise and dropout."""
    sensor = setup.sensor
    scan_exact(
        x,
        y,
        theta,
        ws.beam_cos,
        ws.beam_sin,
        sensor.fov,
        sensor.range,
        obs.x,
        obs.y,
        obs.radius,
        obs.count,
        obs.walls,
        obs.n_walls,
        ws.ranges,
        ws.seen,
    )
    corrupt_scan(ws.ranges, sensor.range, sensor.noise_std, sensor.dropout, seed, step)


__all__ = [
    "GRID_EPS",
    "HEADING_RULES",
    "TIE_EPS",
    "blocked_half_width",
    "choose_free_heading",
    "rule_heading",
]
