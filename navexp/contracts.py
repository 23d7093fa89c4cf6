"""The plugin contracts, written once: what a controller, a robot model, a crowd model
and a scenario sampler must define, and what the episode loop guarantees them.

A contract lists each hook's name, arguments, return and meaning. The registry
checks every entry against its contract when it is imported
(:func:`check_plugin`), before anything compiles: a missing hook, a hook that is
not jitted or one with the wrong number of arguments is one line naming the
plugin's file and the hook. docs/extending.md ("How to add a controller") and the
kernels' docstrings point here.

What the episode loop guarantees (``navexp.kernels.episode``): hooks are called
from one thread per episode, in the order ``workspace`` once, then per period
``observe`` and ``decide``; every argument is a scalar, a record
(``params``: one element of the plugin's ``PARAMS``; ``setup``: one element of
:data:`navexp.kernels.records.SETUP`) or a NumPy array; the workspace belongs to
one episode and is never shared between threads. Units: m, s, rad.
"""

from __future__ import annotations

import dataclasses
import inspect
from pathlib import Path
from typing import Any, NamedTuple

from navexp.errors import ConfigError


class Hook(NamedTuple):
    """One function a plugin defines."""

    name: str
    arguments: tuple[str, ...]
    returns: str
    meaning: str
    jitted: bool = True  # compiled with navexp.kernels.jit (jit or jit_borrowing), else Python


class Contract(NamedTuple):
    """What one kind of plugin must define."""

    kind: str  # "controller", "crowd model", "scenario sampler"
    hooks: tuple[Hook, ...]
    constants: tuple[tuple[str, str], ...] = ()  # (name, meaning) of module constants
    config_fields: tuple[str, ...] = ()  # fields its config dataclass must have


CONTROLLER = Contract(
    "controller",
    hooks=(
        Hook(
            "params",
            ("run",),
            "ndarray",
            "Python: the one-element PARAMS record of a validated run",
            jitted=False,
        ),
        Hook(
            "workspace",
            ("params", "setup", "beams", "obstacles"),
            "a NamedTuple of arrays",
            "one episode's scratch arrays; beams: (offsets, cos, sin) of the beam directions "
            "relative to the heading, rad; obstacles: navexp.kernels.records.Obstacles",
        ),
        Hook(
            "observe",
            ("params", "setup", "x", "y", "theta", "obstacles", "seed", "step", "workspace"),
            "None",
            "what the controller is given of the obstacles, into its workspace (a scan, "
            "discs); x, y in m, theta in rad; seed, step key its randomness",
        ),
        Hook(
            "decide",
            (
                "params",
                "setup",
                "x",
                "y",
                "theta",
                "target_x",
                "target_y",
                "seed",
                "step",
                "workspace",
            ),
            "action",
            "the action for the coming period, of the robot model's kind (its ACTION: a "
            "Dubins car's turn rate u, rad/s; a holonomic robot's velocity (vx, vy), m/s); "
            "the robot model clips it to its bounds",
        ),
    ),
    constants=(("PARAMS", "numpy record dtype of its parameters, with a float64 d_safe (m)"),),
    config_fields=("name", "d_safe"),
)
"""A controller: a kernel module with these hooks and a frozen config dataclass with
``name`` and ``d_safe`` (m: the distance ``unsafe_time`` counts under) and the
methods ``check(run)`` (one-line :class:`ConfigError`) and ``memory_terms(run)``
(bytes of its workspace per running episode). Its registry entry names the robot
models it drives (``robots``); any other is refused in one line."""

ROBOT_MODEL = Contract(
    "robot model",
    hooks=(
        Hook("start_speed", ("setup",), "float", "the robot's speed at the first sample, m/s"),
        Hook(
            "motion",
            ("setup", "theta", "speed", "action"),
            "(heading, speed, turn_rate)",
            "the period's motion of a controller's action from heading theta (rad) at speed "
            "(m/s): an exact arc of turn_rate (rad/s) from heading, or a straight segment "
            "(turn_rate 0), at the returned speed; the action clipped to the robot's bounds",
        ),
    ),
    constants=(
        ("ACTION", "str: what a controller's decide returns for this robot"),
        ("CONSTANT_SPEED", "bool: the speed is always robot.speed (it turns at a rate)"),
    ),
)
"""A robot model: a kernel module with these hooks. The episode loop moves the robot by
:func:`navexp.kernels.dubins.dubins_step` along the motion, so contacts and target
entry stay exact (:mod:`navexp.kernels.contact`)."""

CROWD_MODEL = Contract(
    "crowd model",
    hooks=(
        Hook(
            "start",
            ("crowd", "setup", "e", "seed"),
            "(obstacles, state)",
            "episode e's obstacle arrays (Obstacles) and the model's state: a NamedTuple of "
            "what it keeps, read by name",
        ),
        Hook("place", ("state", "obstacles", "t"), "None", "the obstacles at time t, s"),
        Hook(
            "react",
            ("state", "obstacles", "setup", "x", "y", "robot_vx", "robot_vy"),
            "None",
            "a reactive crowd's choice for the coming period, seeing the robot's position "
            "(m) and velocity (m/s, by scenario.robot_velocity_rule)",
        ),
        Hook("advance", ("state", "dt"), "None", "one period of dt seconds on"),
        Hook(
            "disc_at",
            ("state", "obstacles", "i", "t"),
            "(x, y, r)",
            "disc i at time t within the period begun at the last place",
        ),
        Hook(
            "speed_bound",
            ("state", "obstacles", "i", "t", "dt"),
            "float",
            "a bound on disc i's speed during the period, m/s",
        ),
        Hook(
            "max_speed",
            ("state", "obstacles"),
            "float",
            "a bound on every disc's speed for the whole episode, m/s",
        ),
    ),
    constants=(("SEPARATION_TRACKED", "bool: record crowd_min_separation and crowd_collisions"),),
)
"""A crowd model: a kernel module with these hooks."""

SCENARIO_SAMPLER = Contract(
    "scenario sampler",
    hooks=(
        Hook(
            "__init__",
            ("self", "cfg", "horizon", "robot_radius"),
            "None",
            "the scenario's fixed data from its config, sim.max_time (s) and robot.radius (m)",
            jitted=False,
        ),
        Hook(
            "sample",
            ("self", "rng"),
            "EpisodeSample",
            "one episode's initial state from a numpy Generator seeded per episode",
            jitted=False,
        ),
    ),
    constants=(
        ("motion", "the crowd model that moves it"),
        ("data_files", "files its episodes depend on (fingerprinted)"),
    ),
    config_fields=("name", "target_radius", "crowd_model"),
)
"""A scenario: a subclass of :class:`navexp.scenarios.Scenario` (its attributes, e.g.
``bounds``, are documented there) with these methods and
a config dataclass holding the crowd-model keys
(:class:`navexp.config.scenarios.CrowdModelKeys`)."""


def source_file(obj: Any) -> str:
    """Where ``obj`` (a module or class) is defined, relative to the working folder if
    inside it."""
    try:
        path = Path(inspect.getsourcefile(obj) or "?").resolve()
    except TypeError:
        return repr(obj)
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _arguments(func: Any) -> tuple[str, ...]:
    return tuple(inspect.signature(func).parameters)


def check_plugin(contract: Contract, name: str, plugin: Any, config: type | None = None) -> None:
    """Raise :class:`ConfigError` in one line if ``plugin`` (a kernel module, or a sampler
    class) or its ``config`` dataclass breaks ``contract``."""
    where = f"{source_file(plugin)}: {contract.kind} {name!r}"
    for hook in contract.hooks:
        func = getattr(plugin, hook.name, None)
        if func is None:
            raise ConfigError(f"{where} has no hook {hook.name}{_signature(hook)}")
        if hook.jitted and not hasattr(func, "py_func"):
            raise ConfigError(
                f"{where}: hook {hook.name} is not compiled: decorate it with "
                "navexp.kernels.jit.jit"
            )
        got = _arguments(func.py_func if hook.jitted else func)
        if len(got) != len(hook.arguments):
            raise ConfigError(
                f"{where}: hook {hook.name} takes {len(got)} arguments ({', '.join(got)}); "
                f"the contract has {len(hook.arguments)}: {hook.name}{_signature(hook)}"
            )
    for constant, meaning in contract.constants:
        if not hasattr(plugin, constant):
            raise ConfigError(f"{where} has no {constant} ({meaning})")
    if config is not None:
        _check_config(where, config, contract.config_fields)


def _check_config(where: str, config: type, required: tuple[str, ...]) -> None:
    if not (dataclasses.is_dataclass(config) and config.__dataclass_params__.frozen):
        raise ConfigError(f"{where}: its config {config.__name__} is not a frozen dataclass")
    names = {f.name for f in dataclasses.fields(config)}
    for field in required:
        if field not in names:
            raise ConfigError(f"{where}: its config {config.__name__} has no field {field!r}")
    if not callable(getattr(config, "check", None)):
        raise ConfigError(f"{where}: its config {config.__name__} has no check(run) method")


def _signature(hook: Hook) -> str:
    return f"({', '.join(hook.arguments)}) -> {hook.returns}"
