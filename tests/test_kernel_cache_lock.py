"""Two processes that save two signatures of one kernel into its cache folder at the same
moment both find their own entry afterwards (:class:`navexp.kernels.jit.FolderCache`
saves under the folder's lock). Without it numba's index keeps one of the two, and at
times names one signature's file holding the other's code."""

import errno
import multiprocessing

import numba

from navexp.kernels import geometry, jit
from tests.helpers.cache_savers import SIGNATURES, compiled, loaded, save_into

ROUNDS = 60  # without the lock, most rounds lost an entry on this VM (356 of 500)


def test_two_processes_saving_two_signatures_at_once_both_keep_their_entry(tmp_path, monkeypatch):
    folders = [str(tmp_path / str(r)) for r in range(ROUNDS)]
    context = multiprocessing.get_context("spawn")
    barrier = context.Barrier(2)
    savers = [
        context.Process(target=save_into, args=(folders, k, barrier), daemon=True) for k in (0, 1)
    ]
    for process in savers:
        process.start()
    for process in savers:
        process.join(timeout=120)
    assert [p.exitcode for p in savers] == [0, 0]  # a hung one is daemonic: gone at exit
    results = [loaded(folder, monkeypatch) for folder in folders]
    assert results == [["own", "own"]] * ROUNDS


def test_a_filesystem_without_locks_still_saves_and_loads(tmp_path, monkeypatch):
    def no_locks(handle, kind):
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(jit.fcntl, "flock", no_locks)
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    jit.FolderCache(geometry.wrap_angle.py_func).save_overload(SIGNATURES[0], compiled(0))
    assert loaded(str(tmp_path), monkeypatch) == ["own", "lost"]
