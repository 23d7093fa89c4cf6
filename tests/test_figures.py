"""Statistics behind the figures: Wilson intervals and swept-parameter detection."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

from navexp.analysis.figures import make_figures, rate_summary, swept_parameters, wilson_interval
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
