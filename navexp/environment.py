"""Environment variables navexp depends on, checked (or set) before numba is imported,
and the cache root they name.

numba reads ``NUMBA_NUM_THREADS`` when it is imported and raises a bare
``ValueError`` for a bad value; navexp says what is wrong in one line instead and
exits with status 2, as for any other bad input. It also turns off numba's
colouring of its error messages (:func:`plain_numba_messages`) and lets its OpenMP
threads sleep between kernel calls (:func:`sleeping_openmp_threads`).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

EXIT_BAD_INPUT = 2


def environment_problem() -> str | None:
    """What is wrong with navexp's environment variables (None: nothing)."""
    threads = os.environ.get("NUMBA_NUM_THREADS")
    if threads is not None and not (threads.strip().isdigit() and int(threads) > 0):
        return (
            f"NUMBA_NUM_THREADS={threads!r}: must be a positive integer (numba's thread "
            "count; unset it for one thread per core, or set sim.threads)"
        )
    return None


def exit_on_bad_environment() -> None:
    """Print the problem as ``navexp: error: ...`` and exit with status 2, if there is one."""
    problem = environment_problem()
    if problem:
        print(f"navexp: error: {problem}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def plain_numba_messages() -> None:
    """Turn off numba's colouring of its error messages, unless the variable
    ``NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING`` is set already (numba reads it once,
    when it is imported).

    Where colorama is installed, numba colours the message of every overload it tries
    and rejects while it types a kernel (16,901 in a cold compile of the integrated
    controller's kernels), each through colorama's ``init`` and ``deinit``: 0.7-0.8 s
    in the colouring alone, and 1.3-1.5 s less for the whole 23-25 s compile when it
    is off. navexp reports its own errors in one plain line anyway.
    """
    os.environ.setdefault("NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING", "1")


def sleeping_openmp_threads() -> None:
    """Let numba's OpenMP threads sleep, not spin, while they wait for the next parallel
    loop (``OMP_WAIT_POLICY=PASSIVE``), unless the variable is set already (the OpenMP
    runtime reads it when numba starts its first parallel loop).

    Each kernel call is one parallel loop over a chunk's episodes, and between calls the
    calling thread works in Python (it samples the next chunk while the kernel runs,
    then makes the rows). GNU OpenMP's default lets a waiting thread spin for a while
    first: on a machine whose cores the kernel fills, that is CPU time the sampling
    needs. 50,000 episodes among 200 obstacles on 2 cores: 11.8-12.7 s end to end by
    default, 11.3-11.6 s with it (alternated, 4 pairs; docs/speed.md).
    """
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def usable_cores() -> int:
    """The cores this process may run on: its CPU affinity where the system keeps one
    (Linux; a SLURM job's or a container's share), else the machine's count."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def cache_root() -> tuple[str, Path]:
    """The variable that names navexp's cache root (or the default's) and the root: the
    kernels' folders (:mod:`navexp.kernels.jit`) and the parsed sources
    (:mod:`navexp.code_digest`) lie under it."""
    for variable in ("NUMBA_CACHE_DIR", "NAVEXP_CACHE_DIR"):
        if os.environ.get(variable):
            return variable, Path(os.environ[variable])
    default = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "navexp"
    return "NAVEXP_CACHE_DIR", default
