"""Random placement of rigid bodies of discs without overlaps (sequential rejection).

Body ``b`` goes to the first of its random candidate positions that keeps all its
discs clear of the bodies placed before it and of the start and target; the
candidates are the episode's NumPy generator's draws, the checking a numba
kernel's (``_place_sequential``). Most bodies fit at their first few candidates,
so the kernel computes only the candidates it tries, from the generator's PCG64
stream (:mod:`navexp.kernels.pcg64`), and the generator is then moved on as if it
had drawn them all: the centres and every later draw are as before.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from navexp.kernels import pcg64
from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.pcg64 import skip_draws, skip_words, stream_of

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
    stream = stream_of(rng)
    doubles = 0  # numbers drawn from the stream, as the generator would have
    x_range, y_range = float(x_max) - float(x_min), float(y_max) - float(y_min)
    placed, stuck = 0, 0
    while placed < n:
        rows = n - placed  # bodies placed, ..., n - 1 get CANDIDATES positions, x then y
        reached = placed
        while True:  # as one call over all bodies, in blocks (huge crowds take minutes)
            stop = min(reached + BLOCK, n)
            got = _place_sequential(
                reached,
                stop,
                placed,
                stream,
                float(x_min),
                x_range,
                float(y_min),
                y_range,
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
        doubles += 2 * rows * CANDIDATES  # as if all had been drawn
        stuck = stuck + 1 if reached == placed else 0
        if stuck >= MAX_DRAWS:
            skip_draws(rng, doubles)
            raise CrowdTooDense(placed, n)
        if reached < n:
            skip_words(stream, 2 * rows * CANDIDATES)
        placed = reached
    skip_draws(rng, doubles)
    return centres


@jit
def place_stream(
    words, x_min, x_max, y_min, y_max, offsets, radii, start, keep_out, keep_out_radius, centres
):
    """:func:`place_bodies` in one kernel call (for crowds of at most ``BLOCK`` bodies),
    from the PCG64 stream ``words`` (``pcg64.stream_of``; not moved) into ``centres``.

    Returns
    -------
    placed : int
        Bodies placed: all of them, unless one found no clear position.
    doubles : int
        The doubles the generator would have drawn (``place_bodies`` moves it on so).
    """
    n = start.shape[0] - 1
    if n == 0:
        return 0, 0
    grid = _empty_grid(x_min, x_max, y_min, y_max, offsets, radii)
    stream = words.copy()
    x_range, y_range = x_max - x_min, y_max - y_min
    doubles, placed, stuck = 0, 0, 0
    while placed < n:
        rows = n - placed
        reached = _place_sequential(
            placed,
            n,
            placed,
            stream,
            x_min,
            x_range,
            y_min,
            y_range,
            offsets,
            radii,
            start,
            keep_out,
            keep_out_radius,
            centres,
            *grid,
        )
        doubles += 2 * rows * CANDIDATES
        stuck = stuck + 1 if reached == placed else 0
        if stuck >= MAX_DRAWS:
            return placed, doubles
        if reached < n:
            skip_words(stream, 2 * rows * CANDIDATES)
        placed = reached
    return placed, doubles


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
        return cls(
            *_empty_grid(float(x_min), float(x_max), float(y_min), float(y_max), offsets, radii)
        )


@jit
def _empty_grid(x_min, x_max, y_min, y_max, offsets, radii):
    """The fields of an empty :class:`DiscGrid` (see :meth:`DiscGrid.over`)."""
    largest = 0.0
    for k in range(radii.shape[0]):
        largest = max(largest, radii[k])
    reach = largest
    for k in range(offsets.shape[0]):
        reach = max(reach, largest + max(abs(offsets[k, 0]), abs(offsets[k, 1])))
    width = x_max - x_min + 2.0 * reach
    height = y_max - y_min + 2.0 * reach
    cell = max(2.0 * largest, max(width, height) / MAX_CELLS, 1e-9)
    nx = min(max(math.ceil(width / cell), 1), MAX_CELLS)
    ny = min(max(math.ceil(height / cell), 1), MAX_CELLS)
    d = radii.shape[0]
    origin = np.array([x_min - reach, y_min - reach])
    shape = np.array([nx, ny], dtype=np.int64)
    return (
        origin,
        cell,
        shape,
        np.full(nx * ny, -1),
        np.full(d, -1),
        np.zeros(d),
        np.zeros(d),
        largest,
    )


@jit
def _cell(value, low, cell, count):
    """The index of the cell of ``value`` (m) on an axis of ``count`` cells of side
    ``cell`` from ``low``, clamped to the grid."""
    return min(max(int(math.floor((value - low) / cell)), 0), count - 1)


@jit
def _surely_apart(dx, dy, reach):
    """Whether points ``(dx, dy)`` apart are surely at least ``reach`` apart, from the
    squares (no ``hypot``); False when only ``hypot`` can tell."""
    return reach > CLEAR_MIN and dx * dx + dy * dy > reach * reach * CLEAR_FACTOR


@jit
def _overlaps_placed(mx, my, r, radii, origin, cell, shape, head, nxt, px, py, largest):
    """Whether the disc ``(mx, my, r)`` overlaps a placed disc (``hypot < r + r_k``)."""
    span = r + largest
    x_low, y_low, nx, ny = origin[0], origin[1], shape[0], shape[1]
    i_lo = _cell(mx - span, x_low, cell, nx)
    i_hi = _cell(mx + span, x_low, cell, nx)
    j_lo = _cell(my - span, y_low, cell, ny)
    j_hi = _cell(my + span, y_low, cell, ny)
    for i in range(i_lo, i_hi + 1):
        for j in range(j_lo, j_hi + 1):
            k = head[i * ny + j]
            while k >= 0:
                dx = mx - px[k]
                dy = my - py[k]
                reach = r + radii[k]
                if not _surely_apart(dx, dy, reach) and math.hypot(dx, dy) < reach:
                    return True
                k = nxt[k]
    return False


@jit_borrowing
def _place_sequential(
    first,
    last,
    drawn,
    stream,
    x_min,
    x_range,
    y_min,
    y_range,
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
        The first body of this draw: the stream from PCG64 ``stream`` holds
        ``CANDIDATES`` x positions of each body ``drawn, ..., n - 1``, then their y
        positions (as ``Generator.uniform(x_min, x_max, (n - drawn, CANDIDATES))``
        and the same for y would draw them); only those tried are computed.
    stream : ndarray of uint64, shape (4,)
        The PCG64 state before the draw, and its increment (``pcg64.stream_of``).
    x_min, x_range, y_min, y_range : float
        Candidates are ``x_min + x_range * u``, ``y_min + y_range * u``, m.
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
    s_hi, s_lo, inc_hi, inc_lo = stream[0], stream[1], stream[2], stream[3]
    rows = centres.shape[0] - drawn
    per_body = pcg64.stride(inc_hi, inc_lo, np.uint64(CANDIDATES))
    x_to_y = pcg64.stride(inc_hi, inc_lo, np.uint64(rows * CANDIDATES))
    bx_hi, bx_lo = pcg64.skip(s_hi, s_lo, inc_hi, inc_lo, np.uint64((first - drawn) * CANDIDATES))
    for b in range(first, last):
        placed = False
        x_hi, x_lo = bx_hi, bx_lo
        y_hi, y_lo = pcg64.moved(bx_hi, bx_lo, *x_to_y)
        bx_hi, bx_lo = pcg64.moved(bx_hi, bx_lo, *per_body)
        for _ in range(CANDIDATES):
            x_hi, x_lo = pcg64.step(x_hi, x_lo, inc_hi, inc_lo)
            y_hi, y_lo = pcg64.step(y_hi, y_lo, inc_hi, inc_lo)
            cx = x_min + x_range * pcg64.double(x_hi, x_lo)
            cy = y_min + y_range * pcg64.double(y_hi, y_lo)
            ok = True
            for m in range(start[b], start[b + 1]):
                mx = cx + offsets[m, 0]
                my = cy + offsets[m, 1]
                for p in range(keep_out.shape[0]):
                    dx = mx - keep_out[p, 0]
                    dy = my - keep_out[p, 1]
                    if (
                        not _surely_apart(dx, dy, keep_out_radius + radii[m])
                        and math.hypot(dx, dy) - radii[m] < keep_out_radius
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
                    i = _cell(px[m], origin[0], cell, shape[0])
                    j = _cell(py[m], origin[1], cell, shape[1])
                    nxt[m] = head[i * shape[1] + j]
                    head[i * shape[1] + j] = m
                placed = True
                break
        if not placed:
            return b
    return last
