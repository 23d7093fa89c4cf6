"""The range scanner against brute-force geometry; clearance; noise and dropout."""

import math

import numpy as np
import pytest

from navexp import reference
from navexp.kernels.geometry import ray_disc_distance
from navexp.kernels.jit import jit
from navexp.kernels.sensing import (
    beam_offsets,
    clearance,
    clearance_and_near,
    corrupt_scan,
    scan_exact,
)
from tests.helpers.kernel_records import obstacles


def random_scene(rng, n_discs=30, n_walls=3):
    discs = np.column_stack(
        [rng.uniform(-6, 6, n_discs), rng.uniform(-6, 6, n_discs), rng.uniform(0.1, 0.8, n_discs)]
    )
    walls = rng.uniform(-7, 7, (n_walls, 4))
    return discs, walls


def kernel_scan(x, y, theta, offsets, fov, max_range, discs, walls):
    out = np.empty(len(offsets))
    scan_exact(
        x,
        y,
        theta,
        np.cos(offsets),
        np.sin(offsets),
        fov,
        max_range,
        discs[:, 0].copy(),
        discs[:, 1].copy(),
        discs[:, 2].copy(),
        len(discs),
        walls,
        len(walls),
        out,
        np.empty(len(discs), dtype=np.int64),
    )
    return out


def disc_scan(x, y, theta, beam_cos, beam_sin, fov, ox, oy, orad, out):
    """The kernel's scan of discs alone (no walls) into ``out``, range 5 m."""
    n = len(ox)
    scan_exact(
        x, y, theta, beam_cos, beam_sin, fov, 5.0, ox, oy, orad, n, np.zeros((0, 4)), 0, out,
        np.empty(n, dtype=np.int64),
    )  # fmt: skip


@pytest.mark.parametrize("fov", [2 * math.pi, math.pi, 1.0])
@pytest.mark.parametrize("beams", [7, 90, 360])
def test_scan_matches_brute_force(rng, fov, beams):
    offsets = beam_offsets(beams, fov)
    for _ in range(20):
        discs, walls = random_scene(rng)
        x, y = rng.uniform(-3, 3, 2)
        theta = rng.uniform(-math.pi, math.pi)
        got = kernel_scan(x, y, theta, offsets, fov, 5.0, discs, walls)
        want = reference.scan(x, y, theta, offsets, 5.0, discs, walls)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


def test_scan_hand_case():
    offsets = beam_offsets(4, 2 * math.pi)  # -135, -45, 45, 135 degrees
    discs = np.array([[2.0, 2.0, 0.5]])
    got = kernel_scan(0.0, 0.0, 0.0, offsets, 2 * math.pi, 5.0, discs, np.zeros((0, 4)))
    assert got[2] == pytest.approx(math.hypot(2, 2) - 0.5)
    assert got[[0, 1, 3]] == pytest.approx([5.0, 5.0, 5.0])


def test_scan_inside_disc_is_zero():
    offsets = beam_offsets(36, 2 * math.pi)
    got = kernel_scan(
        0.0, 0.0, 0.0, offsets, 2 * math.pi, 5.0, np.array([[0.1, 0, 0.5]]), np.zeros((0, 4))
    )
    assert (got == 0).all()


def test_scan_leaves_out_absent_discs():
    # radius 0 or below is an absent disc (a recorded pedestrian not yet in the scene):
    # on a beam, under the robot or around it, it hides nothing
    offsets = beam_offsets(360, 2 * math.pi)
    present = np.array([[3.0, 0.0, 0.5]])
    absent = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -0.5], [0.0, 1.5, -1.0], [2.0, 0.0, -0.2]])
    alone = kernel_scan(0.0, 0.0, 0.0, offsets, 2 * math.pi, 5.0, present, np.zeros((0, 4)))
    mixed = np.vstack([absent[:2], present, absent[2:]])
    got = kernel_scan(0.0, 0.0, 0.0, offsets, 2 * math.pi, 5.0, mixed, np.zeros((0, 4)))
    np.testing.assert_array_equal(got, alone)
    assert (alone < 5.0).sum() > 5  # the present disc is seen


def test_scan_refuses_a_scratch_shorter_than_its_discs():
    # the scan writes the kept discs' indices into its scratch, unchecked: a short one
    # must be refused before anything is written
    offsets = beam_offsets(36, 2 * math.pi)
    discs = np.array([[2.0, 0.0, 0.5], [0.0, 2.0, 0.5]])
    out = np.empty(36)
    with pytest.raises(ValueError, match="seen holds fewer"):
        scan_exact(
            0.0, 0.0, 0.0, np.cos(offsets), np.sin(offsets), 2 * math.pi, 5.0,
            discs[:, 0].copy(), discs[:, 1].copy(), discs[:, 2].copy(), 2,
            np.zeros((0, 4)), 0, out, np.empty(1, dtype=np.int64),
        )  # fmt: skip


def test_clearance_matches_reference(rng):
    for _ in range(50):
        discs, walls = random_scene(rng)
        x, y = rng.uniform(-3, 3, 2)
        got = clearance(
            x,
            y,
            discs[:, 0].copy(),
            discs[:, 1].copy(),
            discs[:, 2].copy(),
            len(discs),
            walls,
            len(walls),
        )
        assert got == pytest.approx(reference.clearance(x, y, discs, walls), abs=1e-12)


def test_noise_and_dropout_are_reproducible_and_bounded():
    base = np.linspace(0.5, 5.0, 360)
    a, b, c = base.copy(), base.copy(), base.copy()
    corrupt_scan(a, 5.0, 0.05, 0.1, 7, 3)
    corrupt_scan(b, 5.0, 0.05, 0.1, 7, 3)
    corrupt_scan(c, 5.0, 0.05, 0.1, 7, 4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.min() >= 0 and a.max() <= 5.0
    dropped = (a == 5.0) & (base < 5.0)
    assert 0.03 < dropped.mean() < 0.2  # about the dropout probability
    noise = (a - base)[~dropped & (base < 4.8)]
    assert 0.03 < noise.std() < 0.07


@jit
def every_beam_every_disc(x, y, theta, beam_cos, beam_sin, max_range, ox, oy, orad, out):
    """The scan with no culling at all: each beam against each disc (the kernel's own
    ray-disc test and beam directions), the nearest kept."""
    c, s = math.cos(theta), math.sin(theta)
    out[:] = max_range
    for k in range(out.shape[0]):
        ux = c * beam_cos[k] - s * beam_sin[k]
        uy = s * beam_cos[k] + c * beam_sin[k]
        for i in range(ox.shape[0]):
            out[k] = min(out[k], ray_disc_distance(x, y, ux, uy, ox[i], oy[i], orad[i]))


@pytest.mark.parametrize("beams", [90, 360, 1440])
def test_scan_culls_change_no_range(rng, beams):
    # angular and range culling skip tests whose answer is known: the ranges
    # must equal, bit for bit, those of testing every beam against every disc; crowded
    # scenes (many occluded beams, beams grazing discs) and discs of 1 mm to 2 m
    offsets = beam_offsets(beams, 2 * math.pi)
    bc, bs = np.cos(offsets), np.sin(offsets)
    got, want = np.empty(beams), np.empty(beams)
    for n, radii in [(200, (0.25, 0.5)), (60, (1e-3, 2e-3)), (40, (0.5, 2.0))]:
        for _ in range(30):
            ox, oy = rng.uniform(-7, 7, n), rng.uniform(-7, 7, n)
            orad = rng.uniform(*radii, n)
            x, y = rng.uniform(-2, 2, 2)
            gaps = np.hypot(ox - x, oy - y) - orad
            orad[gaps <= 0.05] = 0.0  # the robot outside every disc: ranges above 0
            keep = orad > 0
            ox, oy, orad = ox[keep], oy[keep], orad[keep]
            theta = rng.uniform(-math.pi, math.pi)
            disc_scan(x, y, theta, bc, bs, 2 * math.pi, ox, oy, orad, got)
            every_beam_every_disc(x, y, theta, bc, bs, 5.0, ox, oy, orad, want)
            np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("fov", [2 * math.pi, 1.5 * math.pi, 0.6])
def test_scan_near_discs_and_narrow_fields(rng, fov):
    # the windows' half-width bound changes at ASIN_BOUND_TOP (r / dist = 0.9) and grows
    # near the disc: discs at r / dist of 0.05 to 1 - 1e-12, either side of the change, at
    # every bearing (windows across the field's edges and the +-pi seam), among others;
    # the ranges must equal, bit for bit, those of testing every beam against every disc
    beams = 360
    offsets = beam_offsets(beams, fov)
    bc, bs = np.cos(offsets), np.sin(offsets)
    got, want = np.empty(beams), np.empty(beams)
    ratios = [0.05, 0.3, 0.5, 0.8, 0.8999, 0.9, 0.9001, 0.95, 0.9999, 1 - 1e-7, 1 - 1e-12]
    for _ in range(60):
        x, y, theta = *rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi)
        near = rng.choice(ratios, 3)
        orad = np.concatenate([rng.uniform(0.1, 1.0, 3), rng.uniform(0.2, 0.6, 20)])
        dist = np.concatenate([orad[:3] / near, rng.uniform(0.5, 7.0, 20)])
        bearing = rng.uniform(-math.pi, math.pi, 23)
        ox, oy = x + dist * np.cos(bearing), y + dist * np.sin(bearing)
        outside = np.hypot(ox - x, oy - y) > orad
        ox, oy, orad = ox[outside], oy[outside], orad[outside]
        disc_scan(x, y, theta, bc, bs, fov, ox, oy, orad, got)
        every_beam_every_disc(x, y, theta, bc, bs, 5.0, ox, oy, orad, want)
        np.testing.assert_array_equal(got, want)


def test_clearance_culls_change_nothing(rng):
    # discs surely no nearer than the nearest so far are skipped: the clearance must equal,
    # bit for bit, the minimum over every disc (plain Python floats, the kernel's
    # arithmetic); crowds of 1 mm to 2 m discs, discs at equal distances (copies) and at
    # nearly equal gaps, absent discs
    inside = 0
    for n, radii in [(200, (0.25, 0.5)), (60, (1e-3, 2e-3)), (40, (0.5, 2.0))]:
        for _ in range(40):
            ox, oy = rng.uniform(-7, 7, n), rng.uniform(-7, 7, n)
            orad = rng.uniform(*radii, n)
            orad[rng.random(n) < 0.1] = 0.0
            ox[: n // 4], oy[: n // 4], orad[: n // 4] = (
                ox[-(n // 4) :],
                oy[-(n // 4) :],
                orad[-(n // 4) :],
            )
            x, y = rng.uniform(-2, 2, 2)
            # near ties: later discs whose gap is the nearest disc's (moved first) within
            # 1e-15 to 1e-4
            gaps = np.where(orad > 0, np.hypot(ox - x, oy - y) - orad, np.inf)
            first = int(np.argmin(gaps))
            for a in (ox, oy, orad):
                a[0], a[first] = a[first], a[0]
            gap = math.hypot(ox[0] - x, oy[0] - y) - orad[0]
            for k, rel in enumerate(rng.choice([-1e-4, -1e-9, -1e-15, 1e-15, 1e-9], 6)):
                a = rng.uniform(-math.pi, math.pi)
                i = n // 2 + k
                ox[i] = x + (gap * (1 + rel) + orad[i]) * math.cos(a)
                oy[i] = y + (gap * (1 + rel) + orad[i]) * math.sin(a)
            want = math.inf
            for cx, cy, r in zip(ox.tolist(), oy.tolist(), orad.tolist(), strict=True):
                if r > 0.0:
                    dx, dy = cx - x, cy - y
                    want = min(want, math.sqrt(dx * dx + dy * dy) - r)
            got = clearance(x, y, ox, oy, orad, n, np.zeros((0, 4)), 0)
            assert got == max(want, 0.0)
            inside += want < 0.0
    assert inside < 100  # most scenes have the robot outside every disc (a clearance > 0)


def test_clearance_and_near_lists_every_disc_within_reach_and_few_more(rng):
    # the contact search looks only at the listed discs: one left out within reach would
    # be a contact missed; the clearance must be clearance's own, bit for bit
    radius, listed_total = 0.3, 0
    for _ in range(200):
        discs, walls = random_scene(rng, n_discs=40)
        discs[rng.random(40) < 0.1, 2] = 0.0  # absent discs
        x, y = rng.uniform(-3, 3, 2)
        reach = rng.choice([0.0, 0.05, 0.2, 1.0])
        gaps = np.hypot(discs[:, 0] - x, discs[:, 1] - y) - discs[:, 2] - radius
        ring = rng.integers(0, 40, 6)  # some exactly at the edge of reach, either side
        for i, rel in zip(ring, [-1e-12, -1e-15, 0.0, 1e-15, 1e-12, 1e-6], strict=True):
            a = rng.uniform(-math.pi, math.pi)
            dist = (reach + discs[i, 2] + radius) * (1 + rel)
            discs[i, :2] = x + dist * math.cos(a), y + dist * math.sin(a)
        gaps = np.hypot(discs[:, 0] - x, discs[:, 1] - y) - discs[:, 2] - radius
        ox, oy, orad = (discs[:, k].copy() for k in range(3))
        obs = obstacles(
            ox, oy, np.zeros(40), np.zeros(40), orad, np.arange(40), np.zeros(40), np.zeros(40)
        )
        obs = obs._replace(walls=walls, n_walls=len(walls))
        near = np.full(40, -1, dtype=np.int64)
        d, n = clearance_and_near(x, y, obs, reach, radius, near)
        assert d == clearance(x, y, ox, oy, orad, 40, walls, len(walls))
        listed = near[:n]
        assert (np.diff(listed) > 0).all()
        present = discs[:, 2] > 0
        assert set(np.flatnonzero(present & (gaps <= reach))) <= set(listed.tolist())
        assert (gaps[listed] <= reach + 1e-9).all() and present[listed].all()
        listed_total += n
    assert listed_total > 200  # the edge discs, and some others, are listed
