"""Hydra glue (the only module that imports hydra): schemas in the ConfigStore,
the config-to-dataclass bridge, and the pre-flight check of a whole sweep.

Every group's node is backed by a dataclass schema of :mod:`navexp.config`, so
an unknown key or a wrong type fails at compose time. :func:`preflight` composes
every point of a sweep and validates it before any job starts, so bad input
fails at once with one line and exit status 2.
"""

from __future__ import annotations

import dataclasses
import itertools
import re
import sys
import typing
from dataclasses import MISSING, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from navexp import config as C

CONFIG_DIR = Path(__file__).resolve().parent.parent / "conf"
EXIT_BAD_CONFIG = 2


def _mutable(cls: type) -> type:
    """A non-frozen copy of a frozen config dataclass (OmegaConf makes frozen ones read-only)."""
    hints = typing.get_type_hints(cls)
    specs = []
    for f in dataclasses.fields(cls):
        default = (
            field(default=f.default)
            if f.default is not MISSING
            else field(default_factory=f.default_factory)
        )
        specs.append((f.name, hints[f.name], default))
    return dataclasses.make_dataclass(f"{cls.__name__}Schema", specs)


@dataclass
class RunSchema:
    """Top-level keys; the groups are typed by their own schemas."""

    robot: Any = MISSING
    controller: Any = MISSING
    scenario: Any = MISSING
    sensor: Any = MISSING
    sim: Any = MISSING
    study: str = "default"
    study_dir: str = "outputs/studies/${study}"


def register_configs() -> None:
    """Store the schemas: ``config_schema`` and ``<group>/<name>_schema``."""
    cs = ConfigStore.instance()
    cs.store(name="config_schema", node=RunSchema)
    cs.store(group="robot", name="robot_schema", node=_mutable(C.RobotConfig))
    cs.store(
        group="controller", name="integrated_schema", node=_mutable(C.IntegratedControllerConfig)
    )
    cs.store(group="controller", name="vo_schema", node=_mutable(C.VOControllerConfig))
    cs.store(group="scenario", name="crowd_schema", node=_mutable(C.ScenarioConfig))
    cs.store(group="scenario", name="pedestrians_schema", node=_mutable(C.PedestrianScenarioConfig))
    cs.store(group="sensor", name="sensor_schema", node=_mutable(C.SensorConfig))
    cs.store(group="sim", name="sim_schema", node=_mutable(C.SimConfig))


def resolved_dict(cfg: DictConfig) -> dict:
    """The resolved config as plain data, without Hydra's own node."""
    cfg = cfg.copy()
    with open_dict(cfg):
        cfg.pop("hydra", None)
    return OmegaConf.to_container(cfg, resolve=True)


def to_config(cfg: DictConfig) -> C.Config:
    """A validated :class:`navexp.config.Config` from a composed Hydra config."""
    return C.validate(C.config_from_dict(resolved_dict(cfg)))


def _sweep_points(overrides: list[str], sweeper_params: dict[str, str]) -> list[list[str]]:
    """Every combination of the sweep (config ``hydra.sweeper.params`` under the command line)."""
    parser = OverridesParser.create()
    cli = parser.parse_overrides(overrides)
    by_key = {o.get_key_element(): o for o in parser.parse_overrides(
        [f"{k}={v}" for k, v in sweeper_params.items()])}  # fmt: skip
    for o in cli:
        by_key[o.get_key_element()] = o
    axes = []
    for key, o in by_key.items():
        if o.is_sweep_override():
            axes.append([f"{key}={v}" for v in o.sweep_string_iterator()])
        else:
            axes.append([o.input_line])
    return [list(p) for p in itertools.product(*axes)] if axes else [[]]


def check_feasible(cfg: C.Config) -> None:
    """Sample the first episode's scenario: a crowd too dense to place fails here, not in a job."""
    from navexp.batch import episode_seeds
    from navexp.scenarios import build_scenario

    seed = episode_seeds(cfg, np.arange(1))[0]
    build_scenario(cfg.scenario, horizon=cfg.sim.max_time).sample(np.random.default_rng(seed))


def preflight(argv: list[str], config_name: str = "config") -> list[C.Config]:
    """Compose and validate every sweep point of a command line; return their configs.

    On a bad key, type or value print one line ``navexp: error: ...`` to stderr
    and exit with status 2, before anything runs or is written.
    """
    overrides = [a for a in argv if not a.startswith("-") and not a.startswith("hydra")]
    multirun = "-m" in argv or "--multirun" in argv
    try:
        GlobalHydra.instance().clear()
        with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
            parser = OverridesParser.create()
            base = [
                o.input_line for o in parser.parse_overrides(overrides) if not o.is_sweep_override()
            ]
            head = compose(config_name, overrides=base, return_hydra_config=True)
            params = head.hydra.sweeper.get("params")
            params = OmegaConf.to_container(params, resolve=False) if params else {}
            swept = {k: str(v) for k, v in params.items()} if multirun else {}
            points = _sweep_points(overrides, swept) if multirun else [overrides]
            configs = [to_config(compose(config_name, overrides=point)) for point in points]
            for run in configs:
                check_feasible(run)
    except (HydraException, OmegaConfBaseException, C.ConfigError, ValueError) as err:
        message = str(err).split("Config search path")[0]
        if err.__cause__ is not None and str(err.__cause__) not in message:
            message = f"{message}: {str(err.__cause__).splitlines()[0]}"
        message = " ".join(message.split())
        message = re.sub(
            r"To append to your config use \S+: ", "", message
        )  # not for typed configs
        message = re.sub(r" \w+_schema\b", "", message)  # schemas are not options to choose
        print(f"navexp: error: {message}", file=sys.stderr)
        sys.exit(EXIT_BAD_CONFIG)
    finally:
        GlobalHydra.instance().clear()
    return configs


register_configs()
