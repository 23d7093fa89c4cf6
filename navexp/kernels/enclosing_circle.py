"""The smallest circle that holds a few discs: how the velocity-obstacle baseline sees a
group (:mod:`navexp.kernels.controllers.velocity_obstacle`, ``shape = enclosing``).

The minimal enclosing circle of discs touches one, two or three of them from inside;
:func:`enclosing_circle` tries every such circle (groups have 2-6 discs). The circle
internally tangent to three discs is Apollonius' problem, solved as two linear
equations and a quadratic in the radius.
"""

import math

from navexp.kernels.jit import jit, jit_borrowing


@jit
def _encloses(xs, ys, rs, start, stop, cx, cy, r):
    for m in range(start, stop):
        if math.hypot(xs[m] - cx, ys[m] - cy) + rs[m] > r * (1.0 + 1e-12) + 1e-12:
            return False
    return True


@jit_borrowing
def _circle_touching_three(xs, ys, rs, i, j, k):
    """Circle internally tangent to discs i, j, k (Apollonius): ``(cx, cy, r)`` or r = inf."""
    # 2 (c_n - c_i) . x - 2 (r_n - r_i) R = |c_n|^2 - |c_i|^2 - r_n^2 + r_i^2, n = j, k
    a1, b1, e1 = 2 * (xs[j] - xs[i]), 2 * (ys[j] - ys[i]), -2 * (rs[j] - rs[i])
    a2, b2, e2 = 2 * (xs[k] - xs[i]), 2 * (ys[k] - ys[i]), -2 * (rs[k] - rs[i])
    n_i = xs[i] ** 2 + ys[i] ** 2 - rs[i] ** 2
    f1 = xs[j] ** 2 + ys[j] ** 2 - rs[j] ** 2 - n_i
    f2 = xs[k] ** 2 + ys[k] ** 2 - rs[k] ** 2 - n_i
    det = a1 * b2 - a2 * b1
    if abs(det) < 1e-12:
        return 0.0, 0.0, math.inf
    # x = px + qx R, y = py + qy R
    px = (f1 * b2 - f2 * b1) / det
    py = (a1 * f2 - a2 * f1) / det
    qx = (-e1 * b2 + e2 * b1) / det
    qy = (-a1 * e2 + a2 * e1) / det
    # |x - c_i|^2 = (R - r_i)^2
    dx, dy = px - xs[i], py - ys[i]
    qa = qx * qx + qy * qy - 1.0
    qb = 2.0 * (dx * qx + dy * qy + rs[i])
    qc = dx * dx + dy * dy - rs[i] * rs[i]
    best = math.inf
    if abs(qa) < 1e-12:
        if abs(qb) > 1e-12:
            best = -qc / qb
    else:
        disc = qb * qb - 4.0 * qa * qc
        if disc >= 0.0:
            for root in ((-qb - math.sqrt(disc)) / (2 * qa), (-qb + math.sqrt(disc)) / (2 * qa)):
                if root >= max(rs[i], rs[j], rs[k]) and root < best:
                    best = root
    if best == math.inf or best < max(rs[i], rs[j], rs[k]):
        return 0.0, 0.0, math.inf
    return px + qx * best, py + qy * best, best


@jit_borrowing
def enclosing_circle(xs, ys, rs, start, stop):
    """Minimal circle containing the discs ``start:stop``, ``(cx, cy, r)``.

    Exhaustive over the circles that touch one, two or three of the discs from
    inside (the minimal one is among them); groups are small (2-6 discs).
    """
    best_x, best_y, best_r = 0.0, 0.0, math.inf
    for i in range(start, stop):
        if rs[i] < best_r and _encloses(xs, ys, rs, start, stop, xs[i], ys[i], rs[i]):
            best_x, best_y, best_r = xs[i], ys[i], rs[i]
        for j in range(i + 1, stop):
            dist = math.hypot(xs[j] - xs[i], ys[j] - ys[i])
            r = 0.5 * (dist + rs[i] + rs[j])
            if dist > 0.0 and r < best_r:
                cx = xs[i] + (r - rs[i]) * (xs[j] - xs[i]) / dist
                cy = ys[i] + (r - rs[i]) * (ys[j] - ys[i]) / dist
                if _encloses(xs, ys, rs, start, stop, cx, cy, r):
                    best_x, best_y, best_r = cx, cy, r
            for k in range(j + 1, stop):
                cx, cy, r = _circle_touching_three(xs, ys, rs, i, j, k)
                if r < best_r and _encloses(xs, ys, rs, start, stop, cx, cy, r):
                    best_x, best_y, best_r = cx, cy, r
    if best_r == math.inf:  # degenerate input: fall back to the circle around the centroid
        n = stop - start
        best_x = sum(xs[start:stop]) / n
        best_y = sum(ys[start:stop]) / n
        best_r = 0.0
        for m in range(start, stop):
            best_r = max(best_r, math.hypot(xs[m] - best_x, ys[m] - best_y) + rs[m])
    return best_x, best_y, best_r
