"""How config groups check themselves: canonical values by declared type and one-line
rules (``bounds``, ``require``). Shared by every config group."""

from __future__ import annotations

import functools
import typing
from dataclasses import fields
from typing import Any

from navexp.errors import ConfigError


@functools.cache
def field_types(cls: type) -> dict[str, type]:
    """Field name -> declared type of a config dataclass (``X | None`` as ``X``)."""
    hints = typing.get_type_hints(cls)
    out = {}
    for f in fields(cls):
        args = [a for a in typing.get_args(hints[f.name]) if a is not type(None)]
        out[f.name] = args[0] if args else hints[f.name]
    return out


class ConfigGroup:
    """Base of the config groups: values canonical by their declared type, so that
    ``SimConfig(max_time=30)`` and Hydra's ``30.0`` are the same config (same seeds,
    same part). Each group's ``check(run)`` raises :class:`ConfigError` on its first
    broken rule."""

    def __post_init__(self) -> None:
        for name, kind in field_types(type(self)).items():
            value = getattr(self, name)
            if isinstance(value, bool) or value is None:
                continue
            if kind is float and isinstance(value, int):
                object.__setattr__(self, name, float(value))
            elif kind is int and isinstance(value, float) and value.is_integer():
                object.__setattr__(self, name, int(value))

    def memory_terms(self, run: Any) -> list[tuple[float, str, str]]:
        """``(bytes, key, what)`` of what this group allocates per running episode beyond
        what the memory plan counts itself (:mod:`navexp.sim.memory_plan`); most groups
        have none."""
        return []

    def in_effect(self, run: Any) -> dict[str, Any]:
        """Values recorded in place of a default that stands for another value (the
        integrated controller's ``gain``: null means ``1 / sim.dt``); most groups have
        none."""
        return {}

    def canonical(self, run: Any) -> ConfigGroup:
        """This group with values that equal their default in effect written as the default
        (so that both spellings name the same part); most groups have none."""
        return self


def require(ok: bool, key: str, value: Any, rule: str) -> None:
    """Raise ``ConfigError("key=value: must be rule")`` unless ``ok``."""
    if not ok:
        raise ConfigError(f"{key}={value!r}: must be {rule}")


def bounds(group: str, obj: Any, **rules: str) -> None:
    """Rules of the form ``name="> 0"``, ``name=">= 1"``, ``name="<= 1e6"`` (or a tuple of
    them) on ``obj``'s fields, in order."""
    compare = {">": float.__gt__, ">=": float.__ge__, "<=": float.__le__}
    for name, rule in rules.items():
        value = getattr(obj, name)
        for one in (rule,) if isinstance(rule, str) else rule:
            op, bound = one.split()
            require(compare[op](float(value), float(bound)), f"{group}.{name}", value, one)


def require_order(group: str, low: str, high: str, obj: Any) -> None:
    """``group.high >= group.low``."""
    lo, hi = getattr(obj, low), getattr(obj, high)
    require(hi >= lo, f"{group}.{high}", hi, f">= {group}.{low} ({lo})")
