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
removed (each is a few MB at most). numba's files lie in the folder itself, not
in the subfolder numba would make for each source folder, so another copy of the
project (a second clone, a test's copy) loads what this one compiled
(:class:`FolderCache`).

A kernel's own code has no wrapper for calls from Python; a call from Python runs a
twin with one, cached beside it in the folder's name plus ``-python`` (:class:`Kernel`).

A kernel that only reads and writes the arrays it is given, allocates none and
returns none (the hooks called every period and their helpers) is compiled by
:func:`jit_borrowing`: numba counts no references in it. Its callers own the arrays
for the whole call, so counting them in it only costs time: an atomic increment and
decrement for every array of every record it is passed, at every call (about 40 ns
for a record of six arrays). Every other kernel counts them (:func:`jit`); numba would
otherwise give a kernel the setting of the one that compiles it first.

A function outside the package (a test's helper kernel), or one bound to a kernel
outside it, is compiled without a cache: code outside the package is not digested,
so its folder could not tell when that code changes, and numba would load the old
code.

numba's cache is not safe for processes that save at once (numba/numba#10128): to save
an entry it reads a function's index, adds the entry and writes the index back, then
the entry's file, numbered by its place in the index. Two processes that save two
signatures of one function together (two jobs of a sweep compiling the parallel loop
for two kernel combinations) each read the index without the other's entry: one entry
is lost, or the index names one signature's file while the other's code was written to
it last, which numba would then load for the wrong types. Each save here holds an
advisory lock on the folder (``flock`` on its ``.lock`` file), and each load holds it
shared (:class:`FolderCache`).

A cache file that cannot be read (numba does not flush its writes to disk, so a crash
of the machine can leave one empty or cut short) is a miss: the kernel is compiled
again and the save replaces the entry, or the index where that is the damaged file.
numba alone raised at every later call until the folder was deleted. A save the disk
refuses (no space, a quota, a file size limit) leaves the run going, uncached, with
one warning a process.

A cache root that cannot be written is never silently replaced: numba would
fall back to ``__pycache__`` beside the source, whose entries outlive an edit of
another file. The kernels are then compiled without a cache, and
:func:`check_kernel_cache` (called before any run) refuses with one line.
"""

import contextlib
import fcntl
import logging
import os
import tempfile
import threading
from pathlib import Path

import numba
from numba.core import typeinfer, types
from numba.core.caching import CompileResultCacheImpl, FunctionCache, UserProvidedCacheLocator
from numba.core.registry import CPUDispatcher, cpu_target

from navexp.code_digest import code_digest, module_file
from navexp.environment import cache_root
from navexp.errors import ConfigError

log = logging.getLogger("navexp")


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


def cacheable(func) -> bool:
    """Whether ``func`` and every kernel bound into it lie in the package (only then can
    :func:`kernel_digest` see all the code it runs)."""
    return all(module_file(m) is not None for m in bound_modules(func))


def kernel_digest(func) -> str:
    """A digest of the code ``func`` runs (see the module docstring) and the numba version."""
    return code_digest(sorted(bound_modules(func)), f"numba {numba.__version__}")


def kernel_cache_dir(func) -> Path:
    """The numba cache folder of ``func`` as its code is now."""
    return cache_root()[1] / f"numba-{kernel_digest(func)}"


def is_cached(dispatcher) -> bool:
    """Whether numba has ``dispatcher``'s function cached on disk as its code is now (an
    index file in its folder; a first call then loads instead of compiling)."""
    name = dispatcher.py_func.__name__
    return cacheable(dispatcher.py_func) and any(
        kernel_cache_dir(dispatcher.py_func).rglob(f"*.{name}-*.nbi")
    )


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


class FolderLocator(UserProvidedCacheLocator):
    """numba's locator of the folder ``numba.config.CACHE_DIR``, without the subfolder
    numba makes in it for each source folder (named by its absolute path).

    A kernel's folder is named by the digest of the code it uses, and numba still
    checks the digest of the function's own file (the index's source stamp), so the
    folder alone tells which code its files are of, wherever the project lies.
    """

    def __init__(self, py_func, py_file):
        super().__init__(py_func, py_file)
        self._cache_path = numba.config.CACHE_DIR


class _FolderCacheImpl(CompileResultCacheImpl):
    _locator_classes = [FolderLocator]


class FolderCache(FunctionCache):
    """numba's cache of compiled functions, in the folder itself (:class:`FolderLocator`),
    each save under the folder's lock and each load under it shared (module docstring)."""

    _impl_class = _FolderCacheImpl

    def load_overload(self, sig, target_context):
        with folder_lock(self._cache_path, fcntl.LOCK_SH):
            try:
                return super().load_overload(sig, target_context)
            except Exception:  # a damaged file (cut short by a crash): a miss, compiled
                return None  # again, and the save replaces it

    def save_overload(self, sig, data):
        with folder_lock(self._cache_path, fcntl.LOCK_EX):
            try:
                try:
                    super().save_overload(sig, data)
                except Exception:
                    if self._index_readable():
                        raise
                    Path(self._cache_file._index_path).unlink()  # damaged: a new one
                    super().save_overload(sig, data)
            except OSError as err:  # a full disk, a quota: this run goes on uncached
                _not_saved(self._cache_path, err)

    def _index_readable(self) -> bool:
        try:
            self._cache_file._load_index()
        except Exception:
            return False
        return True


def _not_saved(folder: str, err: OSError) -> None:
    """Say once per process that a kernel could not be cached (the run goes on)."""
    if not _UNSAVED:
        _UNSAVED.append(folder)
        reason = os.strerror(err.errno) if err.errno else str(err)
        log.warning(
            "navexp: a compiled kernel could not be saved in %s (%s): this run goes on, "
            "and the next one compiles it again",
            folder,
            reason,
        )


_UNSAVED: list[str] = []  # the first folder a save failed in (one warning a process)


@contextlib.contextmanager
def folder_lock(folder: str, kind: int):
    """Hold the advisory lock of the kernel folder ``folder`` (``fcntl.LOCK_SH`` or
    ``fcntl.LOCK_EX``), waiting for it. Where no lock can be had (a folder that cannot be
    written, a filesystem without locks) it goes on without, as numba alone does. The
    lock file stays: removing it would race."""
    with contextlib.ExitStack() as held:  # closing the file releases the lock
        try:
            Path(folder).mkdir(parents=True, exist_ok=True)
            fcntl.flock(held.enter_context(open(Path(folder) / ".lock", "a")), kind)
        except OSError:
            pass  # no lock to be had: on without it
        yield


class Kernel(CPUDispatcher):
    """A numba dispatcher whose code has no wrapper for calls from Python.

    numba gives every compiled function a wrapper that unpacks Python objects into its
    arguments, and one that exposes it at a C address. With the records the kernels
    pass (tuples of many arrays) each wrapper is a large function of its own to type,
    optimise and turn into machine code: together about a quarter of a cold compile.
    Kernels call kernels directly, so neither is compiled here (an episode function,
    which its parallel loop calls by address, keeps the second: ``by_address``).

    A call from Python (a test, a notebook, a sampling step) goes to a twin compiled
    with the wrapper on its first call, cached in a folder of its own: numba's cache
    keys do not tell the two builds apart.
    """

    def __call__(self, *args, **kwargs):
        return self.python_twin()(*args, **kwargs)

    def get_call_template(self, args, kws):
        """numba's typing of a call from another kernel, compiled for the arguments' plain
        types (:func:`plain_types`).

        numba compiles a callee for the types a call site gives it, and a constant
        argument is typed as its value (``Literal[int](3)``): each stream number, margin
        or start index written at a call site was a compile of its own, and so was an
        index that type inference saw as the constant 0 before it was an integer (10
        compiles of 8 kernels, about 1.4 s, in a cold run of the integrated controller
        and then VO). A kernel that cannot be typed without a constant (none of the
        package's) is compiled for it, as numba would.
        """
        plain = plain_types(args)
        plain_kws = {name: plain_type(t) for name, t in kws.items()}
        if plain == tuple(args) and plain_kws == kws:
            return super().get_call_template(args, kws)
        try:
            return super().get_call_template(plain, plain_kws)
        except (numba.core.errors.TypingError, TypeError):
            return super().get_call_template(args, kws)

    def python_twin(self):
        """The same function compiled to be called from Python (made on first use)."""
        twin = self.__dict__.get("_python_twin")
        if twin is None:
            with _TWIN_LOCK:
                twin = self.__dict__.get("_python_twin")
                if twin is None:
                    options = {
                        k: v for k, v in self.targetoptions.items() if not k.startswith("no_")
                    }
                    options["_nrt"] = True  # Python's arrays: counted (a borrowing kernel's too)
                    twin = _dispatcher(CPUDispatcher, self.py_func, "-python", options)
                    self._python_twin = twin
        return twin


_TWIN_LOCK = threading.Lock()
_FOLDER_LOCK = threading.Lock()  # numba.config.CACHE_DIR is global: one setter at a time


def _dispatcher(kind, func, folder_suffix: str, options: dict):
    """A ``kind`` dispatcher of ``func`` in nopython mode, without the GIL, cached in
    its kernel folder (name plus ``folder_suffix``) if it lies in the package."""
    disp = kind(py_func=func, targetoptions={**options, "nopython": True, "nogil": True})
    if CACHE and cacheable(func):  # see the module docstring
        folder = kernel_cache_dir(func)
        with _FOLDER_LOCK:  # a twin is made at a first call, maybe while a loop is made
            numba.config.CACHE_DIR = str(folder.with_name(folder.name + folder_suffix))
            disp._cache = FolderCache(func)  # what enable_caching() does, with our locator
    return disp


class BorrowingKernel(Kernel):
    """A :class:`Kernel` compiled without reference counting (:func:`jit_borrowing`).

    Each compiled version is checked before numba keeps it: it must return no array
    (its caller would release a reference it was never given), and call no kernel that
    returns one (that reference would never be released). Allocating an array fails
    in numba's typing, which is told as this kernel's.
    """

    def compile(self, sig):
        try:
            return super().compile(sig)
        except numba.core.errors.TypingError as err:
            if "borrowing kernel" in str(err):
                raise
            raise TypeError(
                f"{self.py_func.__qualname__}: a borrowing kernel (jit_borrowing) that numba "
                "cannot type; if it allocates an array (np.empty, np.argsort, ...), compile "
                f"it with jit\n{err}"
            ) from err

    def add_overload(self, cres):
        problem = owned_array(cres)
        if problem:
            raise TypeError(
                f"{self.py_func.__qualname__}: a borrowing kernel (jit_borrowing) {problem}; "
                "compile it with jit, which counts references"
            )
        super().add_overload(cres)


def plain_type(numba_type):
    """``numba_type`` with an integer constant's type, also in a tuple, made its plain
    integer type (``Literal[int](3)`` -> ``int64``). A boolean constant stays: a flag
    written at a call site (ORCA's ``direction_opt``) lets numba compile the callee
    without the branches it rules out, and there are only two of them."""
    if isinstance(numba_type, types.IntegerLiteral):
        return numba_type.literal_type
    if isinstance(numba_type, types.Tuple):
        return types.Tuple([plain_type(t) for t in numba_type.types])
    if isinstance(numba_type, types.UniTuple):  # equal constants: (-1, -1)
        return types.UniTuple(plain_type(numba_type.dtype), numba_type.count)
    return numba_type


def plain_types(numba_types) -> tuple:
    """:func:`plain_type` of each of ``numba_types``."""
    return tuple(plain_type(t) for t in numba_types)


def counted(numba_type) -> bool:
    """Whether values of ``numba_type`` hold arrays that numba counts references to
    (an array, or a tuple or record with one)."""
    return cpu_target.target_context.data_model_manager[numba_type].contains_nrt_meminfo()


def owned_array(cres) -> str | None:
    """What makes a compiled function unfit to borrow (see :class:`BorrowingKernel`), or
    None. The calls are checked where numba still has their types (not in a version
    loaded from its cache: that one passed when it was compiled)."""
    if counted(cres.signature.return_type):
        return f"returns {cres.signature.return_type}"
    for expr, sig in (getattr(cres.fndesc, "calltypes", None) or {}).items():
        if getattr(expr, "op", None) != "call" or sig is None:
            continue
        made = sig.return_type
        if counted(made) and not isinstance(made, types.IteratorType):  # enumerate, zip: local
            return f"calls a function that returns {made} ({expr.loc.short()})"
    return None


def jit(func, by_address: bool = False):
    """Compile ``func`` as a serial kernel (a :class:`Kernel`) that counts references to
    its arrays, cached by the code it uses; ``by_address``: also callable at a C address
    (an episode function, an argument of a parallel loop of
    :mod:`navexp.kernels.parallel_loop`)."""
    options = {"no_cpython_wrapper": True, "no_cfunc_wrapper": not by_address, "_nrt": True}
    return _dispatcher(Kernel, func, "", options)


def jit_borrowing(func):
    """Compile ``func`` as a borrowing kernel (a :class:`BorrowingKernel`): it reads and
    writes the arrays it is given, allocates none and returns none, so it counts no
    references to them (see the module docstring); cached as :func:`jit` caches."""
    options = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True, "_nrt": False}
    return _dispatcher(BorrowingKernel, func, "", options)


def jit_parallel(func, signature):
    """Compile ``func`` with ``parallel=True`` (for ``prange`` over episodes) for the
    argument types of ``signature`` alone, now (numba compiles no other). It is called
    from Python, never by address."""
    options = {"parallel": True, "no_cfunc_wrapper": True, "_nrt": True}
    disp = _dispatcher(CPUDispatcher, func, "", options)
    with typeinfer.register_dispatcher(disp):  # as numba.njit(signature) does
        disp.compile(signature)
    disp.disable_compile()
    return disp
