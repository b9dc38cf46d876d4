"""The nodes and arcs of a compiled exploration, with the read interface of
:class:`analysis.explore.store.StateStore` and :class:`analysis.explore.store.ArcStore`:
each node's packed row decoded to a :class:`cpn.State` on demand, per-place
columns, one-pass bounds, and each arc's target and binding element."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from cpn import MultiSet, State
from cpn.unfold import Unfolding

from . import kernel as K
from . import packing
from .layout import Layout

__all__ = ["CompiledStore", "CompiledArcs"]


class CompiledStore:
    """The nodes of a compiled exploration, with :class:`analysis.explore.store.StateStore`'s
    read interface: node *n* is row ``n - 1``, decoded to a :class:`cpn.State`
    on demand."""

    def __init__(self, unfolding: Unfolding, layout: Layout, states: np.ndarray, table: np.ndarray,
                 key_bits: int = 0) -> None:
        self.unfolding = unfolding
        self.layout = layout
        self.rows = states
        self.rows.flags.writeable = False
        self._table = table
        self._kb = key_bits  # entries hold their row (> 0) or a fingerprint (see kernel._probe)
        self._columns: dict[int, tuple[np.ndarray, tuple]] = {}

    def __len__(self) -> int:
        return len(self.rows)

    def counts_of(self, lo: int, hi: int, s_lo: int = 0, s_hi: int | None = None) -> np.ndarray:
        """The counts of slots ``s_lo .. s_hi-1`` in nodes ``lo+1 .. hi`` (an int64 array)."""
        lay = self.layout
        s_hi = len(lay.widths) if s_hi is None else s_hi
        out = np.zeros((hi - lo, s_hi - s_lo), dtype=np.int64)
        packing.unpack_rows(self.rows, lo, hi, lay.word, lay.shift, lay.mask, lay.code, s_lo, s_hi, out)
        return out

    def state_of(self, n: int) -> State:
        return State(self.unfolding.markings(self.counts_of(n - 1, n)[0]), 0)

    def key_of(self, n: int) -> bytes:
        """Node *n*'s row of packed counts (hashable; equal rows, equal markings)."""
        return self.rows[n - 1].tobytes()

    def states(self) -> Iterator[State]:
        step = 4096
        markings = self.unfolding.markings
        for lo in range(0, len(self), step):
            for row in self.counts_of(lo, min(len(self), lo + step)):
                yield State(markings(row), 0)

    def find(self, state: State) -> int | None:
        """The node of *state*, or ``None``."""
        if state[1] != 0:
            return None
        try:
            counts = self.unfolding.counts(state)
        except ValueError:
            return None
        if not self.layout.fits(counts):
            return None
        row = np.zeros((1, self.layout.nwords), dtype=np.uint64)
        packing.pack_rows(counts.reshape(1, -1), row, self.layout.word, self.layout.shift, self.layout.code)
        n = int(K.find_packed(self._table, self.rows, self.layout.nwords, row, self._kb))
        return n if 1 <= n <= len(self.rows) else None

    def count_bounds(self) -> tuple | None:
        """``(integer, upper, lower, most in one marking)`` over every node in one
        pass: per place index its ``(upper, lower)`` number of tokens and its
        upper and lower multiset bounds as ``{colour: count}``; ``None`` when a sum
        of counts could pass 2**63 (the general path counts in Python integers)."""
        lay, u = self.layout, self.unfolding
        if float(lay.mask.astype(np.float64).sum()) >= 2.0 ** 62:
            return None
        S, P = len(lay.widths), len(u.place_lo) - 1
        slot_hi, slot_lo = np.zeros(S, dtype=np.int64), np.zeros(S, dtype=np.int64)
        place_hi, place_lo = np.zeros(P, dtype=np.int64), np.zeros(P, dtype=np.int64)
        most = packing.count_bounds(self.rows, len(self), lay.word, lay.shift, lay.mask, lay.code,
                              np.asarray(u.place_lo, dtype=np.int64), slot_hi, slot_lo, place_hi, place_lo)
        values = u.slot_value
        integer, upper, lower = {}, {}, {}
        for p in range(P):
            a, b = int(u.place_lo[p]), int(u.place_lo[p + 1])
            integer[p] = (int(place_hi[p]), int(place_lo[p]))
            upper[p] = {values[s]: int(slot_hi[s]) for s in range(a, b) if slot_hi[s] > 0}
            lower[p] = {values[s]: int(slot_lo[s]) for s in range(a, b) if slot_lo[s] > 0}
        return integer, upper, lower, int(most)

    def _place_bits(self, s_lo: int, s_hi: int, step: int) -> np.ndarray:
        """Per node, the fields of slots ``s_lo .. s_hi-1`` as integer columns (equal
        columns, equal counts): the row's words under the slots' fields, or, when a field is
        shared with other slots (a group of exclusive slots), the counts packed afresh."""
        lay, n = self.layout, len(self)
        if not lay.code[s_lo:s_hi].any():
            words = np.unique(lay.word[s_lo:s_hi])
            wmask = np.zeros(len(words), dtype=np.uint64)
            for s in range(s_lo, s_hi):
                wmask[np.searchsorted(words, lay.word[s])] |= lay.mask[s] << np.uint64(lay.shift[s])
            return self.rows[:n][:, words] & wmask[None, :]
        own = Layout(np.where(lay.code[s_lo:s_hi] == 0, lay.widths[s_lo:s_hi], 1))
        keys = np.zeros((n, own.nwords), dtype=np.uint64)
        for lo in range(0, n, step):
            hi = min(n, lo + step)
            packing.pack_rows(self.counts_of(lo, hi, s_lo, s_hi), keys[lo:hi], own.word, own.shift, own.code)
        return keys

    def place_column(self, place: int) -> tuple[np.ndarray, Sequence[MultiSet]]:
        """``(ids, values)`` as :meth:`analysis.explore.store.StateStore.place_column`: the
        distinct multisets of place *place* and, per node, which one it holds."""
        if place in self._columns:
            return self._columns[place]
        u = self.unfolding
        s_lo, s_hi = int(u.place_lo[place]), int(u.place_lo[place + 1])
        n = len(self)
        ids = np.zeros(n, dtype=np.int32)
        rows: list[np.ndarray] = []
        width = int(self.layout.widths[s_lo:s_hi].sum())
        step = max(1, (1 << 22) // max(1, s_hi - s_lo))
        if s_hi - s_lo == 1:
            # one colour (a P/T place): the count is the id
            col = np.zeros(n, dtype=np.int64)
            for lo in range(0, n, step):
                hi = min(n, lo + step)
                col[lo:hi] = self.counts_of(lo, hi, s_lo, s_hi)[:, 0]
            top = int(col.max()) if n else 0
            ids[:] = col
            rows = [np.array([c], dtype=np.int64) for c in range(top + 1)]
        elif width <= 62:
            # each node's counts on the place as one integer (the fields side by side): unique in 1-d
            keys = np.zeros(n, dtype=np.int64)
            shifts = np.concatenate([[0], np.cumsum(self.layout.widths[s_lo:s_hi])[:-1]]).astype(np.int64)
            for lo in range(0, n, step):
                hi = min(n, lo + step)
                keys[lo:hi] = (self.counts_of(lo, hi, s_lo, s_hi) << shifts).sum(axis=1)
            uniq, inverse = np.unique(keys, return_inverse=True)
            ids[:] = inverse.reshape(-1)
            masks = (np.int64(1) << self.layout.widths[s_lo:s_hi].astype(np.int64)) - 1
            rows = list((uniq[:, None] >> shifts[None, :]) & masks[None, :])
        else:
            # the place's bits of each packed row, word by word (its fields are side by side in the
            # rows): equal bits, equal multiset; rows grouped by a sort over these integer columns
            keys = self._place_bits(s_lo, s_hi, step)
            order = np.lexsort(keys.T[::-1])
            ordered = keys[order]
            new = np.ones(n, dtype=bool)
            if n > 1:
                new[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
            group = np.cumsum(new) - 1
            ids[order] = group
            firsts = order[new]
            reps = self.rows[:n][firsts]
            out = np.zeros((len(firsts), s_hi - s_lo), dtype=np.int64)
            lay = self.layout
            packing.unpack_rows(reps, 0, len(firsts), lay.word, lay.shift, lay.mask, lay.code, s_lo, s_hi, out)
            rows = list(out)
        values = u.slot_value[s_lo:s_hi]
        multisets = tuple(MultiSet._make({values[j]: int(r[j]) for j in np.flatnonzero(r).tolist()}) for r in rows)
        ids.flags.writeable = False
        self._columns[place] = (ids, multisets)
        return self._columns[place]


class CompiledArcs:
    """The arcs of a compiled exploration, with :class:`analysis.explore.store.ArcStore`'s
    read interface (``src`` is made from the nodes' first arcs when asked)."""

    def __init__(self, dst: np.ndarray, bid: np.ndarray, elements: list, out_start: np.ndarray) -> None:
        self.dst = dst
        self.bid = bid
        self.elements = elements
        self._out_start = out_start
        self._src: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.dst)

    @property
    def src(self) -> np.ndarray:
        if self._src is None:
            starts = self._out_start
            k = len(starts) - 2
            self._src = np.repeat(np.arange(1, k + 1, dtype=np.int32), np.diff(starts[1:k + 2]))
        return self._src
