"""The owner of a packed row, for partitioned runs of the compiled kernel.

A state belongs to partition ``mix(lin) mod P`` where ``lin`` is the sum, wrapping
modulo 2**64, of each slot's count times a fixed odd constant of the slot
(:func:`slot_constants`, SplitMix64 of the slot's number) and ``mix`` is the
kernel's 64-bit finaliser.  It is computed from the packed words (each field
read in place) but does not depend on the fields' widths, so partitions that
widened their layouts at different times still agree; nor on the process,
``PYTHONHASHSEED`` or the platform (integer arithmetic modulo 2**64 only).
Being linear in the counts, the kernel gets a successor's sum from its
parent's plus a constant of the firing (:func:`owner_arrays`).

>>> [owner_of_counts([1, 0, 2], p) for p in (2, 3, 5, 7)]
[0, 0, 3, 6]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["slot_constants", "owner_arrays", "owner_of_counts"]

_M64 = (1 << 64) - 1


def _mix(h: int) -> int:
    """The kernel's ``_mix`` on Python ints."""
    h ^= h >> 30
    h = (h * 0xBF58476D1CE4E5B9) & _M64
    h ^= h >> 27
    h = (h * 0x94D049BB133111EB) & _M64
    h ^= h >> 31
    return h


def slot_constants(n: int) -> list[int]:
    """The constant of each of *n* slots (odd 64-bit integers)."""
    return [_mix(((s + 1) * 0x9E3779B97F4A7C15) & _M64) | 1 for s in range(n)]


def owner_of_counts(counts: Sequence[int], partitions: int) -> int:
    """The partition of the state with these slot counts (the reference the
    kernel's :func:`analysis.explore.compiled.kernel.row_owners` must equal)."""
    lin = sum(int(c) * r for c, r in zip(counts, slot_constants(len(counts)))) & _M64
    return _mix(lin) % partitions


def owner_arrays(u) -> tuple[np.ndarray, np.ndarray]:
    """``(own_r, own_d)`` for the kernel: the slots' constants, and per unfolded
    transition the change of ``lin`` when it occurs (0, the kernel's flag for
    "compute in full", for a transition with reset arcs)."""
    R = slot_constants(u.num_slots)
    own_d = []
    for t in range(u.num_transitions):
        if u.rst_ptr[t + 1] > u.rst_ptr[t]:
            own_d.append(0)
            continue
        d = 0
        for j in range(int(u.eff_ptr[t]), int(u.eff_ptr[t + 1])):
            d += int(u.eff_delta[j]) * R[int(u.eff_slot[j])]
        own_d.append(d & _M64)
    return np.array(R, dtype=np.uint64), np.array(own_d, dtype=np.uint64)
