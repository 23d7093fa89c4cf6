"""Plain-NumPy reference of each controller's law (registry entries name them as their
``reference``): the integrated controller on the exact scan, VO on the member discs."""

from __future__ import annotations

import math

import numpy as np

from navexp import registry
from navexp.errors import ConfigError
from navexp.kernels.sensing import beam_offsets
from navexp.reference.geometry import scan, wrap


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


def integrated_control(
    x,
    y,
    theta,
    target,
    ranges,
    offsets,
    fov,
    max_range,
    look_ahead,
    d_safe,
    u_max,
    gain,
    fallback="longest_range",
    rule="nearest",
    side=None,
):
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
    t = time_to_collision(
        p.reshape(-1, 2), w.reshape(-1, 2), reach.repeat(len(u), 0).ravel(), horizon
    ).reshape(len(u), len(discs))
    t_min = t.min(axis=1) if len(discs) else np.full(len(u), np.inf)
    d = np.abs(wrap(psi - math.atan2(target[1] - y, target[0] - x)))
    free = np.isinf(t_min)
    if free.any():
        j = int(np.argmin(np.where(free, d, np.inf)))
    else:
        late = t_min == t_min.max()
        j = int(np.argmin(np.where(late, d, np.inf)))
    return float(u[j])


def integrated_reference(cfg, x, y, theta, target, discs, walls, memory):
    """The integrated controller's law on the exact scan (the registry's ``reference``)."""
    c, sen = cfg.controller, cfg.sensor
    offsets = beam_offsets(sen.beams, sen.fov)
    ranges = scan(x, y, theta, offsets, sen.range, discs[:, [0, 1, 4]], walls)
    side = memory.setdefault("side", [0])
    return integrated_control(
        x,
        y,
        theta,
        target,
        ranges,
        offsets,
        sen.fov,
        sen.range,
        c.look_ahead,
        c.d_safe,
        cfg.robot.max_turn_rate,
        c.gain_in_effect(cfg),
        c.fallback,
        c.heading_rule,
        side,
    )


def vo_reference(cfg, x, y, theta, target, discs, walls, memory):
    """The VO baseline's law on the member discs (the registry's ``reference``)."""
    c, r = cfg.controller, cfg.robot
    return vo_control(
        x,
        y,
        theta,
        target,
        discs,
        r.speed,
        r.max_turn_rate,
        cfg.sim.dt,
        c.horizon,
        c.candidates,
        c.d_safe,
    )


def reference_law(name: str):
    """The NumPy law a controller's registry entry names: ``law(cfg, x, y, theta, target,
    discs, walls, memory) -> u`` (discs: rows ``x, y, vx, vy, r``; memory: a dict kept
    over the episode). :class:`ConfigError` in one line for a controller without one."""
    entry = registry.controller(name)
    if entry.reference is None:
        raise ConfigError(f"controller {name!r} has no NumPy reference (its registry entry)")
    return registry.resolve(entry.reference)
