"""Run all episodes of one sweep point: seeds, chunking, the numba kernel, the result frame.

``run_batch(cfg)`` is the library's entry point; it validates the config,
samples each episode's scenario from a seed derived only from ``sim.seed``, the
episode index and the scenario parameters (common random numbers across
controllers), runs the episodes in chunks of ``sim.chunk_size`` in parallel and
returns one row per episode.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import Any, NamedTuple

import numba
import numpy as np
import pandas as pd

from navexp.config.groups import COLLISION_RULES
from navexp.config.rules import field_types
from navexp.config.scenarios import ORCA_GOAL_APPROACHES, ROBOT_VELOCITY_RULES
from navexp.kernels import records as R
from navexp.kernels.episode import episode_kernel
from navexp.kernels.jit import check_kernel_cache
from navexp.kernels.sensing import beam_offsets
from navexp.metrics import BY_NAME, KERNEL_METRICS
from navexp.registry import CONTROLLERS, CROWD_MODELS, ROBOT_MODELS
from navexp.run_config import (
    EXECUTION_FIELDS,
    GROUP_CLASSES,
    Config,
    flatten,
    max_steps,
    validate,
)
from navexp.scenarios import Scenario
from navexp.sim.chunk import Chunk, sample_chunk
from navexp.sim.interrupt import abort_flag, call_abortable
from navexp.sim.memory_plan import check_memory
from navexp.sim.outcome import Outcome
from navexp.sim.scenario import scenario_of
from navexp.sim.traces import trace_frames


@dataclass
class BatchResult:
    """Rows of a batch and the optional traces of its first episodes.

    Attributes
    ----------
    episodes : pandas.DataFrame
        One row per episode (outcome and metrics, README "Results").
    robot_trace : pandas.DataFrame
        ``episode, step, t, x, y, theta, u, clearance`` of traced episodes.
    obstacle_trace : pandas.DataFrame
        ``episode, step, t, obstacle, x, y, vx, vy, radius`` of traced episodes.
    """

    episodes: pd.DataFrame
    robot_trace: pd.DataFrame
    obstacle_trace: pd.DataFrame


def kernel_setup(cfg: Config, scenario: Scenario) -> np.ndarray:
    """The fixed records of a batch (robot, sensor, sim, world): a one-element SETUP array."""
    r, sen = cfg.robot, cfg.sensor
    x_min, x_max, y_min, y_max = scenario.bounds
    return R.record(
        R.SETUP,
        robot=R.record(R.ROBOT, speed=r.speed, max_turn_rate=r.max_turn_rate, radius=r.radius),
        sensor=R.record(
            R.SENSOR, range=sen.range, fov=sen.fov, noise_std=sen.noise_std, dropout=sen.dropout
        ),
        sim=R.record(
            R.SIM,
            dt=cfg.sim.dt,
            max_steps=max_steps(cfg),
            stop_on_collision=cfg.sim.stop_on_collision,
            collision_rule=COLLISION_RULES.index(cfg.sim.collision_rule),
        ),
        world=R.record(
            R.WORLD,
            target_radius=cfg.scenario.target_radius,
            x_min=x_min,
            x_max=x_max,
            y_min=y_min,
            y_max=y_max,
            frame_dt=scenario.frame_dt,
        ),
        crowd=crowd_record(cfg.scenario, scenario),
    )


def crowd_record(keys, scenario: Scenario) -> np.ndarray:
    """The crowd-model record of a scenario config (every ``CrowdModelKeys`` field) and its
    sampler's goal rule."""
    values = {name: getattr(keys, name) for name in R.CROWD.names if name != "goal_mode"}
    values["orca_goal_approach"] = ORCA_GOAL_APPROACHES.index(keys.orca_goal_approach)
    values["robot_velocity_rule"] = ROBOT_VELOCITY_RULES.index(keys.robot_velocity_rule)
    return R.record(R.CROWD, goal_mode=scenario.goal_mode, **values)


class BatchKernel(NamedTuple):
    """The compiled episode kernel of a run and its fixed inputs."""

    kernel: Any
    setup: np.ndarray  # one-element SETUP record array
    params: np.ndarray  # one-element array of the controller's PARAMS record
    offsets: np.ndarray  # (K,) beam directions relative to the heading, rad


def batch_kernel(cfg: Config, scenario: Scenario) -> BatchKernel:
    """The compiled episode kernel of a run (per controller and crowd model) and its inputs."""
    kernel = episode_kernel(
        CONTROLLERS[cfg.controller.name].kernel,
        CROWD_MODELS[scenario.motion].kernel,
        ROBOT_MODELS[cfg.robot.model].kernel,
    )
    offsets = beam_offsets(cfg.sensor.beams, cfg.sensor.fov)
    return BatchKernel(
        kernel,
        kernel_setup(cfg, scenario),
        CONTROLLERS[cfg.controller.name].kernel.params(cfg),
        offsets,
    )


def run_chunk(
    bk: BatchKernel, chunk: Chunk, outcome, metrics, trace_robot, trace_obstacles, meanwhile=None
):
    """Call the episode kernel on one chunk; outputs go into the given arrays.

    Ctrl-C stops it within a period (:func:`navexp.sim.interrupt.call_abortable`).
    ``meanwhile()``, if given, runs in this thread while the kernel runs; its result is
    returned.
    """
    abort = abort_flag()
    return call_abortable(
        bk.kernel,
        bk.setup,
        bk.params,
        bk.offsets,
        *chunk.crowd,
        chunk.poses,
        chunk.seeds.astype(np.uint64),
        outcome,
        metrics,
        trace_robot,
        trace_obstacles,
        abort,
        abort=abort,
        meanwhile=meanwhile,
    )


def run_batch_with_traces(
    cfg: Config, progress=None, first: int = 0, clock: dict | None = None
) -> BatchResult:
    """Run the episodes ``first, ..., sim.episodes - 1`` of ``cfg``: their rows (as
    :func:`run_batch`) and, from episode 0, the traces of the first ``sim.trace_episodes``.

    Parameters
    ----------
    cfg : Config
    progress : callable, optional
        Called with the number of episodes finished after each chunk.
    first : int
        The first episode to run: a row never depends on which others ran with it.
    clock : dict, optional
        Seconds spent are added to its ``sample_s`` (scenario sampling), ``kernel_s``
        (the episode kernel's calls) and ``rows_s`` (the result frame) (the
        benchmark's). Each chunk but the first is sampled while the kernel runs on the
        one before, so ``sample_s`` overlaps ``kernel_s`` by all but the first
        chunk's sampling.

    Returns
    -------
    BatchResult
    """
    validate(cfg)
    check_kernel_cache()
    if cfg.sim.threads > 0:
        numba.set_num_threads(min(cfg.sim.threads, numba.config.NUMBA_NUM_THREADS))
    scenario = scenario_of(cfg)
    check_memory(cfg, scenario)
    bk = batch_kernel(cfg, scenario)
    steps = max_steps(cfg)
    episodes = np.arange(first, cfg.sim.episodes, dtype=np.int64)
    n_traced = (
        min(cfg.sim.trace_episodes, cfg.sim.episodes, cfg.sim.chunk_size) if first == 0 else 0
    )
    outcomes = np.empty(len(episodes), dtype=np.int64)
    metrics = np.empty((len(episodes), R.N_METRICS))
    seeds = np.empty(len(episodes), dtype=np.int64)
    redraws = np.empty(len(episodes), dtype=np.int64)
    robot_trace = obstacle_trace = pd.DataFrame()
    clock = {} if clock is None else clock
    clock.update({k: clock.get(k, 0.0) for k in ("sample_s", "kernel_s", "rows_s")})
    chunks = [
        (a, min(a + cfg.sim.chunk_size, len(episodes)))
        for a in range(0, len(episodes), cfg.sim.chunk_size)
    ]

    def sample(start: int, stop: int) -> Chunk:
        began = time.perf_counter()
        sampled = sample_chunk(cfg, scenario, episodes[start:stop])
        clock["sample_s"] += time.perf_counter() - began
        return sampled

    chunk = sample(*chunks[0]) if chunks else None
    for i, (start, stop) in enumerate(chunks):
        seeds[start:stop] = chunk.seeds
        redraws[start:stop] = chunk.redraws
        traced = n_traced if start == 0 else 0
        trace_r = np.full((traced, steps + 1, R.N_TRACE), np.nan)
        trace_o = np.full((traced, steps + 1, chunk.crowd.discs.shape[1], 4), np.nan)
        following = functools.partial(sample, *chunks[i + 1]) if i + 1 < len(chunks) else None
        began = time.perf_counter()  # the next chunk is sampled while the kernel runs
        sampled = run_chunk(
            bk, chunk, outcomes[start:stop], metrics[start:stop], trace_r, trace_o, following
        )
        clock["kernel_s"] += time.perf_counter() - began
        if traced:
            robot_trace, obstacle_trace = trace_frames(trace_r, trace_o, chunk, cfg.sim.dt)
        if progress is not None:
            progress(stop - start)
        chunk = sampled
    began = time.perf_counter()
    rows = episode_frame(cfg, outcomes, metrics, seeds, episodes, redraws)
    clock["rows_s"] += time.perf_counter() - began
    return BatchResult(rows, robot_trace, obstacle_trace)


def run_batch(cfg: Config, progress=None) -> pd.DataFrame:
    """Run every episode of one sweep point and return one row per episode.

    Parameters
    ----------
    cfg : Config
        The run (validated here; a bad value raises :class:`navexp.errors.ConfigError`).
    progress : callable, optional
        Called with the number of episodes finished after each chunk.

    Returns
    -------
    pandas.DataFrame
        Columns: ``study, controller, scenario, episode, seed``, every parameter as
        a dotted column (``scenario.density``, ...), and the metrics ``outcome,
        success, collision, timeout, time_to_goal, path_length, path_efficiency,
        min_clearance, unsafe_time, mean_abs_turn_rate, steps``.
    """
    return run_batch_with_traces(cfg, progress).episodes


def parameter_types() -> dict[str, type]:
    """Dotted parameter column -> Python type, over every registered group dataclass, in
    registry order; ``name`` and execution fields excluded."""
    cols: dict[str, type] = {}
    for group, classes in GROUP_CLASSES.items():
        for cls in classes:
            for name, kind in field_types(cls).items():
                key = f"{group}.{name}"
                if name != "name" and key not in EXECUTION_FIELDS:
                    cols.setdefault(key, kind)
    return cols


def parameter_values(cfg: Config) -> dict[str, object]:
    """The parameter columns' values for one run (None where a field does not apply).

    A value with a default in effect is recorded as the value in effect (each group's
    ``in_effect``: ``controller.gain`` as ``1 / sim.dt`` when unset).
    """
    flat = flatten(cfg)
    values = {key: flat.get(key) for key in parameter_types()}
    for group in GROUP_CLASSES:
        for key, value in getattr(cfg, group).in_effect(cfg).items():
            values[f"{group}.{key}"] = value
    return values


def episode_frame(cfg: Config, outcomes, metrics, seeds, episodes, redraws) -> pd.DataFrame:
    """Assemble the per-episode rows (identity, parameters, metrics)."""
    n = len(outcomes)
    names = np.array([o.value for o in Outcome])
    data: dict[str, object] = {
        "study": cfg.study,
        "controller": cfg.controller.name,
        "scenario": cfg.scenario.name,
        "episode": episodes,
        "seed": seeds,
    }
    for key, value in parameter_values(cfg).items():
        data[key] = value
    data["outcome"] = names[outcomes]
    for code, outcome in enumerate(Outcome):  # success, collision, timeout
        data[outcome.value] = outcomes == code
    for col, name in enumerate(KERNEL_METRICS):  # NaN where a metric does not apply
        values = metrics[:, col]
        data[name] = values.astype(np.int64) if BY_NAME[name].arrow == "int64" else values
    data["scene_redraws"] = redraws
    return pd.DataFrame(data, index=pd.RangeIndex(n))
