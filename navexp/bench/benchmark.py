"""Throughput measurements behind ``pipelines/benchmark.py`` (numbers, never asserted).

Robot-steps per second of the episode kernel (scenario sampling excluded and
timed apart), compile time of a cold numba cache against load time of a warm
one, the plain-NumPy reference's speed, and a whole study point with its peak memory.
"""

from __future__ import annotations

import functools
import inspect
import json
import os
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

from navexp import reference, registry
from navexp.bench import peak_memory
from navexp.config.groups import SensorConfig, SimConfig
from navexp.config.scenarios import ScenarioConfig
from navexp.kernels import records as R
from navexp.run_config import Config, max_steps, robot_for
from navexp.sim.batch import BatchKernel, batch_kernel, run_chunk
from navexp.sim.chunk import Chunk, sample_chunk
from navexp.sim.scenario import scenario_of

AREA = 20.0 * 16.0  # m^2 of the default crowd region


def bench_config(
    controller: str, obstacles: int, beams: int, episodes: int, max_time: float
) -> Config:
    """A ``crowd`` run with ``obstacles`` discs; episodes run on through collisions
    (``stop_on_collision=false``) so every episode exercises the step loop."""
    ctrl = registry.controller(controller).config()  # an unknown name is refused
    return Config(
        robot=robot_for(controller),
        controller=ctrl,
        scenario=ScenarioConfig(density=obstacles / AREA),
        sensor=SensorConfig(beams=beams),
        sim=SimConfig(
            episodes=episodes,
            max_time=max_time,
            stop_on_collision=False,
            chunk_size=episodes,
            progress=False,
        ),
    )


def timed_run(bk: BatchKernel, chunk: Chunk, steps: int) -> tuple[float, np.ndarray, np.ndarray]:
    """One call of the episode kernel on ``chunk``, no episode traced (``steps``: the
    run's ``max_steps``): its wall time (s), the outcomes and the metrics."""
    episodes = chunk.seeds.shape[0]
    outcome = np.empty(episodes, dtype=np.int64)
    metrics = np.empty((episodes, R.N_METRICS))
    no_r = np.empty((0, steps + 1, R.N_TRACE))
    no_o = np.empty((0, steps + 1, chunk.crowd.discs.shape[1], 2))
    start = time.perf_counter()
    run_chunk(bk, chunk, outcome, metrics, no_r, no_o)
    return time.perf_counter() - start, outcome, metrics


def throughput(
    controller: str,
    obstacles: int,
    beams: int,
    threads: tuple[int, ...],
    episodes: int,
    max_time: float = 30.0,
    repeats: int = 5,
) -> list[dict]:
    """Kernel throughput on one chunk of ``episodes`` episodes at each count of
    ``threads``: one record per count, its best of ``repeats`` runs.

    The counts take turns round by round on the same chunk, so that a slow spell of
    the machine slows every count's runs of that spell, not one count's all; a
    record's ``scaling`` is its speed over the first count's (the 2-thread speed-up,
    with ``threads=(1, 2)``)."""
    cfg = bench_config(controller, obstacles, beams, episodes, max_time)
    scenario = scenario_of(cfg)
    bk = batch_kernel(cfg, scenario)
    t0 = time.perf_counter()
    chunk = sample_chunk(cfg, scenario, np.arange(episodes))
    sample_s = time.perf_counter() - t0
    periods = max_steps(cfg)
    best = dict.fromkeys(threads, np.inf)
    for _ in range(repeats):
        for count in threads:
            numba.set_num_threads(count)
            seconds, _, metrics = timed_run(bk, chunk, periods)
            best[count] = min(best[count], seconds)
    steps = float(metrics[:, R.M_STEPS].sum())
    return [
        {
            "controller": controller,
            "obstacles": obstacles,
            "beams": beams,
            "threads": count,
            "episodes": episodes,
            "steps": steps,
            "run_s": best[count],
            "steps_per_s": steps / best[count],
            "steps_per_s_per_thread": steps / best[count] / count,
            "episodes_per_s": episodes / best[count],
            "scaling": best[threads[0]] / best[count],
            "sample_s": sample_s,
        }
        for count in threads
    ]


def numpy_reference_speed(
    controller: str, obstacles: int, beams: int, episodes: int = 2, max_time: float = 10.0
) -> dict:
    """Robot-steps per second of :func:`navexp.reference.run_episode` (plain NumPy)."""
    cfg = bench_config(controller, obstacles, beams, episodes, max_time)
    scenario = scenario_of(cfg)
    steps, t0 = 0, time.perf_counter()
    for i in range(episodes):
        sample = scenario.sample(np.random.default_rng(i))
        steps += reference.run_episode(cfg, sample, scenario.bounds)["steps"]
    elapsed = time.perf_counter() - t0
    return {
        "controller": controller,
        "obstacles": obstacles,
        "beams": beams,
        "steps": steps,
        "steps_per_s": steps / elapsed,
    }


_COMPILE_PROBE = """
import json, sys, time
from numba.core import event
t0 = time.perf_counter()
from navexp.bench.benchmark import bench_config, compile_parts
from navexp import run_batch
from navexp.sim.batch import batch_kernel
from navexp.sim.scenario import scenario_of
import_s = time.perf_counter() - t0
t0 = time.perf_counter()
cfg = bench_config(sys.argv[1], 10, 90, 2, 1.0)
with event.install_recorder("numba:compile") as recorder:
    run_batch(cfg)
kernels = batch_kernel(cfg, scenario_of(cfg)).kernel.dispatchers()
print(json.dumps({"import_s": import_s, "first_call_s": time.perf_counter() - t0,
                  **compile_parts(recorder.buffer),
                  "cache_hits": sum(sum(k.stats.cache_hits.values()) for k in kernels),
                  "cache_misses": sum(sum(k.stats.cache_misses.values()) for k in kernels)}))
"""


def probe(code: str, *args: str, env: dict | None = None) -> dict:
    """The JSON that ``code`` prints last, run with ``args`` in a fresh Python process."""
    out = subprocess.run(
        [sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def compile_parts(events) -> dict:
    """Seconds that numba spent compiling (or loading) what a run called from Python,
    from its ``numba:compile`` events: the episode function of the run's kernel
    combination with everything it calls (``episode_s``), the parallel loop
    (``loop_s``), and the rest, the scenario's sampling kernels (``sampling_s``). What
    one of them calls is compiled within it, so each kernel counts once."""
    parts = {"episode_s": 0.0, "loop_s": 0.0, "sampling_s": 0.0}
    depth, started = 0, 0.0
    for timestamp, e in events:
        if e.is_start:
            depth += 1
            if depth == 1:
                started = timestamp
            continue
        depth -= 1
        if depth == 0:
            name = e.data["dispatcher"].py_func.__name__
            if name in ("run_episodes", "search_episodes"):
                part = "loop_s"
            else:
                part = "episode_s" if name.startswith("run_episodes_") else "sampling_s"
            parts[part] += timestamp - started
    return parts


_APART_PROBE = """
import json, sys, time
from navexp.bench.benchmark import bench_config
from navexp import run_batch
from navexp.sim.kernel_warmup import compile_ahead
cfg = bench_config(sys.argv[1], 10, 90, 2, 1.0)
t0 = time.perf_counter()
apart = compile_ahead([cfg], say=lambda text: None) is not None
run_batch(cfg)
print(json.dumps({"first_call_s": time.perf_counter() - t0, "compiled_apart": apart}))
"""


def compile_times(controllers) -> tuple[dict, dict, dict]:
    """First-call times of each of ``controllers`` in a fresh process with an empty numba
    cache of its own, then in another with that cache warm; and, from another empty
    cache, the first call after ``simulate.py``'s compile ahead (the episode kernel in a
    process of its own while the sampling compiles, :mod:`navexp.sim.kernel_warmup`;
    ``compiled_apart`` false on one core, where it compiles nothing).

    Each controller starts from an empty cache: a second controller measured after the
    first in one cache would load the kernels they share (the crowd's, the contact
    search, the sampling) and report a fraction of its own cold compile."""
    cold, warm, apart = {}, {}, {}
    for controller in controllers:
        cold[controller], warm[controller] = _in_own_cache(
            controller, _COMPILE_PROBE, _COMPILE_PROBE
        )
        (apart[controller],) = _in_own_cache(controller, _APART_PROBE)
    return cold, warm, apart


def _in_own_cache(controller: str, *probes: str) -> list[dict]:
    """What each of ``probes`` prints for ``controller``, one after the other, each in a
    fresh process, all in one empty kernel cache of their own (removed afterwards)."""
    with tempfile.TemporaryDirectory(prefix="navexp-compile-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        return [probe(code, controller, env=env) for code in probes]


_STUDY_PROBE = """
import json, sys, time
from navexp import run_batch
from navexp.bench.benchmark import study_config
from navexp.bench.peak_memory import peak_rss_mb
cfg = study_config(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
run_batch(study_config(sys.argv[1], int(sys.argv[2]), 2))  # compile or load outside the timing
t0 = time.perf_counter()
df = run_batch(cfg)
print(json.dumps({"wall_s": time.perf_counter() - t0, "episodes": len(df),
                  "peak_rss_mb": peak_rss_mb(), "success": float(df.success.mean())}))
"""


def study_config(controller: str, obstacles: int, episodes: int) -> Config:
    """A study point as users run it: default crowd settings, 100 s max time."""
    ctrl = registry.controller(controller).config()  # an unknown name is refused
    return Config(
        robot=robot_for(controller),
        controller=ctrl,
        scenario=ScenarioConfig(density=obstacles / AREA),
        sim=SimConfig(episodes=episodes, progress=False),
    )


_FLOOR_PROBE = (
    inspect.getsource(peak_memory)
    + """
import json
import numba, numpy, pandas, pyarrow.parquet
numba.njit(lambda x: x + 1)(1)  # numba's compiler and runtime started, as by a first kernel
print(json.dumps({"peak_rss_mb": peak_rss_mb()}))
"""
)


@functools.cache
def library_floor_mb() -> float:
    """Peak memory (MB) of a fresh process that imports what a run needs (NumPy, numba,
    pandas, pyarrow's Parquet) and compiles one trivial function, without navexp: the
    part of a study point's peak that no change to navexp can remove (measured once per
    process)."""
    return probe(_FLOOR_PROBE)["peak_rss_mb"]


def study_point(controller: str, obstacles: int, episodes: int) -> dict:
    """Wall time and peak memory of ``run_batch`` on one study point, in a fresh process,
    with the libraries' floor (:func:`library_floor_mb`) beside it."""
    rec = probe(_STUDY_PROBE, controller, str(obstacles), str(episodes))
    floor = library_floor_mb()
    return {
        "controller": controller,
        "obstacles": obstacles,
        **rec,
        "library_floor_mb": floor,
        "navexp_mb": rec["peak_rss_mb"] - floor,
    }
