"""Static walls shared by the synthetic scenarios (``scenario.walls``)."""

from __future__ import annotations

import numpy as np


def wall_segments(kind: str, length: float, width: float, clearance: float) -> np.ndarray:
    """Wall segments ``(x0, y0, x1, y1)`` of a layout, m.

    Parameters
    ----------
    kind : {"none", "corridor"}
        ``corridor``: two walls along ``y = +-(width/2 + clearance)`` from
        ``x = -2`` to ``length + 2``.
    length, width : float
        The obstacle region, m.
    clearance : float
        Distance of the walls beyond the region edge (the largest obstacle
        radius, so that reflecting discs never cross a wall), m.
    """
    if kind == "none":
        return np.zeros((0, 4))
    if kind == "corridor":
        y = 0.5 * width + clearance
        return np.array([[-2.0, y, length + 2.0, y], [-2.0, -y, length + 2.0, -y]])
    raise ValueError(f"scenario.walls={kind!r}: must be one of none, corridor")


DEFAULT_WALL_DISC_SPACING = 0.25  # m, for controllers without a wall_disc_radius


def wall_disc_spacing(controller) -> float:
    """The spacing of the discs a run's walls are sampled into (:func:`wall_discs`): the
    controller's ``wall_disc_radius`` where it has one (VO), else 0.25 m."""
    return getattr(controller, "wall_disc_radius", DEFAULT_WALL_DISC_SPACING)


def wall_disc_count(walls: np.ndarray, spacing: float) -> float:
    """How many discs :func:`wall_discs` samples, without sampling them (for estimates)."""
    lengths = np.hypot(walls[:, 2] - walls[:, 0], walls[:, 3] - walls[:, 1])
    return float(np.sum(np.maximum(np.ceil(lengths / spacing), 1.0) + 1.0)) if len(walls) else 0.0


def wall_discs(walls: np.ndarray, spacing: float) -> np.ndarray:
    """Centres of discs sampled along each wall every ``spacing`` m (for the VO baseline)."""
    points = []
    for x0, y0, x1, y1 in walls:
        n = max(int(np.ceil(np.hypot(x1 - x0, y1 - y0) / spacing)), 1)
        s = np.linspace(0.0, 1.0, n + 1)
        points.append(np.column_stack([x0 + s * (x1 - x0), y0 + s * (y1 - y0)]))
    return np.vstack(points) if points else np.zeros((0, 2))
