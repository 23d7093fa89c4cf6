"""Animations of replayed episodes (:mod:`navexp.analysis.replay`): one frame per saved period.

Each panel shows the robot (disc, heading, past path), the obstacles or
pedestrians (discs, velocity arrows), walls, the target, a clock and the
outcome, the scan's return points, and what the controller's registry entry
adds as its ``overlay`` (:mod:`navexp.analysis.overlays`: the integrated
controller's blocked and chosen headings, VO's candidates), recomputed from the
traced state with its own kernels (for groups drawn as one enclosing circle the
VO view uses the members' mean velocity as the group's). Episodes of every
controller on the same crowd go side by side, each in its registered style.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FFMpegWriter, PillowWriter
from matplotlib.layout_engine import TightLayoutEngine
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from navexp.analysis.styles import controller_style
from navexp.kernels import records as R
from navexp.kernels.records import Obstacles
from navexp.kernels.sensing import scan_exact
from navexp.registry import CONTROLLERS, resolve
from navexp.sim.batch import batch_kernel
from navexp.sim.scenario import scenario_of
from navexp.study.atomic_files import replace_atomically

HOLD_SECONDS = 1.5  # the last frame (the outcome) stays this long
DPI = 110  # about 770 px per panel


def hold_frames(fps: float) -> int:
    """Frames that repeat the last one, so that the outcome can be read."""
    return max(1, round(HOLD_SECONDS * fps))


class View:
    """What one controller makes of a replayed episode, step by step."""

    def __init__(self, rep) -> None:
        self.rep = rep
        cfg = rep.cfg
        self.cfg = cfg
        self.name = cfg.controller.name
        self.label = controller_style(self.name).label  # with its variant's keys: animate
        entry = CONTROLLERS[self.name]
        self.kernel = entry.kernel
        self.overlay = resolve(entry.overlay) if entry.overlay else None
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
        self.beam_cos, self.beam_sin = np.cos(self.offsets), np.sin(self.offsets)
        beams = (self.offsets, self.beam_cos, self.beam_sin)
        self.ws = self.kernel.workspace(self.params, self.setup, beams, self.obstacles(0))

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
        return Obstacles(
            x,
            y,
            vx,
            vy,
            radius,
            self.group,
            len(x),
            gvx,
            gvy,
            self.walls,
            len(self.walls),
            self.wall_discs,
            len(self.wall_discs),
        )

    def pose(self, step: int) -> tuple[float, float, float, float, float]:
        """The robot's ``x, y, theta`` and the target's ``x, y`` at ``step``."""
        r = self.robot_at[step]
        return float(r.x), float(r.y), float(r.theta), float(r.target_x), float(r.target_y)

    def observe(self, step: int) -> np.ndarray:
        """Run the controller's ``observe`` for ``step`` (into ``ws``); return the exact
        scan at that instant (ranges of every beam, m)."""
        x, y, theta, _, _ = self.pose(step)
        obs = self.obstacles(step)
        self.kernel.observe(self.params, self.setup, x, y, theta, obs, self.seed, step, self.ws)
        s = self.cfg.sensor
        ranges = np.empty(len(self.offsets))
        scan_exact(
            x,
            y,
            theta,
            self.beam_cos,
            self.beam_sin,
            s.fov,
            s.range,
            obs.x,
            obs.y,
            obs.radius,
            obs.count,
            obs.walls,
            obs.n_walls,
            ranges,
            np.empty(obs.count, dtype=np.int64),
        )
        return ranges


def extent(views: list[View]) -> tuple[float, float, float, float]:
    """Axis limits that hold the scenario's region, every robot path and target, and a
    margin of 1 m."""
    robots = [v.rep.robot for v in views]
    xs = np.concatenate([np.r_[r.x, r.target_x] for r in robots])
    ys = np.concatenate([np.r_[r.y, r.target_y] for r in robots])
    x_min, x_max, y_min, y_max = scenario_of(views[0].cfg).bounds
    finite = [v for v in (x_min, x_max, y_min, y_max) if np.isfinite(v)]
    if len(finite) == 4:
        xs, ys = np.r_[xs, x_min, x_max], np.r_[ys, y_min, y_max]
    return np.nanmin(xs) - 1.0, np.nanmax(xs) + 1.0, np.nanmin(ys) - 1.0, np.nanmax(ys) + 1.0


def legend_handles(views: list[View]) -> list:
    """What the colours mean: the robots, obstacles, scan, target and the overlays."""
    handles = [
        Line2D(
            [],
            [],
            color=controller_style(v.name).color,
            lw=6,
            label=f"robot: {v.label}",
        )
        for v in views
    ]
    handles += [
        Patch(color="0.45", alpha=0.6, label="obstacle (arrow: 1 s of its velocity)"),
        Line2D([], [], ls="none", marker=".", color="k", label="scan returns"),
        Patch(color="tab:green", alpha=0.4, label="target"),
    ]
    if any(v.overlay is not None for v in views):
        handles += [
            Line2D(
                [],
                [],
                color="tab:red",
                label="blocked heading / candidate colliding within the horizon",
            ),
            Line2D([], [], color="tab:green", lw=2, label="chosen heading / free candidate"),
        ]
    if any(v.rep.row.outcome == "collision" for v in views):
        handles.append(Patch(fill=False, edgecolor="red", lw=2, label="obstacle hit (last frame)"))
    return handles


class Panel:
    """One controller's axes, drawn frame after frame: the walls, limits and labels once,
    the rest (:meth:`show`) replaced at each frame. Clearing the axes instead would make
    matplotlib build its ticks and labels anew at every frame."""

    def __init__(self, ax, view: View, limits) -> None:
        self.ax, self.view = ax, view
        ax.set_aspect("equal")
        for w in view.walls:
            ax.plot([w[0], w[2]], [w[1], w[3]], color="k", lw=2)
        ax.set_xlim(limits[0], limits[1])
        ax.set_ylim(limits[2], limits[3])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        self.fixed = set(ax.get_children())

    def show(self, step: int, k: int) -> None:
        """Draw the episode at ``step`` (the ``k``-th saved one) over the fixed parts.

        Discs are added with ``add_artist``, not ``add_patch``: the limits are fixed, and
        ``add_patch`` would work out each disc's extent for them (most of a frame's
        artists' time among 50 obstacles); the drawing is the same.
        """
        ax, view = self.ax, self.view
        for artist in ax.get_children():  # whatever the last frame added (an overlay too)
            if artist not in self.fixed:
                artist.remove()
        rep, cfg = view.rep, view.rep.cfg
        robot = rep.robot[rep.robot.step <= step]
        r = robot.iloc[-1]
        ax.add_artist(
            Circle(
                (r.target_x, r.target_y), cfg.scenario.target_radius, color="tab:green", alpha=0.4
            )
        )
        f = view.by_step[step]
        present = f.x.notna().to_numpy()
        for (ox, oy), rad in zip(
            f[["x", "y"]].to_numpy()[present], view.radius[present], strict=True
        ):
            ax.add_artist(Circle((ox, oy), rad, color="0.45", alpha=0.6))
        ax.quiver(
            f.x[present],
            f.y[present],
            f.vx[present],
            f.vy[present],
            angles="xy",
            scale_units="xy",
            scale=1.0,
            color="0.2",
            width=0.004,
        )
        color = controller_style(view.name).color
        ax.plot(robot.x, robot.y, color=color, lw=1.5, zorder=4)
        ax.add_artist(Circle((r.x, r.y), cfg.robot.radius, color=color, zorder=5))  # over shading
        done = k >= len(view.steps) - 1
        if done and rep.row.outcome == "collision" and present.any():
            gap = np.hypot(f.x[present] - r.x, f.y[present] - r.y).to_numpy() - view.radius[present]
            i = int(np.argmin(gap))
            centre = f[["x", "y"]].to_numpy()[present][i]
            ax.add_artist(
                Circle(centre, view.radius[present][i], fill=False, edgecolor="red", lw=2, zorder=6)
            )
        ranges = view.observe(step)
        hit = ranges < cfg.sensor.range
        angles = r.theta + view.offsets[hit]
        ax.scatter(
            r.x + ranges[hit] * np.cos(angles), r.y + ranges[hit] * np.sin(angles), s=3, color="k"
        )
        if view.overlay is not None:
            view.overlay(ax, view, step, view.pose(step))
        ax.arrow(
            r.x,
            r.y,
            0.6 * math.cos(r.theta),
            0.6 * math.sin(r.theta),
            color="k",
            width=0.03,
            length_includes_head=True,
            zorder=6,
        )
        ax.set_title(
            f"{view.label}, episode {int(rep.row.episode)}: t = {step * cfg.sim.dt:.1f} s"
            + (f", {rep.row.outcome}" if done else ""),
            fontsize=9,
        )


def variant_keys(configs: list) -> list[list[str]]:
    """For each run, ``key=value`` of its controller's keys that differ among the runs of
    the same controller (``heading_rule=nearest``): what tells variants apart."""
    own = [dataclasses.asdict(cfg.controller) for cfg in configs]
    out = []
    for mine in own:
        same = [o for o in own if o["name"] == mine["name"]]
        out.append([f"{k}={v}" for k, v in mine.items() if len({str(o[k]) for o in same}) > 1])
    return out


def animate(replays: list, path: Path, fps: float = 10.0, progress=None) -> Path:
    """Write the animation of ``replays`` (one panel each, side by side) to ``path``
    (``.gif`` with Pillow, ``.mp4`` with ffmpeg); one frame per saved step of the
    longest, then the last held for :data:`HOLD_SECONDS`. ``progress`` is called with 1
    per frame written.

    Each frame is drawn once, by the writer (``grab_frame``); the held frames show the
    last state again without building it anew.
    """
    views = [View(r) for r in sorted(replays, key=lambda r: r.cfg.controller.name)]
    for view, keys in zip(views, variant_keys([v.cfg for v in views]), strict=True):
        if keys:
            view.label += f" ({', '.join(keys)})"
    longest = max(len(v.steps) for v in views)
    frames = longest + hold_frames(fps)
    limits = extent(views)
    aspect = (limits[3] - limits[2]) / (limits[1] - limits[0])
    width = 7.0
    fig, axes = plt.subplots(
        1,
        len(views),
        squeeze=False,
        figsize=(width * len(views), min(max(width * aspect, 3.0), 9.0) + 1.6),
        dpi=DPI,
    )
    fig.legend(
        handles=legend_handles(views), loc="lower center", ncol=3, fontsize="small", frameon=False
    )
    panels = [Panel(ax, view, limits) for ax, view in zip(axes[0], views, strict=True)]

    def show(k):
        for panel in panels:
            i = min(k, len(panel.view.steps) - 1)
            panel.show(int(panel.view.steps[i]), i)

    show(0)
    # the layout once (every frame has the same), leaving no layout engine on the figure:
    # with one (fig.tight_layout leaves a placeholder) savefig lays out each frame again
    TightLayoutEngine(rect=(0, 0.12, 1, 1)).execute(fig)
    writer = FFMpegWriter(fps=fps) if path.suffix == ".mp4" else PillowWriter(fps=fps)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")  # the writer reads it

    def write(target):
        with writer.saving(fig, target, dpi=None):
            for k in range(frames):
                if 0 < k < longest:
                    show(k)
                writer.grab_frame()
                if progress is not None:
                    progress(1)

    try:
        replace_atomically(path, write, tmp)
    finally:
        plt.close(fig)
    return path


def formats_available(formats) -> list[str]:
    """The requested formats this machine can write (mp4 needs ffmpeg)."""
    return [f for f in formats if f != "mp4" or shutil.which("ffmpeg")]
