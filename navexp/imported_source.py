"""The source text of each navexp module as this process imported it.

A digest of the code a part or a kernel uses (:mod:`navexp.code_digest`) must be of the
code this process runs. A module's file read when a digest first needs it (at a run's
first kernel or first fingerprint, maybe minutes after ``import navexp``) may have been
edited meanwhile: a notebook left open while its author edits a module. The rows and
kernels of the code in memory would then be named by the digest of the code on disk:
the part stored as current for code that did not compute it, and an episode function
compiled from the old code cached in the new code's folder, where every later process
loads it. (numba's own key does not tell them apart where the edit leaves the function's
bytecode as it was: a constant of another module, such as the order of
:data:`navexp.config.groups.COLLISION_RULES`.)

So a finder first on ``sys.meta_path`` keeps each navexp module's text as its file is
when the module is imported, and the digests read that text. A module a digest reads
before it is imported is kept as read then, and imported only with that text. A module
is never imported again with other code (``importlib.reload``, IPython's autoreload):
that is refused with an ``ImportError`` that says to start a new process, and the
module keeps the code its digests are of.

This module imports no other navexp module: ``navexp/__init__.py`` imports it first.
"""

from __future__ import annotations

import functools
import importlib.abc
import sys
from pathlib import Path

PACKAGE = "navexp"
PACKAGE_DIR = Path(__file__).resolve().parent

_TEXTS: dict[str, str] = {}
"""Module name -> its source text as imported (or as first digested)."""


@functools.cache
def module_file(name: str) -> Path | None:
    """The source file of navexp module ``name``, or None if there is none."""
    parts = name.split(".")
    if parts[0] != PACKAGE:
        return None
    base = PACKAGE_DIR.joinpath(*parts[1:])
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def source_text(name: str) -> str:
    """The text of navexp module ``name`` as this process imported it; for a module not
    imported yet, its file's text now, which the module is then imported with or not at
    all."""
    text = _TEXTS.get(name)
    if text is None:
        text = _TEXTS.setdefault(name, module_file(name).read_text(encoding="utf-8"))
    return text


def keep_source(name: str) -> None:
    """Keep module ``name``'s text as its file is now, about to be imported; raise
    ``ImportError`` if a text other than that is kept for it already."""
    path = module_file(name)
    if path is None:
        return
    text = path.read_text(encoding="utf-8")
    if _TEXTS.setdefault(name, text) != text:
        raise ImportError(
            f"{path} changed after this process read it (to import or digest it), and "
            "its kernels and parts are named by the code it read: start a new Python "
            "process (in a notebook, restart its kernel) to run the code as it is now",
            name=name,
            path=str(path),
        )


class SourceKeeper(importlib.abc.MetaPathFinder):
    """Keeps each navexp module's text as it is imported (:func:`keep_source`); it finds
    no module itself, so the usual finders import it."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname.split(".")[0] == PACKAGE:
            keep_source(fullname)
        return None


if not any(isinstance(finder, SourceKeeper) for finder in sys.meta_path):
    sys.meta_path.insert(0, SourceKeeper())
    keep_source(PACKAGE)  # being imported: found before the keeper was there
    keep_source(__name__)
