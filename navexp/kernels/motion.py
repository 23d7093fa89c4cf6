"""Obstacle motion: anchors moving linearly with reflection, member discs jittering
around them, or recorded tracks replayed by linear interpolation.

A plain crowd disc is a group of one member with no offset and no jitter. A
group's members sit at ``anchor + offset + a (cos(w t + phase), sin(w t + phase))``:
one non-convex obstacle whose shape changes smoothly over time.
"""

import math

from navexp.kernels.jit import jit

FRAME_EPS = 1e-9  # in frames: times this close to an annotated frame are on it


@jit
def reflect(p, v, lo, hi):
    """Reflect position ``p`` and velocity ``v`` into ``[lo, hi]`` (mirror at the edges)."""
    if hi <= lo:
        return p, v
    for _ in range(64):  # bounded: one or two reflections per step in practice
        if p < lo:
            p = 2.0 * lo - p
            v = -v
        elif p > hi:
            p = 2.0 * hi - p
            v = -v
        else:
            break
    return p, v


@jit
def advance_anchors(ax, ay, avx, avy, n, dt, x_min, x_max, y_min, y_max):
    """Move ``n`` anchors one period along straight lines, reflecting off the region edges."""
    for i in range(n):
        ax[i], avx[i] = reflect(ax[i] + avx[i] * dt, avx[i], x_min, x_max)
        ay[i], avy[i] = reflect(ay[i] + avy[i] * dt, avy[i], y_min, y_max)


@jit
def place_members(t, ax, ay, avx, avy, anchor, off_x, off_y, amp, freq, phase, radius, n,
                  ox, oy, ovx, ovy, orad):  # fmt: skip
    """Positions, velocities and radii of ``n`` member discs at time ``t`` (s)."""
    for i in range(n):
        a = anchor[i]
        orad[i] = radius[i]
        if amp[i] == 0.0:  # a rigid disc (the plain crowd): no jitter to evaluate
            ox[i] = ax[a] + off_x[i]
            oy[i] = ay[a] + off_y[i]
            ovx[i] = avx[a]
            ovy[i] = avy[a]
            continue
        arg = freq[i] * t + phase[i]
        c = math.cos(arg)
        s = math.sin(arg)
        ox[i] = ax[a] + off_x[i] + amp[i] * c
        oy[i] = ay[a] + off_y[i] + amp[i] * s
        ovx[i] = avx[a] - amp[i] * freq[i] * s
        ovy[i] = avy[a] + amp[i] * freq[i] * c


@jit
def replay_tracks(t, frame_dt, track_x, track_y, columns, n, radius, ox, oy, ovx, ovy, orad):
    """Recorded pedestrians at time ``t`` (s from the recording's first frame).

    ``track_x[f, p]`` is NaN where pedestrian ``p`` is not recorded in frame ``f``.
    A pedestrian is present (``orad > 0``) only between two recorded frames; its
    velocity is the finite difference of those frames.
    """
    n_frames = track_x.shape[0]
    pos = t / frame_dt
    f = int(math.floor(pos + FRAME_EPS))  # t = k * frame_dt lands on frame k despite rounding
    alpha = pos - f
    if alpha < FRAME_EPS:
        alpha = 0.0
    for i in range(n):
        p = columns[i]
        orad[i] = 0.0
        ox[i] = math.nan
        oy[i] = math.nan
        ovx[i] = 0.0
        ovy[i] = 0.0
        if f < 0 or f >= n_frames:
            continue
        x0 = track_x[f, p]
        y0 = track_y[f, p]
        if math.isnan(x0):
            continue
        if alpha == 0.0:
            x1, y1 = x0, y0
            if f + 1 < n_frames and not math.isnan(track_x[f + 1, p]):
                x1, y1 = track_x[f + 1, p], track_y[f + 1, p]
            elif f > 0 and not math.isnan(track_x[f - 1, p]):
                x1 = 2.0 * x0 - track_x[f - 1, p]
                y1 = 2.0 * y0 - track_y[f - 1, p]
        else:
            if f + 1 >= n_frames or math.isnan(track_x[f + 1, p]):
                continue
            x1, y1 = track_x[f + 1, p], track_y[f + 1, p]
        ox[i] = x0 + alpha * (x1 - x0)
        oy[i] = y0 + alpha * (y1 - y0)
        ovx[i] = (x1 - x0) / frame_dt
        ovy[i] = (y1 - y0) / frame_dt
        orad[i] = radius
