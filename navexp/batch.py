"""Run all episodes of one sweep point: seeds, chunking, the numba kernel, the result frame.

``run_batch(cfg)`` is the library's entry point; it validates the config,
samples each episode's scenario from a seed derived only from ``sim.seed``, the
episode index and the scenario parameters (common random numbers across
controllers), runs the episodes in chunks of ``sim.chunk_size`` in parallel and
returns one row per episode.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass

import numba
import numpy as np
import pandas as pd

from navexp.config import Config, validate
from navexp.kernels import params as P
from navexp.kernels.episode import episode_kernel
from navexp.kernels.sensing import beam_offsets
from navexp.outcome import Outcome
from navexp.scenarios import EpisodeSample, build_scenario
from navexp.scenarios.walls import wall_discs

METRICS = (
    ("time_to_goal", P.M_TIME_TO_GOAL),
    ("path_length", P.M_PATH_LENGTH),
    ("path_efficiency", P.M_PATH_EFFICIENCY),
    ("min_clearance", P.M_MIN_CLEARANCE),
    ("unsafe_time", P.M_UNSAFE_TIME),
    ("mean_abs_turn_rate", P.M_MEAN_ABS_TURN_RATE),
)


@dataclass
class BatchResult:
    """Rows of a batch and the optional traces of its first episodes.

    Attributes
    ----------
    episodes : pandas.DataFrame
        One row per episode (ALGORITHM.md section 6 metrics).
    robot_trace : pandas.DataFrame
        ``episode, step, t, x, y, theta, u, clearance`` of traced episodes.
    obstacle_trace : pandas.DataFrame
        ``episode, step, t, obstacle, x, y, radius`` of traced episodes.
    """

    episodes: pd.DataFrame
    robot_trace: pd.DataFrame
    obstacle_trace: pd.DataFrame


def max_steps(cfg: Config) -> int:
    """Control periods before a timeout: ``round(max_time / dt)``."""
    return int(round(cfg.sim.max_time / cfg.sim.dt))


def effective_gain(cfg: Config) -> float:
    """The integrated controller's gain k, 1/s (``1 / dt`` when unset)."""
    gain = getattr(cfg.controller, "gain", None)
    return 1.0 / cfg.sim.dt if gain is None else float(gain)


def pack_params(cfg: Config, scenario) -> np.ndarray:
    """The kernel's parameter vector (slots in :mod:`navexp.kernels.params`)."""
    c = cfg.controller
    v = np.zeros(P.N_PARAMS)
    v[P.P_SPEED] = cfg.robot.speed
    v[P.P_MAX_TURN_RATE] = cfg.robot.max_turn_rate
    v[P.P_RADIUS] = cfg.robot.radius
    v[P.P_DT] = cfg.sim.dt
    v[P.P_MAX_STEPS] = max_steps(cfg)
    v[P.P_STOP_ON_COLLISION] = float(cfg.sim.stop_on_collision)
    v[P.P_RANGE] = cfg.sensor.range
    v[P.P_FOV] = cfg.sensor.fov
    v[P.P_NOISE_STD] = cfg.sensor.noise_std
    v[P.P_DROPOUT] = cfg.sensor.dropout
    v[P.P_D_SAFE] = c.d_safe
    if c.name == "integrated":
        v[P.P_LOOK_AHEAD] = c.look_ahead
        v[P.P_GAIN] = effective_gain(cfg)
        v[P.P_FALLBACK] = P.FALLBACK_TURN if c.fallback == "turn" else P.FALLBACK_LONGEST_RANGE
        v[P.P_ORBIT_ESCAPE] = float(c.orbit_escape)
    else:
        v[P.P_HORIZON] = c.horizon
        v[P.P_CANDIDATES] = c.candidates
        v[P.P_VO_SHAPE] = P.SHAPE_MEMBERS if c.shape == "members" else P.SHAPE_ENCLOSING
        v[P.P_VELOCITY_NOISE_STD] = c.velocity_noise_std
        v[P.P_WALL_DISC_RADIUS] = c.wall_disc_radius
    v[P.P_TARGET_RADIUS] = cfg.scenario.target_radius
    v[P.P_X_MIN], v[P.P_X_MAX], v[P.P_Y_MIN], v[P.P_Y_MAX] = scenario.bounds
    v[P.P_FRAME_DT] = scenario.frame_dt
    return v


def scenario_key(cfg: Config) -> int:
    """A stable 63-bit number from the scenario parameters (part of every episode seed)."""
    text = json.dumps(asdict(cfg.scenario), sort_keys=True)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little") >> 1


def episode_seeds(cfg: Config, episodes: np.ndarray) -> list[np.random.SeedSequence]:
    """One ``SeedSequence`` per episode from ``(sim.seed, scenario, episode)`` only."""
    key = scenario_key(cfg)
    return [np.random.SeedSequence([cfg.sim.seed, key], spawn_key=(int(i),)) for i in episodes]


def kernel_seed(seq: np.random.SeedSequence) -> int:
    """The episode's 63-bit seed for in-kernel noise (also the ``seed`` column)."""
    return int(seq.generate_state(1, np.uint64)[0] >> np.uint64(1))


def _stack(samples: list[EpisodeSample], cfg: Config) -> dict[str, np.ndarray]:
    """Pad the episodes' variable-size arrays into (E, max, ...) blocks for the kernel."""
    n = len(samples)
    spacing = getattr(cfg.controller, "wall_disc_radius", 0.25)
    wdiscs = [wall_discs(s.walls, spacing) for s in samples]
    size_a = max([len(s.anchors) for s in samples] + [1])
    size_d = max([len(s.discs) for s in samples] + [1])
    size_w = max([len(s.walls) for s in samples] + [1])
    size_wd = max([len(w) for w in wdiscs] + [1])
    out = {
        "poses": np.stack([s.pose for s in samples]),
        "counts": np.zeros((n, P.N_COUNTS), dtype=np.int64),
        "anchors": np.zeros((n, size_a, P.N_ANCHOR)),
        "discs": np.zeros((n, size_d, P.N_DISC)),
        "disc_group": np.zeros((n, size_d), dtype=np.int64),
        "walls": np.zeros((n, size_w, 4)),
        "wall_discs": np.zeros((n, size_wd, 2)),
        "t0": np.array([s.t0 for s in samples], dtype=np.float64),
    }
    for e, (s, wd) in enumerate(zip(samples, wdiscs, strict=True)):
        out["counts"][e] = (len(s.anchors), len(s.discs), len(s.walls), len(wd))
        out["anchors"][e, : len(s.anchors)] = s.anchors
        out["discs"][e, : len(s.discs)] = s.discs
        out["disc_group"][e, : len(s.discs)] = s.disc_group
        out["walls"][e, : len(s.walls)] = s.walls
        out["wall_discs"][e, : len(wd)] = wd
    return out


def sample_chunk(cfg: Config, scenario, idx: np.ndarray) -> tuple[np.ndarray, dict]:
    """Seeds (int64) and padded kernel arrays of the episodes ``idx``."""
    seqs = episode_seeds(cfg, idx)
    samples = [scenario.sample(np.random.default_rng(s)) for s in seqs]
    return np.array([kernel_seed(s) for s in seqs], dtype=np.int64), _stack(samples, cfg)


def run_chunk(kernel, params, offsets, scenario, seeds, arrays, outcome, metrics, trace_r, trace_o):
    """Call the episode kernel on one chunk; outputs go into ``outcome`` and ``metrics``.

    Episodes are handed to threads one at a time (``parallel_chunksize(1)``), as
    their lengths differ widely.
    """
    with numba.parallel_chunksize(1):
        kernel(
            params, offsets, seeds.astype(np.uint64), arrays["poses"], arrays["counts"],
            arrays["anchors"], arrays["discs"], arrays["disc_group"], arrays["walls"],
            arrays["wall_discs"], scenario.track_x, scenario.track_y, arrays["t0"],
            outcome, metrics, trace_r, trace_o,
        )  # fmt: skip


def simulate_batch(cfg: Config, progress=None) -> BatchResult:
    """Run every episode of ``cfg``; see :func:`run_batch`.

    Parameters
    ----------
    cfg : Config
    progress : callable, optional
        Called with the number of episodes finished after each chunk.

    Returns
    -------
    BatchResult
    """
    validate(cfg)
    if cfg.sim.threads > 0:
        numba.set_num_threads(min(cfg.sim.threads, numba.config.NUMBA_NUM_THREADS))
    scenario = build_scenario(cfg.scenario, horizon=cfg.sim.max_time)
    kernel = episode_kernel(cfg.controller.name, scenario.motion)
    params = pack_params(cfg, scenario)
    offsets = beam_offsets(cfg.sensor.beams, cfg.sensor.fov)
    steps = max_steps(cfg)
    n_total = cfg.sim.episodes
    n_traced = min(cfg.sim.trace_episodes, n_total, cfg.sim.chunk_size)
    outcomes = np.empty(n_total, dtype=np.int64)
    metrics = np.empty((n_total, P.N_METRICS))
    seeds = np.empty(n_total, dtype=np.int64)
    robot_trace = obstacle_trace = pd.DataFrame()
    for start in range(0, n_total, cfg.sim.chunk_size):
        idx = np.arange(start, min(start + cfg.sim.chunk_size, n_total))
        seeds[idx], arrays = sample_chunk(cfg, scenario, idx)
        traced = n_traced if start == 0 else 0
        trace_r = np.full((traced, steps + 1, P.N_TRACE), np.nan)
        trace_o = np.full((traced, steps + 1, arrays["discs"].shape[1], 2), np.nan)
        run_chunk(kernel, params, offsets, scenario, seeds[idx], arrays, outcomes[idx[0] : idx[-1] + 1],
                  metrics[idx[0] : idx[-1] + 1], trace_r, trace_o)  # fmt: skip
        if traced:
            robot_trace, obstacle_trace = _trace_frames(trace_r, trace_o, arrays, cfg.sim.dt)
        if progress is not None:
            progress(len(idx))
    return BatchResult(episode_frame(cfg, outcomes, metrics, seeds), robot_trace, obstacle_trace)


def run_batch(cfg: Config, progress=None) -> pd.DataFrame:
    """Run every episode of one sweep point and return one row per episode.

    Parameters
    ----------
    cfg : Config
        The run (validated here; a bad value raises :class:`navexp.config.ConfigError`).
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
    return simulate_batch(cfg, progress).episodes


def episode_frame(cfg: Config, outcomes, metrics, seeds) -> pd.DataFrame:
    """Assemble the per-episode rows (identity, parameters, metrics)."""
    from navexp.results import parameter_values

    n = len(outcomes)
    names = np.array([o.value for o in Outcome])
    data: dict[str, object] = {
        "study": cfg.study,
        "controller": cfg.controller.name,
        "scenario": cfg.scenario.name,
        "episode": np.arange(n, dtype=np.int64),
        "seed": seeds,
    }
    for key, value in parameter_values(cfg).items():
        data[key] = value
    data["outcome"] = names[outcomes]
    data["success"] = outcomes == P.OUTCOME_SUCCESS
    data["collision"] = outcomes == P.OUTCOME_COLLISION
    data["timeout"] = outcomes == P.OUTCOME_TIMEOUT
    for name, col in METRICS:
        data[name] = metrics[:, col]
    data["steps"] = metrics[:, P.M_STEPS].astype(np.int64)
    return pd.DataFrame(data, index=pd.RangeIndex(n))


def _trace_frames(trace_r, trace_o, arrays, dt):
    """Long-format trace frames of the traced episodes (rows up to each episode's end)."""
    robot_rows = []
    obstacle_rows = []
    for e in range(trace_r.shape[0]):
        valid = ~np.isnan(trace_r[e, :, P.T_X])
        steps = np.flatnonzero(valid)
        robot_rows.append(
            pd.DataFrame(
                {
                    "episode": e,
                    "step": steps,
                    "t": steps * dt,
                    "x": trace_r[e, steps, P.T_X],
                    "y": trace_r[e, steps, P.T_Y],
                    "theta": trace_r[e, steps, P.T_THETA],
                    "u": trace_r[e, steps, P.T_U],
                    "clearance": trace_r[e, steps, P.T_CLEARANCE],
                    "target_x": arrays["poses"][e, P.S_TARGET_X],
                    "target_y": arrays["poses"][e, P.S_TARGET_Y],
                }
            )
        )
        n_discs = arrays["counts"][e, P.C_DISCS]
        xy = trace_o[e][steps][:, :n_discs]
        s_idx, o_idx = np.meshgrid(steps, np.arange(n_discs), indexing="ij")
        obstacle_rows.append(
            pd.DataFrame(
                {
                    "episode": e,
                    "step": s_idx.ravel(),
                    "t": s_idx.ravel() * dt,
                    "obstacle": o_idx.ravel(),
                    "x": xy[:, :, 0].ravel(),
                    "y": xy[:, :, 1].ravel(),
                    "radius": np.broadcast_to(
                        arrays["discs"][e, :n_discs, P.D_RADIUS], s_idx.shape
                    ).ravel(),
                }
            )
        )
    return pd.concat(robot_rows, ignore_index=True), pd.concat(obstacle_rows, ignore_index=True)
