"""A process that saves one signature of a package kernel into kernel cache folders, each
at the same moment as another such process (module level, so that a spawned process can
import it), and what a folder then loads: for ``tests/test_kernel_cache_lock.py`` and
``tests/test_kernel_cache_damage.py``."""

import numba
from numba.core import types
from numba.core.registry import cpu_target

from navexp.kernels import geometry, jit

SIGNATURES = [(types.float64,), (types.int64,)]


def compiled(which):
    """``wrap_angle`` compiled for signature ``which``, without a cache."""
    dispatcher = numba.njit(geometry.wrap_angle.py_func)
    dispatcher.compile(SIGNATURES[which])
    return dispatcher.overloads[SIGNATURES[which]]


def save_into(folders, which, barrier):
    """Save :func:`compiled` ``(which)`` into each of ``folders`` in turn, each save after
    ``barrier`` (shared with the other process; a broken or late one ends this one)."""
    result = compiled(which)
    caches = []
    for folder in folders:
        numba.config.CACHE_DIR = folder  # as navexp.kernels.jit._dispatcher makes one
        caches.append(jit.FolderCache(geometry.wrap_angle.py_func))
    for cache in caches:
        barrier.wait(timeout=60)
        cache.save_overload(SIGNATURES[which], result)


def loaded(folder, monkeypatch):
    """What each signature's load from ``folder`` gives: its own code, none, or another's."""
    monkeypatch.setattr(numba.config, "CACHE_DIR", folder)  # as jit._dispatcher makes one
    cache = jit.FolderCache(geometry.wrap_angle.py_func)
    found = []
    for signature in SIGNATURES:
        compiled = cache.load_overload(signature, cpu_target.target_context)
        if compiled is None:
            found.append("lost")
        else:
            found.append("own" if tuple(compiled.signature.args) == signature else "other's")
    return found
