"""Random placement of rigid bodies of discs without overlaps (sequential rejection).

Body ``b`` goes to the first of its random candidate positions that keeps all its
discs clear of the bodies placed before it and of the start and target; the
candidates come from the episode's NumPy generator, the checking from a numba
kernel (:func:`navexp.kernels.placement.place_sequential`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from navexp.kernels.jit import jit

CANDIDATES = 64  # positions drawn at once per body
MAX_DRAWS = 32  # draws per body before giving up: 2,048 positions
BLOCK = 1024  # bodies per kernel call, so that Ctrl-C is answered between calls
CLEAR_FACTOR = 1.0 + 1e-9  # squared distances this much above reach^2 are surely clear
CLEAR_MIN = 1e-100  # m: below this reach the squares could underflow; hypot decides
MAX_CELLS = 256  # grid cells along each axis at most


class CrowdTooDense(ValueError):
    """Raised when not all bodies fit; ``placed`` says how many did."""

    def __init__(self, placed: int, wanted: int) -> None:
        super().__init__(f"placed {placed} of {wanted} obstacles without overlaps")
        self.placed = placed
        self.wanted = wanted


def place_bodies(
    rng: np.random.Generator,
    offsets: np.ndarray,
    radii: np.ndarray,
    start: np.ndarray,
    bounds: tuple[float, float, float, float],
    keep_out: np.ndarray,
    keep_out_radius: float,
) -> np.ndarray:
    """Centres for bodies so that no two bodies' discs overlap.

    Parameters
    ----------
    rng : numpy.random.Generator
    offsets : ndarray, shape (D, 2)
        The discs of all bodies: disc ``k`` lies at its body's centre plus ``offsets[k]``, m.
    radii : ndarray, shape (D,)
        Their radii, m.
    start : ndarray of int, shape (n + 1,)
        Body ``b``'s discs are rows ``start[b]:start[b + 1]``.
    bounds : tuple
        ``(x_min, x_max, y_min, y_max)`` of the centres, m.
    keep_out : ndarray, shape (P, 2)
        Points (start, target) that no disc may come within ``keep_out_radius`` of.
    keep_out_radius : float
        m.

    Returns
    -------
    ndarray, shape (n, 2)
        The bodies' centres, in order.

    Raises
    ------
    CrowdTooDense
        When a body finds no clear position in ``CANDIDATES * MAX_DRAWS`` tries.
    """
    n = len(start) - 1
    centres = np.zeros((n, 2))
    if n == 0:
        return centres
    x_min, x_max, y_min, y_max = bounds
    offsets = np.ascontiguousarray(offsets, dtype=np.float64).reshape(-1, 2)
    radii = np.ascontiguousarray(radii, dtype=np.float64)
    start = np.ascontiguousarray(start, dtype=np.int64)
    keep_out = np.ascontiguousarray(keep_out, dtype=np.float64).reshape(-1, 2)
    grid = DiscGrid.over(bounds, offsets, radii)
    placed, stuck = 0, 0
    while placed < n:
        cand_x = rng.uniform(x_min, x_max, (n - placed, CANDIDATES))  # bodies placed, ...
        cand_y = rng.uniform(y_min, y_max, (n - placed, CANDIDATES))
        reached = placed
        while True:  # as one call over all bodies, in blocks (huge crowds take minutes)
            stop = min(reached + BLOCK, n)
            got = _place_sequential(
                reached,
                stop,
                placed,
                cand_x,
                cand_y,
                offsets,
                radii,
                start,
                keep_out,
                float(keep_out_radius),
                centres,
                *grid,
            )
            if got < stop or stop == n:
                reached = got
                break
            reached = got
        stuck = stuck + 1 if reached == placed else 0
        if stuck >= MAX_DRAWS:
            raise CrowdTooDense(placed, n)
        placed = reached
    return centres


class DiscGrid(NamedTuple):
    """The discs placed so far, by cell of a uniform grid: a disc can overlap only discs
    in the cells within ``radius + largest radius`` of it, so a candidate is checked
    against those alone. Which discs overlap is decided as without the grid (the
    same test on the same pairs, the rest surely apart); only the work is less."""

    origin: np.ndarray  # (2,) m, the lower-left corner of cell (0, 0)
    cell: float  # m, cell side
    shape: np.ndarray  # (2,) int64, cells along x and y (positions beyond are clamped)
    head: np.ndarray  # (cells,) int64, a disc in the cell, -1 if none
    next: np.ndarray  # (D,) int64, the next disc in its cell, -1 if none
    x: np.ndarray  # (D,) m, each placed disc's centre
    y: np.ndarray  # (D,) m
    largest: float  # m, the largest radius

    @classmethod
    def over(cls, bounds, offsets: np.ndarray, radii: np.ndarray) -> DiscGrid:
        """An empty grid for the discs ``offsets, radii`` of bodies centred in ``bounds``."""
        x_min, x_max, y_min, y_max = bounds
        reach = float(np.abs(offsets).max(initial=0.0)) + float(radii.max(initial=0.0))
        lo = np.array([x_min - reach, y_min - reach])
        extent = np.array([x_max - x_min, y_max - y_min]) + 2.0 * reach
        largest = float(radii.max(initial=0.0))
        cell = max(2.0 * largest, float(extent.max()) / MAX_CELLS, 1e-9)
        shape = np.clip(np.ceil(extent / cell), 1, MAX_CELLS).astype(np.int64)
        d = len(radii)
        return cls(
            lo,
            cell,
            shape,
            np.full(int(shape[0] * shape[1]), -1, dtype=np.int64),
            np.full(d, -1, dtype=np.int64),
            np.zeros(d),
            np.zeros(d),
            largest,
        )


@jit
def _cell(grid_origin, grid_cell, grid_shape, axis, value):
    """The cell index of ``value`` (m) along ``axis``, clamped to the grid."""
    i = int(math.floor((value - grid_origin[axis]) / grid_cell))
    return min(max(i, 0), grid_shape[axis] - 1)


@jit
def _overlaps_placed(mx, my, r, radii, origin, cell, shape, head, nxt, px, py, largest):
    """Whether the disc ``(mx, my, r)`` overlaps a placed disc (``hypot < r + r_k``)."""
    span = r + largest
    i_lo = _cell(origin, cell, shape, 0, mx - span)
    i_hi = _cell(origin, cell, shape, 0, mx + span)
    j_lo = _cell(origin, cell, shape, 1, my - span)
    j_hi = _cell(origin, cell, shape, 1, my + span)
    for i in range(i_lo, i_hi + 1):
        for j in range(j_lo, j_hi + 1):
            k = head[i * shape[1] + j]
            while k >= 0:
                dx = mx - px[k]
                dy = my - py[k]
                reach = r + radii[k]
                if not (reach > CLEAR_MIN and dx * dx + dy * dy > reach * reach * CLEAR_FACTOR):
                    if math.hypot(dx, dy) < reach:
                        return True
                k = nxt[k]
    return False


@jit
def _place_sequential(
    first,
    last,
    drawn,
    cand_x,
    cand_y,
    offsets,
    radii,
    start,
    keep_out,
    keep_out_radius,
    centres,
    origin,
    cell,
    shape,
    head,
    nxt,
    px,
    py,
    largest,
):
    """Place bodies ``first, ..., last - 1`` at their first clear candidate position.

    Parameters
    ----------
    first : int
        Bodies before ``first`` are already in ``centres`` (and in the grid).
    last : int
        One past the last body to place in this call.
    drawn : int
        The first body with candidates in ``cand_x, cand_y``.
    cand_x, cand_y : ndarray, shape (n - drawn, C)
        Candidate centres of bodies ``drawn, ...``, tried in order.
    offsets : ndarray, shape (D, 2)
        Member discs' offsets from their body's centre (members of body ``b`` are
        rows ``start[b]:start[b + 1]``).
    radii : ndarray, shape (D,)
    start : ndarray of int, shape (n + 1,)
    keep_out : ndarray, shape (P, 2)
        Points no disc may come within ``keep_out_radius`` of.
    keep_out_radius : float
    centres : ndarray, shape (n, 2)
        Output.
    origin, cell, shape, head, nxt, px, py, largest
        The fields of the :class:`DiscGrid` of the bodies placed so far (updated).

    Returns
    -------
    int
        The first body that found no clear candidate (``last`` when all are placed).
    """
    for b in range(first, last):
        placed = False
        for c in range(cand_x.shape[1]):
            cx = cand_x[b - drawn, c]
            cy = cand_y[b - drawn, c]
            ok = True
            for m in range(start[b], start[b + 1]):
                mx = cx + offsets[m, 0]
                my = cy + offsets[m, 1]
                for p in range(keep_out.shape[0]):
                    if (
                        math.hypot(mx - keep_out[p, 0], my - keep_out[p, 1]) - radii[m]
                        < keep_out_radius
                    ):
                        ok = False
                        break
                if not ok:
                    break
                if _overlaps_placed(
                    mx, my, radii[m], radii, origin, cell, shape, head, nxt, px, py, largest
                ):
                    ok = False
                    break
            if ok:
                centres[b, 0] = cx
                centres[b, 1] = cy
                for m in range(start[b], start[b + 1]):  # into the grid
                    px[m] = cx + offsets[m, 0]
                    py[m] = cy + offsets[m, 1]
                    i = _cell(origin, cell, shape, 0, px[m])
                    j = _cell(origin, cell, shape, 1, py[m])
                    nxt[m] = head[i * shape[1] + j]
                    head[i * shape[1] + j] = m
                placed = True
                break
        if not placed:
            return b
    return last
