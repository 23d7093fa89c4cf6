"""The integrated controller's safety envelope: where its collision rate is provably small.

Per sweep point (heading rule, obstacle speed as a fraction of the robot's, turning
radius ``V / U_max``, density, and any other swept key): the collision rate with
the upper end of its 95% Wilson interval, and the collisions split by who closed
the gap at the contact (``robot_closing_speed`` against ``obstacle_closing_speed``):
the ones the obstacle closed faster than the robot are those a heading choice at
constant speed could least avoid. A point is *inside the envelope* when the
upper bound is below 1e-3 (with 10,000 episodes that takes at most 2 collisions).

With the escape search of (a sample of) each point's collisions
(:func:`navexp.analysis.avoidability.classify_study`), the collisions are split into those
no heading choice could have avoided once the obstacle was in range
(``unavoidable``), the others (``avoidable``) and ``undecided``; rates are the
collision rate times the class's share of the searched collisions, and the
avoidable rate's Wilson upper bound is given where every collision was searched.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from navexp.analysis.avoidability import CLASSES
from navexp.analysis.summaries import swept_parameters, wilson_interval

ENVELOPE_BOUND = 1e-3


def with_axes(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with the envelope's axes: ``speed_ratio`` (obstacle speed / robot speed) and
    ``turning_radius`` (V / U_max, m)."""
    return df.assign(
        speed_ratio=df["scenario.obstacle_speed_max"] / df["robot.speed"],
        turning_radius=df["robot.speed"] / df["robot.max_turn_rate"],
    )


def envelope_keys(df: pd.DataFrame) -> list[str]:
    """The columns that tell the sweep points of an envelope study apart."""
    keys = ["scenario", *[c for c in swept_parameters(df) if c != "scenario"]]
    return keys + [k for k in ("speed_ratio", "turning_radius") if k not in keys]


def envelope_table(df: pd.DataFrame, escapes: pd.DataFrame | None = None) -> pd.DataFrame:
    """Collision rates with 95% upper bounds per sweep point of an integrated-controller
    study; with ``escapes`` (searched collisions of it, :func:`navexp.analysis.avoidability.classify_study`)
    also the split by escape class."""
    df = with_axes(df)
    df = df.assign(
        obstacle_closed=df["collision"] & (df["obstacle_closing_speed"] > df["robot_closing_speed"])
    )
    keys = envelope_keys(df)
    out = (
        df.groupby(keys, dropna=False)
        .agg(
            episodes=("collision", "size"),
            collisions=("collision", "sum"),
            obstacle_closed=("obstacle_closed", "sum"),
            success=("success", "mean"),
        )
        .reset_index()
    )
    out["collision_rate"] = out["collisions"] / out["episodes"]
    out["collision_upper"] = wilson_interval(out["collisions"], out["episodes"])[1]
    out["robot_closed_rate"] = (out["collisions"] - out["obstacle_closed"]) / out["episodes"]
    out["obstacle_closed_rate"] = out["obstacle_closed"] / out["episodes"]
    out["inside"] = out["collision_upper"] < ENVELOPE_BOUND
    return out if escapes is None else _with_escape_classes(out, with_axes(escapes), keys)


def _with_escape_classes(out: pd.DataFrame, escapes: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    escapes = escapes.assign(no_return_lead=escapes["contact_time"] - escapes["no_return_time"])
    counts = (
        escapes.groupby(keys, dropna=False)
        .agg(
            searched=("escape_class", "size"),
            **{name: ("escape_class", lambda c, n=name: int((c == n).sum())) for name in CLASSES},
            no_return_lead=("no_return_lead", "median"),
        )
        .reset_index()
    )
    out = out.merge(counts, on=keys, how="left")
    for name in ("searched", *CLASSES):
        out[name] = out[name].fillna(0).astype(np.int64)
    share = out["collision_rate"] / out["searched"].where(out["searched"] > 0)
    for name in CLASSES:
        out[f"{name}_rate"] = np.where(out["collisions"] == 0, 0.0, out[name] * share)
    complete = out["searched"] == out["collisions"]
    upper = wilson_interval(out["avoidable"], out["episodes"])[1]
    out["avoidable_upper"] = np.where(complete, upper, np.nan)
    out["avoidable_inside"] = complete & (out["avoidable_upper"] < ENVELOPE_BOUND)
    return out


def envelope_figure(table: pd.DataFrame, by: str = "controller.heading_rule"):
    """Collision rate (95% Wilson upper bound as the bar's top) against the speed ratio,
    one panel per value of ``by`` and density, one line per turning radius; filled
    markers inside the envelope (upper bound below 1e-3)."""
    cols = sorted(table[by].unique(), key=str) if by in table else [None]
    rows = sorted(table["scenario.density"].unique()) if "scenario.density" in table else [None]
    fig, axes = plt.subplots(
        len(rows),
        len(cols),
        figsize=(4.2 * len(cols), 3.4 * len(rows)),
        sharex=True,
        sharey=True,
        squeeze=False,
    )
    radii = sorted(table["turning_radius"].unique())
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(radii)))
    floor = 1e-5
    for i, density in enumerate(rows):
        for j, value in enumerate(cols):
            ax = axes[i][j]
            part = table
            if value is not None:
                part = part[part[by] == value]
            if density is not None:
                part = part[part["scenario.density"] == density]
            for radius, color in zip(radii, colors, strict=True):
                line = (
                    part[part["turning_radius"] == radius]
                    .groupby("speed_ratio")
                    .agg(
                        rate=("collision_rate", "mean"),
                        upper=("collision_upper", "max"),
                        inside=("inside", "all"),
                    )
                    .reset_index()
                )
                rate = np.maximum(line["rate"], floor)
                ax.errorbar(
                    line["speed_ratio"],
                    rate,
                    yerr=[rate * 0, line["upper"] - rate],
                    color=color,
                    marker="o",
                    capsize=2,
                    ms=4,
                    label=f"V/U_max = {radius:g} m",
                )
                inside = line[line["inside"]]
                ax.scatter(
                    inside["speed_ratio"],
                    np.maximum(inside["rate"], floor),
                    s=50,
                    color=color,
                    edgecolor="k",
                    zorder=3,
                )
                if "unavoidable_rate" in part:
                    trapped = (
                        part[part["turning_radius"] == radius]
                        .groupby("speed_ratio")["unavoidable_rate"]
                        .mean()
                    )
                    ax.plot(
                        trapped.index,
                        np.maximum(trapped.to_numpy(), floor),
                        color=color,
                        ls=":",
                        marker="x",
                        ms=4,
                    )
            ax.axhline(ENVELOPE_BOUND, color="tab:red", lw=0.8, ls="--")
            ax.set_yscale("log")
            ax.set_ylim(floor / 2, 1.0)
            ax.grid(alpha=0.3, which="both")
            ax.set_title(f"{value if value is not None else ''}  density {density}", fontsize=9)
            if i == len(rows) - 1:
                ax.set_xlabel("obstacle speed / robot speed")
            if j == 0:
                ax.set_ylabel("collision rate (bar: 95% upper)")
    axes[0][-1].legend(fontsize="x-small")
    trapped = (
        "; dotted x: collisions no heading choice could avoid"
        if "unavoidable_rate" in table
        else ""
    )
    fig.suptitle(
        "Safety envelope: collision rate, 95% Wilson upper bound; filled: upper < 1e-3 "
        f"(zero drawn at 1e-5){trapped}",
        fontsize=10,
    )
    fig.tight_layout()
    return fig
