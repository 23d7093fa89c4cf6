"""The integrated controller's blocked set: the grid headings (one per beam) whose
look-ahead segment a return point blocks (:mod:`navexp.kernels.controllers.integrated`).

Return point ``k`` at range ``rho`` blocks the headings less than ``h(rho)`` off its
beam (:func:`blocked_half_width`), i.e. ``m = ceil(h / step - GRID_EPS) - 1`` grid
steps to each side; the union over the scan is marked run by run (:func:`blocked_headings`).

``h`` costs an ``asin`` or an ``acos`` per return. :func:`half_steps_table` gives
``m`` by a lookup instead, over bins of ``rho`` in ``(d_safe, C + d_safe)``: ``m``
changes at known ranges (``h(rho) = (j + GRID_EPS) step``, solved in closed form),
and a bin holds the ``m`` of all its ranges only when none of these ranges, nor a
branch point of ``h``, lies within ``TABLE_MARGIN`` of it. A bin that holds one such
point within its margin holds the ``m`` on either side of it (a *split* bin), and
``m`` is computed only within the margin of the point; a bin that holds two says
``UNSURE`` and ``m`` is computed. The margin is far above the rounding of either
computation, so the table gives exactly the computed ``m`` (checked in
``tests/test_integrated.py`` at and around every such range).
"""

import math
from typing import NamedTuple

import numpy as np

from navexp.kernels.geometry import TWO_PI
from navexp.kernels.jit import jit, jit_borrowing

GRID_EPS = 1e-9  # in grid steps: a half-width this close to a whole number of steps is one
TABLE_BINS = 2048  # bins of rho over (d_safe, look_ahead + d_safe)
TABLE_MARGIN = 1e-7  # relative to look_ahead + d_safe: a bin this near a change is UNSURE
UNSURE = -3  # a bin whose m is computed, not looked up (-1 and -2 below are values of m)
NOTHING = -2  # m of a return point that blocks nothing (half-width 0)
SPLIT = -4  # table value SPLIT - s: a split bin, whose point is entry s of the splits


class HalfSteps(NamedTuple):
    """The lookup of ``m`` by ``rho`` (:func:`half_steps_table`); an empty ``table``
    means none (every ``m`` is computed)."""

    table: np.ndarray  # (TABLE_BINS,) int32: m of the bin, UNSURE, or SPLIT - s
    scale: float  # bins per m of rho
    within: int  # m of rho <= d_safe (half-width pi / 2)
    splits: np.ndarray  # (4 S,) split s at 4 s: its point less and plus the margin (m),
    # the m below and above them (whole numbers: one float array, one allocation kind)


@jit
def blocked_half_width(rho, look_ahead, d_safe):
    """Half-width (rad) of the heading interval a return point at range ``rho`` blocks.

    Zero when the point blocks nothing (it is at ``look_ahead + d_safe`` or beyond).
    """
    if rho <= d_safe:
        return 0.5 * math.pi
    if rho * rho <= look_ahead * look_ahead + d_safe * d_safe:
        return math.asin(d_safe / rho)
    if rho < look_ahead + d_safe:
        c = (rho * rho + look_ahead * look_ahead - d_safe * d_safe) / (2.0 * rho * look_ahead)
        return math.acos(min(1.0, c))
    return 0.0


@jit
def half_steps(rho, look_ahead, d_safe, step):
    """``m``: the grid steps of width ``step`` (rad) strictly inside the half-width of a
    return point at ``rho`` (m), to each side; ``NOTHING`` when it blocks nothing."""
    half = blocked_half_width(rho, look_ahead, d_safe)
    if half <= 0.0:
        return NOTHING
    # |j - k| * step < half  <=>  |j - k| <= m (exact multiples of step are not inside)
    return int(math.ceil(half / step - GRID_EPS)) - 1


@jit
def change_range(theta, look_ahead, d_safe):
    """The range (m) at which the half-width is ``theta`` (rad, in (0, pi / 2))."""
    s = math.sin(theta)
    if s * math.hypot(look_ahead, d_safe) >= d_safe:  # on the asin branch
        return d_safe / s
    return look_ahead * math.cos(theta) + math.sqrt(d_safe * d_safe - (look_ahead * s) ** 2)


@jit
def no_table():
    """A :class:`HalfSteps` that looks nothing up (every ``m`` is computed)."""
    return HalfSteps(np.zeros(0, dtype=np.int32), 0.0, 0, np.empty(0))


@jit
def half_steps_table(look_ahead, d_safe, step):
    """The :class:`HalfSteps` lookup for ``look_ahead``, ``d_safe`` (m) and grid ``step``
    (rad); see the module docstring."""
    within = int(math.ceil(0.5 * math.pi / step - GRID_EPS)) - 1
    table = np.full(TABLE_BINS, UNSURE, dtype=np.int32)
    if not (look_ahead > 0.0 and d_safe > 0.0 and step > 0.0):
        return HalfSteps(table, 0.0, within, np.empty(0))
    far = look_ahead + d_safe
    margin = TABLE_MARGIN * far
    width = look_ahead / TABLE_BINS
    # the ranges where m changes, decreasing: m(rho) = #{j : rho < changes[j]} - 1
    count = 0
    while (count + GRID_EPS) * step < 0.5 * math.pi:
        count += 1
    changes = np.empty(count)
    for j in range(count):
        changes[j] = change_range((j + GRID_EPS) * step, look_ahead, d_safe)
    above = count  # changes[:above] lie above the current bin (and its margin)
    for b in range(TABLE_BINS):
        hi = (d_safe + b * width) + width
        while above > 0 and changes[above - 1] <= hi + margin:
            above -= 1
        table[b] = above - 1
    # a bin holding a change or a branch point of h within its margin is split at it, or
    # UNSURE when it holds two
    reach = int(margin / width) + 2  # bins each side of a point's own that may hold it
    room = 4 * 2 * reach * (count + 3)
    splits = np.empty(room)
    s = 0
    points = (d_safe, math.hypot(look_ahead, d_safe), far)
    for j in range(count + 3):
        point = changes[j] if j < count else points[j - count]
        at = min(max((point - d_safe) / width, -1.0), TABLE_BINS + 1.0)
        b0 = int(math.floor(at))
        for b in range(max(b0 - reach, 0), min(b0 + reach + 1, TABLE_BINS)):
            lo = d_safe + b * width
            hi = lo + width
            if not (lo - margin <= point <= hi + margin):
                continue
            if table[b] <= UNSURE:  # a second point in the bin
                table[b] = UNSURE
                continue
            splits[4 * s] = point - margin
            splits[4 * s + 1] = point + margin
            splits[4 * s + 2] = table[b] + (1 if j < count else 0)  # a change adds one
            splits[4 * s + 3] = table[b]
            table[b] = SPLIT - s
            s += 1
    return HalfSteps(table, TABLE_BINS / look_ahead, within, splits)


@jit
def tabled_half_steps(rho, look_ahead, d_safe, step, lookup):
    """:func:`half_steps` by the lookup ``lookup`` (:func:`half_steps_table` of these
    ``look_ahead``, ``d_safe`` and ``step``), computed only in an ``UNSURE`` bin or
    within the margin of a split bin's point."""
    if rho <= d_safe:
        return lookup.within
    if rho >= look_ahead + d_safe:
        return NOTHING
    m = lookup.table[min(int((rho - d_safe) * lookup.scale), TABLE_BINS - 1)]
    if m > UNSURE:
        return m
    if m < UNSURE:  # a split bin
        s = 4 * (SPLIT - m)
        if rho < lookup.splits[s]:
            return int(lookup.splits[s + 2])
        if rho > lookup.splits[s + 1]:
            return int(lookup.splits[s + 3])
    return half_steps(rho, look_ahead, d_safe, step)


@jit_borrowing
def mark(blocked, lo, hi):
    """Mark the grid headings ``lo, ..., hi`` (indices taken around the circle) in
    ``blocked``; nothing when ``hi < lo``, all of them when the interval holds a lap."""
    beams = blocked.shape[0]
    if hi < lo:
        return
    if hi - lo + 1 >= beams:
        blocked[:] = True
        return
    if lo < 0:
        blocked[lo + beams :] = True
        lo = 0
    if hi >= beams:
        blocked[: hi - beams + 1] = True
        hi = beams - 1
    blocked[lo : hi + 1] = True


@jit_borrowing
def blocked_headings(ranges, max_range, fov, look_ahead, d_safe, blocked, lookup):
    """Mark the blocked headings of the grid (one heading per beam) in ``blocked``.

    Each return point's interval ``[k - m, k + m]`` joins the run of the intervals
    before it when it overlaps or touches it (the union of two such integer intervals
    is one), so a disc's returns mark their headings once, as one run.

    Parameters
    ----------
    ranges : ndarray, shape (K,)
        Scan, m; ``max_range`` means no return.
    max_range, fov, look_ahead, d_safe : float
        R_s (m), field of view (rad), C (m), d_safe (m).
    blocked : ndarray of bool, shape (K,)
        Output: heading ``k`` (offset of beam ``k``) is blocked.
    lookup : HalfSteps
        :func:`half_steps_table` of these ``look_ahead``, ``d_safe`` and ``fov / K``
        (used with a full field of view only), or :func:`no_table`.
    """
    beams = ranges.shape[0]
    step = fov / beams
    full_circle = fov >= 2.0 * math.pi - 1e-12
    tabled = full_circle and lookup.table.shape[0] > 0
    blocked[:] = False
    run_lo = 0  # the run so far: headings run_lo..run_hi (around the circle)
    run_hi = -2 * beams - 2  # none yet: below any interval's start minus one
    for k in range(beams):
        rho = ranges[k]
        if rho >= max_range:
            continue
        half = 0.0  # needed below for a partial field of view only (never tabled)
        if not tabled:
            half = blocked_half_width(rho, look_ahead, d_safe)
            if half <= 0.0:
                continue
            # |j - k| * step < half  <=>  |j - k| <= m (exact multiples of step are not inside)
            m = int(math.ceil(half / step - GRID_EPS)) - 1
        else:
            m = tabled_half_steps(rho, look_ahead, d_safe, step, lookup)
            if m == NOTHING:
                continue
        lo = k - m
        hi = k + m
        if not full_circle:
            lo = max(lo, 0)
            hi = min(hi, beams - 1)
            # behind the robot the view's two edges are 2 pi - fov apart: an interval
            # reaching past one edge by more than that continues at the other one
            wrapped_hi = int(math.ceil(k + (half - TWO_PI) / step - GRID_EPS)) - 1
            if wrapped_hi >= 0:
                mark(blocked, 0, min(wrapped_hi, beams - 1))
            wrapped_lo = int(math.floor(k + (TWO_PI - half) / step + GRID_EPS)) + 1
            if wrapped_lo <= beams - 1:
                mark(blocked, max(wrapped_lo, 0), beams - 1)
        if lo <= run_hi + 1:
            run_lo = min(run_lo, lo)
            run_hi = max(run_hi, hi)
        else:
            mark(blocked, run_lo, run_hi)
            run_lo = lo
            run_hi = hi
    mark(blocked, run_lo, run_hi)
