"""Scenario samplers: no overlaps, clear start and target, reproducible from the seed."""

import inspect

import numpy as np
import pytest

from navexp import reference
from navexp.bench.crowd_benchmark import crossing_config
from navexp.config.scenarios import ScenarioConfig
from navexp.registry import SCENARIOS
from navexp.scenarios.placement import CrowdTooDense, place_bodies
from navexp.scenarios.walls import wall_disc_count, wall_discs, wall_segments
from navexp.sim.scenario import build_scenario, scenario_of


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
    bodies = [(np.zeros((1, 2)), np.array([1.0]))] * 50
    with pytest.raises(CrowdTooDense) as err:
        place_bodies(np.random.default_rng(0), bodies, (0, 5, 0, 5), np.zeros((0, 2)), 0.0)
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
