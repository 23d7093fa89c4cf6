"""Paired comparisons (navexp.analysis.paired, pipelines/compare.py) on hand-checked examples."""

import shutil

import numpy as np
import pandas as pd
import pytest

from navexp.analysis import paired
from navexp.errors import StudyError
from tests.helpers.pipelines import run_cli, smoke_sweep


def study_rows(pattern, controller_names=("integrated", "vo"), **columns):
    """Rows of two controllers on the same episodes: ``pattern`` lists (count, other
    succeeded, baseline succeeded)."""
    other, base = [], []
    for count, a, b in pattern:
        other += [a] * count
        base += [b] * count
    n = len(other)
    frames = []
    for name, success in zip(controller_names, (other, base), strict=True):
        success = np.array(success)
        frames.append(
            pd.DataFrame(
                {
                    "controller": name,
                    "scenario": "crowd",
                    "episode": np.arange(n),
                    "seed": np.arange(n) + 100,
                    "success": success,
                    "collision": ~success,
                    "time_to_goal": np.where(success, 10.0, np.nan),
                    "path_efficiency": np.where(success, 0.9, np.nan),
                    **columns,
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def test_paired_rate_difference_matches_agresti():
    # Agresti, An Introduction to Categorical Data Analysis (2007), Table 8.1: approval
    # of the Prime Minister in two surveys of the same 1,600 people (794 approve both
    # times, 150 first only, 86 second only, 570 neither): difference 0.59 - 0.55 = 0.04,
    # 95% interval (0.021, 0.059)
    df = study_rows([(794, True, True), (150, True, False), (86, False, True), (570, False, False)])
    table, unpaired = paired.paired_table(df, "vo")
    row = table.iloc[0]
    assert row["pairs"] == 1600 and unpaired.empty
    assert row["success_rate"] == pytest.approx(0.59) and row["success_rate_base"] == 0.55
    assert row["success_diff"] == pytest.approx(0.04)
    assert (round(row["success_diff_low"], 3), round(row["success_diff_high"], 3)) == (0.021, 0.059)
    assert (row["success_only"], row["success_only_base"]) == (150, 86)
    assert row["success_mcnemar_p"] < 1e-4  # McNemar's z^2 = 17.36


def test_exact_mcnemar_on_a_small_table():
    # 1 discordant pair one way, 9 the other: two-sided p = 2 (1 + 10) / 2^10 = 22 / 1024
    b, c, p = paired.mcnemar_exact(np.array([True] + [False] * 9), np.array([False] + [True] * 9))
    assert (b, c) == (1, 9)
    assert p == pytest.approx(22 / 1024, rel=1e-12)
    assert paired.mcnemar_exact(np.array([True, False]), np.array([True, False]))[2] == 1.0


def test_paired_t_interval_of_a_measure():
    # differences 1, 2, 3: mean 2, s = 1, t(2, 0.975) = 4.3027: 2 +- 4.3027 / sqrt(3)
    mean, low, high = paired.mean_interval(np.array([1.0, 2.0, 3.0]))
    assert mean == 2.0
    assert (low, high) == pytest.approx((2 - 4.302653 / 3**0.5, 2 + 4.302653 / 3**0.5), abs=1e-6)


def test_points_without_a_partner_are_listed():
    both = study_rows([(5, True, False)], **{"scenario.density": 0.02})
    lone = study_rows([(4, True, True)], **{"scenario.density": 0.05})
    lone = lone[lone.controller == "integrated"]
    table, unpaired = paired.paired_table(pd.concat([both, lone]), "vo")
    assert list(table["scenario.density"]) == [0.02]
    assert unpaired.to_dict("records") == [
        {
            "scenario": "crowd",
            "scenario.density": 0.05,
            "controller": "integrated",
            "episodes": 4,
            "reason": "no vo rows at this point",
        }
    ]


def test_each_variant_of_a_controller_is_paired_once_with_the_baseline():
    # integrated at look-ahead 2 and 3 beside one VO: each VO episode is in one pair of
    # each comparison (pooled, each was counted twice: 40 pairs of 20 episodes)
    two = study_rows([(8, True, False), (12, False, False)], **{"controller.look_ahead": 2.0})
    three = study_rows([(3, True, False), (17, False, False)], **{"controller.look_ahead": 3.0})
    three = three[three.controller == "integrated"]
    two.loc[two.controller == "vo", "controller.look_ahead"] = np.nan  # VO has no look-ahead
    table, unpaired = paired.paired_table(pd.concat([two, three]), "vo")
    assert unpaired.empty
    assert table[["controller.look_ahead", "baseline", "pairs"]].values.tolist() == [
        [2.0, "vo", 20],
        [3.0, "vo", 20],
    ]
    assert table["success_diff"].tolist() == pytest.approx([8 / 20, 3 / 20])
    assert table["success_only"].tolist() == [8, 3]


def test_a_controller_pairs_with_one_that_drives_another_robot_model():
    # CrowdNav's ORCA robot is holonomic, the others Dubins cars: the same crowds all the same
    df = study_rows([(6, True, False), (4, False, False)], controller_names=("orca", "vo"))
    df["robot.model"] = np.where(df["controller"] == "orca", "holonomic", "dubins")
    table, unpaired = paired.paired_table(df, "vo")
    assert unpaired.empty and table["pairs"].tolist() == [10]
    assert table["success_diff"].tolist() == pytest.approx([0.6])


def test_values_of_another_key_are_paired_within_each_controller():
    # by=robot.max_turn_rate in a study of two controllers: integrated with integrated, VO
    # with VO (pooled, each episode was paired with both controllers' baseline episode)
    slow = study_rows([(6, True, False), (4, False, False)], **{"robot.max_turn_rate": 1.0})
    fast = study_rows([(9, True, True), (1, False, False)], **{"robot.max_turn_rate": 2.0})
    table, unpaired = paired.paired_table(pd.concat([slow, fast]), 1.0, by="robot.max_turn_rate")
    assert unpaired.empty
    assert table[["controller", "pairs"]].values.tolist() == [["integrated", 10], ["vo", 10]]
    # integrated: 9 of 10 at 2 rad/s against 6 of 10 at 1; VO: 9 of 10 against 0 of 10
    assert table["success_diff"].tolist() == pytest.approx([0.3, 0.9])


def test_an_episode_held_twice_is_refused_not_paired_twice():
    df = study_rows([(5, True, False)])
    with pytest.raises(StudyError, match="an episode is held twice"):
        paired.paired_table(pd.concat([df, df[df.controller == "vo"]]), "vo")


def test_compare_refuses_a_study_of_one_controller_and_an_unknown_study(tmp_path):
    run_cli("simulate.py", "debug=smoke", "controller=vo", f"study_dir={tmp_path / 'one'}")
    shutil.copytree(tmp_path / "one", tmp_path / "apart")  # and integrated at another point
    run_cli(
        "simulate.py", "debug=smoke", "scenario.density=0.02", f"study_dir={tmp_path / 'apart'}"
    )
    errors = {}
    for study in ("one", "none", "apart"):
        proc = run_cli("compare.py", f"study_dir={tmp_path / study}", check=False)
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("navexp: error: ")
        errors[study] = lines[0]
    assert "needs two" in errors["one"]
    assert "nothing is paired (2 left without a partner)" in errors["apart"]


def test_compare_writes_the_report_and_the_figure(tmp_path):
    study, _ = smoke_sweep(tmp_path, "controller=integrated,vo", "scenario.density=0.02,0.05")
    proc = run_cli("compare.py", f"study_dir={study}")
    table = pd.read_csv(study / "_reports" / "paired.csv")
    assert list(table["scenario.density"]) == [0.02, 0.05]
    assert (table["pairs"] == 4).all()  # debug=smoke: 4 episodes a point
    assert "success_mcnemar_p" in (study / "_reports" / "paired.md").read_text()
    assert (study / "_figures" / "paired.png").is_file()
    assert "success_diff" in proc.stdout
