"""The state store: find-or-add of states, and compact arc arrays.

This is the middle of the three exploration layers (transition system ->
store -> explorer) and the only code that knows how states are laid out:

* each place has a :class:`PlaceTable` of the distinct multisets seen on it,
  each with a small integer id (the first multiset with given contents is
  the canonical one; equal multisets reached along different paths share it);
* a state's **key** is the tuple of its places' ids followed by its model
  time, so the index from keys to nodes hashes and compares tuples of ints,
  in C;
* nodes are numbered from 1 in the order they are added; a node's state is
  rebuilt from its key when asked for (keys are all the store keeps).

The transition system (:meth:`cpn.Net.successor_keys`) speaks to the store
through :meth:`PlaceTable.intern_counts` and :meth:`PlaceTable.intern`;
explorers through :meth:`StateStore.add`, :meth:`StateStore.node` and
:meth:`StateStore.marking`; partitions through :meth:`StateStore.encode_batch`
and :meth:`StateStore.decode_batch`, whose states are made of the canonical
encoding of :mod:`cpn.encoding`.

>>> import cpn
>>> PH = cpn.colours.index("PH", 1, 2)
>>> top = cpn.Module("Top")
>>> a = top.place("A", PH, init=PH.all())
>>> t = top.transition("T"); p = cpn.var("p", PH)
>>> _ = top.arc(a, t, p)
>>> net = cpn.Net(top)
>>> store = StateStore.for_net(net)
>>> store.find_or_add(net.initial_state)
(1, True)
>>> store.find_or_add(net.initial_state)
(1, False)
>>> store.key_of(1)
(0, 0)
>>> store.decode_batch(store.encode_batch([store.key_of(1)]))
[(0, 0)]
>>> len(fingerprint(net.initial_state))
16
"""

from __future__ import annotations

import hashlib
from array import array
from operator import getitem as _getitem
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from cpn import BindingElement, MultiSet, State
from cpn.encoding import EncodingError, Reader, decode_multiset, encode_multiset, encode_state, encode_value, \
    retyper, write_uint

__all__ = ["PlaceTable", "StateStore", "ArcStore", "fingerprint"]


class PlaceTable:
    """The distinct multisets seen on one place, each with an id (0, 1, ...).

    Given *order* (``{value: rank}`` of the place's colour set), a canonical
    multiset lists its values in that order, so that every enumeration over
    it (the binding plan's loops over a place's tokens) runs in colour-set
    order, whatever path built the marking: successors then come in one
    order, the order of the compiled backend's unfolding, and both number
    the nodes alike.

    Look-ups go by the multiset's stored hash and compare contents
    (``dict == dict``, in C): no Python-level ``__hash__`` or ``__eq__`` runs.
    Equal multisets of *different* places may hold values of different
    colour sets that compare equal (``1 == ph(1)``), hence one table per place.
    """

    __slots__ = ("_by_hash", "_objs", "_codes", "_order")

    def __init__(self, order: dict | None = None) -> None:
        self._by_hash: dict[int, Any] = {}  # multiset hash -> id, or a list of ids
        self._objs: list[MultiSet] = []      # canonical multisets by id
        self._codes: list[bytes | None] = []  # their canonical encodings, made when asked
        self._order = order                  # value -> rank in its colour set, or None

    def __len__(self) -> int:
        return len(self._objs)

    def __getitem__(self, j: int) -> MultiSet:
        """The canonical multiset of id *j*."""
        return self._objs[j]

    def values(self) -> Sequence[MultiSet]:
        """The canonical multisets, by id (a read-only view)."""
        return tuple(self._objs)

    def find(self, m: MultiSet) -> int | None:
        """The id of multiset *m*, or ``None`` if never interned."""
        e = self._by_hash.get(m._h)
        if e is not None:
            objs = self._objs
            for j in (e,) if e.__class__ is int else e:
                y = objs[j]
                if y is m or (y._d == m._d and y.__class__ is m.__class__):
                    return j
        return None

    def intern(self, m: MultiSet) -> int:
        """The id of multiset *m*; *m* becomes canonical if its contents are new."""
        j = self.find(m)
        if j is not None:
            return j
        if self._order is not None and len(m._d) > 1:
            m = type(m)._make(self._sorted(m._d), m._h)
        return self._new(m)

    def intern_counts(self, d: dict, h: int) -> int:
        """The id of the untimed multiset with counts *d* and hash *h*; the
        multiset object is made only if the contents are new."""
        e = self._by_hash.get(h)
        if e is not None:
            objs = self._objs
            if e.__class__ is int:
                y = objs[e]
                if y._d == d and y.__class__ is MultiSet:
                    return e
            else:
                for j in e:
                    y = objs[j]
                    if y._d == d and y.__class__ is MultiSet:
                        return j
        if self._order is not None and len(d) > 1:
            d = self._sorted(d)
        return self._new(MultiSet._make(d, h))

    def _sorted(self, d: dict) -> dict:
        """*d* with its values in colour-set order (values outside it last)."""
        order = self._order
        try:  # the rank as a C-level key: no Python call per value
            return {v: d[v] for v in sorted(d, key=order.__getitem__)}  # type: ignore[union-attr]
        except (KeyError, TypeError):  # a value outside the colour set, or unhashable: the general sort
            pass
        get, last = order.get, len(order)  # type: ignore[union-attr]
        return dict(sorted(d.items(), key=lambda item: get(item[0], last)))

    def _new(self, m: MultiSet) -> int:
        objs = self._objs
        j = len(objs)
        objs.append(m)
        self._codes.append(None)
        h = m._h
        e = self._by_hash.get(h)
        if e is None:
            self._by_hash[h] = j
        elif e.__class__ is int:
            self._by_hash[h] = [e, j]
        else:
            e.append(j)
        return j

    def encoding(self, j: int) -> bytes:
        """The canonical encoding (:func:`cpn.encoding.encode_multiset`) of id *j*, cached."""
        c = self._codes[j]
        if c is None:
            c = self._codes[j] = encode_multiset(self._objs[j])
        return c


class StateStore:
    """States by node number (from 1), found by key.

    ``tables[p]`` is place *p*'s :class:`PlaceTable` and ``interners[p]`` its
    ``intern_counts``.

    Parameters
    ----------
    places:
        The number of place instances (the store grows to more if given a
        longer state).
    retype:
        Per place, a function giving decoded values their colour set's
        classes (:func:`cpn.encoding.retyper`); :meth:`for_net` fills it in.
    """

    __slots__ = ("tables", "interners", "_keys", "_index", "_retype", "_by_id")

    def __init__(self, places: int = 0, retype: Sequence[Callable[[Any], Any] | None] | None = None,
                 orders: Sequence[dict | None] | None = None) -> None:
        self.tables: list[PlaceTable] = []
        self.interners: list[Callable[[dict, int], int]] = []  # per place, its table's intern_counts
        self._by_id: list[list] = []  # per place, its table's canonical multisets by id
        self._grow(places, orders)
        self._keys: list[tuple | None] = [None]  # node n's key; index 0 unused
        self._index: dict[tuple, int] = {}
        self._retype = list(retype) if retype is not None else []

    @classmethod
    def for_net(cls, net: Any) -> "StateStore":
        """A store for the states of *net*: its places, their colour sets' value
        classes for decoding and their order for canonical multisets."""
        return cls(len(net.places), [retyper(p.colour_set) for p in net.places],
                   [colour_order(p.colour_set) for p in net.places])

    def __len__(self) -> int:
        return len(self._keys) - 1

    def _grow(self, places: int, orders: Sequence[dict | None] | None = None) -> None:
        while len(self.tables) < places:
            i = len(self.tables)
            t = PlaceTable(orders[i] if orders is not None and i < len(orders) else None)
            self.tables.append(t)
            self.interners.append(t.intern_counts)
            self._by_id.append(t._objs)

    # -- keys and states ----------------------------------------------------
    def key(self, state: State, add: bool = False) -> tuple | None:
        """The key of *state*, interning its multisets if *add*; ``None`` if
        not *add* and one of them was never interned."""
        marking = state[0]
        if len(marking) > len(self.tables):
            if not add:
                return None
            self._grow(len(marking))
        ids = []
        for table, m in zip(self.tables, marking):
            j = table.intern(m) if add else table.find(m)
            if j is None:
                return None
            ids.append(j)
        ids.append(state[1])
        return tuple(ids)

    def marking(self, key: tuple) -> tuple:
        """The marking (tuple of canonical multisets) of *key*."""
        by_id = self._by_id
        if len(key) > len(by_id):  # map() stops at the places: the time is left out
            return tuple(map(_getitem, by_id, key))
        return tuple(map(_getitem, by_id, key[:-1]))  # (a key may name fewer places than the store has)

    def state(self, key: tuple) -> State:
        """The state of *key*, made of the canonical multisets."""
        return State(self.marking(key), key[-1])

    def key_of(self, n: int) -> tuple:
        """The key of node *n*."""
        return self._keys[n]  # type: ignore[return-value]

    def state_of(self, n: int) -> State:
        """The state of node *n*."""
        return self.state(self._keys[n])  # type: ignore[arg-type]

    def keys(self) -> Iterable[tuple]:
        """The keys of nodes 1, 2, ... in order."""
        return iter(self._keys[1:])  # type: ignore[arg-type]

    def states(self) -> Iterable[State]:
        """The states of nodes 1, 2, ... in order."""
        state = self.state
        for key in self._keys[1:]:
            yield state(key)  # type: ignore[arg-type]

    def place_column(self, place: int) -> tuple[Any, Sequence[MultiSet]]:
        """``(ids, values)``: per node (from 1, at index ``n - 1``) the id of place
        *place*'s multiset, a read-only numpy int32 array, and the multisets by id."""
        import numpy as np

        ids = np.fromiter((k[place] for k in self._keys[1:]), dtype=np.int32, count=len(self))  # type: ignore[index]
        ids.flags.writeable = False
        return ids, self.tables[place].values()

    # -- nodes --------------------------------------------------------------
    def node(self, key: tuple) -> int | None:
        """The node of *key*, or ``None``."""
        return self._index.get(key)

    def node_lookup(self) -> Callable[[tuple], int | None]:
        """:meth:`node` as the index's own look-up, for an explorer's hot loop (no
        Python call per arc); valid for the store's lifetime."""
        return self._index.get

    def add(self, key: tuple) -> int:
        """Add the state of *key* (known to be absent) as the next node; returns it."""
        n = len(self._keys)
        # the index first: a Ctrl-C between these lines leaves at most an index
        # entry without its node, which truncate() cleans up
        self._index[key] = n
        self._keys.append(key)
        return n

    def find(self, state: State) -> int | None:
        """The node of *state*, or ``None``."""
        key = self.key(state)
        return None if key is None else self._index.get(key)

    def find_or_add(self, state: State) -> tuple[int, bool]:
        """``(node, is_new)``."""
        key = self.key(state, add=True)
        n = self._index.get(key)  # type: ignore[arg-type]
        if n is not None:
            return n, False
        return self.add(key), True  # type: ignore[arg-type]

    def truncate(self, num_nodes: int) -> None:
        """Forget the nodes after *num_nodes* (to roll back an interrupted expansion).

        Tolerates a store caught half-way through :meth:`add` by a Ctrl-C.
        Multisets interned meanwhile stay interned (harmless: they are canonical
        for their contents whether or not a stored state uses them)."""
        keys, index = self._keys, self._index
        while len(keys) - 1 > num_nodes:
            index.pop(keys.pop(), None)  # type: ignore[arg-type]
        if len(index) > len(keys) - 1:  # an index entry whose node was never appended
            for k in [k for k, n in index.items() if n > num_nodes]:
                del index[k]

    # -- the canonical encoding ---------------------------------------------
    def encode(self, key: tuple) -> bytes:
        """The canonical bytes of the state of *key* (equal to
        :func:`cpn.encoding.encode_state` of it)."""
        parts = [t.encoding(j) for t, j in zip(self.tables, key[:-1])]
        parts.append(encode_value(key[-1]))
        return b"".join(parts)

    def fingerprint(self, key: tuple) -> bytes:
        """The 16-byte :func:`fingerprint` of the state of *key*."""
        return hashlib.blake2b(self.encode(key), digest_size=16).digest()

    def owner(self, key: tuple, partitions: int) -> int:
        """The partition (``0 .. partitions-1``) that owns the state of *key*."""
        return int.from_bytes(self.fingerprint(key)[:8], "little") % partitions

    def encode_batch(self, keys: Sequence[tuple]) -> bytes:
        """The states of *keys* as one batch of bytes: each distinct multiset
        once, in its canonical encoding, then per state its multisets' positions
        in that list and its time."""
        tables = self.tables
        slot: dict[tuple[int, int], int] = {}
        head = bytearray()
        rows = bytearray()
        width = len(keys[0]) - 1 if keys else 0
        for key in keys:
            if len(key) - 1 != width:
                raise EncodingError(f"a batch holds states of one net: key {key!r} has {len(key) - 1} places, "
                                    f"not {width}")
            for p in range(width):
                j = key[p]
                i = slot.get((p, j))
                if i is None:
                    i = slot[(p, j)] = len(slot)
                    code = tables[p].encoding(j)
                    write_uint(p, head)
                    write_uint(len(code), head)
                    head += code
                write_uint(i, rows)
            rows += encode_value(key[-1])
        out = bytearray(b"CPNB1")
        write_uint(width, out)
        write_uint(len(slot), out)
        out += head
        write_uint(len(keys), out)
        out += rows
        return bytes(out)

    def decode_batch(self, data: bytes) -> list[tuple]:
        """The keys of the states of an :meth:`encode_batch` batch (made by any
        store of the same net, in any process), their multisets interned here."""
        if data[:5] != b"CPNB1":
            raise EncodingError("not a batch of states (missing the CPNB1 header)")
        r = Reader(data, 5)
        width = r.varint()
        self._grow(width)
        retype = self._retype
        ids = []
        for _ in range(r.varint()):
            p = r.varint()
            if p >= width:
                raise EncodingError(f"a batch names place {p} of a {width}-place net")
            m = decode_multiset(r.raw(r.varint()), retype[p] if p < len(retype) else None)
            ids.append(self.tables[p].intern(m))
        keys = []
        for _ in range(r.varint()):
            try:
                row = [ids[r.varint()] for _ in range(width)]
            except IndexError:
                raise EncodingError("a batch row names a multiset the batch does not hold") from None
            row.append(r.value())
            keys.append(tuple(row))
        if r.pos != len(data):
            raise EncodingError(f"{len(data) - r.pos} bytes left over after a batch")
        return keys


class ArcStore:
    """Arcs as three ``array('i')``: source node, target node, binding-element id.

    Arc *a* (from 1) is at position ``a - 1``.  Binding elements are interned:
    :attr:`elements` holds each distinct one once; :meth:`intern` takes a
    :class:`cpn.BindingElement` or the ``(transition, values)`` pair it equals.
    """

    __slots__ = ("src", "dst", "bid", "elements", "_ids")

    def __init__(self) -> None:
        self.src = array("i")
        self.dst = array("i")
        self.bid = array("i")
        self.elements: list[BindingElement] = []
        self._ids: dict[tuple, int] = {}

    def __len__(self) -> int:
        return len(self.src)

    def intern(self, be: tuple) -> int:
        i = self._ids.get(be)
        if i is None:
            if be.__class__ is not BindingElement:
                be = BindingElement(*be)
            i = self._ids[be] = len(self.elements)
            self.elements.append(be)  # type: ignore[arg-type]
        return i

    def add(self, src: int, dst: int, be: tuple) -> int:
        self.src.append(src)
        self.dst.append(dst)
        self.bid.append(self.intern(be))
        return len(self.src)

    def truncate(self, num_arcs: int, num_elements: int | None = None) -> None:
        """Keep the first *num_arcs* arcs (and the first *num_elements* binding
        elements: those of the arcs kept, when the rest came with the arcs dropped)."""
        del self.src[num_arcs:]
        del self.dst[num_arcs:]
        del self.bid[num_arcs:]
        if num_elements is not None:
            for be in self.elements[num_elements:]:
                self._ids.pop(be, None)
            del self.elements[num_elements:]


def colour_order(cs: Any, limit: int = 1 << 16) -> dict | None:
    """``{value: rank}`` over a finite colour set of at most *limit* values
    (``None`` otherwise): the order canonical multisets list values in."""
    try:
        if not cs.is_finite or cs.size > limit:
            return None
        return {v: i for i, v in enumerate(cs.all())}
    except TypeError:  # unhashable values
        return None


def fingerprint(state: State) -> bytes:
    """A stable 16-byte digest of a state: blake2b of its canonical encoding
    (:func:`cpn.encoding.encode_state`), the same in every process and on
    every machine, pickled or not."""
    return hashlib.blake2b(encode_state(state), digest_size=16).digest()
