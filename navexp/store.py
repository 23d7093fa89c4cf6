"""The study on disk: the Parquet schema, part names, atomic writes, completeness,
provenance, traces and reading a study back.

A study is a folder of parts, one per sweep point (``part-<key>.parquet``, the key
a hash of the config that determines its rows), plus ``_traces/`` (per-step
traces of the first few episodes). Every part has the same Arrow schema
(:func:`result_schema`): the identity columns, one dotted column per config
parameter (the union over all registered controllers and scenarios, null where
a field does not apply) and the metrics. So ``pandas.read_parquet(study_dir)``
reads a whole study in one call; folders starting with ``_`` are skipped by pyarrow.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import subprocess
from datetime import datetime, timezone
from pathlib import Path

import numba
import numpy
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

import navexp
from navexp.batch import parameter_types, run_batch_with_traces
from navexp.config import EXECUTION_FIELDS, Config, flatten

log = logging.getLogger("navexp")

TRACE_DIR = "_traces"  # a leading "_" keeps it out of pandas.read_parquet(study_dir)

IDENTITY_COLUMNS = (
    ("study", pa.string()),
    ("controller", pa.string()),
    ("scenario", pa.string()),
    ("episode", pa.int64()),
    ("seed", pa.int64()),
)
METRIC_COLUMNS = (
    ("outcome", pa.string()),
    ("success", pa.bool_()),
    ("collision", pa.bool_()),
    ("timeout", pa.bool_()),
    ("time_to_goal", pa.float64()),
    ("path_length", pa.float64()),
    ("path_efficiency", pa.float64()),
    ("min_clearance", pa.float64()),
    ("unsafe_time", pa.float64()),
    ("mean_abs_turn_rate", pa.float64()),
    ("steps", pa.int64()),
)
_ARROW_TYPES = {float: pa.float64(), int: pa.int64(), bool: pa.bool_(), str: pa.string()}


def parameter_fields() -> dict[str, pa.DataType]:
    """Dotted parameter column -> Arrow type (:func:`navexp.batch.parameter_types`)."""
    return {key: _ARROW_TYPES[t] for key, t in parameter_types().items()}


def result_schema() -> pa.Schema:
    """The Arrow schema shared by every part."""
    params = list(parameter_fields().items())
    return pa.schema(list(IDENTITY_COLUMNS) + params + list(METRIC_COLUMNS))


def part_key(cfg: Config) -> str:
    """A hash of everything that determines a part's rows (not threads, jobs or paths)."""
    flat = {k: v for k, v in flatten(cfg).items() if k not in EXECUTION_FIELDS}
    flat.pop("study_dir", None)
    text = json.dumps(flat, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def part_path(cfg: Config) -> Path:
    """Where the part of a run goes: ``<study_dir>/part-<key>.parquet``."""
    return Path(cfg.study_dir) / f"part-{part_key(cfg)}.parquet"


def to_table(frame: pd.DataFrame, metadata: dict[str, str] | None = None) -> pa.Table:
    """The frame as an Arrow table with :func:`result_schema` and ``metadata``."""
    schema = result_schema()
    table = pa.Table.from_pandas(frame, schema=schema, preserve_index=False)
    meta = {k.encode(): v.encode() for k, v in (metadata or {}).items()}
    return table.replace_schema_metadata(meta)


def git_commit() -> str | None:
    """The current git commit of the navexp source tree, or None outside a checkout."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def provenance(resolved_config: dict) -> dict[str, str]:
    """Metadata of a part: resolved config, versions, git commit, creation time (UTC)."""
    return {
        "navexp.config": json.dumps(resolved_config, sort_keys=True, default=str),
        "navexp.version": navexp.__version__,
        "navexp.git_commit": git_commit() or "",
        "navexp.numba_version": numba.__version__,
        "navexp.numpy_version": numpy.__version__,
        "navexp.pyarrow_version": pa.__version__,
        "navexp.created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }


def write_parquet_atomic(table: pa.Table, path: Path) -> Path:
    """Write ``table`` to ``path`` via a temporary file in the same folder and a rename.

    A reader (or a rerun) never sees a half-written file: the temporary name
    starts with ``.`` and ends in ``.tmp``, which ``pandas.read_parquet`` of the
    folder ignores, and ``os.replace`` is atomic on one filesystem.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def part_is_complete(path: Path, expected_rows: int) -> bool:
    """Whether ``path`` is a readable part with the expected schema and row count."""
    try:
        meta = pq.read_metadata(path)
        schema = pq.read_schema(path).remove_metadata()
    except Exception:  # any unreadable file counts as missing
        return False
    return meta.num_rows == expected_rows and schema.equals(result_schema())


def read_study(study_dir: str | os.PathLike) -> pd.DataFrame:
    """All episodes of a study as one frame (``pandas.read_parquet`` of its parts)."""
    return pd.read_parquet(Path(study_dir), engine="pyarrow")


def read_metadata(path: str | os.PathLike) -> dict[str, str]:
    """The provenance metadata of one part."""
    raw = pq.read_schema(path).metadata or {}
    return {k.decode(): v.decode() for k, v in raw.items()}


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
    result = run_batch_with_traces(cfg, progress=progress)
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


def read_traces(study_dir: str | os.PathLike, kind: str) -> pd.DataFrame:
    """All ``robot`` or ``obstacles`` trace files of a study (empty frame if none)."""
    files = sorted((Path(study_dir) / TRACE_DIR).glob(f"{kind}-*.parquet"))
    return (
        pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
        if files
        else pd.DataFrame()
    )
