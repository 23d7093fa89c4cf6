"""Paired comparisons of two controllers on the same episodes of a study.

Episode ``i`` of a sweep point is the same crowd for every controller (same
seed), so each episode gives a pair of outcomes. For every sweep point (all
parameters but the controller's) that holds the baseline and another
controller, on the episodes both ran (matched by episode and seed):

- success and collision rates of each, and their paired difference (other minus
  baseline) with a 95% interval: the t interval of the mean of the per-episode
  differences (``scipy.stats.ttest_1samp``; for 0/1 outcomes this is the Wald
  interval for paired proportions, with ``n - 1`` in the variance);
- the exact McNemar test on the discordant pairs: ``b`` episodes where only the
  other controller succeeded (collided), ``c`` where only the baseline did; the
  two-sided binomial test of ``b`` in ``b + c`` at 1/2 (``scipy.stats.binomtest``);
- time to goal and path efficiency on the pairs where both succeeded: the mean
  paired difference with the paired t interval (``scipy.stats.ttest_rel``).

Variants of a controller at one point (``controller.look_ahead=2,3,4`` against one VO)
are paired each on its own, so that each episode is in one pair of each comparison.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from navexp.analysis.reports import markdown_rows
from navexp.analysis.summaries import goes_with_the_controller, swept_parameters
from navexp.errors import StudyError

PAIR_KEYS = ["episode", "seed"]
OUTCOMES = ("success", "collision")
MEASURES = ("time_to_goal", "path_efficiency")


def point_columns(df: pd.DataFrame, by: str = "controller") -> list[str]:
    """The columns that tell sweep points apart: the scenario, the controller (when
    ``by`` is another column) and every parameter that varies in the study but ``by``
    (and, when pairing controllers, their own keys and the robot model each drives: see
    :func:`variant_columns`)."""
    swept = [c for c in swept_parameters(df) if c not in ("scenario", by)]
    if by == "controller":
        swept = [c for c in swept if not goes_with_the_controller(c)]
    elif df["controller"].nunique() > 1:  # pairing another key: each controller apart
        swept = ["controller", *swept]
    return ["scenario", *swept]


def variant_columns(df: pd.DataFrame, by: str = "controller") -> list[str]:
    """The columns that vary but tell no sweep points apart: when pairing controllers,
    their own keys and robot models. The rows of one value of ``by`` at a point that
    differ in them are variants of it (``controller.look_ahead=2,3,4``), each paired on
    its own, so that no episode is counted in two pairs."""
    keys = point_columns(df, by)
    return [c for c in swept_parameters(df) if c not in keys and c != by]


def mean_interval(diff: np.ndarray) -> tuple[float, float, float]:
    """Mean of paired differences and its 95% t interval (NaN where undefined)."""
    if len(diff) < 2:
        return (float(diff[0]) if len(diff) else math.nan), math.nan, math.nan
    mean = float(np.mean(diff))
    if np.all(diff == diff[0]):
        return mean, mean, mean  # no spread: the interval is the point
    ci = stats.ttest_1samp(diff, 0.0).confidence_interval(0.95)
    return mean, float(ci.low), float(ci.high)


def mcnemar_exact(other: np.ndarray, base: np.ndarray) -> tuple[int, int, float]:
    """Discordant counts ``(b, c)`` (only ``other`` true, only ``base`` true) and the exact
    two-sided McNemar p-value (1 when there is no discordant pair)."""
    b = int(np.sum(other & ~base))
    c = int(np.sum(~other & base))
    p = stats.binomtest(b, b + c, 0.5).pvalue if b + c > 0 else 1.0
    return b, c, float(p)


def compare_pairs(other: pd.DataFrame, base: pd.DataFrame) -> dict[str, float]:
    """The paired statistics of two controllers' rows of one sweep point."""
    pairs = other.merge(base, on=PAIR_KEYS, suffixes=("", "_base"))
    out: dict[str, float] = {"pairs": len(pairs)}
    for name in OUTCOMES:
        a = pairs[name].to_numpy(bool)
        b = pairs[f"{name}_base"].to_numpy(bool)
        out[f"{name}_rate"] = float(a.mean()) if len(a) else math.nan
        out[f"{name}_rate_base"] = float(b.mean()) if len(b) else math.nan
        diff, lo, hi = mean_interval(a.astype(float) - b.astype(float))
        out[f"{name}_diff"], out[f"{name}_diff_low"], out[f"{name}_diff_high"] = diff, lo, hi
        only_a, only_b, p = mcnemar_exact(a, b)
        out[f"{name}_only"], out[f"{name}_only_base"], out[f"{name}_mcnemar_p"] = only_a, only_b, p
    both = pairs[pairs["success"] & pairs["success_base"]]
    out["both_succeeded"] = len(both)
    for name in MEASURES:
        diff = both[name].to_numpy(float) - both[f"{name}_base"].to_numpy(float)
        out[f"{name}_diff"], out[f"{name}_diff_low"], out[f"{name}_diff_high"] = mean_interval(diff)
    return out


def paired_table(
    df: pd.DataFrame, baseline="vo", progress=None, by: str = "controller"
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Paired statistics of every other value of ``by`` against ``baseline``, per sweep point.

    Parameters
    ----------
    df : pandas.DataFrame
        A study's rows (:func:`navexp.study.store.read_study`).
    baseline : str or value
        The controller (or value of ``by``) the others are compared with.
    progress : callable, optional
        Called with 1 after each point.
    by : str
        The column whose values are paired: ``controller``, or a parameter such as
        ``controller.heading_rule`` (variants of one controller on the same episodes).

    Returns
    -------
    (table, unpaired) : tuple of pandas.DataFrame
        One row per point, value of ``by`` and variant (:func:`variant_columns`, whose
        values it holds) against each variant of the baseline (``baseline`` names the
        variant where there are several), with its statistics; and the points and
        controllers left without a partner (with the reason), never dropped silently.

    Raises
    ------
    StudyError
        The study does not hold ``baseline`` and another controller.
    """
    if by not in df:
        raise StudyError(f"by={by!r}: not a column of the study")
    values = sorted(df[by].dropna().unique(), key=str)
    baseline = _as_value(baseline, values)
    if baseline not in values:
        raise StudyError(
            f"baseline={baseline!r}: the study's {by} takes only {', '.join(map(str, values))}"
        )
    others = [v for v in values if v != baseline]
    if not others:
        raise StudyError(f"the study holds one {by} ({baseline}): a paired comparison needs two")
    keys = point_columns(df, by)
    variant_keys = variant_columns(df, by)
    rows, unpaired = [], []
    for point, group in df.groupby(keys, dropna=False, sort=True):
        point = dict(zip(keys, point if isinstance(point, tuple) else (point,), strict=True))
        bases = _variants(group[group[by] == baseline], variant_keys, point)
        for name in others:
            mine = _variants(group[group[by] == name], variant_keys, point)
            if not mine or not bases:
                missing = name if not mine else baseline
                held = name if not bases else baseline
                unpaired.append(
                    {
                        **point,
                        by: held,
                        "episodes": sum(len(r) for _, r in mine or bases),
                        "reason": f"no {missing} rows at this point",
                    }
                )
                continue
            for variant, mine_rows in mine:
                for base_variant, base_rows in bases:
                    label = _variant_label(baseline, base_variant, len(bases))
                    stats_ = compare_pairs(mine_rows, base_rows)
                    lost = len(mine_rows) + len(base_rows) - 2 * stats_["pairs"]
                    if lost:
                        unpaired.append(
                            {
                                **point,
                                by: f"{_variant_label(name, variant, len(mine))}/{label}",
                                "episodes": lost,
                                "reason": "episodes without a partner (other seeds or episodes)",
                            }
                        )
                    if stats_["pairs"]:  # else all of them are listed as without a partner
                        rows.append({**point, by: name, **variant, "baseline": label, **stats_})
        if progress is not None:
            progress(1)
    return pd.DataFrame(rows), pd.DataFrame(unpaired)


def _variants(rows: pd.DataFrame, variant_keys: list[str], point: dict) -> list:
    """``rows`` (of one value of ``by`` at a point) by variant: ``[(variant, rows)]``, a
    variant being its values of ``variant_keys`` (a dict). An episode that a variant holds
    twice would be paired twice: refused."""
    if rows.empty:
        return []
    groups = rows.groupby(variant_keys, dropna=False, sort=True) if variant_keys else [((), rows)]
    out = []
    for values, group in groups:
        values = values if isinstance(values, tuple) else (values,)
        variant = dict(zip(variant_keys, values, strict=True))
        if group.duplicated(PAIR_KEYS).any():
            raise StudyError(
                f"{point} {variant}: an episode is held twice at this point; a paired "
                "comparison would count it twice"
            )
        out.append((variant, group))
    return out


def _variant_label(name, variant: dict, variants: int):
    """``name`` (as it is), or where it has several variants at the point, text naming
    it with the keys of its variant."""
    given = [f"{k}={v}" for k, v in variant.items() if not pd.isna(v)]
    return f"{name} ({', '.join(given)})" if variants > 1 and given else name


def _as_value(text, values):
    """``text`` (from the command line) as one of ``values`` (bools and numbers too)."""
    for v in values:
        if str(v).lower() == str(text).lower():
            return v
    return text


def markdown(table: pd.DataFrame, unpaired: pd.DataFrame, digits: int = 4) -> str:
    """The paired table (and the unpaired list) as Markdown."""
    cols = [c for c in table.columns if not c.endswith(("_low", "_high"))]
    show = table[cols].copy()
    for name in (*OUTCOMES, *MEASURES):
        if f"{name}_diff" in table:
            show[f"{name}_diff"] = [
                f"{d:+.{digits}f} [{lo:+.{digits}f}, {hi:+.{digits}f}]"
                for d, lo, hi in table[
                    [f"{name}_diff", f"{name}_diff_low", f"{name}_diff_high"]
                ].itertuples(index=False)
            ]
    lines = [markdown_rows(show, digits)]
    if len(unpaired):
        lines += ["", "Without a partner:", "", markdown_rows(unpaired, digits)]
    return "\n".join(lines) + "\n"
