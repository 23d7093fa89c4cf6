"""The integrated controller's safety envelope: where its collision rate is provably small.

Per sweep point (heading rule, obstacle speed as a fraction of the robot's, turning
radius ``V / U_max``, density, and any other swept key): the collision rate with
the upper end of its 95% Wilson interval, and the collisions split by who closed
the gap at the contact (``robot_closing_speed`` against ``obstacle_closing_speed``):
the ones the obstacle closed faster than the robot are those a heading choice at
constant speed could least avoid. A point is *inside the envelope* when the
upper bound is below 1e-3 (with 10,000 episodes that takes at most 2 collisions).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from navexp.figures import swept_parameters, wilson_interval

ENVELOPE_BOUND = 1e-3


def envelope_table(df: pd.DataFrame) -> pd.DataFrame:
    """Collision rates with 95% upper bounds per sweep point of an integrated-controller study."""
    df = df.assign(
        speed_ratio=df["scenario.obstacle_speed_max"] / df["robot.speed"],
        turning_radius=df["robot.speed"] / df["robot.max_turn_rate"],
        obstacle_closed=df["collision"]
        & (df["obstacle_closing_speed"] > df["robot_closing_speed"]),
    )
    keys = ["scenario", *[c for c in swept_parameters(df) if c != "scenario"]]
    keys += [k for k in ("speed_ratio", "turning_radius") if k not in keys]
    out = df.groupby(keys, dropna=False).agg(
        episodes=("collision", "size"), collisions=("collision", "sum"),
        obstacle_closed=("obstacle_closed", "sum"), success=("success", "mean"),
    ).reset_index()  # fmt: skip
    out["collision_rate"] = out["collisions"] / out["episodes"]
    out["collision_upper"] = wilson_interval(out["collisions"], out["episodes"])[1]
    out["robot_closed_rate"] = (out["collisions"] - out["obstacle_closed"]) / out["episodes"]
    out["obstacle_closed_rate"] = out["obstacle_closed"] / out["episodes"]
    out["inside"] = out["collision_upper"] < ENVELOPE_BOUND
    return out


def envelope_figure(table: pd.DataFrame, by: str = "controller.heading_rule"):
    """Collision rate (95% Wilson upper bound as the bar's top) against the speed ratio,
    one panel per value of ``by`` and density, one line per turning radius; filled
    markers inside the envelope (upper bound below 1e-3)."""
    cols = sorted(table[by].unique(), key=str) if by in table else [None]
    rows = sorted(table["scenario.density"].unique()) if "scenario.density" in table else [None]
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(4.2 * len(cols), 3.4 * len(rows)),
                             sharex=True, sharey=True, squeeze=False)  # fmt: skip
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
                line = part[part["turning_radius"] == radius].groupby("speed_ratio").agg(
                    rate=("collision_rate", "mean"), upper=("collision_upper", "max"),
                    inside=("inside", "all")).reset_index()  # fmt: skip
                rate = np.maximum(line["rate"], floor)
                ax.errorbar(line["speed_ratio"], rate, yerr=[rate * 0, line["upper"] - rate],
                            color=color, marker="o", capsize=2, ms=4,
                            label=f"V/U_max = {radius:g} m")  # fmt: skip
                inside = line[line["inside"]]
                ax.scatter(inside["speed_ratio"], np.maximum(inside["rate"], floor), s=50,
                           color=color, edgecolor="k", zorder=3)  # fmt: skip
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
    fig.suptitle("Safety envelope: collision rate, 95% Wilson upper bound; filled: upper < 1e-3 "
                 "(zero collisions drawn at 1e-5)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    return fig
