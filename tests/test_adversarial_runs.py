"""What a hostile user found about runs (issue "Nothing counted twice, nothing stale, no
traceback"): one part per point, current kernel caches, the envelope of one controller,
signals, concurrent runs. Each test failed on the code before the fix; a subprocess only
where a process boundary is the point (signals, environment, Hydra's folders)."""

import concurrent.futures
import dataclasses
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from navexp import run_batch
from navexp.analysis.replay import locate
from navexp.config.scenarios import ScenarioConfig
from navexp.config.vo import VOControllerConfig
from navexp.errors import StudyError
from navexp.kernels import geometry
from navexp.kernels.jit import jit, kernel_cache_dir, kernel_digest
from navexp.sim.interrupt import KERNEL_THREAD, abort_flag, call_abortable
from navexp.sim.scenario import build_scenario
from navexp.study.store import part_path, read_study
from navexp.study.sweep_point import run_point
from tests.helpers.configs import make_config
from tests.helpers.pipelines import ROOT, default_sigint, run_cli, smoke_sweep
from tests.helpers.points import point

# 1. one point, one part; two parts of one point are refused by the reader


def test_a_value_equal_to_its_default_in_effect_names_the_same_part(tmp_path):
    study, proc = smoke_sweep(tmp_path, "controller.gain=null,10")  # sim.dt 0.1: 10 = 1/dt
    assert "are the same point (one part): it is computed once" in proc.stdout
    assert "1 sweep point(s)" in proc.stdout
    assert len(list(study.glob("part-*.parquet"))) == 1
    assert proc.stdout.count("navexp: computed") == 1 and "navexp: skipped" in proc.stdout
    assert len(read_study(study)) == 4


def test_two_parts_of_one_point_are_refused_naming_both(tmp_path):
    cfg = point(tmp_path)
    run_point(cfg)
    copy = part_path(cfg).with_name("part-0000000000000000.parquet")
    shutil.copy(part_path(cfg), copy)
    with pytest.raises(StudyError, match=rf"{copy.name} and .*{part_path(cfg).name}: both hold"):
        read_study(cfg.study_dir)
    with pytest.raises(StudyError, match=rf"{copy.name} and .*{part_path(cfg).name}: both hold"):
        locate(cfg.study_dir, 1)  # replay drew "integrated-integrated"


# 2. the kernel cache is always the current code's, or refused


def test_an_unwritable_cache_folder_is_refused_in_one_line(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    proc = run_cli(
        "simulate.py",
        "debug=smoke",
        f"study_dir={tmp_path / 'study'}",
        env={"NAVEXP_CACHE_DIR": str(blocker), "NUMBA_CACHE_DIR": ""},
        check=False,
    )
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().startswith(f"navexp: error: NAVEXP_CACHE_DIR='{blocker}'")
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "study").exists()


@pytest.mark.parametrize("variable", ["NAVEXP_CACHE_DIR", "NUMBA_CACHE_DIR"])
def test_any_cache_root_holds_one_folder_per_kernel_digest(tmp_path, monkeypatch, variable):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv(variable, str(tmp_path))
    func = geometry.wrap_angle.py_func
    assert kernel_cache_dir(func) == tmp_path / f"numba-{kernel_digest(func)}"


def _wrap_outside_the_package(angle):
    return geometry.wrap_angle(angle)


def test_a_kernel_outside_the_package_is_compiled_without_a_cache():
    # a test's helper kernel: its folder's digest cannot follow its imports, so, cached,
    # it would go on running a navexp kernel's old code after that kernel is edited
    helper = jit(_wrap_outside_the_package)
    assert helper(7.0) == geometry.wrap_angle(7.0)
    assert helper.stats.cache_path is None
    inside = geometry.wrap_angle.stats.cache_path
    assert Path(inside).is_relative_to(kernel_cache_dir(geometry.wrap_angle.py_func))


# 3. the envelope is one controller's


def test_envelope_counts_only_the_controller_it_is_for(tmp_path):
    study, _ = smoke_sweep(tmp_path, "controller=integrated,vo")
    run_cli("envelope.py", f"study_dir={study}", "escape_search=0")
    table = pd.read_csv(study / "_reports" / "envelope.csv")
    assert table["episodes"].tolist() == [4]  # 4 integrated episodes, not 8 pooled
    proc = run_cli("envelope.py", f"study_dir={study}", "controller_name=pid", check=False)
    assert proc.returncode == 2
    assert "controller_name='pid': not a controller of the study" in proc.stderr
    # the scenario is chosen by a key of its own: scenario= is Hydra's group of run configs
    proc = run_cli("envelope.py", f"study_dir={study}", "scenario_name=groups", check=False)
    assert proc.returncode == 2
    assert "scenario_name='groups': not a scenario of the study" in proc.stderr
    # nor a robot other than the Dubins car its axes and its escape search are about
    run_cli(
        "simulate.py", "debug=smoke", "controller=orca", "robot=holonomic", f"study_dir={study}"
    )
    proc = run_cli("envelope.py", f"study_dir={study}", "controller_name=orca", check=False)
    assert proc.returncode == 2 and "it drives robot.model=holonomic" in proc.stderr


# 4, 18. signals end a sweep and its workers; Ctrl-C stops a long kernel call


def session_processes(sid: int) -> list[str]:
    out = subprocess.run(
        ["ps", "-o", "pid=,args=", "-s", str(sid)], capture_output=True, text=True
    ).stdout
    return [line for line in out.splitlines() if line.strip()]


def long_sweep(tmp_path) -> subprocess.Popen:
    """A sweep of 4 points of 100,000 episodes in a session of its own, once its two joblib
    workers compute (their points' locks are taken)."""
    proc = subprocess.Popen(
        [
            sys.executable,
            str(ROOT / "pipelines" / "simulate.py"),
            "-m",
            "debug=smoke",
            "sim.episodes=100000",
            "scenario.density=0.01,0.02,0.03,0.04",
            f"study_dir={tmp_path / 'study'}",
            f"hydra.sweep.dir={tmp_path / 'multirun'}",
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
        preexec_fn=default_sigint,
    )
    deadline = time.monotonic() + 120
    while len(list(tmp_path.glob("study/.part-*.lock"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)  # each worker takes its point's lock as its job begins
    time.sleep(1.0)  # the workers are computing
    return proc


def wait_until_gone(proc) -> list[str]:
    """The processes of ``proc``'s session still there after up to 30 s."""
    for _ in range(60):
        if not session_processes(proc.pid):
            break
        time.sleep(0.5)
    return session_processes(proc.pid)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_signal_to_a_sweep_ends_it_and_its_workers(tmp_path, sig):
    proc = long_sweep(tmp_path)
    try:
        assert len(session_processes(proc.pid)) >= 3
        proc.send_signal(sig)
        output = proc.communicate(timeout=30)[0]
        assert wait_until_gone(proc) == [], "workers outlived their sweep"
        assert proc.returncode == 130, output
        assert "navexp: interrupted" in output and "Traceback" not in output
        assert not list(tmp_path.glob("study/part-*.parquet"))  # 100,000 episodes: none done
    finally:
        if proc.poll() is None or session_processes(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)


def test_a_sweep_killed_outright_leaves_no_worker_computing(tmp_path):
    # SIGKILL (or the out-of-memory killer) runs no handler in the sweep's process: its
    # workers end on their own when they find it gone
    proc = long_sweep(tmp_path)
    try:
        assert len(session_processes(proc.pid)) >= 3
        proc.kill()
        proc.communicate(timeout=30)
        assert wait_until_gone(proc) == [], "workers outlived their sweep"
        assert not list(tmp_path.glob("study/part-*.parquet"))
    finally:
        if session_processes(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)


def test_a_worker_killed_ends_the_sweep_in_one_line(tmp_path):
    # as the out-of-memory killer ends the largest process: a worker
    proc = long_sweep(tmp_path)
    try:
        workers = [
            line.split()[0]
            for line in session_processes(proc.pid)
            if "-m joblib.externals.loky" in line
        ]
        assert workers, session_processes(proc.pid)
        os.kill(int(workers[0]), signal.SIGKILL)
        output = proc.communicate(timeout=60)[0]
        assert proc.returncode == 1, output
        assert "navexp: error: a worker process of the sweep died ({SIGKILL(-9)})" in output
        assert "Traceback" not in output, output
        assert wait_until_gone(proc) == [], "workers outlived their sweep"
        assert not list(tmp_path.glob("study/part-*.parquet"))
    finally:
        if proc.poll() is None or session_processes(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)


@pytest.fixture
def ctrl_c():
    """``ctrl_c(seconds)`` sends this process SIGINT after ``seconds``, with Python's handler
    in place (a shell starts background jobs with SIGINT ignored)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timers = []

    def after(seconds: float) -> None:
        timers.append(threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT)))
        timers[-1].start()

    yield after
    for timer in timers:
        timer.cancel()
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_stops_a_long_kernel_call_and_leaves_no_kernel_running(ctrl_c):
    cfg = make_config("vo", episodes=4)
    run_batch(cfg)  # compiled: what follows is the kernel alone
    slow = dataclasses.replace(cfg, controller=VOControllerConfig(candidates=100_000))
    start = time.monotonic()
    ctrl_c(1.0)
    with pytest.raises(KeyboardInterrupt):
        run_batch(slow)  # minutes of work (it ignored Ctrl-C for over 150 s)
    assert time.monotonic() - start < 30
    assert KERNEL_THREAD.running == 0  # the interrupted call has returned


def test_an_error_of_the_work_done_meanwhile_stops_the_kernel():
    # a batch samples its next chunk while the kernel runs: when that sampling fails
    # (or Ctrl-C comes during it) the kernel must stop too, not run on unseen
    abort = abort_flag()

    def kernel(flag):  # runs until told to stop (at most 60 s)
        end = time.monotonic() + 60
        while not flag[0] and time.monotonic() < end:
            time.sleep(0.01)

    def failing():
        raise ValueError("scene")

    start = time.monotonic()
    with pytest.raises(ValueError, match="scene"):
        call_abortable(kernel, abort, abort=abort, meanwhile=failing)
    assert abort[0] == 1
    assert time.monotonic() - start < 30
    assert KERNEL_THREAD.running == 0  # the interrupted call has returned
    done = abort_flag()
    done[0] = 1  # a kernel that returns at once; what meanwhile returns comes back
    assert call_abortable(kernel, done, abort=done, meanwhile=lambda: "next") == "next"


def test_ctrl_c_stops_the_placement_of_a_huge_crowd(ctrl_c):
    huge = dataclasses.replace(make_config(episodes=1), scenario=ScenarioConfig(length=1e6))
    scenario = build_scenario(huge.scenario, 100.0, 0.25)  # 800,000 discs: hours of placing
    start = time.monotonic()
    ctrl_c(1.0)
    with pytest.raises(KeyboardInterrupt):
        scenario.sample(np.random.default_rng(0))
    assert time.monotonic() - start < 30


# 5. concurrent runs of one point


def test_two_concurrent_runs_of_one_point_both_end_well_with_one_part(tmp_path):
    cfg = point(tmp_path, episodes=600)
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        statuses = sorted(s for s, _ in pool.map(run_point, [cfg, cfg]))
    assert statuses == ["computed", "skipped"]  # the second waited for the first
    assert len(list((tmp_path / "study").glob("part-*.parquet"))) == 1
    assert len(read_study(cfg.study_dir)) == 600


def test_only_temporary_files_of_dead_writers_are_removed(tmp_path):
    cfg = point(tmp_path)
    path = part_path(cfg)
    path.parent.mkdir(parents=True)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    writer = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
    host = os.uname().nodename
    orphan = path.with_name(f".{path.name}.{host}.{dead.pid}.tmp")
    alive = path.with_name(f".{path.name}.{host}.{writer.pid}.tmp")
    other_host = path.with_name(f".{path.name}.elsewhere.{dead.pid}.tmp")
    try:
        for tmp in (orphan, alive, other_host):
            tmp.write_text("being written")
        run_point(cfg)
    finally:
        writer.kill()
    assert not orphan.exists() and alive.exists() and other_host.exists()
