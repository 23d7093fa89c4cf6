"""One line for a configuration error: Hydra's and OmegaConf's messages without their
search paths and hints, an unknown key with the closest valid ones (of a run's schemas,
or of an analysis pipeline's config file), a key of another controller or scenario with
how to choose it or sweep it."""

from __future__ import annotations

import dataclasses
import difflib
import re

from navexp import registry
from navexp import run_config as C
from navexp.cli.schemas import ReplaySchema, RunSchema

UNREGISTERED = re.compile(r"Could not load 'schema/(controller|scenario)/(\w+)'")
"""Hydra's message for a conf file whose schema the registry does not store."""
UNKNOWN_KEY = re.compile(r"Could not override '([\w.]+)'.*Key '(\w+)' not in '(\w+)'")
"""Hydra's message for an override of a key its schema does not have."""
NOT_IN_STRUCT = re.compile(r"Could not override '([\w.]+)'.*Key '\w+' is not in struct")
"""Hydra's message for an override of a key an untyped config file does not have."""


def schema_fields() -> dict[str, tuple[str, ...]]:
    """Each schema's name (as Hydra's messages give it) -> its keys; the run's top level
    also offers the group names."""
    out = {
        s.__name__: tuple(f.name for f in dataclasses.fields(s)) for s in (RunSchema, ReplaySchema)
    }
    classes = [c for group in C.GROUP_CLASSES.values() for c in group]
    for cls in classes:
        out[f"{cls.__name__}Schema"] = tuple(f.name for f in dataclasses.fields(cls))
    return out


def unknown_key_line(full_key: str, schema: str) -> str:
    """An unknown key with the closest valid keys, or, for a key of another controller or
    scenario, which ones have it and how to sweep it."""
    group, _, key = full_key.rpartition(".")
    known = schema_fields().get(schema, ())
    entries = {"controller": registry.CONTROLLERS, "scenario": registry.SCENARIOS}.get(group, {})
    here = [n for n, e in entries.items() if f"{e.config.__name__}Schema" == schema]
    owners = [
        n for n, e in entries.items() if key in {f.name for f in dataclasses.fields(e.config)}
    ]
    if owners:
        return (
            f"{full_key}: not a key of {group}={','.join(here)}; {group}={','.join(owners)} "
            f"{'has' if len(owners) == 1 else 'have'} it: choose it ({group}={owners[0]}), or "
            "in a sweep over several, set the key in a command of its own (README, 'Your own "
            "study')"
        )
    prefix = f"{group}." if group else ""
    return closest_keys_line(full_key, [prefix + k for k in known])


def closest_keys_line(full_key: str, known: list[str]) -> str:
    """An unknown key with the closest of the ``known`` keys (dotted names), by its last
    part among those of the same parent (by the whole name if none has it); all of them
    if none is close."""
    parent, _, key = full_key.rpartition(".")
    siblings = {k.rpartition(".")[2]: k for k in known if k.rpartition(".")[0] == parent}
    if siblings:
        close = [siblings[c] for c in difflib.get_close_matches(key, siblings, n=3, cutoff=0.6)]
    else:
        close = difflib.get_close_matches(full_key, known, n=3, cutoff=0.6)
    if close:
        return f"{full_key}: unknown key: did you mean {' or '.join(close)}?"
    if known:
        return f"{full_key}: unknown key (known: {', '.join(known)})"
    return f"{full_key}: unknown key"


def error_line(err: BaseException, known: list[str] | None = None) -> str:
    """One line for a configuration error: the message (without Hydra's search path and
    its hint to append keys with ``+``, which typed configs refuse) and its cause.
    ``known``: the keys of an untyped config (an analysis pipeline's), for the closest
    ones to a key it does not have."""
    text = str(err).split("Config search path")[0]
    unregistered = UNREGISTERED.search(text)
    if unregistered:
        group, name = unregistered.groups()
        entries = {"controller": registry.CONTROLLERS, "scenario": registry.SCENARIOS}[group]
        return (
            f"{group}={name}: conf/{group}/{name}.yaml exists but navexp/registry.py has no "
            f"entry {name!r} (it has {', '.join(entries)}); add one (docs/extending.md: How to add a "
            f"controller)"
        )
    lines = [ln for ln in text.splitlines() if not ln.startswith("To append to your config use")]
    message = " ".join(" ".join(lines).split())
    cause = err.__cause__
    unknown = UNKNOWN_KEY.search(f"{message} {cause or ''}")
    if unknown:
        full_key, _, schema = unknown.groups()
        return unknown_key_line(full_key, schema)
    not_in_struct = NOT_IN_STRUCT.search(f"{message} {cause or ''}")
    if not_in_struct and known is not None:
        return closest_keys_line(not_in_struct.group(1), known)
    if cause is not None and str(cause) and str(cause).splitlines()[0] not in message:
        message = f"{message}: {str(cause).splitlines()[0]}"
    return message
