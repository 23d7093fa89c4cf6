"""Sequential rejection placement of rigid bodies of discs (the scenario samplers' hot loop)."""

import math

from navexp.kernels.jit import jit


@jit
def place_sequential(first, candidates, offsets, radii, start, keep_out, keep_out_radius, centres):
    """Place bodies ``first, first + 1, ...`` at their first clear candidate position.

    Parameters
    ----------
    first : int
        Bodies before ``first`` are already in ``centres``.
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
        The first body that found no clear candidate (``n`` when all are placed).
    """
    n = centres.shape[0]
    for b in range(first, n):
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
    return n
