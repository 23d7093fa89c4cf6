"""The integrated controller's heading rules (step 3 when the target is blocked) on
hand-built blocked sets and on a wide static obstacle, step by step."""

import math

import numpy as np
import pytest

from navexp import reference
from navexp.kernels.controllers import heading_rules, integrated
from navexp.kernels.controllers.heading_rules import ahead_index
from navexp.kernels.dubins import dubins_step
from navexp.kernels.sensing import beam_offsets
from tests.helpers.kernel_records import integrated_params, obstacles, setup
from tests.helpers.pipelines import run_cli

OFFSETS = beam_offsets(360, 2 * math.pi)  # one heading per degree: -179.5, ..., 179.5 deg


def blocked_between(*intervals):
    """A blocked grid: headings (deg, relative to the current one) inside any interval."""
    deg = np.degrees(OFFSETS)
    return np.any([(deg >= lo) & (deg <= hi) for lo, hi in intervals], axis=0)


def choose(rule, target_deg, blocked, side):
    k = integrated.rule_heading(
        integrated_params(heading_rule=rule),
        setup(),
        math.radians(target_deg),
        OFFSETS,
        blocked,
        side,
        ahead_index(OFFSETS),
    )
    return round(float(np.degrees(OFFSETS[k])), 6)


def test_keep_side_keeps_the_side_where_nearest_flips():
    # the target straight ahead (0 deg) stays blocked while the blocked interval around
    # it slides left: the nearer boundary is first the right one, then the left one
    first = blocked_between((-20, 25))
    then = blocked_between((-30, 15))
    near, keep = np.zeros(1, np.int64), np.zeros(1, np.int64)
    assert choose("nearest", 0, first, near) == -20.5
    assert choose("nearest", 0, then, near) == 15.5  # flips to the left
    assert choose("keep_side", 0, first, keep) == -20.5 and keep[0] == -1  # commits right
    assert choose("keep_side", 0, then, keep) == -30.5 and keep[0] == -1  # stays right
    # nothing free on the kept side: the nearest of all, the side still kept
    assert choose("keep_side", 0, blocked_between((-180, 15)), keep) == 15.5 and keep[0] == -1


def test_reachable_stays_in_the_free_arc_of_the_current_heading():
    # target at -60 deg behind a blocked sector [-75, -10]; the current heading (0) is free
    # from -9.5 to 79.5 deg: nearest jumps across the sector, reachable does not
    blocked = blocked_between((-75, -10), (80, 100))
    side = np.zeros(1, np.int64)
    assert choose("nearest", -60, blocked, side) == -75.5
    assert choose("reachable", -60, blocked, side) == -9.5
    # the current heading blocked: reachable falls back to nearest
    assert choose("reachable", -60, blocked_between((-75, 10)), side) == -75.5


def test_rules_agree_with_the_reference_on_random_blocked_sets():
    rng = np.random.default_rng(4)
    for _ in range(300):
        lo = rng.uniform(-180, 180, 3)
        blocked = blocked_between(*zip(lo, lo + rng.uniform(5, 90, 3), strict=True))
        target = rng.uniform(-180, 180)
        for rule in ("nearest", "keep_side", "reachable"):
            start = int(rng.choice([-1, 0, 1]))
            ours, ref = np.array([start]), [start]
            free = np.flatnonzero(~blocked)
            if not len(free):
                continue
            got = choose(rule, target, blocked, ours)
            want = np.degrees(
                OFFSETS[reference.rule_choice(free, OFFSETS, math.radians(target), rule, ref)]
            )
            assert got == pytest.approx(want) and ours[0] == ref[0]


def _targets(offsets, rng):
    """Targets that make ties: on grid headings, half-way between two (also across the
    back, at pi), a little (within and beyond TIE_EPS) off those, and at random."""
    step = offsets[1] - offsets[0]
    exact = np.concatenate([offsets, offsets[:-1] + 0.5 * step, [math.pi, -math.pi + 1e-12]])
    shifts = np.array([0.0, 4e-10, -4e-10, 1.5e-9, -1.5e-9, 3e-9])
    near = (rng.choice(exact, 60)[:, None] + shifts).ravel()
    return np.concatenate([near, rng.uniform(-math.pi, math.pi, 60)])


@pytest.mark.parametrize(
    "beams, fov",
    [(9, 2 * math.pi), (36, 2 * math.pi), (360, 2 * math.pi), (720, 2 * math.pi), (120, 4.0)],
)
def test_a_free_run_gives_what_a_scan_of_every_heading_gives(beams, fov):
    # nearest_in_free_run tries a few headings of the run; nearest_free tries all of them
    offsets = beam_offsets(beams, fov)
    free = np.zeros(beams, dtype=np.bool_)
    rng = np.random.default_rng(beams)
    runs = [(0, beams), (0, beams // 2), (beams // 2, beams - beams // 2), (1, beams - 2)]
    runs += [(int(s), int(rng.integers(1, beams - s + 1))) for s in rng.integers(0, beams, 12)]
    fast = 0
    for start, length in runs:
        for target in _targets(offsets, rng):
            got = heading_rules.nearest_in_free_run(target, offsets, free, start, length)
            want = heading_rules.nearest_free(target, offsets, free, start, length, 0)
            assert got == want, (start, length, target)
            fast += length > 8
    assert fast > 0  # the few-headings path was taken, not only the full scan


@pytest.mark.parametrize("beams", [9, 10, 36, 359, 360, 361, 1440])
def test_nearest_free_on_the_circle_gives_what_a_scan_of_every_heading_gives(beams):
    # choose_free_heading walks from the target to the first free heading each way;
    # nearest_free tries every heading. Blocked sets of every kind: none, all, one free
    # heading anywhere, runs around the target, random ones, and the two headings
    # farthest behind the target (the walks' ends, tied on an odd grid)
    offsets = beam_offsets(beams, 2 * math.pi)
    rng = np.random.default_rng(beams)
    sets = [np.zeros(beams, dtype=np.bool_), np.ones(beams, dtype=np.bool_)]
    for k in (0, 1, beams // 2, beams - 1):
        lone = np.ones(beams, dtype=np.bool_)
        lone[k] = False
        sets.append(lone)
    for p_blocked in (0.3, 0.7, 0.95):
        sets += [rng.random(beams) < p_blocked for _ in range(4)]
    for _ in range(6):  # a run blocked, whose ends are the nearest free headings
        run = np.zeros(beams, dtype=np.bool_)
        start, length = rng.integers(beams), rng.integers(1, beams)
        run[(start + np.arange(length)) % beams] = True
        sets.append(run)
    assert heading_rules.walks_circle(offsets) == (beams > 8)  # the walk is taken
    assert not heading_rules.walks_circle(beam_offsets(beams, 6.0))  # not on a part
    for blocked in sets:
        for target in _targets(offsets, rng):
            got = heading_rules.choose_free_heading(target, offsets, blocked)
            want = heading_rules.nearest_free(target, offsets, blocked, 0, beams, 0)
            assert got == want, (target, np.flatnonzero(~blocked)[:8])
    for j in range(0, beams, max(1, beams // 12)):  # the two headings behind the target free
        behind = np.ones(beams, dtype=np.bool_)
        behind[[(j + beams // 2) % beams, (j + beams // 2 + 1) % beams]] = False
        for shift in (0.0, 4e-10, -4e-10, 1.5e-9, -1.5e-9, 0.5 * (offsets[1] - offsets[0])):
            target = offsets[j] + shift
            got = heading_rules.choose_free_heading(target, offsets, behind)
            assert got == heading_rules.nearest_free(target, offsets, behind, 0, beams, 0)


def test_a_wide_obstacle_off_the_heading_step_by_step():
    # a wall x = 2, y in [-5, -0.8]: just right of the heading, across the target at
    # -45 deg (10 m away). Its blocked sector, for C = 3 and d_safe = 0.5 (section 4's
    # half-widths, maximised over the wall's points by hand): from -8.38 deg (the top end,
    # atan(0.8 / 2) - asin(0.5 / 2.154)) down to -60.0 deg (the point at y = -2.598, where
    # rho^2 = C^2 + d_safe^2: atan(2.598 / 2) + asin(0.5 / 3.041)). Nearest heads below
    # it, across the blocked sector (15 deg from the target against 37); reachable above
    # it; keep_side commits to the nearest's side. The scan samples the wall at 1 deg.
    walls = np.array([[2.0, -5.0, 2.0, -0.8]])
    target = (10 * math.cos(-math.pi / 4), 10 * math.sin(-math.pi / 4))
    s = setup()
    beams = (OFFSETS, np.cos(OFFSETS), np.sin(OFFSETS))
    chosen = {}
    for rule in ("nearest", "keep_side", "reachable"):
        p = integrated_params(heading_rule=rule, gain=10.0)
        obs = obstacles([], [], [], [], [], [], [0.0], [0.0])._replace(walls=walls, n_walls=1)
        ws = integrated.workspace(p, s, beams, obs)
        x, y, theta = 0.0, 0.0, 0.0
        path = []
        for step in range(4):
            integrated.observe(p, s, x, y, theta, obs, np.uint64(1), step, ws)
            desired, _, _ = integrated.desired_heading(p, s, x, y, theta, *target, ws)
            path.append((math.degrees(theta + desired), int(ws.side[0])))
            u = integrated.decide(p, s, x, y, theta, *target, np.uint64(1), step, ws)
            x, y, theta = dubins_step(x, y, theta, u, 1.0, 0.1)  # setup(): V = 1 m/s, dt = 0.1 s
        chosen[rule] = path
    first = {rule: path[0][0] for rule, path in chosen.items()}
    assert -61.0 <= first["nearest"] <= -60.0  # the first free grid heading below -60.0
    assert -9.0 <= first["reachable"] <= -8.0  # the first free grid heading above -8.38
    assert first["keep_side"] == first["nearest"]
    assert all(side == -1 for _, side in chosen["keep_side"])  # committed right, all along
    # reachable: every chosen heading lies in the free arc that holds the heading (the
    # robot turns left towards it, never across the wall's sector)
    assert all(-10.0 < h < -8.0 for h, _ in chosen["reachable"])  # along the top end
    assert all(h < -60.0 for h, _ in chosen["nearest"])  # below the sector, across it


def test_unknown_heading_rule_exits_2_with_one_line(tmp_path):
    proc = run_cli(
        "simulate.py",
        "debug=smoke",
        "controller.heading_rule=foo",
        f"study_dir={tmp_path / 's'}",
        check=False,
    )
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1
    assert (
        "controller.heading_rule='foo': must be one of ('nearest', 'keep_side', 'reachable')"
        in lines[0]
    )
    assert not (tmp_path / "s").exists()
