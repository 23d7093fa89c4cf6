"""The one place that joins names to plugins: controllers, robot models, crowd models,
scenarios.

Each entry carries everything that differs by plugin on the Python side, so that
no code outside a plugin branches on its name:

- a controller: its config dataclass (:mod:`navexp.config`), its kernel module
  (:data:`navexp.contracts.CONTROLLER`), its plot style, and optionally a NumPy
  reference of its law (:mod:`navexp.reference`) and a replay overlay
  (:mod:`navexp.analysis.overlays`), named as ``"module:function"`` so that the
  registry imports no analysis code; and the robot models it drives;
- a robot model: its kernel module (:data:`navexp.contracts.ROBOT_MODEL`) and the robot
  keys that do not apply to it;
- a crowd model: its kernel module (:data:`navexp.contracts.CROWD_MODEL`);
- a scenario: its config dataclass, its sampler class
  (:data:`navexp.contracts.SCENARIO_SAMPLER`) and the crowd models that apply.

Every entry is checked against its contract when this module is imported, before
anything compiles (:func:`navexp.contracts.check_plugin`). A part's fingerprint
covers the modules of its own entries, never this module
(:mod:`navexp.study.fingerprint`), so that adding an entry leaves every stored
result valid.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any, NamedTuple

from navexp import contracts
from navexp.config.integrated import IntegratedControllerConfig
from navexp.config.orca_robot import OrcaControllerConfig
from navexp.config.scenarios import (
    REACTIVE_MODELS,
    CrossingScenarioConfig,
    PedestrianScenarioConfig,
    ScenarioConfig,
)
from navexp.config.vo import VOControllerConfig
from navexp.errors import ConfigError
from navexp.kernels.controllers import integrated, orca_robot, velocity_obstacle
from navexp.kernels.crowds import linear, orca, replay, social_force
from navexp.kernels.robots import dubins_car, holonomic
from navexp.scenarios.crossing import CrossingScenario
from navexp.scenarios.crowd import CrowdScenario, GroupsScenario
from navexp.scenarios.pedestrians import PedestrianScenario


class PlotStyle(NamedTuple):
    """How a controller is drawn in every figure and replay (matplotlib names)."""

    label: str  # legend text
    color: str
    linestyle: str = "-"
    marker: str = "o"


class ControllerEntry(NamedTuple):
    """A registered controller (:data:`navexp.contracts.CONTROLLER`)."""

    config: type  # its config dataclass: frozen, a ``name`` and a ``d_safe`` field
    kernel: ModuleType  # its kernel module
    style: PlotStyle
    reference: str | None = None  # "module:function" of its NumPy law, or None
    overlay: str | None = None  # "module:function" drawing its view in replays, or None
    robots: tuple[str, ...] = ("dubins",)  # the robot models it drives (their actions)


class RobotModelEntry(NamedTuple):
    """A registered robot model (:data:`navexp.contracts.ROBOT_MODEL`)."""

    kernel: ModuleType
    unused_keys: tuple[str, ...] = ()  # robot keys that do not apply (canonical: default)


class CrowdModelEntry(NamedTuple):
    """A registered crowd model (:data:`navexp.contracts.CROWD_MODEL`)."""

    kernel: ModuleType


class ScenarioEntry(NamedTuple):
    """A registered scenario: its keys, its sampler class and the crowd models that apply."""

    config: type
    sampler: type
    crowd_models: tuple[str, ...]


CONTROLLERS = {
    "integrated": ControllerEntry(
        IntegratedControllerConfig,
        integrated,
        PlotStyle("integrated", "tab:blue", "-", "o"),
        reference="navexp.reference.laws:integrated_reference",
        overlay="navexp.analysis.overlays:integrated_overlay",
    ),
    "vo": ControllerEntry(
        VOControllerConfig,
        velocity_obstacle,
        PlotStyle("VO", "tab:orange", "--", "s"),
        reference="navexp.reference.laws:vo_reference",
        overlay="navexp.analysis.overlays:vo_overlay",
    ),
    "orca": ControllerEntry(
        OrcaControllerConfig,
        orca_robot,
        PlotStyle("ORCA", "tab:green", ":", "^"),
        robots=("holonomic",),
    ),
}
"""Controller name -> :class:`ControllerEntry`."""
ROBOT_MODELS = {
    "dubins": RobotModelEntry(dubins_car),
    "holonomic": RobotModelEntry(holonomic, unused_keys=("max_turn_rate",)),
}
"""Robot-model name (``robot.model``) -> :class:`RobotModelEntry`."""
CROWD_MODELS = {
    "linear": CrowdModelEntry(linear),
    "replay": CrowdModelEntry(replay),
    "orca": CrowdModelEntry(orca),
    "social_force": CrowdModelEntry(social_force),
}
"""Crowd-model name -> :class:`CrowdModelEntry`."""
SCENARIOS = {
    "crowd": ScenarioEntry(ScenarioConfig, CrowdScenario, ("linear", *REACTIVE_MODELS)),
    "groups": ScenarioEntry(ScenarioConfig, GroupsScenario, ("linear",)),
    "pedestrians": ScenarioEntry(
        PedestrianScenarioConfig, PedestrianScenario, ("replay", *REACTIVE_MODELS)
    ),
    "circle_crossing": ScenarioEntry(CrossingScenarioConfig, CrossingScenario, REACTIVE_MODELS),
    "square_crossing": ScenarioEntry(CrossingScenarioConfig, CrossingScenario, REACTIVE_MODELS),
}
"""Scenario name -> :class:`ScenarioEntry`."""

for _name, _entry in CONTROLLERS.items():
    contracts.check_plugin(contracts.CONTROLLER, _name, _entry.kernel, _entry.config)
for _name, _entry in ROBOT_MODELS.items():
    contracts.check_plugin(contracts.ROBOT_MODEL, _name, _entry.kernel)
for _name, _entry in CROWD_MODELS.items():
    contracts.check_plugin(contracts.CROWD_MODEL, _name, _entry.kernel)
for _name, _entry in SCENARIOS.items():
    contracts.check_plugin(contracts.SCENARIO_SAMPLER, _name, _entry.sampler, _entry.config)


def controller(name: str) -> ControllerEntry:
    """The entry of controller ``name``; :class:`ConfigError` in one line if there is none."""
    if name not in CONTROLLERS:
        raise ConfigError(f"controller {name!r}: no such controller (one of {tuple(CONTROLLERS)})")
    return CONTROLLERS[name]


def robot_model(name: str) -> RobotModelEntry:
    """The entry of robot model ``name``; :class:`ConfigError` in one line if there is none."""
    if name not in ROBOT_MODELS:
        raise ConfigError(
            f"robot.model={name!r}: no such robot model (one of {tuple(ROBOT_MODELS)})"
        )
    return ROBOT_MODELS[name]


def resolve(spec: str) -> Any:
    """The object a ``"module:function"`` entry names (a reference or an overlay)."""
    module, _, attribute = spec.partition(":")
    return getattr(importlib.import_module(module), attribute)
