"""Typed configuration of the scenarios and their crowd models.

Every scenario config holds the crowd-model keys (:class:`CrowdModelKeys`):
``crowd_model`` picks how its crowd moves (a crowd model of the
registry that applies to the scenario), ``robot_visible`` whether a
reactive crowd sees the robot, and the parameters of ORCA (``orca_*``) and of
the social force model (``sf_*``). Defaults: CrowdNav's ORCA settings
(``neighbor_dist`` 10 m, ``max_neighbors`` 10, ``time_horizon`` 5 s, no safety
space) and PySocialForce 1.1's default force set. Which sampler a scenario name
uses and which crowd models apply to it is the registry's (:mod:`navexp.registry`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from navexp.config.rules import ConfigGroup, bounds, require, require_order

WALL_LAYOUTS = ("none", "corridor")
"""Static walls of the synthetic scenarios (:mod:`navexp.scenarios.walls`)."""
DATASET_FILES = {
    "eth": "biwi_eth.txt",
    "hotel": "biwi_hotel.txt",
    "zara1": "crowds_zara01.txt",
    "zara2": "crowds_zara02.txt",
    "univ": "students001.txt",
}
"""The recorded crowds shipped in ``navexp/data/pedestrians`` (ETH/UCY), by name."""
START_NOISE_RULES = ("fixed", "speed")
"""circle_crossing's start noise: ``fixed``, uniform in +-``start_noise`` m; ``speed``,
CrowdNav's, uniform in +-``start_noise`` times ``human_speed`` (its 0.5 v_pref)."""
ORCA_GOAL_APPROACHES = ("one_period", "crowdnav")
"""ORCA's preferred velocity: ``one_period``, the preferred speed towards the goal until it
is reached within a period; ``crowdnav``, CrowdNav's ``goal - position``, scaled to unit
length only when longer than 1 m (so agents slow down within 1 m of their goals)."""
ROBOT_VELOCITY_RULES = ("sample", "last_period")
"""The robot's velocity as a reactive crowd sees it: ``sample``, its velocity at the
sample (the Dubins car's ``V (cos theta, sin theta)``; a holonomic robot's command of
the period that just ended); ``last_period``, CrowdNav's (its last action's velocity),
the robot's displacement over the period that just ended divided by ``dt``, zero
before its first period."""
REACTIVE_MODELS = ("orca", "social_force")
SF_MIN_RELAXATION = 1e-6  # s; with SF_MAX_FACTOR it bounds every social-force term
SF_MAX_FACTOR = 1e6  # far above PySocialForce's defaults (5.1, 10, 2)
SF_MAX_WALL_EXPONENT = 500  # the wall term's exp(-gap / sigma) has gap >= -radius


@dataclass(frozen=True)
class CrowdModelKeys(ConfigGroup):
    """The crowd-model keys every scenario config has (units m, s)."""

    crowd_model: str = "linear"  # how the crowd moves: see the registry for what applies
    robot_visible: bool = False  # reactive crowds avoid the robot (CrowdNav's "visible")
    robot_velocity_rule: str = "sample"  # the robot's velocity they see: sample | last_period
    orca_neighbor_dist: float = 10.0  # m, ORCA: neighbours considered within this
    orca_max_neighbors: int = 10  # ORCA: at most this many, nearest first
    orca_time_horizon: float = 5.0  # s, ORCA: horizon of the avoidance half-planes
    orca_safety_space: float = 0.0  # m, ORCA: added to every radius it sees
    orca_radius_buffer: float = 0.0  # m, ORCA: added too (CrowdNav hard-codes 0.01)
    orca_goal_approach: str = "one_period"  # ORCA near the goal: one_period | crowdnav
    sf_relaxation_time: float = 0.5  # s, social force: tau of the goal term
    sf_social_factor: float = 5.1  # social force: factor of the agent-agent term
    sf_lambda_importance: float = 2.0  # social force: weight of the relative velocity
    sf_gamma: float = 0.35  # social force: B = gamma |D|
    sf_n: float = 2.0  # social force: angular decay of the sideways term
    sf_n_prime: float = 3.0  # social force: angular decay of the velocity term
    sf_obstacle_factor: float = 10.0  # social force: factor of the wall term
    sf_obstacle_sigma: float = 0.2  # m, social force: length scale of the wall term
    sf_obstacle_threshold: float = 3.0  # m, social force: wall points farther are ignored
    sf_max_speed_multiplier: float = 1.3  # social force: speed cap / preferred speed
    sf_wrap_angle: bool = True  # social force: wrap theta (false: PySocialForce's unwrapped)

    def check_crowd_model(self) -> None:
        """The crowd model's parameters are valid (that it exists and applies to this
        scenario is checked against the registry, :func:`navexp.run_config.validate`)."""
        bounds("scenario", self, orca_neighbor_dist="> 0", orca_max_neighbors=">= 1")
        bounds("scenario", self, orca_time_horizon="> 0", orca_safety_space=">= 0")
        bounds("scenario", self, orca_radius_buffer=">= 0")
        rules = ROBOT_VELOCITY_RULES
        require(
            self.robot_velocity_rule in rules,
            "scenario.robot_velocity_rule",
            self.robot_velocity_rule,
            f"one of {rules}",
        )
        approaches = ORCA_GOAL_APPROACHES
        require(
            self.orca_goal_approach in approaches,
            "scenario.orca_goal_approach",
            self.orca_goal_approach,
            f"one of {approaches}",
        )
        # the force terms stay finite (no overflow to a frozen or NaN crowd) within these
        most = f"<= {SF_MAX_FACTOR:g}"
        bounds(
            "scenario",
            self,
            sf_relaxation_time=f">= {SF_MIN_RELAXATION:g}",
            sf_social_factor=(">= 0", most),
            sf_lambda_importance=(">= 0", most),
        )
        bounds(
            "scenario",
            self,
            sf_gamma="> 0",
            sf_n="> 0",
            sf_n_prime="> 0",
            sf_obstacle_factor=(">= 0", most),
        )
        bounds("scenario", self, sf_obstacle_sigma="> 0", sf_obstacle_threshold=">= 0")
        bounds("scenario", self, sf_max_speed_multiplier="> 0")


CROWD_MODEL_FIELDS = tuple(f.name for f in fields(CrowdModelKeys))
"""Keys that say how the crowd moves, not where it starts: not part of the episode
seeds, so that every crowd model of a scenario starts from the same states."""
NOT_IN_SEEDS = (*CROWD_MODEL_FIELDS, "start_noise_rule")
"""Scenario keys left out of the episode seeds: the crowd model's, and rules that scale
the same random draws differently (so that both rules see paired scenes)."""


@dataclass(frozen=True)
class ScenarioConfig(CrowdModelKeys):
    """A synthetic crowd in the region [0, length] x [-width/2, width/2].

    ``name`` selects the sampler: ``crowd`` (independent discs) or ``groups``
    (obstacles of several discs moving together with a jittering shape). With a
    reactive ``crowd_model`` each disc of ``crowd`` walks to a goal drawn in the
    region (redrawn on arrival) at its sampled speed.
    """

    name: str = "crowd"
    density: float = 0.05  # 1/m^2, obstacles per m^2 of the region
    obstacle_speed_max: float = 0.5  # m/s, speeds uniform in [0, this]
    radius_min: float = 0.25  # m, obstacle radii uniform in [radius_min, radius_max]
    radius_max: float = 0.5  # m
    length: float = 20.0  # L, m, target at (L, 0)
    width: float = 16.0  # W, m
    target_radius: float = 0.5  # R_T, m
    start_clearance: float = 1.5  # m, free disc around start and target (d_safe + 1)
    walls: str = "none"  # static walls: none | corridor (y = +-width/2)
    group_size_min: int = 2  # groups: members per group, uniform in [min, max]
    group_size_max: int = 6  # groups: at most this many discs
    group_spread: float = 0.6  # m, groups: members' offsets from the group centre
    jitter_amplitude: float = 0.15  # m, groups: amplitude of each member's jitter
    jitter_frequency: float = 1.0  # rad/s, groups: mean angular frequency of the jitter

    def check(self, run: Any) -> None:
        bounds("scenario", self, target_radius="> 0", start_clearance=">= 0", density=">= 0")
        bounds("scenario", self, obstacle_speed_max=">= 0", radius_min="> 0")
        require_order("scenario", "radius_min", "radius_max", self)
        bounds("scenario", self, length="> 0", width="> 0")
        require(self.walls in WALL_LAYOUTS, "scenario.walls", self.walls, f"one of {WALL_LAYOUTS}")
        bounds("scenario", self, group_size_min=">= 1")
        require_order("scenario", "group_size_min", "group_size_max", self)
        bounds("scenario", self, group_spread=">= 0", jitter_amplitude=">= 0")
        self.check_crowd_model()
        require(
            self.walls == "none" or self.crowd_model != "orca",
            "scenario.walls",
            self.walls,
            "none with crowd_model=orca (RVO2's static obstacles are not modelled)",
        )
        least = self.radius_max / SF_MAX_WALL_EXPONENT  # exp(radius / sigma) stays finite
        require(
            self.walls == "none"
            or self.crowd_model != "social_force"
            or self.sf_obstacle_sigma >= least,
            "scenario.sf_obstacle_sigma",
            self.sf_obstacle_sigma,
            f">= scenario.radius_max / {SF_MAX_WALL_EXPONENT} ({least:.3g}) with walls",
        )


@dataclass(frozen=True)
class PedestrianScenarioConfig(CrowdModelKeys):
    """Recorded pedestrians (ETH/UCY): replayed as moving discs, or, with a reactive
    ``crowd_model``, each entering where and when recorded and walking to where the
    recording lost it, at its recorded mean speed."""

    name: str = "pedestrians"
    crowd_model: str = "replay"
    dataset: str = "eth"  # eth | hotel | zara1 | zara2 | univ
    data_file: str | None = None  # path to another file in the same format
    pedestrian_radius: float = 0.25  # m
    target_radius: float = 0.5  # R_T, m
    min_distance: float = 8.0  # m, start-to-target distance lower bound
    max_distance: float = 15.0  # m, upper bound
    start_clearance: float = 0.5  # m, starts closer than this to a pedestrian are resampled
    min_recording_left: float = 30.0  # s, start times leave at least this much recording

    def check(self, run: Any) -> None:
        bounds("scenario", self, target_radius="> 0")
        require(
            self.data_file is None or self.data_file.strip() != "",
            "scenario.data_file",
            self.data_file,
            "a file's path, or null for scenario.dataset",
        )
        require(
            self.data_file is not None or self.dataset in DATASET_FILES,
            "scenario.dataset",
            self.dataset,
            f"one of {tuple(DATASET_FILES)}",
        )
        bounds(
            "scenario", self, pedestrian_radius="> 0", min_distance="> 0", start_clearance=">= 0"
        )
        require_order("scenario", "min_distance", "max_distance", self)
        self.check_crowd_model()


@dataclass(frozen=True)
class CrossingScenarioConfig(CrowdModelKeys):
    """CrowdNav's crossing scenarios (Chen, Liu, Kreiss & Alahi, ICRA 2019): ``humans``
    agents cross between the robot's start ``(0, -circle_radius)`` (heading pi/2) and
    its target ``(0, circle_radius)``.

    ``circle_crossing``: starts on the circle of radius ``circle_radius`` plus
    uniform noise of +-``start_noise`` in x and y, goals at the opposite points.
    ``square_crossing``: starts with ``|x| <= square_width / 2`` on a random side and
    ``|y| <= square_width / 2``, goals on the other side. A start (or goal) closer
    than the two radii plus ``discomfort_dist`` to another agent's is redrawn.
    """

    name: str = "circle_crossing"
    crowd_model: str = "orca"
    humans: int = 5  # agents crossing
    circle_radius: float = 4.0  # m
    start_noise: float = 0.5  # m, circle_crossing: uniform noise on starts, x and y
    start_noise_rule: str = "fixed"  # fixed: +-start_noise m | speed: +-start_noise * human_speed s
    square_width: float = 10.0  # m, square_crossing
    human_radius: float = 0.3  # m
    human_speed: float = 1.0  # m/s, preferred speed
    discomfort_dist: float = 0.2  # m, extra spacing of starts and goals
    target_radius: float = 0.5  # R_T, m (experiment=crowdnav: the robot's radius)

    def check(self, run: Any) -> None:
        bounds("scenario", self, humans=">= 0", circle_radius="> 0", start_noise=">= 0")
        rules = START_NOISE_RULES
        require(
            self.start_noise_rule in rules,
            "scenario.start_noise_rule",
            self.start_noise_rule,
            f"one of {rules}",
        )
        bounds("scenario", self, square_width="> 0", human_radius="> 0", human_speed="> 0")
        bounds("scenario", self, discomfort_dist=">= 0", target_radius="> 0")
        self.check_crowd_model()
