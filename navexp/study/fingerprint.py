"""A part's fingerprint: a digest of exactly what can change its rows.

``<code digest>-<data digest>``. The code digest (:func:`navexp.code_digest.code_digest`)
covers the normalised source of the modules that the shared episode machinery
(:data:`SHARED_ROOT`: the batch runner, the episode loop, sensing, contacts, the
run's config) and the part's own plugins import, transitively: its controller's
config and kernel modules, its crowd model's kernel module, its scenario's config
and sampler modules; plus which modules its registry entries name, and the numpy
and numba versions. The data digest covers the contents of the data files its
episodes read (recorded pedestrians).

So adding a controller, or editing one, leaves the parts of every other
controller current; a docstring or a comment changes nothing; a change to the
shared machinery makes every part stale.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import numba
import numpy

from navexp import registry
from navexp.code_digest import closure, code_digest
from navexp.sim.scenario import scenario_of

SHARED_ROOT = "navexp.sim.batch"
"""The module whose imports are the machinery every episode runs."""


def plugin_modules(cfg) -> tuple[str, ...]:
    """The modules of a run's own registry entries (controller, robot model, crowd model,
    scenario)."""
    controller = registry.CONTROLLERS[cfg.controller.name]
    crowd = registry.CROWD_MODELS[cfg.scenario.crowd_model]
    scenario = registry.SCENARIOS[cfg.scenario.name]
    return (
        controller.config.__module__,
        controller.kernel.__name__,
        registry.ROBOT_MODELS[cfg.robot.model].kernel.__name__,
        crowd.kernel.__name__,
        scenario.config.__module__,
        scenario.sampler.__module__,
    )


def entries_text(cfg) -> str:
    """What a run's registry entries name (a re-pointed entry changes the fingerprint)."""
    controller = registry.CONTROLLERS[cfg.controller.name]
    scenario = registry.SCENARIOS[cfg.scenario.name]
    return (
        f"controller {cfg.controller.name}: {controller.config.__qualname__} "
        f"{controller.kernel.__name__}; robot model {cfg.robot.model}: "
        f"{registry.ROBOT_MODELS[cfg.robot.model].kernel.__name__}; crowd model {cfg.scenario.crowd_model}: "
        f"{registry.CROWD_MODELS[cfg.scenario.crowd_model].kernel.__name__}; scenario "
        f"{cfg.scenario.name}: {scenario.config.__qualname__} {scenario.sampler.__qualname__}"
    )


def part_modules(cfg) -> tuple[str, ...]:
    """Every module whose code a run's rows depend on (sorted)."""
    return closure((SHARED_ROOT, *plugin_modules(cfg)))


@functools.cache
def _code_fingerprint(roots: tuple[str, ...], entries: str) -> str:
    versions = f"numpy {numpy.__version__} numba {numba.__version__}"
    return code_digest(roots, entries, versions)


def code_fingerprint(cfg) -> str:
    """The code digest of a run (see the module docstring)."""
    return _code_fingerprint((SHARED_ROOT, *plugin_modules(cfg)), entries_text(cfg))


@functools.cache
def _file_digest(path: str, mtime_ns: int, size: int) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def data_files(cfg) -> tuple[str, ...]:
    """The data files a run's episodes depend on (absolute paths; none for synthetic crowds)."""
    return scenario_of(cfg).data_files


def part_fingerprint(cfg) -> str:
    """``<code digest>-<digest of the data files>`` of a run (see the module docstring)."""
    data = hashlib.sha256()
    for file in data_files(cfg):
        stat = Path(file).stat()
        data.update(_file_digest(file, stat.st_mtime_ns, stat.st_size).encode())
    return f"{code_fingerprint(cfg)}-{data.hexdigest()[:16]}"
