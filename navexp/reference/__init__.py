"""Plain-NumPy reference of every kernel: the correctness oracle and the speed baseline.

Written for clarity, not speed: vectorised over beams, headings, candidates and
obstacles, a Python loop over steps, no culling. Tests check the numba kernels
against these functions; ``pipelines/benchmark.py`` times :func:`run_episode`
against the numba episode kernel.

:mod:`~navexp.reference.geometry` (shared geometry), :mod:`~navexp.reference.laws`
(the controllers' laws), :mod:`~navexp.reference.episode` (whole episodes).
"""

from navexp.reference.episode import advance_anchors, member_discs, period_gaps, run_episode
from navexp.reference.geometry import (
    arc_points,
    clearance,
    dubins_euler,
    dubins_exact,
    path_min_distance,
    point_segment_distance,
    scan,
    wrap,
)
from navexp.reference.laws import (
    blocked_headings,
    enclosing_radius,
    integrated_control,
    integrated_reference,
    reference_law,
    rule_choice,
    time_to_collision,
    time_to_collision_sampled,
    vo_control,
    vo_reference,
)

__all__ = [
    "advance_anchors",
    "arc_points",
    "blocked_headings",
    "clearance",
    "dubins_euler",
    "dubins_exact",
    "enclosing_radius",
    "integrated_control",
    "integrated_reference",
    "member_discs",
    "path_min_distance",
    "period_gaps",
    "point_segment_distance",
    "reference_law",
    "rule_choice",
    "run_episode",
    "scan",
    "time_to_collision",
    "time_to_collision_sampled",
    "vo_control",
    "vo_reference",
    "wrap",
]
