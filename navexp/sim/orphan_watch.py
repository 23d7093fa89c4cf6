"""Processes that end with the process they work for: a sweep's joblib workers, and the
processes that compile kernels ahead (:mod:`navexp.sim.kernel_warmup`).

A sweep's process stops its workers on Ctrl-C, SIGTERM and SIGHUP
(:mod:`navexp.sim.interrupt`); killed outright (SIGKILL, the out-of-memory killer) it
runs no handler and stops nothing, and its workers went on computing points nobody
waited for, for as long as those took. Such a process now looks for its parent every
:data:`ORPHAN_POLL` s in a thread of its own, and exits once the parent is gone: what
it wrote is under temporary names (removed by the next run of its point) and its
locks go with it.

Kept apart from :mod:`navexp.sim.interrupt`, which every part's fingerprint covers
(:mod:`navexp.study.fingerprint`): nothing here changes a row.
"""

from __future__ import annotations

import os
import threading
import time

SWEEP_PID = "NAVEXP_SWEEP_PID"
"""The environment variable that names the process of a sweep to its workers."""
ORPHAN_POLL = 0.5  # s, how often a worker looks whether its sweep's process is there
EXIT_ORPHANED = 137  # as a process killed by SIGKILL reports it (128 + 9)
_WATCHED: list[int] = []  # the parent this process watches (one watch a process)


def lead_sweep() -> None:
    """Name this process, in the environment its children inherit, as the sweep's that
    starts workers (:func:`end_with_sweep`)."""
    os.environ[SWEEP_PID] = str(os.getpid())


def end_with_sweep() -> None:
    """In a child of the sweep's process (a joblib worker): end this process as soon as
    the sweep's process is gone (module docstring). A process that is not such a child
    (the sweep's own, a cluster job) watches nothing."""
    owner = os.environ.get(SWEEP_PID, "")
    if owner.isdigit() and int(owner) == os.getppid():
        end_with_parent(int(owner))


def end_with_parent(parent: int) -> None:
    """End this process as soon as its parent is no longer process ``parent`` (a process
    that works only for its parent: a compiling process, a sweep's worker). Nothing if
    ``parent`` is gone already, or if this process watches one already."""
    if os.getppid() != parent or _WATCHED:
        return
    _WATCHED.append(parent)

    def watch() -> None:
        while os.getppid() == _WATCHED[0]:
            time.sleep(ORPHAN_POLL)
        os._exit(EXIT_ORPHANED)

    threading.Thread(target=watch, name="navexp-sweep-watch", daemon=True).start()
