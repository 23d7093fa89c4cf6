"""Plain-NumPy reference of a whole episode of a linear-motion scenario: events between
sampling times by dense sampling of each period."""

from __future__ import annotations

import math

import numpy as np

from navexp.kernels import records as P
from navexp.reference.geometry import arc_points, clearance, dubins_exact, point_segment_distance
from navexp.reference.laws import reference_law
from navexp.run_config import max_steps


def member_discs(t, anchors, discs, group):
    """Member discs ``x, y, vx, vy, r`` at time ``t`` from anchors and jitter."""
    a = anchors[group]
    arg = discs[:, P.D_FREQ] * t + discs[:, P.D_PHASE]
    amp = discs[:, P.D_AMP]
    return np.column_stack(
        [
            a[:, P.A_X] + discs[:, P.D_OFF_X] + amp * np.cos(arg),
            a[:, P.A_Y] + discs[:, P.D_OFF_Y] + amp * np.sin(arg),
            a[:, P.A_VX] - amp * discs[:, P.D_FREQ] * np.sin(arg),
            a[:, P.A_VY] + amp * discs[:, P.D_FREQ] * np.cos(arg),
            discs[:, P.D_RADIUS],
        ]
    )


def advance_anchors(anchors, dt, bounds):
    """Anchors one period later, reflecting off the region edges."""
    out = anchors.copy()
    x_min, x_max, y_min, y_max = bounds
    for pos, vel, lo, hi in ((P.A_X, P.A_VX, x_min, x_max), (P.A_Y, P.A_VY, y_min, y_max)):
        p = out[:, pos] + out[:, vel] * dt
        low, high = p < lo, p > hi
        p = np.where(low, 2 * lo - p, np.where(high, 2 * hi - p, p))
        out[:, pos] = p
        out[:, vel] = np.where(low | high, -out[:, vel], out[:, vel])
    return out


def period_gaps(sample, anchors, t, pose, u, speed, radius, bounds, taus):
    """The smallest gap (m) between robot and obstacles at each of ``taus`` in the period
    that begins at ``t``: anchors moved linearly with reflection, members jittering."""
    rx, ry = arc_points(*pose, u, speed, taus)
    gaps = np.full(len(taus), np.inf)
    if len(sample.discs):
        moved = np.repeat(anchors[None], len(taus), axis=0)
        for pos, vel, lo, hi in ((P.A_X, P.A_VX, *bounds[:2]), (P.A_Y, P.A_VY, *bounds[2:])):
            p = anchors[:, pos][None] + anchors[:, vel][None] * taus[:, None]
            moved[:, :, pos] = np.where(p < lo, 2 * lo - p, np.where(p > hi, 2 * hi - p, p))
        discs, a = sample.discs, moved[:, sample.disc_group]  # (T, D, N_ANCHOR)
        arg = discs[:, P.D_FREQ] * (t + taus)[:, None] + discs[:, P.D_PHASE]
        mx = a[:, :, P.A_X] + discs[:, P.D_OFF_X] + discs[:, P.D_AMP] * np.cos(arg)
        my = a[:, :, P.A_Y] + discs[:, P.D_OFF_Y] + discs[:, P.D_AMP] * np.sin(arg)
        dist = np.hypot(rx[:, None] - mx, ry[:, None] - my) - discs[:, P.D_RADIUS]
        gaps = dist.min(axis=1) - radius
    for w in np.asarray(sample.walls, dtype=float).reshape(-1, 4):
        points = np.column_stack([rx, ry])
        gaps = np.minimum(gaps, point_segment_distance(points, w[:2], w[2:]) - radius)
    return gaps


def run_episode(cfg, sample, bounds, samples=2001):
    """One episode of a linear-motion scenario with the controller's NumPy law
    (:func:`reference_law`), member discs as VO shapes, no noise.

    Events between sampling times by dense sampling of each period (``samples``
    times): the first sampled contact and the first sampled target entry, the
    earlier one wins.

    Returns
    -------
    dict
        ``outcome`` (kernel code), ``steps``, ``min_clearance`` and the
        trajectory ``xy`` (steps + 1, 2).
    """
    c, r = cfg.controller, cfg.robot
    dt = cfg.sim.dt
    taus = np.linspace(0.0, dt, samples)
    x, y, theta, tx, ty = sample.pose
    anchors = sample.anchors.copy()
    outcome, steps, min_clear, xy = P.OUTCOME_TIMEOUT, 0, math.inf, [(x, y)]
    reached = False
    memory: dict = {}  # what the law keeps between periods (keep_side's commitment)
    law = reference_law(c.name)
    for step in range(max_steps(cfg) + 1):
        discs = member_discs(step * dt, anchors, sample.discs, sample.disc_group)
        d = clearance(x, y, discs[:, [0, 1, 4]], sample.walls)
        if reached:
            outcome = P.OUTCOME_SUCCESS
            break
        min_clear = min(min_clear, d)
        if d <= r.radius:
            outcome = P.OUTCOME_COLLISION
            break
        if math.hypot(tx - x, ty - y) <= cfg.scenario.target_radius:
            outcome = P.OUTCOME_SUCCESS
            break
        if step == max_steps(cfg):
            break
        u = law(cfg, x, y, theta, (tx, ty), discs, sample.walls, memory)
        rx, ry = arc_points(x, y, theta, u, r.speed, taus)
        inside = np.flatnonzero(np.hypot(rx - tx, ry - ty) <= cfg.scenario.target_radius)
        gaps = period_gaps(
            sample, anchors, step * dt, (x, y, theta), u, r.speed, r.radius, bounds, taus
        )
        touching = np.flatnonzero(gaps <= 0.0)
        reached = inside.size > 0
        steps += 1
        if touching.size and (not reached or touching[0] < inside[0]):
            outcome = P.OUTCOME_COLLISION
            min_clear = min(min_clear, r.radius + gaps[touching[0]])
            break
        x, y, theta = dubins_exact(x, y, theta, u, r.speed, dt)
        anchors = advance_anchors(anchors, dt, bounds)
        xy.append((x, y))
    return {"outcome": outcome, "steps": steps, "min_clearance": min_clear, "xy": np.array(xy)}
