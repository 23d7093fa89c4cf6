"""Smoke tests of the shell entry points, each in a subprocess on a tmp_path study."""

import json
import os
import subprocess
import sys

import pandas as pd
import pytest

from navexp.study.store import read_metadata, result_schema
from tests.helpers.pipelines import ROOT, run_cli, smoke_sweep


@pytest.fixture(scope="module")
def smoke_study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pipeline")
    study, proc = smoke_sweep(tmp, "experiment=quickstart")
    return tmp, study, proc


def test_smoke_multirun_writes_readable_parts(smoke_study):
    _, study, proc = smoke_study
    parts = sorted(study.glob("part-*.parquet"))
    assert len(parts) == 6  # 2 controllers x 3 densities
    df = pd.read_parquet(study)
    assert len(df) == 6 * 4
    assert list(df.columns) == result_schema().names
    assert set(df.controller) == {"integrated", "vo"}
    assert sorted(df["scenario.density"].unique()) == [0.02, 0.05, 0.1]
    assert (df.groupby(["controller", "scenario.density"]).size() == 4).all()
    meta = read_metadata(parts[0])
    assert {
        "navexp.config",
        "navexp.version",
        "navexp.numba_version",
        "navexp.numpy_version",
        "navexp.pyarrow_version",
        "navexp.created",
        "navexp.git_commit",
    } <= set(meta)
    assert "6 sweep point(s): 0 complete" in proc.stdout


def test_rerun_skips_complete_parts(smoke_study, tmp_path):
    tmp, study, _ = smoke_study
    before = {p: p.stat().st_mtime_ns for p in study.glob("part-*.parquet")}
    _, proc = smoke_sweep(tmp, "experiment=quickstart")
    assert "6 sweep point(s): 6 complete, skipped; 0 to run" in proc.stdout
    assert {p: p.stat().st_mtime_ns for p in study.glob("part-*.parquet")} == before


def test_plot_makes_figures(smoke_study):
    tmp, study, _ = smoke_study
    proc = run_cli("plot.py", f"study_dir={study}", f"hydra.run.dir={tmp / 'plotrun'}")
    names = {p.name for p in (study / "_figures").iterdir()}
    for fig in ("rates", "efficiency", "clearance", "trajectories"):
        assert {f"{fig}.png", f"{fig}.pdf"} <= names, proc.stdout
        assert (study / "_figures" / f"{fig}.png").stat().st_size > 10_000
    # figures and traces do not get in the way of reading the study
    assert len(pd.read_parquet(study)) == 24


def test_notebook_executes_against_the_study(smoke_study):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    _, study, _ = smoke_study
    nb = nbformat.read(ROOT / "notebooks" / "analysis.ipynb", as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "strip outputs"
    os.environ["NAVEXP_STUDY_DIR"] = str(study)
    try:
        nbclient.NotebookClient(
            nb,
            timeout=300,
            kernel_name="python3",
            resources={"metadata": {"path": str(ROOT / "notebooks")}},
        ).execute()
    finally:
        del os.environ["NAVEXP_STUDY_DIR"]
    text = "".join(o.get("text", "") for c in nb.cells for o in c.get("outputs", []))
    assert "24 episodes" in text


def test_submitit_local_sweep_writes_parts(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    study = tmp_path / "study"
    run_cli(
        "simulate.py",
        "-m",
        "hydra/launcher=submitit_local",
        "debug=smoke",
        "controller=integrated,vo",
        f"study_dir={study}",
        f"hydra.sweep.dir={tmp_path / 'multirun'}",
        "hydra.launcher.timeout_min=10",
    )
    df = pd.read_parquet(study)
    assert len(list(study.glob("part-*.parquet"))) == 2
    assert len(df) == 8 and set(df.controller) == {"integrated", "vo"}


def test_plot_errors_are_one_line(smoke_study, tmp_path):
    tmp, study, _ = smoke_study
    for args, message in (
        ([f"study_dir={tmp_path / 'nosuch'}"], "no such study folder"),
        ([f"study_dir={study}", "x=not_a_column"], "x='not_a_column': not a parameter"),
    ):
        proc = run_cli("plot.py", *args, f"hydra.run.dir={tmp / 'plotrun'}", check=False)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and message in lines[0], proc.stderr


SCRIPT_IMPORTS = """
import json, os, runpy, sys
import hydra, matplotlib.pyplot, numba, pandas, pyarrow.parquet
import navexp
imported = {}
for script in sys.argv[1:]:
    read, write = os.pipe()
    if os.fork() == 0:  # the script's imports alone, as its command would start
        runpy.run_path(script, run_name="imported")
        os.write(write, json.dumps("scipy.stats" in sys.modules).encode())
        os._exit(0)
    os.wait()
    os.close(write)
    imported[os.path.basename(script)] = json.loads(os.read(read, 100))
print(json.dumps(imported))
"""


def test_only_the_paired_comparison_imports_scipy_stats():
    # scipy.stats is about 0.7 s of a command's start: the commands that compute no paired
    # statistics (envelope.py writes its report with the same helpers) must not import it
    scripts = ["compare.py", "envelope.py", "plot.py", "replay.py", "simulate.py"]
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT_IMPORTS, *(str(ROOT / "pipelines" / s) for s in scripts)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    imported = json.loads(proc.stdout.strip().splitlines()[-1])
    assert imported == {s: s == "compare.py" for s in scripts}
