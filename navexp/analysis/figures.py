"""Figures of a study (no simulation here): rates with Wilson intervals, time to goal
and path efficiency, minimum clearance, trajectories from traces, and
:func:`make_figures`, which writes them all for ``pipelines/plot.py``."""

from __future__ import annotations

import logging
import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from navexp.analysis.styles import controller_style
from navexp.errors import ConfigError
from navexp.metrics import label as metric_label
from navexp.study.atomic_files import replace_atomically
from navexp.study.store import parameter_fields, read_study, read_traces

log = logging.getLogger("navexp")

FIGURE_DIR = "_figures"  # a leading "_" keeps it out of pandas.read_parquet(study_dir)
Z95 = 1.959963984540054  # two-sided 95% normal quantile


def wilson_interval(successes, n, z: float = Z95):
    """Wilson score interval of a binomial proportion (Wilson, JASA 1927).

    Parameters
    ----------
    successes, n : array_like
        Counts; ``n > 0``.
    z : float
        Normal quantile (1.96 for 95%).

    Returns
    -------
    (ndarray, ndarray)
        Lower and upper bounds.
    """
    k = np.asarray(successes, dtype=float)
    n = np.asarray(n, dtype=float)
    p = k / n
    denom = 1 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denom
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denom
    return np.clip(centre - half, 0.0, p), np.clip(centre + half, p, 1.0)


def swept_parameters(df: pd.DataFrame) -> list[str]:
    """Parameter columns (and ``scenario``) that take more than one value in ``df``."""
    candidates = ["scenario"] + [c for c in parameter_fields() if c in df.columns]
    return [c for c in candidates if df[c].nunique(dropna=True) > 1]


def _series(df: pd.DataFrame, x: str):
    """Lines to draw: one per controller and combination of the other swept parameters.

    Yields ``(label, style, rows)``; the controller's registered style
    (:func:`navexp.analysis.styles.controller_style`) sets the line style and marker
    (and the colour when nothing else is swept), the other parameters a colour from
    viridis.
    """
    others = [p for p in swept_parameters(df) if p != x]
    combos = sorted(df.groupby(others, dropna=False).groups) if others else [()]
    for key, rows in df.groupby(["controller"] + others, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        controller, rest = key[0], key[1:]
        drawn = controller_style(str(controller))
        label = ", ".join([drawn.label] + [f"{k}={v}" for k, v in zip(others, rest, strict=True)])
        style = {"ls": drawn.linestyle, "marker": drawn.marker}
        if others:
            rest = rest if len(others) > 1 else rest[0]
            style["color"] = plt.cm.viridis(combos.index(rest) / max(len(combos) - 1, 1))
        else:
            style["color"] = drawn.color
        yield label, style, rows


def _legend(ax, n_lines: int) -> None:
    if n_lines > 4:  # many lines: keep the legend off the data
        ax.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.02, 1.0))
    else:
        ax.legend(fontsize="small")


def rate_summary(df: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Episodes, success and collision rates with 95% Wilson intervals per group."""
    g = df.groupby(by, dropna=False)
    out = g.agg(
        episodes=("success", "size"),
        successes=("success", "sum"),
        collisions=("collision", "sum"),
        timeouts=("timeout", "sum"),
        time_to_goal=("time_to_goal", "mean"),
        path_efficiency=("path_efficiency", "mean"),
        min_clearance=("min_clearance", "median"),
    ).reset_index()
    for name, col in (("success", "successes"), ("collision", "collisions")):
        out[f"{name}_rate"] = out[col] / out["episodes"]
        lo, hi = wilson_interval(out[col], out["episodes"])
        out[f"{name}_lo"], out[f"{name}_hi"] = lo, hi
    return out


def rates_figure(df: pd.DataFrame, x: str):
    """Success and collision rate against ``x`` per controller, 95% Wilson intervals."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
    n_lines = 0
    for label, style, rows in _series(df, x):
        n_lines += 1
        s = rate_summary(rows, [x]).sort_values(x)
        for ax, name in zip(axes, ("success", "collision"), strict=True):
            rate = s[f"{name}_rate"]
            err = np.clip([rate - s[f"{name}_lo"], s[f"{name}_hi"] - rate], 0.0, None)
            ax.errorbar(s[x], rate, yerr=err, capsize=3, label=label, **style)
    for ax, name in zip(axes, ("success", "collision"), strict=True):
        ax.set_xlabel(x)
        ax.set_ylabel(f"{name} rate")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    _legend(axes[1], n_lines)
    fig.suptitle("Outcome rates (95% Wilson intervals)")
    fig.tight_layout()
    return fig


def _mean_ci(values: pd.Series) -> tuple[float, float]:
    v = values.dropna()
    if len(v) == 0:
        return math.nan, math.nan
    half = Z95 * v.std(ddof=1) / math.sqrt(len(v)) if len(v) > 1 else 0.0
    return float(v.mean()), float(half)


def efficiency_figure(df: pd.DataFrame, x: str):
    """Time to goal and path efficiency (successful episodes) against ``x``, mean +- 95% CI."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
    n_lines = 0
    for label, style, rows in _series(df, x):
        n_lines += 1
        for ax, metric in zip(axes, ("time_to_goal", "path_efficiency"), strict=True):
            stats = [(v, *_mean_ci(g[metric])) for v, g in rows.groupby(x)]
            xs = [v for v, _, _ in stats]  # numbers, or categories such as scenario.dataset
            mean = np.array([m for _, m, _ in stats])
            half = np.array([h for _, _, h in stats])
            ax.errorbar(xs, mean, yerr=half, capsize=3, label=label, **style)
    axes[0].set_ylabel(metric_label("time_to_goal"))
    axes[1].set_ylabel(metric_label("path_efficiency"))
    for ax in axes:
        ax.set_xlabel(x)
        ax.grid(alpha=0.3)
    _legend(axes[1], n_lines)
    fig.suptitle("Successful episodes (mean, 95% CI)")
    fig.tight_layout()
    return fig


def clearance_figure(df: pd.DataFrame, d_safe: float | None = None, radius: float | None = None):
    """Distribution (empirical CDF) of each episode's minimum clearance per controller."""
    fig, ax = plt.subplots(figsize=(6, 4))
    finite = df[np.isfinite(df["min_clearance"])]
    for controller, rows in finite.groupby("controller"):
        v = np.sort(rows["min_clearance"].to_numpy())
        drawn = controller_style(controller)
        ax.step(
            v,
            np.arange(1, len(v) + 1) / len(v),
            where="post",
            label=drawn.label,
            color=drawn.color,
            ls=drawn.linestyle,
        )
    if radius is not None:
        ax.axvline(radius, color="k", ls=":", label="robot radius (collision)")
    if d_safe is not None:
        ax.axvline(d_safe, color="k", ls="--", label="d_safe")
    ax.set_xlabel(metric_label("min_clearance"))
    ax.set_ylabel("fraction of episodes")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    return fig


def trajectory_figure(
    robot: pd.DataFrame, obstacles: pd.DataFrame, target_radius: float = 0.5, instants: int = 5
):
    """Every traced controller's path through the same crowd; obstacles at a few instants,
    fading.

    Parameters
    ----------
    robot, obstacles : pandas.DataFrame
        Trace rows of one episode (columns ``controller, t, x, y, target_x, target_y`` and
        ``controller, t, obstacle, x, y, radius``); obstacles are drawn from the
        longest trace (the crowd is the same for every controller).
    """
    fig, ax = plt.subplots(figsize=(9, 6))
    longest = obstacles.groupby("controller")["t"].max().idxmax()
    crowd = obstacles[obstacles["controller"] == longest]
    times = np.unique(crowd["t"])
    picks = times[np.linspace(0, len(times) - 1, min(instants, len(times))).astype(int)]
    for i, t in enumerate(picks):
        alpha = 0.15 + 0.6 * (i + 1) / len(picks)
        for row in crowd[crowd["t"] == t].itertuples():
            ax.add_patch(plt.Circle((row.x, row.y), row.radius, color="grey", alpha=alpha, lw=0))
    for controller, rows in robot.groupby("controller"):
        rows = rows.sort_values("t")
        drawn = controller_style(controller)
        ax.plot(
            rows["x"], rows["y"], color=drawn.color, ls=drawn.linestyle, lw=2, label=drawn.label
        )
        ax.plot(rows["x"].iloc[-1], rows["y"].iloc[-1], "x", color=drawn.color)
    first_rows = robot.sort_values("t").iloc[0]
    target = (first_rows["target_x"], first_rows["target_y"])
    ax.add_patch(plt.Circle(target, target_radius, color="tab:green", alpha=0.5, label="target"))
    ax.plot(first_rows["x"], first_rows["y"], "ko", label="start")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    n = robot["controller"].nunique()
    who = "both controllers" if n == 2 else f"{n} controllers"
    at = ", ".join(f"{t:.0f}" for t in picks)
    ax.set_title(f"Same crowd, {who} (obstacles at t = {at} s, darker = later)")
    ax.legend(fontsize="small", loc="upper left")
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
    x = x or (swept[0] if swept else "controller")  # a swept parameter that the study has
    if x not in df.columns or df[x].isna().all():
        raise ConfigError(
            f"x={x!r}: not a parameter of {study_dir} (swept: {', '.join(swept) or 'none'})"
        )
    figures = {
        "rates": rates_figure(df, x),
        "efficiency": efficiency_figure(df[df.success], x),
        "clearance": clearance_figure(
            df,
            d_safe=float(df["controller.d_safe"].median()),
            radius=float(df["robot.radius"].median()),
        ),
    }
    robot = read_traces(study_dir, "robot")
    seed = paired_episode(robot, df)
    if seed is not None:
        obstacles = read_traces(study_dir, "obstacles")
        row = df[df.seed == seed].iloc[0]
        figures["trajectories"] = trajectory_figure(
            robot[robot.seed == seed],
            obstacles[obstacles.seed == seed],
            target_radius=float(row["scenario.target_radius"]),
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
            replace_atomically(path, lambda tmp, f=fmt, g=fig: g.savefig(tmp, dpi=150, format=f))
            paths.append(path)
        plt.close(fig)
    return paths


def paired_figure(table: pd.DataFrame, x: str, by: str = "controller"):
    """Paired success difference (other minus baseline) with its 95% interval against
    ``x``, one line per value of ``by`` and combination of the other point columns."""
    fig, ax = plt.subplots(figsize=(6.5, 4))
    others = [c for c in table.columns[: table.columns.get_loc(by)] if c != x]
    for key, rows in table.groupby([by, *others], dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        label = ", ".join(
            [f"{key[0]} - {rows['baseline'].iloc[0]}"]
            + [f"{k}={v}" for k, v in zip(others, key[1:], strict=True)]
        )
        rows = rows.sort_values(x)
        err = [
            rows["success_diff"] - rows["success_diff_low"],
            rows["success_diff_high"] - rows["success_diff"],
        ]
        ax.errorbar(
            rows[x].astype(str) if rows[x].dtype == object else rows[x],
            rows["success_diff"],
            yerr=err,
            capsize=3,
            marker="o",
            label=label,
        )
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel(x)
    ax.set_ylabel("success rate difference (paired)")
    ax.grid(alpha=0.3)
    _legend(ax, len(ax.lines))
    ax.set_title("Paired success difference, same episodes (95% t interval)")
    fig.tight_layout()
    return fig
