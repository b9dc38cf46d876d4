"""Pausing the cyclic garbage collector while a large net is read, built or unfolded.

Loading a net allocates millions of small objects (XML elements, places,
arcs, transition instances, their tuples and sets) and frees almost none of
them; the cyclic collector, which runs every few hundred allocations and
every so often rescans everything that survived, would traverse them again
and again (a third to a half of a 92,000-transition P/T net's load time).
Inside :func:`paused_gc` it does not run: reference counting still frees what
is dropped, and the collector resumes on leaving (unless it was already off,
which it then stays); :mod:`analysis.explore.bfs` does the same while it
explores.  The next young collection traverses the new objects once, as it
would have.  (Moving them straight to the oldest generation instead, with
``gc.freeze()`` then ``gc.unfreeze()``, would save that pass but hide them
from the count that triggers full collections: a program that loads and
drops many nets would keep their garbage cycles.)

>>> import gc
>>> was = gc.isenabled()
>>> with paused_gc():
...     gc.isenabled()
False
>>> gc.isenabled() == was
True
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["paused_gc"]


@contextmanager
def paused_gc() -> Iterator[None]:
    """The cyclic garbage collector off inside the ``with`` block, as it was after it (also on an error)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
