"""Geometry kernels: hand-computed cases and property-based checks against NumPy."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navexp import reference
from navexp.kernels.geometry import (
    ASIN_BOUND_TOP,
    ATAN2_ERROR,
    TWO_PI,
    asin_upper_bound,
    bounded_atan2,
    point_segment_distance,
    ray_disc_distance,
    ray_segment_distance,
    wrap_angle,
)

finite = st.floats(-50, 50, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)


def test_wrap_angle_range_and_edges():
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-7.0) == pytest.approx(-7.0 + 2 * math.pi)


@settings(deadline=None)  # the first example may include numba's compile or cache load
@given(st.floats(-1e3, 1e3, allow_nan=False))
def test_wrap_angle_matches_numpy(a):
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)
    assert w == pytest.approx(float(reference.wrap(a)), abs=1e-9)


def test_wrap_angle_is_the_floor_formula_to_the_bit(rng):
    # the kernel skips the division for angles already in [-pi, pi): at and around the
    # ends of that range, and far out, it must give the formula's bits
    def formula(a):
        w = a - TWO_PI * math.floor((a + math.pi) / TWO_PI)
        return math.pi if w <= -math.pi else w

    ends = [-3 * math.pi, -math.pi, 0.0, math.pi, 3 * math.pi, TWO_PI - math.pi]
    near = [np.nextafter(e, direction) for e in ends for direction in (-np.inf, np.inf)]
    angles = [*ends, *near, -0.0, 1e-300, -1e-300, 1e15, -1e15]  # floor fits an int64
    angles += list(rng.uniform(-10.0, 10.0, 20_000)) + list(rng.uniform(-4.0, 4.0, 20_000))
    for a in angles:
        assert np.float64(wrap_angle(a)).tobytes() == np.float64(formula(a)).tobytes(), a
    assert math.isnan(wrap_angle(math.nan))


def test_bounded_atan2_within_its_error():
    # every 1.3e-4 rad around the circle, at three scales, plus the axes and diagonals
    # (octant edges), signed zeros and extreme magnitudes; a wrong coefficient or octant
    # rule shows as an error of 1e-3 or more
    angles = np.concatenate(
        [np.linspace(-math.pi, math.pi, 50_001), np.arange(-4, 5) * math.pi / 4]
    )
    worst = 0.0
    for scale in (1e-6, 3.0, 1e8):
        for a in angles:
            y, x = scale * math.sin(a), scale * math.cos(a)
            got = bounded_atan2(y, x)
            assert -math.pi <= got <= math.pi
            worst = max(worst, abs(got - math.atan2(y, x)) if abs(a) < math.pi else 0.0)
    assert worst <= ATAN2_ERROR
    for y, x in [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (1e-300, -1e300)]:
        assert abs(bounded_atan2(y, x) - math.atan2(y, x)) <= ATAN2_ERROR
    assert bounded_atan2(0.0, 0.0) == 0.0


def test_asin_upper_bound_is_above_and_near():
    # a beam window's half-width: never below asin(z) but for rounding (a window too narrow
    # loses beams), and within a fraction of a 1-degree beam of it where most discs are
    # (a loose bound tests beams for nothing); every 1e-5 and the ends of each part
    z = np.concatenate([np.linspace(0.0, 1.0, 100_001)[:-1], [1e-300, 1e-8, 1 - 1e-16]])
    z = np.concatenate([z, np.nextafter(ASIN_BOUND_TOP, [0.0, 1.0]), [ASIN_BOUND_TOP]])
    got = np.array([asin_upper_bound(v) for v in z])
    excess = got - np.arcsin(z)
    assert excess.min() >= -1e-15
    assert excess[z <= 0.5].max() <= 3e-3
    assert excess[z < ASIN_BOUND_TOP].max() <= 0.03
    assert np.all(got[z >= ASIN_BOUND_TOP] == 0.5 * math.pi)
    assert asin_upper_bound(0.0) == 0.0


def test_ray_disc_hand_cases():
    assert ray_disc_distance(0, 0, 1, 0, 5, 0, 1) == pytest.approx(4.0)
    assert ray_disc_distance(0, 0, 1, 0, 5, 1, 1) == pytest.approx(5.0)  # tangent
    assert ray_disc_distance(0, 0, -1, 0, 5, 0, 1) == math.inf  # behind
    assert ray_disc_distance(0, 0, 1, 0, 0.5, 0, 1) == 0.0  # inside
    assert ray_disc_distance(0, 0, 0, 1, 3, 4, 1) == math.inf


def test_ray_segment_hand_cases():
    assert ray_segment_distance(0, 0, 1, 0, 2, -1, 2, 1) == pytest.approx(2.0)
    assert ray_segment_distance(0, 0, -1, 0, 2, -1, 2, 1) == math.inf
    assert ray_segment_distance(0, 0, 1, 0, 2, 1, 2, 3) == math.inf
    assert ray_segment_distance(0, 0, 1, 0, 0, 1, 5, 1) == math.inf  # parallel


@settings(max_examples=300, deadline=None)
@given(finite, finite, angle, finite, finite, st.floats(0.05, 5))
def test_ray_disc_matches_reference(ox, oy, phi, cx, cy, r):
    got = ray_disc_distance(ox, oy, math.cos(phi), math.sin(phi), cx, cy, r)
    want = reference.scan(ox, oy, 0.0, np.array([phi]), np.inf, np.array([[cx, cy, r]]), [])[0]
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9)


@settings(max_examples=300, deadline=None)
@given(finite, finite, angle, finite, finite, finite, finite)
def test_ray_segment_matches_reference(ox, oy, phi, ax, ay, bx, by):
    got = ray_segment_distance(ox, oy, math.cos(phi), math.sin(phi), ax, ay, bx, by)
    want = reference.scan(ox, oy, 0.0, np.array([phi]), np.inf, [], np.array([[ax, ay, bx, by]]))[0]
    if math.isinf(want) or math.isinf(got):
        # a graze of the segment's end can fall either side of the edge in floating point
        if not (math.isinf(want) and math.isinf(got)):
            hit = got if math.isinf(want) else want
            px, py = ox + hit * math.cos(phi), oy + hit * math.sin(phi)
            near_end = min(math.hypot(px - ax, py - ay), math.hypot(px - bx, py - by))
            assert near_end < 1e-6 * max(1.0, hit)
    else:
        assert got == pytest.approx(want, rel=1e-7, abs=1e-7)


@settings(max_examples=300, deadline=None)
@given(finite, finite, finite, finite, finite, finite)
def test_point_segment_distance_matches_reference(px, py, ax, ay, bx, by):
    got = point_segment_distance(px, py, ax, ay, bx, by)
    want = float(
        reference.point_segment_distance(np.array([px, py]), np.array([ax, ay]), np.array([bx, by]))
    )
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9)
    # and never more than the distance to either end
    assert got <= math.hypot(px - ax, py - ay) + 1e-9
    assert got <= math.hypot(px - bx, py - by) + 1e-9
