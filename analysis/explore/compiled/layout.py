"""Bit layouts of packed states: a field of its own width per slot, or one per group.

A slot's field never straddles two 64-bit words.  Widths start from the
initial marking (at least one bit) and double when a count would not fit
(:meth:`Layout.widen`); the explorer then re-lays the stored states.  A
count that needs more than 63 bits is an error, never a silent wrap.

A *group* of slots that no reachable marking marks more than once (proven by
a place invariant, :mod:`analysis.explore.compiled.exclusive`) shares one
field holding which member is marked: ``code[s]`` (1, 2, ...) for member
*s*, 0 for none.  Every slot's ``word``, ``shift`` and ``mask`` are those of
its field, and its count is ``field`` for a slot of its own (``code`` 0) and
``field == code[s]`` for a member.

>>> lay = Layout.for_counts([1, 0, 5])
>>> lay.widths.tolist(), lay.nwords
([1, 1, 3], 1)
>>> lay.widen(1, 2).widths.tolist()
[1, 4, 3]
>>> g = Layout([1, 1, 1, 3], groups=[(0, 2, 3)])   # slots 0, 2 and 3 share a 2-bit field
>>> g.shift.tolist(), g.code.tolist(), g.fits(np.array([0, 1, 1, 0])), g.fits(np.array([1, 1, 1, 0]))
([0, 2, 0, 0], [1, 0, 2, 3], True, False)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["Layout", "MAX_WIDTH"]

#: the widest field: counts up to 2**63 - 1
MAX_WIDTH = 63


class Layout:
    """Where each slot's field lies: ``word``, ``shift`` and ``mask`` per slot, and
    ``code`` (0, or a member's value in its group's field)."""

    __slots__ = ("widths", "word", "shift", "mask", "nwords", "code", "lead", "groups")

    def __init__(self, widths: Sequence[int], groups: Sequence[Sequence[int]] = ()) -> None:
        self.groups = tuple(tuple(int(s) for s in g) for g in groups)
        n = len(widths)
        widths = np.asarray(widths, dtype=np.int64).copy()
        code = np.zeros(n, dtype=np.uint64)
        lead = np.arange(n, dtype=np.int64)  # the slot whose field a slot's is (a group's first member)
        for g in self.groups:
            widths[list(g)] = len(g).bit_length()
            for i, s in enumerate(g):
                code[s] = i + 1
                lead[s] = g[0]
        self.widths = widths
        self.code = code
        self.lead = lead
        word = np.zeros(n, dtype=np.int64)
        shift = np.zeros(n, dtype=np.uint64)
        w = pos = 0
        for s, b in enumerate(widths.tolist()):
            if lead[s] != s:
                continue
            if pos + b > 64:
                w += 1
                pos = 0
            word[s] = w
            shift[s] = pos
            pos += b
        word = word[lead]
        shift = shift[lead]
        self.word = word
        self.shift = shift
        self.mask = ((np.uint64(1) << self.widths.astype(np.uint64)) - np.uint64(1)).astype(np.uint64)
        self.nwords = max(1, w + 1 if n else 1)

    @classmethod
    def for_counts(cls, counts: Sequence[int], groups: Sequence[Sequence[int]] = ()) -> "Layout":
        """Fields just wide enough for *counts* (at least one bit each)."""
        return cls([max(1, int(c).bit_length()) for c in counts], groups)

    @property
    def bits(self) -> int:
        """The bits the fields take, from bit 0 of word 0 to the last one used."""
        lead = self.lead == np.arange(len(self.lead))
        if not lead.any():
            return 0
        return int((64 * self.word[lead] + self.shift[lead].astype(np.int64) + self.widths[lead]).max())

    def filled(self, max_bits: int | None = None) -> "Layout":
        """This layout with its words' spare bits given to the narrow fields: every
        field of a slot of its own raised to 4, 8, 16 or 32 bits while the words
        stay as many (and, with *max_bits*, while the fields take at most that
        many bits).  A wider field costs no memory then and saves a later
        re-layout of every stored state when a count outgrows its field.

        >>> Layout([1, 3, 1]).filled().widths.tolist()
        [16, 16, 16]
        >>> Layout([1, 3, 1]).filled(max_bits=20).widths.tolist()
        [4, 4, 4]
        >>> Layout([1] * 100).filled().widths.tolist() == [1] * 100
        True
        """
        best = self
        own = self.code == 0
        for level in (4, 8, 16, 32):
            trial = Layout(np.where(own, np.maximum(self.widths, level), self.widths), self.groups)
            if trial.nwords > self.nwords or (max_bits is not None and trial.bits > max_bits):
                break
            best = trial
        return best

    def widen(self, slot: int, value: int) -> "Layout":
        """This layout with slot *slot* wide enough for *value* (its width at
        least 4 and at least doubled); ``OverflowError`` past :data:`MAX_WIDTH` bits.
        A group's member never needs it (it holds at most one token)."""
        if self.code[slot]:
            raise ValueError(f"slot {slot} is a member of a group of mutually exclusive slots: "
                             f"it cannot hold {value} tokens")
        old = int(self.widths[slot])
        need = max(int(value).bit_length(), 4 if old < 4 else 2 * old)  # 1, 4, 8, 16, 32, 63 bits
        if int(value).bit_length() > MAX_WIDTH:
            raise OverflowError(f"a count of {value} needs more than {MAX_WIDTH} bits")
        widths = self.widths.copy()
        widths[slot] = min(need, MAX_WIDTH)
        return Layout(widths, self.groups)

    def fits(self, counts: np.ndarray) -> bool:
        """Whether every count fits its field (a group: at most one member marked, once)."""
        counts = np.asarray(counts)
        if not np.all(counts >= 0):
            return False
        own = self.code == 0
        if not np.all(counts[own].astype(np.uint64) <= self.mask[own]):
            return False
        return all(counts[list(g)].sum() <= 1 for g in self.groups)
