"""The integrated-representation controller: blocked set against a direct per-heading
check, and the properties of the controller (README "Models")."""

import math

import numpy as np
import pytest

from navexp import reference
from navexp.kernels.controllers import integrated
from navexp.kernels.controllers.blocked_set import (
    SPLIT,
    TABLE_BINS,
    UNSURE,
    blocked_half_width,
    blocked_headings,
    change_range,
    half_steps,
    half_steps_table,
    no_table,
    tabled_half_steps,
)
from navexp.kernels.controllers.integrated import choose_free_heading, decide
from navexp.kernels.sensing import beam_offsets
from tests.helpers.kernel_records import integrated_params, setup


def kernel_blocked(ranges, fov, max_range, look_ahead, d_safe, tabled=True):
    """The kernel's blocked set: with the lookup of half-widths where the kernel uses one
    (a full field of view), else computing each."""
    k = len(ranges)
    out = np.zeros(k, dtype=np.bool_)
    lookup = half_steps_table(look_ahead, d_safe, fov / k) if tabled else no_table()
    blocked_headings(ranges, max_range, fov, look_ahead, d_safe, out, lookup)
    return out


def random_ranges(rng, beams, max_range=5.0, p_return=0.3):
    ranges = np.full(beams, max_range)
    hit = rng.random(beams) < p_return
    ranges[hit] = rng.uniform(0.2, max_range, hit.sum())
    return ranges


def control(x, y, theta, tx, ty, ranges, offsets, u_max=1.0, fov=2 * math.pi, **params):
    """The kernel's turn rate on a given scan (records and workspace built here)."""
    p, s = integrated_params(**params), setup(u_max=u_max, fov=fov)
    ws = integrated.workspace(p, s, (offsets, np.cos(offsets), np.sin(offsets)), None)
    ws.ranges[:] = ranges
    pose = (float(v) for v in (x, y, theta, tx, ty))  # one signature: one compile of its twin
    return decide(p, s, *pose, np.uint64(1), 0, ws)


def test_half_width_cases_agree_where_they_meet():
    c, d = 3.0, 0.5
    rho = math.sqrt(c * c + d * d)
    assert blocked_half_width(rho - 1e-9, c, d) == pytest.approx(
        blocked_half_width(rho + 1e-9, c, d), abs=1e-6
    )
    assert blocked_half_width(c + d, c, d) == 0.0
    assert blocked_half_width(c + d - 1e-6, c, d) == pytest.approx(0.0, abs=2e-3)
    assert blocked_half_width(0.4, c, d) == pytest.approx(math.pi / 2)
    assert blocked_half_width(1.0, c, d) == pytest.approx(math.asin(0.5))


@pytest.mark.parametrize(
    "fov", [2 * math.pi, math.radians(350), math.radians(300), math.radians(275), math.pi]
)
@pytest.mark.parametrize("beams", [36, 360, 1440])
def test_blocked_set_matches_direct_check(rng, fov, beams):
    offsets = beam_offsets(beams, fov)
    for _ in range(20):
        ranges = random_ranges(rng, beams, p_return=rng.uniform(0.005, 0.2))
        d_safe = rng.uniform(0.3, 1.0)
        look_ahead = rng.uniform(1.0, 5.0)
        got = kernel_blocked(ranges, fov, 5.0, look_ahead, d_safe)
        want = reference.blocked_headings(ranges, offsets, 5.0, look_ahead, d_safe)
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize(
    "fov", [2 * math.pi, math.radians(350), math.radians(300), math.pi, math.radians(60)]
)
@pytest.mark.parametrize("beams", [7, 36, 360, 1440])
def test_target_test_matches_direct_check(rng, fov, beams):
    # the kernel tests only the beams within a quarter turn of the target direction,
    # nearest first: a return just inside the quarter turn (either side, across the
    # field's edges too) must still block it, one just outside must not
    offsets = beam_offsets(beams, fov)
    cos, sin = np.cos(offsets), np.sin(offsets)

    def free(rel, length, ranges, d_safe):
        return integrated.heading_is_free(rel, length, ranges, cos, sin, 5.0, d_safe, fov)

    def direct(rel, length, ranges, d_safe):
        return not reference.blocked_headings(ranges, offsets, 5.0, length, d_safe, rel)[0]

    checked = 0
    for _ in range(40):
        d_safe = rng.uniform(0.3, 1.0)
        length = rng.uniform(0.2, 4.0)
        ranges = random_ranges(rng, beams, p_return=rng.uniform(0.005, 0.1))
        for rel in rng.uniform(-0.5 * fov, 0.5 * fov, 5):
            assert free(rel, length, ranges, d_safe) == direct(rel, length, ranges, d_safe)
        k = rng.integers(beams)
        lone = np.full(beams, 5.0)
        lone[k] = rng.uniform(0.05, d_safe)  # within d_safe: blocks less than 90 degrees off
        for side in (1.0, -1.0):
            for off, blocks in ((0.5 * math.pi - 1e-6, True), (0.5 * math.pi + 1e-6, False)):
                rel = (offsets[k] + side * off + math.pi) % (2 * math.pi) - math.pi
                if abs(rel) <= 0.5 * fov:
                    assert free(rel, length, lone, d_safe) == (not blocks)
                    assert direct(rel, length, lone, d_safe) == (not blocks)
                    checked += 1
    assert checked >= (40 if fov >= math.pi else 0)  # a narrow field holds no such pair


@pytest.mark.parametrize("fov", [2 * math.pi, math.radians(300)])
@pytest.mark.parametrize("beams", [7, 36, 360, 1440])
def test_target_test_sees_a_lone_return_at_every_beam(fov, beams):
    # the kernel tests the quarter turns' beams in one or two pieces, split where the
    # indices wrap: a return at any beam, for a target direction at any beam (next to
    # the grid's ends too), is found as the direct check finds it; a piece one beam
    # short, or one wrapped wrongly, fails here
    offsets = beam_offsets(beams, fov)
    cos, sin = np.cos(offsets), np.sin(offsets)
    d_safe, length = 0.5, 2.0
    targets = sorted(
        {0, 1, 2, 15, 16, 17, beams // 2, beams - 18, beams - 17, beams - 2, beams - 1}
    )
    blocked = 0
    for c in [t for t in targets if 0 <= t < beams]:
        rel = offsets[c] + 0.3 * (fov / beams)  # inside beam c's cell
        for k in range(beams):
            off = (offsets[k] - rel + math.pi) % (2 * math.pi) - math.pi
            if abs(abs(off) - 0.5 * math.pi) < 1e-9:
                continue  # a quarter turn off: either answer is the rounding's
            lone = np.full(beams, 5.0)
            lone[k] = 0.4  # within d_safe: blocks every heading less than 90 degrees off
            got = integrated.heading_is_free(rel, length, lone, cos, sin, 5.0, d_safe, fov)
            want = not reference.blocked_headings(lone, offsets, 5.0, length, d_safe, rel)[0]
            assert got == want, (c, k)
            blocked += not want
    assert blocked > 0


@pytest.mark.parametrize("fov", [2 * math.pi, math.radians(300), math.pi])
@pytest.mark.parametrize("beams", [36, 360])
def test_blocked_set_of_runs_of_returns_matches_direct_check(rng, fov, beams):
    # returns in runs, as a disc gives them (the kernel merges a run's intervals),
    # across the grid's ends too, near and far, with and without the lookup
    offsets = beam_offsets(beams, fov)
    for _ in range(30):
        ranges = np.full(beams, 5.0)
        for _ in range(rng.integers(1, 6)):
            start, length = rng.integers(beams), rng.integers(1, beams // 4)
            run = (start + np.arange(length)) % beams
            ranges[run] = rng.uniform(0.1, 4.0) + rng.uniform(-0.3, 0.3, length)
        ranges = np.clip(ranges, 0.05, 5.0)
        d_safe = rng.uniform(0.3, 1.0)
        look_ahead = rng.uniform(1.0, 4.0)
        want = reference.blocked_headings(ranges, offsets, 5.0, look_ahead, d_safe)
        for tabled in (True, False):
            got = kernel_blocked(ranges, fov, 5.0, look_ahead, d_safe, tabled)
            np.testing.assert_array_equal(got, want)


def test_blocked_set_grows_with_d_safe_and_look_ahead(rng):
    for _ in range(30):
        ranges = random_ranges(rng, 360, p_return=0.05)
        small = kernel_blocked(ranges, 2 * math.pi, 5.0, 2.0, 0.4)
        assert (kernel_blocked(ranges, 2 * math.pi, 5.0, 2.0, 0.7) >= small).all()
        assert (kernel_blocked(ranges, 2 * math.pi, 5.0, 3.5, 0.4) >= small).all()
    # and strictly for a point that only the larger look-ahead reaches
    ranges = np.full(360, 5.0)
    ranges[180] = 3.0
    assert not kernel_blocked(ranges, 2 * math.pi, 5.0, 2.0, 0.5).any()
    assert kernel_blocked(ranges, 2 * math.pi, 5.0, 3.0, 0.5).sum() > 0


def test_close_points_merge_into_one_sector():
    # two points 0.6 m apart ahead: a gap narrower than 2 d_safe closes
    offsets = beam_offsets(360, 2 * math.pi)
    ranges = np.full(360, 5.0)
    for yy in (0.3, -0.3):
        k = int(np.argmin(np.abs(offsets - math.atan2(yy, 2.0))))
        ranges[k] = math.hypot(2.0, yy)
    blocked = kernel_blocked(ranges, 2 * math.pi, 5.0, 3.0, 0.5)
    ahead = np.abs(offsets) < 0.1
    assert blocked[ahead].all()


def test_free_target_direction_turns_toward_it():
    offsets = beam_offsets(360, 2 * math.pi)
    ranges = np.full(360, 5.0)
    # target to the left: turn left at full rate; small error: proportional
    assert control(0, 0, 0, 0, 10, ranges, offsets, gain=10.0) == 1.0
    assert control(0, 0, 0, 10, -10, ranges, offsets, gain=10.0) == -1.0
    u = control(0, 0, 0, 10, 0.5, ranges, offsets, gain=10.0)
    assert u == pytest.approx(10.0 * math.atan2(0.5, 10))


def test_blocked_target_goes_to_nearest_free_heading():
    offsets = beam_offsets(360, 2 * math.pi)
    ranges = np.full(360, 5.0)
    ranges[np.abs(offsets) < 0.05] = 2.0  # a wall segment right ahead, target behind it
    u = control(0, 0, 0, 10, 0, ranges, offsets, u_max=10.0, gain=1.0)
    free = offsets[~reference.blocked_headings(ranges, offsets, 5.0, 3.0, 0.5)]
    assert abs(u) == pytest.approx(np.abs(free).min())
    assert u > 0  # tie between left and right: left
    want = reference.integrated_control(
        0, 0, 0, (10, 0), ranges, offsets, 2 * math.pi, 5.0, 3.0, 0.5, 10.0, 1.0
    )
    assert u == pytest.approx(want)


def test_target_behind_close_obstacles_is_not_hidden():
    # obstacle 1.5 m beyond a target 1 m away: the shortened look-ahead keeps it free
    offsets = beam_offsets(360, 2 * math.pi)
    ranges = np.full(360, 5.0)
    ranges[np.abs(offsets - 0.3) < 0.02] = 2.5
    tx, ty = math.cos(0.3), math.sin(0.3)
    assert control(0, 0, 0, tx, ty, ranges, offsets, gain=1.0) == pytest.approx(0.3)


def test_nothing_free_falls_back():
    offsets = beam_offsets(36, 2 * math.pi)
    ranges = np.full(36, 0.4)
    ranges[5] = 0.45
    u = control(0, 0, 0, 10, 0, ranges, offsets, u_max=10.0, gain=1.0)
    assert u == pytest.approx(offsets[5])
    ranges[offsets > 0] = 0.45
    assert control(0, 0, 0, 10, 0, ranges, offsets, fallback="turn") == 1.0


def test_controller_matches_reference_on_random_scans(rng):
    offsets = beam_offsets(180, 2 * math.pi)
    for _ in range(100):
        ranges = random_ranges(rng, 180, p_return=rng.uniform(0.02, 0.5))
        tx, ty = rng.uniform(-10, 10, 2)
        theta = rng.uniform(-math.pi, math.pi)
        got = control(0, 0, theta, tx, ty, ranges, offsets, gain=3.0)
        want = reference.integrated_control(
            0, 0, theta, (tx, ty), ranges, offsets, 2 * math.pi, 5.0, 3.0, 0.5, 1.0, 3.0
        )
        assert got == pytest.approx(want, abs=1e-9)


def test_choose_free_heading_prefers_current_heading_on_ties():
    offsets = np.array([-1.0, 0.0, 1.0, 2.0])
    blocked = np.array([False, False, True, False])
    # target at 1.0: offsets 0.0 and 2.0 are equally near; 0.0 is nearer the heading
    assert choose_free_heading(1.0, offsets, blocked) == 1
    assert choose_free_heading(1.0, offsets, np.ones(4, dtype=np.bool_)) == -1


@pytest.mark.parametrize(
    ("look_ahead", "d_safe", "beams"),
    [(3.0, 0.5, 360), (1.0, 0.3, 36), (5.0, 1.0, 1440), (0.4, 2.0, 360), (2.0, 0.05, 90)],
)
def test_half_width_lookup_gives_the_computed_steps_at_every_change(rng, look_ahead, d_safe, beams):
    # the lookup must give the m that asin / acos give, also a few ulps either side of
    # every range where m changes and of the branch points, and about the margin of a
    # split bin; a table off by one bin, with no margin, or a split with the sides'
    # m swapped, fails here
    step = 2 * math.pi / beams
    lookup = half_steps_table(look_ahead, d_safe, step)
    assert (lookup.table != UNSURE).mean() > 0.8  # the lookup does look up
    far = look_ahead + d_safe
    points = [d_safe, math.hypot(look_ahead, d_safe), far]
    for j in range(beams):
        theta = (j + 1e-9) * step
        if theta >= math.pi / 2:
            break
        points.append(change_range(theta, look_ahead, d_safe))
    probes = []
    for rho in points:
        near = rho
        for _ in range(4):
            near = np.nextafter(near, -np.inf)
            probes.append(near)
        near = rho
        for _ in range(4):
            near = np.nextafter(near, np.inf)
            probes.append(near)
        probes += [rho, rho * (1 + 1e-12), rho * (1 - 1e-12)]
        margin = 1e-7 * far  # a split bin looks m up this far from its point and farther
        probes += [
            rho + f * margin for f in (-3, -1.5, -1.000001, -0.999999, 0.999999, 1.000001, 1.5, 3)
        ]
    edges = d_safe + np.arange(TABLE_BINS + 1) * (look_ahead / TABLE_BINS)
    probes += list(edges) + list(rng.uniform(0.5 * d_safe, 1.2 * far, 20_000))
    for rho in probes:
        want = half_steps(rho, look_ahead, d_safe, step)
        got = tabled_half_steps(rho, look_ahead, d_safe, step, lookup)
        assert got == want, (rho, got, want)


def reference_table(look_ahead, d_safe, step):
    """The lookup's bins by their definition (module docstring of ``blocked_set``), bin by
    bin, as ``(m,)``, ``(point, m below, m above)`` for a split bin, or ``()`` for an
    UNSURE one: a change of m or a branch point of h lies within a bin's margin or not;
    elsewhere m is the number of changes above less one."""
    far = look_ahead + d_safe
    margin = 1e-7 * far  # blocked_set.TABLE_MARGIN
    width = look_ahead / TABLE_BINS
    changes, j = [], 0
    while (j + 1e-9) * step < 0.5 * math.pi:
        changes.append(change_range((j + 1e-9) * step, look_ahead, d_safe))
        j += 1
    points = [*changes, d_safe, math.hypot(look_ahead, d_safe), far]
    bins = []
    for b in range(TABLE_BINS):
        lo = d_safe + b * width
        hi = lo + width
        held = [p for p in points if lo - margin <= p <= hi + margin]
        m = sum(c > hi + margin for c in changes) - 1
        if not held:
            bins.append((m,))
        elif len(held) == 1:
            bins.append((held[0], m + (held[0] in changes), m))
        else:
            bins.append(())
    return bins, margin


def kernel_table(look_ahead, d_safe, step):
    """The kernel's lookup, bin by bin, in :func:`reference_table`'s form."""
    lookup = half_steps_table(look_ahead, d_safe, step)
    bins = []
    for m in lookup.table:
        if m > UNSURE:
            bins.append((m,))
        elif m == UNSURE:
            bins.append(())
        else:
            lo, hi, below, above = lookup.splits[4 * (SPLIT - m) : 4 * (SPLIT - m) + 4]
            bins.append((0.5 * (lo + hi), int(below), int(above)))
    used = 4 * (SPLIT - lookup.table[lookup.table < UNSURE])
    return bins, np.column_stack([lookup.splits[used], lookup.splits[used + 1]])


@pytest.mark.parametrize(
    ("look_ahead", "d_safe", "beams"),
    [(3.0, 0.5, 360), (1.0, 0.3, 36), (5.0, 1.0, 1440), (0.4, 2.0, 360), (2.0, 0.05, 90),
     (1e-4, 5.0, 360), (50.0, 0.01, 720)],
)  # fmt: skip
def test_half_width_lookup_equals_its_definition_bin_by_bin(look_ahead, d_safe, beams):
    # the kernel fills the bins in one pass and splits only the bins around each change
    # and branch point; a point whose bins it misses (a margin wider than a bin, as with
    # look_ahead 1e-4 m), a split with the wrong m on a side, or a bin split or UNSURE
    # for nothing, fails here
    step = 2 * math.pi / beams
    got, split_at = kernel_table(look_ahead, d_safe, step)
    want, margin = reference_table(look_ahead, d_safe, step)
    for b, (g, w) in enumerate(zip(got, want, strict=True)):
        assert len(g) == len(w), b
        if len(w) == 3:  # the point to rounding (the kernel keeps it less and plus the margin)
            assert g[0] == pytest.approx(w[0], rel=1e-14, abs=1e-14), b
            assert g[1:] == w[1:], b
        else:
            assert g == w, b
    np.testing.assert_allclose(split_at[:, 1] - split_at[:, 0], 2 * margin, rtol=1e-6)
