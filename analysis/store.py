"""The state store: find-or-add of states, and compact arc arrays.

This is the middle of the three exploration layers (transition system ->
store -> explorer).  Nodes are numbered from 1 in the order they are added;
arcs likewise.  Arc endpoints and binding-element ids live in ``array('i')``
buffers (4 bytes each); each distinct binding element is stored once.

Equal multisets reached along different paths are interned per place, so a
marking that shares a place's contents with an earlier marking shares the
object too (this is what keeps a stored state well under 1 KB).

:func:`fingerprint` is a *stable* digest of a state (the same in every
process and on every machine, unlike Python's salted ``hash()`` of strings);
it is what a hash-partitioned distributed backend should shard on.

>>> import cpn
>>> PH = cpn.colours.index("PH", 1, 2)
>>> top = cpn.Module("Top")
>>> a = top.place("A", PH, init=PH.all())
>>> t = top.transition("T"); p = cpn.var("p", PH)
>>> _ = top.arc(a, t, p)
>>> net = cpn.Net(top)
>>> store = StateStore()
>>> store.find_or_add(net.initial_state)
(1, True)
>>> store.find_or_add(net.initial_state)
(1, False)
>>> len(fingerprint(net.initial_state))
16
"""

from __future__ import annotations

import hashlib
from array import array
from typing import Any

from cpn import BindingElement, State

__all__ = ["StateStore", "ArcStore", "fingerprint", "canonical_text"]


class StateStore:
    """States in a list (node *n* at index *n*) and a dict state -> node."""

    __slots__ = ("states", "index", "_intern")

    def __init__(self) -> None:
        self.states: list[State | None] = [None]  # index 0 unused: nodes count from 1
        self.index: dict[State, int] = {}
        # one table per place index: equal multisets of *different* places may
        # hold values of different colour sets that compare equal (1 == ph(1))
        self._intern: list[dict[Any, Any]] = []

    def __len__(self) -> int:
        return len(self.states) - 1

    def find(self, state: State) -> int | None:
        return self.index.get(state)

    def add_new(self, state: State) -> int:
        """Add a state known to be absent; returns its node number."""
        tables = self._intern
        m = state.marking
        while len(tables) < len(m):
            tables.append({})
        shared = []
        for table, x in zip(tables, m):
            y = table.get(x)
            if y is None:
                table[x] = y = x
            shared.append(y)
        st = State(tuple(shared), state.time)
        n = len(self.states)
        self.states.append(st)
        self.index[st] = n
        return n

    def find_or_add(self, state: State) -> tuple[int, bool]:
        """``(node, is_new)``."""
        n = self.index.get(state)
        if n is not None:
            return n, False
        return self.add_new(state), True

    def truncate(self, num_nodes: int) -> None:
        """Forget the nodes after *num_nodes* (used to roll back an interrupted expansion)."""
        while len(self.states) - 1 > num_nodes:
            st = self.states.pop()
            del self.index[st]  # type: ignore[arg-type]


class ArcStore:
    """Arcs as three ``array('i')``: source node, target node, binding-element id.

    Arc *a* (from 1) is at position ``a - 1``.  Binding elements are interned:
    :attr:`elements` holds each distinct one once.
    """

    __slots__ = ("src", "dst", "bid", "elements", "_ids")

    def __init__(self) -> None:
        self.src = array("i")
        self.dst = array("i")
        self.bid = array("i")
        self.elements: list[BindingElement] = []
        self._ids: dict[BindingElement, int] = {}

    def __len__(self) -> int:
        return len(self.src)

    def intern(self, be: BindingElement) -> int:
        i = self._ids.get(be)
        if i is None:
            i = self._ids[be] = len(self.elements)
            self.elements.append(be)
        return i

    def add(self, src: int, dst: int, be: BindingElement) -> int:
        self.src.append(src)
        self.dst.append(dst)
        self.bid.append(self.intern(be))
        return len(self.src)

    def truncate(self, num_arcs: int) -> None:
        del self.src[num_arcs:]
        del self.dst[num_arcs:]
        del self.bid[num_arcs:]


def _plain(v: Any) -> Any:
    """A value as the plain Python value it equals: index values as ints,
    records and union variants as tuples (so a state and its pickled copy,
    whose values come back plain, encode alike)."""
    if isinstance(v, bool) or v is None:
        return v
    if isinstance(v, int):
        return int(v)
    if isinstance(v, float):
        return float(v)
    if isinstance(v, str):
        return str(v)
    if isinstance(v, tuple):
        return tuple(_plain(x) for x in v)
    return v


def canonical_text(state: State) -> str:
    """A canonical, process-independent text of a state (sorted tokens per place).

    Values are encoded as the plain values they equal, so equal states give
    equal texts in every process, pickled or not.
    """
    parts = []
    for m in state.marking:
        timed = hasattr(m, "timed_items")
        items = m.timed_items() if timed else m.items()
        parts.append("++".join(sorted(f"{_plain(v)!r}`{c!r}" for v, c in items)))
    return f"{state.time!r}|" + "|".join(parts)


def fingerprint(state: State) -> bytes:
    """A stable 16-byte digest of :func:`canonical_text` (blake2b)."""
    return hashlib.blake2b(canonical_text(state).encode(), digest_size=16).digest()
