"""A run or a sweep compiles the kernels its points use before its jobs start, each in a
process of its own on a chunk of an empty scene, as many at a time as there are cores,
while its own process compiles the sampling (``navexp.sim.kernel_warmup``)."""

import contextlib
import dataclasses
import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
import time

import numba
import numpy as np
import pytest

from navexp import registry
from navexp.run_config import config_from_dict, validate
from navexp.sim import kernel_warmup
from navexp.sim.batch import batch_kernel, run_batch
from navexp.sim.chunk import sample_chunk
from navexp.sim.kernel_warmup import (
    compile_ahead,
    compile_episode,
    empty_chunk,
    kernels_to_compile,
)
from navexp.sim.scenario import scenario_of
from tests.helpers.compile_probes import (
    compile_a_while,
    compile_failing,
    compile_killed,
    records,
)
from tests.helpers.configs import make_config
from tests.helpers.pipelines import ROOT, default_sigint, smoke_sweep


def points(tmp_path, *controllers):
    """One point per controller, at two densities each, recording into ``tmp_path``."""
    return [
        dataclasses.replace(make_config(c, density=d), study_dir=str(tmp_path))
        for c in controllers
        for d in (0.02, 0.05)
    ]


@pytest.fixture
def nothing_cached(monkeypatch):
    """Every kernel uncached, and two cores (the processes also overlap on one)."""
    monkeypatch.setattr(kernel_warmup, "is_cached", lambda episode: False)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})


def test_each_kernel_is_compiled_once_in_a_process_of_its_own_at_the_same_time(
    tmp_path, nothing_cached
):
    said = []
    spent = compile_ahead(points(tmp_path, "integrated", "vo"), said.append, compile_a_while)
    done = records(tmp_path)
    assert sorted(r["controller"] for r in done) == ["integrated", "vo"]  # once each
    assert len({r["pid"] for r in done} | {os.getpid()}) == 3  # two processes, not this one
    assert max(r["start"] for r in done) < min(r["end"] for r in done)  # at the same time
    assert spent is not None and said[0].startswith(
        "navexp: compiling the kernels of 2 sweep points, 2 at a time"
    )


def test_no_more_kernels_compile_at_a_time_than_there_are_cores(tmp_path, nothing_cached):
    said = []
    compile_ahead(points(tmp_path, "integrated", "vo", "orca"), said.append, compile_a_while)
    done = sorted(records(tmp_path), key=lambda r: r["start"])
    assert sorted(r["controller"] for r in done) == ["integrated", "orca", "vo"]
    assert done[2]["start"] >= min(r["end"] for r in done[:2])  # the third waited for one
    assert said[0].startswith("navexp: compiling the kernels of 3 sweep points, 2 at a time")


def test_the_sampling_compiles_here_while_the_kernel_compiles_apart(
    tmp_path, monkeypatch, nothing_cached
):
    seen = []  # when the sampling compiles: processes compiling, and those done

    def sampling(configs):
        seen.append((len(multiprocessing.active_children()), len(records(tmp_path))))

    monkeypatch.setattr(kernel_warmup, "compile_sampling", sampling)
    said = []
    assert compile_ahead(points(tmp_path, "integrated"), said.append, compile_a_while)
    assert seen == [(1, 0)]  # once, while the kernel's process compiled
    (done,) = records(tmp_path)
    assert done["pid"] != os.getpid()
    assert said[0].startswith("navexp: compiling the kernels of this run")


def scene_config(scene: str, controller: str = "integrated"):
    """A small run of ``scene`` (its default crowd model) for ``controller``."""
    data = {"scenario": {"name": scene}, "controller": {"name": controller}}
    return validate(config_from_dict({**data, "sim": {"episodes": 3, "progress": False}}))


def kinds(chunk) -> list:
    """The numba type of each of a chunk's arrays (what a compiled kernel is for)."""
    return [numba.typeof(a) for a in (chunk.seeds, chunk.poses, *chunk.crowd, chunk.redraws)]


@pytest.mark.parametrize("scene", list(registry.SCENARIOS))
def test_an_empty_scene_has_the_types_of_a_sampled_chunk(scene):
    cfg = scene_config(scene)
    scenario = scenario_of(cfg)
    assert kinds(empty_chunk(scenario)) == kinds(sample_chunk(cfg, scenario, np.arange(3)))


@pytest.mark.parametrize(
    "scene, controller",
    [("crowd", "integrated"), ("circle_crossing", "vo"), ("pedestrians", "integrated")],
)
def test_compiling_on_an_empty_scene_compiles_what_a_run_loads(scene, controller):
    cfg = scene_config(scene, controller)
    run_batch(cfg)  # compiled (or loaded) for its sampled chunk
    kernel = batch_kernel(cfg, scenario_of(cfg)).kernel
    compiled = [list(d.signatures) for d in kernel.dispatchers()]
    compile_episode(cfg)
    assert [list(d.signatures) for d in kernel.dispatchers()] == compiled  # nothing new


def test_one_core_or_cached_kernels_are_left_to_the_jobs(tmp_path, monkeypatch, nothing_cached):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
    assert compile_ahead(points(tmp_path, "integrated", "vo"), print, compile_a_while) is None
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    monkeypatch.setattr(kernel_warmup, "is_cached", lambda episode: True)
    assert kernels_to_compile(points(tmp_path, "integrated", "vo")) == []
    monkeypatch.setattr(kernel_warmup, "is_cached", lambda episode: False)
    monkeypatch.setattr(kernel_warmup, "cacheable", lambda func: False)  # code outside
    assert kernels_to_compile(points(tmp_path, "integrated", "vo")) == []
    monkeypatch.setattr(kernel_warmup, "cacheable", lambda func: True)
    monkeypatch.setattr(kernel_warmup, "CACHE", False)  # a cache that cannot be written
    assert kernels_to_compile(points(tmp_path, "integrated", "vo")) == []
    assert records(tmp_path) == []


@pytest.mark.parametrize(
    "compile_one, why",
    [
        (compile_failing, "ValueError: cannot type this"),
        (compile_killed, f"its process ended with exit code -{signal.SIGKILL.value}"),
    ],
    ids=["error", "killed"],
)
def test_a_failed_compile_is_named_in_one_line_and_left_to_its_jobs(
    tmp_path, nothing_cached, compile_one, why
):
    said = []
    compile_ahead(points(tmp_path, "integrated", "vo"), said.append, compile_one)
    assert [r["controller"] for r in records(tmp_path)] == ["integrated"]
    assert (
        f"navexp: compiling ahead failed for controller=vo scenario=crowd ({why}); "
        "its jobs compile it"
    ) in said


SCRIPT = """
import dataclasses, os, sys
from navexp.sim import kernel_warmup
from tests.helpers.compile_probes import compile_forever
from tests.helpers.configs import make_config
kernel_warmup.is_cached = lambda episode: False
os.sched_getaffinity = lambda pid: {0, 1}
configs = [dataclasses.replace(make_config(c), study_dir=sys.argv[1]) for c in ("integrated", "vo")]
try:
    kernel_warmup.compile_ahead(configs, print, compile_forever)
except KeyboardInterrupt:
    sys.exit(130)
"""


def compiling(tmp_path) -> tuple[subprocess.Popen, list[int]]:
    """A sweep's process compiling two kernels (a minute each), and the two processes'
    ids once they have started."""
    proc = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(SCRIPT), str(tmp_path)],
        cwd=ROOT,
        start_new_session=True,
        preexec_fn=default_sigint,  # as from a terminal, whatever started the suite
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while len(records(tmp_path)) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    workers = [r["pid"] for r in records(tmp_path)]
    assert len(workers) == 2, "the compiling processes did not start"
    return proc, workers


def gone(pid: int, seconds: float) -> bool:
    """Whether process ``pid`` is gone within ``seconds``."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def test_ctrl_c_stops_every_compiling_process(tmp_path):
    # Ctrl-C in a terminal reaches the whole process group: the compiling processes
    # ignore it, and the sweep's process stops them before it ends
    proc, workers = compiling(tmp_path)
    assert all(r["sigint_ignored"] for r in records(tmp_path))  # else each prints a traceback
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and "Traceback" not in err, err
    assert all(gone(pid, 0.5) for pid in workers)  # not left compiling


def test_a_run_killed_outright_leaves_no_process_compiling(tmp_path):
    proc, workers = compiling(tmp_path)  # a single run's or a sweep's process alike
    proc.kill()  # SIGKILL: the process stops nothing
    proc.communicate(timeout=30)
    try:
        assert all(gone(pid, 10.0) for pid in workers)  # not a minute later
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)


@pytest.mark.slow
def test_a_sweeps_jobs_find_its_kernels_compiled(tmp_path, monkeypatch):
    monkeypatch.setenv("NAVEXP_CACHE_DIR", str(tmp_path / "cache"))  # nothing cached
    _, proc = smoke_sweep(tmp_path, "controller=integrated,vo")
    assert "navexp: compiling the kernels of 2 sweep points, 2 at a time" in proc.stdout
    assert "compiling the kernels of this run" not in proc.stdout  # no job compiled
