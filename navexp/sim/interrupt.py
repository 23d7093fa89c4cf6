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

The helper thread is one for the whole process (:class:`KernelThread`), and runs the
calls one at a time. The OpenMP runtime keeps a team of threads for each thread that
starts a parallel loop, so a fresh helper for every chunk cost a new team each time:
6-11 ms a chunk at 2 threads, a third of a 128-episode chunk of VO.

A sweep's workers and compiling processes end when the process they work for is killed
outright, which runs no handler (:mod:`navexp.sim.orphan_watch`).
"""

from __future__ import annotations

import os
import queue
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


class KernelThread:
    """The process's one helper thread for kernel calls: it runs the calls put to it in
    turn, so that the OpenMP team it starts for the first parallel loop serves every
    later one. Started at the first call, and again in a forked child (where the
    parent's thread does not run)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._calls: queue.SimpleQueue = queue.SimpleQueue()
        self.running = 0  # calls begun and not yet returned

    def submit(self, call: Callable[[], None]) -> None:
        """Run ``call()`` in the helper thread after the calls before it (at once, in
        this thread, when this is the helper thread itself). ``call`` must not raise:
        it hands its errors to its caller, as :func:`call_abortable`'s does."""
        if threading.current_thread() is self._thread:
            self._run(call)
            return
        with self._lock:
            if self._thread is None or not self._thread.is_alive():
                self._thread = threading.Thread(
                    target=self._serve, name="navexp-kernel", daemon=True
                )
                self._thread.start()
            self._calls.put(call)

    def _run(self, call: Callable[[], None]) -> None:
        self.running += 1
        try:
            call()
        finally:
            self.running -= 1

    def _serve(self) -> None:
        while True:
            self._run(self._calls.get())


KERNEL_THREAD = KernelThread()
os.register_at_fork(after_in_child=KERNEL_THREAD.__init__)  # the parent's thread is gone


def call_abortable(
    kernel: Callable[..., Any],
    *args: Any,
    abort: np.ndarray,
    meanwhile: Callable[[], Any] | None = None,
) -> Any:
    """``kernel(*args)`` (``abort`` among them), stoppable by ``KeyboardInterrupt``.

    The kernel runs in the helper thread (:data:`KERNEL_THREAD`) with the caller's
    numba thread count and ``parallel_chunksize(1)`` (episodes handed to threads one at
    a time, as their lengths differ widely); an exception it raises is raised here. The
    calling thread runs ``meanwhile()``, if given, while the kernel runs, and returns
    its result once both are done; an exception of ``meanwhile`` stops the kernel and
    is raised.
    """
    threads = numba.get_num_threads()  # thread-local in numba: pass it on
    failure: list[BaseException] = []
    done = threading.Event()

    def run() -> None:
        try:
            numba.set_num_threads(threads)
            with numba.parallel_chunksize(1):
                kernel(*args)
        except BaseException as err:  # noqa: BLE001 (re-raised in the caller)
            failure.append(err)
        finally:
            done.set()

    KERNEL_THREAD.submit(run)
    try:
        result = meanwhile() if meanwhile is not None else None
        while not done.wait(POLL):
            pass
    except BaseException:
        abort[0] = 1
        done.wait()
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
