"""Kernel templates and the plugin hooks bound into them.

A template is a plain function that calls plugin hooks by name
(``controller_decide``, ``crowd_place``, ...). Its module declares each such name
as :func:`unbound`, so the template reads and lints as ordinary code; :func:`bind`
makes a copy whose globals hold one plugin's kernels, which numba then compiles
with the hooks inlined as globals (no dispatch per step).
"""

import types


def unbound(*args):
    """Placeholder of a hook a template calls; :func:`bind` replaces it."""
    raise NotImplementedError("a kernel template's hook was called before it was bound")


def bind(template, globals_: dict, name: str) -> types.FunctionType:
    """A copy of ``template`` whose globals are ``globals_`` (numba compiles and caches it
    under ``name``, in the template file's cache). Every hook the template calls must be
    bound: one left :func:`unbound` raises ``ValueError`` naming it."""
    missing = [n for n in template.__code__.co_names if globals_.get(n) is unbound]
    if missing:
        raise ValueError(f"{template.__name__}: hooks not bound: {', '.join(missing)}")
    func = types.FunctionType(template.__code__, globals_, name)
    func.__qualname__ = name
    return func
