"""Where a robot step's time goes, stage by stage (``pipelines/benchmark.py``, JSON key
``stages``; numbers, never asserted).

Measured honestly, on the same episodes: for each stage of
:data:`navexp.kernels.stage_twice.STAGES` a variant of the episode kernel runs that
stage twice per period; its extra time over the full kernel is the stage's cost.
The variant's rows must equal the full kernel's (checked: a stage that is not
idempotent is reported as ``not_idempotent`` rather than timed). What is left of the
full kernel's time is ``bookkeeping`` (clearance and separation at the samples, the
robot's move, the target test, the crowd's advance, traces and metrics). Times are
the best of ``repeats`` runs of one chunk on one thread, the kernels in turn each
round, in microseconds per robot step.
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np

from navexp.bench.benchmark import bench_config, timed_run
from navexp.bench.crowd_benchmark import crossing_config
from navexp.kernels import records as R
from navexp.kernels.episode import episode_kernel
from navexp.kernels.stage_twice import STAGES
from navexp.registry import CONTROLLERS, CROWD_MODELS, ROBOT_MODELS
from navexp.run_config import Config, max_steps
from navexp.sim.batch import batch_kernel
from navexp.sim.chunk import sample_chunk
from navexp.sim.scenario import scenario_of


def stage_times(cfg: Config, label: str, repeats: int = 9) -> dict:
    """The ``stages`` record of one run config: microseconds per robot step of each stage,
    of the bookkeeping, and of the whole step.

    The full kernel and the variants run in turn, ``repeats`` rounds, and each kernel's
    best round counts: a machine that slows down for a while slows every kernel's
    rounds of that while, not one kernel's all."""
    scenario = scenario_of(cfg)
    bk = batch_kernel(cfg, scenario)
    episodes = cfg.sim.episodes
    chunk = sample_chunk(cfg, scenario, np.arange(episodes))
    numba.set_num_threads(1)
    steps = max_steps(cfg)
    modules = (
        CONTROLLERS[cfg.controller.name].kernel,
        CROWD_MODELS[scenario.motion].kernel,
        ROBOT_MODELS[cfg.robot.model].kernel,
    )
    kernels = {None: bk}
    kernels.update(
        {stage: bk._replace(kernel=episode_kernel(*modules, twice=stage)) for stage in STAGES}
    )
    rows, best = {}, dict.fromkeys(kernels, np.inf)
    for _ in range(repeats):
        for stage, kernel in kernels.items():
            seconds, outcome, metrics = timed_run(kernel, chunk, steps)
            rows.setdefault(stage, (outcome, metrics))
            best[stage] = min(best[stage], seconds)
    outcome, metrics = rows[None]
    robot_steps = float(metrics[:, R.M_STEPS].sum())
    per_step = 1e6 / robot_steps
    full = best[None]
    record = {
        "controller": cfg.controller.name,
        "scenario": label,
        "robot_steps": robot_steps,
        "step_us": full * per_step,
    }
    spent = 0.0
    for stage in STAGES:
        out2, met2 = rows[stage]
        same = np.array_equal(out2, outcome) and np.array_equal(met2, metrics, equal_nan=True)
        if not same:
            record[f"{stage}_us"] = "not_idempotent"
            continue
        cost = max(best[stage] - full, 0.0)
        record[f"{stage}_us"] = cost * per_step
        spent += cost
    record["bookkeeping_us"] = max(full - spent, 0.0) * per_step
    return record


def stage_records(controllers, episodes: int = 128, max_time: float = 30.0) -> list[dict]:
    """The ``stages`` records: each controller on the crowd (50 obstacles, 360 beams) and in
    circle crossing among 5 ORCA humans (the benchmark's throughput and crowd cells)."""
    records = []
    for controller in controllers:
        crowd = bench_config(controller, 50, 360, episodes, max_time)
        records.append(stage_times(crowd, "crowd, 50 obstacles, 360 beams"))
        crossing = crossing_config("orca", 5)
        crossing = dataclasses.replace(
            crossing,
            robot=crowd.robot,
            controller=crowd.controller,
            sim=dataclasses.replace(crowd.sim, max_time=25.0, episodes=256, chunk_size=256),
        )
        records.append(stage_times(crossing, "circle_crossing, 5 ORCA humans"))
    return records
