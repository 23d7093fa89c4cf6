"""Typed configuration of a navexp run: one frozen dataclass per config group.

The defaults are those of ``ALGORITHM.md`` (units: metres, seconds, radians).
Hydra composes ``conf/`` against these schemas (see :mod:`navexp.hydra_store`),
so an unknown key or a wrong type fails at compose time; :func:`validate` checks
the values and raises :class:`ConfigError` with one line naming the key, the
value and the rule, before any simulation starts.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from typing import Any

CONTROLLERS = ("integrated", "vo")
SCENARIOS = ("crowd", "groups", "pedestrians")
WALLS = ("none", "corridor")
FALLBACKS = ("longest_range", "turn")
VO_SHAPES = ("enclosing", "members")
PEDESTRIAN_DATASETS = ("eth", "hotel", "zara1", "zara2", "univ")


class ConfigError(ValueError):
    """A configuration value breaks a rule; the message names key, value and rule."""


@dataclass(frozen=True)
class RobotConfig:
    """Dubins car (paper eq. 1-3)."""

    speed: float = 1.0  # V, m/s, constant forward speed
    max_turn_rate: float = 1.0  # U_max, rad/s, bound on |u|
    radius: float = 0.25  # m, body radius: d(t) <= radius is a collision


@dataclass(frozen=True)
class IntegratedControllerConfig:
    """The integrated-representation controller (ALGORITHM.md section 4)."""

    name: str = "integrated"
    d_safe: float = 0.5  # m, safety distance
    look_ahead: float = 3.0  # C, m, length of the straight look-ahead segment
    gain: float | None = None  # k, 1/s, turn-law gain; None means 1 / sim.dt
    fallback: str = "longest_range"  # when nothing is free: longest_range | turn
    orbit_escape: bool = True  # go straight while the free target is inside the turning circle


@dataclass(frozen=True)
class VOControllerConfig:
    """The velocity-obstacle baseline (ALGORITHM.md section 5)."""

    name: str = "vo"
    d_safe: float = 0.5  # m, safety distance added to each obstacle radius
    horizon: float = 5.0  # tau, s, collision horizon
    candidates: int = 21  # M, headings reachable in one period
    shape: str = "enclosing"  # groups as one enclosing circle | their member discs
    velocity_noise_std: float = 0.0  # m/s, Gaussian noise on obstacle velocities
    wall_disc_radius: float = 0.25  # d_wall, m, walls are sampled into discs


@dataclass(frozen=True)
class ScenarioConfig:
    """A synthetic crowd in the region [0, length] x [-width/2, width/2].

    ``name`` selects the sampler: ``crowd`` (independent discs) or ``groups``
    (obstacles of several discs moving together with a jittering shape).
    """

    name: str = "crowd"
    density: float = 0.05  # obstacles per m^2 of the region
    obstacle_speed_max: float = 0.5  # m/s, speeds uniform in [0, this]
    radius_min: float = 0.25  # m, obstacle radii uniform in [radius_min, radius_max]
    radius_max: float = 0.5  # m
    length: float = 20.0  # L, m, target at (L, 0)
    width: float = 16.0  # W, m
    target_radius: float = 0.5  # R_T, m
    start_clearance: float = 1.5  # m, free disc around start and target (d_safe + 1)
    walls: str = "none"  # static walls: none | corridor (y = +-width/2)
    group_size_min: int = 2  # groups: members per group, uniform in [min, max]
    group_size_max: int = 6
    group_spread: float = 0.6  # m, groups: members' offsets from the group centre
    jitter_amplitude: float = 0.15  # m, groups: amplitude of each member's jitter
    jitter_frequency: float = 1.0  # rad/s, groups: mean angular frequency of the jitter


@dataclass(frozen=True)
class PedestrianScenarioConfig:
    """Recorded pedestrians (ETH/UCY) replayed as moving discs."""

    name: str = "pedestrians"
    dataset: str = "eth"  # eth | hotel | zara1 | zara2 | univ
    data_file: str | None = None  # path to another file in the same format
    pedestrian_radius: float = 0.25  # m
    target_radius: float = 0.5  # R_T, m
    min_distance: float = 8.0  # m, start-to-target distance lower bound
    max_distance: float = 15.0  # m, upper bound
    start_clearance: float = 0.5  # m, starts closer than this to a pedestrian are resampled
    min_recording_left: float = 30.0  # s, start times leave at least this much recording


@dataclass(frozen=True)
class SensorConfig:
    """2-D range scanner."""

    beams: int = 360  # K, beams evenly spread over the field of view
    range: float = 5.0  # R_s, m, maximum range
    fov: float = 2.0 * math.pi  # rad, field of view centred on the heading
    noise_std: float = 0.0  # m, Gaussian range noise
    dropout: float = 0.0  # probability that a beam returns nothing (range R_s)


@dataclass(frozen=True)
class SimConfig:
    """Episodes, time and execution."""

    dt: float = 0.1  # delta, s, sampling period
    max_time: float = 100.0  # s
    episodes: int = 100  # episodes of this sweep point
    seed: int = 0  # root seed; episode i uses a seed derived from (seed, i)
    stop_on_collision: bool = True
    trace_episodes: int = 0  # per-step traces of the first N episodes
    chunk_size: int = 256  # episodes per kernel call (bounds memory)
    threads: int = 0  # numba threads; 0 means all cores / jobs
    overwrite: bool = False  # recompute parts that exist
    progress: bool = True  # show a progress bar


@dataclass(frozen=True)
class Config:
    """A whole run: one sweep point."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    controller: Any = field(default_factory=IntegratedControllerConfig)
    scenario: Any = field(default_factory=ScenarioConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    study: str = "default"
    study_dir: str = "outputs/studies/default"


_CONTROLLER_TYPES = {"integrated": IntegratedControllerConfig, "vo": VOControllerConfig}
_SCENARIO_TYPES = {
    "crowd": ScenarioConfig,
    "groups": ScenarioConfig,
    "pedestrians": PedestrianScenarioConfig,
}


def _build(cls: type, data: dict[str, Any], where: str) -> Any:
    known = {f.name for f in fields(cls)}
    for key in data:
        if key not in known:
            raise ConfigError(f"{where}.{key}: unknown key (known: {', '.join(sorted(known))})")
    return cls(**data)


def config_from_dict(data: dict[str, Any]) -> Config:
    """Build a :class:`Config` from a plain nested dict (e.g. a resolved Hydra config).

    Parameters
    ----------
    data : dict
        Nested mapping with the groups ``robot``, ``controller``, ``scenario``,
        ``sensor``, ``sim`` and the keys ``study``, ``study_dir``. Missing groups
        take their defaults.

    Returns
    -------
    Config
        Not yet validated; call :func:`validate`.
    """
    data = dict(data)
    data.pop("hydra", None)
    controller = dict(data.get("controller", {}))
    name = controller.get("name", "integrated")
    if name not in _CONTROLLER_TYPES:
        raise ConfigError(f"controller.name={name!r}: must be one of {', '.join(CONTROLLERS)}")
    scenario = dict(data.get("scenario", {}))
    sname = scenario.get("name", "crowd")
    if sname not in _SCENARIO_TYPES:
        raise ConfigError(f"scenario.name={sname!r}: must be one of {', '.join(SCENARIOS)}")
    known_top = {f.name for f in fields(Config)}
    for key in data:
        if key not in known_top:
            raise ConfigError(f"{key}: unknown key (known: {', '.join(sorted(known_top))})")
    return Config(
        robot=_build(RobotConfig, dict(data.get("robot", {})), "robot"),
        controller=_build(_CONTROLLER_TYPES[name], controller, "controller"),
        scenario=_build(_SCENARIO_TYPES[sname], scenario, "scenario"),
        sensor=_build(SensorConfig, dict(data.get("sensor", {})), "sensor"),
        sim=_build(SimConfig, dict(data.get("sim", {})), "sim"),
        study=str(data.get("study", "default")),
        study_dir=str(data.get("study_dir", "outputs/studies/default")),
    )


def _require(ok: bool, key: str, value: Any, rule: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={value!r}: must be {rule}")


def _require_order(group: str, low: str, high: str, obj: Any) -> None:
    """``group.high >= group.low``."""
    lo, hi = getattr(obj, low), getattr(obj, high)
    _require(hi >= lo, f"{group}.{high}", hi, f">= {group}.{low} ({lo})")


def validate(cfg: Config) -> Config:
    """Check every value rule; raise :class:`ConfigError` on the first broken one.

    Parameters
    ----------
    cfg : Config

    Returns
    -------
    Config
        The same object, for chaining.
    """
    r, c, s, sen, sim = cfg.robot, cfg.controller, cfg.scenario, cfg.sensor, cfg.sim
    _require(r.speed > 0, "robot.speed", r.speed, "> 0")
    _require(r.max_turn_rate > 0, "robot.max_turn_rate", r.max_turn_rate, "> 0")
    _require(r.radius >= 0, "robot.radius", r.radius, ">= 0")
    _require(c.name in CONTROLLERS, "controller.name", c.name, f"one of {CONTROLLERS}")
    _require(c.d_safe > r.radius, "controller.d_safe", c.d_safe, f"> robot.radius ({r.radius})")
    if c.name == "integrated":
        _require(c.look_ahead > 0, "controller.look_ahead", c.look_ahead, "> 0")
        _require(
            c.look_ahead <= sen.range,
            "controller.look_ahead",
            c.look_ahead,
            f"<= sensor.range ({sen.range})",
        )
        _require(c.gain is None or c.gain > 0, "controller.gain", c.gain, "> 0 or null")
        _require(c.fallback in FALLBACKS, "controller.fallback", c.fallback, f"one of {FALLBACKS}")
    else:
        _require(c.horizon > 0, "controller.horizon", c.horizon, "> 0")
        _require(c.candidates >= 2, "controller.candidates", c.candidates, ">= 2")
        _require(c.shape in VO_SHAPES, "controller.shape", c.shape, f"one of {VO_SHAPES}")
        _require(
            c.velocity_noise_std >= 0,
            "controller.velocity_noise_std",
            c.velocity_noise_std,
            ">= 0",
        )
        _require(c.wall_disc_radius > 0, "controller.wall_disc_radius", c.wall_disc_radius, "> 0")
    _require(s.name in SCENARIOS, "scenario.name", s.name, f"one of {SCENARIOS}")
    _require(s.target_radius > 0, "scenario.target_radius", s.target_radius, "> 0")
    if s.name == "pedestrians":
        _require(
            s.data_file is not None or s.dataset in PEDESTRIAN_DATASETS,
            "scenario.dataset",
            s.dataset,
            f"one of {PEDESTRIAN_DATASETS}",
        )
        _require(s.pedestrian_radius > 0, "scenario.pedestrian_radius", s.pedestrian_radius, "> 0")
        _require(s.min_distance > 0, "scenario.min_distance", s.min_distance, "> 0")
        _require(s.start_clearance >= 0, "scenario.start_clearance", s.start_clearance, ">= 0")
        _require_order("scenario", "min_distance", "max_distance", s)
    else:
        _require(s.density >= 0, "scenario.density", s.density, ">= 0")
        _require(
            s.obstacle_speed_max >= 0, "scenario.obstacle_speed_max", s.obstacle_speed_max, ">= 0"
        )
        _require(s.radius_min > 0, "scenario.radius_min", s.radius_min, "> 0")
        _require_order("scenario", "radius_min", "radius_max", s)
        _require(s.length > 0, "scenario.length", s.length, "> 0")
        _require(s.width > 0, "scenario.width", s.width, "> 0")
        _require(s.walls in WALLS, "scenario.walls", s.walls, f"one of {WALLS}")
        _require(s.group_size_min >= 1, "scenario.group_size_min", s.group_size_min, ">= 1")
        _require_order("scenario", "group_size_min", "group_size_max", s)
        _require(s.group_spread >= 0, "scenario.group_spread", s.group_spread, ">= 0")
        _require(s.jitter_amplitude >= 0, "scenario.jitter_amplitude", s.jitter_amplitude, ">= 0")
    _require(sen.beams >= 1, "sensor.beams", sen.beams, ">= 1")
    _require(sen.range > 0, "sensor.range", sen.range, "> 0")
    _require(0 < sen.fov <= 2 * math.pi + 1e-12, "sensor.fov", sen.fov, "in (0, 2 pi]")
    _require(sen.noise_std >= 0, "sensor.noise_std", sen.noise_std, ">= 0")
    _require(0 <= sen.dropout < 1, "sensor.dropout", sen.dropout, "in [0, 1)")
    _require(sim.dt > 0, "sim.dt", sim.dt, "> 0")
    _require(sim.max_time >= sim.dt, "sim.max_time", sim.max_time, f">= sim.dt ({sim.dt})")
    _require(sim.episodes >= 1, "sim.episodes", sim.episodes, ">= 1")
    _require(sim.seed >= 0, "sim.seed", sim.seed, ">= 0")
    _require(sim.trace_episodes >= 0, "sim.trace_episodes", sim.trace_episodes, ">= 0")
    _require(sim.chunk_size >= 1, "sim.chunk_size", sim.chunk_size, ">= 1")
    _require(sim.threads >= 0, "sim.threads", sim.threads, ">= 0")
    return cfg


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Flatten a (nested) dataclass or dict into ``{"group.key": value}``.

    Parameters
    ----------
    obj : dataclass or dict
    prefix : str
        Prepended to every key (used in the recursion).

    Returns
    -------
    dict
        Dotted keys in definition order.
    """
    data = asdict(obj) if is_dataclass(obj) else dict(obj)
    flat: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat
