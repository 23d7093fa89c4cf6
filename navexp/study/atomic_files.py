"""Files replaced whole: written under a temporary name, then renamed into place.

A reader never sees a half-written file, and a failed write leaves the old one. The
temporary names say whose they are (host and process), so that only the files of
writers that are gone are ever removed (:func:`orphaned`).
"""

from __future__ import annotations

import os
import socket
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from navexp.errors import StudyError


def write_parquet_atomic(table: pa.Table, path: Path) -> Path:
    """Write ``table`` to ``path`` via a temporary file in the same folder and a rename.

    A reader (or a rerun) never sees a half-written file: the temporary name
    (:func:`temporary_name`) starts with ``.`` and ends in ``.tmp``, which
    ``pandas.read_parquet`` of the folder ignores, and ``os.replace`` is atomic on one
    filesystem.
    """
    return replace_atomically(Path(path), lambda tmp: pq.write_table(table, tmp))


def replace_atomically(path: Path, write, tmp: Path | None = None) -> Path:
    """``write(tmp)``, then ``tmp`` renamed to ``path``: ``path`` is either its old self or
    complete, never half-written (a failed ``write`` leaves it as it was).

    ``tmp`` defaults to :func:`temporary_name`; pass one that keeps ``path``'s suffix
    for writers that choose the format by it (Pillow). A write the filesystem refuses
    (``OSError``: no space, a quota, a file size limit) is a :class:`StudyError`, one
    line from a command, not a traceback.
    """
    tmp = tmp or temporary_name(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as err:  # the disk, not the input: a full disk, a quota, a size limit
        reason = os.strerror(err.errno) if err.errno else str(err)
        raise StudyError(
            f"{path} cannot be written ({reason}); it is as it was before: make room "
            "(or fix the folder) and run the same command again"
        ) from None  # the reason is in the line; the OSError's text would repeat it
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def temporary_name(path: Path) -> Path:
    """``.<name>.<host>.<pid>.tmp`` beside ``path``: whose it is, for :func:`orphaned`."""
    return path.with_name(f".{path.name}.{socket.gethostname()}.{os.getpid()}.tmp")


def orphaned(tmp: Path, path: Path) -> bool:
    """Whether ``tmp``, a temporary file of ``path`` (:func:`temporary_name`), belongs to no
    living writer: its process is gone from this host (another host's are never judged)."""
    owner = tmp.name.removeprefix(f".{path.name}.").removesuffix(".tmp")
    host, _, pid = owner.rpartition(".")
    if (host and host != socket.gethostname()) or not pid.isdigit():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # alive, another user's
        return False
    return False
