"""One sweep point into its part: skip it, extend it or compute it, under the point's lock.

:func:`run_point` is what a job of a sweep does. Two processes may start the same
point (a sweep rerun while the first still runs, two spellings of one config, a
requeued SLURM job): an advisory lock on ``.<part>.lock`` beside the part lets one
compute while the other waits, then finds the part complete and skips it. Under the
lock every temporary file of the part is a dead writer's and is removed; a
temporary file is only ever renamed into place complete (:mod:`navexp.study.store`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import logging
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pyarrow as pa

from navexp.errors import StudyError
from navexp.run_config import Config
from navexp.sim.batch import run_batch_with_traces
from navexp.study.atomic_files import orphaned, write_parquet_atomic
from navexp.study.fingerprint import data_files
from navexp.study.store import (
    part_fingerprint,
    part_key,
    part_path,
    part_state,
    provenance,
    rows_digest,
    to_table,
    trace_paths,
    traces_complete,
    with_metadata,
)

log = logging.getLogger("navexp")


@contextlib.contextmanager
def point_lock(path: Path) -> Iterator[None]:
    """Hold the advisory lock of the part ``path`` (waiting, with a log line, while another
    process holds it). The lock file ``.<name>.lock`` stays: removing it would race."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(f".{path.name}.lock"), "a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            log.info("%s: another run computes this point; waiting for it", path.name)
            fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def remove_orphans(cfg: Config) -> None:
    """Remove the temporary files of ``cfg``'s part and traces whose writers are dead."""
    for path in (part_path(cfg), *trace_paths(cfg)):
        for tmp in path.parent.glob(f".{path.name}.*.tmp"):
            if orphaned(tmp, path):
                tmp.unlink(missing_ok=True)


def _tag(frame: pd.DataFrame, episodes: pd.DataFrame, key: str) -> pd.DataFrame:
    """Trace rows with the part, controller, scenario and episode seed (to pair controllers)."""
    frame = frame.copy()
    frame.insert(0, "part", key)
    frame.insert(1, "controller", episodes["controller"].iloc[0])
    frame.insert(2, "scenario", episodes["scenario"].iloc[0])
    frame.insert(3, "seed", episodes["seed"].to_numpy()[frame["episode"].to_numpy()])
    return frame


def still_current(cfg: Config, fingerprint: str) -> None:
    """Raise :class:`StudyError` if ``cfg``'s fingerprint is no longer ``fingerprint``,
    taken before its episodes ran: a data file edited meanwhile (rows that may have read
    the new contents must not be stored under the old contents' digest)."""
    if part_fingerprint(cfg) != fingerprint:
        files = ", ".join(data_files(cfg))
        raise StudyError(
            f"{part_path(cfg).name}: its data files changed while its episodes ran ({files}); "
            "nothing was written: run the point again"
        )


def _write_traces(cfg: Config, result, fingerprint: str) -> None:
    still_current(cfg, fingerprint)
    key = part_key(cfg)
    meta = {"navexp.fingerprint": fingerprint}
    for frame, where in zip(
        (result.robot_trace, result.obstacle_trace), trace_paths(cfg), strict=True
    ):
        table = pa.Table.from_pandas(_tag(frame, result.episodes, key), preserve_index=False)
        write_parquet_atomic(with_metadata(table, meta), where)


def run_point(
    cfg: Config, resolved: dict | None = None, progress=None, before=None
) -> tuple[str, Path]:
    """Make sure the part of ``cfg`` holds its episodes, computed by this code and data.

    Returns ``(status, path)``: ``"skipped"`` (complete), ``"computed"`` (missing, or
    ``sim.overwrite``), ``"recomputed"`` (stale or damaged), ``"extended"`` (had
    fewer episodes: only the missing ones ran) or ``"traced"`` (rows complete,
    traces computed).

    Parameters
    ----------
    cfg : Config
        Validated run config.
    resolved : dict, optional
        The resolved Hydra config as plain data (stored in the part's metadata beside
        ``cfg`` itself).
    progress : callable, optional
        Called with the episodes finished after each chunk.
    before : callable, optional
        Called once before any episode runs (not for a point that is skipped): the shell
        compiles the kernels there and then starts its progress bar.
    """
    path = part_path(cfg)
    with point_lock(path):
        return _run_point(cfg, resolved or {}, progress, path, before)


def write_rows(cfg: Config, resolved: dict, fingerprint: str, rows: pd.DataFrame, path: Path):
    """Write a part's rows with their provenance and digest, atomically, to ``path``
    (refused if its fingerprint changed from ``fingerprint``: :func:`still_current`)."""
    still_current(cfg, fingerprint)
    table = to_table(rows)
    meta = {
        **provenance(cfg, resolved, fingerprint),
        "navexp.rows_digest": rows_digest(table.to_pandas()),
    }
    write_parquet_atomic(with_metadata(table, meta), path)


def _run_point(cfg: Config, resolved: dict, progress, path: Path, before) -> tuple[str, Path]:
    fingerprint = part_fingerprint(cfg)
    state, have = ("missing", None) if cfg.sim.overwrite else part_state(cfg, fingerprint)
    need_traces = not traces_complete(cfg, fingerprint)
    if state == "complete" and not need_traces:
        log.debug("part %s exists and is complete: skipped", path.name)  # the shell says it
        return "skipped", path
    remove_orphans(cfg)
    if before is not None:
        before()
    first = len(have) if have is not None else 0
    if first < cfg.sim.episodes:
        result = run_batch_with_traces(cfg, progress=progress, first=first)
        if first == 0 and cfg.sim.trace_episodes:
            _write_traces(cfg, result, fingerprint)
            need_traces = False
        rows = (
            result.episodes
            if have is None
            else pd.concat([have, result.episodes], ignore_index=True)
        )
        del result, have  # in rows now: not held beside it while the part is written
        write_rows(cfg, resolved, fingerprint, rows, path)
        # debug: the shell prints one "navexp: computed <path>" line per job itself (an INFO
        # line here landed on a concurrent job's progress bar and looked missing)
        log.debug("wrote %s (%d episodes, %d new)", path, len(rows), len(rows) - first)
    if need_traces:  # rows were there: run the traced episodes again (their rows are the same)
        wanted = min(cfg.sim.trace_episodes, cfg.sim.episodes, cfg.sim.chunk_size)
        traced = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, episodes=wanted))
        _write_traces(cfg, run_batch_with_traces(traced), fingerprint)
    status = {
        "missing": "computed",
        "stale": "recomputed",
        "damaged": "recomputed",
        "short": "extended",
        "complete": "traced",
    }[state]
    return status, path
