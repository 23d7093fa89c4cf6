"""What a controller adds to a replay frame: its own view, recomputed from the traced
state with its own kernels (registry entries name these as their ``overlay``).

An overlay is ``overlay(ax, view, step, pose)``: ``view`` is the episode's
:class:`navexp.analysis.animation.View` (its ``params``, ``setup``, workspace ``ws``
filled by the controller's ``observe`` for ``step``), ``pose`` the robot's
``(x, y, theta, target_x, target_y)``. A controller without an overlay is drawn
with robot, path, scan and obstacles only.
"""

from __future__ import annotations

import math

import numpy as np

from navexp.kernels.controllers import integrated, velocity_obstacle

FREE, BLOCKED = "tab:green", "tab:red"


def _ray(ax, x, y, angle, length, **style) -> None:
    ax.plot([x, x + length * math.cos(angle)], [y, y + length * math.sin(angle)], **style)


def integrated_overlay(ax, view, step: int, pose) -> None:
    """The blocked headings (red, look-ahead long) and the chosen one (green)."""
    x, y, theta, tx, ty = pose
    ws, s, c = view.ws, view.cfg.sensor, view.cfg.controller
    desired, _, _ = integrated.desired_heading(view.params, view.setup, x, y, theta, tx, ty, ws)
    integrated.blocked_headings(
        ws.ranges, s.range, s.fov, c.look_ahead, c.d_safe, ws.blocked, ws.lookup
    )
    for a in theta + view.offsets[ws.blocked]:
        _ray(ax, x, y, a, c.look_ahead, color=BLOCKED, lw=0.4, alpha=0.3)
    if not math.isnan(desired):
        _ray(ax, x, y, theta + desired, c.look_ahead, color=FREE, lw=2)


def vo_overlay(ax, view, step: int, pose) -> None:
    """The candidate headings, red where they collide within the horizon, else green."""
    x, y, theta, _, _ = pose
    cfg = view.cfg
    m = cfg.controller.candidates
    times = np.empty(m)
    velocity_obstacle.candidate_times(
        view.params, view.setup, x, y, theta, view.seed, step, view.ws, times
    )
    u_max, dt = cfg.robot.max_turn_rate, cfg.sim.dt
    length = cfg.robot.speed * cfg.controller.horizon  # where each candidate leads
    for j in range(m):
        free = np.isinf(times[j])
        heading = theta + (-u_max + 2 * u_max * j / (m - 1)) * dt
        _ray(ax, x, y, heading, length, color=FREE if free else BLOCKED, lw=1)
