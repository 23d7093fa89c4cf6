"""The safety envelope table on hand-checked counts, and paired variants of one controller."""

import numpy as np
import pandas as pd
import pytest

from navexp.analysis import paired
from navexp.analysis.avoidability import ESCAPE_COLUMNS, classify_study
from navexp.analysis.envelope import envelope_figure, envelope_table
from tests.helpers.pipelines import run_cli, smoke_sweep


def rows(rule, speed, collisions, n=10000, obstacle_closed=0):
    hit = np.zeros(n, bool)
    hit[:collisions] = True
    closing = np.where(np.arange(n) < obstacle_closed, 2.0, 0.1)
    return pd.DataFrame(
        {
            "controller": "integrated",
            "scenario": "crowd",
            "episode": np.arange(n),
            "seed": np.arange(n),
            "controller.heading_rule": rule,
            "robot.speed": 1.0,
            "robot.max_turn_rate": 1.0,
            "scenario.obstacle_speed_max": speed,
            "scenario.density": 0.05,
            "collision": hit,
            "success": ~hit,
            "obstacle_closing_speed": np.where(hit, closing, np.nan),
            "robot_closing_speed": np.where(hit, 1.0, np.nan),
            "time_to_goal": np.where(hit, np.nan, 20.0),
            "path_efficiency": np.where(hit, np.nan, 1.0),
        }
    )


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


def test_collisions_split_by_escape_class():
    df = pd.concat([rows("nearest", 0.0, 4), rows("nearest", 0.5, 30)])
    searched = df[df["collision"]].iloc[:14].copy()  # all 4 of the static point, 10 of 30
    searched["escape_class"] = [
        "unavoidable",
        "avoidable",
        "avoidable",
        "avoidable",
        *["avoidable"] * 6,
        *["unavoidable"] * 3,
        "undecided",
    ]
    searched["contact_time"], searched["no_return_time"] = 5.0, np.linspace(4.0, 5.0, 14)
    t = envelope_table(df, searched).set_index("speed_ratio")
    assert t.loc[0.0, ["searched", "avoidable", "unavoidable", "undecided"]].tolist() == [
        4,
        3,
        1,
        0,
    ]
    assert t.loc[0.0, "avoidable_rate"] == pytest.approx(3 / 10000)
    # Wilson 95% upper bound of 3 in 10,000, by hand: (p + z^2/2n + z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)
    z, n, p = 1.959964, 10000, 3 / 10000
    upper = (p + z * z / (2 * n) + z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))) / (
        1 + z * z / n
    )
    assert t.loc[0.0, "avoidable_upper"] == pytest.approx(upper, rel=1e-6)
    assert t.loc[0.0, "avoidable_inside"] == (upper < 1e-3)
    # a sampled point: rates scaled from the sample's shares, no bound claimed
    assert t.loc[0.5, "unavoidable_rate"] == pytest.approx(30 / 10000 * 3 / 10)
    assert np.isnan(t.loc[0.5, "avoidable_upper"]) and not t.loc[0.5, "avoidable_inside"]


def test_a_study_without_collisions_has_an_envelope_with_nothing_searched(tmp_path):
    # the escape search finds no collision to search: no rows, with a search's columns
    df = pd.concat([rows("nearest", 0.0, 0), rows("nearest", 0.5, 0)])
    searched = classify_study(tmp_path, df, progress=False)
    assert searched.empty and list(searched.columns) == [*df.columns, *ESCAPE_COLUMNS[1:]]
    t = envelope_table(df, searched).set_index("speed_ratio")
    assert t["searched"].tolist() == [0, 0] and t["inside"].all()


def test_variants_of_one_controller_pair_up():
    df = pd.concat([rows("nearest", 0.5, 30), rows("keep_side", 0.5, 10)])
    table, unpaired = paired.paired_table(df, "nearest", by="controller.heading_rule")
    (row,) = table.to_dict("records")
    assert row["controller.heading_rule"] == "keep_side" and row["pairs"] == 10000
    # episodes 0-9 collide under both, 10-29 only under nearest
    assert (row["collision_only"], row["collision_only_base"]) == (0, 20)
    assert row["collision_mcnemar_p"] == pytest.approx(2 * 0.5**20)
    assert unpaired.empty


@pytest.mark.slow
def test_envelope_cli_writes_table_and_figure(tmp_path):
    study, _ = smoke_sweep(
        tmp_path, "controller.heading_rule=nearest,reachable", "robot.max_turn_rate=1,2"
    )
    proc = run_cli("envelope.py", f"study_dir={study}")
    table = pd.read_csv(study / "_reports" / "envelope.csv")
    assert len(table) == 4 and set(table["turning_radius"]) == {1.0, 0.5}
    assert (study / "_figures" / "envelope.png").is_file()
    assert "inside the envelope" in proc.stdout
    # every collision of the smoke points (fewer than escape_search) was searched
    escapes = pd.read_csv(study / "_reports" / "escapes.csv")
    assert (table["searched"] == table["collisions"]).all() and table["collisions"].sum() > 0
    assert len(escapes) == table["collisions"].sum()
    assert set(escapes["escape_class"]) <= {"avoidable", "unavoidable", "undecided"}
    assert (escapes["no_return_time"] <= escapes["contact_time"] + 0.1 + 1e-9).all()
    assert (escapes["sensed_time"] <= escapes["reference_time"] + 1e-9).all()


def test_envelope_cli_refuses_a_bad_escape_search(tmp_path):
    study, _ = smoke_sweep(tmp_path)
    proc = run_cli("envelope.py", f"study_dir={study}", "escape_search=-1", check=False)
    assert (
        proc.returncode == 2
        and "escape_search" in proc.stderr
        and len(proc.stderr.strip().splitlines()) == 1
    )
