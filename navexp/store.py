"""The study on disk: the Parquet schema, part names, fingerprints, atomic writes,
completeness, provenance, traces and reading a study back.

A study is a folder of parts, one per sweep point (``part-<key>.parquet``, the key
a hash of the config that determines its rows, not of how many episodes ran),
plus ``_traces/`` (per-step traces of the first few episodes). Every part has the
same Arrow schema (:func:`result_schema`): the identity columns, one dotted column
per config parameter (the union over all registered controllers and scenarios,
null where a field does not apply) and the metrics.

A part records the fingerprint of what computed it (:func:`part_fingerprint`:
navexp's row-determining source, the numpy and numba versions, the contents of
any data file) and a digest of its rows. A part with another fingerprint is
stale, one whose rows do not match their digest is damaged: both are computed
again. A part with fewer episodes than asked for is extended by the missing ones.
"""

from __future__ import annotations

import dataclasses
import functools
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
from navexp.batch import parameter_types, run_batch_with_traces
from navexp.config import EXECUTION_FIELDS, Config, flatten
from navexp.errors import StudyError
from navexp.scenarios import build_scenario

log = logging.getLogger("navexp")

TRACE_DIR = "_traces"  # a leading "_" keeps it out of pandas.read_parquet(study_dir)
ROW_SOURCES = ("batch.py", "config.py", "config_rules.py", "scenario_config.py", "errors.py",
               "outcome.py", "kernels", "scenarios")  # fmt: skip
"""What in navexp/ determines rows (its source is part of every part's fingerprint)."""
FORENSIC_KERNELS = ("kernels/escape.py",)
"""Jitted code in ROW_SOURCES that no episode runs (it searches stored episodes again):
left out of the fingerprint; ``tests/test_layout.py`` checks that no row source imports it."""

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
    ("crowd_min_separation", pa.float64()),
    ("crowd_collisions", pa.float64()),  # a count; NaN where the crowd model does not track it
    ("contact_bearing", pa.float64()),
    ("obstacle_closing_speed", pa.float64()),
    ("robot_closing_speed", pa.float64()),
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


def provenance(resolved_config: dict, fingerprint: str = "") -> dict[str, str]:
    """Metadata of a part: resolved config, fingerprint, versions, git commit, creation
    time (UTC)."""
    return {
        "navexp.fingerprint": fingerprint,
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


@functools.cache
def code_fingerprint() -> str:
    """A digest of navexp's row-determining source files and the numpy and numba versions."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256(f"numpy {numpy.__version__} numba {numba.__version__}".encode())
    for item in ROW_SOURCES:
        path = root / item
        for file in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
            if str(file.relative_to(root)) in FORENSIC_KERNELS:
                continue
            digest.update(str(file.relative_to(root)).encode() + b"\0" + file.read_bytes())
    return digest.hexdigest()[:16]


@functools.cache
def _file_digest(path: str, mtime_ns: int, size: int) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def part_fingerprint(cfg: Config) -> str:
    """``<code fingerprint>-<digest of the data files>`` of a run (see module docstring)."""
    files = build_scenario(cfg.scenario, horizon=cfg.sim.max_time).data_files
    data = hashlib.sha256()
    for file in files:
        stat = Path(file).stat()
        data.update(_file_digest(file, stat.st_mtime_ns, stat.st_size).encode())
    return f"{code_fingerprint()}-{data.hexdigest()[:16]}"


def rows_digest(frame: pd.DataFrame) -> str:
    """A digest of a part's rows as read back from Parquet (values and dtypes)."""
    hashed = pd.util.hash_pandas_object(frame, index=False).to_numpy()
    names = ",".join(f"{c}:{t}" for c, t in frame.dtypes.items())
    return hashlib.sha256(names.encode() + hashed.tobytes()).hexdigest()[:32]


def part_state(cfg: Config, fingerprint: str | None = None) -> tuple[str, pd.DataFrame | None]:
    """What is on disk for ``cfg``'s part, and its rows where they can be used.

    Returns
    -------
    (str, DataFrame or None)
        ``"missing"``; ``"damaged"`` (unreadable, other schema, rows not matching their
        digest, episodes not ``0..n-1``); ``"stale"`` (another fingerprint);
        ``"short"`` (fewer than ``sim.episodes`` episodes, rows returned) or
        ``"complete"`` (rows returned).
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
    episodes = frame["episode"].to_numpy()
    if (
        meta.get("navexp.rows_digest") != rows_digest(frame)
        or not (episodes == np.arange(len(frame))).all()
    ):
        return "damaged", None
    return ("short" if len(frame) < cfg.sim.episodes else "complete"), frame


def read_study(study_dir: str | os.PathLike, include_stale: bool = False) -> pd.DataFrame:
    """Every episode of a study exactly once: the rows of its part files.

    Only ``part-*.parquet`` files in the folder itself are read; anything else
    (but ``_figures``, ``_traces``, ... and hidden files) is named in a warning.
    Parts computed by other navexp code (another code fingerprint) are left out
    with a warning unless ``include_stale``; rerunning the sweep recomputes them.

    Raises
    ------
    StudyError
        No such folder, no part in it, or a part that cannot be read (named).
    """
    folder = Path(study_dir)
    if not folder.is_dir():
        raise StudyError(f"{folder}: no such study folder")
    parts = sorted(folder.glob("part-*.parquet"))
    others = sorted(p.name for p in folder.iterdir() if p.name[0] not in "._" and p not in parts)
    if others:
        warnings.warn(f"{folder}: not part files, ignored: {', '.join(others)}", stacklevel=2)
    frames, stale = [], []
    for part in parts:
        try:
            if not computed_by_this_code(part):
                stale.append(part.name)
                if not include_stale:
                    continue
            frames.append(pq.read_table(part).to_pandas())
        except Exception as err:
            raise StudyError(f"{part}: cannot be read ({err}); rerun its sweep") from err
    if stale:
        what = "included" if include_stale else "left out"
        warnings.warn(f"{folder}: {len(stale)} part(s) computed by other navexp code "
                      f"{what}: {', '.join(stale)}; rerun the sweep to recompute", stacklevel=2)  # fmt: skip
    if not frames:
        raise StudyError(f"{folder}: no current part files (part-*.parquet) to read")
    return pd.concat(frames, ignore_index=True)


def computed_by_this_code(part: str | os.PathLike) -> bool:
    """Whether a part's rows come from the current navexp code (its code fingerprint)."""
    return read_metadata(part).get("navexp.fingerprint", "").split("-")[0] == code_fingerprint()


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


def _tag(frame: pd.DataFrame, episodes: pd.DataFrame, key: str) -> pd.DataFrame:
    """Trace rows with the part, controller, scenario and episode seed (to pair controllers)."""
    frame = frame.copy()
    frame.insert(0, "part", key)
    frame.insert(1, "controller", episodes["controller"].iloc[0])
    frame.insert(2, "scenario", episodes["scenario"].iloc[0])
    frame.insert(3, "seed", episodes["seed"].to_numpy()[frame["episode"].to_numpy()])
    return frame


def _write_traces(cfg: Config, result, fingerprint: str) -> None:
    key = part_key(cfg)
    meta = {"navexp.fingerprint": fingerprint}
    for frame, where in zip(
        (result.robot_trace, result.obstacle_trace), trace_paths(cfg), strict=True
    ):
        table = pa.Table.from_pandas(_tag(frame, result.episodes, key), preserve_index=False)
        write_parquet_atomic(with_metadata(table, meta), where)


def run_point(cfg: Config, resolved: dict, progress=None) -> tuple[str, Path]:
    """Make sure the part of ``cfg`` holds its episodes, computed by this code and data.

    Returns ``(status, path)``: ``"skipped"`` (complete), ``"computed"`` (missing, or
    ``sim.overwrite``), ``"recomputed"`` (stale or damaged), ``"extended"`` (had
    fewer episodes: only the missing ones ran) or ``"traced"`` (rows complete,
    traces computed).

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
    fingerprint = part_fingerprint(cfg)
    state, have = ("missing", None) if cfg.sim.overwrite else part_state(cfg, fingerprint)
    need_traces = not traces_complete(cfg, fingerprint)
    if state == "complete" and not need_traces:
        log.info("part %s exists and is complete: skipped", path.name)
        return "skipped", path
    for stale in path.parent.glob(f".{path.name}.*.tmp"):  # left by a killed run
        stale.unlink(missing_ok=True)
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
        table = to_table(rows)
        meta = {
            **provenance(resolved, fingerprint),
            "navexp.rows_digest": rows_digest(table.to_pandas()),
        }
        write_parquet_atomic(with_metadata(table, meta), path)
        log.info("wrote %s (%d episodes, %d new)", path, len(rows), len(rows) - first)
    if need_traces:  # rows were there: run the traced episodes again (their rows are the same)
        wanted = min(cfg.sim.trace_episodes, cfg.sim.episodes, cfg.sim.chunk_size)
        traced = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, episodes=wanted))
        _write_traces(cfg, run_batch_with_traces(traced), fingerprint)
    status = {"missing": "computed", "stale": "recomputed", "damaged": "recomputed",
              "short": "extended", "complete": "traced"}[state]  # fmt: skip
    return status, path


def read_traces(study_dir: str | os.PathLike, kind: str) -> pd.DataFrame:
    """All ``robot`` or ``obstacles`` trace files of a study (empty frame if none)."""
    files = sorted((Path(study_dir) / TRACE_DIR).glob(f"{kind}-*.parquet"))
    return (
        pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
        if files
        else pd.DataFrame()
    )
