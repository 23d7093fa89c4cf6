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
"""

from __future__ import annotations

import ast
import functools
import hashlib
from collections.abc import Iterable
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
PACKAGE = "navexp"
BOUNDARY = frozenset({"navexp.registry"})
"""Modules whose imports are not followed (see the module docstring)."""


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
    :data:`BOUNDARY`), sorted."""
    seen: set[str] = set()
    todo = [r for r in roots if module_file(r) is not None]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        if name not in BOUNDARY:
            todo.extend(imports_of(name))
    return tuple(sorted(seen - BOUNDARY))


def _imports(name: str, tree: ast.Module) -> tuple[str, ...]:
    found: set[str] = set()
    for node in _statements(tree.body):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            source = _absolute(name, node.module, node.level)
            for alias in node.names:
                sub = f"{source}.{alias.name}"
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
    (:func:`normalised_source`), from one parse of its file."""
    path = module_file(name)
    tree = ast.parse(path.read_text(), filename=str(path))
    imports = _imports(name, tree)
    _drop_docstrings(tree)
    return imports, ast.dump(tree, annotate_fields=False, include_attributes=False)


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
