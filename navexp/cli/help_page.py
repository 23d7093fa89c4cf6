"""``simulate.py --help``: the groups and their options, and every key with its default,
unit and meaning, read from the config declarations (each field's comment in
:mod:`navexp.config`), so that the page cannot drift from the code."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from navexp import registry
from navexp.config.describe import field_comments
from navexp.config.groups import RobotConfig, SensorConfig, SimConfig
from navexp.config.scenarios import CrowdModelKeys

CONFIG_DIR = Path(__file__).resolve().parents[2] / "conf"  # the entry points' config folder
INTERNAL_GROUPS = ("schema", "hydra")
USAGE = """\
navexp simulate: run sweep points, one Parquet part each (README: "Your own study").

  python pipelines/simulate.py [-m] [GROUP=OPTION ...] [KEY=VALUE ...]

  -m              a sweep: one job per combination (KEY=a,b,c; 'KEY=range(1,5,0.5)')
  --cfg job       the composed config of one point (without -m)
  --hydra-help    Hydra's own flags (launchers: hydra/launcher=submitit_slurm, ...)
"""


def own_fields(cls: type, base: type | None = None) -> list[dataclasses.Field]:
    """``cls``'s fields, without those of ``base`` and without ``name``."""
    skip = {f.name for f in dataclasses.fields(base)} if base else set()
    return [f for f in dataclasses.fields(cls) if f.name not in skip | {"name"}]


def field_default(f: dataclasses.Field) -> str:
    """The default of the config field ``f`` as one writes it on the command line."""
    value = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def key_lines(group: str, cls: type, base: type | None = None) -> list[str]:
    """``  group.key = default    comment`` for each field of ``cls`` (less ``base``'s)."""
    comments = field_comments(cls)
    lines = []
    for f in own_fields(cls, base):
        left = f"  {group}.{f.name} = {field_default(f)}"
        lines.append(f"{left:<44} {comments.get(f.name, '')}".rstrip())
    return lines


def group_options(config_dir: Path) -> dict[str, list[str]]:
    """Each selectable group of ``config_dir`` -> its options (conf file names)."""
    groups = {}
    for folder in sorted(p for p in config_dir.iterdir() if p.is_dir()):
        if folder.name not in INTERNAL_GROUPS:
            groups[folder.name] = sorted(p.stem for p in folder.glob("*.yaml"))
    return groups


def help_page(config_dir: Path) -> str:
    """The whole page."""
    out = [USAGE, "Groups (GROUP=OPTION):"]
    for group, options in group_options(config_dir).items():
        out.append(f"  {group:<12} {', '.join(options)}")
    out += ["", "Keys (KEY=VALUE): default, then unit and meaning", "", "robot"]
    out += key_lines("robot", RobotConfig)
    for name, entry in registry.CONTROLLERS.items():
        out += ["", f"controller={name} (drives robot={', '.join(entry.robots)})"]
        out += key_lines("controller", entry.config)
    out += ["", "scenario (every scenario: how its crowd moves)"]
    out += key_lines("scenario", CrowdModelKeys)
    by_config: dict[type, list[str]] = {}
    for name, entry in registry.SCENARIOS.items():
        by_config.setdefault(entry.config, []).append(name)
    for config, names in by_config.items():
        out += ["", f"scenario={', '.join(names)}"]
        out += key_lines("scenario", config, CrowdModelKeys)
    out += ["", "sensor"] + key_lines("sensor", SensorConfig)
    out += ["", "sim"] + key_lines("sim", SimConfig)
    out += [
        "",
        "study = default                            the study's name: parts go to "
        "outputs/studies/<study> (study_dir)",
    ]
    return "\n".join(out) + "\n"
