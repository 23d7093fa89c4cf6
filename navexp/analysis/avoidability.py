"""Which collisions could a heading choice have avoided?

A stored collision is re-simulated (bit-identical to its row, :func:`navexp.analysis.replay.resimulate`)
and the robot's state is searched for an escape (:mod:`navexp.kernels.escape`): is there
any sequence of turn rates in ``[-U_max, U_max]`` (one per period, from a finite set)
that touches nothing, given the obstacles' actual motion, from the moment the obstacle
it hit came within the scanner's range (``sensor.range``, occlusion ignored) until a
half turn after the contact (``pi / U_max``)?

Each collision gets one class:

``unavoidable``
    no escape from the robot's state when the obstacle came into range: no heading
    choice made with the scan could have avoided it (the car's speed and turning
    radius, the obstacles' motion or an earlier trap decided it).
``avoidable``
    an escape existed after the obstacle was in range: the law's choices lost it.
``undecided``
    the obstacle was in range for longer than ``lookback`` before the contact and no
    escape exists ``lookback`` before it (a search from further back was not made).

The search is complete only up to its finite control set and the merging of nearby
states (``cell_xy``, ``cell_theta``): an escape found is certain, "none" is not; the
docs/findings.md reports how often a finer search changes a class.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
from tqdm.auto import tqdm

from navexp.analysis.replay import resimulate
from navexp.config.rules import require
from navexp.config.scenarios import REACTIVE_MODELS
from navexp.errors import ConfigError, StudyError
from navexp.kernels import escape as X
from navexp.kernels.records import C_DISCS
from navexp.registry import CROWD_MODELS
from navexp.run_config import Config
from navexp.sim.batch import kernel_setup
from navexp.sim.scenario import scenario_of
from navexp.study.store import part_config, read_metadata, stale_reason

CLASSES = ("avoidable", "unavoidable", "undecided")
CHUNK = 16  # collisions re-simulated at once (the disc traces take steps x discs x 32 B each)
ESCAPE_COLUMNS = (
    "episode",
    "escape_class",
    "escapable",
    "hit",
    "sensed_time",
    "reference_time",
    "no_return_time",
    "contact_time",
    "end_time",
    "peak_frontier",
    "coarsened",
)
"""The columns of an escape search (:func:`classify_collisions`), one row per collision."""


def search_settings(
    cfg: Config,
    controls=(-1.0, 0.0, 1.0),
    cell_xy: float = 0.01,
    cell_theta: float = math.radians(1.0),
    max_frontier: int = 20_000,
    lookback: float | None = None,
    horizon: float | None = None,
) -> dict:
    """The search's settings with their defaults filled in: ``lookback`` (s) the time to
    cross the scanner's range at the robot's speed, ``horizon`` (s) a half turn.

    Raises
    ------
    ConfigError
        A setting out of range (named, one line).
    """
    require(
        len(controls) > 0 and all(-1.0 <= c <= 1.0 for c in controls),
        "controls",
        controls,
        "fractions of U_max in [-1, 1], at least one",
    )
    for key, value in (("cell_xy", cell_xy), ("cell_theta", cell_theta), ("horizon", horizon)):
        require(value is None or value > 0, key, value, "> 0")
    require(max_frontier >= 1, "max_frontier", max_frontier, ">= 1")
    require(lookback is None or lookback >= 0, "lookback", lookback, ">= 0")
    return dict(
        controls=tuple(float(c) for c in controls),
        cell_xy=float(cell_xy),
        cell_theta=float(cell_theta),
        max_frontier=int(max_frontier),
        lookback=cfg.sensor.range / cfg.robot.speed if lookback is None else float(lookback),
        horizon=math.pi / cfg.robot.max_turn_rate if horizon is None else float(horizon),
    )


def check_searchable(cfg: Config) -> None:
    """Refuse runs whose crowd would have moved otherwise had the robot moved otherwise,
    and robots the search cannot move (it turns a Dubins car)."""
    if cfg.robot.model != "dubins":
        raise ConfigError(
            f"robot.model={cfg.robot.model} (controller={cfg.controller.name}): the escape "
            "search turns a Dubins car at its constant speed; it has no other robot "
            "(escape_search=0)"
        )
    model = cfg.scenario.crowd_model
    if model in REACTIVE_MODELS and cfg.scenario.robot_visible:
        raise ConfigError(
            f"scenario.crowd_model={model} with scenario.robot_visible=true: the crowd reacts "
            "to the robot, so its motion under another control is unknown (no escape search)"
        )


def classify_collisions(cfg: Config, stored: pd.DataFrame, **settings) -> pd.DataFrame:
    """Escape search for each collision of ``stored`` (rows of one run of ``cfg``).

    Parameters
    ----------
    cfg : Config
        The run (as :func:`navexp.analysis.replay.locate` rebuilds it from a part).
    stored : pandas.DataFrame
        Its rows; those with ``collision`` are searched.
    **settings
        See :func:`search_settings`.

    Returns
    -------
    pandas.DataFrame
        One row per collision: ``episode``, ``escape_class`` (:data:`CLASSES`),
        ``escapable`` (an escape from the reference state), ``hit`` (``disc`` or
        ``wall``), ``sensed_time``, ``reference_time``, ``contact_time`` (the period
        of the contact's start), ``end_time`` (s), ``peak_frontier``, ``coarsened``.
    """
    check_searchable(cfg)
    rows = stored[stored["collision"]].reset_index(drop=True)
    scenario = scenario_of(cfg)
    frames = []
    for first in range(0, len(rows), CHUNK):
        part = rows.iloc[first : first + CHUNK]
        chunk, trace_r, _ = resimulate(cfg, part)
        out = search_chunk(cfg, scenario, chunk, trace_r, part["steps"].to_numpy(), **settings)
        frames.append(_frame(part, out, chunk, cfg.sim.dt))
    return (
        pd.concat(frames, ignore_index=True)
        if frames
        else pd.DataFrame(columns=list(ESCAPE_COLUMNS))
    )


def search_chunk(
    cfg: Config, scenario, chunk, traces: np.ndarray, steps: np.ndarray, **settings
) -> np.ndarray:
    """The escape kernel on a chunk of collided episodes: ``traces`` (E, steps + 1,
    N_TRACE) their robot traces, ``steps`` their periods; returns (E, N_ESCAPE)
    (columns ``X_*`` of :mod:`navexp.kernels.escape`)."""
    s = search_settings(cfg, **settings)
    dt = cfg.sim.dt
    kernel = X.escape_kernel(CROWD_MODELS[scenario.motion].kernel)
    search = np.array([s["cell_xy"], s["cell_theta"], s["max_frontier"]], dtype=float)
    lookback = int(math.ceil(s["lookback"] / dt - 1e-9))
    horizon = int(math.ceil(s["horizon"] / dt - 1e-9))
    out = np.zeros((len(steps), X.N_ESCAPE))
    kernel(
        kernel_setup(cfg, scenario),
        np.array(s["controls"], dtype=float),
        search,
        *chunk.crowd,
        chunk.seeds.astype(np.uint64),
        chunk.poses,
        np.ascontiguousarray(traces),
        np.asarray(steps, dtype=np.int64),
        lookback,
        horizon,
        out,
    )
    return out


def _frame(part: pd.DataFrame, out: np.ndarray, chunk, dt: float) -> pd.DataFrame:
    escapable = out[:, X.X_ESCAPED] == 1
    sensed, reference = out[:, X.X_SENSED], out[:, X.X_REFERENCE]
    klass = np.where(
        escapable, "avoidable", np.where(reference == sensed, "unavoidable", "undecided")
    )
    wall = out[:, X.X_HIT] >= chunk.crowd.counts[:, C_DISCS]
    return pd.DataFrame(
        {
            "episode": part["episode"].to_numpy(),
            "escape_class": klass,
            "escapable": escapable,
            "hit": np.where(wall, "wall", "disc"),
            "sensed_time": sensed * dt,
            "reference_time": reference * dt,
            "no_return_time": out[:, X.X_NO_RETURN] * dt,
            "contact_time": out[:, X.X_CONTACT] * dt,
            "end_time": out[:, X.X_END] * dt,
            "peak_frontier": out[:, X.X_PEAK].astype(np.int64),
            "coarsened": out[:, X.X_COARSENED].astype(np.int64),
        }
    )


def _point_key(row: pd.Series) -> str:
    """The sweep point of a row: its controller, its scenario and its config columns
    (``group.key``), as text: numbers as floats, missing values as "", so that a part's
    own rows, a study's (whose integer keys of one controller are floats beside another
    controller's nulls) and rows read back from CSV match. The names count: ``crowd``
    and ``groups`` rows hold the same columns."""
    point = {
        k: _as_text(v) for k, v in row.items() if "." in str(k) or k in ("controller", "scenario")
    }
    return json.dumps(point, sort_keys=True)


def _as_text(value) -> str:
    """A config value as :func:`_point_key` compares it."""
    if pd.isna(value):
        return ""
    if isinstance(value, int | float | np.number) and not isinstance(value, bool | np.bool_):
        return repr(float(value))
    return str(value)


def classify_study(
    study_dir: str | Path, rows: pd.DataFrame, progress: bool = True, **settings
) -> pd.DataFrame:
    """:func:`classify_collisions` for rows of a study (any points, e.g. a sample of its
    collisions from :func:`navexp.study.store.read_study`), each with the config of its part.

    Returns
    -------
    pandas.DataFrame
        ``rows``' collisions with the columns of :func:`classify_collisions` added.

    Raises
    ------
    StudyError
        A row whose sweep point has no part computed by this code.
    """
    configs = {}
    for part in sorted(Path(study_dir).glob("part-*.parquet")):
        meta = read_metadata(part)
        if stale_reason(meta) is None:
            first = next(pq.ParquetFile(part).iter_batches(batch_size=1)).to_pandas().iloc[0]
            configs.setdefault(_point_key(first), part_config(meta))
    rows = rows[rows["collision"]]
    keys = rows.apply(_point_key, axis=1) if len(rows) else pd.Series(dtype=str)
    frames = []
    bar = tqdm(
        total=len(rows), desc="escape search", unit="collision", delay=2.0, disable=not progress
    )
    for key, group in rows.groupby(keys, sort=False):
        if key not in configs:
            raise StudyError(
                f"{study_dir}: no part by this code holds the point of episode "
                f"{group['episode'].iloc[0]} (rerun its sweep)"
            )
        for first in range(0, len(group), 4 * CHUNK):
            block = group.iloc[first : first + 4 * CHUNK]
            found = classify_collisions(configs[key], block, **settings)
            frames.append(block.reset_index(drop=True).join(found.drop(columns="episode")))
            bar.update(len(block))
    bar.close()
    if not frames:  # no collision to search: no rows, with the columns of a search
        return rows.iloc[:0].reindex(columns=[*rows.columns, *ESCAPE_COLUMNS[1:]])
    return pd.concat(frames, ignore_index=True)
