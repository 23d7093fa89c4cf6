"""Stopping long work at once: kernel calls that Ctrl-C ends within a period, and
SIGTERM / SIGHUP handled as Ctrl-C.

A numba kernel holds the interpreter until it returns, so Python's SIGINT handler
would wait for the whole chunk (minutes, for a slow controller). :func:`call_abortable`
runs the kernel in a helper thread (the kernels release the GIL) while the calling
thread waits, or meanwhile does other work (a batch samples its next chunk); on
``KeyboardInterrupt``, or an error of that other work, it sets the kernel's ``abort``
flag, which every episode reads once per period, waits for the kernel to return and
re-raises. Nothing the kernel wrote is kept: the caller's outputs are simply never
used.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from typing import Any

import numba
import numpy as np

POLL = 0.1  # s, how often the waiting thread looks up from the kernel


def abort_flag() -> np.ndarray:
    """A fresh ``abort`` argument for a kernel: one int64, 0 (run on)."""
    return np.zeros(1, dtype=np.int64)


def call_abortable(
    kernel: Callable[..., Any],
    *args: Any,
    abort: np.ndarray,
    meanwhile: Callable[[], Any] | None = None,
) -> Any:
    """``kernel(*args)`` (``abort`` among them), stoppable by ``KeyboardInterrupt``.

    The kernel runs in a helper thread with the caller's numba thread count and
    ``parallel_chunksize(1)`` (episodes handed to threads one at a time, as their
    lengths differ widely); an exception it raises is raised here. The calling thread
    runs ``meanwhile()``, if given, while the kernel runs, and returns its result once
    both are done; an exception of ``meanwhile`` stops the kernel and is raised.
    """
    threads = numba.get_num_threads()  # thread-local in numba: pass it on
    failure: list[BaseException] = []

    def run() -> None:
        try:
            numba.set_num_threads(threads)
            with numba.parallel_chunksize(1):
                kernel(*args)
        except BaseException as err:  # noqa: BLE001 (re-raised in the caller)
            failure.append(err)

    worker = threading.Thread(target=run, name="navexp-kernel", daemon=True)
    worker.start()
    try:
        result = meanwhile() if meanwhile is not None else None
        while worker.is_alive():
            worker.join(POLL)
    except BaseException:
        abort[0] = 1
        worker.join()
        raise
    if failure:
        raise failure[0]
    return result


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signal.Signals(signum).name}")


def terminate_as_interrupt() -> None:
    """Handle SIGTERM and SIGHUP as Ctrl-C in this process (main thread only).

    A sweep's parent then takes the path Ctrl-C takes: joblib stops its workers and
    no part is half-written (parts are renamed into place only when complete).
    """
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, _interrupt)
