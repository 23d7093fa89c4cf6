"""Range scanner and true clearance d(t).

Beam ``k`` of ``K`` leaves the robot at ``theta + offset_k``, ``offset_k = -fov/2 +
(k + 1/2) fov / K``, and returns the distance to the first obstacle point along it
(``R_s`` when there is none): for a disc ``|p - c| <= r`` the smallest ``t >= 0``
with ``|o + t u - c| = r``, i.e. ``t = b - sqrt(b^2 - (|c - o|^2 - r^2))``,
``b = (c - o).u``; for a segment the ray-segment intersection (Ericson,
*Real-Time Collision Detection*, 2005, 5.3.2 and 5.1.9). Optional Gaussian range
noise (clipped to ``[0, R_s]``) and beam dropout use the counter-based generator.
The true clearance is ``d(t) = min(min_i |x - c_i| - r_i, min_w dist(x, w))``, at least 0.

The scan is exact: each beam's range is the nearest ray-disc or ray-segment
intersection. Only the beams inside the angular interval an obstacle subtends
are tested (angular culling: the disc's bearing within ``ATAN2_ERROR`` and a bound
on its half-width, widened by ``WINDOW_SLACK``), so a scan costs O(obstacles + beams
hit), and a disc surely out of range is culled by squared distances. Neither changes
a range: the culls keep margins far above the rounding of the tests they replace (a
window's angles are off by at most ``ATAN2_ERROR`` and the rounding, far less than
its slack; the beams it adds miss the disc).
A disc's window is tested without a branch per beam, so that the compiler tests four
beams at once; each beam's range is computed as
:func:`~navexp.kernels.geometry.ray_disc_distance` computes it.
"""

import math

import numpy as np

from navexp.kernels.geometry import (
    ATAN2_ERROR,
    BEYOND_MARGIN,
    TWO_PI,
    asin_upper_bound,
    bounded_atan2,
    point_segment_distance,
    ray_segment_distance,
    surely_beyond,
    wrap_angle,
)
from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.rng import STREAM_DROPOUT, STREAM_RANGE_NOISE, normal, uniform

WINDOW_SLACK = 5.0 * ATAN2_ERROR  # rad: a disc's beam window is widened by this each side


def beam_offsets(beams, fov):
    """Beam directions relative to the heading, rad: ``-fov/2 + (k + 1/2) fov / K``."""
    return -0.5 * fov + (np.arange(beams) + 0.5) * (fov / beams)


@jit
def _beam_window(rel_lo, rel_hi, fov, beams, margin):
    """The beams ``[k_lo, k_hi]`` whose offsets lie in ``[rel_lo, rel_hi]`` (rad), and
    ``margin`` more on each side, within the field (``k_lo >= 0``)."""
    per_rad = beams / fov
    k_lo = int(math.ceil((rel_lo + 0.5 * fov) * per_rad - 0.5)) - margin
    k_hi = int(math.floor((rel_hi + 0.5 * fov) * per_rad - 0.5)) + margin
    return max(k_lo, 0), min(k_hi, beams - 1)


@jit_borrowing
def _scan_segment(x, y, theta, c, s, beam_cos, beam_sin, fov, max_range, ax, ay, bx, by, out):
    """Segment ``[a, b]`` into the ranges ``out``; ``c, s``: the heading's cosine and sine."""
    if point_segment_distance(x, y, ax, ay, bx, by) >= max_range:
        return
    rel_a = wrap_angle(math.atan2(ay - y, ax - x) - theta)
    span = wrap_angle(math.atan2(by - y, bx - x) - math.atan2(ay - y, ax - x))
    lo = rel_a if span >= 0.0 else rel_a + span
    hi = lo + abs(span)
    beams = beam_cos.shape[0]
    for shift in (-TWO_PI, 0.0, TWO_PI):
        # a beam more each side: the angles are exact but for their rounding
        k_lo, k_hi = _beam_window(lo + shift, hi + shift, fov, beams, 1)
        for k in range(k_lo, k_hi + 1):
            ux = c * beam_cos[k] - s * beam_sin[k]
            uy = s * beam_cos[k] + c * beam_sin[k]
            t = ray_segment_distance(x, y, ux, uy, ax, ay, bx, by)
            if t < out[k]:
                out[k] = t


@jit_borrowing
def scan_exact(
    x, y, theta, beam_cos, beam_sin, fov, max_range, ox, oy, orad, n_obs, walls, n_walls, out, seen
):
    """Noise-free ranges of all beams into ``out`` (``max_range`` where nothing is hit).

    Parameters
    ----------
    x, y, theta : float
        Robot pose (m, m, rad).
    beam_cos, beam_sin : ndarray, shape (K,)
        Cosine and sine of the beam offsets relative to the heading (:func:`beam_offsets`).
    fov, max_range : float
        Field of view (rad) and maximum range R_s (m).
    ox, oy, orad : ndarray, shape (>= n_obs,)
        Disc centres and radii (m); a disc of radius <= 0 is absent.
    n_obs : int
    walls : ndarray, shape (>= n_walls, 4)
        Segments ``(x0, y0, x1, y1)``, m.
    n_walls : int
    out : ndarray, shape (K,)
        Ranges, m.
    seen : ndarray of int64, shape (>= n_obs,)
        Scratch: the discs not culled by distance.
    """
    if seen.shape[0] < n_obs:  # a borrowing kernel checks no index: refuse, not overrun
        raise ValueError("scan_exact: seen holds fewer than n_obs discs")
    out[:] = max_range
    c = math.cos(theta)
    s = math.sin(theta)
    beams = beam_cos.shape[0]
    edge = 0.5 * fov + 2.0 * fov / beams  # a window of a shift that ends beyond is empty
    # the discs present and not surely beyond the range, without a branch per disc (an
    # unpredictable branch cost more than the test): those left, in index order, below
    n_seen = 0
    for i in range(n_obs):
        r = orad[i]
        dx = ox[i] - x
        dy = oy[i] - y
        reach = max_range + r  # surely_beyond(dx, dy, reach), written out without a branch
        bound = reach * (1.0 + BEYOND_MARGIN) + BEYOND_MARGIN
        beyond = (reach >= 0.0) & (dx * dx + dy * dy > bound * bound)
        seen[n_seen] = i
        n_seen += (not r <= 0.0) & (not beyond)
    # each disc in this loop, not in a function of its own: numba would not inline it,
    # and its call cost about a fifth of a scan
    for q in range(n_seen):
        i = seen[q]
        r = orad[i]
        dx = ox[i] - x
        dy = oy[i] - y
        d2 = dx * dx + dy * dy
        dist = math.sqrt(d2)
        if dist - r >= max_range:
            continue
        if dist <= r:  # the robot is on the disc: every range is 0
            out[:] = 0.0
            continue
        # as ray_disc_distance computes it; > 0 here, as sqrt(fl(r * r)) rounds to r
        c2 = d2 - r * r
        # the disc's bearing in the robot's frame (in [-pi, pi]) to within ATAN2_ERROR, and
        # a bound on its half-width asin(r / dist), so that its windows, widened by
        # WINDOW_SLACK, hold every beam that exact angles would give (the others miss it)
        rel = bounded_atan2(c * dy - s * dx, c * dx + s * dy)
        half = asin_upper_bound(r / dist) + WINDOW_SLACK
        for shift in (-TWO_PI, 0.0, TWO_PI):
            if rel + half + shift < -edge or rel - half + shift > edge:
                continue  # as the arithmetic below would find
            # the beams whose offsets lie in the window (its slack covers the rounding);
            # k_lo is seen by LLVM to be >= 0, so it drops numba's negative-index wrap
            k_lo, k_hi = _beam_window(rel - half + shift, rel + half + shift, fov, beams, 0)
            # the window grown to whole fours of beams, within the field, so that LLVM's
            # four at a time leave no beams to a loop of one at a time: a beam added lies
            # farther off the disc than the window's slack, so it misses the disc too
            padded = (k_hi + 4 - k_lo) & ~3
            k_hi = min(k_lo + padded - 1, beams - 1)
            k_lo = max(k_hi + 1 - padded, 0)
            # ray_disc_distance of every beam, by its operations, without a branch, so
            # that LLVM tests four beams at once: a beam behind (b <= 0) is left as it
            # is, and a miss (b^2 < c2) gives a NaN, which is never below a range
            for j in range(k_hi + 1 - k_lo):
                k = k_lo + j
                ux = c * beam_cos[k] - s * beam_sin[k]  # world direction of beam k
                uy = s * beam_cos[k] + c * beam_sin[k]
                b = dx * ux + dy * uy
                t = b - math.sqrt(b * b - c2)
                held = out[k]
                out[k] = t if (b > 0.0) & (t < held) else held
    for w in range(n_walls):
        _scan_segment(
            x,
            y,
            theta,
            c,
            s,
            beam_cos,
            beam_sin,
            fov,
            max_range,
            walls[w, 0],
            walls[w, 1],
            walls[w, 2],
            walls[w, 3],
            out,
        )


@jit_borrowing
def corrupt_scan(ranges, max_range, noise_std, dropout, seed, step):
    """Apply beam dropout and Gaussian range noise in place (counter-based, reproducible)."""
    if noise_std <= 0.0 and dropout <= 0.0:
        return
    for k in range(ranges.shape[0]):
        if ranges[k] >= max_range:
            continue
        if dropout > 0.0 and uniform(seed, step, STREAM_DROPOUT, k) < dropout:
            ranges[k] = max_range
            continue
        if noise_std > 0.0:
            rho = ranges[k] + noise_std * normal(seed, step, STREAM_RANGE_NOISE, k)
            ranges[k] = min(max(rho, 0.0), max_range)


@jit_borrowing
def clearance(x, y, ox, oy, orad, n_obs, walls, n_walls):
    """True distance d(t) from the robot centre to the nearest obstacle point, m (>= 0).

    A disc surely no nearer than the nearest so far (:func:`surely_beyond`) is skipped
    without its sqrt: the minimum is the same.
    """
    d = math.inf
    for i in range(n_obs):
        if orad[i] > 0.0:
            dx = ox[i] - x
            dy = oy[i] - y
            if surely_beyond(dx, dy, d + orad[i]):
                continue  # sqrt(dx^2 + dy^2) - r > d, as computed
            d = min(d, math.sqrt(dx * dx + dy * dy) - orad[i])
    for w in range(n_walls):
        d = min(d, point_segment_distance(x, y, walls[w, 0], walls[w, 1], walls[w, 2], walls[w, 3]))
    return max(d, 0.0)


@jit_borrowing
def clearance_and_near(x, y, obs, reach, radius, near):
    """:func:`clearance` of ``obs`` and, in one pass, the discs a robot of ``radius`` (m)
    moving at most ``reach`` (m, with the discs' own travel) may touch before the next
    sample: ``(d, n)``, their indices in ``near[:n]`` ascending. A disc is left out only
    when :func:`surely_beyond` ``reach + r + radius``, the exact contact search's own
    first test (:mod:`navexp.kernels.contact`), so that search can look at these alone.
    """
    d = math.inf
    n = 0
    ox, oy, orad = obs.x, obs.y, obs.radius
    for i in range(obs.count):
        r = orad[i]
        if r > 0.0:
            dx = ox[i] - x
            dy = oy[i] - y
            if not surely_beyond(dx, dy, reach + r + radius):
                near[n] = i
                n += 1
            if surely_beyond(dx, dy, d + r):
                continue  # sqrt(dx^2 + dy^2) - r > d, as computed
            d = min(d, math.sqrt(dx * dx + dy * dy) - r)
    walls = obs.walls
    for w in range(obs.n_walls):
        d = min(d, point_segment_distance(x, y, walls[w, 0], walls[w, 1], walls[w, 2], walls[w, 3]))
    return max(d, 0.0), n
