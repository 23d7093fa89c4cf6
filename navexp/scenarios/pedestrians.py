"""Recorded pedestrians (ETH/UCY) replayed as the moving environment.

Each pedestrian is a disc on its recorded path, linearly interpolated between
annotated frames (0.4 s apart) and present only while recorded; pedestrians do
not react to the robot. An episode samples a start time in the recording and a
start and target on opposite sides of the scene's walkable extent, across the
main direction of walking, 8-15 m apart.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from navexp.config.scenarios import DATASET_FILES, PedestrianScenarioConfig
from navexp.errors import ConfigError, memory_limit
from navexp.kernels.crowds.replay import replay_tracks, track_at
from navexp.kernels.records import (
    D_RADIUS,
    G_ENTER,
    G_GOAL_X,
    G_GOAL_Y,
    G_RADIUS,
    G_SPEED,
    G_VX,
    G_VY,
    G_X,
    G_Y,
    GOAL_LEAVE,
    N_AGENT,
    N_DISC,
)
from navexp.scenarios.base import EpisodeSample, Scenario

FRAME_DT = 0.4  # s between consecutive annotated frames, in every file
SIDE_BAND = 0.15  # start and target lie in the outer 15% of the extent across the flow
EXTENT_QUANTILES = (0.02, 0.98)  # walkable extent: robust to a few stray annotations
MAX_TRIES = 10_000


MAX_COORDINATE = 1e6  # m: a recorded position farther from the origin is not a scene's


class PedestrianDataError(ConfigError):
    """A malformed recording; the message names the file and the line."""


@dataclass(frozen=True)
class Recording:
    """A scene as dense tables: ``x[f, p]``, ``y[f, p]`` (m), NaN where ``p`` is absent.

    Attributes
    ----------
    path : str
    frames : ndarray of int, shape (F,)
        Frame numbers of the rows (first frame plus multiples of the frame step).
    ids : ndarray of int, shape (P,)
        Pedestrian ids of the columns.
    x, y : ndarray, shape (F, P)
    """

    path: str
    frames: np.ndarray
    ids: np.ndarray
    x: np.ndarray
    y: np.ndarray

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame."""
        return (len(self.frames) - 1) * FRAME_DT


def dataset_path(name: str) -> Path:
    """The packaged file of a dataset name (``eth``, ``hotel``, ``zara1``, ``zara2``, ``univ``)."""
    return Path(str(resources.files("navexp.data") / "pedestrians" / DATASET_FILES[name]))


def _parse_int(text: str, where: str, what: str) -> int:
    value = float(text)
    if value != int(value):
        raise PedestrianDataError(f"{where}: {what} {text!r} is not a whole number")
    return int(value)


def _frame_index(frame: int, first: int, step: int) -> int:
    """Row of a frame: steps since the first frame, halves rounded up (one segment, one shift)."""
    return int(np.floor((frame - first) / step + 0.5))


def load_recording(path: str) -> Recording:
    """Read a recording with 4 (``frame id x y``) or 6 (``... vx vy``) columns.

    Cached per file version: an edited file is read again.

    Raises
    ------
    PedestrianDataError
        On a malformed line (wrong column count, a non-number, a fractional frame
        or id, a pedestrian twice in one frame); the message names the file and
        the line.

    Notes
    -----
    Row ``f`` of the tables is ``f * 0.4`` s after the first frame: frame numbers
    are divided by the file's frame step (its most common gap between annotated
    frames) and rounded, so a gap that is not a whole number of steps shifts what
    follows by at most 0.2 s.
    """
    stat = Path(path).stat()
    return _load_recording(str(path), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=16)
def _load_recording(path: str, mtime_ns: int, size: int) -> Recording:
    """:func:`load_recording` of one version of a file."""
    rows = []
    n_cols = None
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        line = Path(path).read_bytes()[: err.start].count(b"\n") + 1
        raise PedestrianDataError(f"{path}:{line}: not a text file ({err.reason})") from None
    for lineno, line in enumerate(text.splitlines(), start=1):
        fields = line.split()
        if not fields:
            continue
        where = f"{path}:{lineno}"
        if len(fields) not in (4, 6):
            raise PedestrianDataError(f"{where}: expected 4 or 6 columns, found {len(fields)}")
        if n_cols is None:
            n_cols = len(fields)
        elif len(fields) != n_cols:
            raise PedestrianDataError(
                f"{where}: {len(fields)} columns, earlier lines have {n_cols}"
            )
        try:
            values = [float(f) for f in fields]
        except ValueError:
            raise PedestrianDataError(f"{where}: not a number in {line.strip()!r}") from None
        if not np.isfinite(values).all():
            raise PedestrianDataError(f"{where}: non-finite value in {line.strip()!r}")
        frame = _parse_int(fields[0], where, "frame")
        pid = _parse_int(fields[1], where, "pedestrian id")
        if max(abs(values[2]), abs(values[3])) > MAX_COORDINATE:
            raise PedestrianDataError(
                f"{where}: position ({fields[2]}, {fields[3]}) lies beyond +-{MAX_COORDINATE:g} m"
            )
        rows.append((frame, pid, values[2], values[3], lineno))
    if not rows:
        raise PedestrianDataError(f"{path}:1: no data rows")
    frames = np.array([r[0] for r in rows])
    unique_frames = np.unique(frames)
    gaps = np.diff(unique_frames)
    # the frame step is the usual gap between annotated frames (6 or 10); longer gaps
    # are stretches with nobody in view, and need not be whole multiples of the step
    values, counts = np.unique(gaps, return_counts=True)  # not bincount: gaps can be huge
    step = int(values[counts.argmax()]) if len(gaps) else 1
    ids = np.unique([r[1] for r in rows])
    first = unique_frames[0]
    n_frames = _frame_index(unique_frames[-1], first, step) + 1
    table_bytes = 2 * 8 * n_frames * len(ids)
    if table_bytes > memory_limit():
        big = int(np.argmax(gaps)) + 1  # the frame after the longest gap
        lineno = next(r[4] for r in rows if r[0] == unique_frames[big])
        raise PedestrianDataError(
            f"{path}:{lineno}: frame {unique_frames[big]} comes {gaps[big - 1]} frames after the "
            f"one before; the tables would need {table_bytes / 1e9:.3g} GB (limit "
            f"{memory_limit() / 1e9:.3g} GB)"
        )
    x = np.full((n_frames, len(ids)), np.nan)
    y = np.full((n_frames, len(ids)), np.nan)
    col = {pid: c for c, pid in enumerate(ids)}
    for frame, pid, px, py, lineno in rows:
        f = _frame_index(frame, first, step)
        c = col[pid]
        if not np.isnan(x[f, c]):
            raise PedestrianDataError(
                f"{path}:{lineno}: pedestrian {pid} appears twice in frame {frame}"
            )
        x[f, c], y[f, c] = px, py
    return Recording(str(path), first + step * np.arange(n_frames), ids, x, y)


def flow_axes(rec: Recording) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors along the main walking direction and across it.

    The main direction is the principal axis of all frame-to-frame displacements.
    """
    dx = np.diff(rec.x, axis=0).ravel()
    dy = np.diff(rec.y, axis=0).ravel()
    ok = ~np.isnan(dx)
    d = np.column_stack([dx[ok], dy[ok]])
    _, vecs = np.linalg.eigh(d.T @ d)
    along = vecs[:, -1]
    return along, np.array([-along[1], along[0]])


class PedestrianScenario(Scenario):
    """A recorded scene replayed around the robot."""

    frame_dt = FRAME_DT
    goal_mode = GOAL_LEAVE

    def __init__(self, cfg: PedestrianScenarioConfig, horizon: float, robot_radius: float) -> None:
        super().__init__()
        self.cfg = cfg
        self.motion = cfg.crowd_model
        path = cfg.data_file if cfg.data_file else str(dataset_path(cfg.dataset))
        if cfg.data_file and not Path(path).is_file():
            raise ConfigError(f"scenario.data_file={path!r}: no such file")
        self.data_files = (str(Path(path).resolve()),)
        self.recording = rec = load_recording(self.data_files[0])
        self.track_x, self.track_y = rec.x, rec.y
        self.max_discs = rec.x.shape[1]
        self.size_keys = ("data_file",) if cfg.data_file else ("dataset",)
        self.horizon = horizon
        # an episode may not outlive the recording: past its end the scene is empty and
        # success would be easy, so start times leave the whole episode to come
        self.t_max = rec.duration - max(horizon, cfg.min_recording_left)
        if self.t_max < 0:
            raise ConfigError(
                f"sim.max_time={horizon!r}: episodes would outlive the recording "
                f"({rec.duration:g} s, {path}; scenario.min_recording_left="
                f"{cfg.min_recording_left!r})"
            )
        self.along, self.across = flow_axes(rec)
        pts = np.column_stack([rec.x.ravel(), rec.y.ravel()])
        pts = pts[~np.isnan(pts[:, 0])]
        u, w = pts @ self.along, pts @ self.across
        self.u_range = np.quantile(u, EXTENT_QUANTILES)
        self.w_range = np.quantile(w, EXTENT_QUANTILES)
        present = ~np.isnan(rec.x)
        self.first_frame = np.where(present.any(axis=0), present.argmax(axis=0), len(rec.frames))
        self.last_frame = len(rec.frames) - 1 - present[::-1].argmax(axis=0)
        step = np.hypot(np.diff(rec.x, axis=0), np.diff(rec.y, axis=0))  # NaN across gaps
        walked = np.isfinite(step).sum(axis=0)
        self.mean_speed = np.where(
            walked > 0, np.nansum(step, axis=0) / np.maximum(walked, 1) / FRAME_DT, 0.0
        )

    def _point(self, u: float, w: float) -> np.ndarray:
        return u * self.along + w * self.across

    def sample(self, rng: np.random.Generator) -> EpisodeSample:
        """Draw the start time, then start and target across the flow until both rules hold."""
        cfg = self.cfg
        t_max = self.t_max
        (u_lo, u_hi), (w_lo, w_hi) = self.u_range, self.w_range
        band = SIDE_BAND * (w_hi - w_lo)
        apart = 0  # draws whose start and target were far enough apart
        for _ in range(MAX_TRIES):
            t0 = float(rng.uniform(0.0, t_max))
            near, far = (w_lo, w_hi) if rng.random() < 0.5 else (w_hi, w_lo)
            sign = 1.0 if far > near else -1.0
            start = self._point(rng.uniform(u_lo, u_hi), near + sign * rng.uniform(0, band))
            target = self._point(rng.uniform(u_lo, u_hi), far - sign * rng.uniform(0, band))
            dist = float(np.hypot(*(target - start)))
            if not cfg.min_distance <= dist <= cfg.max_distance:
                continue
            apart += 1
            if self._clearance_at(t0, start) < cfg.start_clearance:
                continue
            break
        else:
            raise self._no_start(apart)
        columns = self.columns_during(t0, t0 + self.horizon)
        discs = np.zeros((len(columns), N_DISC))
        discs[:, D_RADIUS] = cfg.pedestrian_radius
        heading = float(np.arctan2(*(target - start)[::-1]))
        pose = np.array([start[0], start[1], heading, target[0], target[1]])
        if self.motion == "replay":
            return EpisodeSample(pose=pose, discs=discs, disc_group=columns, t0=t0)
        agents = self.agents_from(columns, t0)
        return EpisodeSample(
            pose=pose, discs=discs, disc_group=np.arange(len(columns)), agents=agents, t0=t0
        )

    def _no_start(self, apart: int) -> ConfigError:
        """The error when no start and target were found: it names the rule that refused
        them (their distance, the clearance at the start, or else the scene)."""
        cfg = self.cfg
        span = float(np.hypot(np.ptp(self.u_range), np.ptp(self.w_range)))
        if apart == 0:
            return ConfigError(
                f"scenario.min_distance={cfg.min_distance!r}: no start and target "
                f"{cfg.min_distance}-{cfg.max_distance} m apart across the scene in "
                f"{MAX_TRIES} draws (it spans about {span:.3g} m)"
            )
        key = (
            f"scenario.data_file={cfg.data_file!r}"
            if cfg.data_file
            else f"scenario.dataset={cfg.dataset!r}"
        )
        return ConfigError(
            f"scenario.start_clearance={cfg.start_clearance!r}: found no start that far from "
            f"every pedestrian of {key} in {MAX_TRIES} draws ({apart} had a target "
            f"{cfg.min_distance}-{cfg.max_distance} m away)"
        )

    def agents_from(self, columns: np.ndarray, t0: float) -> np.ndarray:
        """Reactive agents of the pedestrians ``columns`` for an episode starting at ``t0``:
        each enters where and when it is next recorded (at once if recorded at ``t0``),
        with its recorded velocity there, and walks at its recorded mean speed to where
        the recording last has it."""
        rec = self.recording
        agents = np.zeros((len(columns), N_AGENT))
        for k, p in enumerate(columns):
            frames = np.flatnonzero(~np.isnan(rec.x[:, p]))
            x, y, vx, vy, present = track_at(t0, FRAME_DT, rec.x, rec.y, p)
            enter = 0.0
            if not present:  # enters at its next recorded frame (never, if it has none)
                later = frames[frames * FRAME_DT >= t0 - 1e-9]
                f = later[0] if len(later) else frames[-1]
                enter = f * FRAME_DT - t0 if len(later) else np.inf
                x, y, vx, vy, _ = track_at(f * FRAME_DT, FRAME_DT, rec.x, rec.y, p)
            last = frames[-1]
            agents[k, [G_X, G_Y, G_VX, G_VY]] = x, y, vx, vy
            agents[k, [G_GOAL_X, G_GOAL_Y]] = rec.x[last, p], rec.y[last, p]
            agents[k, G_RADIUS] = self.cfg.pedestrian_radius
            agents[k, G_SPEED] = self.mean_speed[p]
            agents[k, G_ENTER] = enter
        return agents

    def columns_during(self, t_from: float, t_to: float) -> np.ndarray:
        """Pedestrians (columns) recorded at some time in ``[t_from, t_to]``."""
        f_from = int(np.floor(t_from / FRAME_DT))
        f_to = int(np.ceil(t_to / FRAME_DT))
        keep = (self.last_frame >= f_from) & (self.first_frame <= f_to)
        return np.flatnonzero(keep).astype(np.int64)

    def positions_at(self, t: float) -> np.ndarray:
        """Positions (P, 2) of all pedestrians at time ``t`` (NaN where absent), interpolated."""
        n = self.track_x.shape[1]
        cols = np.arange(n, dtype=np.int64)
        ox, oy, ovx, ovy, orad = (np.empty(n) for _ in range(5))
        replay_tracks(t, FRAME_DT, self.track_x, self.track_y, cols, n, 1.0, ox, oy, ovx, ovy, orad)
        return np.column_stack([ox, oy])

    def _clearance_at(self, t: float, point: np.ndarray) -> float:
        xy = self.positions_at(t)
        ok = ~np.isnan(xy[:, 0])
        if not ok.any():
            return np.inf
        return float((np.hypot(*(xy[ok] - point).T) - self.cfg.pedestrian_radius).min())
