"""Out-boxes in shared memory: partition processes exchange packed rows without the coordinator.

Through pipes, every batch of packed rows a compiled partition sends goes
twice through the coordinator's process, pickled and copied: worker ->
coordinator -> owner.  On FMS-PT-00005 with two processes that was 0.95 s of
a 2.1 s run, the coordinator relaying about 90 MB per worker one batch at a
time while both workers waited.  Here the sender copies each batch into a
shared-memory segment it owns, one per destination, kept from level to level
and replaced by a larger one only when a batch outgrows it
(:class:`BoxWriter`).  The coordinator passes the segment's name and the
batch's shape only, and the owner reads the rows in place (:class:`BoxReader`).

A segment is rewritten only in the next level's ``take_outboxes``, which
the coordinator calls after every owner's ``receive`` of this level has
returned: no reader is still reading it.  The writer unlinks its segments at
the end of every exploration and when its worker is closed (or collected);
readers only attach and close.  A segment's memory is reserved when it is
made; when the shared memory has no room left, the batch goes through the
pipes instead (:meth:`BoxWriter.put` answers ``None``).

>>> import numpy as np
>>> w, r = BoxWriter(), BoxReader()
>>> ref = w.put(1, np.arange(6, dtype=np.uint64).reshape(3, 2))
>>> rows = r.get(0, ref)
>>> rows.tolist()
[[0, 1], [2, 3], [4, 5]]
>>> del rows
>>> r.close(); w.close()
"""

from __future__ import annotations

import os
import weakref
from multiprocessing import shared_memory
from typing import Any

import numpy as np

__all__ = ["BoxWriter", "BoxReader", "SHARED", "is_shared"]

SHARED = "shm"  # the first item of a batch that lives in a shared segment
_MIN_BYTES = 1 << 16


def _unlink_all(segments: dict) -> None:
    for shm in segments.values():
        try:
            shm.unlink()  # first: the name goes even if a view still holds the mapping
        except FileNotFoundError:
            pass
        try:
            shm.close()
        except BufferError:  # a view still open: the mapping goes with it
            pass
    segments.clear()


def _create(size: int) -> shared_memory.SharedMemory | None:
    """A new segment of *size* bytes with its memory reserved, or ``None`` if there is no room.

    A POSIX segment is a file of a memory file system (``/dev/shm`` on Linux), made at
    its size without its pages: a write past the room the file system has left kills
    the process with SIGBUS (a container's ``/dev/shm`` is 64 MB by default).  So the
    pages are reserved first (``posix_fallocate``), where the system has that call."""
    try:
        shm = shared_memory.SharedMemory(create=True, size=size)
    except OSError:
        return None
    fallocate = getattr(os, "posix_fallocate", None)
    fd = getattr(shm, "_fd", -1)
    if fallocate is not None and fd >= 0:
        try:
            fallocate(fd, 0, size)
        except OSError:  # ENOSPC: no room left
            shm.unlink()
            shm.close()
            return None
    return shm


class BoxWriter:
    """The segments one partition writes its out-boxes to, one per destination."""

    def __init__(self) -> None:
        self._segments: dict[int, shared_memory.SharedMemory] = {}
        self._finalizer = weakref.finalize(self, _unlink_all, self._segments)

    def put(self, dest: int, rows: np.ndarray) -> tuple | None:
        """Copy *rows* (``uint64``, 2-d) to destination *dest*'s segment; returns the
        reference a reader needs, ``(SHARED, segment name, shape)``, or ``None`` when
        the shared memory has no room for them (the caller sends them another way)."""
        need = rows.nbytes
        shm = self._segments.get(dest)
        if shm is None or shm.size < need:
            if shm is not None:
                del self._segments[dest]
                shm.unlink()
                shm.close()
            shm = _create(max(_MIN_BYTES, need + need // 2))
            if shm is None:
                return None
            self._segments[dest] = shm
        view = np.ndarray(rows.shape, dtype=np.uint64, buffer=shm.buf)
        view[...] = rows
        del view  # no export of the buffer may outlive the call (close() would refuse)
        return (SHARED, shm.name, tuple(rows.shape))

    def close(self) -> None:
        """Unlink every segment (the worker is done)."""
        self._finalizer()


class BoxReader:
    """The segments one partition reads from, by source partition."""

    def __init__(self) -> None:
        self._segments: dict[int, shared_memory.SharedMemory] = {}

    def get(self, source: int, ref: tuple) -> np.ndarray:
        """The rows of reference *ref* from partition *source*: a view of its segment,
        valid until the source's next level (delete it before :meth:`close`)."""
        _, name, shape = ref
        shm = self._segments.get(source)
        if shm is None or shm.name != name:  # first batch, or the source grew its segment
            if shm is not None:
                shm.close()
            shm = self._segments[source] = shared_memory.SharedMemory(name=name)
        return np.ndarray(shape, dtype=np.uint64, buffer=shm.buf)

    def close(self) -> None:
        for shm in self._segments.values():
            try:
                shm.close()
            except BufferError:  # a view still open: the mapping goes with the process
                pass
        self._segments.clear()


def is_shared(rows: Any) -> bool:
    """Whether a batch's *rows* are a reference to a shared segment (:meth:`BoxWriter.put`)
    rather than an array."""
    return rows.__class__ is tuple and len(rows) == 3 and rows[0] == SHARED
