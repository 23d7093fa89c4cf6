"""Step 3 of the integrated controller: which free grid heading it steers for when the
target heading is blocked (``controller.heading_rule``).

``nearest``: the free heading nearest the target (ties: nearer the current heading,
then the left one). ``keep_side``: when the target becomes blocked, the nearest free
heading (the nearer boundary of the blocked interval that holds the target) fixes a
side, left or right of the target; while the target stays blocked, the free heading
nearest the target on that side. ``reachable``: only the free headings the turn law
reaches from the current heading without turning across a blocked one; ``nearest``
when the current heading is blocked. Headings are indices of the grid ``offsets``
(rad, relative to the current heading, increasing).
"""

import math

from navexp.config.integrated import HEADING_RULES as RULE_NAMES
from navexp.kernels.geometry import TWO_PI, wrap_angle
from navexp.kernels.jit import jit, jit_borrowing

HEADING_RULES = {name: code for code, name in enumerate(RULE_NAMES)}
RULE_NEAREST = HEADING_RULES["nearest"]
RULE_KEEP_SIDE = HEADING_RULES["keep_side"]
RULE_REACHABLE = HEADING_RULES["reachable"]
TIE_EPS = 1e-9  # rad: headings this close in distance to the target count as tied


@jit
def _better(d, turn, signed, best_d, best_turn, best_side):
    """Whether a heading ``d`` from the target (``signed``: left positive), ``turn`` from
    the current heading, beats the best so far: nearer the target, then nearer the
    current heading, then the left one."""
    if d < best_d - TIE_EPS:
        return True
    if d <= best_d + TIE_EPS:
        if turn < best_turn - TIE_EPS:
            return True
        if turn <= best_turn + TIE_EPS:
            return signed > best_side
    return False


@jit_borrowing
def nearest_free(target_rel, offsets, blocked, start, length, side):
    """As :func:`choose_free_heading` among the grid headings ``start``, ...,
    ``start + length - 1`` that lie on ``side`` of the target (+1 left, -1 right, 0
    either); -1 if none."""
    best = -1
    best_d = math.inf
    best_turn = math.inf
    best_side = -math.inf
    for k in range(start, start + length):
        if blocked[k]:
            continue
        signed = wrap_angle(offsets[k] - target_rel)
        if side != 0 and signed * side <= 0.0:
            continue
        d = abs(signed)
        turn = abs(offsets[k])
        if _better(d, turn, signed, best_d, best_turn, best_side):
            best, best_d, best_turn, best_side = k, d, turn, signed
    return best


@jit_borrowing
def nearest_in_free_run(target_rel, offsets, blocked, start, length):
    """As :func:`nearest_free` (either side) over a run of free headings ``start, ...,
    start + length - 1`` of ``blocked``, trying a few headings instead of all.

    ``offsets`` must be a uniform grid (:func:`navexp.kernels.sensing.beam_offsets`).
    Then the distance ``d`` to the target falls or rises by one grid ``step`` from one
    heading to the next, except at the headings on either side of the target and at the
    run's ends: every other heading has a neighbour nearer the target by about ``step``.
    So only those (the candidates) can lie within ``near`` of the nearest distance;
    the others lose to it in :func:`_better`. Among the candidates within ``near``,
    taken in grid order, :func:`_better` gives what it gives over the whole run: a chain
    of ties moves the best by at most ``TIE_EPS`` a heading, so some gap of ``3
    TIE_EPS`` among the distances below ``near`` holds no heading; the first heading
    below the gap beats whatever came before it, and no heading above it ever wins
    again. A grid too fine for ``near`` to stay below ``step / 8`` takes every heading.
    """
    n = offsets.shape[0]
    stop = start + length - 1
    near = 3.0 * (length + 2) * TIE_EPS
    step = (offsets[n - 1] - offsets[0]) / (n - 1) if n > 1 else 0.0
    if length <= 8 or not step > 8.0 * near:
        return nearest_free(target_rel, offsets, blocked, start, length, 0)
    below = int(math.floor((target_rel - offsets[0]) / step))  # the grid heading below it
    candidates = (start, start + 1, below - 1, below, below + 1, below + 2, stop - 1, stop)
    return best_candidate(target_rel, offsets, candidates, start, stop, near)


@jit_borrowing
def best_candidate(target_rel, offsets, candidates, start, stop, near):
    """:func:`_better`'s choice among the grid headings ``candidates`` in ``start, ...,
    stop`` (others, and repeats, are left out) that lie within ``near`` of the nearest
    distance to the target among them, taken in grid order (see
    :func:`nearest_in_free_run`); -1 if none."""
    d_min = math.inf
    for k in candidates:
        if start <= k <= stop:
            d_min = min(d_min, abs(wrap_angle(offsets[k] - target_rel)))
    best = -1
    best_d = math.inf
    best_turn = math.inf
    best_side = -math.inf
    last = start - 1
    for _ in range(len(candidates)):  # the candidates in grid order, each once
        k = stop + 1
        for c in candidates:
            if last < c < k:
                k = c
        if k > stop:
            break
        last = k
        signed = wrap_angle(offsets[k] - target_rel)
        d = abs(signed)
        if d > d_min + near:
            continue
        turn = abs(offsets[k])
        if _better(d, turn, signed, best_d, best_turn, best_side):
            best, best_d, best_turn, best_side = k, d, turn, signed
    return best


@jit_borrowing
def walks_circle(offsets):
    """Whether :func:`choose_free_heading` walks ``offsets`` (more than 8 headings of
    the full circle, from ``-pi + step / 2`` to ``pi - step / 2``, with ``step`` above
    ``8 near``) rather than trying every heading."""
    n = offsets.shape[0]
    step = TWO_PI / n
    return (
        n > 8
        and abs(offsets[0] + math.pi - 0.5 * step) <= 1e-9
        and abs(offsets[n - 1] - math.pi + 0.5 * step) <= 1e-9
        and step > 8.0 * 3.0 * (n + 2) * TIE_EPS
    )


@jit_borrowing
def choose_free_heading(target_rel, offsets, blocked):
    """Index of the free grid heading nearest to ``target_rel``; -1 if none is free.

    Ties go to the heading nearer the current one, then to the left (larger angle): what
    :func:`nearest_free` gives over every heading (either side). On a grid of the full
    circle (:func:`navexp.kernels.sensing.beam_offsets` of a 360-degree field, see
    :func:`walks_circle`) it tries a few headings instead of all.

    Walking the circle from the target, left from the grid heading above it and right
    from the one below, half a lap each, the distance to the target rises by one grid
    ``step`` a heading. So only the first free heading of each walk can lie within
    ``near`` of the nearest distance (and, on a grid of an odd number of headings, the
    last of the right walk, which lies as far behind as the left walk's end); the others
    lose to them in :func:`_better`, and among those within ``near``, taken in grid
    order, :func:`_better` gives what it gives over every heading (the argument of
    :func:`nearest_in_free_run`). Any other grid, or one too fine for ``near`` to stay
    below ``step / 8``, takes every heading.
    """
    n = offsets.shape[0]
    if not walks_circle(offsets):
        return nearest_free(target_rel, offsets, blocked, 0, n, 0)
    step = TWO_PI / n
    near = 3.0 * (n + 2) * TIE_EPS
    below = int(math.floor((wrap_angle(target_rel) - offsets[0]) / step))  # -1 .. n - 1
    if below < 0:
        below += n
    left = -1
    for i in range(n // 2):  # below + 1, below + 2, ... around the circle
        k = below + 1 + i
        k = k - n if k >= n else k
        if not blocked[k]:
            left = k
            break
    right = -1
    for i in range(n - n // 2):  # below, below - 1, ...
        k = below - i
        k = k + n if k < 0 else k
        if not blocked[k]:
            right = k
            break
    last = below - (n - n // 2 - 1)  # the right walk's end, on an odd grid
    last = last + n if last < 0 else last
    if n % 2 == 0 or blocked[last] or last == right:
        last = -1
    candidates = (left, right, last, -1, -1, -1, -1, -1)  # as many as a free run's
    return best_candidate(target_rel, offsets, candidates, 0, n - 1, near)


@jit_borrowing
def ahead_index(offsets):
    """The grid heading nearest the current heading (offset 0; ties: the left one)."""
    k0 = 0
    for k in range(1, offsets.shape[0]):
        if abs(offsets[k]) <= abs(offsets[k0]) + TIE_EPS:
            k0 = k
    return k0


@jit_borrowing
def current_free_arc(offsets, blocked, k0):
    """The free headings the turn law reaches from the current heading without turning
    across a blocked one: the run of free grid headings around ``k0``, the one nearest
    the current heading (:func:`ahead_index`), as ``(start, length)`` in grid indices.
    The law turns the shorter way (``wrap``), so the run never passes behind the robot
    (offset +-pi). ``(-1, 0)`` when the current heading is blocked."""
    n = offsets.shape[0]
    if blocked[k0]:
        return -1, 0
    start = k0
    while start > 0 and not blocked[start - 1]:  # rightwards (decreasing offsets)
        start -= 1
    stop = k0
    while stop < n - 1 and not blocked[stop + 1]:  # leftwards
        stop += 1
    return start, stop - start + 1


@jit_borrowing
def rule_heading(p, setup, target_rel, offsets, blocked, side, ahead):
    """Step 3 under ``p.heading_rule``: the chosen free grid heading's index, -1 if none.
    ``ahead`` is :func:`ahead_index` of ``offsets`` (the same for every period).

    ``nearest``: the free heading nearest the target. ``keep_side``: on first use
    after the target was free, the nearest (the nearer boundary of the blocked
    interval that holds the target) and its side is kept in ``side[0]``; while kept,
    the nearest free heading on that side (the nearest of all if that side has none).
    ``reachable``: the nearest among the free headings the turn reaches without crossing
    a blocked one (:func:`current_free_arc`); the nearest of all when the current
    heading is blocked.
    """
    rule = p.heading_rule
    if rule == RULE_KEEP_SIDE and side[0] != 0:
        k = nearest_free(target_rel, offsets, blocked, 0, offsets.shape[0], side[0])
        if k >= 0:
            return k
    elif rule == RULE_REACHABLE:
        start, length = current_free_arc(offsets, blocked, ahead)
        if length > 0:
            return nearest_in_free_run(target_rel, offsets, blocked, start, length)
    k = choose_free_heading(target_rel, offsets, blocked)
    if rule == RULE_KEEP_SIDE and side[0] == 0 and k >= 0:
        signed = wrap_angle(offsets[k] - target_rel)
        side[0] = 1 if signed > 0.0 else (-1 if signed < 0.0 else 0)
    return k
