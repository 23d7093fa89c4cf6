"""Figures of a study (no simulation here): rates with Wilson intervals, time to goal
and path efficiency, minimum clearance, trajectories from traces, and
:func:`make_figures`, which writes them all for ``pipelines/plot.py``."""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from navexp.analysis.styles import controller_style
from navexp.analysis.summaries import (
    _mean_ci,
    default_x,
    episodes_per_point,
    parameter_label,
    rate_summary,
    swept_parameters,
)
from navexp.errors import ConfigError
from navexp.metrics import label as metric_label
from navexp.study.atomic_files import replace_atomically
from navexp.study.store import read_study, read_traces

log = logging.getLogger("navexp")

FIGURE_DIR = "_figures"  # a leading "_" keeps it out of pandas.read_parquet(study_dir)


def _series(df: pd.DataFrame, x: str):
    """Lines to draw: one per controller and combination of the other swept parameters.

    Yields ``(label, style, rows)``; the controller's registered style
    (:func:`navexp.analysis.styles.controller_style`) sets the line style and marker
    (and the colour when nothing else is swept), the other parameters a colour from
    viridis (its dark 85%: the light end is hard to see on white).
    """
    others = [p for p in swept_parameters(df) if p != x]
    keys = others if len(others) > 1 else others[:1]
    combos = (
        sorted(df.groupby(keys[0] if len(keys) == 1 else keys, dropna=False).groups)
        if keys
        else [()]
    )
    for key, rows in df.groupby(["controller"] + others, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        controller, rest = key[0], key[1:]
        drawn = controller_style(str(controller))
        label = ", ".join([drawn.label] + [f"{k}={v}" for k, v in zip(others, rest, strict=True)])
        style = {"ls": drawn.linestyle, "marker": drawn.marker}
        if others:
            rest = rest if len(others) > 1 else rest[0]
            style["color"] = plt.cm.viridis(0.85 * combos.index(rest) / max(len(combos) - 1, 1))
        else:
            style["color"] = drawn.color
        if not pd.api.types.is_numeric_dtype(df[x]):
            style["ls"] = "none"  # categories: no lines between them
        yield label, style, rows


def _legend(ax, n_lines: int, nothing: str = "no episodes to draw") -> None:
    if n_lines == 0:  # say so, rather than an empty legend
        ax.text(0.5, 0.5, nothing, ha="center", va="center", transform=ax.transAxes)
    elif n_lines > 4:  # many lines: keep the legend off the data
        ax.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.02, 1.0))
    else:
        ax.legend(fontsize="small")


OUTCOME_PANELS = ("success", "collision", "timeout")


def rates_figure(df: pd.DataFrame, x: str):
    """Success, collision and timeout rates against ``x`` per controller, with 95% Wilson
    intervals (thick bars, so that they show beside the markers); the collision and
    timeout axes start at 0 and end just above their largest interval, so that rates of
    1% are not flattened on a 0-1 axis."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), sharex=True)
    n_lines = 0
    top = dict.fromkeys(OUTCOME_PANELS, 0.0)
    for label, style, rows in _series(df, x):
        n_lines += 1
        s = rate_summary(rows, [x]).sort_values(x)
        for ax, name in zip(axes, OUTCOME_PANELS, strict=True):
            rate = s[f"{name}_rate"]
            err = np.clip([rate - s[f"{name}_lo"], s[f"{name}_hi"] - rate], 0.0, None)
            ax.errorbar(
                s[x], rate, yerr=err, capsize=4, elinewidth=2, markersize=4, label=label, **style
            )
            top[name] = max(top[name], float(s[f"{name}_hi"].max()))
    for ax, name in zip(axes, OUTCOME_PANELS, strict=True):
        ax.set_xlabel(parameter_label(x))
        ax.set_ylabel(f"{name} rate")
        high = 1.02 if name == "success" else max(top[name] * 1.15, 0.01)
        ax.set_ylim(-0.02 * high, high)  # a rate of 0 stays visible above the axis
        ax.grid(alpha=0.3)
    _legend(axes[2], n_lines)
    fig.suptitle(f"Outcome rates with 95% Wilson intervals ({episodes_per_point(df, x)})")
    fig.tight_layout()
    return fig


def efficiency_figure(df: pd.DataFrame, x: str):
    """Time to goal and path efficiency against ``x``, mean +- 95% CI, over each
    controller's own successful episodes (``df`` holds only those): the condition and the
    episodes behind each line are in the title and the legend. The paired difference over
    the episodes both controllers succeeded on is ``compare.py``'s."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True)
    n_lines = 0
    for label, style, rows in _series(df, x):
        n_lines += 1
        for ax, metric in zip(axes, ("time_to_goal", "path_efficiency"), strict=True):
            stats = [(v, *_mean_ci(g[metric])) for v, g in rows.groupby(x)]
            xs = [v for v, _, _ in stats]  # numbers, or categories such as scenario.dataset
            mean = np.array([m for _, m, _ in stats])
            half = np.array([h for _, _, h in stats])
            ax.errorbar(
                xs, mean, yerr=half, capsize=4, label=f"{label} (n = {len(rows):,})", **style
            )
    axes[0].set_ylabel(metric_label("time_to_goal"))
    axes[1].set_ylabel(metric_label("path_efficiency"))
    for ax in axes:
        ax.set_xlabel(parameter_label(x))
        ax.grid(alpha=0.3)
    _legend(axes[1], n_lines, "no successful episodes")
    fig.suptitle(
        "Each controller's own successful episodes (mean, 95% CI); "
        "the paired difference on the same episodes: compare.py"
    )
    fig.tight_layout()
    return fig


def clearance_figure(
    df: pd.DataFrame, x: str | None = None, d_safe: float | None = None, radius: float | None = None
):
    """Distribution (empirical CDF) of each episode's minimum clearance, one line per
    controller and value of the swept parameter ``x`` (colour), over the range that
    holds 99% of the episodes."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    finite = df[np.isfinite(df["min_clearance"])]
    by = ["controller"] + ([x] if x and x != "controller" and x in finite else [])
    values = sorted(finite[by[-1]].dropna().unique(), key=str) if len(by) > 1 else [None]
    for key, rows in finite.groupby(by, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        drawn = controller_style(str(key[0]))
        color = drawn.color
        label = drawn.label
        if len(by) > 1:
            color = plt.cm.viridis(0.85 * values.index(key[1]) / max(len(values) - 1, 1))
            label = f"{drawn.label}, {x}={key[1]}"
        v = np.sort(rows["min_clearance"].to_numpy())
        ax.step(
            v,
            np.arange(1, len(v) + 1) / len(v),
            where="post",
            label=label,
            color=color,
            ls=drawn.linestyle,
        )
    if radius is not None:
        ax.axvline(radius, color="k", ls=":", label="robot radius (collision)")
    if d_safe is not None:
        ax.axvline(d_safe, color="k", ls="--", label="controller.d_safe")
    if len(finite):
        lo, hi = np.quantile(finite["min_clearance"], [0.005, 0.995])
        ax.set_xlim(min(lo, 0.0), max(hi, (d_safe or 0.0) * 1.2))
    ax.set_xlabel(metric_label("min_clearance"))
    ax.set_ylabel("fraction of episodes with a smaller minimum")
    ax.grid(alpha=0.3)
    _legend(ax, len(ax.get_lines()))
    ax.set_title(f"Minimum clearance per episode ({len(finite):,} episodes)")
    fig.tight_layout()
    return fig


def trajectory_figure(
    robot: pd.DataFrame,
    obstacles: pd.DataFrame,
    target_radius: float = 0.5,
    instants: int = 5,
    outcomes: dict | None = None,
    title: str = "",
    robot_radius: float = 0.25,
):
    """Every traced controller's path through the same crowd; obstacles and the robots at
    a few instants (fading: darker is later), each path's end marked by its outcome.

    Parameters
    ----------
    robot, obstacles : pandas.DataFrame
        Trace rows of one episode (columns ``controller, t, x, y, target_x, target_y`` and
        ``controller, t, obstacle, x, y, radius``); obstacles are drawn from the
        longest trace (the crowd is the same for every controller).
    outcomes : dict, optional
        Controller -> its outcome (in the legend).
    title : str
        What episode this is (seed, sweep point), above the figure.
    """
    fig, ax = plt.subplots(figsize=(9, 6.5))
    longest = obstacles.groupby("controller")["t"].max().idxmax()
    crowd = obstacles[obstacles["controller"] == longest]
    crowd = crowd[crowd["x"].notna()]  # an absent obstacle (a pedestrian not yet in) is NaN
    times = np.unique(crowd["t"])
    picks = times[np.linspace(0, len(times) - 1, min(instants, len(times))).astype(int)]
    for i, t in enumerate(picks):
        alpha = 0.15 + 0.6 * (i + 1) / len(picks)
        for row in crowd[crowd["t"] == t].itertuples():
            ax.add_patch(plt.Circle((row.x, row.y), row.radius, color="grey", alpha=alpha, lw=0))
    ends = {"success": "*", "collision": "X", "timeout": "s"}
    for controller, rows in robot.groupby("controller"):
        rows = rows.sort_values("t")
        drawn = controller_style(controller)
        outcome = (outcomes or {}).get(controller, "")
        ax.plot(
            rows["x"],
            rows["y"],
            color=drawn.color,
            ls=drawn.linestyle,
            lw=2,
            label=f"{drawn.label}: {outcome}" if outcome else drawn.label,
        )
        for i, t in enumerate(picks):  # the robot where the crowd is drawn
            at = rows[np.isclose(rows["t"], t)]
            if len(at):
                alpha = 0.15 + 0.6 * (i + 1) / len(picks)
                ax.add_patch(
                    plt.Circle(
                        (at["x"].iloc[0], at["y"].iloc[0]),
                        robot_radius,
                        fill=False,
                        color=drawn.color,
                        alpha=alpha,
                        lw=1.5,
                    )
                )
        ax.plot(
            rows["x"].iloc[-1],
            rows["y"].iloc[-1],
            ends.get(outcome, "x"),
            color=drawn.color,
            markersize=11,
            markeredgecolor="k",
            label=f"end ({outcome or 'last sample'})",
        )
        if outcome == "collision":  # the crowd at the contact, the obstacle hit in red
            end = rows.iloc[-1]
            now = crowd[np.isclose(crowd["t"], end["t"])]
            if len(now):
                gap = np.hypot(now["x"] - end["x"], now["y"] - end["y"]) - now["radius"]
                hit = now.iloc[int(np.argmin(gap.to_numpy()))]
                ax.add_patch(
                    plt.Circle(
                        (hit["x"], hit["y"]),
                        hit["radius"],
                        fill=False,
                        color="red",
                        lw=2,
                        label=f"obstacle hit by {drawn.label} (at t = {end['t']:.1f} s)",
                    )
                )
    first_rows = robot.sort_values("t").iloc[0]
    target = (first_rows["target_x"], first_rows["target_y"])
    ax.add_patch(plt.Circle(target, target_radius, color="tab:green", alpha=0.5, label="target"))
    ax.plot(first_rows["x"], first_rows["y"], "ko", label="start")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    at = ", ".join(f"{t:.0f}" for t in picks)
    ax.set_title(
        f"{title}\nobstacles (grey) and robots (rings) at t = {at} s, darker = later".strip()
    )
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig


def paired_episode(robot: pd.DataFrame, episodes: pd.DataFrame) -> int | None:
    """A traced episode seed run by both controllers (one where outcomes differ, if any)."""
    if robot.empty:
        return None
    per_seed = robot.groupby("seed")["controller"].nunique()
    both = per_seed[per_seed >= 2].index
    if len(both) == 0:
        return None
    rows = episodes[episodes["seed"].isin(both)]
    differ = rows.groupby("seed")["outcome"].nunique()
    pick = differ[differ > 1].index
    return int(pick[0] if len(pick) else both[0])


def make_figures(study_dir: str | Path, x: str | None = None, formats=("png", "pdf")) -> list[Path]:
    """Write the study's figures under ``<study_dir>/_figures``; return their paths."""
    study_dir = Path(study_dir)
    df = read_study(study_dir)
    swept = swept_parameters(df)
    x = x or default_x(df)
    if x not in df.columns or df[x].isna().all():
        raise ConfigError(
            f"x={x!r}: not a parameter of {study_dir} (swept: {', '.join(swept) or 'none'})"
        )
    drawn = df[df[x].notna()]  # a key of one controller or scenario: the others lack it
    if len(drawn) < len(df):
        lacking = df[df[x].isna()].groupby(["controller", "scenario"]).size()
        log.warning(
            "x=%s does not apply to %s: their episodes are left out of the figures",
            x,
            ", ".join(f"{c} on {s} ({n:,} episodes)" for (c, s), n in lacking.items()),
        )
    figures = {
        "rates": rates_figure(drawn, x),
        "efficiency": efficiency_figure(drawn[drawn.success], x),
        "clearance": clearance_figure(
            drawn,
            x=x,
            d_safe=float(df["controller.d_safe"].median()),
            radius=float(df["robot.radius"].median()),
        ),
    }
    robot = read_traces(study_dir, "robot")
    seed = paired_episode(robot, df)
    if seed is not None:
        obstacles = read_traces(study_dir, "obstacles")
        rows = df[df.seed == seed]
        row = rows.iloc[0]
        point = ", ".join(f"{k}={row[k]}" for k in swept if k != "controller")
        figures["trajectories"] = trajectory_figure(
            robot[robot.seed == seed],
            obstacles[obstacles.seed == seed],
            target_radius=float(row["scenario.target_radius"]),
            outcomes=dict(zip(rows["controller"], rows["outcome"], strict=True)),
            title=f"Episode {int(row['episode'])} (seed {seed}){': ' + point if point else ''}",
            robot_radius=float(row["robot.radius"]),
        )
    else:
        log.warning("no traced episode run by both controllers: no trajectory figure")
    return save_figures(figures, study_dir, formats)


def save_figures(figures: dict, study_dir: str | Path, formats=("png", "pdf")) -> list[Path]:
    """Write ``{name: figure}`` under ``<study_dir>/_figures`` in each format; close them."""
    out = Path(study_dir) / FIGURE_DIR
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figures.items():
        for fmt in formats:
            path = out / f"{name}.{fmt}"
            replace_atomically(
                path,
                lambda tmp, f=fmt, g=fig: g.savefig(tmp, dpi=150, format=f, bbox_inches="tight"),
            )
            paths.append(path)
        plt.close(fig)
    return paths
