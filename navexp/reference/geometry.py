"""Plain-NumPy reference of the shared geometry: angles, Dubins steps (exact and by fine
Euler integration), the range scan and clearances, by brute force."""

from __future__ import annotations

import math

import numpy as np


def wrap(a):
    """Wrap angles to (-pi, pi]."""
    w = np.mod(np.asarray(a, dtype=float) + np.pi, 2 * np.pi) - np.pi
    return np.where(w <= -np.pi, np.pi, w)


def dubins_euler(x, y, theta, u, speed, dt, substeps=20000):
    """Dubins step by fine explicit Euler integration (the exact step's reference)."""
    h = dt / substeps
    for _ in range(substeps):
        x += speed * math.cos(theta) * h
        y += speed * math.sin(theta) * h
        theta += u * h
    return x, y, float(wrap(theta))


def scan(x, y, theta, offsets, max_range, discs, walls):
    """Ranges by intersecting every beam with every disc and segment (no culling).

    Parameters
    ----------
    discs : ndarray, shape (n, 3)
        ``cx, cy, r``.
    walls : ndarray, shape (m, 4)
        ``x0, y0, x1, y1``.
    """
    phi = theta + np.asarray(offsets)
    d = np.column_stack([np.cos(phi), np.sin(phi)])  # (K, 2)
    best = np.full(len(phi), float(max_range))
    discs = np.asarray(discs, dtype=float).reshape(-1, 3)
    if len(discs):
        m = discs[:, :2] - [x, y]  # (n, 2)
        b = d @ m.T  # (K, n)
        c = (m**2).sum(axis=1) - discs[:, 2] ** 2  # (n,)
        disc = b**2 - c
        with np.errstate(invalid="ignore"):
            t = b - np.sqrt(disc)
        hit = (disc >= 0) & (b > 0)
        t = np.where(hit, t, np.inf)
        t = np.where(c[None, :] <= 0, 0.0, t)
        best = np.minimum(best, t.min(axis=1))
    walls = np.asarray(walls, dtype=float).reshape(-1, 4)
    for x0, y0, x1, y1 in walls:
        ex, ey = x1 - x0, y1 - y0
        denom = d[:, 0] * ey - d[:, 1] * ex
        wx, wy = x0 - x, y0 - y
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t = (wx * ey - wy * ex) / denom
            s = (wx * d[:, 1] - wy * d[:, 0]) / denom
        ok = (denom != 0) & (t >= 0) & (s >= 0) & (s <= 1)
        best = np.minimum(best, np.where(ok, t, np.inf))
    return best


def point_segment_distance(p, a, b):
    """Distances from points ``p`` (..., 2) to the segment ``[a, b]``."""
    p = np.asarray(p, dtype=float)
    e = np.asarray(b, dtype=float) - a
    len2 = float(e @ e)
    s = np.zeros(p.shape[:-1]) if len2 == 0 else np.clip(((p - a) @ e) / len2, 0, 1)
    return np.linalg.norm(a + s[..., None] * e - p, axis=-1)


def clearance(x, y, discs, walls):
    """True distance to the nearest obstacle point, >= 0."""
    d = [np.inf]
    discs = np.asarray(discs, dtype=float).reshape(-1, 3)
    if len(discs):
        d.append((np.hypot(discs[:, 0] - x, discs[:, 1] - y) - discs[:, 2]).min())
    for w in np.asarray(walls, dtype=float).reshape(-1, 4):
        d.append(float(point_segment_distance([x, y], w[:2], w[2:])))
    return max(min(d), 0.0)


def dubins_exact(x, y, theta, u, speed, dt):
    """Closed-form Dubins step (same formula as the kernel, NumPy scalars)."""
    if abs(u) < 1e-9:
        return x + speed * dt * math.cos(theta), y + speed * dt * math.sin(theta), theta
    t1 = theta + u * dt
    return (
        x + speed / u * (math.sin(t1) - math.sin(theta)),
        y - speed / u * (math.cos(t1) - math.cos(theta)),
        float(wrap(t1)),
    )


def path_min_distance(x, y, theta, u, speed, dt, point, samples=20001):
    """Smallest distance from ``point`` to one Dubins step's path, by dense sampling."""
    t = np.linspace(0.0, dt, samples)
    if abs(u) < 1e-9:
        px, py = x + speed * t * np.cos(theta), y + speed * t * np.sin(theta)
    else:
        px = x + speed / u * (np.sin(theta + u * t) - np.sin(theta))
        py = y - speed / u * (np.cos(theta + u * t) - np.cos(theta))
    return float(np.hypot(px - point[0], py - point[1]).min())


def arc_points(x, y, theta, u, speed, taus):
    """Robot positions ``taus`` s into one Dubins step (closed form, vectorised)."""
    taus = np.asarray(taus, dtype=float)
    if abs(u) < 1e-9:
        return x + speed * taus * np.cos(theta), y + speed * taus * np.sin(theta)
    return (
        x + speed / u * (np.sin(theta + u * taus) - np.sin(theta)),
        y - speed / u * (np.cos(theta + u * taus) - np.cos(theta)),
    )
