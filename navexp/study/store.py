"""The study on disk: the Parquet schema, part names, fingerprints, atomic writes,
completeness, provenance, traces and reading a study back.

A study is a folder of parts, one per sweep point (``part-<key>.parquet``, the key
a hash of the config that determines its rows, not of how many episodes ran),
plus ``_traces/`` (per-step traces of the first few episodes). Every part has the
same Arrow schema (:func:`result_schema`): the identity columns, one dotted column
per config parameter (the union over all registered controllers and scenarios,
null where a field does not apply) and the metrics.

A part records the fingerprint of what computed it
(:func:`navexp.study.fingerprint.part_fingerprint`: the code its controller,
crowd model, scenario and the shared machinery use, the numpy and numba
versions, the contents of any data file) and a digest of its rows. A part with another fingerprint is
stale, one whose rows do not match their digest is damaged: both are computed
again. A part with fewer episodes than asked for is extended by the missing ones.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import subprocess
import warnings
from datetime import datetime, timezone
from pathlib import Path

import numba
import numpy
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

import navexp
from navexp.errors import ConfigError, StudyError
from navexp.metrics import METRICS
from navexp.run_config import (
    EXECUTION_FIELDS,
    Config,
    canonical,
    config_from_dict,
    flatten,
    validate,
)
from navexp.sim.batch import parameter_types
from navexp.study.fingerprint import code_fingerprint, data_files, part_fingerprint

log = logging.getLogger("navexp")

TRACE_DIR = "_traces"  # a leading "_" keeps it out of pandas.read_parquet(study_dir)
IDENTITY_COLUMNS = (
    ("study", pa.string()),
    ("controller", pa.string()),
    ("scenario", pa.string()),
    ("episode", pa.int64()),
    ("seed", pa.int64()),
)
METRIC_COLUMNS = tuple((m.name, pa.type_for_alias(m.arrow)) for m in METRICS)
"""The metrics' columns and Arrow types (:data:`navexp.metrics.METRICS`)."""
_ARROW_TYPES = {float: pa.float64(), int: pa.int64(), bool: pa.bool_(), str: pa.string()}


def parameter_fields() -> dict[str, pa.DataType]:
    """Dotted parameter column -> Arrow type (:func:`navexp.sim.batch.parameter_types`)."""
    return {key: _ARROW_TYPES[t] for key, t in parameter_types().items()}


def result_schema() -> pa.Schema:
    """The Arrow schema shared by every part."""
    params = list(parameter_fields().items())
    return pa.schema(list(IDENTITY_COLUMNS) + params + list(METRIC_COLUMNS))


def part_key(cfg: Config) -> str:
    """A hash of everything that determines a part's rows (not threads, jobs or paths).

    Values are taken in their canonical spelling (:func:`navexp.config.canonical`): a
    value equal to its default in effect names the same part as the default."""
    flat = {k: v for k, v in flatten(canonical(cfg)).items() if k not in EXECUTION_FIELDS}
    flat.pop("study_dir", None)
    text = json.dumps(flat, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def part_path(cfg: Config) -> Path:
    """Where the part of a run goes: ``<study_dir>/part-<key>.parquet``."""
    return Path(cfg.study_dir) / f"part-{part_key(cfg)}.parquet"


def to_table(frame: pd.DataFrame, metadata: dict[str, str] | None = None) -> pa.Table:
    """The frame as an Arrow table with :func:`result_schema` and ``metadata``."""
    table = pa.Table.from_pandas(frame, schema=result_schema(), preserve_index=False)
    return with_metadata(table, metadata or {})


def with_metadata(table: pa.Table, metadata: dict[str, str]) -> pa.Table:
    """``table`` with ``metadata`` (text keys and values) as its schema metadata."""
    return table.replace_schema_metadata({k.encode(): v.encode() for k, v in metadata.items()})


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


def provenance(cfg: Config, resolved_config: dict, fingerprint: str = "") -> dict[str, str]:
    """Metadata of a part: the run's config (``navexp.run_config``, as it ran: absolute
    paths), the resolved Hydra config, fingerprint, versions, git commit, creation time
    (UTC)."""
    return {
        "navexp.fingerprint": fingerprint,
        "navexp.run_config": json.dumps(dataclasses.asdict(cfg), sort_keys=True, default=str),
        "navexp.config": json.dumps(resolved_config, sort_keys=True, default=str),
        "navexp.version": navexp.__version__,
        "navexp.git_commit": git_commit() or "",
        "navexp.numba_version": numba.__version__,
        "navexp.numpy_version": numpy.__version__,
        "navexp.pyarrow_version": pa.__version__,
        "navexp.created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }


def rows_digest(frame: pd.DataFrame) -> str:
    """A digest of a part's rows as read back from Parquet (values and dtypes)."""
    hashed = pd.util.hash_pandas_object(frame, index=False).to_numpy()
    names = ",".join(f"{c}:{t}" for c, t in frame.dtypes.items())
    return hashlib.sha256(names.encode() + hashed.tobytes()).hexdigest()[:32]


def damage(table: pa.Table, frame: pd.DataFrame, meta: dict[str, str]) -> str | None:
    """What is wrong with a part's rows as read (None: nothing): another schema, rows
    not matching their digest, episodes not ``0..n-1``."""
    if not table.schema.remove_metadata().equals(result_schema()):
        return "its columns are not this navexp's schema"
    if meta.get("navexp.rows_digest") != rows_digest(frame):
        return "its rows do not match their digest"
    if not (frame["episode"].to_numpy() == np.arange(len(frame))).all():
        return "its episodes are not 0..n-1"
    return None


def part_state(cfg: Config, fingerprint: str | None = None) -> tuple[str, pd.DataFrame | None]:
    """What is on disk for ``cfg``'s part, and its rows where they can be used.

    Returns
    -------
    (str, DataFrame or None)
        ``"missing"``; ``"damaged"`` (unreadable, or :func:`damage`); ``"stale"``
        (another fingerprint); ``"short"`` (fewer than ``sim.episodes`` episodes, rows
        returned) or ``"complete"`` (rows returned).
    """
    path = part_path(cfg)
    if not path.exists():
        return "missing", None
    try:
        table = pq.read_table(path)
        frame = table.to_pandas()
    except Exception:  # any unreadable file is recomputed
        return "damaged", None
    meta = read_metadata(path)
    if not table.schema.remove_metadata().equals(result_schema()):
        return "damaged", None
    if meta.get("navexp.fingerprint") != (fingerprint or part_fingerprint(cfg)):
        return "stale", None
    if damage(table, frame, meta):
        return "damaged", None
    return ("short" if len(frame) < cfg.sim.episodes else "complete"), frame


def part_config(meta: dict[str, str]) -> Config:
    """The config a part's rows were computed with (its metadata's ``navexp.run_config``;
    parts written before it: the resolved ``navexp.config``)."""
    text = meta.get("navexp.run_config") or meta.get("navexp.config") or "{}"
    return validate(config_from_dict(json.loads(text)))


def stale_reason(meta: dict[str, str]) -> str | None:
    """Why a part's rows are not what this navexp would compute now (None: they are):
    other code of its own controller, crowd model, scenario or the shared machinery
    (:mod:`navexp.study.fingerprint`), or a data file changed (or gone) since."""
    fingerprint = meta.get("navexp.fingerprint", "")
    try:
        cfg = part_config(meta)
        if fingerprint.split("-")[0] != code_fingerprint(cfg):
            return "computed by other navexp code"
        if part_fingerprint(cfg) == fingerprint:
            return None
        return f"{', '.join(data_files(cfg))} changed since it was computed"
    except (ConfigError, OSError) as err:
        return f"its data cannot be read now ({err})"


def read_part(part: Path) -> tuple[dict[str, str], pa.Table]:
    """A part's metadata and table, refused with one line naming the file where it is not
    a readable navexp part.

    Raises
    ------
    StudyError
        Not Parquet, or no navexp metadata (a foreign file named ``part-*``).
    """
    try:
        meta = read_metadata(part)
        table = pq.read_table(part)
    except Exception as err:
        raise StudyError(
            f"{part}: cannot be read as Parquet ({err}); if it is a navexp part, "
            "rerun its sweep to recompute it, else move it out of the study "
            "folder"
        ) from err
    if "navexp.fingerprint" not in meta or "navexp.rows_digest" not in meta:
        raise StudyError(
            f"{part}: not a navexp part (no navexp metadata); move it out of the study folder"
        )
    return meta, table


POINT_COLUMNS_SKIPPED = ("episode", "seed")


def sweep_point_of(frame: pd.DataFrame) -> str:
    """The sweep point a part's rows belong to: its identity and parameter values."""
    columns = [c for c in frame.columns[: -len(METRIC_COLUMNS)] if c not in POINT_COLUMNS_SKIPPED]
    return json.dumps(frame[columns].iloc[0].tolist(), default=str)


def read_study(study_dir: str | os.PathLike, include_stale: bool = False) -> pd.DataFrame:
    """Every episode of a study exactly once: the rows of its part files.

    Only ``part-*.parquet`` files in the folder itself are read; anything else
    (but ``_figures``, ``_traces``, ... and hidden files) is named in a warning.
    Stale parts (:func:`stale_reason`: other navexp code, or a data file changed) are
    left out with a warning unless ``include_stale``; rerunning the sweep recomputes
    them.

    Raises
    ------
    StudyError
        No such folder, no current part in it, a part that is damaged or not a navexp
        part, or two parts holding the same sweep point (each named).
    """
    folder = Path(study_dir)
    if not folder.is_dir():
        raise StudyError(f"{folder}: no such study folder")
    parts = sorted(folder.glob("part-*.parquet"))
    others = sorted(p.name for p in folder.iterdir() if p.name[0] not in "._" and p not in parts)
    if others:
        warnings.warn(f"{folder}: not part files, ignored: {', '.join(others)}", stacklevel=2)
    frames, stale, points = [], [], {}
    for part in parts:
        meta, table = read_part(part)
        reason = stale_reason(meta)
        if reason:
            stale.append(f"{part.name} ({reason})")
            if not include_stale:
                continue
        frame = table.to_pandas()
        problem = None if reason else damage(table, frame, meta)
        if problem:
            raise StudyError(f"{part}: damaged ({problem}); rerun its sweep to recompute it")
        point = sweep_point_of(frame)
        if point in points:
            raise StudyError(
                f"{points[point]} and {part}: both hold the same sweep point "
                f"({frame['controller'].iloc[0]}, {frame['scenario'].iloc[0]}); "
                "keep one of them"
            )
        points[point] = part
        frames.append(frame)
    if stale:
        what = "included" if include_stale else "left out"
        warnings.warn(
            f"{folder}: {len(stale)} stale part(s) {what}: {'; '.join(stale)}; "
            "rerun the sweep to recompute",
            stacklevel=2,
        )
    if not frames:
        raise StudyError(f"{folder}: no current part files (part-*.parquet) to read")
    return pd.concat(frames, ignore_index=True)


def read_metadata(path: str | os.PathLike) -> dict[str, str]:
    """The provenance metadata of one part."""
    raw = pq.read_schema(path).metadata or {}
    return {k.decode(): v.decode() for k, v in raw.items()}


def trace_paths(cfg: Config) -> tuple[Path, Path]:
    """Robot and obstacle trace files of a run's part."""
    key = part_key(cfg)
    folder = Path(cfg.study_dir) / TRACE_DIR
    return folder / f"robot-{key}.parquet", folder / f"obstacles-{key}.parquet"


def traces_complete(cfg: Config, fingerprint: str) -> bool:
    """Whether the traces ``sim.trace_episodes`` asks for exist, by the same code and data."""
    wanted = min(cfg.sim.trace_episodes, cfg.sim.episodes, cfg.sim.chunk_size)
    if wanted == 0:
        return True
    robot, obstacles = trace_paths(cfg)
    try:
        ok = all(
            read_metadata(p).get("navexp.fingerprint") == fingerprint for p in (robot, obstacles)
        )
        return (
            ok
            and pq.read_table(robot, columns=["episode"])["episode"].to_numpy().max() >= wanted - 1
        )
    except Exception:  # missing or unreadable: computed again
        return False


def read_traces(study_dir: str | os.PathLike, kind: str) -> pd.DataFrame:
    """All ``robot`` or ``obstacles`` trace files of a study (empty frame if none)."""
    files = sorted((Path(study_dir) / TRACE_DIR).glob(f"{kind}-*.parquet"))
    return (
        pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
        if files
        else pd.DataFrame()
    )
