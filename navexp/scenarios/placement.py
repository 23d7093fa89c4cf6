"""Random placement of rigid bodies of discs without overlaps (sequential rejection).

Body ``b`` goes to the first of its random candidate positions that keeps all its
discs clear of the bodies placed before it and of the start and target; the
candidates come from the episode's NumPy generator, the checking from a numba
kernel (:func:`navexp.kernels.placement.place_sequential`).
"""

from __future__ import annotations

import math

import numpy as np

from navexp.kernels.jit import jit

CANDIDATES = 64  # positions drawn at once per body
MAX_DRAWS = 32  # draws per body before giving up: 2,048 positions
BLOCK = 64  # bodies per kernel call, so that Ctrl-C is answered between calls


class CrowdTooDense(ValueError):
    """Raised when not all bodies fit; ``placed`` says how many did."""

    def __init__(self, placed: int, wanted: int) -> None:
        super().__init__(f"placed {placed} of {wanted} obstacles without overlaps")
        self.placed = placed
        self.wanted = wanted


def place_bodies(
    rng: np.random.Generator,
    bodies: list[tuple[np.ndarray, np.ndarray]],
    bounds: tuple[float, float, float, float],
    keep_out: np.ndarray,
    keep_out_radius: float,
) -> np.ndarray:
    """Centres for bodies so that no two bodies' discs overlap.

    Parameters
    ----------
    rng : numpy.random.Generator
    bodies : list of (offsets, radii)
        Each body is discs at ``centre + offsets[k]`` (shape (n, 2)) with ``radii`` (n,), m.
    bounds : tuple
        ``(x_min, x_max, y_min, y_max)`` of the centres, m.
    keep_out : ndarray, shape (P, 2)
        Points (start, target) that no disc may come within ``keep_out_radius`` of.
    keep_out_radius : float
        m.

    Returns
    -------
    ndarray, shape (len(bodies), 2)
        The centres, in the order of ``bodies``.

    Raises
    ------
    CrowdTooDense
        When a body finds no clear position in ``CANDIDATES * MAX_DRAWS`` tries.
    """
    n = len(bodies)
    centres = np.zeros((n, 2))
    if n == 0:
        return centres
    x_min, x_max, y_min, y_max = bounds
    offsets = np.ascontiguousarray(np.vstack([o for o, _ in bodies]), dtype=np.float64)
    radii = np.concatenate([r for _, r in bodies]).astype(np.float64)
    start = np.concatenate([[0], np.cumsum([len(r) for _, r in bodies])]).astype(np.int64)
    keep_out = np.ascontiguousarray(keep_out, dtype=np.float64).reshape(-1, 2)
    placed, stuck = 0, 0
    while placed < n:
        cand = np.empty((n, CANDIDATES, 2))
        cand[placed:, :, 0] = rng.uniform(x_min, x_max, (n - placed, CANDIDATES))
        cand[placed:, :, 1] = rng.uniform(y_min, y_max, (n - placed, CANDIDATES))
        reached = placed
        while True:  # as one call over all bodies, in blocks (huge crowds take minutes)
            stop = min(reached + BLOCK, n)
            got = _place_sequential(
                reached,
                stop,
                cand,
                offsets,
                radii,
                start,
                keep_out,
                float(keep_out_radius),
                centres,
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


@jit
def _place_sequential(
    first, last, candidates, offsets, radii, start, keep_out, keep_out_radius, centres
):
    """Place bodies ``first, ..., last - 1`` at their first clear candidate position.

    Parameters
    ----------
    first : int
        Bodies before ``first`` are already in ``centres``.
    last : int
        One past the last body to place in this call.
    candidates : ndarray, shape (n, C, 2)
        Candidate centres of each body, tried in order.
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

    Returns
    -------
    int
        The first body that found no clear candidate (``last`` when all are placed).
    """
    for b in range(first, last):
        placed = False
        for c in range(candidates.shape[1]):
            cx = candidates[b, c, 0]
            cy = candidates[b, c, 1]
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
                for q in range(b):
                    for k in range(start[q], start[q + 1]):
                        kx = centres[q, 0] + offsets[k, 0]
                        ky = centres[q, 1] + offsets[k, 1]
                        if math.hypot(mx - kx, my - ky) < radii[m] + radii[k]:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if ok:
                centres[b, 0] = cx
                centres[b, 1] = cy
                placed = True
                break
        if not placed:
            return b
    return last
