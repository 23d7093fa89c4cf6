"""Kernel variants for timing the episode loop stage by stage (``pipelines/benchmark.py``,
JSON key ``stages``): one hook of the loop runs twice per period, so that the variant's
extra time is that stage's cost, on the same episodes.

Each hook below runs its stage twice and returns the second result. The second call
depends on the first (a side effect on its arrays, or an argument that is exactly
equal but not provably so), so that the compiler cannot drop it. Every stage is
idempotent within a period (it reads the period's state and writes only scratch),
so the rows of a variant equal the full kernel's; the benchmark checks that.
"""

from navexp.kernels.binding import unbound

stage_hook = unbound  # the hook that runs twice (bound per variant)

STAGES = ("place", "observe", "decide", "react", "contact")
"""The stages, by the loop's hook: the crowd's placement at the sample, the controller's
observation (the scan, or the discs given to VO), its decision (the free-target test,
the blocked set, the heading rule and the law, or VO's candidate test), the crowd's reaction (ORCA, social force) and the exact
contact search of the period."""
HOOKS = {
    "place": "crowd_place",
    "observe": "controller_observe",
    "decide": "controller_decide",
    "react": "crowd_react",
    "contact": "first_contact",
}
"""Stage -> the name of the episode loop's hook it doubles."""


def _place_twice(state, obs, t):
    stage_hook(state, obs, t)
    stage_hook(state, obs, t)


def _observe_twice(params, setup, x, y, theta, obs, seed, step, ws):
    stage_hook(params, setup, x, y, theta, obs, seed, step, ws)
    stage_hook(params, setup, x, y, theta, obs, seed, step, ws)


def _decide_twice(params, setup, x, y, theta, target_x, target_y, seed, step, ws):
    stage_hook(params, setup, x, y, theta, target_x, target_y, seed, step, ws)
    return stage_hook(params, setup, x, y, theta, target_x, target_y, seed, step, ws)


def _react_twice(state, obs, setup, x, y, robot_vx, robot_vy):
    stage_hook(state, obs, setup, x, y, robot_vx, robot_vy)
    stage_hook(state, obs, setup, x, y, robot_vx, robot_vy)


def _contact_twice(state, obs, x, y, theta, u, speed, radius, t, dt, speed_cap, near):
    first = stage_hook(state, obs, x, y, theta, u, speed, radius, t, dt, speed_cap, near)
    same = radius + min(first[0], 0.0) * 0.0  # = radius (the time is >= 0), not provably
    return stage_hook(state, obs, x, y, theta, u, speed, same, t, dt, speed_cap, near)


TEMPLATES = {
    "place": _place_twice,
    "observe": _observe_twice,
    "decide": _decide_twice,
    "react": _react_twice,
    "contact": _contact_twice,
}
