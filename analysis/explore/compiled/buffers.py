"""Arrays that grow in place: the compiled explorer's rows, node and arc arrays.

A state space's arrays grow by doubling while it is explored.  Growing a numpy
array means a new one and a copy of the old; on a virtual machine most of that
cost is the kernel handing out and zeroing the new pages, so a run of a few
million states spent about a tenth of its time in copies (SharedMemory-PT-000010,
1.8 M states and 19 M arcs), and held the old and the new array at once at each
doubling.

A :class:`Growable` keeps its array in an anonymous private memory mapping and
grows it with ``mremap`` (:meth:`mmap.mmap.resize`): the pages move to the
larger mapping, nothing is copied, and the new part costs nothing until it is
written.  That needs the mapping to have no other user: while a view of the
array is alive elsewhere (a state space made from a partial run still reading
it), or where ``mremap`` does not exist (macOS, Windows), it copies instead,
as numpy would.  Large mappings are marked for transparent huge pages (fewer
page faults and TLB misses).
"""

from __future__ import annotations

import errno
import mmap
import sys

import numpy as np

__all__ = ["Growable"]

#: mappings from this many bytes (smaller arrays are plain numpy ones: their copies cost
#: little, and the allocator reuses their memory from run to run, where a new mapping
#: is new pages)
MAP_FROM = 1 << 22
#: huge pages asked for from this many bytes
HUGE_FROM = 1 << 22

_FLAGS = getattr(mmap, "MAP_PRIVATE", None), getattr(mmap, "MAP_ANONYMOUS", None)
_CAN_MAP = None not in _FLAGS and sys.platform.startswith("linux")
# numpy's resize refuses while a view or an alias is alive -- except, on Python 3.14,
# before numpy 2.4, for an alias in a function's locals (numpy issue 30265): copy there
_REALLOC_SAFE = sys.version_info < (3, 14) or np.lib.NumpyVersion(np.__version__) >= "2.4.0"


class Growable:
    """A zero-filled numpy array (:attr:`array`) whose first axis can grow or
    shrink, keeping its content.

    The owner must drop its own references to :attr:`array` before
    :meth:`resize` (an alias kept would only make it copy) and take the new
    array it returns.

    >>> g = Growable((300_000, 2), np.uint64)    # 4.8 MB: a mapping, on Linux
    >>> g.array[3] = 7
    >>> a = g.resize(1_000_000)
    >>> a.shape, int(a[3, 1]), int(a[999_999, 0]), g.copies == (0 if g.mapped else 1)
    ((1000000, 2), 7, 0, True)
    >>> keep = a[:2]          # a view alive elsewhere: the next resize copies
    >>> del a
    >>> b = g.resize(2_000_000)
    >>> int(b[3, 0]), keep.shape, g.copies == (1 if g.mapped else 2)
    (7, (2, 2), True)
    >>> del b
    >>> g.resize(10).shape
    (10, 2)
    """

    __slots__ = ("array", "dtype", "row", "copies", "copied_bytes", "_mm", "_items", "_rb")

    def __init__(self, shape: tuple[int, ...], dtype: type | np.dtype) -> None:
        self.dtype = np.dtype(dtype)
        self.row = tuple(shape[1:])
        self._items = int(np.prod(self.row, dtype=np.int64))  # per row
        self._rb = self.dtype.itemsize * self._items  # bytes per row
        #: resizes that copied (a small array, or a mapping that could not move), and their bytes
        self.copies = 0
        self.copied_bytes = 0
        self._mm, self.array = self._fresh(shape[0])

    @property
    def mapped(self) -> bool:
        """Whether the array lives in a mapping that ``mremap`` can grow."""
        return self._mm is not None

    def _view(self, mm: mmap.mmap, n: int) -> np.ndarray:
        return np.frombuffer(mm, dtype=self.dtype, count=n * self._items).reshape((n,) + self.row)

    def _fresh(self, n: int) -> tuple[mmap.mmap | None, np.ndarray]:
        """A new zero array of *n* rows, in a new mapping when it is large."""
        nbytes = n * self._rb
        if not _CAN_MAP or nbytes < MAP_FROM:
            return None, np.zeros((n,) + self.row, dtype=self.dtype)
        try:
            mm = mmap.mmap(-1, nbytes, flags=_FLAGS[0] | _FLAGS[1])
        except OSError as e:
            if e.errno == errno.ENOMEM:
                raise MemoryError(f"cannot allocate {nbytes:,} bytes for the state space's arrays") from e
            raise
        _huge(mm, nbytes)
        return mm, self._view(mm, n)

    def resize(self, n: int) -> np.ndarray:
        """The array with *n* rows: the first ones kept, new ones zero."""
        old = self.array
        m = old.shape[0]
        if n == m:
            return old
        rb = self._rb
        mm = self._mm
        self.array = None  # type: ignore[assignment]
        try:
            if mm is not None:
                del old  # the mapping moves only when no view of it is left
                try:
                    mm.resize(n * rb)
                except (BufferError, OSError, SystemError, ValueError):
                    old = self._view(mm, m)  # still in use, or no mremap here: copied below
                else:
                    if n > m:
                        # the new pages are zero, but the last old page may keep rows an
                        # earlier shrink gave up: zero them to that page's end
                        lo = m * rb
                        hi = min(n * rb, -(-lo // mmap.PAGESIZE) * mmap.PAGESIZE)
                        mm[lo:hi] = bytes(hi - lo)
                        _huge(mm, n * rb)
                    self.array = self._view(mm, n)
                    return self.array
            elif _REALLOC_SAFE and (n * rb < MAP_FROM or n < m):
                try:
                    old.resize((n,) + self.row)  # numpy's realloc; refused while a view is alive
                except ValueError:
                    pass
                else:
                    self.array = old
                    return old
            new_mm, new = self._fresh(n)  # an old mapping lives on as long as its views do
            k = min(m, n)
            new[:k] = old[:k]
            self._mm, self.array = new_mm, new
            self.copies += 1
            self.copied_bytes += k * rb
            return new
        finally:
            if self.array is None:  # failed (no memory, an interrupt): the array as it was
                self.array = old if mm is None else self._view(mm, min(m, len(mm) // rb))


def _huge(mm: mmap.mmap, nbytes: int) -> None:
    """Ask for transparent huge pages on a large mapping (an optimisation only)."""
    if nbytes >= HUGE_FROM and hasattr(mmap, "MADV_HUGEPAGE"):
        try:
            mm.madvise(mmap.MADV_HUGEPAGE)
        except OSError:  # a kernel without transparent huge pages
            pass
