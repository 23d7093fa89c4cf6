"""The paired comparison's figure (``pipelines/compare.py``): the success and collision
differences of each controller (or value of ``by``) against the baseline, on the same
episodes, with their 95% intervals (statistics: :mod:`navexp.analysis.paired`)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd

from navexp.analysis.styles import controller_style
from navexp.analysis.summaries import parameter_label


def paired_figure(table: pd.DataFrame, x: str, by: str = "controller"):
    """Paired success and collision differences (other minus baseline) with their 95%
    intervals against ``x``, one line per value of ``by``, variant, baseline and
    combination of the other point columns; the legend below the panels."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), sharex=True)
    points = list(table.columns[: table.columns.get_loc(by)])  # the point columns
    others = [c for c in points if c != x]
    variants = list(
        table.columns[table.columns.get_loc(by) + 1 : table.columns.get_loc("baseline")]
    )
    lines = [by, *variants, "baseline", *others]
    several = bool(table.duplicated([*points, by, "baseline"]).any())  # variants of one value
    for i, (key, rows) in enumerate(table.groupby(lines, dropna=False)):
        named = dict(zip(lines, key, strict=True))
        label = ", ".join(
            [f"{named[by]} - {named['baseline']}"]
            + [f"{k}={named[k]}" for k in (*variants, *others) if not pd.isna(named[k])]
        )
        rows = rows.sort_values(x)
        xs = rows[x].astype(str) if rows[x].dtype in (object, bool) else rows[x]
        drawn = controller_style(str(named[by])) if by == "controller" else None
        style = {"color": drawn.color, "marker": drawn.marker} if drawn else {"marker": "o"}
        if several:  # a controller's variants: a colour each (its marker stays)
            style["color"] = plt.cm.tab10(i % 10)
        for ax, name in zip(axes, ("success", "collision"), strict=True):
            err = [
                rows[f"{name}_diff"] - rows[f"{name}_diff_low"],
                rows[f"{name}_diff_high"] - rows[f"{name}_diff"],
            ]
            ax.errorbar(xs, rows[f"{name}_diff"], yerr=err, capsize=4, label=label, **style)
    for ax, name in zip(axes, ("success", "collision"), strict=True):
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xlabel(parameter_label(x))
        ax.set_ylabel(f"{name} rate difference (paired)")
        ax.grid(alpha=0.3)
    pairs = int(table["pairs"].min()) if len(table) else 0
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 3), fontsize="small")
    fig.suptitle(
        f"Paired differences on the same episodes, 95% intervals (at least {pairs:,} pairs a point)"
    )
    fig.tight_layout(rect=(0, 0.1 + 0.04 * (len(labels) // 3), 1, 1))
    return fig
