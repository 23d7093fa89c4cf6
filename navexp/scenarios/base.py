"""What every scenario provides: the episode sample and the scenario's fixed data."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from navexp.kernels.records import GOAL_STOP, N_AGENT, N_ANCHOR, N_DISC, N_POSE


@dataclass
class EpisodeSample:
    """Initial state of one episode.

    Attributes
    ----------
    pose : ndarray, shape (N_POSE,)
        Start ``x, y, theta`` and target ``x, y`` (m, rad).
    anchors : ndarray, shape (A, N_ANCHOR)
        Moving anchors ``x, y, vx, vy`` (linear motion); empty for replay.
    discs : ndarray, shape (D, N_DISC)
        Per disc: offset from its anchor, jitter amplitude, frequency, phase, radius.
    disc_group : ndarray of int, shape (D,)
        Anchor of each disc (linear motion) or track column (replay); discs of
        one obstacle are consecutive.
    walls : ndarray, shape (W, 4)
        Static segments ``x0, y0, x1, y1``, m.
    t0 : float
        Start time in the recording, s (replay only).
    agents : ndarray, shape (N, N_AGENT)
        Reactive crowds: each agent's start, velocity, goal, radius, preferred speed
        and entry time (columns ``G_*`` of :mod:`navexp.kernels.records`); agent ``i``
        is disc ``i``.
    redraws : int
        Scenes drawn again before this one (the ``scene_redraws`` column).
    """

    pose: np.ndarray
    anchors: np.ndarray = field(default_factory=lambda: np.zeros((0, N_ANCHOR)))
    discs: np.ndarray = field(default_factory=lambda: np.zeros((0, N_DISC)))
    disc_group: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    walls: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    t0: float = 0.0
    agents: np.ndarray = field(default_factory=lambda: np.zeros((0, N_AGENT)))
    redraws: int = 0

    def __post_init__(self) -> None:
        assert self.pose.shape == (N_POSE,)


class Scenario:
    """Base class: fixed data of a scenario and its per-episode sampler.

    Attributes
    ----------
    motion : str
        The crowd model that moves its obstacles (a key of
        :data:`navexp.registry.CROWD_MODELS`: the config's ``crowd_model``).
    goal_mode : int
        What a reactive agent does at its goal (``GOAL_*`` of
        :mod:`navexp.kernels.records`).
    bounds : tuple of float
        ``(x_min, x_max, y_min, y_max)``: anchors reflect off these edges, m.
    track_x, track_y : ndarray, shape (F, P)
        Recorded positions (replay), NaN where absent; (1, 1) otherwise.
    frame_dt : float
        Seconds between recorded frames (replay).
    data_files : tuple of str
        Files whose contents the episodes depend on (part of a part's fingerprint).
    max_discs : int
        The most discs an episode can hold (for memory estimates).
    size_keys : tuple of str
        The scenario keys that set ``max_discs`` (named when it is too large).
    """

    motion = "linear"
    goal_mode = GOAL_STOP
    frame_dt = 0.4
    data_files: tuple[str, ...] = ()
    max_discs = 0
    size_keys: tuple[str, ...] = ()

    def __init__(self) -> None:
        self.bounds = (0.0, 0.0, 0.0, 0.0)
        self.track_x = np.full((1, 1), np.nan)
        self.track_y = np.full((1, 1), np.nan)

    def sample(self, rng: np.random.Generator) -> EpisodeSample:
        """Draw one episode's initial state."""
        raise NotImplementedError

    def sample_many(self, streams: np.ndarray, wall_spacing: float) -> tuple | None:
        """The episodes whose generators start at the PCG64 ``streams`` (E, 4) drawn all at
        once, exactly as :meth:`sample` draws each: ``(poses, crowd, redraws)``, the
        poses (E, N_POSE), the :class:`~navexp.kernels.records.CrowdInputs` (walls
        sampled every ``wall_spacing`` m) and the redraws (E,). None: draw them one by
        one with :meth:`sample` (the default, and where a scene needs what only it does)."""
        return None
