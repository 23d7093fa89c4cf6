"""Synthetic crowds: independent discs (``crowd``) or
groups of discs moving together with a jittering shape (``groups``).

The robot starts at the origin heading at the target ``(L, 0)``; obstacles fill
``[0, L] x [-W/2, W/2]`` at ``density`` obstacles per m^2 and reflect off its edges.
"""

from __future__ import annotations

import math

import numpy as np

from navexp.config.scenarios import ScenarioConfig
from navexp.errors import ConfigError
from navexp.kernels.records import (
    D_AMP,
    D_FREQ,
    D_OFF_X,
    D_OFF_Y,
    D_PHASE,
    D_RADIUS,
    G_GOAL_X,
    G_GOAL_Y,
    G_RADIUS,
    G_SPEED,
    G_VX,
    G_VY,
    G_X,
    G_Y,
    GOAL_REDRAW,
    N_AGENT,
    N_ANCHOR,
    N_DISC,
    padded_crowd,
)
from navexp.scenarios.base import EpisodeSample, Scenario
from navexp.scenarios.crowd_draws import draw_crowds
from navexp.scenarios.group_draws import draw_members, place_groups
from navexp.scenarios.placement import BLOCK, CrowdTooDense, place_bodies
from navexp.scenarios.walls import wall_discs, wall_segments

PACKING = math.pi / (2 * math.sqrt(3))  # densest packing of equal discs in the plane


def initial_offsets(discs: np.ndarray) -> np.ndarray:
    """Offsets of discs (..., N_DISC) from their anchor at ``t = 0`` (offset plus
    jitter), shape (..., 2)."""
    amp = discs[..., D_AMP]
    phase = discs[..., D_PHASE]
    offsets = np.empty(discs.shape[:-1] + (2,))
    offsets[..., 0] = discs[..., D_OFF_X] + amp * np.cos(phase)
    offsets[..., 1] = discs[..., D_OFF_Y] + amp * np.sin(phase)
    return offsets


def moving_anchors(centres: np.ndarray, speed: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Anchors ``x, y, vx, vy`` (..., N_ANCHOR) at ``centres`` (..., 2), moving at ``speed``
    along ``heading``."""
    anchors = np.empty(speed.shape + (N_ANCHOR,))
    anchors[..., :2] = centres
    anchors[..., 2] = speed * np.cos(heading)
    anchors[..., 3] = speed * np.sin(heading)
    return anchors


def walkers(
    centres: np.ndarray, goals: np.ndarray, speed: np.ndarray, radius: np.ndarray
) -> np.ndarray:
    """Reactive agents (..., N_AGENT): each disc walks at its sampled speed to its goal
    drawn uniformly in the region (the kernel draws the next ones on arrival)."""
    to_goal = goals - centres
    dist = np.maximum(np.hypot(to_goal[..., 0], to_goal[..., 1]), 1e-12)
    agents = np.zeros(speed.shape + (N_AGENT,))
    agents[..., [G_X, G_Y]] = centres
    agents[..., [G_VX, G_VY]] = to_goal * (speed / dist)[..., None]
    agents[..., [G_GOAL_X, G_GOAL_Y]] = goals
    agents[..., G_RADIUS] = radius
    agents[..., G_SPEED] = speed
    return agents


class CrowdScenario(Scenario):
    """Independent moving discs."""

    goal_mode = GOAL_REDRAW

    def __init__(self, cfg: ScenarioConfig, horizon: float, robot_radius: float) -> None:
        super().__init__()
        self.cfg = cfg
        self.motion = cfg.crowd_model
        self.bounds = (0.0, cfg.length, -0.5 * cfg.width, 0.5 * cfg.width)
        self.count = int(round(cfg.density * cfg.length * cfg.width))
        disc_area = math.pi * cfg.radius_min**2  # 0.0 for radii below 1e-162 m
        fits = PACKING * cfg.length * cfg.width / disc_area if disc_area > 0 else math.inf
        if self.count > fits:  # fail at once: rejection placement would search for minutes
            raise ConfigError(
                f"scenario.density={cfg.density!r}: {self.count} obstacles of radius >= "
                f"{cfg.radius_min} m cannot fit in the {cfg.length} x {cfg.width} m region "
                f"(at most {int(fits)}, density {fits / (cfg.length * cfg.width):.3g} per m^2)"
            )
        self.max_discs = self.count * (cfg.group_size_max if cfg.name == "groups" else 1)
        self.size_keys = ("density", "length", "width") + (
            ("group_size_max",) if cfg.name == "groups" else ()
        )
        self.walls = wall_segments(cfg.walls, cfg.length, cfg.width, cfg.radius_max)
        self.pose = np.array([0.0, 0.0, 0.0, cfg.length, 0.0])
        self.keep_out = self.pose[[0, 1, 3, 4]].reshape(2, 2)  # start and target

    def bodies(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """The discs of all obstacles, rows as in ``EpisodeSample.discs`` (offsets from their
        obstacle's centre, one obstacle's discs consecutive), and each obstacle's disc count."""
        cfg = self.cfg
        discs = np.zeros((self.count, N_DISC))
        discs[:, D_RADIUS] = rng.uniform(cfg.radius_min, cfg.radius_max, self.count)
        return discs, np.ones(self.count, dtype=np.int64)

    def sample(self, rng: np.random.Generator) -> EpisodeSample:
        """Draw obstacle shapes, then positions without overlaps, then velocities."""
        cfg = self.cfg
        discs, sizes = self.bodies(rng)
        start = np.zeros(len(sizes) + 1, dtype=np.int64)
        np.cumsum(sizes, out=start[1:])
        try:
            centres = place_bodies(
                rng,
                initial_offsets(discs),
                discs[:, D_RADIUS],
                start,
                self.bounds,
                self.keep_out,
                cfg.start_clearance,
            )
        except CrowdTooDense as err:
            reached = err.placed / (cfg.length * cfg.width)
            if cfg.start_clearance > 0 and self._fits_without_clearance(discs, start):
                raise ConfigError(
                    f"scenario.start_clearance={cfg.start_clearance!r}: keeps too much of the "
                    f"region free; placed {err.placed} of {err.wanted} obstacles"
                ) from None
            raise ConfigError(
                f"scenario.density={cfg.density!r}: too dense to place without overlaps; "
                f"placed {err.placed} of {err.wanted} obstacles (density {reached:.3g} per m^2)"
            ) from None
        n = len(sizes)
        speed = rng.uniform(0.0, cfg.obstacle_speed_max, n)
        heading = rng.uniform(-np.pi, np.pi, n)
        group = np.repeat(np.arange(n, dtype=np.int64), sizes)
        sample = EpisodeSample(
            pose=self.pose.copy(),
            anchors=moving_anchors(centres, speed, heading),
            discs=discs,
            disc_group=group,
            walls=self.walls,
        )
        if self.motion != "linear":  # drawn after the linear crowd's draws, which stay as they were
            x_min, x_max, y_min, y_max = self.bounds
            goals = np.column_stack([rng.uniform(x_min, x_max, n), rng.uniform(y_min, y_max, n)])
            sample.agents = walkers(centres, goals, speed, discs[:, D_RADIUS])
        return sample

    def sample_many(self, streams: np.ndarray, wall_spacing: float) -> tuple | None:
        """All episodes at once (:mod:`navexp.scenarios.crowd_draws`), for crowds of one
        disc per obstacle and at most ``placement.BLOCK`` of them (see
        :meth:`Scenario.sample_many`); None where a body found no place, so that
        :meth:`sample` names what failed."""
        cfg = self.cfg
        if self.count > BLOCK:
            return None
        low, high = float(cfg.radius_min), float(cfg.radius_max)
        radii, speed, heading, centres, goals, placed = draw_crowds(
            streams,
            self.count,
            (low, high - low),
            tuple(float(b) for b in self.bounds),
            self.keep_out,
            float(cfg.start_clearance),
            (0.0, float(cfg.obstacle_speed_max) - 0.0),
            (-np.pi, np.pi - -np.pi),
            self.motion != "linear",
        )
        if not placed.all():
            return None
        discs = np.zeros(radii.shape + (N_DISC,))
        discs[..., D_RADIUS] = radii
        sizes = np.ones(radii.shape, dtype=np.int64)
        drawn = self._chunk(discs, sizes, moving_anchors(centres, speed, heading), wall_spacing)
        if self.motion != "linear":
            n = radii.shape[1]
            drawn[1].agents[:, :n] = walkers(centres, goals, speed, radii)
        return drawn

    def _chunk(
        self, discs: np.ndarray, sizes: np.ndarray, anchors: np.ndarray, wall_spacing: float
    ) -> tuple:
        """``sample_many``'s result from the chunk's discs (E, D, N_DISC), each episode's
        bodies' disc counts (E, n) and the bodies' anchors (E, n, N_ANCHOR), padded as
        ``navexp.sim.chunk.stack_samples`` pads the episodes' samples."""
        episodes, n = sizes.shape
        members = sizes.sum(axis=1)
        width = int(members.max(initial=0))
        wall_points = wall_discs(self.walls, wall_spacing)
        crowd = padded_crowd(
            episodes, n, width, len(self.walls), len(wall_points), self.track_x, self.track_y
        )
        crowd.counts[:] = (n, 0, len(self.walls), len(wall_points))
        crowd.counts[:, 1] = members
        crowd.anchors[:, :n] = anchors
        crowd.discs[:, :width] = discs[:, :width]
        inside = np.arange(width) < members[:, None]  # each episode's discs, in order
        groups = np.repeat(np.tile(np.arange(n), episodes), sizes.ravel())
        crowd.disc_group[:, :width][inside] = groups
        crowd.walls[:, : len(self.walls)] = self.walls
        crowd.wall_discs[:, : len(wall_points)] = wall_points
        poses = np.tile(self.pose, (episodes, 1))
        return poses, crowd, np.zeros(episodes, dtype=np.int64)

    def _fits_without_clearance(self, discs: np.ndarray, start: np.ndarray) -> bool:
        """Whether the bodies can be placed with no start clearance (to blame the right key)."""
        try:
            place_bodies(
                np.random.default_rng(0),
                initial_offsets(discs),
                discs[:, D_RADIUS],
                start,
                self.bounds,
                np.zeros((0, 2)),
                0.0,
            )
        except CrowdTooDense:
            return False
        return True


class GroupsScenario(CrowdScenario):
    """Groups of 2-6 discs moving together; each member jitters on a small circle,
    so the group is one non-convex obstacle whose shape changes over time."""

    def sample_many(self, streams: np.ndarray, wall_spacing: float) -> tuple | None:
        """All episodes at once (:mod:`navexp.scenarios.group_draws`), for at most
        ``placement.BLOCK`` groups; None where a group found no place (see
        :meth:`CrowdScenario.sample_many`)."""
        cfg = self.cfg
        if self.count > BLOCK:
            return None
        r_low, r_high = float(cfg.radius_min), float(cfg.radius_max)
        lows = np.array([-np.pi, 0.0, 0.5, 0.5, -np.pi, r_low])  # as bodies() draws them
        spans = np.array([np.pi - -np.pi, 1.0 - 0.0, 1.0 - 0.5, 1.5 - 0.5, np.pi - -np.pi])
        spans = np.append(spans, r_high - r_low)
        sizes, draws, states = draw_members(
            streams,
            self.count,
            int(cfg.group_size_min),
            int(cfg.group_size_max) - int(cfg.group_size_min),
            int(cfg.group_size_max),
            lows,
            spans,
        )
        angle, spread, amplitude, frequency, phase, radius = draws.transpose(1, 0, 2)
        discs = np.zeros(radius.shape + (N_DISC,))
        dist = cfg.group_spread * np.sqrt(spread)
        discs[..., D_OFF_X] = dist * np.cos(angle)
        discs[..., D_OFF_Y] = dist * np.sin(angle)
        discs[..., D_AMP] = cfg.jitter_amplitude * amplitude
        discs[..., D_FREQ] = cfg.jitter_frequency * frequency
        discs[..., D_PHASE] = phase
        discs[..., D_RADIUS] = radius
        centres, speed, heading, placed = place_groups(
            states,
            sizes,
            initial_offsets(discs),
            np.ascontiguousarray(radius),
            tuple(float(b) for b in self.bounds),
            self.keep_out,
            float(cfg.start_clearance),
            (0.0, float(cfg.obstacle_speed_max) - 0.0),
            (-np.pi, np.pi - -np.pi),
        )
        if not placed.all():
            return None
        return self._chunk(discs, sizes, moving_anchors(centres, speed, heading), wall_spacing)

    def bodies(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Member discs of each group with their offsets and jitter, and each group's size."""
        cfg = self.cfg
        bodies = []
        for _ in range(self.count):
            size = int(rng.integers(cfg.group_size_min, cfg.group_size_max + 1))
            discs = np.zeros((size, N_DISC))
            angle = rng.uniform(-np.pi, np.pi, size)
            dist = cfg.group_spread * np.sqrt(rng.uniform(0.0, 1.0, size))
            discs[:, D_OFF_X] = dist * np.cos(angle)
            discs[:, D_OFF_Y] = dist * np.sin(angle)
            discs[:, D_AMP] = cfg.jitter_amplitude * rng.uniform(0.5, 1.0, size)
            discs[:, D_FREQ] = cfg.jitter_frequency * rng.uniform(0.5, 1.5, size)
            discs[:, D_PHASE] = rng.uniform(-np.pi, np.pi, size)
            discs[:, D_RADIUS] = rng.uniform(cfg.radius_min, cfg.radius_max, size)
            bodies.append(discs)
        sizes = np.array([len(b) for b in bodies], dtype=np.int64)
        return (np.vstack(bodies) if bodies else np.zeros((0, N_DISC))), sizes
