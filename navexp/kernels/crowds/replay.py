"""Crowd model ``replay``: recorded pedestrian tracks, linearly interpolated.

With annotated frames ``f`` every ``frame_dt`` seconds and ``s = t / frame_dt``,
a pedestrian recorded in frames ``floor(s)`` and ``floor(s) + 1`` is at

    c(t) = (1 - alpha) c_f + alpha c_{f+1},   alpha = s - floor(s),

with velocity ``(c_{f+1} - c_f) / frame_dt``; outside its recorded frames it is
absent (radius 0). Pedestrians do not react to the robot. Interface as in
:mod:`navexp.kernels.crowds.linear`.
"""

import math
from typing import NamedTuple

import numpy as np

from navexp.kernels.jit import jit, jit_borrowing
from navexp.kernels.records import D_RADIUS, obstacles_for

FRAME_EPS = 1e-9  # in frames: times this close to an annotated frame are on it


SEPARATION_TRACKED = True  # crowd_min_separation, crowd_collisions: how close they came


@jit_borrowing
def track_at(t, frame_dt, track_x, track_y, p):
    """Pedestrian ``p`` at time ``t`` (s from the first frame): ``(x, y, vx, vy, present)``.

    ``track_x[f, p]`` is NaN where ``p`` is not recorded in frame ``f``. A pedestrian
    is present only between two recorded frames; its velocity is the finite
    difference of those frames.
    """
    n_frames = track_x.shape[0]
    pos = t / frame_dt
    f = int(math.floor(pos + FRAME_EPS))  # t = k * frame_dt lands on frame k despite rounding
    alpha = pos - f
    if alpha < FRAME_EPS:
        alpha = 0.0
    if f < 0 or f >= n_frames or math.isnan(track_x[f, p]):
        return math.nan, math.nan, 0.0, 0.0, False
    x0 = track_x[f, p]
    y0 = track_y[f, p]
    if alpha == 0.0:
        x1, y1 = x0, y0
        if f + 1 < n_frames and not math.isnan(track_x[f + 1, p]):
            x1, y1 = track_x[f + 1, p], track_y[f + 1, p]
        elif f > 0 and not math.isnan(track_x[f - 1, p]):
            x1 = 2.0 * x0 - track_x[f - 1, p]
            y1 = 2.0 * y0 - track_y[f - 1, p]
    else:
        if f + 1 >= n_frames or math.isnan(track_x[f + 1, p]):
            return math.nan, math.nan, 0.0, 0.0, False
        x1, y1 = track_x[f + 1, p], track_y[f + 1, p]
    vx = (x1 - x0) / frame_dt
    vy = (y1 - y0) / frame_dt
    return x0 + alpha * (x1 - x0), y0 + alpha * (y1 - y0), vx, vy, True


@jit_borrowing
def replay_tracks(t, frame_dt, track_x, track_y, columns, n, radius, ox, oy, ovx, ovy, orad):
    """The recorded pedestrians ``columns[:n]`` at time ``t`` into the output arrays
    (:func:`track_at`; ``orad`` is 0 where a pedestrian is absent)."""
    for i in range(n):
        ox[i], oy[i], ovx[i], ovy[i], present = track_at(t, frame_dt, track_x, track_y, columns[i])
        orad[i] = radius if present else 0.0


class ReplayState(NamedTuple):
    """A replayed crowd's state: the recording and where an episode starts in it."""

    track_x: np.ndarray  # (F, P) m, recorded positions per frame and pedestrian (NaN: absent)
    track_y: np.ndarray
    t0: float  # s, the episode's start time in the recording
    frame_dt: float  # s between frames
    radius: float  # m, every pedestrian's radius


@jit
def start(crowd, setup, e, seed):
    """Obstacles of episode ``e`` and the state: the recording, its start time and step."""
    no_groups = np.zeros(1)
    state = ReplayState(
        crowd.track_x,
        crowd.track_y,
        crowd.t0[e],
        setup.world.frame_dt,
        crowd.discs[e, 0, D_RADIUS],
    )
    return obstacles_for(crowd, e, no_groups, no_groups), state


@jit_borrowing
def place(state, obs, t):
    """The pedestrians recorded at ``t0 + t``."""
    replay_tracks(
        state.t0 + t,
        state.frame_dt,
        state.track_x,
        state.track_y,
        obs.group,
        obs.count,
        state.radius,
        obs.x,
        obs.y,
        obs.vx,
        obs.vy,
        obs.radius,
    )


@jit_borrowing
def react(state, obs, setup, x, y, robot_vx, robot_vy):
    """Nothing to choose: this crowd does not react to the robot or to each other."""


@jit_borrowing
def advance(state, dt):
    """Nothing to advance: positions are read from the recording at each time."""


@jit_borrowing
def disc_at(state, obs, i, t):
    """Disc ``i`` at time ``t`` of the period that began at the last :func:`place`:
    ``(x, y, radius)``, radius 0 where absent."""
    s = state
    x, y, _, _, present = track_at(s.t0 + t, s.frame_dt, s.track_x, s.track_y, obs.group[i])
    return x, y, s.radius if present else 0.0


@jit_borrowing
def _fastest_segment(track_x, track_y, p, first, last, frame_dt):
    """The largest speed (m/s) of pedestrian ``p`` over the recorded segments from frame
    ``f`` to ``f + 1``, ``first <= f < last``."""
    fastest = 0.0
    for f in range(first, last):
        if not (math.isnan(track_x[f, p]) or math.isnan(track_x[f + 1, p])):
            dx = track_x[f + 1, p] - track_x[f, p]
            dy = track_y[f + 1, p] - track_y[f, p]
            fastest = max(fastest, math.sqrt(dx * dx + dy * dy) / frame_dt)
    return fastest


@jit_borrowing
def speed_bound(state, obs, i, t, dt):
    """The largest speed of disc ``i`` during ``[t, t + dt]`` (m/s): the fastest
    recorded segment the interval touches."""
    track_x, track_y, t0, frame_dt = state.track_x, state.track_y, state.t0, state.frame_dt
    first = max(int(math.floor((t0 + t) / frame_dt)) - 1, 0)
    last = min(int(math.floor((t0 + t + dt) / frame_dt)) + 1, track_x.shape[0] - 1)
    return _fastest_segment(track_x, track_y, obs.group[i], first, last, frame_dt)


@jit_borrowing
def max_speed(state, obs):
    """A bound on every pedestrian's speed for the whole episode (m/s): the fastest
    recorded segment of the episode's pedestrians."""
    track_x, track_y, frame_dt = state.track_x, state.track_y, state.frame_dt
    fastest = 0.0
    for i in range(obs.count):
        last = track_x.shape[0] - 1
        fastest = max(fastest, _fastest_segment(track_x, track_y, obs.group[i], 0, last, frame_dt))
    return fastest
