"""The cluster path on a real one-node SLURM (``tests/slurm/start-cluster.sh``; ``.ci/run``
starts it): sweeps through ``hydra/launcher=submitit_slurm`` give the joblib launcher's
rows, resume after a cancelled job, and a job killed at its time limit leaves no part.

Marked ``slow`` as well: the jobs keep both cores busy for about a minute, time the
default suite's other tests would wait for. ``python -m pytest -m slow`` runs them."""

import functools
import shutil
import subprocess
import sys
import time

import pandas as pd
import pytest

from tests.helpers.pipelines import ROOT, run_cli

PROBE_TIMEOUT_S = 5  # a running controller answers sinfo at once; an absent one after ~9 s


@functools.cache
def cluster_problem() -> str | None:
    """Why the cluster cannot be used here (None: it can); asked once per process, and only
    by a process that runs one of these tests (not at collection, in every worker)."""
    if shutil.which("sbatch") is None:
        return "no SLURM here (sbatch not found): run tests/slurm/start-cluster.sh"
    try:
        probe = subprocess.run(
            ["sinfo", "-h", "-o", "%t"], capture_output=True, text=True, timeout=PROBE_TIMEOUT_S
        )
    except subprocess.TimeoutExpired:
        return (
            f"SLURM not reachable (sinfo gave no answer in {PROBE_TIMEOUT_S} s): "
            "run tests/slurm/start-cluster.sh"
        )
    if probe.returncode != 0 or not probe.stdout.strip():
        return (
            f"SLURM not reachable (sinfo: {probe.stderr.strip()}): run tests/slurm/start-cluster.sh"
        )
    return None


pytestmark = [pytest.mark.slurm, pytest.mark.slow]


@pytest.fixture(autouse=True)
def needs_cluster():
    problem = cluster_problem()
    if problem is not None:
        pytest.skip(problem)


SLURM = [
    "hydra/launcher=submitit_slurm",
    "hydra.launcher.partition=compute",
    "hydra.launcher.cpus_per_task=1",
    "hydra.launcher.mem_gb=1",
]


def sweep(tmp_path, study, *extra, launcher=SLURM, minutes=10):
    args = [
        "-m",
        "controller=integrated,vo",
        "sim.progress=false",
        *launcher,
        f"study_dir={tmp_path / study}",
        f"hydra.sweep.dir={tmp_path / (study + '-runs')}",
        *extra,
    ]
    if launcher is SLURM:
        args.append(f"hydra.launcher.timeout_min={minutes}")
    return args


def rows(folder):
    df = pd.read_parquet(folder)
    return df.sort_values(["controller", "episode"], ignore_index=True)


def test_slurm_sweep_gives_the_joblib_rows(tmp_path):
    run_cli("simulate.py", *sweep(tmp_path, "slurm", "debug=smoke"))
    run_cli("simulate.py", *sweep(tmp_path, "local", "debug=smoke", launcher=["sim.threads=1"]))
    assert len(list((tmp_path / "slurm").glob("part-*.parquet"))) == 2
    pd.testing.assert_frame_equal(rows(tmp_path / "slurm"), rows(tmp_path / "local"))


def jobs():
    """``(job id, state)`` of this user's queued and running jobs."""
    out = subprocess.run(["squeue", "-h", "-o", "%i %T"], capture_output=True, text=True)
    return [tuple(line.split()) for line in out.stdout.splitlines()]


def test_a_cancelled_job_is_all_a_rerun_computes(tmp_path):
    # 5,000 episodes of the default scene: each job runs 10-20 s on its core, long after
    # both are running, when one is cancelled
    args = sweep(tmp_path, "study", "sim.episodes=5000")
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "pipelines" / "simulate.py"), *args],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 120
    while sum(state == "RUNNING" for _, state in jobs()) < 2 and time.time() < deadline:
        time.sleep(0.5)
    ours = {job for job, _ in jobs()}
    victim = sorted(job for job, state in jobs() if state == "RUNNING")[0]
    subprocess.run(["scancel", victim], check=True)
    assert proc.wait(timeout=300) != 0  # the sweep reports the cancelled job
    deadline = time.time() + 300  # the other job runs on after the sweep exits: count after it
    while ours & {job for job, _ in jobs()} and time.time() < deadline:
        time.sleep(0.5)
    assert not ours & {job for job, _ in jobs()}
    parts = list((tmp_path / "study").glob("part-*.parquet"))
    assert len(parts) <= 1 and not list((tmp_path / "study").glob(".*.tmp"))
    rerun = run_cli("simulate.py", *args)
    assert (
        f"2 sweep point(s): {len(parts)} complete, skipped; {2 - len(parts)} to run" in rerun.stdout
    )
    df = rows(tmp_path / "study")
    assert len(df) == 10000 and not df.duplicated(["controller", "episode"]).any()


def test_a_job_killed_at_its_time_limit_leaves_no_part(tmp_path):
    # far more than a minute of work, a one-minute limit: the jobs end before they are done
    # (SLURM sends its time-limit signal ahead of the limit, submitit's handler ends the
    # job; past the limit SLURM would kill it), and no part may be left half written
    args = sweep(tmp_path, "study", "sim.episodes=400000", "sim.max_time=100", minutes=1)
    proc = run_cli("simulate.py", *args, check=False)
    assert proc.returncode != 0
    assert not list((tmp_path / "study").glob("part-*.parquet"))
    assert not list((tmp_path / "study").glob(".*.tmp"))
