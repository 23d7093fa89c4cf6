"""A process that saves one signature of a package kernel into kernel cache folders, each
at the same moment as another such process (module level, so that a spawned process can
import it): for ``tests/test_kernel_cache_lock.py``."""

import numba
from numba.core import types

from navexp.kernels import geometry, jit

SIGNATURES = [(types.float64,), (types.int64,)]


def save_into(folders, which, barrier):
    """Compile ``wrap_angle`` for signature ``which`` without a cache, then save it into
    each of ``folders`` in turn, each save after ``barrier`` (shared with the other
    process)."""
    dispatcher = numba.njit(geometry.wrap_angle.py_func)
    dispatcher.compile(SIGNATURES[which])
    compiled = dispatcher.overloads[SIGNATURES[which]]
    caches = []
    for folder in folders:
        numba.config.CACHE_DIR = folder  # as navexp.kernels.jit._dispatcher makes one
        caches.append(jit.FolderCache(geometry.wrap_angle.py_func))
    for cache in caches:
        barrier.wait()
        cache.save_overload(SIGNATURES[which], compiled)
