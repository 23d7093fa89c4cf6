"""Typed configuration of a navexp run and the one registry of what can be run.

One frozen dataclass per config group, the single source of every default
(units: metres, seconds, radians). Each group checks its own values
(``check``) and raises :class:`ConfigError` with one line naming the key, the
value and the rule. The registry (:data:`CONTROLLERS` here; :data:`SCENARIOS` and
:data:`CROWD_MODELS` with the scenario configs in :mod:`navexp.scenario_config`,
re-exported here) ties each name to its config dataclass and its
implementation; Hydra's schemas (:mod:`navexp.hydra_store`), the Parquet
columns (:mod:`navexp.store`) and the kernels (:mod:`navexp.batch`) are all
derived from it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import operator
import re
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from typing import Any, NamedTuple

import numpy as np

from navexp.config_rules import ConfigGroup, bounds, field_types, require
from navexp.errors import ConfigError
from navexp.kernels import integrated, velocity_obstacle
from navexp.kernels.records import record
from navexp.scenario_config import (
    CROWD_MODELS,
    SCENARIOS,
    CrossingScenarioConfig,
    PedestrianScenarioConfig,
    ScenarioConfig,
)


@dataclass(frozen=True)
class RobotConfig(ConfigGroup):
    """Dubins car: ``x' = V cos(theta)``, ``y' = V sin(theta)``, ``theta' = u``, ``|u| <= U_max``."""

    speed: float = 1.0  # V, m/s, constant forward speed
    max_turn_rate: float = 1.0  # U_max, rad/s, bound on |u|
    radius: float = 0.25  # m, body radius: d(t) <= radius is a collision

    def check(self, run: Config) -> None:
        bounds("robot", self, speed="> 0", max_turn_rate="> 0", radius=">= 0")


@dataclass(frozen=True)
class IntegratedControllerConfig(ConfigGroup):
    """The integrated-representation controller (:mod:`navexp.kernels.integrated`)."""

    name: str = "integrated"
    d_safe: float = 0.5  # m, safety distance
    look_ahead: float = 3.0  # C, m, length of the straight look-ahead segment
    gain: float | None = None  # k, 1/s, turn-law gain; None means 1 / sim.dt
    fallback: str = "longest_range"  # when nothing is free: longest_range | turn
    orbit_escape: bool = True  # go straight while the free target is inside the turning circle
    heading_rule: str = "reachable"  # step 3, target blocked: reachable | nearest | keep_side

    def check(self, run: Config) -> None:
        rng = run.sensor.range
        bounds("controller", self, look_ahead="> 0")
        require(self.look_ahead <= rng, "controller.look_ahead", self.look_ahead,
                 f"<= sensor.range ({rng})")  # fmt: skip
        require(self.gain is None or self.gain > 0, "controller.gain", self.gain, "> 0 or null")
        require(self.fallback in integrated.FALLBACKS, "controller.fallback", self.fallback,
                 f"one of {tuple(integrated.FALLBACKS)}")  # fmt: skip
        require(self.heading_rule in integrated.HEADING_RULES, "controller.heading_rule",
                self.heading_rule, f"one of {tuple(integrated.HEADING_RULES)}")  # fmt: skip

    def canonical(self, run: Config) -> IntegratedControllerConfig:
        """A gain equal to its default in effect (``1 / sim.dt``) is the default (null)."""
        if self.gain is not None and self.gain == 1.0 / run.sim.dt:
            return dataclasses.replace(self, gain=None)
        return self

    def memory_terms(self, run: Config) -> list[tuple[float, str, str]]:
        """Bytes of the workspace each running episode allocates (none beyond the scan)."""
        return []

    def kernel_params(self, run: Config) -> np.ndarray:
        """The kernel's record (the gain in effect, enums as their codes)."""
        return record(integrated.PARAMS, d_safe=self.d_safe, look_ahead=self.look_ahead,
                      gain=effective_gain(run), fallback=integrated.FALLBACKS[self.fallback],
                      orbit_escape=self.orbit_escape,
                      heading_rule=integrated.HEADING_RULES[self.heading_rule])  # fmt: skip


@dataclass(frozen=True)
class VOControllerConfig(ConfigGroup):
    """The velocity-obstacle baseline (:mod:`navexp.kernels.velocity_obstacle`)."""

    name: str = "vo"
    d_safe: float = 0.5  # m, safety distance added to each obstacle radius
    horizon: float = 5.0  # tau, s, collision horizon
    candidates: int = 21  # M, headings reachable in one period
    shape: str = "enclosing"  # groups as one enclosing circle | their member discs
    velocity_noise_std: float = 0.0  # m/s, Gaussian noise on obstacle velocities
    wall_disc_radius: float = 0.25  # d_wall, m, walls are sampled into discs

    def check(self, run: Config) -> None:
        bounds("controller", self, horizon="> 0", candidates=">= 2")
        require(self.shape in velocity_obstacle.SHAPES, "controller.shape", self.shape,
                 f"one of {tuple(velocity_obstacle.SHAPES)}")  # fmt: skip
        bounds("controller", self, velocity_noise_std=">= 0", wall_disc_radius="> 0")

    def memory_terms(self, run: Config) -> list[tuple[float, str, str]]:
        """Bytes of the workspace each running episode allocates: the candidates (the
        obstacle discs are counted with the crowd)."""
        return [(9.0 * self.candidates, f"controller.candidates={self.candidates}",
                 "the candidate headings")]  # fmt: skip

    def kernel_params(self, run: Config) -> np.ndarray:
        """The kernel's record (enums as their codes)."""
        return record(velocity_obstacle.PARAMS, d_safe=self.d_safe, horizon=self.horizon,
                      candidates=self.candidates, shape=velocity_obstacle.SHAPES[self.shape],
                      velocity_noise_std=self.velocity_noise_std,
                      wall_disc_radius=self.wall_disc_radius)  # fmt: skip


@dataclass(frozen=True)
class SensorConfig(ConfigGroup):
    """2-D range scanner: ``beams`` rays evenly spread over ``fov``, exact ranges up to ``range``."""

    beams: int = 360  # K, beams evenly spread over the field of view
    range: float = 5.0  # R_s, m, maximum range
    fov: float = 2.0 * math.pi  # rad, field of view centred on the heading
    noise_std: float = 0.0  # m, Gaussian range noise
    dropout: float = 0.0  # probability that a beam returns nothing (range R_s)

    def check(self, run: Config) -> None:
        bounds("sensor", self, beams=">= 1", range="> 0", noise_std=">= 0")
        require(0 < self.fov <= 2 * math.pi + 1e-12, "sensor.fov", self.fov, "in (0, 2 pi]")
        require(0 <= self.dropout < 1, "sensor.dropout", self.dropout, "in [0, 1)")


@dataclass(frozen=True)
class SimConfig(ConfigGroup):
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

    def check(self, run: Config) -> None:
        bounds("sim", self, dt="> 0", episodes=">= 1", trace_episodes=">= 0", chunk_size=">= 1")
        require(self.max_time >= self.dt, "sim.max_time", self.max_time, f">= sim.dt ({self.dt})")
        require(self.max_time / self.dt <= MAX_STEPS, "sim.max_time", self.max_time,
                f"<= {MAX_STEPS:.0e} periods of sim.dt ({self.dt}): {self.max_time / self.dt:.3g} "
                "asked")  # fmt: skip
        require(0 <= self.seed < 2**63, "sim.seed", self.seed, "in [0, 2**63)")
        bounds("sim", self, threads=">= 0")


MAX_STEPS = 10**9
"""The most periods an episode may have (``sim.max_time / sim.dt``): 3 years at 0.1 s."""
STUDY_NAME = re.compile(r"[A-Za-z0-9_.-]+(/[A-Za-z0-9_.-]+)*")
"""A study name: path components of letters, digits and ``_.-`` (``/`` nests studies)."""


class Controller(NamedTuple):
    """A registered controller: its keys and its kernel module (``workspace``, ``control``)."""

    config: type
    kernel: Any


CONTROLLERS = {
    "integrated": Controller(IntegratedControllerConfig, integrated),
    "vo": Controller(VOControllerConfig, velocity_obstacle),
}
GROUP_CLASSES = {
    "robot": (RobotConfig,),
    "controller": tuple(c.config for c in CONTROLLERS.values()),
    "scenario": tuple(dict.fromkeys(s.config for s in SCENARIOS.values())),
    "sensor": (SensorConfig,),
    "sim": (SimConfig,),
}
"""Every dataclass each config group can hold, in registry order."""
ControllerConfig = functools.reduce(operator.or_, GROUP_CLASSES["controller"])
ScenarioConfigs = functools.reduce(operator.or_, GROUP_CLASSES["scenario"])


@dataclass(frozen=True)
class Config:
    """A whole run: one sweep point."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    controller: ControllerConfig = field(default_factory=IntegratedControllerConfig)
    scenario: ScenarioConfigs = field(default_factory=ScenarioConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    study: str = "default"
    study_dir: str = "outputs/studies/default"


EXECUTION_FIELDS = ("sim.episodes", "sim.trace_episodes", "sim.chunk_size", "sim.threads",
                    "sim.overwrite", "sim.progress")  # fmt: skip
"""Config fields that say how much runs and how, not what a row holds: no columns, and
not in the part key (a grown ``sim.episodes`` extends the same part)."""


def _build(cls: type, data: dict[str, Any], where: str = "") -> Any:
    known = {f.name for f in fields(cls)}
    for key in data:
        if key not in known:
            raise ConfigError(f"{where}{key}: unknown key (known: {', '.join(sorted(known))})")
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
    data = {k: v for k, v in data.items() if k != "hydra"}
    groups = {g: dict(data.get(g, {})) for g in GROUP_CLASSES}
    classes = {g: c[0] for g, c in GROUP_CLASSES.items()}
    for group, registry in (("controller", CONTROLLERS), ("scenario", SCENARIOS)):
        name = groups[group].get("name", next(iter(registry)))
        if name not in registry:
            raise ConfigError(f"{group}.name={name!r}: must be one of {', '.join(registry)}")
        classes[group] = registry[name].config
    built = {g: _build(classes[g], groups[g], f"{g}.") for g in GROUP_CLASSES}
    top = {k: (v if k in GROUP_CLASSES else str(v)) for k, v in data.items()}
    return _build(Config, {**top, **built})


def validate(cfg: Config) -> Config:
    """Check every value rule, raise :class:`ConfigError` on the first broken one; return
    ``cfg`` (for chaining)."""
    check_study_name(cfg.study)
    for group, registry in (("controller", CONTROLLERS), ("scenario", SCENARIOS)):
        obj = getattr(cfg, group)
        name = getattr(obj, "name", None)
        require(name in registry, f"{group}.name", name, f"one of {tuple(registry)}")
        require(isinstance(obj, registry[name].config), f"{group}.name", name,
                f"the name of a {registry[name].config.__name__} "
                f"(this is a {type(obj).__name__})")  # fmt: skip
    for group in GROUP_CLASSES:
        obj = getattr(cfg, group)
        for name, kind in field_types(type(obj)).items():
            value, key = getattr(obj, name), f"{group}.{name}"
            if kind is float and value is not None:
                require(isinstance(value, int | float) and not isinstance(value, bool)
                        and math.isfinite(value), key, value, "a finite number")  # fmt: skip
            elif kind is int:
                require(isinstance(value, int) and not isinstance(value, bool), key, value,
                         "an integer")  # fmt: skip
            elif kind is bool:
                require(isinstance(value, bool), key, value, "true or false")
            elif kind is str and value is not None:
                require(isinstance(value, str), key, value, "a string")
    cfg.robot.check(cfg)
    c = cfg.controller
    require(c.d_safe > cfg.robot.radius, "controller.d_safe", c.d_safe,
             f"> robot.radius ({cfg.robot.radius})")  # fmt: skip
    c.check(cfg)
    cfg.scenario.check(cfg)
    cfg.sensor.check(cfg)
    cfg.sim.check(cfg)
    reach = cfg.sensor.range / cfg.sim.dt
    require(cfg.robot.speed <= reach, "robot.speed", cfg.robot.speed,
             f"<= sensor.range / sim.dt ({reach:g}): the robot may not outrun its scan")  # fmt: skip
    return cfg


def check_study_name(study: Any) -> None:
    """Raise :class:`ConfigError` unless ``study`` names a folder inside the studies folder."""
    ok = isinstance(study, str) and STUDY_NAME.fullmatch(study) is not None
    ok = ok and all(part not in (".", "..") for part in study.split("/"))
    require(ok, "study", study, "a name of letters, digits and _.- (/ nests studies; no '..')")


def canonical(cfg: Config) -> Config:
    """``cfg`` with every value that equals its default in effect written as that default
    (each group's ``canonical``), so that both spellings name the same part."""
    groups = {g: getattr(cfg, g).canonical(cfg) for g in GROUP_CLASSES}
    return dataclasses.replace(cfg, **groups)


def max_steps(cfg: Config) -> int:
    """Control periods before a timeout: ``round(max_time / dt)``."""
    return int(round(cfg.sim.max_time / cfg.sim.dt))


def effective_gain(cfg: Config) -> float:
    """The integrated controller's gain k, 1/s (``1 / dt`` when unset)."""
    gain = getattr(cfg.controller, "gain", None)
    return 1.0 / cfg.sim.dt if gain is None else float(gain)


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Flatten a (nested) dataclass or dict into ``{"group.key": value}`` in definition order."""
    data = asdict(obj) if is_dataclass(obj) else dict(obj)
    flat: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


__all__ = [
    "CONTROLLERS", "CROWD_MODELS", "EXECUTION_FIELDS", "GROUP_CLASSES", "SCENARIOS", "Config",
    "ConfigError", "CrossingScenarioConfig", "IntegratedControllerConfig",
    "PedestrianScenarioConfig", "RobotConfig", "ScenarioConfig", "SensorConfig", "SimConfig",
    "VOControllerConfig", "config_from_dict", "effective_gain", "field_types", "flatten",
    "max_steps", "validate",
]  # fmt: skip
