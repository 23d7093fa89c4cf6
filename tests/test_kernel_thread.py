"""The process's one helper thread for kernel calls (:mod:`navexp.sim.interrupt`): every
call runs in it, no call starts a thread of its own, an error comes back to the caller,
and a forked child gets a helper of its own."""

import os
import signal
import sys
import threading

import numba
import numpy as np
import pytest

from navexp.sim.interrupt import KERNEL_THREAD, abort_flag, call_abortable


def call(kernel, *args):
    return call_abortable(kernel, *args, abort=abort_flag())


def test_every_call_runs_in_the_same_helper_thread():
    seen = []
    for _ in range(3):
        call(lambda: seen.append(threading.current_thread()))
    assert seen[0] is not threading.current_thread()
    assert seen[0].name == "navexp-kernel"
    assert all(t is seen[0] for t in seen)


@numba.njit(parallel=True)
def _parallel_sum(values):
    total = 0.0
    for i in numba.prange(values.shape[0]):
        total += values[i] * values[i]
    return total


def os_threads() -> set[str]:
    return set(os.listdir("/proc/self/task"))


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="needs Linux's /proc")
def test_a_parallel_kernel_call_starts_no_thread_after_the_first():
    # a fresh helper per call started a new thread, and OpenMP a new team for it, each
    # time (6-11 ms a chunk at 2 threads)
    values = np.arange(10_000.0)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    call(_parallel_sum, values)
    before = os_threads()
    for _ in range(5):
        call(_parallel_sum, values)
    assert os_threads() == before


def test_an_error_of_the_kernel_comes_back_and_the_helper_serves_on():
    def failing():
        raise ValueError("kernel")

    with pytest.raises(ValueError, match="kernel"):
        call(failing)
    assert KERNEL_THREAD.running == 0
    assert call_abortable(lambda: None, abort=abort_flag(), meanwhile=lambda: 7) == 7


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_child_runs_kernel_calls_in_a_helper_of_its_own():
    parent_helper = []
    call(lambda: parent_helper.append(threading.current_thread()))
    pid = os.fork()
    if pid == 0:  # the child: the parent's helper thread does not run here
        signal.alarm(20)  # a call waiting on the parent's helper would hang: end it
        seen = []
        code = 1
        try:
            call(lambda: seen.append(threading.current_thread()))
            code = 0 if seen and seen[0] is not parent_helper[0] else 3
        finally:
            sys.stdout.flush()
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
