"""Long studies: bad input refused at once, atomic and resumable parts, determinism."""

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from navexp import run_batch
from navexp.cli.hydra_store import preflight
from navexp.cli.hydra_store import run_cli as navexp_cli
from navexp.errors import ConfigError
from tests.helpers.configs import make_config
from tests.helpers.pipelines import ROOT, run_cli

BAD_INPUTS = [
    ("robot.speed=0", "robot.speed=0.0: must be > 0"),
    ("robot.max_turn_rate=-1", "robot.max_turn_rate=-1.0: must be > 0"),
    ("controller.d_safe=0.25", "controller.d_safe=0.25: must be > robot.radius (0.25)"),
    ("controller.look_ahead=6", "controller.look_ahead=6.0: must be <= sensor.range (5.0)"),
    ("scenario.density=-0.1", "scenario.density=-0.1: must be >= 0"),
    ("sensor.beams=0", "sensor.beams=0: must be >= 1"),
    ("sim.dt=0", "sim.dt=0.0: must be > 0"),
    ("sim.max_time=0.05", "sim.max_time=0.05: must be >= sim.dt (0.1)"),
    ("sim.episodes=0", "sim.episodes=0: must be >= 1"),
    ("controller=pid", "Could not find 'controller/pid'"),
    ("scenario=mall", "Could not find 'scenario/mall'"),
    (
        "controller.look_ahed=2",
        "controller.look_ahed: unknown key: did you mean controller.look_ahead?",
    ),
    ("robot.speed=fast", "could not be converted to Float"),
    ("scenario.density=3", "too dense to place without overlaps; placed"),
    # non-finite or out-of-range values that used to end in a traceback or in rows of inf/NaN
    ("scenario.density=inf", "scenario.density=inf: must be a finite number"),
    ("scenario.length=inf", "scenario.length=inf: must be a finite number"),
    ("scenario.radius_max=inf", "scenario.radius_max=inf: must be a finite number"),
    ("sim.max_time=inf", "sim.max_time=inf: must be a finite number"),
    ("sim.seed=99999999999999999999999", "sim.seed=99999999999999999999999: must be in [0, 2**63)"),
    ("robot.speed=1e308", "robot.speed=1e+308: must be <= sensor.range / sim.dt (50)"),
    ("controller.gain=inf", "controller.gain=inf: must be a finite number"),
    ("scenario.jitter_frequency=nan", "scenario.jitter_frequency=nan: must be a finite number"),
    ("sensor.noise_std=inf", "sensor.noise_std=inf: must be a finite number"),
    ("scenario.start_clearance=-1", "scenario.start_clearance=-1.0: must be >= 0"),
    # crowd models: unknown, not applicable to the scenario, bad parameters
    ("scenario.crowd_model=boids", "scenario.crowd_model='boids': must be one of ('linear',"),
    (
        "scenario.crowd_model=replay",
        "must be one of ('linear', 'orca', 'social_force') for scenario crowd",
    ),
    ("scenario=groups scenario.crowd_model=orca", "must be one of ('linear',) for scenario groups"),
    ("scenario=circle_crossing scenario.crowd_model=linear", "for scenario circle_crossing"),
    ("scenario.orca_time_horizon=0", "scenario.orca_time_horizon=0.0: must be > 0"),
    ("scenario.orca_max_neighbors=0", "scenario.orca_max_neighbors=0: must be >= 1"),
    ("scenario.sf_relaxation_time=-1", "scenario.sf_relaxation_time=-1.0: must be >= 1e-06"),
    ("scenario=circle_crossing scenario.humans=-1", "scenario.humans=-1: must be >= 0"),
    ("scenario=circle_crossing scenario.humans=200", "scenario.humans=200: no room for"),
    (
        "scenario.crowd_model=orca scenario.walls=corridor",
        "scenario.walls='corridor': must be none with crowd_model=orca",
    ),
    # sizes checked against memory before anything is allocated
    ("sim.episodes=1000000000", "sim.episodes=1000000000: their rows need about"),
    ("sim.max_time=1e7", "sim.trace_episodes=1: traces of 1 episode(s) of 100000001 steps"),
    ("sim.max_time=1e9", "sim.max_time=1000000000.0: must be <= 1e+09 periods of sim.dt"),
    # fails at once instead of searching for minutes; the key to blame is named
    (
        "scenario.density=1e5",
        "scenario.density=100000.0: 32000000 obstacles of radius >= 0.25 m cannot fit",
    ),
    (
        "scenario.start_clearance=1000",
        "scenario.start_clearance=1000.0: keeps too much of the region free",
    ),
]


def bad_input_argv(tmp_path, override):
    return [
        "-m",
        "controller=integrated,vo",
        "debug=smoke",
        *override.split(),
        f"study_dir={tmp_path / 'study'}",
        f"hydra.sweep.dir={tmp_path / 'multirun'}",
    ]


def refused_in_one_line(tmp_path, stderr, message):
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("navexp: error: "), stderr
    assert message in lines[0]
    assert not (tmp_path / "study").exists() and not (tmp_path / "multirun").exists()


@pytest.mark.parametrize("override,message", BAD_INPUTS)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, override, message):
    # simulate.py's own call (pipelines/simulate.py), in this process: a bad input is
    # refused by the pre-flight check, so the sweep itself must never start
    def sweep():
        raise AssertionError("the sweep started")

    argv = bad_input_argv(tmp_path, override)
    assert navexp_cli(sweep, check=lambda: preflight(argv)) == 2  # any other error: raised
    refused_in_one_line(tmp_path, capsys.readouterr().err, message)


FRESH_PROCESS_CASES = ["robot.speed=0", "controller=pid", "robot.speed=fast"]
FRESH_PROCESS_CASES += ["scenario.density=3", "sim.episodes=1000000000"]
"""One bad input of each kind (a value's rule, Hydra's group, OmegaConf's type, the
scene's placement, memory), refused by ``simulate.py`` in a process of its own."""


@pytest.mark.parametrize("override", FRESH_PROCESS_CASES)
def test_bad_input_exits_2_with_one_line_in_a_fresh_process(tmp_path, override):
    proc = run_cli("simulate.py", *bad_input_argv(tmp_path, override), check=False)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    refused_in_one_line(tmp_path, proc.stderr, dict(BAD_INPUTS)[override])


@pytest.mark.parametrize("flag", [["--config-name", "config"], ["--config-name=config"]])
def test_hydra_flags_reach_hydra_and_preflight_alike(tmp_path, flag):
    # pre-flight reads the command line with Hydra's own parser, so Hydra's flags work
    study = tmp_path / "study"
    proc = run_cli(
        "simulate.py",
        *flag,
        "-m",
        "controller=integrated,vo",
        "debug=smoke",
        f"study_dir={study}",
        f"hydra.sweep.dir={tmp_path / 'multirun'}",
    )
    assert "2 sweep point(s): 0 complete, skipped; 2 to run" in proc.stdout
    assert len(list(study.glob("part-*.parquet"))) == 2


def test_only_configuration_errors_become_one_line(capsys):
    def bad_input():
        raise ConfigError("robot.speed=0.0: must be > 0")

    def bug():
        raise ZeroDivisionError("a bug")

    assert navexp_cli(bad_input) == 2
    assert capsys.readouterr().err == "navexp: error: robot.speed=0.0: must be > 0\n"
    with pytest.raises(ZeroDivisionError):
        navexp_cli(bug)  # a bug is not swallowed: it keeps its traceback


@pytest.mark.parametrize(
    "override,message",
    [
        ("scenario.data_file=/bin/ls", "ls:1: not a text file"),
        (
            "scenario.min_recording_left=nan",
            "scenario.min_recording_left=nan: must be a finite number",
        ),
    ],
)
def test_bad_pedestrian_input_exits_2_with_one_line(tmp_path, override, message):
    proc = run_cli(
        "simulate.py",
        "-m",
        "controller=integrated,vo",
        "debug=smoke",
        "scenario=pedestrians",
        override,
        f"study_dir={tmp_path / 'study'}",
        f"hydra.sweep.dir={tmp_path / 'multirun'}",
        check=False,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("navexp: error: ") and message in lines[0]
    assert not (tmp_path / "study").exists()


def test_a_study_dir_that_cannot_be_written_fails_before_computing(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    proc = run_cli(
        "simulate.py",
        "-m",
        "controller=integrated,vo",
        "debug=smoke",
        f"study_dir={blocker / 'study'}",
        f"hydra.sweep.dir={tmp_path / 'multirun'}",
        check=False,
    )
    assert proc.returncode == 2
    assert (
        proc.stderr.strip()
        == f"navexp: error: study_dir='{blocker / 'study'}': {blocker} is not a folder"
    )


@pytest.mark.slow
def test_a_job_in_another_folder_writes_the_same_parts(tmp_path):
    # hydra.job.chdir=true runs each job in its own folder: a relative study_dir still
    # means the folder the command started in, so a rerun resumes
    relative = os.path.relpath(tmp_path / "study", ROOT)  # run_cli starts in ROOT
    args = [
        "-m",
        "controller=integrated,vo",
        "debug=smoke",
        "hydra.job.chdir=true",
        f"study_dir={relative}",
        f"hydra.sweep.dir={tmp_path / 'multirun'}",
    ]
    run_cli("simulate.py", *args)
    again = run_cli("simulate.py", *args)
    assert "2 sweep point(s): 2 complete, skipped; 0 to run" in again.stdout
    assert len(list((tmp_path / "study").glob("part-*.parquet"))) == 2


@pytest.mark.slow
def test_killed_sweep_leaves_no_part_and_rerun_completes(tmp_path):
    study = tmp_path / "study"
    args = [
        sys.executable,
        str(ROOT / "pipelines" / "simulate.py"),
        "-m",
        "controller=integrated,vo",
        "sim.episodes=12000",
        "sim.chunk_size=200",
        "sim.progress=false",
        "hydra.launcher.n_jobs=1",
        f"study_dir={study}",
        f"hydra.sweep.dir={tmp_path / 'multirun'}",
    ]
    proc = subprocess.Popen(
        args, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.time() + 300
    while not list(study.glob("part-*.parquet")) and time.time() < deadline:
        time.sleep(0.2)
    time.sleep(0.5)  # the second job is now mid-run
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    parts = list(study.glob("part-*.parquet"))
    assert len(parts) == 1, "the killed job must leave no part"
    assert len(pd.read_parquet(study)) == 12000
    rerun = run_cli("simulate.py", *args[2:])
    assert "2 sweep point(s): 1 complete, skipped; 1 to run" in rerun.stdout
    df = pd.read_parquet(study)
    assert len(df) == 24000
    assert not df.duplicated(["controller", "episode"]).any()
    assert (df.groupby("controller").episode.nunique() == 12000).all()
    assert not list(study.glob(".*.tmp"))


def test_corrupted_part_is_recomputed(tmp_path):
    study = tmp_path / "study"
    args = (
        "-m",
        "controller=integrated,vo",
        "debug=smoke",
        f"study_dir={study}",
        f"hydra.sweep.dir={tmp_path / 'multirun'}",
    )
    run_cli("simulate.py", *args)
    good = pd.read_parquet(study).sort_values(["controller", "episode"], ignore_index=True)
    victim = sorted(study.glob("part-*.parquet"))[0]
    victim.write_bytes(victim.read_bytes()[:100])  # truncated: unreadable
    proc = run_cli("simulate.py", *args)
    assert "2 sweep point(s): 1 complete, skipped; 1 to run" in proc.stdout
    again = pd.read_parquet(study).sort_values(["controller", "episode"], ignore_index=True)
    pd.testing.assert_frame_equal(good, again)


def test_overwrite_recomputes(tmp_path):
    study = tmp_path / "study"
    args = ["debug=smoke", f"study_dir={study}", f"hydra.run.dir={tmp_path / 'run'}"]
    run_cli("simulate.py", *args)
    proc = run_cli("simulate.py", *args, "sim.overwrite=true")
    assert "0 complete, skipped; 1 to run" in proc.stdout


def read_sorted(study):
    df = pd.read_parquet(study).sort_values(["controller", "scenario.density", "episode"])
    return df.reset_index(drop=True)


@pytest.mark.slow
def test_same_rows_for_one_and_two_jobs_and_threads(tmp_path):
    common = [
        "-m",
        "controller=integrated,vo",
        "scenario.density=0.05,0.1",
        "sim.episodes=30",
        "sim.max_time=30",
        "sim.progress=false",
    ]
    frames = []
    for i, extra in enumerate(
        [
            ["hydra.launcher.n_jobs=1", "sim.threads=1"],
            ["hydra.launcher.n_jobs=2", "sim.threads=1"],
            ["hydra.launcher.n_jobs=1", "sim.threads=2"],
        ]
    ):
        study = tmp_path / f"study{i}"
        run_cli(
            "simulate.py",
            *common,
            *extra,
            f"study_dir={study}",
            f"hydra.sweep.dir={tmp_path / f'multirun{i}'}",
        )
        frames.append(read_sorted(study))
        assert sorted(p.name for p in study.glob("part-*")) == sorted(
            p.name for p in (tmp_path / "study0").glob("part-*")
        )  # same part names: threads and jobs are not part of the key
    pd.testing.assert_frame_equal(frames[0], frames[1])
    pd.testing.assert_frame_equal(frames[0], frames[2])


def test_same_rows_in_a_fresh_process(tmp_path):
    cfg = make_config("vo", "groups", density=0.08, episodes=12)
    here = run_batch(cfg)
    code = (
        "from tests.helpers.configs import make_config; "
        "from navexp import run_batch; "
        f"run_batch(make_config('vo', 'groups', density=0.08, episodes=12)).to_parquet(r'{tmp_path / 'x.parquet'}')"
    )
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)
    pd.testing.assert_frame_equal(here, pd.read_parquet(tmp_path / "x.parquet"))
