"""Compile a run's kernels before its episodes start, saying so (``simulate.py``): a
first run after a change compiles for 20-60 s, which a progress bar at 0% would not
tell from a hang.

A run, or a sweep whose points use kernels not yet cached, compiles them first, each
in a process of its own, as many at a time as there are cores (:func:`compile_ahead`),
while its own process compiles the crowd's sampling kernels: alone, a process
compiles the sampling (about 6 s) and then the episode kernel (about 17 s) one after
the other, on one core. A sweep's jobs that start together would otherwise compile
the same kernel together (the quick start's two jobs compiled the integrated
controller's kernel twice at once, then VO's twice), and the next kernel waits for
them.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import signal
import time
from collections.abc import Callable
from multiprocessing.connection import Connection

import numpy as np

from navexp.environment import usable_cores
from navexp.kernels import records as R
from navexp.kernels.jit import CACHE, cacheable, is_cached
from navexp.run_config import Config, max_steps
from navexp.scenarios import Scenario
from navexp.sim.batch import batch_kernel, run_batch, run_chunk
from navexp.sim.chunk import Chunk, sample_chunk
from navexp.sim.orphan_watch import end_with_parent
from navexp.sim.scenario import scenario_of

POLL = 0.2  # s, how often the sweep's process looks up from the compiling ones


def compile_kernels(cfg: Config, say=print) -> float | None:
    """Compile the run's episode kernel now if numba has not cached it, saying so first, so
    that a progress bar started afterwards counts episodes, not compilation (a first run
    after a change compiles for 20-60 s). The seconds it took, None if it was cached."""
    if is_cached(batch_kernel(cfg, scenario_of(cfg)).kernel.episode):  # the loop is quick
        return None
    say("navexp: compiling the kernels of this run (the first run after a change: 20-60 s)")
    start = time.perf_counter()
    one = dataclasses.replace(
        cfg, sim=dataclasses.replace(cfg.sim, episodes=1, trace_episodes=0, progress=False)
    )
    run_batch(one)
    spent = time.perf_counter() - start
    say(f"navexp: compiled in {spent:.0f} s")
    return spent


def kernels_to_compile(configs: list[Config]) -> list[Config]:
    """One of ``configs`` for each episode kernel they use that numba has not cached, in
    their order. A kernel that cannot be cached (code outside the package, or a kernel
    cache that cannot be written) is left to its jobs: compiling it first would not
    spare them anything."""
    if not CACHE:
        return []
    seen = set()
    todo = []
    for cfg in configs:
        episode = batch_kernel(cfg, scenario_of(cfg)).kernel.episode
        if episode in seen:
            continue
        seen.add(episode)
        if cacheable(episode.py_func) and not is_cached(episode):
            todo.append(cfg)
    return todo


def empty_chunk(scenario: Scenario) -> Chunk:
    """The chunk of one episode of an empty scene (no obstacle, the robot at its target),
    with the scenario's tracks: its arrays have the types of every sampled chunk's
    (:func:`navexp.sim.chunk.sample_chunk`), so the episode kernel compiled for it is the
    one a run of ``scenario`` loads, and nothing of the scenario's sampling is compiled
    for it."""
    return Chunk(
        np.zeros(1, dtype=np.int64),
        np.zeros((1, R.N_POSE)),
        R.padded_crowd(1, 0, 0, 0, 0, scenario.track_x, scenario.track_y),
        np.zeros(1, dtype=np.int64),
    )


def compile_episode(cfg: Config) -> None:
    """Compile (or load) the run's episode kernel and its parallel loop, and nothing of the
    crowd's sampling: one call on a chunk of an empty scene, whose arrays have the types
    of a sampled chunk's (:func:`empty_chunk`)."""
    scenario = scenario_of(cfg)
    chunk = empty_chunk(scenario)
    traced = (0, max_steps(cfg) + 1)
    run_chunk(
        batch_kernel(cfg, scenario),
        chunk,
        np.empty(1, dtype=np.int64),
        np.empty((1, R.N_METRICS)),
        np.empty((*traced, R.N_TRACE)),
        np.empty((*traced, chunk.crowd.discs.shape[1], 4)),
    )


def compile_sampling(configs: list[Config]) -> None:
    """Compile (or load) the sampling kernels of ``configs``: each one's first episode is
    drawn as a run draws its chunks (:func:`navexp.sim.chunk.sample_chunk`)."""
    for cfg in configs:
        sample_chunk(cfg, scenario_of(cfg), np.arange(1))


def compile_ahead(
    configs: list[Config], say=print, compile_one: Callable[[Config], object] = compile_episode
) -> float | None:
    """Compile the kernels of a run's or a sweep's points before its jobs start (module
    docstring): each episode kernel that :func:`kernels_to_compile` lists, in a process
    of its own, one per core at a time, while this process compiles their points'
    sampling (:func:`compile_sampling`); only where there are two cores or more.
    ``compile_one(cfg)`` compiles one (a function a spawned process can import); this
    process must not be a joblib worker, whose spawned children fail to start.

    The jobs compile anything this leaves out: a kernel whose compile fails here (an
    error, or its process killed) is named in one line, and its job compiles it again
    and reports its error. Ctrl-C (or SIGTERM) stops every compiling process before it
    is raised on; a compiling process ends by itself when this one is killed outright.

    Returns
    -------
    float or None
        The seconds it took; None when it compiled nothing.
    """
    waiting = kernels_to_compile(configs)
    cores = usable_cores()
    if not waiting or cores < 2:
        return None
    processes = min(len(waiting), cores)
    if len(waiting) == 1:
        say("navexp: compiling the kernels of this run (the first run after a change: 20-60 s)")
    else:
        say(
            f"navexp: compiling the kernels of {len(waiting)} sweep points, {processes} at "
            "a time, before the jobs start (the first run after a change: 20-60 s)"
        )
    start = time.perf_counter()
    sampling = list(waiting)
    context = multiprocessing.get_context("spawn")  # not fork: numba's threads may run
    running: list[tuple[Config, multiprocessing.Process, Connection]] = []
    try:
        while waiting or running:
            while waiting and len(running) < processes:
                running.append(_start_compiling(context, waiting.pop(0), compile_one))
            if sampling:  # while the kernels compile apart
                compile_sampling(sampling)
                sampling = []
            time.sleep(POLL)
            for entry in [e for e in running if e[1].exitcode is not None]:
                running.remove(entry)
                cfg, process, reader = entry
                try:
                    failure = reader.recv()
                except EOFError:  # it died before it could say
                    failure = f"its process ended with exit code {process.exitcode}"
                if failure:
                    say(
                        f"navexp: compiling ahead failed for controller={cfg.controller.name} "
                        f"scenario={cfg.scenario.name} ({failure}); its jobs compile it"
                    )
    finally:  # Ctrl-C, or any error here: no compiling process outlives this
        for _, process, _ in running:
            process.terminate()
            process.join()
    spent = time.perf_counter() - start
    say(f"navexp: compiled in {spent:.0f} s")
    return spent


def _start_compiling(
    context, cfg: Config, compile_one: Callable[[Config], object]
) -> tuple[Config, multiprocessing.Process, Connection]:
    """A compiling process for ``cfg``'s kernel, started, and the end of its pipe."""
    reader, writer = context.Pipe(duplex=False)
    process = context.Process(
        target=_compile_quietly, args=(cfg, compile_one, writer, os.getpid()), daemon=True
    )
    # it starts with Ctrl-C ignored (Python keeps an ignored SIGINT ignored): a
    # terminal's Ctrl-C reaches it too, and this process stops it itself
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        process.start()
    finally:
        signal.signal(signal.SIGINT, before)
    writer.close()
    return cfg, process, reader


def _compile_quietly(
    cfg: Config, compile_one: Callable[[Config], object], result: Connection, parent: int
) -> None:
    """A compiling process: compile one kernel, then send what went wrong, in one line
    ('' if nothing)."""
    end_with_parent(parent)  # its parent killed outright leaves no process compiling
    try:
        compile_one(cfg)
        failure = ""
    except Exception as err:  # the job compiles it again and reports the error in full
        failure = f"{type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}"
    result.send(failure)
