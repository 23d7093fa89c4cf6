"""Scenario samplers: no overlaps, clear start and target, reproducible from the seed."""

import dataclasses
import inspect

import numpy as np
import pytest

from navexp import reference
from navexp.bench.crowd_benchmark import crossing_config
from navexp.config.scenarios import ScenarioConfig
from navexp.registry import SCENARIOS
from navexp.scenarios.placement import CrowdTooDense, place_bodies
from navexp.scenarios.walls import wall_disc_count, wall_discs, wall_segments
from navexp.sim.chunk import episode_streams, sample_chunk, sample_each
from navexp.sim.scenario import build_scenario, scenario_of
from tests.helpers.configs import make_config


@pytest.mark.parametrize("name,density", [("crowd", 0.1), ("crowd", 0.5), ("groups", 0.1)])
def test_sampled_crowds_do_not_overlap_and_keep_start_clear(name, density):
    cfg = ScenarioConfig(name=name, density=density)
    scenario = build_scenario(cfg, 100.0, 0.25)
    for seed in range(10):
        s = scenario.sample(np.random.default_rng(seed))
        discs = reference.member_discs(0.0, s.anchors, s.discs, s.disc_group)
        gap = np.hypot(*(discs[:, None, :2] - discs[None, :, :2]).transpose(2, 0, 1))
        other = s.disc_group[:, None] != s.disc_group[None, :]
        assert (gap[other] >= (discs[:, None, 4] + discs[None, :, 4])[other] - 1e-12).all()
        for point in ((0.0, 0.0), (cfg.length, 0.0)):
            assert (
                np.hypot(discs[:, 0] - point[0], discs[:, 1] - point[1]) - discs[:, 4]
                >= cfg.start_clearance - 1e-12
            ).all()
        assert len(s.anchors) == round(density * cfg.length * cfg.width)
        speed = np.hypot(s.anchors[:, 2], s.anchors[:, 3])
        assert (speed <= cfg.obstacle_speed_max).all()


def test_same_seed_same_crowd():
    scenario = build_scenario(ScenarioConfig(name="groups"), 100.0, 0.25)
    a = scenario.sample(np.random.default_rng(7))
    b = scenario.sample(np.random.default_rng(7))
    np.testing.assert_array_equal(a.anchors, b.anchors)
    np.testing.assert_array_equal(a.discs, b.discs)


def test_placement_reports_how_many_fit():
    offsets, radii, start = np.zeros((50, 2)), np.ones(50), np.arange(51)
    with pytest.raises(CrowdTooDense) as err:
        place_bodies(
            np.random.default_rng(0), offsets, radii, start, (0, 5, 0, 5), np.zeros((0, 2)), 0.0
        )
    assert 0 < err.value.placed < 50


def test_no_default_robot_radius_scenarios_take_the_robots():
    # the crowd benchmark sampled CrowdNav's crossings around a 0.3 m robot (the samplers'
    # default) while the robot is 0.25 m: the robot's config is now the one source
    cfg = crossing_config("orca", 5)
    assert scenario_of(cfg).robot_radius == cfg.robot.radius == 0.25
    with pytest.raises(TypeError):
        build_scenario(cfg.scenario)  # type: ignore[call-arg]
    for entry in SCENARIOS.values():
        params = inspect.signature(entry.sampler.__init__).parameters.values()
        assert all(p.default is inspect.Parameter.empty for p in params), entry.sampler


@pytest.mark.parametrize("spacing", [0.07, 0.25, 1.0, 50.0])
def test_the_wall_disc_count_of_the_memory_plan_is_what_sampling_gives(spacing):
    walls = wall_segments("corridor", 20.0, 16.0, 0.5)
    walls = np.vstack([walls, [[1.0, 1.0, 1.0, 1.0]]])  # a zero-length wall: one disc pair
    assert wall_disc_count(walls, spacing) == len(wall_discs(walls, spacing))


def reference_placement(rng, offsets, radii, start, bounds, keep_out, keep_out_radius):
    """Sequential rejection in plain NumPy: each body at its first candidate that keeps
    all its discs clear of every disc placed before and of the keep-out points (the
    same candidate draws as ``place_bodies``)."""
    n = len(start) - 1
    x_min, x_max, y_min, y_max = bounds
    centres = np.zeros((n, 2))
    placed_xy, placed_r = np.zeros((0, 2)), np.zeros(0)
    placed, stuck = 0, 0
    while placed < n:
        cand = np.empty((n, 64, 2))
        cand[placed:, :, 0] = rng.uniform(x_min, x_max, (n - placed, 64))
        cand[placed:, :, 1] = rng.uniform(y_min, y_max, (n - placed, 64))
        reached = placed
        for b in range(placed, n):
            members = slice(start[b], start[b + 1])
            for c in range(64):
                xy = cand[b, c] + offsets[members]
                r = radii[members]
                near = np.hypot(*(xy[:, None, :] - keep_out[None]).transpose(2, 0, 1))
                gaps = np.hypot(*(xy[:, None, :] - placed_xy[None]).transpose(2, 0, 1))
                if (
                    not (near - r[:, None] < keep_out_radius).any()
                    and not (gaps < r[:, None] + placed_r[None]).any()
                ):
                    centres[b] = cand[b, c]
                    placed_xy = np.vstack([placed_xy, xy])
                    placed_r = np.concatenate([placed_r, r])
                    reached = b + 1
                    break
            else:
                break
        stuck = stuck + 1 if reached == placed else 0
        assert stuck < 32
        placed = reached
    return centres


@pytest.mark.parametrize(
    ("bodies", "sizes", "radius", "spread"),
    [
        (90, 1, (0.25, 0.5), 0.0),
        (40, 4, (0.1, 0.3), 0.8),
        (60, 1, (1e-3, 2e-3), 0.0),
        (105, 1, (0.35, 0.5), 0.0),  # so dense that bodies need positions drawn again
    ],
)
def test_placement_matches_plain_sequential_rejection(bodies, sizes, radius, spread):
    # the grid of placed discs and the candidates computed only where tried must change
    # nothing: the same centres as checking every pair against every drawn candidate,
    # for rigid discs, for bodies of several discs reaching beyond the bounds, for discs
    # far smaller than the region and for draws repeated; and the generator must end
    # where drawing every candidate leaves it, its buffered 32-bit half kept
    rng = np.random.default_rng(3)
    count = rng.integers(1, sizes + 1, bodies)
    start = np.concatenate([[0], np.cumsum(count)])
    offsets = rng.uniform(-spread, spread, (start[-1], 2))
    radii = rng.uniform(*radius, start[-1])
    keep_out = np.array([[0.0, 0.0], [12.0, 0.0]])
    bounds = (0.0, 12.0, -5.0, 5.0)
    ours, plain = np.random.default_rng(9), np.random.default_rng(9)
    if sizes > 1:
        ours.integers(0, 5), plain.integers(0, 5)  # a buffered 32-bit half
    got = place_bodies(ours, offsets, radii, start, bounds, keep_out, 1.0)
    want = reference_placement(plain, offsets, radii, start, bounds, keep_out, 1.0)
    np.testing.assert_array_equal(got, want)
    assert ours.bit_generator.state == plain.bit_generator.state


@pytest.mark.parametrize(
    "scene",
    [
        dict(density=0.05),  # 16 obstacles
        dict(density=0.05, crowd_model="orca", walls="corridor"),
        dict(density=0.2, crowd_model="social_force"),
        dict(density=0.0),  # no obstacles
        dict(density=0.8, length=6.0, width=5.0),  # bodies drawn again: several draws each
        dict(density=0.1, radius_min=1, radius_max=1, obstacle_speed_max=2),  # whole numbers
        dict(name="groups", density=0.05),
        dict(name="groups", density=0.03, walls="corridor", group_size_max=3),
        dict(name="groups", density=0.05, group_size_min=4, group_size_max=4),  # no size drawn
        dict(name="groups", density=0.4, length=6.0, width=5.0, group_size_max=2),  # redrawn
    ],
)
@pytest.mark.parametrize("controller", ["integrated", "vo"])  # two wall-disc spacings
def test_a_chunk_drawn_at_once_equals_its_episodes_drawn_one_by_one(scene, controller):
    cfg = make_config(controller, episodes=40)
    cfg = dataclasses.replace(cfg, scenario=dataclasses.replace(cfg.scenario, **scene))
    scenario = scenario_of(cfg)
    episodes = np.arange(5, 45)
    streams, seeds = episode_streams(cfg, episodes)
    assert scenario.sample_many(streams, 0.25) is not None  # the kernel draws this scene
    at_once, one_by_one = (
        sample_chunk(cfg, scenario, episodes),
        sample_each(cfg, scenario, streams, seeds),
    )
    for name in ("seeds", "poses", "redraws"):
        np.testing.assert_array_equal(getattr(at_once, name), getattr(one_by_one, name))
    for name, block in at_once.crowd._asdict().items():
        expected = getattr(one_by_one.crowd, name)
        assert block.dtype == expected.dtype, name
        np.testing.assert_array_equal(block, expected, err_msg=name)


@pytest.mark.parametrize(
    "scene,why",
    [
        (dict(density=0.001, length=1100.0, width=1000.0), "more bodies than one call places"),
        (dict(density=1.0, length=6.0, width=5.0), "a body finds no place"),
        (dict(name="groups", density=0.6, length=6.0, width=5.0), "a group finds no place"),
    ],
)
def test_a_chunk_the_kernel_cannot_draw_is_drawn_one_by_one(scene, why):
    cfg = make_config(episodes=4)
    cfg = dataclasses.replace(cfg, scenario=dataclasses.replace(cfg.scenario, **scene))
    streams, _ = episode_streams(cfg, np.arange(4))
    assert scenario_of(cfg).sample_many(streams, 0.25) is None, why
