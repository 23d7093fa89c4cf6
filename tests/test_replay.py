"""Replays: a stored episode re-simulated from its part reproduces its row exactly, and
its animation has one frame per saved step, the last held."""

import dataclasses
import glob

import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from navexp.analysis.animation import Panel, View, extent, hold_frames, variant_keys
from navexp.analysis.replay import ReplayMismatch, locate, replay
from navexp.registry import CONTROLLERS
from navexp.run_config import config_from_dict, validate
from navexp.sim.batch import run_batch
from navexp.study.sweep_point import run_point
from tests.helpers.pipelines import run_cli, smoke_sweep

SCENARIOS = [
    {"name": "crowd", "density": 0.1},
    {"name": "crowd", "crowd_model": "orca", "robot_visible": True},
    {"name": "crowd", "crowd_model": "social_force", "walls": "corridor"},
    {"name": "groups", "walls": "corridor"},
    {"name": "pedestrians", "dataset": "zara1"},
    {"name": "pedestrians", "dataset": "eth", "crowd_model": "orca", "robot_visible": True},
    {"name": "circle_crossing"},
    {"name": "square_crossing", "crowd_model": "social_force", "humans": 8},
]


def replay_cases():
    """Every registered controller on every scenario; beyond the first controller only
    the first scenario runs by default, the rest with the slow cross-checks."""
    for i, controller in enumerate(CONTROLLERS):
        for j, scenario in enumerate(SCENARIOS):
            if controller == "orca" and scenario.get("walls"):
                continue  # the ORCA robot refuses walls (RVO2's obstacles are not modelled)
            marks = [pytest.mark.slow] if i and j else []
            name = "-".join(map(str, [*scenario.values(), controller]))
            yield pytest.param(controller, scenario, marks=marks, id=name)


@pytest.mark.parametrize("controller, scenario", replay_cases())
def test_replay_reproduces_stored_rows_exactly(controller, scenario):
    cfg = validate(
        config_from_dict(
            {
                "robot": {"model": CONTROLLERS[controller].robots[0]},
                "controller": {"name": controller},
                "scenario": scenario,
                "sim": {"episodes": 24, "max_time": 40.0, "progress": False},
            }
        )
    )
    rows = run_batch(cfg)
    for e in np.random.default_rng(len(str(scenario))).choice(24, 3, replace=False):
        stored = rows.iloc[int(e)]
        rep = replay(cfg, stored)  # raises ReplayMismatch on any difference
        assert rep.row is stored
        assert len(rep.robot) - stored["steps"] in (0, 1)  # no sample after an in-period contact


def test_replay_fails_loudly_on_a_changed_row():
    cfg = validate(config_from_dict({"sim": {"episodes": 2, "progress": False}}))
    stored = run_batch(cfg).iloc[1].copy()
    stored["min_clearance"] += 1e-12
    with pytest.raises(ReplayMismatch, match="min_clearance"):
        replay(cfg, stored)


def test_a_frame_replaces_everything_the_frame_before_added():
    # a panel keeps its walls, limits and labels, and each frame removes the last one's
    # artists, of any kind an overlay may add (here an image), so none pile up
    cfg = validate(config_from_dict({"sim": {"episodes": 1, "progress": False}}))
    rep = replay(cfg, run_batch(cfg).iloc[0])
    view = View(rep)
    drawn = view.overlay

    def overlay(ax, v, step, pose):
        drawn(ax, v, step, pose)
        ax.imshow(np.zeros((2, 2)), extent=(0, 1, 0, 1))

    view.overlay = overlay
    fig, ax = plt.subplots()
    try:
        panel = Panel(ax, view, extent([view]))
        fixed = set(ax.get_children())
        first, last = int(view.steps[0]), int(view.steps[-1])
        panel.show(first, 0)
        once = sorted(type(a).__name__ for a in ax.get_children())
        panel.show(last, len(view.steps) - 1)
        panel.show(first, 0)
        assert sorted(type(a).__name__ for a in ax.get_children()) == once
        assert fixed <= set(ax.get_children()) and len(ax.images) == 1
        assert ax.get_xlim() == extent([view])[:2]
    finally:
        plt.close(fig)


def test_a_point_s_controllers_replay_side_by_side_whatever_robot_or_threads(tmp_path):
    # CrowdNav's holonomic ORCA robot beside a Dubins car, run with other thread counts
    for controller, threads in (("integrated", 1), ("orca", 2)):
        cfg = config_from_dict(
            {
                "robot": {"model": CONTROLLERS[controller].robots[0]},
                "controller": {"name": controller},
                "scenario": {"name": "circle_crossing"},
                "sim": {"episodes": 2, "max_time": 3.0, "threads": threads, "progress": False},
            }
        )
        run_point(dataclasses.replace(validate(cfg), study_dir=str(tmp_path)), {})
    assert [cfg.controller.name for cfg, _ in locate(tmp_path, 1)] == ["integrated", "orca"]
    # robot=holonomic on the command line names the robot model's column
    proc = run_cli("replay.py", f"study_dir={tmp_path}", "episode=1", "robot=holonomic")
    assert "navexp: orca episode 1" in proc.stdout and "integrated" not in proc.stdout


def test_variants_of_one_controller_replayed_side_by_side_are_told_apart():
    # the law study's heading rules at one point: three panels that all said "integrated"
    configs = [
        validate(config_from_dict({"controller": controller}))
        for controller in (
            {"name": "integrated", "heading_rule": "nearest"},
            {"name": "integrated", "heading_rule": "keep_side", "look_ahead": 2.0},
            {"name": "vo"},
        )
    ]
    assert variant_keys(configs) == [
        ["look_ahead=3.0", "heading_rule=nearest"],
        ["look_ahead=2.0", "heading_rule=keep_side"],
        [],
    ]


@pytest.mark.slow
def test_replay_cli_animates_one_frame_per_saved_step_and_refuses_missing_episodes(tmp_path):
    study, _ = smoke_sweep(tmp_path, "controller=integrated,vo", "sim.max_time=3")
    proc = run_cli("replay.py", f"study_dir={study}", "episode=2", "controller=vo")
    assert "identical to the stored row" in proc.stdout
    (gif,) = glob.glob(str(study / "_replays" / "episode-2-vo-*.gif"))
    ((cfg, stored),) = locate(study, 2, {"controller": "vo"})
    image = Image.open(gif)
    # one frame per saved step; Pillow merges the held copies of the last into its duration
    assert image.n_frames == len(replay(cfg, stored).robot)
    image.seek(image.n_frames - 1)
    assert image.info["duration"] == 100 * (1 + hold_frames(10.0))  # ms at 10 fps
    for bad in ("episode=99", "episode=-1"):
        proc = run_cli("replay.py", f"study_dir={study}", bad, check=False)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1, proc.stderr
        assert lines[0].startswith("navexp: error: episode=")
    proc = run_cli("replay.py", f"study_dir={tmp_path / 'none'}", "episode=0", check=False)
    assert proc.returncode == 2 and "no such study" in proc.stderr
