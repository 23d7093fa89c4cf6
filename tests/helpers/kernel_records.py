"""Hand-built kernel records for unit tests of single kernels (every field named)."""

import math

import numpy as np

from navexp.config.scenarios import ScenarioConfig
from navexp.kernels import records as R
from navexp.kernels.controllers import integrated, velocity_obstacle
from navexp.kernels.records import ROBOT, SENSOR, SETUP, SIM, WORLD, Obstacles, record
from navexp.sim.batch import batch_kernel, crowd_record, run_chunk
from navexp.sim.chunk import Chunk, stack_samples
from navexp.sim.scenario import build_scenario, scenario_of


def setup(speed=1.0, u_max=1.0, fov=2 * math.pi, max_range=5.0, dt=0.1, target_radius=0.5):
    """A SETUP record (element) with the test defaults."""
    return record(
        SETUP,
        robot=record(ROBOT, speed=speed, max_turn_rate=u_max, radius=0.25),
        sensor=record(SENSOR, range=max_range, fov=fov, noise_std=0.0, dropout=0.0),
        sim=record(SIM, dt=dt, max_steps=100, stop_on_collision=True, collision_rule=0),
        world=record(
            WORLD,
            target_radius=target_radius,
            x_min=0.0,
            x_max=20.0,
            y_min=-8.0,
            y_max=8.0,
            frame_dt=0.4,
        ),
        crowd=crowd_record(ScenarioConfig(), build_scenario(ScenarioConfig(), 100.0, 0.25)),
    )[0]


def integrated_params(
    d_safe=0.5,
    look_ahead=3.0,
    gain=10.0,
    fallback="longest_range",
    orbit_escape=False,
    heading_rule="nearest",
):
    """An integrated-controller PARAMS record (element)."""
    return record(
        integrated.PARAMS,
        d_safe=d_safe,
        look_ahead=look_ahead,
        gain=gain,
        fallback=integrated.FALLBACKS[fallback],
        orbit_escape=orbit_escape,
        heading_rule=integrated.HEADING_RULES[heading_rule],
    )[0]


def vo_params(candidates=21, horizon=5.0, d_safe=0.5, shape="enclosing"):
    """A VO PARAMS record (element)."""
    return record(
        velocity_obstacle.PARAMS,
        d_safe=d_safe,
        horizon=horizon,
        candidates=candidates,
        shape=velocity_obstacle.SHAPES[shape],
        velocity_noise_std=0.0,
        wall_disc_radius=0.25,
    )[0]


def obstacles(x, y, vx, vy, radius, group, group_vx, group_vy, wall_discs=None):
    """An Obstacles record over the given discs (no walls, optional wall discs)."""
    wd = np.zeros((0, 2)) if wall_discs is None else np.asarray(wall_discs, dtype=float)
    arrays = [np.asarray(a, dtype=float) for a in (x, y, vx, vy, radius)]
    return Obstacles(
        *arrays,
        np.asarray(group, dtype=np.int64),
        len(arrays[0]),
        np.asarray(group_vx, dtype=float),
        np.asarray(group_vy, dtype=float),
        np.zeros((0, 4)),
        0,
        wd,
        len(wd),
    )


def run_kernel(cfg, samples):
    """The numba episode kernel on given samples: outcome codes and metrics."""
    scenario = scenario_of(cfg)
    bk = batch_kernel(cfg, scenario)
    seeds = np.arange(1, len(samples) + 1, dtype=np.int64)
    poses = np.stack([s.pose for s in samples])
    chunk = Chunk(
        seeds, poses, stack_samples(samples, cfg, scenario), np.zeros(len(samples), np.int64)
    )
    outcome = np.empty(len(samples), dtype=np.int64)
    metrics = np.empty((len(samples), R.N_METRICS))
    none = np.empty((0, 1, R.N_TRACE)), np.empty((0, 1, 1, 2))
    run_chunk(bk, chunk, outcome, metrics, *none)
    return outcome, metrics
