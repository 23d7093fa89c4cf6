"""The whole run (one sweep point): the config groups composed by registry name.

:class:`Config` holds one dataclass per group (:mod:`navexp.config`): the robot,
the controller and the scenario that the registry (:mod:`navexp.registry`) names,
the sensor and the sim. :func:`config_from_dict` builds one from a plain nested
dict (e.g. a resolved Hydra config), :func:`validate` checks every value rule and
raises :class:`ConfigError` with one line naming the key, the value and the
rule. Hydra's schemas (:mod:`navexp.cli.hydra_store`), the Parquet columns
(:mod:`navexp.study.store`) and the kernels (:mod:`navexp.sim.batch`) are all
derived from the registry and these dataclasses.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from typing import Any

from navexp import registry
from navexp.config.groups import MAX_STEPS, RobotConfig, SensorConfig, SimConfig
from navexp.config.rules import field_types, require
from navexp.config.scenarios import ScenarioConfig
from navexp.errors import ConfigError

STUDY_NAME = re.compile(r"[A-Za-z0-9_.-]+(/[A-Za-z0-9_.-]+)*")
"""A study name: path components of letters, digits and ``_.-`` (``/`` nests studies)."""
GROUP_CLASSES = {
    "robot": (RobotConfig,),
    "controller": tuple(c.config for c in registry.CONTROLLERS.values()),
    "scenario": tuple(dict.fromkeys(s.config for s in registry.SCENARIOS.values())),
    "sensor": (SensorConfig,),
    "sim": (SimConfig,),
}
"""Every dataclass each config group can hold, in registry order."""


def _default_controller() -> Any:
    return GROUP_CLASSES["controller"][0]()


@dataclass(frozen=True)
class Config:
    """A whole run: one sweep point."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    controller: Any = field(default_factory=_default_controller)  # a registered controller's
    scenario: Any = field(default_factory=ScenarioConfig)  # a registered scenario's
    sensor: SensorConfig = field(default_factory=SensorConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    study: str = "default"
    study_dir: str = "outputs/studies/default"


EXECUTION_FIELDS = (
    "sim.episodes",
    "sim.trace_episodes",
    "sim.chunk_size",
    "sim.threads",
    "sim.overwrite",
    "sim.progress",
)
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
    for group, entries in (("controller", registry.CONTROLLERS), ("scenario", registry.SCENARIOS)):
        name = groups[group].get("name", next(iter(entries)))
        if name not in entries:
            raise ConfigError(f"{group}.name={name!r}: must be one of {', '.join(entries)}")
        classes[group] = entries[name].config
    built = {g: _build(classes[g], groups[g], f"{g}.") for g in GROUP_CLASSES}
    top = {k: (v if k in GROUP_CLASSES else str(v)) for k, v in data.items()}
    return _build(Config, {**top, **built})


def validate(cfg: Config) -> Config:
    """Check every value rule, raise :class:`ConfigError` on the first broken one; return
    ``cfg`` (for chaining)."""
    check_study_name(cfg.study)
    for group, entries in (("controller", registry.CONTROLLERS), ("scenario", registry.SCENARIOS)):
        obj = getattr(cfg, group)
        name = getattr(obj, "name", None)
        require(name in entries, f"{group}.name", name, f"one of {tuple(entries)}")
        kind = entries[name].config
        require(
            isinstance(obj, kind),
            f"{group}.name",
            name,
            f"the name of a {kind.__name__} (this is a {type(obj).__name__})",
        )
    check_crowd_model(cfg.scenario)
    check_robot_model(cfg)
    for group in GROUP_CLASSES:
        obj = getattr(cfg, group)
        for name, kind in field_types(type(obj)).items():
            value, key = getattr(obj, name), f"{group}.{name}"
            if kind is float and value is not None:
                require(
                    isinstance(value, int | float)
                    and not isinstance(value, bool)
                    and math.isfinite(value),
                    key,
                    value,
                    "a finite number",
                )
            elif kind is int:
                require(
                    isinstance(value, int) and not isinstance(value, bool), key, value, "an integer"
                )
            elif kind is bool:
                require(isinstance(value, bool), key, value, "true or false")
            elif kind is str and value is not None:
                require(isinstance(value, str), key, value, "a string")
    cfg.robot.check(cfg)
    c = cfg.controller
    require(
        c.d_safe > cfg.robot.radius,
        "controller.d_safe",
        c.d_safe,
        f"> robot.radius ({cfg.robot.radius})",
    )
    c.check(cfg)
    cfg.scenario.check(cfg)
    cfg.sensor.check(cfg)
    cfg.sim.check(cfg)
    reach = cfg.sensor.range / cfg.sim.dt
    require(
        cfg.robot.speed <= reach,
        "robot.speed",
        cfg.robot.speed,
        f"<= sensor.range / sim.dt ({reach:g}): the robot may not outrun its scan",
    )
    return cfg


def check_crowd_model(scenario: Any) -> None:
    """The scenario's crowd model is registered and applies to the scenario."""
    model = scenario.crowd_model
    models = tuple(registry.CROWD_MODELS)
    require(model in models, "scenario.crowd_model", model, f"one of {models}")
    applies = registry.SCENARIOS[scenario.name].crowd_models
    require(
        model in applies,
        "scenario.crowd_model",
        model,
        f"one of {applies} for scenario {scenario.name}",
    )


def robot_for(controller: str) -> RobotConfig:
    """The default robot of the first robot model ``controller`` drives."""
    return RobotConfig(model=registry.controller(controller).robots[0])


def check_robot_model(cfg: Config) -> None:
    """The robot model is registered and the controller drives it."""
    model = cfg.robot.model
    models = tuple(registry.ROBOT_MODELS)
    require(model in models, "robot.model", model, f"one of {models}")
    drives = registry.CONTROLLERS[cfg.controller.name].robots
    if model not in drives:
        raise ConfigError(
            f"controller={cfg.controller.name} does not drive robot={model} "
            f"(it drives {', '.join(drives)})"
        )


def check_study_name(study: Any) -> None:
    """Raise :class:`ConfigError` unless ``study`` names a folder inside the studies folder."""
    ok = isinstance(study, str) and STUDY_NAME.fullmatch(study) is not None
    ok = ok and all(part not in (".", "..") for part in study.split("/"))
    require(ok, "study", study, "a name of letters, digits and _.- (/ nests studies; no '..')")


def canonical(cfg: Config) -> Config:
    """``cfg`` with every value that equals its default in effect written as that default
    (each group's ``canonical``), so that both spellings name the same part."""
    groups = {g: getattr(cfg, g).canonical(cfg) for g in GROUP_CLASSES}
    unused = registry.ROBOT_MODELS[cfg.robot.model].unused_keys
    default = type(cfg.robot)()
    groups["robot"] = dataclasses.replace(
        groups["robot"], **{key: getattr(default, key) for key in unused}
    )
    return dataclasses.replace(cfg, **groups)


def max_steps(cfg: Config) -> int:
    """Control periods before a timeout: ``round(max_time / dt)``; with
    ``sim.timeout_rule=crowdnav`` the first sample at or after ``max_time - 1`` s."""
    if cfg.sim.timeout_rule == "crowdnav":
        return int(math.ceil((cfg.sim.max_time - 1.0) / cfg.sim.dt - 1e-9))
    return int(round(cfg.sim.max_time / cfg.sim.dt))


def effective_gain(cfg: Config) -> float:
    """The turn-law gain k in effect of a controller that has one, 1/s (``1 / dt`` when
    unset)."""
    return cfg.controller.gain_in_effect(cfg)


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
    "EXECUTION_FIELDS",
    "GROUP_CLASSES",
    "MAX_STEPS",
    "Config",
    "ConfigError",
    "canonical",
    "config_from_dict",
    "effective_gain",
    "flatten",
    "max_steps",
    "robot_for",
    "validate",
]
