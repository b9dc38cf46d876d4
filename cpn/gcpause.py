"""Pausing the cyclic garbage collector while a large net is read, built or unfolded.

Loading a net allocates millions of small objects (XML elements, places,
arcs, transition instances, their tuples and sets) and frees almost none of
them; the cyclic collector, which runs every few hundred allocations and
every so often rescans everything that survived, would traverse them again
and again (a third to a half of a 92,000-transition P/T net's load time).
Inside :func:`paused_gc` it does not run: reference counting still frees what
is dropped, and the collector resumes on leaving (unless it was already off,
which it then stays).  On leaving, every object the collector tracks moves to
its oldest generation (``gc.freeze()`` then ``gc.unfreeze()``: two list
splices), so the next young collection does not traverse the new net once
more; cycles among them are found by the next full collection, as they
would be anyway.  :mod:`analysis.explore.bfs` does the same while it
explores.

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
            if not gc.get_freeze_count():  # (a program that froze objects itself keeps them frozen)
                gc.freeze()  # what was made inside moves to the oldest generation at once,
                gc.unfreeze()  # not rescanned by the next young collection
            gc.enable()
