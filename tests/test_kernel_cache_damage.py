"""A kernel cache file that cannot be read (cut short or overwritten by a crash of the
machine, which numba's writes do not survive: it does not flush them to disk) is a miss,
compiled again and replaced by the next save; a save the disk refuses (no space, a
quota, a file size limit) leaves the run going with one warning
(:class:`navexp.kernels.jit.FolderCache`)."""

import logging
import resource
from pathlib import Path

import numba
import pytest

from navexp.kernels import geometry, jit
from tests.helpers.cache_savers import SIGNATURES, compiled, loaded

DAMAGE = {"emptied": b"", "overwritten": b"\x80\x05not a pickle at all"}


def save(folder, monkeypatch, which):
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(folder))  # as jit._dispatcher makes one
    jit.FolderCache(geometry.wrap_angle.py_func).save_overload(SIGNATURES[which], compiled(which))


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_a_damaged_entry_is_a_miss_and_the_next_save_replaces_it(tmp_path, monkeypatch, damage):
    save(tmp_path, monkeypatch, 0)
    assert loaded(str(tmp_path), monkeypatch) == ["own", "lost"]
    (entry,) = tmp_path.glob("*.nbc")
    entry.write_bytes(DAMAGE[damage])
    assert loaded(str(tmp_path), monkeypatch) == ["lost", "lost"]
    save(tmp_path, monkeypatch, 0)
    assert loaded(str(tmp_path), monkeypatch) == ["own", "lost"]


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_a_damaged_index_is_a_miss_and_the_next_save_writes_a_new_one(
    tmp_path, monkeypatch, damage
):
    save(tmp_path, monkeypatch, 0)
    (index,) = tmp_path.glob("*.nbi")
    index.write_bytes(DAMAGE[damage])
    assert loaded(str(tmp_path), monkeypatch) == ["lost", "lost"]
    save(tmp_path, monkeypatch, 1)  # the damaged index's entries are gone with it
    assert loaded(str(tmp_path), monkeypatch) == ["lost", "own"]


def test_a_save_the_disk_refuses_warns_once_and_the_run_goes_on(tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(jit, "_UNSAVED", [])
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (512, limit[1]))  # as a full disk refuses
    try:
        with caplog.at_level(logging.WARNING, logger="navexp"):
            save(tmp_path, monkeypatch, 0)
            save(Path(tmp_path, "other"), monkeypatch, 1)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, limit)
    assert [r.getMessage() for r in caplog.records] == [
        f"navexp: a compiled kernel could not be saved in {tmp_path} (File too large): this "
        "run goes on, and the next one compiles it again"
    ]
    assert loaded(str(tmp_path), monkeypatch) == ["lost", "lost"]
