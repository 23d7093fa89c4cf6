"""Crowd-model throughput behind ``pipelines/benchmark.py``'s ``crowd`` records (numbers,
never asserted): navexp's ORCA and social force crowds alone against the reference
libraries (pyrvo's RVO2, PySocialForce) on the same circle-crossing scenes, and the
robot-steps per second of each controller among 5 ORCA humans, and of a controller that
costs next to nothing (the floor a step's other stages set), all on one thread.

The reference libraries are test dependencies (``pip install -e ".[dev]"``); without
them the reference rates are None.
"""

from __future__ import annotations

import logging
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numba
import numpy as np

from navexp import registry
from navexp.bench import toward_target
from navexp.bench.benchmark import timed_run
from navexp.config.groups import SimConfig
from navexp.config.scenarios import CrossingScenarioConfig
from navexp.kernels import records as R
from navexp.kernels.episode import episode_kernel
from navexp.run_config import Config, max_steps, robot_for
from navexp.sim.batch import BatchKernel, batch_kernel
from navexp.sim.chunk import sample_chunk
from navexp.sim.crowd_alone import crowd_positions
from navexp.sim.scenario import scenario_of

try:  # test dependencies: the references are optional here
    import pyrvo
except ImportError:  # pragma: no cover
    pyrvo = None
try:  # it sets the root logger to DEBUG and then imports pyplot: pyplot comes first
    import matplotlib.pyplot  # noqa: F401
    import pysocialforce
except ImportError:  # pragma: no cover
    pysocialforce = None
logging.getLogger("root").setLevel(logging.WARNING)  # PySocialForce sets it to DEBUG

STEPS = 250  # 25 s of CrowdNav's crossing at dt = 0.1 s


def crossing_config(model: str, agents: int) -> Config:
    """CrowdNav's circle crossing with ``agents`` humans; the circle grows with the crowd
    (radius ``max(4, agents / 4)`` m) so that the starts fit."""
    scenario = CrossingScenarioConfig(
        crowd_model=model, humans=agents, circle_radius=max(4.0, agents / 4.0)
    )
    return Config(scenario=scenario, sim=SimConfig(max_time=STEPS * 0.1, progress=False))


def navexp_rate(model: str, agents: int, episodes: int, repeats: int = 3) -> float:
    """Agent-steps per second of navexp's crowd alone (best of ``repeats``, 1 thread)."""
    cfg = crossing_config(model, agents)
    scenario = scenario_of(cfg)
    samples = [scenario.sample(np.random.default_rng(i)) for i in range(episodes)]
    crowd_positions(cfg, samples[:1], 2, scenario=scenario, record=False)  # compile or load
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        crowd_positions(cfg, samples, STEPS, scenario=scenario, record=False)
        best = min(best, time.perf_counter() - t0)
    return agents * STEPS * episodes / best


def _preferred(pos, goals, speed, dt):
    d = goals - pos
    dist = np.hypot(*d.T)[:, None]
    return np.where(dist < speed * dt, d / dt, speed * d / np.maximum(dist, 1e-12))


def pyrvo_rate(agents: int, episodes: int) -> float | None:
    """Agent-steps per second of pyrvo's ``do_step`` on the same scenes (only the calls of
    ``do_step`` are timed; preferred velocities are set between them)."""
    if pyrvo is None:
        return None
    cfg = crossing_config("orca", agents)
    scenario = scenario_of(cfg)
    c, dt, spent = cfg.scenario, cfg.sim.dt, 0.0
    for e in range(episodes):
        a = scenario.sample(np.random.default_rng(e)).agents
        sim = pyrvo.RVOSimulator(
            dt,
            c.orca_neighbor_dist,
            c.orca_max_neighbors,
            c.orca_time_horizon,
            c.orca_time_horizon,
            c.human_radius,
            c.human_speed,
        )
        for row in a:
            sim.add_agent((row[R.G_X], row[R.G_Y]))
        goals = a[:, [R.G_GOAL_X, R.G_GOAL_Y]]
        for _ in range(STEPS):
            pos = np.array([sim.get_agent_position(i).to_tuple() for i in range(agents)])
            for i, v in enumerate(_preferred(pos, goals, c.human_speed, dt)):
                sim.set_agent_pref_velocity(i, (float(v[0]), float(v[1])))
            t0 = time.perf_counter()
            sim.do_step()
            spent += time.perf_counter() - t0
    return agents * STEPS * episodes / spent


def pysocialforce_rate(agents: int, steps: int) -> float | None:
    """Agent-steps per second of PySocialForce's ``step`` (default forces, no groups) on the
    first scene, its agents moving at their preferred speed towards their goals."""
    if pysocialforce is None:
        return None
    cfg = crossing_config("social_force", agents)
    a = scenario_of(cfg).sample(np.random.default_rng(0)).agents
    goals = a[:, [R.G_GOAL_X, R.G_GOAL_Y]]
    start = a[:, [R.G_X, R.G_Y]]
    velocity = _preferred(start, goals, cfg.scenario.human_speed, 1e9)
    state = np.column_stack([start, velocity, goals])
    with tempfile.TemporaryDirectory() as tmp:
        toml = Path(tmp) / "psf.toml"
        toml.write_text(f"step_width = {cfg.sim.dt}\n[scene]\nenable_group = false\n")
        sim = pysocialforce.Simulator(state, config_file=str(toml))
        sim.step(1)  # numba compilation of its helpers
        t0 = time.perf_counter()
        sim.step(steps)
        spent = time.perf_counter() - t0
    return agents * steps / spent


def robot_rate(controller: str, humans: int = 5, episodes: int = 256, repeats: int = 3) -> float:
    """Robot-steps per second of the episode kernel in circle crossing with ``humans`` ORCA
    humans (1 thread; episodes run on through collisions, to the 25 s limit)."""
    cfg = crossing_run(controller, humans, episodes)
    scenario = scenario_of(cfg)
    return _steps_per_s(batch_kernel(cfg, scenario), cfg, scenario, repeats)


def floor_rate(humans: int = 5, episodes: int = 256, repeats: int = 3) -> float:
    """:func:`robot_rate` of a controller that costs next to nothing
    (:func:`floor_kernel`): what the rest of a step allows any controller in that scene."""
    cfg = crossing_run("vo", humans, episodes)
    scenario = scenario_of(cfg)
    return _steps_per_s(floor_kernel(cfg, scenario), cfg, scenario, repeats)


def floor_kernel(cfg: Config, scenario) -> BatchKernel:
    """``cfg``'s batch kernel with its controller replaced by
    :mod:`navexp.bench.toward_target` (its ``d_safe`` kept): the same crowd, robot model
    and inputs."""
    bk = batch_kernel(cfg, scenario)
    kernel = episode_kernel(
        toward_target,
        registry.CROWD_MODELS[scenario.motion].kernel,
        registry.ROBOT_MODELS[cfg.robot.model].kernel,
    )
    return bk._replace(kernel=kernel, params=toward_target.params(cfg))


def crossing_run(controller: str, humans: int, episodes: int) -> Config:
    """The circle crossing of :func:`robot_rate` for ``controller``: ``episodes`` in one
    chunk, each to the 25 s limit, through collisions."""
    ctrl = registry.controller(controller).config()  # an unknown name is refused
    return replace(
        crossing_config("orca", humans),
        robot=robot_for(controller),
        controller=ctrl,
        sim=SimConfig(
            max_time=25.0,
            stop_on_collision=False,
            chunk_size=episodes,
            episodes=episodes,
            progress=False,
        ),
    )


def _steps_per_s(bk: BatchKernel, cfg: Config, scenario, repeats: int) -> float:
    """Robot-steps per second of ``bk`` on one chunk of ``cfg``'s episodes, the best of
    ``repeats`` calls on 1 thread (the first also compiles or loads the kernel)."""
    chunk = sample_chunk(cfg, scenario, np.arange(cfg.sim.episodes))
    numba.set_num_threads(1)
    runs = [timed_run(bk, chunk, max_steps(cfg)) for _ in range(repeats)]
    return float(runs[0][2][:, R.M_STEPS].sum()) / min(seconds for seconds, _, _ in runs)


def crowd_records(agent_counts: list[int], progress=print) -> list[dict]:
    """The ``crowd`` records: per (model, agents) navexp's and the reference's agent-steps
    per second; per controller its robot-steps per second among 5 ORCA humans, and the
    floor's (:func:`floor_rate`, key ``floor``)."""
    numba.set_num_threads(1)
    records = []
    for model, reference in (("orca", "pyrvo"), ("social_force", "pysocialforce")):
        for n in agent_counts:
            episodes = max(1, 400 // n)
            ours = navexp_rate(model, n, episodes)
            if model == "orca":
                ref = pyrvo_rate(n, max(1, episodes // 4))
            else:
                ref = pysocialforce_rate(n, max(20, 2000 // n))
            records.append(
                {
                    "model": model,
                    "agents": n,
                    "reference": reference,
                    "navexp_agent_steps_per_s": ours,
                    "reference_agent_steps_per_s": ref,
                }
            )
            progress(records[-1])
    for controller in registry.CONTROLLERS:
        records.append(
            {
                "controller": controller,
                "scenario": "circle_crossing",
                "humans": 5,
                "crowd_model": "orca",
                "robot_steps_per_s": robot_rate(controller),
            }
        )
        progress(records[-1])
    records.append(
        {
            "floor": "toward_target",
            "scenario": "circle_crossing",
            "humans": 5,
            "crowd_model": "orca",
            "robot_steps_per_s": floor_rate(),
        }
    )
    progress(records[-1])
    return records
