"""The per-episode metrics, declared once: name, Arrow type, unit and meaning.

Everything else is derived from :data:`METRICS`: the kernel's metric columns
(``M_*`` of :mod:`navexp.kernels.records`, in the order of :data:`KERNEL_METRICS`),
the Parquet schema (:func:`navexp.study.store.result_schema`), the result frame
(:func:`navexp.sim.batch.episode_frame`), the README's column table (checked by a
test) and the figures' axis labels (:func:`label`).
"""

from __future__ import annotations

from typing import NamedTuple


class Metric(NamedTuple):
    """One metric column of a study."""

    name: str
    arrow: str  # Arrow type name: "string", "bool", "int64" or "float64"
    unit: str  # "" where it has none
    meaning: str  # one line
    source: str = "kernel"  # "kernel": the episode kernel's; "outcome": derived; "scene": sampled


METRICS = (
    Metric("outcome", "string", "", "success, collision or timeout", "outcome"),
    Metric("success", "bool", "", "the robot reached the target circle", "outcome"),
    Metric("collision", "bool", "", "the robot touched an obstacle or a wall", "outcome"),
    Metric("timeout", "bool", "", "neither, within sim.max_time", "outcome"),
    Metric("time_to_goal", "float64", "s", "time to reach the target; NaN unless success"),
    Metric(
        "path_length",
        "float64",
        "m",
        "distance travelled (steps V dt for the Dubins car, the sum of speed x dt for a holonomic robot)",
    ),
    Metric(
        "path_efficiency",
        "float64",
        "",
        "straight-line distance from start to the target circle / path length; NaN unless success",
    ),
    Metric(
        "min_clearance",
        "float64",
        "m",
        "least distance d(t) from the robot's centre to an obstacle's boundary",
    ),
    Metric("unsafe_time", "float64", "s", "time with d(t) < controller.d_safe"),
    Metric(
        "mean_abs_turn_rate",
        "float64",
        "rad/s",
        "mean absolute turn rate over the episode; NaN for a robot without a turn rate",
    ),
    Metric("steps", "int64", "", "control periods executed"),
    Metric(
        "crowd_min_separation",
        "float64",
        "m",
        "least distance between the boundaries of two crowd members; NaN where the "
        "crowd model does not track it",
    ),
    Metric(
        "crowd_collisions",
        "float64",
        "",
        "contacts begun between crowd members (a count); NaN where not tracked",
    ),
    Metric(
        "contact_bearing",
        "float64",
        "rad",
        "at the first contact, the obstacle's direction relative to the heading, in "
        "(-pi, pi], left positive; NaN unless collision",
    ),
    Metric(
        "obstacle_closing_speed",
        "float64",
        "m/s",
        "at the first contact, the obstacle's velocity component towards the robot; NaN "
        "unless collision",
    ),
    Metric(
        "robot_closing_speed",
        "float64",
        "m/s",
        "at the first contact, the robot's velocity component towards the obstacle; NaN "
        "unless collision",
    ),
    Metric(
        "scene_redraws",
        "int64",
        "",
        "scenes drawn again before this one (a human found no free start in its draw budget)",
        "scene",
    ),
)
"""Every metric column, in the order of the Parquet schema."""
KERNEL_METRICS = tuple(m.name for m in METRICS if m.source == "kernel")
"""The columns of the kernel's metrics array (E, len(KERNEL_METRICS)), in order."""
BY_NAME = {m.name: m for m in METRICS}


def label(name: str) -> str:
    """An axis label for metric ``name``: its name in words and its unit."""
    metric = BY_NAME[name]
    words = metric.name.replace("_", " ")
    return f"{words} ({metric.unit})" if metric.unit else words
