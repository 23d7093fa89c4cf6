"""The project's numba decorators: ``njit`` with on-disk caching and fast math off.

numba's own cache notices only edits to the file of the function it compiled
(an episode kernel lives in ``episode.py`` but calls every other kernel). So the
cache folder is named by a digest of all jitted source (``navexp/kernels`` and
``navexp/scenarios``) and the numba version: after any edit the next run
compiles afresh, with no cache to delete by hand. It lies under
``$NAVEXP_CACHE_DIR`` (default ``~/.cache/navexp``); a ``NUMBA_CACHE_DIR`` set
by the user wins. Old folders are not removed (each is a few MB).
"""

import hashlib
import os
from pathlib import Path

import numba

JITTED_SOURCES = ("kernels", "scenarios")  # folders of navexp/ that hold @jit code


def kernel_cache_dir() -> Path:
    """The numba cache folder of this version of the kernels."""
    package = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256(numba.__version__.encode())
    for folder in JITTED_SOURCES:
        for file in sorted((package / folder).rglob("*.py")):
            digest.update(str(file.relative_to(package)).encode() + b"\0" + file.read_bytes())
    default = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "navexp"
    root = Path(os.environ.get("NAVEXP_CACHE_DIR") or default)
    return root / f"numba-{digest.hexdigest()[:16]}"


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(kernel_cache_dir())  # read when each function is decorated

jit = numba.njit(cache=True, nogil=True)
"""Decorator for serial kernels."""


def jit_parallel(func):
    """Compile ``func`` with ``parallel=True`` (for ``prange`` over episodes)."""
    return numba.njit(cache=True, nogil=True, parallel=True)(func)
