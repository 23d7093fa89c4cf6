"""A sweep's points composed as Hydra composes each, with the shared work done once.

The points of a sweep mostly differ in values (``scenario.density=0.05``), not in
config-group choices (``scenario=groups``), and composing the defaults tree and its
files is nearly all of a compose (about 0.35 s on a 2-core VM): the 144 points of
``experiment=law`` took 53 s to compose one by one. Hydra composes a point in two
steps: the defaults list from the group overrides, then the value overrides applied
in their order to the composed config (``ConfigLoaderImpl._load_configuration_impl``).
:func:`compose_points` composes each distinct list of group overrides once and
applies each point's value overrides to a copy, with Hydra's own function for them,
then records the point's overrides in Hydra's node as Hydra does. An override is a
group override by Hydra's own test (``Overrides.__init__`` of its defaults list): its
key names a config group and its value is not a dict. A point that sets
``hydra.searchpath`` (which changes where groups are found) is composed on its own,
and so is one with a sweep in it (``a=1,2`` without ``-m``), for Hydra's own message.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator

from hydra import compose
from hydra._internal.config_loader_impl import ConfigLoaderImpl, get_overrides_dirname
from hydra._internal.config_repository import IConfigRepository
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override
from omegaconf import DictConfig


def compose_points(name: str, jobs: list[list[str]]) -> Iterator[DictConfig]:
    """Every job's config, as ``compose(name, job, return_hydra_config=True)`` gives it.

    Parameters
    ----------
    name : str
        The primary config's name.
    jobs : list of list of str
        Each point's overrides, as Hydra's basic sweeper gives them (one with a sweep
        left in it is composed alone, so that Hydra's compose raises its own error).

    Yields
    ------
    DictConfig
        One per job, in order, each composed when asked for (so that a bad point is
        found after the points before it); equal to composing each alone
        (``tests/test_configs.py`` compares them, Hydra's node included). Needs an
        initialized Hydra (``initialize_config_dir``); Hydra's errors are raised as
        its compose raises them.
    """
    parser = OverridesParser.create()
    loader = GlobalHydra.instance().config_loader()
    _, repo = loader._parse_overrides_and_create_caching_repo(name, [])
    bases: dict[tuple[str, ...], DictConfig] = {}
    for job in jobs:
        parsed = parser.parse_overrides(job)
        if any(
            o.is_sweep_override() or o.key_or_group.startswith("hydra.searchpath") for o in parsed
        ):
            yield compose(name, overrides=job, return_hydra_config=True)
            continue
        choices = [is_group_override(o, repo) for o in parsed]
        groups = tuple(o.input_line for o, choice in zip(parsed, choices, strict=True) if choice)
        if groups not in bases:
            bases[groups] = compose(name, overrides=list(groups), return_hydra_config=True)
        cfg = copy.deepcopy(bases[groups])
        values = [o for o, choice in zip(parsed, choices, strict=True) if not choice]
        ConfigLoaderImpl._apply_overrides_to_config(values, cfg)
        record_overrides(cfg, parsed)
        yield cfg


def is_group_override(override: Override, repo: IConfigRepository) -> bool:
    """Hydra's test: a config group's choice, not a value. (Taking a value for a choice
    would only cost a composition: Hydra composes it as a value.)"""
    return repo.group_exists(override.key_or_group) and not isinstance(override.value(), dict)


def record_overrides(cfg: DictConfig, parsed: list[Override]) -> None:
    """Hydra's record of a point's overrides in its node, as its loader writes it after
    the value overrides: ``hydra.overrides`` and ``hydra.job.override_dirname``."""
    task = [o for o in parsed if not o.is_hydra_override()]
    cfg.hydra.overrides.hydra.clear()
    cfg.hydra.overrides.task.clear()
    for o in parsed:
        (cfg.hydra.overrides.hydra if o.is_hydra_override() else cfg.hydra.overrides.task).append(
            o.input_line
        )
    dirname = cfg.hydra.job.config.override_dirname
    cfg.hydra.job.override_dirname = get_overrides_dirname(
        overrides=task,
        kv_sep=dirname.kv_sep,
        item_sep=dirname.item_sep,
        exclude_keys=dirname.exclude_keys,
    )
