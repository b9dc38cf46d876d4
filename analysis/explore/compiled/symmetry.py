"""Symmetry in the compiled kernel: a row's least image under a group of slot permutations.

The group is given as a matrix: row *g* maps each slot to its image under the
group's *g*-th element (the identity left out).  Permuting a packed row moves
each slot's count to its image's field, so the fields of the slots of one
orbit must be equally wide (:meth:`~analysis.explore.compiled.explore.CompiledExplorer.symmetric`
lays them out so).

>>> import numpy as np
>>> rows = np.array([[0b01], [0b10]], dtype=np.uint64)           # two 1-bit slots
>>> swap = np.array([[1, 0]], dtype=np.int64)                    # the group {id, swap}
>>> word, shift, mask = (np.zeros(2, np.int64), np.array([0, 1], np.uint64), np.ones(2, np.uint64))
>>> bit_slot = np.array([0, 1] + [-1] * 62, dtype=np.int64)
>>> out = np.zeros(2, dtype=np.int64)
>>> stabilisers(rows, 2, 1, swap, word, shift, mask, bit_slot, out); out.tolist()   # the swap fixes neither
[1, 1]
>>> stabilisers(np.array([[0b11]], dtype=np.uint64), 1, 1, swap, word, shift, mask, bit_slot, out); int(out[0])
2
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import trailing_zeros

__all__ = ["stabilisers", "canonical_rows"]


@njit(cache=True, inline="always")
def _image(a, b, r, g, nwords, sym_map, slot_word, slot_shift, slot_mask, bit_slot, img, k):
    """``img[k]`` = row ``a[b, r]`` with each slot's count moved to its image under
    permutation *g*; only the marked slots are visited (from the row's set bits,
    ``bit_slot[64 * word + bit]`` the slot of a bit)."""
    for w in range(nwords):
        img[k, w] = 0
    for w in range(nwords):
        bits = a[b, r, w]
        while bits:
            s = bit_slot[(w << 6) + np.int64(trailing_zeros(bits))]
            m = slot_mask[s] << slot_shift[s]
            v = (bits & m) >> slot_shift[s]  # the field's bits are still all there: lower fields go first
            bits &= ~m
            t = sym_map[g, s]
            img[k, slot_word[t]] |= v << slot_shift[t]


@njit(cache=True, inline="always")
def _least_image(a, b, r, nwords, sym_map, slot_word, slot_shift, slot_mask, bit_slot, img):
    """Replace row ``a[b, r]`` by the least (word by word) of its images under
    the permutations of *sym_map* and itself (``img``: two rows of scratch)."""
    for w in range(nwords):
        img[1, w] = a[b, r, w]
    for g in range(len(sym_map)):
        _image(a, b, r, g, nwords, sym_map, slot_word, slot_shift, slot_mask, bit_slot, img, 0)
        for w in range(nwords):
            if img[0, w] != img[1, w]:
                if img[0, w] < img[1, w]:
                    for x in range(nwords):
                        img[1, x] = img[0, x]
                break
    for w in range(nwords):
        a[b, r, w] = img[1, w]


@njit(cache=True)
def stabilisers(states, n, nwords, sym_map, slot_word, slot_shift, slot_mask, bit_slot, out):
    """Per row ``0 .. n-1`` of *states*, how many permutations of *sym_map* (and
    the identity) map it to itself, into *out*: the orbit of row *r* has
    ``group order / out[r]`` members."""
    a = states.reshape((1, states.shape[0], nwords))
    img = np.zeros((1, nwords), dtype=np.uint64)
    for r in range(n):
        c = 1
        for g in range(len(sym_map)):
            _image(a, 0, r, g, nwords, sym_map, slot_word, slot_shift, slot_mask, bit_slot, img, 0)
            same = True
            for w in range(nwords):
                if img[0, w] != a[0, r, w]:
                    same = False
                    break
            if same:
                c += 1
        out[r] = c


@njit(cache=True)
def canonical_rows(states, n, nwords, sym_map, slot_word, slot_shift, slot_mask, bit_slot):
    """Replace rows ``0 .. n-1`` of *states* by their least images: after a
    re-layout, the order of packed rows is not the one they were least in."""
    a = states.reshape((1, states.shape[0], nwords))
    img = np.zeros((2, nwords), dtype=np.uint64)
    for r in range(n):
        _least_image(a, 0, r, nwords, sym_map, slot_word, slot_shift, slot_mask, bit_slot, img)
