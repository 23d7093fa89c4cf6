"""Random placement of rigid bodies of discs without overlaps (rejection sampling)."""

from __future__ import annotations

import numpy as np

CANDIDATES_PER_TRY = 64
MAX_TRIES = 32  # per body: 2,048 candidate positions before giving up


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
        When a body finds no free position.
    """
    x_min, x_max, y_min, y_max = bounds
    placed_xy = np.zeros((0, 2))
    placed_r = np.zeros(0)
    centres = np.zeros((len(bodies), 2))
    for b, (offsets, radii) in enumerate(bodies):
        for _ in range(MAX_TRIES):
            cand = np.column_stack(
                [
                    rng.uniform(x_min, x_max, CANDIDATES_PER_TRY),
                    rng.uniform(y_min, y_max, CANDIDATES_PER_TRY),
                ]
            )
            # member discs of every candidate: (C, n, 2)
            members = cand[:, None, :] + offsets[None, :, :]
            ok = np.ones(CANDIDATES_PER_TRY, dtype=bool)
            if keep_out.size:
                gap = np.linalg.norm(members[:, :, None, :] - keep_out[None, None], axis=-1)
                ok &= (gap - radii[None, :, None] >= keep_out_radius).all(axis=(1, 2))
            if placed_r.size:
                gap = np.linalg.norm(members[:, :, None, :] - placed_xy[None, None], axis=-1)
                ok &= (gap >= radii[None, :, None] + placed_r[None, None, :]).all(axis=(1, 2))
            hit = np.flatnonzero(ok)
            if hit.size:
                centres[b] = cand[hit[0]]
                placed_xy = np.vstack([placed_xy, members[hit[0]]])
                placed_r = np.concatenate([placed_r, radii])
                break
        else:
            raise CrowdTooDense(b, len(bodies))
    return centres
