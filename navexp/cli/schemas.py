"""The Hydra schemas of navexp's configs: a non-frozen copy of each config dataclass
(OmegaConf makes frozen ones read-only), and the top level of a run and of a replay."""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import MISSING, dataclass, field
from typing import Any


def _mutable(cls: type, **defaults: Any) -> type:
    """A non-frozen copy of a frozen config dataclass (OmegaConf makes frozen ones read-only),
    with some defaults replaced (a registry name as ``name``)."""
    hints = typing.get_type_hints(cls)
    specs = []
    for f in dataclasses.fields(cls):
        if f.name in defaults:
            default = field(default=defaults[f.name])
        elif f.default is not MISSING:
            default = field(default=f.default)
        else:
            default = field(default_factory=f.default_factory)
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


@dataclass
class ReplaySchema(RunSchema):
    """``pipelines/replay.py``: the run keys (to name a sweep point) and the episode."""

    episode: Any = None  # the episode to replay (required)
    fps: float = 10.0  # frames per second of the animation (one frame per period)
    formats: Any = ("gif",)  # gif (Pillow); mp4 too where ffmpeg is found
