"""``--help`` of the analysis pipelines (``plot.py``, ``compare.py``, ``replay.py``,
``envelope.py``, ``benchmark.py``): the pipeline's docstring, then each key of its
config file (``conf/<name>.yaml``) with its default and the comment on its line, so that
the page cannot drift from the file. The same keys name the closest ones to a
misspelled key (:func:`navexp.cli.error_lines.error_line`).

``simulate.py --help`` is :mod:`navexp.cli.help_page`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import NamedTuple

from navexp.cli.help_page import CONFIG_DIR, field_default, own_fields
from navexp.cli.schemas import RunSchema
from navexp.config.describe import field_comments

KEY_LINE = re.compile(
    r"^(?P<indent> *)(?P<key>\w+):(?: +(?P<value>.*?))?\s*(?:(?<=\s)#\s*(?P<comment>.*))?$"
)
"""A YAML line ``key: value  # comment`` (the comment starts at `` #``, as in YAML)."""
NOT_PIPELINE_KEYS = ("defaults", "hydra")  # Hydra's: the defaults list, Hydra's own settings


class Pipeline(NamedTuple):
    """An analysis pipeline: what its ``--help`` and its error lines are made of."""

    doc: str  # its module docstring: what it does, how it is called, what it writes
    config_name: str  # its config file, conf/<config_name>.yaml
    schema: type | None = None  # a schema whose own fields are keys too (replay's)


class Key(NamedTuple):
    """A key of a pipeline's config: its dotted name, its default as written, its meaning."""

    name: str
    default: str
    meaning: str


def config_file_keys(path: Path) -> list[Key]:
    """Each key of the config file ``path`` whose value is given (a nested one dotted),
    but for Hydra's ``defaults`` list and ``hydra`` settings."""
    keys = []
    parents: list[tuple[int, str]] = []  # (indent, key) of the mappings the line is in
    for line in path.read_text().splitlines():
        match = KEY_LINE.match(line)
        if not match:
            continue  # a comment, a blank line, an item of a list
        indent = len(match["indent"])
        while parents and parents[-1][0] >= indent:
            parents.pop()
        name = ".".join([p for _, p in parents] + [match["key"]])
        if name.split(".")[0] in NOT_PIPELINE_KEYS:
            parents.append((indent, match["key"]))
            continue
        if match["value"]:
            keys.append(Key(name, match["value"], match["comment"] or ""))
        else:  # a mapping: its keys follow, indented
            parents.append((indent, match["key"]))
    return keys


def pipeline_keys(pipeline: Pipeline) -> list[Key]:
    """The pipeline's keys: its config file's, then its schema's own fields that the file
    does not set (with the comments of their declarations)."""
    keys = config_file_keys(CONFIG_DIR / f"{pipeline.config_name}.yaml")
    if pipeline.schema is not None:
        named = {k.name for k in keys}
        comments = field_comments(pipeline.schema)
        keys += [
            Key(f.name, field_default(f), comments.get(f.name, ""))
            for f in own_fields(pipeline.schema, RunSchema)
            if f.name not in named
        ]
    return keys


def pipeline_help_page(pipeline: Pipeline) -> str:
    """The whole ``--help`` page of ``pipeline``."""
    doc = pipeline.doc.strip().splitlines()
    out = [f"navexp {pipeline.config_name}: {doc[0]}", *doc[1:], ""]
    out += ["Keys (KEY=VALUE): default, then meaning"]
    for key in pipeline_keys(pipeline):
        left = f"  {key.name} = {key.default}"
        out.append(f"{left:<44} {key.meaning}".rstrip())
    if pipeline.schema is not None and issubclass(pipeline.schema, RunSchema):
        out += [
            "  and the run keys of simulate.py --help (controller=..., scenario.density=...),",
            "  which pick the sweep point",
        ]
    out += ["", "  --hydra-help    Hydra's own flags"]
    return "\n".join(out) + "\n"
