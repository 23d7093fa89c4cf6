"""Random placement of rigid bodies of discs without overlaps (sequential rejection).

Body ``b`` goes to the first of its random candidate positions that keeps all its
discs clear of the bodies placed before it and of the start and target; the
candidates come from the episode's NumPy generator, the checking from a numba
kernel (:func:`navexp.kernels.placement.place_sequential`).
"""

from __future__ import annotations

import numpy as np

from navexp.kernels.placement import place_sequential

CANDIDATES = 64  # positions drawn at once per body
MAX_DRAWS = 32  # draws per body before giving up: 2,048 positions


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
        reached = place_sequential(placed, cand, offsets, radii, start, keep_out,
                                   float(keep_out_radius), centres)  # fmt: skip
        stuck = stuck + 1 if reached == placed else 0
        if stuck >= MAX_DRAWS:
            raise CrowdTooDense(placed, n)
        placed = reached
    return centres
