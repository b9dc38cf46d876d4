"""Bit layouts of packed states: a field of its own width per slot.

A slot's field never straddles two 64-bit words.  Widths start from the
initial marking (at least one bit) and double when a count would not fit
(:meth:`Layout.widen`); the explorer then re-lays the stored states.  A
count that needs more than 63 bits is an error, never a silent wrap.

>>> lay = Layout.for_counts([1, 0, 5])
>>> lay.widths.tolist(), lay.nwords
([1, 1, 3], 1)
>>> lay.widen(1, 2).widths.tolist()
[1, 4, 3]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["Layout", "MAX_WIDTH"]

#: the widest field: counts up to 2**63 - 1
MAX_WIDTH = 63


class Layout:
    """Where each slot's field lies: ``word``, ``shift`` and ``mask`` per slot."""

    __slots__ = ("widths", "word", "shift", "mask", "nwords")

    def __init__(self, widths: Sequence[int]) -> None:
        self.widths = np.asarray(widths, dtype=np.int64)
        n = len(self.widths)
        word = np.zeros(n, dtype=np.int64)
        shift = np.zeros(n, dtype=np.uint64)
        w = pos = 0
        for s, b in enumerate(self.widths.tolist()):
            if pos + b > 64:
                w += 1
                pos = 0
            word[s] = w
            shift[s] = pos
            pos += b
        self.word = word
        self.shift = shift
        self.mask = ((np.uint64(1) << self.widths.astype(np.uint64)) - np.uint64(1)).astype(np.uint64)
        self.nwords = max(1, w + 1 if n else 1)

    @classmethod
    def for_counts(cls, counts: Sequence[int]) -> "Layout":
        """Fields just wide enough for *counts* (at least one bit each)."""
        return cls([max(1, int(c).bit_length()) for c in counts])

    def filled(self) -> "Layout":
        """This layout with its words' spare bits given to the narrow fields: every
        field raised to 4, 8, 16 or 32 bits while the words stay as many.  A
        wider field costs no memory then and saves a later re-layout of every
        stored state when a count outgrows its field.

        >>> Layout([1, 3, 1]).filled().widths.tolist()
        [16, 16, 16]
        >>> Layout([1] * 100).filled().widths.tolist() == [1] * 100
        True
        """
        best = self
        for level in (4, 8, 16, 32):
            trial = Layout(np.maximum(self.widths, level))
            if trial.nwords > self.nwords:
                break
            best = trial
        return best

    def widen(self, slot: int, value: int) -> "Layout":
        """This layout with slot *slot* wide enough for *value* (its width at
        least 4 and at least doubled); ``OverflowError`` past :data:`MAX_WIDTH` bits."""
        old = int(self.widths[slot])
        need = max(int(value).bit_length(), 4 if old < 4 else 2 * old)  # 1, 4, 8, 16, 32, 63 bits
        if int(value).bit_length() > MAX_WIDTH:
            raise OverflowError(f"a count of {value} needs more than {MAX_WIDTH} bits")
        widths = self.widths.copy()
        widths[slot] = min(need, MAX_WIDTH)
        return Layout(widths)

    def fits(self, counts: np.ndarray) -> bool:
        """Whether every count fits its field."""
        return bool(np.all(counts >= 0) and np.all(counts.astype(np.uint64) <= self.mask))
