"""Plain-NumPy reference of every kernel: the correctness oracle and the speed baseline.

Written for clarity, not speed: vectorised over beams, headings, candidates and
obstacles, a Python loop over steps, no culling. Tests check the numba kernels
against these functions; ``pipelines/benchmark.py`` times :func:`run_episode`
against the numba episode kernel.
"""

from __future__ import annotations

import math

import numpy as np

from navexp.config import effective_gain, max_steps
from navexp.kernels import records as P
from navexp.kernels.sensing import beam_offsets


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


def blocked_headings(ranges, offsets, max_range, look_ahead, d_safe, headings=None):
    """Blocked headings by a direct check of every heading against every return point.

    Heading ``j`` is blocked if its look-ahead segment of length ``look_ahead``
    passes within ``d_safe`` of a return point, or if a point within ``d_safe``
    lies less than 90 degrees off it. ``headings`` (rad, relative to the robot's
    heading) default to the grid of beam ``offsets``.
    """
    ranges = np.asarray(ranges)
    offsets = np.asarray(offsets)
    headings = offsets if headings is None else np.atleast_1d(np.asarray(headings, dtype=float))
    ret = ranges < max_range
    pts = np.column_stack([ranges * np.cos(offsets), ranges * np.sin(offsets)])[ret]  # robot frame
    rho = ranges[ret]
    heading = np.column_stack([np.cos(headings), np.sin(headings)])  # (J, 2)
    s = np.clip(heading @ pts.T, 0, look_ahead)  # (J, n) closest point parameter
    dist = np.linalg.norm(s[..., None] * heading[:, None, :] - pts[None], axis=-1)
    near = rho <= d_safe
    ahead = np.cos(headings[:, None] - offsets[ret][None, :]) > 1e-9  # strictly within 90 deg
    blocked = np.where(near[None, :], ahead, dist < d_safe)
    return blocked.any(axis=1)


def rule_choice(free, offsets, target_rel, rule, side):
    """Step 3's grid heading among the ``free`` indices under a heading rule (``side``: a
    one-element list, the side ``keep_side`` holds between calls); None if none."""

    def nearest(cands):
        if not len(cands):
            return None
        signed = wrap(offsets[cands] - target_rel)
        order = np.lexsort((-signed, np.abs(offsets[cands]), np.round(np.abs(signed), 9)))
        return int(cands[order[0]])

    cands = free
    if rule == "keep_side" and side[0]:
        on_side = free[wrap(offsets[free] - target_rel) * side[0] > 0]
        cands = on_side if len(on_side) else free
    elif rule == "reachable":
        n = len(offsets)
        k0 = max(np.flatnonzero(np.abs(offsets) <= np.abs(offsets).min() + 1e-9))
        if k0 in free:  # free grid headings the shorter turn reaches: never past +-pi
            arc = {k0}
            for step in (1, -1):
                k = k0 + step
                while 0 <= k < n and k in free:
                    arc.add(k)
                    k += step
            cands = np.array(sorted(arc))
    k = nearest(cands)
    if rule == "keep_side" and not side[0] and k is not None:
        side[0] = int(np.sign(wrap(offsets[k] - target_rel)))
    return k


def integrated_control(x, y, theta, target, ranges, offsets, fov, max_range, look_ahead, d_safe,
                       u_max, gain, fallback="longest_range", rule="nearest", side=None):  # fmt: skip
    """The integrated controller's turn rate from the direct blocked set (section 4);
    ``side`` (a one-element list) carries ``keep_side``'s commitment between calls."""
    side = [0] if side is None else side
    ranges = np.asarray(ranges)
    offsets = np.asarray(offsets)
    dist = math.hypot(target[0] - x, target[1] - y)
    target_rel = float(wrap(math.atan2(target[1] - y, target[0] - x) - theta))
    # the target direction is checked with its own (possibly shorter) segment
    length = min(look_ahead, dist)
    target_blocked = blocked_headings(
        ranges, offsets, max_range, length, d_safe, headings=target_rel
    )[0]
    free_target = abs(target_rel) <= 0.5 * fov and not target_blocked
    if free_target:
        desired = target_rel
        side[0] = 0
    else:
        blocked = blocked_headings(ranges, offsets, max_range, look_ahead, d_safe)
        free = np.flatnonzero(~blocked)
        if free.size:
            desired = offsets[rule_choice(free, offsets, target_rel, rule, side)]
        elif fallback == "turn":
            left = ranges[offsets > 0].mean() if (offsets > 0).any() else 0.0
            right = ranges[offsets < 0].mean() if (offsets < 0).any() else 0.0
            return u_max if left >= right else -u_max
        else:
            desired = offsets[int(np.argmax(ranges))]
    return float(np.clip(gain * wrap(desired), -u_max, u_max))


def enclosing_radius(discs, grid=201, rounds=6):
    """Radius of the minimal circle containing ``discs`` (rows ``x, y, r``) by grid search
    of the convex function ``max_m |c_m - x| + r_m``, refined around the best point."""
    discs = np.asarray(discs, dtype=float)
    cx, cy = discs[:, 0].mean(), discs[:, 1].mean()
    half = np.ptp(discs[:, :2], axis=0).max() + discs[:, 2].max()
    best = np.inf
    for _ in range(rounds):
        gx, gy = np.meshgrid(
            np.linspace(cx - half, cx + half, grid), np.linspace(cy - half, cy + half, grid)
        )
        f = (np.hypot(gx[..., None] - discs[:, 0], gy[..., None] - discs[:, 1]) + discs[:, 2]).max(
            -1
        )
        k = np.unravel_index(np.argmin(f), f.shape)
        best, cx, cy = f[k], gx[k], gy[k]
        half *= 4.0 / grid
    return float(best)


def time_to_collision_sampled(p, w, reach, horizon, samples=200001):
    """First sampled time in [0, horizon] with ``|p - w t| < reach`` (inf if none)."""
    t = np.linspace(0.0, horizon, samples)
    gap = np.hypot(p[0] - w[0] * t, p[1] - w[1] * t)
    inside = np.flatnonzero(gap < reach)
    return float(t[inside[0]]) if inside.size else math.inf


def time_to_collision(p, w, reach, horizon):
    """Closed-form first time of ``|p - w t| < reach`` in [0, horizon] (vectorised rows).

    Inside the inflated disc a candidate collides at 0 only if it closes the distance.
    """
    p = np.atleast_2d(p)
    w = np.atleast_2d(w)
    p2 = (p**2).sum(-1)
    b = (p * w).sum(-1)
    a = (w**2).sum(-1)
    c = p2 - reach**2
    disc = b**2 - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (b - np.sqrt(disc)) / a
    t = np.where((disc >= 0) & (b > 0) & (t <= horizon), t, np.inf)
    return np.where(c < 0, np.where(b > 0, 0.0, np.inf), t)


def vo_control(x, y, theta, target, discs, speed, u_max, dt, horizon, candidates, d_safe):
    """VO turn rate: candidates x obstacles in one array (section 5), no culling.

    ``discs`` rows are ``x, y, vx, vy, r``.
    """
    u = np.linspace(-u_max, u_max, candidates)
    psi = theta + u * dt
    discs = np.asarray(discs, dtype=float).reshape(-1, 5)
    v = speed * np.column_stack([np.cos(psi), np.sin(psi)])  # (M, 2)
    p = np.broadcast_to(discs[None, :, :2] - [x, y], (len(u), len(discs), 2))
    w = v[:, None, :] - discs[None, :, 2:4]
    reach = discs[None, :, 4] + d_safe
    t = time_to_collision(p.reshape(-1, 2), w.reshape(-1, 2), reach.repeat(len(u), 0).ravel(),
                          horizon).reshape(len(u), len(discs))  # fmt: skip
    t_min = t.min(axis=1) if len(discs) else np.full(len(u), np.inf)
    d = np.abs(wrap(psi - math.atan2(target[1] - y, target[0] - x)))
    free = np.isinf(t_min)
    if free.any():
        j = int(np.argmin(np.where(free, d, np.inf)))
    else:
        late = t_min == t_min.max()
        j = int(np.argmin(np.where(late, d, np.inf)))
    return float(u[j])


def dubins_exact(x, y, theta, u, speed, dt):
    """Closed-form Dubins step (same formula as the kernel, NumPy scalars)."""
    if abs(u) < 1e-9:
        return x + speed * dt * math.cos(theta), y + speed * dt * math.sin(theta), theta
    t1 = theta + u * dt
    return (x + speed / u * (math.sin(t1) - math.sin(theta)),
            y - speed / u * (math.cos(t1) - math.cos(theta)), float(wrap(t1)))  # fmt: skip


def path_min_distance(x, y, theta, u, speed, dt, point, samples=20001):
    """Smallest distance from ``point`` to one Dubins step's path, by dense sampling."""
    t = np.linspace(0.0, dt, samples)
    if abs(u) < 1e-9:
        px, py = x + speed * t * np.cos(theta), y + speed * t * np.sin(theta)
    else:
        px = x + speed / u * (np.sin(theta + u * t) - np.sin(theta))
        py = y - speed / u * (np.cos(theta + u * t) - np.cos(theta))
    return float(np.hypot(px - point[0], py - point[1]).min())


def member_discs(t, anchors, discs, group):
    """Member discs ``x, y, vx, vy, r`` at time ``t`` from anchors and jitter."""
    a = anchors[group]
    arg = discs[:, P.D_FREQ] * t + discs[:, P.D_PHASE]
    amp = discs[:, P.D_AMP]
    return np.column_stack([
        a[:, P.A_X] + discs[:, P.D_OFF_X] + amp * np.cos(arg),
        a[:, P.A_Y] + discs[:, P.D_OFF_Y] + amp * np.sin(arg),
        a[:, P.A_VX] - amp * discs[:, P.D_FREQ] * np.sin(arg),
        a[:, P.A_VY] + amp * discs[:, P.D_FREQ] * np.cos(arg),
        discs[:, P.D_RADIUS],
    ])  # fmt: skip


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


def arc_points(x, y, theta, u, speed, taus):
    """Robot positions ``taus`` s into one Dubins step (closed form, vectorised)."""
    taus = np.asarray(taus, dtype=float)
    if abs(u) < 1e-9:
        return x + speed * taus * np.cos(theta), y + speed * taus * np.sin(theta)
    return (x + speed / u * (np.sin(theta + u * taus) - np.sin(theta)),
            y - speed / u * (np.cos(theta + u * taus) - np.cos(theta)))  # fmt: skip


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
    """One episode of a linear-motion scenario, member discs as VO shapes, no noise.

    Events between sampling times by dense sampling of each period (``samples``
    times): the first sampled contact and the first sampled target entry, the
    earlier one wins.

    Returns
    -------
    dict
        ``outcome`` (kernel code), ``steps``, ``min_clearance`` and the
        trajectory ``xy`` (steps + 1, 2).
    """
    c, r, sen = cfg.controller, cfg.robot, cfg.sensor
    dt = cfg.sim.dt
    taus = np.linspace(0.0, dt, samples)
    offsets = beam_offsets(sen.beams, sen.fov)
    x, y, theta, tx, ty = sample.pose
    anchors = sample.anchors.copy()
    outcome, steps, min_clear, xy = P.OUTCOME_TIMEOUT, 0, math.inf, [(x, y)]
    reached = False
    side = [0]  # keep_side's commitment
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
        if c.name == "integrated":
            ranges = scan(x, y, theta, offsets, sen.range, discs[:, [0, 1, 4]], sample.walls)
            u = integrated_control(x, y, theta, (tx, ty), ranges, offsets, sen.fov, sen.range,
                                   c.look_ahead, c.d_safe, r.max_turn_rate, effective_gain(cfg),
                                   c.fallback, c.heading_rule, side)  # fmt: skip
        else:
            u = vo_control(x, y, theta, (tx, ty), discs, r.speed, r.max_turn_rate, dt,
                           c.horizon, c.candidates, c.d_safe)  # fmt: skip
        rx, ry = arc_points(x, y, theta, u, r.speed, taus)
        inside = np.flatnonzero(np.hypot(rx - tx, ry - ty) <= cfg.scenario.target_radius)
        gaps = period_gaps(sample, anchors, step * dt, (x, y, theta), u, r.speed, r.radius,
                           bounds, taus)  # fmt: skip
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
