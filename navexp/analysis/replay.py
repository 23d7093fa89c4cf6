"""One stored episode again: found in its study, re-simulated from its part's stored config,
checked against its stored row, with its per-step traces for an animation.

The re-simulation runs the same kernel on the same seed as the study did, so the
row must come out identical (every metric, bit for bit); :func:`replay` raises
:class:`ReplayMismatch` otherwise (stale code, another machine's numerics).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.compute as pc

from navexp.analysis.summaries import goes_with_the_controller
from navexp.errors import StudyError
from navexp.kernels import records as R
from navexp.run_config import EXECUTION_FIELDS, Config, flatten, max_steps
from navexp.sim.batch import batch_kernel, episode_frame, run_chunk
from navexp.sim.chunk import sample_chunk
from navexp.sim.scenario import scenario_of
from navexp.sim.traces import trace_frames
from navexp.study.store import METRIC_COLUMNS, part_config, part_key, read_part, stale_reason

REPLAY_DIR = "_replays"  # a leading "_" keeps it out of pandas.read_parquet(study_dir)
CHECKED = ("seed", *(name for name, _ in METRIC_COLUMNS))


class ReplayMismatch(RuntimeError):
    """The re-simulated row differs from the stored one (not bad input: a real problem)."""


@dataclass
class Replay:
    """A re-simulated episode.

    Attributes
    ----------
    cfg : Config
        The run, from the part's metadata.
    row : pandas.Series
        The stored row (identical to the re-simulated one).
    robot, obstacles : pandas.DataFrame
        Per-step traces (as ``run_batch_with_traces`` writes them).
    chunk : navexp.sim.chunk.Chunk
        The kernel inputs of the episode (walls, discs, groups).
    """

    cfg: Config
    row: pd.Series
    robot: pd.DataFrame
    obstacles: pd.DataFrame
    chunk: object


def _matches(row: pd.Series, key: str, value) -> bool:
    have = row.get(key)
    if isinstance(value, float | int) and not isinstance(value, bool) and have is not None:
        return math.isclose(float(have), float(value), rel_tol=1e-12, abs_tol=0.0)
    return str(have) == str(value)


def locate(
    study_dir: str | Path, episode: int, where: dict | None = None
) -> list[tuple[Config, pd.Series]]:
    """The runs of a study that hold ``episode`` and match ``where`` (column -> value;
    ``controller`` and ``scenario`` are names), one per controller.

    Raises
    ------
    StudyError
        No such study or episode, or the episode exists at several sweep points and
        ``where`` does not say which (the message names the keys that tell them apart).
    """
    folder = Path(study_dir)
    parts = sorted(folder.glob("part-*.parquet")) if folder.is_dir() else []
    if not parts:
        raise StudyError(f"{folder}: no such study (no part files)")
    found, largest, stale = [], -1, []
    for part in parts:
        meta, table = read_part(part)
        largest = max(largest, table.num_rows - 1)
        rows = table.filter(pc.equal(table["episode"], int(episode))).to_pandas()
        if rows.empty or not all(_matches(rows.iloc[0], k, v) for k, v in (where or {}).items()):
            continue
        reason = stale_reason(meta)
        if reason:  # its rows cannot be reproduced by this code and data
            stale.append(f"{part.name} is stale: {reason}")
            continue
        found.append((part_config(meta), rows.iloc[0], part))
    if not found and stale:
        raise StudyError(f"episode={episode}: {'; '.join(stale)}; rerun its sweep to recompute")
    if not found:
        what = f" with {', '.join(f'{k}={v}' for k, v in where.items())}" if where else ""
        raise StudyError(
            f"episode={episode}: not in {folder}{what} (its parts hold episodes 0-{largest})"
        )
    points, runs = {}, {}
    for cfg, row, part in found:
        same = runs.setdefault(part_key(cfg), part)
        if same != part:
            raise StudyError(
                f"{same} and {part}: both hold the same sweep point "
                f"({cfg.controller.name}); keep one of them"
            )
        points.setdefault(_point_of(cfg), []).append((cfg, row))
    if len(points) > 1:
        flats = [json.loads(k) for k in points]
        differ = sorted(k for k in flats[0] if len({json.dumps(f.get(k)) for f in flats}) > 1)
        raise StudyError(
            f"episode={episode}: exists at {len(points)} sweep points of {folder}; "
            f"name one with {', '.join(differ)}"
        )
    return sorted(next(iter(points.values())), key=lambda run: run[0].controller.name)


def _point_of(cfg: Config) -> str:
    """The sweep point of a run, for replaying its controllers side by side: what
    determines its rows but the controller and the robot model it drives (not threads,
    progress or paths)."""
    flat = {
        k: v
        for k, v in flatten(cfg).items()
        if k not in EXECUTION_FIELDS and k != "study_dir" and not goes_with_the_controller(k)
    }
    return json.dumps(flat, sort_keys=True, default=str)


def resimulate(cfg: Config, stored: pd.DataFrame):
    """Re-simulate the episodes of ``stored`` (rows of one run of ``cfg``) with full traces.

    Returns
    -------
    (Chunk, ndarray, ndarray)
        The episodes' kernel inputs, robot traces (E, steps + 1, N_TRACE) and disc traces
        (E, steps + 1, D, 4), in the order of ``stored``.

    Raises
    ------
    ReplayMismatch
        A re-simulated row differs from its stored one (the message names the columns).
    """
    episodes = stored["episode"].to_numpy(np.int64)
    scenario = scenario_of(cfg)
    chunk = sample_chunk(cfg, scenario, episodes)
    steps = max_steps(cfg)
    n = len(episodes)
    outcome = np.empty(n, dtype=np.int64)
    metrics = np.empty((n, R.N_METRICS))
    trace_r = np.full((n, steps + 1, R.N_TRACE), np.nan)
    trace_o = np.full((n, steps + 1, chunk.crowd.discs.shape[1], 4), np.nan)
    run_chunk(batch_kernel(cfg, scenario), chunk, outcome, metrics, trace_r, trace_o)
    rows = episode_frame(cfg, outcome, metrics, chunk.seeds, episodes, chunk.redraws)
    for i in range(n):
        row, want = rows.iloc[i], stored.iloc[i]
        differ = [c for c in CHECKED if not _same(row[c], want[c])]
        if differ:
            raise ReplayMismatch(
                f"episode {episodes[i]} of {cfg.controller.name}: the re-simulation differs from "
                f"the stored row in "
                f"{', '.join(f'{c} ({row[c]!r} vs stored {want[c]!r})' for c in differ)}"
            )
    return chunk, trace_r, trace_o


def replay(cfg: Config, stored: pd.Series) -> Replay:
    """Re-simulate ``stored``'s episode of ``cfg`` with full traces; its row must equal the
    stored one (:class:`ReplayMismatch` names the columns that differ)."""
    chunk, trace_r, trace_o = resimulate(cfg, stored.to_frame().T)
    robot, obstacles = trace_frames(trace_r, trace_o, chunk, cfg.sim.dt)
    robot["episode"] = obstacles["episode"] = int(stored["episode"])
    return Replay(cfg, stored, robot, obstacles, chunk)


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b
