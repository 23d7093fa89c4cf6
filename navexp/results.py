"""The Parquet schema of per-episode results, atomic part writes, provenance, reading.

Every part of a study has the same Arrow schema (:func:`result_schema`): the
identity columns, one dotted column per config parameter (the union over all
controllers and scenarios, null where a field does not apply) and the metrics.
So ``pandas.read_parquet(study_dir)`` reads a whole study in one call.
"""

from __future__ import annotations

import json
import os
import subprocess
import typing
from dataclasses import fields
from datetime import datetime, timezone
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from navexp.config import (
    Config,
    IntegratedControllerConfig,
    PedestrianScenarioConfig,
    RobotConfig,
    ScenarioConfig,
    SensorConfig,
    SimConfig,
    VOControllerConfig,
    flatten,
)

# config fields that say how a run executes, not what it computes: not columns
EXECUTION_FIELDS = ("sim.chunk_size", "sim.threads", "sim.overwrite", "sim.progress")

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
_GROUPS = (
    ("robot", (RobotConfig,)),
    ("controller", (IntegratedControllerConfig, VOControllerConfig)),
    ("scenario", (ScenarioConfig, PedestrianScenarioConfig)),
    ("sensor", (SensorConfig,)),
    ("sim", (SimConfig,)),
)
_ARROW_TYPES = {float: pa.float64(), int: pa.int64(), bool: pa.bool_(), str: pa.string()}


def _arrow_type(hint) -> pa.DataType:
    """Arrow type of a resolved field type (``Optional[X]`` is a nullable ``X``)."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    return _ARROW_TYPES[args[0] if args else hint]


def parameter_fields() -> dict[str, pa.DataType]:
    """Dotted parameter column -> Arrow type, over every group's schemas (``name`` excluded)."""
    cols: dict[str, pa.DataType] = {}
    for group, classes in _GROUPS:
        for cls in classes:
            hints = typing.get_type_hints(cls)
            for f in fields(cls):
                key = f"{group}.{f.name}"
                if f.name == "name" or key in EXECUTION_FIELDS or key in cols:
                    continue
                cols[key] = _arrow_type(hints[f.name])
    return cols


def result_schema() -> pa.Schema:
    """The Arrow schema shared by every part."""
    params = list(parameter_fields().items())
    return pa.schema(list(IDENTITY_COLUMNS) + params + list(METRIC_COLUMNS))


def parameter_values(cfg: Config) -> dict[str, object]:
    """The parameter columns' values for one run (None where a field does not apply).

    ``controller.gain`` is recorded as the gain in effect (``1 / sim.dt`` when unset).
    """
    from navexp.batch import effective_gain

    flat = flatten(cfg)
    values = {key: flat.get(key) for key in parameter_fields()}
    if cfg.controller.name == "integrated":
        values["controller.gain"] = effective_gain(cfg)
    return values


def part_key(cfg: Config) -> str:
    """A hash of everything that determines a part's rows (not threads, jobs or paths)."""
    import hashlib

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
    import numba
    import numpy

    import navexp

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
