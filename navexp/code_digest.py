"""Digests of the code a computation really uses: a module's source and everything it
imports, transitively, with docstrings, comments and layout left out.

Used for two things that must go stale exactly when their code changes:
a part's fingerprint (:mod:`navexp.study.fingerprint`) and each kernel's numba
cache folder (:mod:`navexp.kernels.jit`). Imports are read from the source (no
module is executed): ``import navexp.x``, ``from navexp.x import y`` (``y`` a
module or a name in ``navexp.x``) and their relative forms. A package's
``__init__`` counts only where it is imported by name, not as the parent of a
submodule. :data:`BOUNDARY` modules are not followed: the registry joins every
name to every plugin, and a part's own plugins are roots of its digest instead.
Normalised source is the module's syntax tree (``ast.dump``) without its
docstrings, so a comment, a docstring or a reformatting changes no digest.
The text digested is each module's as this process imported it
(:mod:`navexp.imported_source`), not its file's at the time of the digest: a file
edited while a process runs leaves that process's digests of the code it runs.

Parsing and dumping every module took about 0.3 s of each process's import of navexp
(every command, every worker). So each file's parse (its import statements as
written, and its normalised source) is kept under the cache root
(:func:`navexp.environment.cache_root`), in ``syntax/``, named by a digest of the
Python version and the file's text: an edited file is another entry, so an entry
is never stale. An entry that cannot be read is parsed again; one that cannot be
written is not kept.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
import os
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path

from navexp.environment import cache_root
from navexp.errors import ConfigError
from navexp.imported_source import PACKAGE, module_file, source_text

BOUNDARY = frozenset({"navexp.registry"})
"""Modules whose imports are not followed (see the module docstring)."""


_BLOCKS = ("body", "orelse", "finalbody", "handlers", "cases")
"""The fields of a statement (or of an ``except`` or ``case`` clause) that hold statements."""


def _statements(body: list) -> Iterable[ast.stmt]:
    """Every statement of ``body``, nested ones included. Imports, classes and functions
    are statements, so this finds all of them without visiting any expression."""
    for node in body:
        if isinstance(node, ast.stmt):
            yield node
        for block in _BLOCKS:
            yield from _statements(getattr(node, block, ()))


def _absolute(name: str, module: str | None, level: int) -> str:
    if level == 0:
        return module or ""
    is_package = module_file(name).name == "__init__.py"
    base = name.split(".")[: len(name.split(".")) - level + (1 if is_package else 0)]
    return ".".join(base + ([module] if module else []))


def imports_of(name: str) -> tuple[str, ...]:
    """The navexp modules that module ``name`` imports (anywhere in its source)."""
    return _read(name)[0]


def closure(roots: Iterable[str]) -> tuple[str, ...]:
    """``roots`` and every navexp module they import, transitively (not through
    :data:`BOUNDARY`), sorted. A root outside the package is refused
    (:class:`~navexp.errors.ConfigError`): its code could change unseen."""
    seen: set[str] = set()
    todo = list(roots)
    for root in todo:
        if module_file(root) is None:  # its code could change unseen: refuse, never skip
            raise ConfigError(
                f"module {root!r} is not a module of the {PACKAGE} package, so its code "
                f"cannot be digested: a plugin's modules must lie in {PACKAGE}/"
            )
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        if name not in BOUNDARY:
            todo.extend(imports_of(name))
    return tuple(sorted(seen - BOUNDARY))


def _written_imports(tree: ast.Module) -> list[list]:
    """The module's import statements as written: ``[module, level, names]`` each, with
    ``names`` None for ``import module``."""
    written = []
    for node in _statements(tree.body):
        if isinstance(node, ast.Import):
            written.extend([a.name, 0, None] for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            written.append([node.module, node.level, [a.name for a in node.names]])
    return written


def _imports(name: str, written: list[list]) -> tuple[str, ...]:
    """The navexp modules that ``written`` (module ``name``'s imports) names."""
    found: set[str] = set()
    for module, level, names in written:
        if names is None:
            found.add(module)
            continue
        source = _absolute(name, module, level)
        for alias in names:
            sub = f"{source}.{alias}"
            found.add(sub if module_file(sub) else source)
    return tuple(sorted(m for m in found if module_file(m) is not None))


def _drop_docstrings(tree: ast.Module) -> None:
    for node in (tree, *_statements(tree.body)):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                if isinstance(body[0].value.value, str):
                    node.body = body[1:] or [ast.Pass()]


@functools.cache
def _read(name: str) -> tuple[tuple[str, ...], str]:
    """Module ``name``'s imports (:func:`imports_of`) and normalised source
    (:func:`normalised_source`), from one parse of its file (kept: the module docstring)."""
    path = module_file(name)
    written, normalised = parsed(source_text(name), str(path))
    return _imports(name, written), normalised


def parsed(text: str, filename: str) -> tuple[list[list], str]:
    """A source text's imports as written and its normalised source: from its entry in
    the cache's ``syntax/`` if there is one, else parsed (and the entry written)."""
    key = hashlib.sha256(f"{sys.version}\0{text}".encode("utf-8", "surrogatepass"))
    entry = cache_root()[1] / "syntax" / f"{key.hexdigest()[:32]}.json"
    try:
        kept = json.loads(entry.read_text())
        if isinstance(kept["imports"], list) and isinstance(kept["normalised"], str):
            return kept["imports"], kept["normalised"]
    except (OSError, ValueError, KeyError, TypeError):
        pass  # no entry, or a damaged one: parsed again
    tree = ast.parse(text, filename=filename)
    written = _written_imports(tree)
    _drop_docstrings(tree)
    normalised = ast.dump(tree, annotate_fields=False, include_attributes=False)
    _keep(entry, {"imports": written, "normalised": normalised})
    return written, normalised


def _keep(entry: Path, content: dict) -> None:
    """Write ``entry`` whole or not at all (a temporary file renamed); nothing if the
    cache cannot be written."""
    temp = None
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(
            "w", dir=entry.parent, prefix=".", suffix=".tmp", delete=False
        ) as out:
            temp = Path(out.name)
            json.dump(content, out)
        os.replace(temp, entry)
    except OSError:
        if temp is not None:
            temp.unlink(missing_ok=True)


def normalised_source(name: str) -> str:
    """Module ``name``'s syntax tree without docstrings, as text (no comments, no layout)."""
    return _read(name)[1]


def code_digest(roots: Iterable[str], *extra: str) -> str:
    """A 16-hex digest of the normalised source of ``closure(roots)`` and ``extra`` texts."""
    digest = hashlib.sha256()
    for name in closure(roots):
        digest.update(f"{name}\0{normalised_source(name)}\0".encode())
    for text in extra:
        digest.update(f"{text}\0".encode())
    return digest.hexdigest()[:16]
