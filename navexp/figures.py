"""All figures of a study, from its folder: what ``pipelines/plot.py`` makes."""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from navexp import plots
from navexp.results import read_study
from navexp.study import TRACE_DIR

log = logging.getLogger("navexp")

FIGURE_DIR = "_figures"  # a leading "_" keeps it out of pandas.read_parquet(study_dir)


def read_traces(study_dir: Path, kind: str) -> pd.DataFrame:
    """All ``robot`` or ``obstacles`` trace files of a study (empty frame if none)."""
    files = sorted((Path(study_dir) / TRACE_DIR).glob(f"{kind}-*.parquet"))
    return (
        pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
        if files
        else pd.DataFrame()
    )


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
    if df.empty:
        raise ValueError(f"{study_dir}: no episodes to plot")
    swept = plots.swept_parameters(df)
    x = x or (swept[0] if swept else "scenario.density")
    if x not in df.columns:
        raise ValueError(
            f"x={x!r}: not a column of {study_dir} (swept: {', '.join(swept) or 'none'})"
        )
    figures = {
        "rates": plots.rates_figure(df, x),
        "efficiency": plots.efficiency_figure(df[df.success], x),
        "clearance": plots.clearance_figure(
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
        figures["trajectories"] = plots.trajectory_figure(
            robot[robot.seed == seed], obstacles[obstacles.seed == seed],
            target_radius=float(row["scenario.target_radius"]),
        )  # fmt: skip
    else:
        log.warning("no traced episode run by both controllers: no trajectory figure")
    out = study_dir / FIGURE_DIR
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figures.items():
        for fmt in formats:
            path = out / f"{name}.{fmt}"
            fig.savefig(path, dpi=150)
            paths.append(path)
        plt.close(fig)
    return paths
