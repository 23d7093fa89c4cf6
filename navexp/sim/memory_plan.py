"""The memory a run will allocate, estimated before anything runs, term by term, each
with the key whose value sets its size: a run that would need more than
:func:`navexp.errors.memory_limit` is refused naming the key of its largest term."""

from __future__ import annotations

import numba
import numpy as np

from navexp.errors import ConfigError, memory_limit
from navexp.kernels import records as R
from navexp.registry import CROWD_MODELS
from navexp.run_config import Config, max_steps
from navexp.scenarios import Scenario
from navexp.scenarios.walls import wall_disc_count, wall_disc_spacing

# bytes an episode's row takes at its peak, while its part is written: the frame, its Arrow
# table and the frame read back for the rows' digest (2.5-2.6 KB measured on 2026-12-18,
# tests/test_memory_plan.py)
ROW_BYTES = 3000


def memory_terms(cfg: Config, scenario: Scenario) -> list[tuple[float, str, str]]:
    """What a run allocates, as ``(bytes, key, what)``: the key whose value sets the size.

    Every array a run allocates is here: rows; the inputs of two chunks
    (``min(chunk_size, episodes)`` episodes each: the one running, and the next one,
    sampled and stacked meanwhile); traces;
    and, once per running thread, the controller's workspace, the crowd model's
    buffers and the crowd's contact bookkeeping. The
    sizes are rough but err high.
    """
    sim, sc = cfg.sim, cfg.scenario
    chunk = min(sim.chunk_size, sim.episodes)
    threads = min(sim.threads or numba.config.NUMBA_NUM_THREADS, chunk)
    discs = max(scenario.max_discs, 1)
    spacing = wall_disc_spacing(cfg.controller)
    wall_points = wall_disc_count(getattr(scenario, "walls", np.zeros((0, 4))), spacing)
    traced = min(sim.trace_episodes, sim.episodes, sim.chunk_size)
    steps = max_steps(cfg) + 1
    sizes = ", ".join(f"scenario.{k}={getattr(sc, k)!r}" for k in scenario.size_keys)
    tracked = CROWD_MODELS[scenario.motion].kernel.SEPARATION_TRACKED
    beams = cfg.sensor.beams
    terms = [
        (float(sim.episodes) * ROW_BYTES, f"sim.episodes={sim.episodes}", "their rows"),
        (
            8.0 * traced * steps * (3 * R.N_TRACE + 16 * discs),
            f"sim.trace_episodes={sim.trace_episodes}",
            f"traces of {traced} episode(s) of {steps} steps (sim.max_time={sim.max_time})",
        ),
        (
            # per thread and disc: the obstacles (6), the state's anchors (4), VO's discs (5),
            # their noisy velocities (2) and flags (1), and their reachable rows (6)
            8.0 * discs * (3 * chunk * (R.N_DISC + R.N_AGENT + R.N_ANCHOR + 2) + threads * 24)
            + (4.0 * threads * discs**2 if tracked else 0.0),
            sizes or f"scenario={sc.name}",
            f"crowds of up to {discs} discs",
        ),
        (
            8.0 * wall_points * (3 * chunk + 11 * threads),
            f"controller.wall_disc_radius={spacing!r}",
            f"{wall_points:.3g} discs along the walls",
        ),
        (8.0 * beams * (3 + 3 * threads), f"sensor.beams={beams}", "the scans"),
    ]
    terms += [(threads * b, key, what) for b, key, what in cfg.controller.memory_terms(cfg)]
    if scenario.motion == "orca":
        terms.append(
            (
                80.0 * threads * (sc.orca_max_neighbors + 1),
                f"scenario.orca_max_neighbors={sc.orca_max_neighbors}",
                "ORCA's buffers",
            )
        )
    return terms


def check_memory(cfg: Config, scenario: Scenario) -> None:
    """Refuse a run whose :func:`memory_terms` add up to more than
    :func:`navexp.errors.memory_limit`, naming the key of the largest term."""
    limit = memory_limit()
    terms = memory_terms(cfg, scenario)
    total = sum(b for b, _, _ in terms)
    if total > limit:
        size, key, what = max(terms, key=lambda term: term[0])
        raise ConfigError(
            f"{key}: {what} need about {size / 1e9:.3g} GB (the run {total / 1e9:.3g} GB), "
            f"more than the {limit / 1e9:.3g} GB a run may use"
        )
