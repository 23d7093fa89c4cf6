"""Compile a run's kernels before its episodes start, saying so (``simulate.py``): a
first run after a change compiles for 20-60 s, which a progress bar at 0% would not
tell from a hang."""

from __future__ import annotations

import dataclasses
import time

from navexp.kernels.jit import is_cached
from navexp.run_config import Config
from navexp.sim.batch import batch_kernel, run_batch
from navexp.sim.scenario import scenario_of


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
