"""Packed rows of the compiled backend: from and to counts, re-laid, their bounds (numba).

A row is a state of the unfolding: ``uint64`` words in which each slot (a
place and colour) has a bit field (:mod:`analysis.explore.compiled.layout`:
``slot_word``, ``slot_shift``, ``slot_mask`` and ``slot_code`` per slot: a
slot's count is its field, or for a member of a group of exclusive slots,
whether the field holds its code).  The kernel
(:mod:`analysis.explore.compiled.kernel`) works on rows only; these functions
convert them for everyone else.

>>> import numpy as np
>>> word, shift, mask = np.zeros(2, np.int64), np.array([0, 3], np.uint64), np.array([7, 7], np.uint64)
>>> code = np.zeros(2, np.uint64)
>>> rows = np.zeros((1, 1), dtype=np.uint64)
>>> pack_rows(np.array([[5, 2]]), rows, word, shift, code); int(rows[0, 0]) == 5 + (2 << 3)
True
>>> out = np.zeros((1, 2), dtype=np.int64)
>>> unpack_rows(rows, 0, 1, word, shift, mask, code, 0, 2, out); out.tolist()
[[5, 2]]

Two exclusive slots in one field (codes 1 and 2), the second marked:

>>> shift, code = np.zeros(2, np.uint64), np.array([1, 2], np.uint64)
>>> pack_rows(np.array([[0, 1]]), rows, word, shift, code); int(rows[0, 0])
2
>>> unpack_rows(rows, 0, 1, word, shift, mask, code, 0, 2, out); out.tolist()
[[0, 1]]
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["pack_rows", "unpack_rows", "count_bounds", "repack"]


@njit(cache=True, inline="always")
def _count(states, r, s, slot_word, slot_shift, slot_mask, slot_code):
    """The count of slot *s* in row *r*."""
    f = (states[r, slot_word[s]] >> slot_shift[s]) & slot_mask[s]
    c = slot_code[s]
    if c == 0:
        return np.int64(f)
    return np.int64(f == c)


@njit(cache=True, inline="always")
def _field(count, c):
    """What a count puts in its field: itself, or a marked member's code (counts of
    members are 0 or 1: :meth:`~.layout.Layout.fits`)."""
    return count if c == 0 else count * c


@njit(cache=True)
def pack_rows(counts2d, states, slot_word, slot_shift, slot_code):
    """Write count rows (``int64``, one column per slot) into packed rows."""
    n, S = counts2d.shape
    for r in range(n):
        for w in range(states.shape[1]):
            states[r, w] = 0
        for s in range(S):
            states[r, slot_word[s]] |= _field(np.uint64(counts2d[r, s]), slot_code[s]) << slot_shift[s]


@njit(cache=True)
def unpack_rows(states, lo, hi, slot_word, slot_shift, slot_mask, slot_code, s_lo, s_hi, out):
    """Counts of slots ``s_lo .. s_hi-1`` of rows ``lo .. hi-1`` into *out*."""
    for r in range(lo, hi):
        for s in range(s_lo, s_hi):
            out[r - lo, s - s_lo] = _count(states, r, s, slot_word, slot_shift, slot_mask, slot_code)


@njit(cache=True)
def count_bounds(states, n, slot_word, slot_shift, slot_mask, slot_code, place_lo, slot_hi, slot_lo, place_hi,
                 place_lo_out):
    """In one pass over rows ``0 .. n-1``: per slot its largest and smallest
    count (*slot_hi*, *slot_lo*), per place its largest and smallest number of
    tokens (*place_hi*, *place_lo_out*); returns the most tokens in one row.
    The caller makes sure no sum can pass 2**63."""
    S = len(slot_word)
    P = len(place_lo) - 1
    for s in range(S):
        slot_hi[s] = 0
        slot_lo[s] = -1
    for p in range(P):
        place_hi[p] = 0
        place_lo_out[p] = -1
    most = 0
    for r in range(n):
        row_total = 0
        for p in range(P):
            tot = 0
            for s in range(place_lo[p], place_lo[p + 1]):
                v = _count(states, r, s, slot_word, slot_shift, slot_mask, slot_code)
                tot += v
                if v > slot_hi[s]:
                    slot_hi[s] = v
                if slot_lo[s] < 0 or v < slot_lo[s]:
                    slot_lo[s] = v
            if tot > place_hi[p]:
                place_hi[p] = tot
            if place_lo_out[p] < 0 or tot < place_lo_out[p]:
                place_lo_out[p] = tot
            row_total += tot
        if row_total > most:
            most = row_total
    return most


@njit(cache=True)
def repack(old, n, old_word, old_shift, old_mask, old_code, new, new_word, new_shift, new_code):
    """Rows ``0 .. n-1`` of *old* re-laid into *new* (the fields widened)."""
    S = len(old_word)
    for r in range(n):
        for w in range(new.shape[1]):
            new[r, w] = 0
        for s in range(S):
            v = np.uint64(_count(old, r, s, old_word, old_shift, old_mask, old_code))
            new[r, new_word[s]] |= _field(v, new_code[s]) << new_shift[s]
