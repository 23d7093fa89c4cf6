"""Statistics behind the figures: Wilson intervals and swept-parameter detection."""

import dataclasses
import io

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from navexp import registry
from navexp.analysis.figures import make_figures, rates_figure, trajectory_figure
from navexp.analysis.styles import controller_style
from navexp.analysis.summaries import (
    default_x,
    parameter_label,
    rate_summary,
    swept_parameters,
    wilson_interval,
)
from navexp.config.scenarios import PedestrianScenarioConfig
from navexp.study.sweep_point import run_point
from tests.helpers.configs import make_config


def test_wilson_interval_hand_values():
    lo, hi = wilson_interval(5, 10)
    assert (lo, hi) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    lo, hi = wilson_interval(0, 20)
    assert lo == 0.0 and hi == pytest.approx(0.1611, abs=1e-4)
    lo, hi = wilson_interval(np.array([20]), np.array([20]))
    assert hi[0] == 1.0 and lo[0] == pytest.approx(0.8389, abs=1e-4)


def test_wilson_interval_covers_the_true_rate_about_95_percent():
    rng = np.random.default_rng(0)
    k = rng.binomial(200, 0.3, 4000)
    lo, hi = wilson_interval(k, 200)
    assert 0.93 < ((lo <= 0.3) & (0.3 <= hi)).mean() < 0.97


def test_swept_parameters_and_summary():
    df = pd.DataFrame(
        {
            "controller": ["vo"] * 4,
            "scenario": ["crowd"] * 4,
            "scenario.density": [0.1, 0.1, 0.2, 0.2],
            "robot.speed": [1.0] * 4,
            "success": [True, False, True, True],
            "collision": [False, True, False, False],
            "timeout": [False] * 4,
            "time_to_goal": [20.0, np.nan, 21.0, 22.0],
            "path_efficiency": [0.9, np.nan, 0.8, 0.7],
            "min_clearance": [0.5, 0.1, 0.6, 0.7],
        }
    )
    assert swept_parameters(df) == ["scenario.density"]
    s = rate_summary(df, ["scenario.density"])
    assert s["success_rate"].tolist() == [0.5, 1.0]
    assert s["episodes"].tolist() == [2, 2]


def test_a_pedestrians_only_study_plots_against_a_parameter_it_has(tmp_path):
    # scenario.density is null in such a study: the figures must not default to it
    for controller in ("integrated", "vo"):
        cfg = make_config(controller, episodes=4, max_time=20.0)
        cfg = dataclasses.replace(
            cfg,
            scenario=PedestrianScenarioConfig(dataset="zara1"),
            study_dir=str(tmp_path / "study"),
        )
        run_point(cfg, {})
    paths = make_figures(tmp_path / "study", formats=("png",))
    assert {p.name for p in paths} >= {"rates.png", "efficiency.png", "clearance.png"}
    with pytest.raises(ValueError, match="x='scenario.density': not a parameter"):
        make_figures(tmp_path / "study", x="scenario.density", formats=("png",))


def test_figures_against_one_controller_s_key_leave_the_other_out_and_say_so(tmp_path, caplog):
    # VO has no look-ahead: its rows hold null there (the clearance figure raised on them)
    for controller in ("integrated", "vo"):
        cfg = make_config(controller, episodes=4, max_time=20.0)
        run_point(dataclasses.replace(cfg, study_dir=str(tmp_path / "study")), {})
    with caplog.at_level("WARNING", logger="navexp"):
        paths = make_figures(tmp_path / "study", x="controller.look_ahead", formats=("png",))
    assert {p.name for p in paths} >= {"rates.png", "efficiency.png", "clearance.png"}
    assert "x=controller.look_ahead does not apply to vo on crowd (4 episodes)" in caplog.text


def test_a_trajectory_figure_leaves_out_an_obstacle_absent_at_an_instant():
    # a recorded pedestrian not yet in the scene is traced as NaN (savefig raised on it)
    robot = pd.DataFrame(
        {"controller": "vo", "t": [0.0, 0.1], "x": [0.0, 0.1], "y": 0.0}
        | {"target_x": 5.0, "target_y": 0.0}
    )
    obstacles = pd.DataFrame(
        {"controller": "vo", "t": [0.0, 0.0, 0.1, 0.1], "obstacle": [0, 1, 0, 1]}
        | {"x": [2.0, np.nan, 2.0, 3.0], "y": [1.0, np.nan, 1.0, 1.0], "radius": 0.3}
    )
    fig = trajectory_figure(robot, obstacles, outcomes={"vo": "timeout"})
    fig.savefig(io.BytesIO(), format="png", bbox_inches="tight")
    assert sum(p.get_radius() == 0.3 for p in fig.axes[0].patches) == 3
    plt.close(fig)


def test_axis_labels_come_from_the_declarations():
    assert parameter_label("scenario.density") == "scenario.density (1/m^2)"
    assert parameter_label("sim.dt") == "sim.dt (s)"
    assert parameter_label("robot.max_turn_rate") == "robot.max_turn_rate (rad/s)"
    assert parameter_label("sensor.beams") == "sensor.beams"  # a count: no unit
    assert parameter_label("scenario") == "scenario"


def summary_frame(rng, controllers=("integrated", "vo"), scenarios=("crowd", "groups")):
    rows = []
    for c in controllers:
        for scen in scenarios:
            for density in (0.02, 0.1):
                outcome = rng.choice(["success", "collision", "timeout"], 50, p=[0.9, 0.09, 0.01])
                rows.append(pd.DataFrame({
                    "controller": c, "scenario": scen, "scenario.density": density,
                    "episode": np.arange(50), "outcome": outcome,
                    "success": outcome == "success", "collision": outcome == "collision",
                    "timeout": outcome == "timeout", "time_to_goal": 20.0,
                    "path_efficiency": 0.9, "min_clearance": rng.uniform(0.2, 2.0, 50),
                }))  # fmt: skip
    return pd.concat(rows, ignore_index=True)


def test_rates_are_drawn_against_a_numeric_swept_key_with_n_and_all_three_outcomes(rng):
    df = summary_frame(rng)
    x = default_x(df)
    assert x == "scenario.density"  # not the category "scenario", swept too
    fig = rates_figure(df, x)
    axes = fig.axes
    assert [ax.get_ylabel() for ax in axes] == ["success rate", "collision rate", "timeout rate"]
    assert {ax.get_xlabel() for ax in axes} == {"scenario.density (1/m^2)"}
    assert "n = 50 episodes per point" in fig._suptitle.get_text()
    assert axes[1].get_ylim()[1] < 0.5  # a 9% collision rate is not flattened on 0-1
    plt.close(fig)


def test_every_controller_gets_its_own_stable_style():
    styles = [controller_style(name) for name in registry.CONTROLLERS]
    assert len({(s.color, s.linestyle, s.marker) for s in styles}) == len(styles)
    assert controller_style("someone_elses") == controller_style("someone_elses")
    assert controller_style("someone_elses") not in styles
