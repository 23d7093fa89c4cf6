"""The escape search's geometry: exact clearance of a full turning circle, the
obstacle touched, and the merging of frontier states into cells
(:mod:`navexp.kernels.escape`)."""

import math

import numpy as np

from navexp.kernels.geometry import point_segment_distance
from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.sensing import clearance

CELL_KEY_BITS = 20  # per cell coordinate: exact keys while |x| / cell_xy < 2**19


@jit
def circle_clear(obs, x, y, theta, turn_radius, left, radius):
    """Whether the full turning circle from ``(x, y, theta)`` (to the left or right, of
    ``turn_radius``) keeps a robot of ``radius`` clear of the obstacles as placed.

    Exact: a disc of radius ``r`` at distance ``d`` from the circle's centre is touched
    iff ``|d - turn_radius| <= r + radius``; a wall iff the range of its points'
    distances from the centre, ``[nearest, farther end]``, meets
    ``[turn_radius - radius, turn_radius + radius]``.
    """
    sign = 1.0 if left else -1.0
    cx = x - sign * turn_radius * math.sin(theta)
    cy = y + sign * turn_radius * math.cos(theta)
    for i in range(obs.count):
        r = obs.radius[i]
        if r > 0.0 and abs(math.hypot(obs.x[i] - cx, obs.y[i] - cy) - turn_radius) <= r + radius:
            return False
    for w in range(obs.n_walls):
        x0, y0, x1, y1 = obs.walls[w, 0], obs.walls[w, 1], obs.walls[w, 2], obs.walls[w, 3]
        near = point_segment_distance(cx, cy, x0, y0, x1, y1)
        far = max(math.hypot(x0 - cx, y0 - cy), math.hypot(x1 - cx, y1 - cy))
        if near <= turn_radius + radius and far >= turn_radius - radius:
            return False
    return True


@jit_borrowing
def surface_distance(obs, i, x, y):
    """Distance (m) from ``(x, y)`` to obstacle ``i``'s surface (discs, then walls);
    ``inf`` for an absent disc."""
    if i < obs.count:
        r = obs.radius[i]
        return math.hypot(obs.x[i] - x, obs.y[i] - y) - r if r > 0.0 else math.inf
    w = obs.walls[i - obs.count]
    return point_segment_distance(x, y, w[0], w[1], w[2], w[3])


@jit_borrowing
def nearest_obstacle(obs, x, y):
    """Index of the obstacle whose surface is nearest ``(x, y)`` (discs, then walls)."""
    best, hit = math.inf, -1
    for i in range(obs.count + obs.n_walls):
        d = surface_distance(obs, i, x, y)
        if d < best:
            best, hit = d, i
    return hit


@jit
def cell_keys(xs, ys, ths, n, cell_xy, cell_theta):
    """One int64 per state of the first ``n``: its cell ``(x, y, theta)``, packed."""
    keys = np.empty(n, dtype=np.int64)
    half = 1 << (CELL_KEY_BITS - 1)
    mask = (1 << CELL_KEY_BITS) - 1
    for s in range(n):
        ix = (int(math.floor(xs[s] / cell_xy)) + half) & mask
        iy = (int(math.floor(ys[s] / cell_xy)) + half) & mask
        ih = int(math.floor((ths[s] + math.pi) / cell_theta)) & mask
        keys[s] = (ix << (2 * CELL_KEY_BITS)) | (iy << CELL_KEY_BITS) | ih
    return keys


@jit
def merge_cells(xs, ys, ths, n, cell_xy, cell_theta, out_x, out_y, out_th):
    """Keep one state per cell of the first ``n`` states (the first in cell order) in
    ``out_*``; returns how many were kept."""
    keys = cell_keys(xs, ys, ths, n, cell_xy, cell_theta)
    order = np.argsort(keys, kind="mergesort")
    kept = 0
    for j in range(n):
        s = order[j]
        if j > 0 and keys[s] == keys[order[j - 1]]:
            continue
        out_x[kept], out_y[kept], out_th[kept] = xs[s], ys[s], ths[s]
        kept += 1
    return kept


@jit_borrowing
def circling_clear(obs, x, y, theta, turn_radius, radius):
    """Whether the left or the right full turning circle from ``(x, y, theta)`` is clear."""
    return circle_clear(obs, x, y, theta, turn_radius, True, radius) or circle_clear(
        obs, x, y, theta, turn_radius, False, radius
    )


@jit_borrowing
def clear_at(obs, x, y, radius):
    """Whether a robot of ``radius`` at ``(x, y)`` touches none of the obstacles as placed."""
    return clearance(x, y, obs.x, obs.y, obs.radius, obs.count, obs.walls, obs.n_walls) > radius
