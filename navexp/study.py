"""One sweep point end to end: skip if its part exists, else simulate and write it.

Used by ``pipelines/simulate.py``; kept out of the pipeline so it can be called
from a notebook or a test without Hydra.
"""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd
import pyarrow as pa

from navexp.batch import simulate_batch
from navexp.config import Config
from navexp.results import (
    part_is_complete,
    part_key,
    part_path,
    provenance,
    to_table,
    write_parquet_atomic,
)

log = logging.getLogger("navexp")

TRACE_DIR = "_traces"  # a leading "_" keeps it out of pandas.read_parquet(study_dir)


def trace_paths(cfg: Config) -> tuple[Path, Path]:
    """Robot and obstacle trace files of a run's part."""
    key = part_key(cfg)
    folder = Path(cfg.study_dir) / TRACE_DIR
    return folder / f"robot-{key}.parquet", folder / f"obstacles-{key}.parquet"


def _tag(frame: pd.DataFrame, episodes: pd.DataFrame, key: str) -> pd.DataFrame:
    """Trace rows with the part, controller, scenario and episode seed (to pair controllers)."""
    frame = frame.copy()
    frame.insert(0, "part", key)
    frame.insert(1, "controller", episodes["controller"].iloc[0])
    frame.insert(2, "scenario", episodes["scenario"].iloc[0])
    frame.insert(3, "seed", episodes["seed"].to_numpy()[frame["episode"].to_numpy()])
    return frame


def run_point(cfg: Config, resolved: dict, progress=None) -> tuple[str, Path]:
    """Make sure the part of ``cfg`` exists; return ``("skipped" | "computed", path)``.

    Parameters
    ----------
    cfg : Config
        Validated run config.
    resolved : dict
        The resolved config as plain data (stored in the part's metadata).
    progress : callable, optional
        Called with the episodes finished after each chunk.
    """
    path = part_path(cfg)
    if not cfg.sim.overwrite and part_is_complete(path, cfg.sim.episodes):
        log.info("part %s exists and is complete: skipped", path.name)
        return "skipped", path
    if path.exists():
        log.info("part %s is incomplete or unreadable: recomputing", path.name)
    for stale in path.parent.glob(f".{path.name}.*.tmp"):  # left by a killed run
        stale.unlink(missing_ok=True)
    result = simulate_batch(cfg, progress=progress)
    key = part_key(cfg)
    if len(result.robot_trace):
        robot_path, obstacle_path = trace_paths(cfg)
        for frame, where in (
            (result.robot_trace, robot_path),
            (result.obstacle_trace, obstacle_path),
        ):
            table = pa.Table.from_pandas(_tag(frame, result.episodes, key), preserve_index=False)
            write_parquet_atomic(table, where)
    write_parquet_atomic(to_table(result.episodes, provenance(resolved)), path)
    log.info("wrote %s (%d episodes)", path, len(result.episodes))
    return "computed", path
