"""CrowdNav's crossing scenarios: ``circle_crossing`` and ``square_crossing``.

As CrowdNav's ``crowd_sim.py`` generates them (``generate_circle_crossing_human``,
``generate_square_crossing_human``): the robot starts at ``(0, -R)`` heading
pi/2 for the target ``(0, R)``; each human in turn is drawn until its start is
at least the two radii plus ``discomfort_dist`` from every earlier agent's
(the robot's included) start and goal (circle) or its start from their starts
and its goal from their goals (square). Humans start at rest and stop at their
goals.
"""

from __future__ import annotations

import math

import numpy as np

from navexp.config.scenarios import CrossingScenarioConfig
from navexp.errors import ConfigError
from navexp.kernels.records import (
    D_RADIUS,
    G_GOAL_X,
    G_GOAL_Y,
    G_RADIUS,
    G_SPEED,
    G_X,
    G_Y,
    GOAL_STOP,
    N_AGENT,
    N_DISC,
)
from navexp.scenarios.base import EpisodeSample, Scenario

MAX_TRIES = 10_000  # draws of one human before its scene is drawn again
MAX_SCENES = 20  # scenes drawn before the crowd is called too dense for the region


class _NoRoom(Exception):
    """A human found no free start in ``MAX_TRIES`` draws: the scene is drawn again."""

    def __init__(self, placed: int) -> None:
        super().__init__(placed)
        self.placed = placed


class CrossingScenario(Scenario):
    """Humans crossing the robot's path (CrowdNav's definitions)."""

    goal_mode = GOAL_STOP

    def __init__(self, cfg: CrossingScenarioConfig, horizon: float, robot_radius: float) -> None:
        super().__init__()
        self.cfg = cfg
        self.motion = cfg.crowd_model
        self.robot_radius = robot_radius
        extent = max(cfg.circle_radius + self.noise(cfg), 0.5 * cfg.square_width)
        self.bounds = (-extent, extent, -extent, extent)
        self.max_discs = cfg.humans
        self.size_keys = ("humans",)
        r = cfg.circle_radius
        self.pose = np.array([0.0, -r, 0.5 * math.pi, 0.0, r])
        fit = self.room()
        if cfg.humans > fit:
            raise self._too_crowded(fit, f"by area at most {fit} fit")

    @staticmethod
    def noise(cfg: CrossingScenarioConfig) -> float:
        """Half-width of the start noise, m (``start_noise_rule``: fixed, or times the
        humans' preferred speed as CrowdNav's)."""
        return cfg.start_noise * (cfg.human_speed if cfg.start_noise_rule == "speed" else 1.0)

    def _redraw(self, draw, ok, placed: int) -> tuple[float, float]:
        """``draw()`` until ``ok(point)``; :class:`_NoRoom` after ``MAX_TRIES`` draws
        (``placed`` humans are already in)."""
        for _ in range(MAX_TRIES):
            point = draw()
            if ok(point):
                return point
        raise _NoRoom(placed)

    def room(self) -> int:
        """The most humans the region can hold by area: discs of radius ``human_radius +
        discomfort_dist / 2`` around the starts are disjoint and lie within the region
        the starts are drawn from, grown by that radius (with, on the circle, the
        robot's start and its own disc). A packing bound: more never fit."""
        cfg = self.cfg
        rho = cfg.human_radius + 0.5 * cfg.discomfort_dist
        if cfg.name == "circle_crossing":
            robot = self.robot_radius + 0.5 * cfg.discomfort_dist
            reach = math.sqrt(2.0) * self.noise(cfg) + max(rho, robot)
            r = cfg.circle_radius
            area = math.pi * ((r + reach) ** 2 - max(r - reach, 0.0) ** 2)
            area -= math.pi * robot**2
        else:
            area = (cfg.square_width + 2.0 * rho) ** 2
        return max(int(area / (math.pi * rho * rho)), 0)

    def _too_crowded(self, placed: int, why: str | None = None) -> ConfigError:
        """No room for another human: with none placed yet the region itself is too small
        for one beside the robot's start and target, and its size is blamed; else the
        count, with the region's size and how many did fit."""
        cfg = self.cfg
        key = "circle_radius" if cfg.name == "circle_crossing" else "square_width"
        region = f"scenario.{key}={getattr(cfg, key)!r}"
        draws = f"no free start after {MAX_TRIES} draws, in {MAX_SCENES} scenes"
        if placed == 0:
            return ConfigError(
                f"{region}: no room for one human of radius {cfg.human_radius} m "
                f"{cfg.discomfort_dist} m from the robot's start and target in {cfg.name} "
                f"({why or draws})"
            )
        return ConfigError(
            f"scenario.humans={cfg.humans}: no room for that many humans of radius "
            f"{cfg.human_radius} m {cfg.discomfort_dist} m apart in {cfg.name} with {region} "
            f"({why or f'{placed} fitted; {draws}'})"
        )

    def sample(self, rng: np.random.Generator) -> EpisodeSample:
        """One scene (:meth:`scene`); a scene in which a human finds no free start within
        ``MAX_TRIES`` draws is drawn again, from where the episode's generator stands (so
        the same episode always gets the same scene), at most ``MAX_SCENES`` times. The
        redraws are recorded (``scene_redraws``)."""
        most = 0
        for redraws in range(MAX_SCENES):
            try:
                sample = self.scene(rng)
            except _NoRoom as err:
                most = max(most, err.placed)
                continue
            sample.redraws = redraws
            return sample
        raise self._too_crowded(most)

    def scene(self, rng: np.random.Generator) -> EpisodeSample:
        """Draw the humans one by one (CrowdNav's order and rejection rule)."""
        cfg = self.cfg
        r = cfg.circle_radius
        starts = [(0.0, -r, self.robot_radius)]  # the robot's start, goal and radius
        goals = [(0.0, r, self.robot_radius)]
        half = 0.5 * cfg.square_width

        def apart(point, others) -> bool:
            return all(
                math.hypot(point[0] - x, point[1] - y)
                >= cfg.human_radius + radius + cfg.discomfort_dist
                for x, y, radius in others
            )

        noise = self.noise(cfg)

        def on_circle():
            angle = rng.random() * 2.0 * math.pi
            noise_x, noise_y = (rng.random() - 0.5, rng.random() - 0.5)
            return (
                r * math.cos(angle) + 2.0 * noise * noise_x,
                r * math.sin(angle) + 2.0 * noise * noise_y,
            )

        agents = np.zeros((cfg.humans, N_AGENT))
        for i in range(cfg.humans):
            if cfg.name == "circle_crossing":
                start = self._redraw(on_circle, lambda p: apart(p, starts + goals), i)
                goal = (-start[0], -start[1])
            else:
                sign = -1.0 if rng.random() > 0.5 else 1.0
                start = self._redraw(
                    lambda s=sign: (
                        rng.random() * half * s,
                        (rng.random() - 0.5) * cfg.square_width,
                    ),
                    lambda p: apart(p, starts),
                    i,
                )
                goal = self._redraw(
                    lambda s=sign: (
                        -rng.random() * half * s,
                        (rng.random() - 0.5) * cfg.square_width,
                    ),
                    lambda p: apart(p, goals),
                    i,
                )
            starts.append((*start, cfg.human_radius))
            goals.append((*goal, cfg.human_radius))
            agents[i, [G_X, G_Y, G_GOAL_X, G_GOAL_Y]] = (*start, *goal)
        agents[:, G_RADIUS] = cfg.human_radius
        agents[:, G_SPEED] = cfg.human_speed
        discs = np.zeros((cfg.humans, N_DISC))
        discs[:, D_RADIUS] = cfg.human_radius
        return EpisodeSample(
            pose=self.pose.copy(),
            discs=discs,
            disc_group=np.arange(cfg.humans, dtype=np.int64),
            agents=agents,
        )
