"""The project's numba decorators: ``njit`` with on-disk caching and fast math off.

numba's own cache notices only edits to the file of the function it compiled
(an episode kernel lives in ``episode.py`` but calls every other kernel). So each
function is cached in a folder named by the digest of the code it really uses
(:func:`kernel_digest`): its module and every navexp module that imports,
transitively, plus the modules of the kernels bound into it (an episode kernel's
controller and crowd model), and the numba version. After an edit only the
kernels whose code changed compile again, with no cache to delete by hand. The
folders lie under ``$NAVEXP_CACHE_DIR`` (default ``~/.cache/navexp``); a
``NUMBA_CACHE_DIR`` set by the user is the root instead. Old folders are not
removed (each is a few MB at most).

A function outside the package (a test's helper kernel) is compiled without a
cache: its imports are not followed, so its folder could not tell when a navexp
kernel it calls changes, and numba would load the old code.

A cache root that cannot be written is never silently replaced: numba would
fall back to ``__pycache__`` beside the source, whose entries outlive an edit of
another file. The kernels are then compiled without a cache, and
:func:`check_kernel_cache` (called before any run) refuses with one line.
"""

import os
import tempfile
from pathlib import Path

import numba

from navexp.code_digest import code_digest, module_file
from navexp.errors import ConfigError


def bound_modules(func, seen: set | None = None) -> set[str]:
    """The module of ``func`` and of every numba kernel its code names through its
    globals, transitively (the controller and crowd model bound into an episode kernel)."""
    seen = set() if seen is None else seen
    modules = {func.__globals__.get("__name__", func.__module__)}
    for name in func.__code__.co_names:
        value = func.__globals__.get(name)
        py_func = getattr(value, "py_func", None)
        if py_func is not None and id(py_func) not in seen:
            seen.add(id(py_func))
            modules |= bound_modules(py_func, seen)
    return modules


def kernel_digest(func) -> str:
    """A digest of the code ``func`` runs (see the module docstring) and the numba version."""
    return code_digest(sorted(bound_modules(func)), f"numba {numba.__version__}")


def cache_root() -> tuple[str, Path]:
    """The variable that names the cache root (or the default's) and the root."""
    for variable in ("NUMBA_CACHE_DIR", "NAVEXP_CACHE_DIR"):
        if os.environ.get(variable):
            return variable, Path(os.environ[variable])
    default = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "navexp"
    return "NAVEXP_CACHE_DIR", default


def kernel_cache_dir(func) -> Path:
    """The numba cache folder of ``func`` as its code is now."""
    return cache_root()[1] / f"numba-{kernel_digest(func)}"


def is_cached(dispatcher) -> bool:
    """Whether numba has ``dispatcher``'s function cached on disk as its code is now (an
    index file in its folder; a first call then loads instead of compiling)."""
    name = dispatcher.py_func.__name__
    return any(kernel_cache_dir(dispatcher.py_func).rglob(f"*.{name}-*.nbi"))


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


CACHE_PROBLEM = cache_problem(cache_root()[1])
CACHE = CACHE_PROBLEM is None


def check_kernel_cache() -> None:
    """Raise :class:`ConfigError` if the kernel cache folder cannot be written."""
    if CACHE_PROBLEM:
        raise ConfigError(CACHE_PROBLEM)


def _compile(func, signature=None, **options):
    cache = CACHE and module_file(func.__module__) is not None  # see the module docstring
    if cache:
        numba.config.CACHE_DIR = str(kernel_cache_dir(func))  # read as it is decorated
    signatures = () if signature is None else (signature,)
    return numba.njit(*signatures, cache=cache, nogil=True, **options)(func)


def jit(func):
    """Compile ``func`` as a serial kernel, cached by the code it uses."""
    return _compile(func)


def jit_parallel(func, signature=None):
    """Compile ``func`` with ``parallel=True`` (for ``prange`` over episodes); with a
    ``signature``, for those argument types alone, now (numba compiles no other)."""
    return _compile(func, signature, parallel=True)
