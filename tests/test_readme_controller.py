"""docs/extending.md's "How to add a controller", followed to the letter on a copy of the
project: its ``straight`` controller runs beside the built-in ones through simulate,
compare, replay and plot, and the built-in controllers' stored parts stay current."""

import pandas as pd
import pytest

from tests.helpers.package_copy import add_readme_controller, copy_project, run_python
from tests.helpers.pipelines import run_cli


@pytest.mark.slow
def test_the_readme_controller_runs_beside_the_built_in_ones(tmp_path):
    study = tmp_path / "study"
    run_cli(
        "simulate.py",
        "-m",
        "debug=smoke",
        "sim.max_time=3",  # short episodes: the replay animates one frame per step
        "controller=integrated,vo",
        f"study_dir={study}",
        f"hydra.sweep.dir={tmp_path / 'm1'}",
    )
    old_parts = {p.name: p.stat().st_mtime_ns for p in study.glob("part-*.parquet")}
    root = copy_project(tmp_path)
    add_readme_controller(root)

    # the old study is current for the package with straight added: read as it is
    run_python(root, "pipelines/compare.py", f"study_dir={study}")
    run_python(root, "pipelines/plot.py", f"study_dir={study}", f"hydra.run.dir={tmp_path / 'p1'}")

    proc = run_python(
        root,
        "pipelines/simulate.py",
        "-m",
        "debug=smoke",
        "sim.max_time=3",
        "controller=integrated,vo,straight",
        f"study_dir={study}",
        f"hydra.sweep.dir={tmp_path / 'm2'}",
    )
    assert "3 sweep point(s): 2 complete, skipped; 1 to run" in proc.stdout
    assert {
        p.name: p.stat().st_mtime_ns for p in study.glob("part-*.parquet") if p.name in old_parts
    } == old_parts
    df = pd.read_parquet(study)
    assert df.groupby("controller").size().to_dict() == {"integrated": 4, "straight": 4, "vo": 4}
    straight = df[df.controller == "straight"]
    assert straight["controller.d_safe"].eq(0.5).all()
    assert straight["controller.look_ahead"].isna().all()  # integrated's key: null here
    # common random numbers: the same seeds as the built-in controllers
    assert sorted(straight.seed) == sorted(df[df.controller == "vo"].seed)

    run_python(root, "pipelines/compare.py", f"study_dir={study}")
    paired = pd.read_csv(study / "_reports" / "paired.csv")
    assert set(paired["controller"]) == {"integrated", "straight"}  # each against vo

    run_python(
        root,
        "pipelines/replay.py",
        f"study_dir={study}",
        "episode=0",
        f"hydra.run.dir={tmp_path / 'r'}",
    )
    gifs = [p.name for p in (study / "_replays").glob("*.gif")]
    assert len(gifs) == 1 and gifs[0].startswith("episode-0-integrated-straight-vo-"), gifs

    run_python(root, "pipelines/plot.py", f"study_dir={study}", f"hydra.run.dir={tmp_path / 'p2'}")
    assert (study / "_figures" / "rates.png").stat().st_size > 0
