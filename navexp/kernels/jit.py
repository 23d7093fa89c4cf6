"""The project's numba decorator: ``njit`` with on-disk caching and fast math off.

Numba's cache is keyed by the calling file only: after editing a kernel that
another module's kernel calls, clear ``__pycache__`` (or set ``NUMBA_CACHE_DIR``)
so the caller is recompiled.
"""

import numba

jit = numba.njit(cache=True, nogil=True)
"""Decorator for serial kernels."""


def jit_parallel(func):
    """Compile ``func`` with ``parallel=True`` (for ``prange`` over episodes)."""
    return numba.njit(cache=True, nogil=True, parallel=True)(func)
