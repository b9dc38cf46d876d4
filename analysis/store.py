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

from cpn import BindingElement, MultiSet, State

__all__ = ["StateStore", "ArcStore", "fingerprint", "canonical_text"]


class StateStore:
    """States in a list (node *n* at index *n*) and an index from state keys to nodes.

    Each place's multisets are interned: the first multiset with given
    contents becomes the canonical one and gets a small integer id (per
    place).  A state's *key* is the tuple of its places' ids followed by its
    model time, so the index hashes and compares tuples of ints, in C.
    Interning itself looks a multiset up by its stored hash and compares the
    contents (``dict == dict``, also in C): no Python-level ``__hash__`` or
    ``__eq__`` runs while exploring.
    """

    __slots__ = ("states", "keys", "_index", "_tables", "_objs")

    def __init__(self) -> None:
        self.states: list[State | None] = [None]  # index 0 unused: nodes count from 1
        self.keys: list[tuple | None] = [None]    # node n's key
        self._index: dict[tuple, int] = {}
        # per place index: {multiset hash: id or [ids]} and the canonical multisets by id.
        # Equal multisets of *different* places may hold values of different colour sets
        # that compare equal (1 == ph(1)), hence one table per place.
        self._tables: list[dict[int, Any]] = []
        self._objs: list[list[Any]] = []

    def __len__(self) -> int:
        return len(self.states) - 1

    def _grow(self, places: int) -> None:
        while len(self._tables) < places:
            self._tables.append({})
            self._objs.append([])

    def place_id(self, i: int, m: Any, add: bool = True) -> int | None:
        """The id of multiset *m* on place *i* (interned if new and *add*; else ``None`` if unseen)."""
        if i >= len(self._tables):
            if not add:
                return None
            self._grow(i + 1)
        table, objs = self._tables[i], self._objs[i]
        h = m._h
        e = table.get(h)
        if e is not None:
            for j in (e,) if e.__class__ is int else e:
                y = objs[j]
                if y is m or (y._d == m._d and y.__class__ is m.__class__):
                    return j
        if not add:
            return None
        return self._new_id(i, m, h, e)

    def intern_contents(self, i: int, d: dict, h: int, e: Any) -> int:
        """The id of the untimed multiset with counts *d* and hash *h* on place *i*,
        interned if new; *e* is ``table.get(h)`` (the generated code has looked already)."""
        if e is not None:
            objs = self._objs[i]
            for j in (e,) if e.__class__ is int else e:
                y = objs[j]
                if y._d == d and y.__class__ is MultiSet:
                    return j
        return self._new_id(i, MultiSet._make(d, h), h, e)

    def _new_id(self, i: int, m: Any, h: int, e: Any) -> int:
        """Make *m* (hash *h*, not yet interned; *e* its table entry) canonical on place *i*."""
        objs = self._objs[i]
        j = len(objs)
        objs.append(m)
        if e is None:
            self._tables[i][h] = j
        elif e.__class__ is int:
            self._tables[i][h] = [e, j]
        else:
            e.append(j)
        return j

    def key(self, state: State, add: bool = False) -> tuple | None:
        """The key of *state* (``None`` if one of its multisets was never stored and not *add*)."""
        ids = []
        for i, m in enumerate(state[0]):
            j = self.place_id(i, m, add)
            if j is None:
                return None
            ids.append(j)
        ids.append(state[1])
        return tuple(ids)

    def canonical(self, key: tuple) -> State:
        """The state of *key*, built from the canonical multisets."""
        objs = self._objs
        return State(tuple([objs[i][j] for i, j in enumerate(key[:-1])]), key[-1])

    def find(self, state: State) -> int | None:
        key = self.key(state)
        return None if key is None else self._index.get(key)

    def add_new(self, state: State) -> int:
        """Add a state known to be absent; returns its node number."""
        self._grow(len(state[0]))
        return self.add_key(self.key(state, add=True))  # type: ignore[arg-type]

    def add_key(self, key: tuple, state: State | None = None) -> int:
        """Add the state of *key* (known to be absent); *state* if given must be
        made of the canonical multisets."""
        n = len(self.states)
        st = self.canonical(key) if state is None else state
        # keys first, the state last: a Ctrl-C between these lines leaves at most
        # a key without its state, which truncate() cleans up
        self.keys.append(key)
        self._index[key] = n
        self.states.append(st)
        return n

    def find_or_add(self, state: State) -> tuple[int, bool]:
        """``(node, is_new)``."""
        n = self.find(state)
        if n is not None:
            return n, False
        return self.add_new(state), True

    def truncate(self, num_nodes: int) -> None:
        """Forget the nodes after *num_nodes* (used to roll back an interrupted expansion).

        Tolerates a store caught half-way through :meth:`add_key` by a Ctrl-C.
        Multisets interned meanwhile stay interned (harmless: they are canonical
        for their contents whether or not a stored state uses them)."""
        del self.states[num_nodes + 1:]
        keys, index = self.keys, self._index
        while len(keys) - 1 > num_nodes:
            index.pop(keys.pop(), None)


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
