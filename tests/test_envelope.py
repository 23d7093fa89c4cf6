"""The safety envelope table on hand-checked counts, and paired variants of one controller."""

import numpy as np
import pandas as pd
import pytest

from navexp import paired
from navexp.envelope import envelope_figure, envelope_table


def rows(rule, speed, collisions, n=10000, obstacle_closed=0):
    hit = np.zeros(n, bool)
    hit[:collisions] = True
    closing = np.where(np.arange(n) < obstacle_closed, 2.0, 0.1)
    return pd.DataFrame({
        "controller": "integrated", "scenario": "crowd", "episode": np.arange(n),
        "seed": np.arange(n), "controller.heading_rule": rule, "robot.speed": 1.0,
        "robot.max_turn_rate": 1.0, "scenario.obstacle_speed_max": speed,
        "scenario.density": 0.05, "collision": hit, "success": ~hit,
        "obstacle_closing_speed": np.where(hit, closing, np.nan),
        "robot_closing_speed": np.where(hit, 1.0, np.nan),
        "time_to_goal": np.where(hit, np.nan, 20.0), "path_efficiency": np.where(hit, np.nan, 1.0),
    })  # fmt: skip


def test_envelope_bounds_and_split():
    df = pd.concat(
        [
            rows("nearest", 0.0, 0),
            rows("nearest", 0.5, 2),
            rows("nearest", 1.0, 30, obstacle_closed=10),
        ]
    )
    t = envelope_table(df).set_index("speed_ratio")
    # Wilson 95% upper bound of 0 in 10,000: z^2 / (n + z^2) = 3.8415 / 10003.8415
    assert t.loc[0.0, "collision_upper"] == pytest.approx(3.8415 / 10003.8415, rel=1e-4)
    assert t.loc[0.0, "inside"] and t.loc[0.5, "inside"] and not t.loc[1.0, "inside"]
    assert t.loc[1.0, "obstacle_closed_rate"] == pytest.approx(10 / 10000)
    assert t.loc[1.0, "robot_closed_rate"] == pytest.approx(20 / 10000)
    assert t.loc[1.0, "turning_radius"] == 1.0
    envelope_figure(envelope_table(df))  # draws


def test_variants_of_one_controller_pair_up():
    df = pd.concat([rows("nearest", 0.5, 30), rows("keep_side", 0.5, 10)])
    table, unpaired = paired.paired_table(df, "nearest", by="controller.heading_rule")
    (row,) = table.to_dict("records")
    assert row["controller.heading_rule"] == "keep_side" and row["pairs"] == 10000
    # episodes 0-9 collide under both, 10-29 only under nearest
    assert (row["collision_only"], row["collision_only_base"]) == (0, 20)
    assert row["collision_mcnemar_p"] == pytest.approx(2 * 0.5**20)
    assert unpaired.empty


def test_envelope_cli_writes_table_and_figure(tmp_path):
    from test_pipelines import run_cli

    study = tmp_path / "s"
    run_cli("simulate.py", "-m", "debug=smoke", "controller.heading_rule=nearest,reachable",
            "robot.max_turn_rate=1,2", f"study_dir={study}",
            f"hydra.sweep.dir={tmp_path / 'multirun'}")  # fmt: skip
    proc = run_cli("envelope.py", f"study_dir={study}")
    table = pd.read_csv(study / "_reports" / "envelope.csv")
    assert len(table) == 4 and set(table["turning_radius"]) == {1.0, 0.5}
    assert (study / "_figures" / "envelope.png").is_file()
    assert "inside the envelope" in proc.stdout
