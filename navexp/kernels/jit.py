"""The project's numba decorators: ``njit`` with on-disk caching and fast math off.

numba's own cache notices only edits to the file of the function it compiled
(an episode kernel lives in ``episode.py`` but calls every other kernel). So the
cache folder is named by a digest of all jitted source (``navexp/kernels`` and
``navexp/scenarios``) and the numba version: after any edit the next run
compiles afresh, with no cache to delete by hand. It lies under
``$NAVEXP_CACHE_DIR`` (default ``~/.cache/navexp``); a ``NUMBA_CACHE_DIR`` set
by the user is the root instead, and the digest's folder lies inside it. Old
folders are not removed (each is a few MB).

A cache folder that cannot be written is never silently replaced: numba would
fall back to ``__pycache__`` beside the source, whose entries outlive an edit of
another file. The kernels are then compiled without a cache, and
:func:`check_kernel_cache` (called before any run) refuses with one line.
"""

import hashlib
import os
import tempfile
from pathlib import Path

import numba

from navexp.errors import ConfigError

JITTED_SOURCES = ("kernels", "scenarios")  # folders of navexp/ that hold @jit code


def kernel_digest() -> str:
    """A digest of every jitted source file and the numba version."""
    package = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256(numba.__version__.encode())
    for folder in JITTED_SOURCES:
        for file in sorted((package / folder).rglob("*.py")):
            digest.update(str(file.relative_to(package)).encode() + b"\0" + file.read_bytes())
    return digest.hexdigest()[:16]


def cache_root() -> tuple[str, Path]:
    """The variable that names the cache root (or the default's) and the root."""
    for variable in ("NUMBA_CACHE_DIR", "NAVEXP_CACHE_DIR"):
        if os.environ.get(variable):
            return variable, Path(os.environ[variable])
    default = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "navexp"
    return "NAVEXP_CACHE_DIR", default


def kernel_cache_dir() -> Path:
    """The numba cache folder of this version of the kernels."""
    return cache_root()[1] / f"numba-{kernel_digest()}"


def cache_problem(folder: Path) -> str | None:
    """Why kernels cannot be cached in ``folder`` (None: they can): it is created and a
    file is written and removed in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-"):
            pass
    except OSError as err:
        variable, root = cache_root()
        return (
            f"{variable}={str(root)!r}: the kernel cache folder {folder} cannot be written "
            f"({err.strerror or err}); set {variable} to a writable folder"
        )
    return None


CACHE_DIR = kernel_cache_dir()
CACHE_PROBLEM = cache_problem(CACHE_DIR)
numba.config.CACHE_DIR = str(CACHE_DIR)  # read when each function is decorated
CACHE = CACHE_PROBLEM is None


def check_kernel_cache() -> None:
    """Raise :class:`ConfigError` if the kernel cache folder cannot be written."""
    if CACHE_PROBLEM:
        raise ConfigError(CACHE_PROBLEM)


jit = numba.njit(cache=CACHE, nogil=True)
"""Decorator for serial kernels."""


def jit_parallel(func):
    """Compile ``func`` with ``parallel=True`` (for ``prange`` over episodes)."""
    return numba.njit(cache=CACHE, nogil=True, parallel=True)(func)
