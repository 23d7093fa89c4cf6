"""Compile a run's kernels before its episodes start, saying so (``simulate.py``): a
first run after a change compiles for 20-60 s, which a progress bar at 0% would not
tell from a hang.

A sweep whose points use several kernels not yet cached compiles them first, each
in a process of its own, as many at a time as there are cores (:func:`compile_ahead`):
otherwise the jobs that start together compile the same kernel together (the quick
start's two jobs compiled the integrated controller's kernel twice at once, then VO's
twice), and the next kernel waits for them.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import signal
import time
from collections.abc import Callable
from multiprocessing.connection import Connection

from navexp.environment import usable_cores
from navexp.kernels.jit import CACHE, cacheable, is_cached
from navexp.run_config import Config
from navexp.sim.batch import batch_kernel, run_batch
from navexp.sim.interrupt import end_with_sweep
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


def compile_silently(cfg: Config) -> None:
    """:func:`compile_kernels`, saying nothing (in a process of :func:`compile_ahead`)."""
    compile_kernels(cfg, say=lambda text: None)


def compile_ahead(
    configs: list[Config], say=print, compile_one: Callable[[Config], object] = compile_silently
) -> float | None:
    """Compile the kernels of a sweep's points before its jobs start (module docstring):
    each kernel that :func:`kernels_to_compile` lists, in a process of its own, one per
    core at a time; only where there are two kernels or more and two cores or more.
    ``compile_one(cfg)`` compiles one (a function a spawned process can import).

    The jobs compile anything this leaves out: a kernel whose compile fails here (an
    error, or its process killed) is named in one line, and its job compiles it again
    and reports its error. Ctrl-C (or SIGTERM) stops every compiling process before it
    is raised on.

    Returns
    -------
    float or None
        The seconds it took; None when it compiled nothing.
    """
    waiting = kernels_to_compile(configs)
    processes = min(len(waiting), usable_cores())
    if processes < 2:
        return None
    say(
        f"navexp: compiling the kernels of {len(waiting)} sweep points, {processes} at a "
        "time, before the jobs start (the first run after a change: 20-60 s)"
    )
    start = time.perf_counter()
    context = multiprocessing.get_context("spawn")  # not fork: numba's threads may run
    running: list[tuple[Config, multiprocessing.Process, Connection]] = []
    try:
        while waiting or running:
            while waiting and len(running) < processes:
                cfg = waiting.pop(0)
                reader, writer = context.Pipe(duplex=False)
                process = context.Process(
                    target=_compile_quietly, args=(cfg, compile_one, writer), daemon=True
                )
                # it starts with Ctrl-C ignored (Python keeps an ignored SIGINT ignored):
                # a terminal's Ctrl-C reaches it too, and this process stops it itself
                before = signal.signal(signal.SIGINT, signal.SIG_IGN)
                try:
                    process.start()
                finally:
                    signal.signal(signal.SIGINT, before)
                writer.close()
                running.append((cfg, process, reader))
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


def _compile_quietly(
    cfg: Config, compile_one: Callable[[Config], object], result: Connection
) -> None:
    """A compiling process: compile one kernel, then send what went wrong, in one line
    ('' if nothing)."""
    end_with_sweep()  # a sweep killed outright leaves no process compiling for it
    try:
        compile_one(cfg)
        failure = ""
    except Exception as err:  # the job compiles it again and reports the error in full
        failure = f"{type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}"
    result.send(failure)
