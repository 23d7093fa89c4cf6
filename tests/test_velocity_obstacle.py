"""The VO baseline: time to collision against dense sampling; choice properties."""

import math

import numpy as np
import pytest

from navexp import reference
from navexp.kernels.controllers.given_discs import group_discs, single_discs
from navexp.kernels.controllers.velocity_obstacle import (
    Workspace,
    decide,
    nearest_first,
    observe,
    workspace,
)
from navexp.kernels.controllers.vo_geometry import time_to_collision
from navexp.kernels.enclosing_circle import enclosing_circle
from tests.helpers.kernel_records import obstacles, setup, vo_params


def vo_workspace(discs, params=None):
    """An episode's workspace holding ``discs`` (rows x, y, vx, vy, r), set directly
    (``observe`` is not called)."""
    n = len(discs)
    zeros = np.zeros(max(n, 1))
    room = obstacles(zeros, zeros, zeros, zeros, zeros, np.arange(max(n, 1)), zeros, zeros)
    beams = (np.zeros(1), np.ones(1), np.zeros(1))  # VO has no scan
    ws = workspace(params or vo_params(), setup(), beams, room)
    ws.discs[:, :n] = np.reshape(discs, (n, 5)).T
    ws.count[0] = n
    return ws


def vo_control(theta, target_x, target_y, discs, params=None, ws=None):
    """The VO turn rate from (0, 0, theta) given ``discs``: in a new workspace
    (:func:`vo_workspace`), or in ``ws``, which holds them, as a later period does."""
    p = params or vo_params()
    ws = vo_workspace(discs, p) if ws is None else ws
    pose = (float(v) for v in (theta, target_x, target_y))  # one signature: one compile
    return decide(p, setup(), 0.0, 0.0, *pose, 1, 0, ws)


def vo_discs(obs, shape):
    """The discs the VO baseline is given for ``obs`` (:func:`observe`), as rows."""
    single = np.full(1, single_discs(obs))  # as the workspace tells observe
    n = len(obs.x) + len(obs.wall_discs)
    ws = Workspace(
        np.zeros((5, n)),
        None,
        None,
        None,
        None,
        np.zeros(1, dtype=np.int64),
        None,
        None,
        None,
        None,
        single,
        None,
        None,
        None,
        None,
        None,
    )
    observe(vo_params(shape=shape), setup(), 0.0, 0.0, 0.0, obs, 1, 0, ws)
    return ws.discs[:, : ws.count[0]].T


def test_time_to_collision_matches_dense_sampling(rng):
    checked = 0
    for _ in range(600):
        p = rng.uniform(-4, 4, 2)
        w = rng.uniform(-2, 2, 2)
        reach = rng.uniform(0.3, 1.5)
        if np.hypot(*p) < reach:
            continue
        got = time_to_collision(p[0], p[1], w[0], w[1], reach, 5.0)
        want = reference.time_to_collision_sampled(p, w, reach, 5.0)
        if math.isinf(want):
            # only a graze shorter than the sampling step may be missed by sampling
            if not math.isinf(got):
                t = np.linspace(0, 5.0, 2001)
                assert np.hypot(p[0] - w[0] * t, p[1] - w[1] * t).min() > reach - 1e-3
        else:
            assert got == pytest.approx(want, abs=5.0 / 200000 * 2)
            checked += 1
    assert checked > 50


def test_time_to_collision_inside_moving_away_is_free():
    assert time_to_collision(0.5, 0.0, 1.0, 0.0, 1.0, 5.0) == 0.0
    assert time_to_collision(0.5, 0.0, -1.0, 0.0, 1.0, 5.0) == math.inf
    assert time_to_collision(3.0, 0.0, 1.0, 0.0, 1.0, 5.0) == pytest.approx(2.0)
    assert time_to_collision(3.0, 0.0, 1.0, 0.0, 1.0, 1.5) == math.inf


def random_discs(rng, n):
    return np.column_stack(
        [
            rng.uniform(-6, 6, n),
            rng.uniform(-6, 6, n),
            rng.uniform(-0.5, 0.5, n),
            rng.uniform(-0.5, 0.5, n),
            rng.uniform(0.2, 0.5, n),
        ]
    )


def test_never_picks_a_colliding_candidate_when_a_free_one_exists(rng):
    found_free = 0
    for _ in range(200):
        discs = random_discs(rng, int(rng.integers(1, 15)))
        theta = rng.uniform(-math.pi, math.pi)
        u = vo_control(theta, 10.0, 0.0, discs)
        us = np.linspace(-1, 1, 21)
        psi = theta + us * 0.1
        w = np.column_stack([np.cos(psi), np.sin(psi)])
        collide = np.array(
            [
                np.isfinite(
                    reference.time_to_collision(
                        discs[:, :2], wj - discs[:, 2:4], discs[:, 4] + 0.5, 5.0
                    )
                ).any()
                for wj in w
            ]
        )
        j = int(np.argmin(np.abs(us - u)))
        if not collide.all():
            found_free += 1
            assert not collide[j]
        assert u == pytest.approx(
            reference.vo_control(0, 0, theta, (10, 0), discs, 1.0, 1.0, 0.1, 5.0, 21, 0.5)
        )
    assert found_free > 50


def test_dense_crowds_choose_as_every_candidate_against_every_disc(rng):
    # crowds where every candidate mostly collides: the latest collision is chosen with
    # most times left uncomputed, the near discs tried first, those no candidate reaches
    # culled; inside inflated discs (time 0) many candidates tie, and groups of discs
    # share one time (copies), so ties on time are decided by the target direction; a
    # ring closing in gives times of a few ms
    all_collide = tied = 0
    for _ in range(300):
        n = int(rng.integers(20, 120))
        discs = np.column_stack(
            [
                rng.uniform(-9, 9, (n, 2)),
                rng.uniform(-1.5, 1.5, (n, 2)),
                rng.uniform(0.2, 0.6, n),
            ]
        )
        copies = rng.integers(0, n, n // 4)
        discs[rng.integers(0, n, n // 4)] = discs[copies]
        # a ring of discs just beyond reach, closing in: times of a few ms to tell apart
        ring = rng.uniform(-math.pi, math.pi, 6)
        gap = discs[:6, 4] + 0.5 + rng.uniform(0.0, 0.02, 6)
        discs[:6, 0], discs[:6, 1] = gap * np.cos(ring), gap * np.sin(ring)
        discs[:6, 2], discs[:6, 3] = -1.5 * np.cos(ring), -1.5 * np.sin(ring)
        theta = rng.uniform(-math.pi, math.pi)
        target = rng.uniform(-10, 10, 2)
        want = reference.vo_control(0, 0, theta, target, discs, 1.0, 1.0, 0.1, 5.0, 21, 0.5)
        assert vo_control(theta, target[0], target[1], discs) == pytest.approx(want, abs=1e-12)
        us = np.linspace(-1, 1, 21)
        w = np.column_stack([np.cos(theta + us * 0.1), np.sin(theta + us * 0.1)])
        times = np.array(
            [
                reference.time_to_collision(
                    discs[:, :2], wj - discs[:, 2:4], discs[:, 4] + 0.5, 5.0
                ).min()
                for wj in w
            ]
        )
        if np.isfinite(times).all():
            all_collide += 1
            tied += (times == times.max()).sum() > 1
    assert all_collide > 150 and tied > 30


def test_far_fast_discs_among_many_are_seen(rng):
    # reachable culls the discs no candidate can reach: a disc almost as far as it can be
    # and still reach the robot within the horizon, closing fast, must count
    for _ in range(100):
        calm = np.column_stack(
            [
                rng.uniform(-9, -3, (30, 1)),  # behind the robot (it heads along +x)
                rng.uniform(-6, 6, (30, 1)),
                np.full((30, 1), -1.0),  # moving away
                np.zeros((30, 1)),
                np.full((30, 1), 0.3),
            ]
        )
        bearing = rng.uniform(-0.02, 0.02, 1)  # dead ahead, coming straight at it
        closing = (1.0 + 1.5) * 5.0
        dist = 0.8 + closing * rng.uniform(0.6, 0.999, 1)
        fast = np.column_stack(
            [
                dist * np.cos(bearing),
                dist * np.sin(bearing),
                -1.5 * np.cos(bearing),
                -1.5 * np.sin(bearing),
                np.full(1, 0.3),
            ]
        )
        discs = np.vstack([calm, fast])
        want = reference.vo_control(0, 0, 0.0, (10, 0), discs, 1.0, 1.0, 0.1, 5.0, 21, 0.5)
        assert vo_control(0.0, 10.0, 0.0, discs) == pytest.approx(want, abs=1e-12)
        assert want != 0.0  # the fast disc turns it away from the target


def test_a_workspace_kept_from_a_period_at_another_heading_decides_as_a_new_one(rng):
    # decide keeps each candidate's velocity for the heading it was computed at: at the
    # same heading it is used again, at another one never
    differ = 0
    for _ in range(60):
        n = int(rng.integers(5, 40))
        discs = np.column_stack(
            [rng.uniform(-6, 6, (n, 2)), rng.uniform(-1.5, 1.5, (n, 2)), rng.uniform(0.2, 0.6, n)]
        )
        target = rng.uniform(-10, 10, 2)
        before, after = rng.uniform(-math.pi, math.pi, 2)
        ws = vo_workspace(discs)
        first = vo_control(before, *target, discs, ws=ws)
        assert vo_control(before, *target, discs, ws=ws) == first
        later = vo_control(after, *target, discs, ws=ws)
        assert later == vo_control(after, *target, discs)
        differ += later != first
    assert differ > 20  # the two headings' choices differ: a kept velocity would show


def test_no_obstacles_heads_to_target():
    empty = np.zeros((0, 5))
    assert vo_control(0, 0, 10, empty) == 1.0
    assert vo_control(0, 10, 0, empty) == pytest.approx(0.0)


def test_enclosing_circle_is_the_minimal_one(rng):
    for _ in range(50):
        n = int(rng.integers(1, 7))
        xs, ys, rs = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(0.05, 0.8, n)
        cx, cy, r = enclosing_circle(xs, ys, rs, 0, n)
        assert (np.hypot(xs - cx, ys - cy) + rs <= r + 1e-9).all()
        searched = reference.enclosing_radius(np.column_stack([xs, ys, rs]))  # an upper bound
        assert searched - 1e-4 <= r <= searched + 1e-9


def test_vo_obstacles_groups_and_walls():
    ox = np.array([0.0, 1.0, 5.0])
    oy = np.array([0.0, 0.0, 5.0])
    ovx = np.array([0.1, 0.3, 0.0])
    ovy = np.zeros(3)
    orad = np.array([0.5, 0.5, 0.3])
    group = np.array([0, 0, 1])
    gvx, gvy = np.array([0.2, 0.0]), np.zeros(2)
    walls = np.array([[10.0, 0.0]])
    obs = obstacles(ox, oy, ovx, ovy, orad, group, gvx, gvy, wall_discs=walls)
    out = vo_discs(obs, "enclosing")
    assert len(out) == 3
    assert out[0] == pytest.approx([0.5, 0.0, 0.2, 0.0, 1.0])
    assert out[1] == pytest.approx([5.0, 5.0, 0.0, 0.0, 0.3])
    assert out[2] == pytest.approx([10.0, 0.0, 0.0, 0.0, 0.25])
    out = vo_discs(obs, "members")
    assert len(out) == 4
    assert out[1, :3] == pytest.approx([1.0, 0.0, 0.3])


def test_single_discs_tells_groups_of_one_from_larger_groups():
    def obs_of(group):
        n = len(group)
        return obstacles(*np.ones((5, n)), np.asarray(group), np.zeros(n), np.zeros(n))

    assert single_discs(obs_of([0, 1, 2, 3]))
    assert single_discs(obs_of([5]))
    assert not single_discs(obs_of([0, 1, 1, 2]))
    assert not single_discs(obs_of([0, 1, 2, 2]))  # the last pair counts too
    assert not single_discs(obs_of([3, 3, 4]))  # and the first


def test_the_workspace_tells_observe_whether_every_group_is_one_disc():
    beams = (np.zeros(1), np.ones(1), np.zeros(1))  # VO has no scan
    for group, single in (([0, 1, 2], True), ([0, 0, 1], False)):
        obs = obstacles(*np.ones((5, 3)), np.array(group), np.zeros(2), np.zeros(2))
        ws = workspace(vo_params(), setup(), beams, obs)
        assert ws.single[0] == single


def test_single_discs_are_given_as_the_walk_over_groups_gives_them(rng):
    # groups of one, some discs absent (radius <= 0: a recorded pedestrian out of view)
    for _ in range(30):
        n = int(rng.integers(1, 40))
        discs = rng.uniform(-5, 5, (4, n))
        radius = np.where(rng.random(n) < 0.3, rng.choice([0.0, -1.0], n), rng.uniform(0.1, 1, n))
        walls = rng.uniform(-5, 5, (int(rng.integers(0, 4)), 2))
        obs = obstacles(
            *discs, radius, np.arange(n) * 2, np.zeros(2 * n), np.zeros(2 * n), wall_discs=walls
        )
        for shape in ("enclosing", "members"):
            fast = vo_discs(obs, shape)  # single: the present discs copied
            walked = np.zeros((5, n + len(walls)))
            k = group_discs(shape == "members", obs, walked)
            walked = walked.T
            present = radius > 0.0
            assert k == present.sum()
            assert np.array_equal(fast[:k], walked[:k])
            assert np.array_equal(fast[:k], np.column_stack([*discs, radius])[present])
            assert len(fast) == k + len(walls)


def taken_in_turn(d):
    """The order of taking, again and again, the first least value not yet taken."""
    left, order = list(range(len(d))), []
    while left:
        j = left[0]
        for k in left[1:]:
            if d[k] < d[j]:
                j = k
        order.append(j)
        left.remove(j)
    return order


def test_candidates_are_tried_in_the_order_of_taking_the_nearest_in_turn(rng):
    def order_of(d):
        d = np.asarray(d, dtype=float)
        order = np.full(len(d), -1, dtype=np.int64)
        nearest_first(d, np.empty(len(d), dtype=np.bool_), order)
        return list(order)

    # the candidates' own distances, the target anywhere (behind: not one least value),
    # spans of headings up to a full turn and more
    merged = 0
    for _ in range(400):
        m = int(rng.choice([1, 2, 3, 5, 21, 40]))
        theta, target = rng.uniform(-math.pi, math.pi, 2)
        span = rng.choice([0.2, 1.0, 4.0, 8.0])
        psi = theta + np.linspace(-span / 2, span / 2, m)
        d = np.abs((psi - target + math.pi) % (2 * math.pi) - math.pi)
        assert order_of(d) == taken_in_turn(d)
        merged += bool(np.all(np.diff(d[: np.argmin(d) + 1]) < 0))
    assert merged > 200
    # equal values on the two sides (the left one first), next to each other on one
    # side, a least value at either end, a hump, NaN
    for d in (
        [3.0, 2.0, 1.0, 0.0, 1.0, 2.0, 3.0],
        [2.0, 1.0, 0.0, 1.0, 1.5, 2.0, 3.0],
        [2.0, 1.0, 1.0, 0.0, 1.0],
        [0.0, 1.0, 1.0, 2.0],
        [3.0, 2.0, 1.0, 0.0],
        [0.1, 0.2, 0.3, 0.2, 0.1],
        [1.0, math.nan, 0.0, 1.0],
        [math.nan, 1.0, 0.0],
    ):
        assert order_of(d) == taken_in_turn(d), d
