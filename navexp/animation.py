"""Animations of replayed episodes (:mod:`navexp.replay`): one frame per saved period.

Each panel shows the robot (disc, heading, past path), the obstacles or
pedestrians (discs, velocity arrows), walls, the target, a clock and the
outcome; for the integrated controller the scan's return points, the blocked
headings (red) and the chosen heading (green), for the VO baseline its candidate
headings, colliding within the horizon (red) or free (green). The controllers'
views are recomputed from the traced state with their own kernels (for groups
drawn as one enclosing circle the VO view uses the members' mean velocity as the
group's). Episodes of both controllers on the same crowd go side by side.
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
from matplotlib.patches import Circle

from navexp.atomic_files import replace_atomically
from navexp.batch import batch_kernel
from navexp.config import CONTROLLERS
from navexp.kernels import integrated, velocity_obstacle
from navexp.kernels import records as R
from navexp.kernels.records import Obstacles
from navexp.scenarios import scenario_of

COLORS = {"integrated": "tab:blue", "vo": "tab:orange"}


class View:
    """What one controller makes of a replayed episode, step by step."""

    def __init__(self, rep) -> None:
        self.rep = rep
        cfg = rep.cfg
        self.name = cfg.controller.name
        scenario = scenario_of(cfg)
        bk = batch_kernel(cfg, scenario)
        self.setup, self.params, self.offsets = bk.setup[0], bk.params[0], bk.offsets
        crowd = rep.chunk.crowd
        n = int(crowd.counts[0, R.C_DISCS])
        self.radius = crowd.discs[0, :n, R.D_RADIUS]
        self.group = crowd.disc_group[0, :n].astype(np.int64)
        self.walls = crowd.walls[0, : crowd.counts[0, R.C_WALLS]]
        self.wall_discs = crowd.wall_discs[0, : crowd.counts[0, R.C_WALL_DISCS]]
        self.seed = np.uint64(rep.chunk.seeds[0])
        self.steps = rep.robot["step"].to_numpy()
        self.robot_at = {int(s): row for s, row in rep.robot.set_index("step").iterrows()}
        self.by_step = {s: f.sort_values("obstacle") for s, f in rep.obstacles.groupby("step")}
        beams = (self.offsets, np.cos(self.offsets), np.sin(self.offsets))
        self.ws = CONTROLLERS[self.name].kernel.workspace(self.params, self.setup, beams,
                                                           self.obstacles(0))  # fmt: skip

    def obstacles(self, step: int) -> Obstacles:
        """The traced obstacles at ``step`` as the kernels take them (absent: radius 0)."""
        f = self.by_step[step]
        x, y, vx, vy = (f[c].to_numpy(float) for c in ("x", "y", "vx", "vy"))
        present = ~np.isnan(x)
        radius = np.where(present, self.radius, 0.0)
        x, y, vx, vy = (np.nan_to_num(a) for a in (x, y, vx, vy))
        size = int(self.group.max()) + 1 if len(self.group) else 1
        gvx, gvy, count = np.zeros(size), np.zeros(size), np.zeros(size)
        np.add.at(count, self.group, present)
        np.add.at(gvx, self.group, vx * present)
        np.add.at(gvy, self.group, vy * present)
        gvx, gvy = gvx / np.maximum(count, 1), gvy / np.maximum(count, 1)
        return Obstacles(x, y, vx, vy, radius, self.group, len(x), gvx, gvy, self.walls,
                         len(self.walls), self.wall_discs, len(self.wall_discs))  # fmt: skip

    def at(self, step: int) -> dict:
        """The controller's view at ``step``: scan points and blocked / chosen headings
        (integrated) or candidate headings and whether each is free (VO)."""
        r = self.robot_at[step]
        x, y, theta = float(r.x), float(r.y), float(r.theta)
        obs = self.obstacles(step)
        kernel = CONTROLLERS[self.name].kernel
        kernel.observe(self.params, self.setup, x, y, theta, obs, self.seed, step, self.ws)
        if self.name == "integrated":
            ranges, diff, blocked = self.ws[0], self.ws[1], self.ws[2]
            desired, _, _ = integrated.desired_heading(self.params, self.setup, x, y, theta,
                                                       float(r.target_x), float(r.target_y),
                                                       self.ws)  # fmt: skip
            s, c = self.rep.cfg.sensor, self.rep.cfg.controller
            integrated.blocked_headings(ranges, s.range, s.fov, c.look_ahead, c.d_safe, diff,
                                        blocked)  # fmt: skip
            return {"ranges": ranges.copy(), "blocked": blocked.copy(), "desired": desired}
        cfg = self.rep.cfg
        m = cfg.controller.candidates
        times = np.empty(m)
        velocity_obstacle.candidate_times(self.params, self.setup, x, y, theta, self.seed, step,
                                          self.ws, times)  # fmt: skip
        u_max, dt = cfg.robot.max_turn_rate, cfg.sim.dt
        headings = np.array([-u_max + 2 * u_max * j / (m - 1) for j in range(m)]) * dt
        return {"candidates": headings, "free": np.isinf(times)}


def extent(views: list[View]) -> tuple[float, float, float, float]:
    """Axis limits that hold every robot path and target, and the scan range around them."""
    robots = [v.rep.robot for v in views]
    xs = np.concatenate([np.r_[r.x, r.target_x] for r in robots])
    ys = np.concatenate([np.r_[r.y, r.target_y] for r in robots])
    pad = max(v.rep.cfg.sensor.range for v in views)
    return np.nanmin(xs) - pad, np.nanmax(xs) + pad, np.nanmin(ys) - pad, np.nanmax(ys) + pad


def _draw(ax, view: View, step: int, k: int, limits) -> None:
    rep, cfg = view.rep, view.rep.cfg
    robot = rep.robot[rep.robot.step <= step]
    r = robot.iloc[-1]
    ax.clear()
    ax.set_aspect("equal")
    ax.add_patch(Circle((r.target_x, r.target_y), cfg.scenario.target_radius, color="tab:green",
                        alpha=0.4))  # fmt: skip
    for w in view.walls:
        ax.plot([w[0], w[2]], [w[1], w[3]], color="k", lw=2)
    f = view.by_step[step]
    present = f.x.notna().to_numpy()
    for (ox, oy), rad in zip(f[["x", "y"]].to_numpy()[present], view.radius[present], strict=True):
        ax.add_patch(Circle((ox, oy), rad, color="0.45", alpha=0.6))
    ax.quiver(f.x[present], f.y[present], f.vx[present], f.vy[present], angles="xy",
              scale_units="xy", scale=1.0, color="0.2", width=0.004)  # fmt: skip
    color = COLORS.get(view.name, "tab:purple")
    ax.plot(robot.x, robot.y, color=color, lw=1.5)
    ax.add_patch(Circle((r.x, r.y), cfg.robot.radius, color=color))
    seen = view.at(step)
    reach = cfg.sensor.range
    if view.name == "integrated":
        angles = r.theta + view.offsets
        hit = seen["ranges"] < reach
        ax.scatter(r.x + seen["ranges"][hit] * np.cos(angles[hit]),
                   r.y + seen["ranges"][hit] * np.sin(angles[hit]), s=3, color="k")  # fmt: skip
        c = cfg.controller.look_ahead
        for a in angles[seen["blocked"]]:
            ax.plot([r.x, r.x + c * math.cos(a)], [r.y, r.y + c * math.sin(a)], color="tab:red",
                    lw=0.4, alpha=0.3)  # fmt: skip
        if not math.isnan(seen["desired"]):
            a = r.theta + seen["desired"]
            ax.plot([r.x, r.x + c * math.cos(a)], [r.y, r.y + c * math.sin(a)], color="tab:green",
                    lw=2)  # fmt: skip
    else:
        length = cfg.robot.speed * cfg.controller.horizon  # where each candidate leads
        for a, free in zip(r.theta + seen["candidates"], seen["free"], strict=True):
            ax.plot([r.x, r.x + length * math.cos(a)], [r.y, r.y + length * math.sin(a)],
                    color="tab:green" if free else "tab:red", lw=1)  # fmt: skip
    ax.arrow(r.x, r.y, 0.6 * math.cos(r.theta), 0.6 * math.sin(r.theta), color="k",
             width=0.03, length_includes_head=True)  # fmt: skip
    ax.set_xlim(limits[0], limits[1])
    ax.set_ylim(limits[2], limits[3])
    done = k >= len(view.steps) - 1
    ax.set_title(f"{view.name}, episode {int(rep.row.episode)}: t = {step * cfg.sim.dt:.1f} s"
                 + (f", {rep.row.outcome}" if done else ""), fontsize=9)  # fmt: skip


def animate(replays: list, path: Path, fps: float = 10.0, progress=None) -> Path:
    """Write the animation of ``replays`` (one panel each, side by side) to ``path``
    (``.gif`` with Pillow, ``.mp4`` with ffmpeg); one frame per saved step of the
    longest. ``progress`` is called with 1 per frame written."""
    views = [View(r) for r in sorted(replays, key=lambda r: r.cfg.controller.name)]
    frames = max(len(v.steps) for v in views)
    limits = extent(views)
    aspect = (limits[3] - limits[2]) / (limits[1] - limits[0])
    width = 6.0
    fig, axes = plt.subplots(1, len(views), squeeze=False,
                             figsize=(width * len(views), min(max(width * aspect, 3.0), 9.0) + 0.6))  # fmt: skip

    def frame(k):
        for ax, view in zip(axes[0], views, strict=True):
            i = min(k, len(view.steps) - 1)
            _draw(ax, view, int(view.steps[i]), i, limits)
        fig.tight_layout()

    anim = FuncAnimation(fig, frame, frames=frames)
    writer = FFMpegWriter(fps=fps) if path.suffix == ".mp4" else PillowWriter(fps=fps)
    callback = (lambda i, n: progress(1)) if progress is not None else None
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")  # the writer reads it
    try:
        replace_atomically(path, lambda t: anim.save(t, writer=writer, progress_callback=callback),
                           tmp)  # fmt: skip
    finally:
        plt.close(fig)
    return path


def formats_available(formats) -> list[str]:
    """The requested formats this machine can write (mp4 needs ffmpeg)."""
    return [f for f in formats if f != "mp4" or shutil.which("ffmpeg")]
