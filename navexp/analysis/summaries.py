"""What the figures and reports summarise a study by: Wilson intervals, the swept
parameters, outcome rates per group, and axis labels from the config declarations."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from navexp.config.describe import field_comments, unit_of
from navexp.run_config import GROUP_CLASSES
from navexp.study.store import parameter_fields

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


def goes_with_the_controller(key: str) -> bool:
    """Whether ``key`` (a dotted column or config key) goes with the controller a run
    chose: its own keys, and the robot model it drives (CrowdNav's ORCA robot is
    holonomic, the others Dubins cars), so that runs of one point differ in it."""
    return key.split(".")[0] == "controller" or key == "robot.model"


def default_x(df: pd.DataFrame) -> str:
    """The x axis of a study's figures: its first numeric swept parameter, else its first
    swept one, else ``controller``."""
    swept = swept_parameters(df)
    numeric = [c for c in swept if pd.api.types.is_numeric_dtype(df[c])]
    return (numeric or swept or ["controller"])[0]


def parameter_label(key: str) -> str:
    """An axis label for a parameter column: the key and its unit, from the field's
    declaration (:mod:`navexp.config.describe`), e.g. ``scenario.density (1/m^2)``."""
    group, _, name = key.partition(".")
    for cls in GROUP_CLASSES.get(group, ()):
        comment = field_comments(cls).get(name)
        if comment is not None:
            unit = unit_of(comment)
            return f"{key} ({unit})" if unit else key
    return key


def episodes_per_point(df: pd.DataFrame, x: str) -> str:
    """``n = N`` episodes per point (or ``n = a-b`` when points differ), for a title."""
    others = [p for p in swept_parameters(df) if p != x]
    sizes = df.groupby(["controller", x, *others], dropna=False).size()
    lo, hi = int(sizes.min()), int(sizes.max())
    return f"n = {lo:,} episodes per point" if lo == hi else f"n = {lo:,}-{hi:,} per point"


def rate_summary(df: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Episodes and success, collision and timeout rates with 95% Wilson intervals per group."""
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
    for name, col in (
        ("success", "successes"),
        ("collision", "collisions"),
        ("timeout", "timeouts"),
    ):
        out[f"{name}_rate"] = out[col] / out["episodes"]
        lo, hi = wilson_interval(out[col], out["episodes"])
        out[f"{name}_lo"], out[f"{name}_hi"] = lo, hi
    return out


def _mean_ci(values: pd.Series) -> tuple[float, float]:
    v = values.dropna()
    if len(v) == 0:
        return math.nan, math.nan
    half = Z95 * v.std(ddof=1) / math.sqrt(len(v)) if len(v) > 1 else 0.0
    return float(v.mean()), float(half)
