"""Multisets of tokens, untimed and timed.

Both kinds are immutable and hashable from birth; the hash is the sum of the
well-mixed hashes of their ``(value, multiplicity)`` items (no XOR of hashes).

>>> a = ms("x", "y", "y")
>>> a
1`"x"++2`"y"
>>> a.size, a["y"], "z" in a
(3, 2, False)
>>> a + ms("x") == MultiSet({"x": 2, "y": 2})
True
>>> a - ms("y")
1`"x"++1`"y"
>>> 2 * ms("x")
2`"x"
>>> ms("x") <= a, a <= ms("x")
(True, False)
>>> sorted(a)
['x', 'y', 'y']

Timed multisets carry a timestamp on each token (``1`x@5``):

>>> t = TimedMultiSet([("p", 5), ("p", 2), ("q", 0)])
>>> t
1`"p"@2+++1`"p"@5+++1`"q"@0
>>> t.count("p"), t.size
(2, 3)
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Any

from .colours import _generic_key, show_value
from .errors import MultiSetError

__all__ = ["MultiSet", "TimedMultiSet", "ms", "empty", "token_hash"]


class MultiSet:
    """An immutable multiset: a map from values to positive multiplicities.

    Build one from an iterable of values, or from a mapping ``value -> count``.
    Iteration yields each value as many times as it occurs.

    Its hash is computed once, at birth: the exact integer sum of
    ``multiplicity * token_hash(value)`` over its items.  A sum (unlike an
    XOR) does not cancel equal items, and adding or removing k copies of a
    value changes it by ``k * token_hash(value)``, which is how the engine
    updates it when it builds a successor marking.  :func:`token_hash`
    passes Python's hash through a 64-bit finaliser first: Python's hashes
    of small ints and of tuples of them are nearly linear in the values, so
    their plain sums collide (the 4,096 subsets of 1..12 would get only
    1,358 distinct sums) and every state-store look-up pays for it.
    """

    __slots__ = ("_d", "_h", "_n")

    def __new__(cls, tokens: Iterable | Mapping | None = None) -> "MultiSet":
        d: dict = {}
        if tokens is None:
            pass
        elif isinstance(tokens, MultiSet):
            d = dict(tokens._d)
        elif isinstance(tokens, Mapping):
            for v, n in tokens.items():
                if not isinstance(n, int) or isinstance(n, bool) or n < 0:
                    raise MultiSetError(f"multiplicity of {v!r} must be a non-negative int, got {n!r}")
                if n:
                    d[v] = n
        else:
            for v in tokens:
                d[v] = d.get(v, 0) + 1
        return cls._make(d)

    def __init__(self, tokens: Any = None) -> None:
        pass

    @classmethod
    def _make(cls, d: dict, h: int | None = None) -> "MultiSet":
        """Wrap a dict of positive counts without copying or checking (engine use)."""
        m = object.__new__(cls)
        m._d = d
        m._h = cls._hash_items(d) if h is None else h
        m._n = None
        return m

    # -- queries ----------------------------------------------------------
    @property
    def size(self) -> int:
        """Total number of tokens, counting multiplicities."""
        if self._n is None:
            self._n = sum(self._d.values())
        return self._n

    def __len__(self) -> int:
        return self.size

    def __bool__(self) -> bool:
        return bool(self._d)

    def count(self, value: Any) -> int:
        """The multiplicity of *value* (0 when absent)."""
        return self._d.get(value, 0)

    __getitem__ = count

    def __contains__(self, value: Any) -> bool:
        return value in self._d

    def __iter__(self) -> Iterator:
        for v, n in self._d.items():
            for _ in range(n):
                yield v

    def items(self) -> Iterable[tuple[Any, int]]:
        """``(value, multiplicity)`` pairs."""
        return self._d.items()

    def distinct(self) -> Iterable:
        """The values that occur, once each."""
        return self._d.keys()

    def counts(self) -> dict:
        """A fresh ``dict`` of value -> multiplicity."""
        return dict(self._d)

    # -- algebra ----------------------------------------------------------
    def __add__(self, other: "MultiSet") -> "MultiSet":
        if not isinstance(other, MultiSet) or isinstance(other, TimedMultiSet):
            return NotImplemented
        if not other._d:
            return self
        if not self._d:
            return other
        d = dict(self._d)
        for v, n in other._d.items():
            d[v] = d.get(v, 0) + n
        return MultiSet._make(d)

    def __sub__(self, other: "MultiSet") -> "MultiSet":
        if not isinstance(other, MultiSet) or isinstance(other, TimedMultiSet):
            return NotImplemented
        d = dict(self._d)
        for v, n in other._d.items():
            have = d.get(v, 0)
            if have < n:
                raise MultiSetError(
                    f"cannot subtract {n}`{show_value(v)} from {self!r}: it has only {have}"
                )
            if have == n:
                del d[v]
            else:
                d[v] = have - n
        return MultiSet._make(d)

    def __mul__(self, k: int) -> "MultiSet":
        if not isinstance(k, int) or isinstance(k, bool):
            return NotImplemented
        if k < 0:
            raise MultiSetError(f"a multiset can only be scaled by a non-negative int, got {k}")
        if k == 0:
            return EMPTY
        return MultiSet._make({v: n * k for v, n in self._d.items()})

    __rmul__ = __mul__

    def __le__(self, other: "MultiSet") -> bool:
        if not isinstance(other, MultiSet):
            return NotImplemented
        od = other._d
        return all(od.get(v, 0) >= n for v, n in self._d.items())

    def __ge__(self, other: "MultiSet") -> bool:
        if not isinstance(other, MultiSet):
            return NotImplemented
        return other <= self

    def __lt__(self, other: "MultiSet") -> bool:
        return self <= other and self != other

    def __gt__(self, other: "MultiSet") -> bool:
        return other <= self and self != other

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            if isinstance(other, MultiSet):
                return False
            return NotImplemented
        return self._h == other._h and self._d == other._d  # type: ignore[attr-defined]

    def __ne__(self, other: object) -> bool:
        r = self.__eq__(other)
        return r if r is NotImplemented else not r

    def __hash__(self) -> int:
        return self._h

    def __reduce__(self) -> Any:
        return (MultiSet, (dict(self._d),))

    def __copy__(self) -> "MultiSet":
        return self

    def __deepcopy__(self, memo: Any) -> "MultiSet":
        return self

    # -- printing -----------------------------------------------------------
    def text(self, show: Callable[[Any], str] | None = None, key: Callable[[Any], Any] | None = None) -> str:
        """CPN Tools' text: ``1`ph(1)++2`ph(3)``; ``empty`` for the empty multiset."""
        if not self._d:
            return "empty"
        show = show or show_value
        key = key or _generic_key
        return "++".join(f"{n}`{show(v)}" for v, n in sorted(self._d.items(), key=lambda vn: key(vn[0])))

    def __repr__(self) -> str:
        return self.text()


_M64 = (1 << 64) - 1
_MEMO_LIMIT = 1 << 16  # entries kept by the hash memos (caches: emptied when full, so memory stays bounded)
_token_memo: dict = {}
_item_memo: dict = {}


def _mix(h: int) -> int:
    """SplitMix64's finaliser: a bijection of 64-bit words that spreads every input bit."""
    h &= _M64
    h = ((h ^ (h >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    h = ((h ^ (h >> 27)) * 0x94D049BB133111EB) & _M64
    return h ^ (h >> 31)


def token_hash(value: Any) -> int:
    """The well-mixed hash of one token value; an untimed multiset's hash is
    the sum of its tokens' ``token_hash``.

    Equal values (``1``, ``ph(1)``, ``True``) get equal hashes, as Python
    requires; the result depends on the value only (it is memoised, but the
    memo is a cache).

    >>> token_hash(1) == token_hash(1.0) != token_hash(2)
    True
    >>> hash(ms(1, 2, 2)) == hash(token_hash(1) + 2 * token_hash(2))
    True
    """
    h = _token_memo.get(value)
    if h is None:
        h = _mix(hash((value,)))
        if len(_token_memo) >= _MEMO_LIMIT:
            _token_memo.clear()  # the same dict: generated code holds its .get
        _token_memo[value] = h
    return h


def _item_hash(item: tuple) -> int:
    """The well-mixed hash of a timed multiset's ``(value, timestamps)`` item."""
    h = _item_memo.get(item)
    if h is None:
        h = _mix(hash(item))
        if len(_item_memo) >= _MEMO_LIMIT:
            _item_memo.clear()
        _item_memo[item] = h
    return h


def _items_hash(d: dict) -> int:
    """The hash of an untimed multiset's ``{value: multiplicity}``."""
    h = 0
    get = _token_memo.get
    for v, n in d.items():
        x = get(v)
        h += n * (token_hash(v) if x is None else x)
    return h


def _timed_items_hash(d: dict) -> int:
    """The hash of a timed multiset's ``{value: timestamps}``."""
    h = 0
    get = _item_memo.get
    for item in d.items():
        x = get(item)
        h += _item_hash(item) if x is None else x
    return h


MultiSet._hash_items = staticmethod(_items_hash)  # type: ignore[attr-defined]


EMPTY = MultiSet()
#: the empty multiset (CPN ML's ``empty``); multisets are values, so one instance serves all
empty = EMPTY


def ms(*values: Any) -> MultiSet:
    """A multiset of the given values (one token each).

    >>> ms(1, 2, 2)
    1`1++2`2
    >>> ms()
    empty
    """
    d: dict = {}
    for v in values:
        d[v] = d.get(v, 0) + 1
    return MultiSet._make(d)


_set_h = MultiSet.__dict__["_h"].__set__  # the slot itself, under TimedMultiSet's lazy property
_get_h = MultiSet.__dict__["_h"].__get__


class TimedMultiSet(MultiSet):
    """An immutable multiset of timed tokens.

    Internally a map from value to the sorted tuple of its tokens'
    timestamps.  ``count(v)`` and ``size`` ignore time; :meth:`ready`
    counts tokens whose timestamp is at most a given time.  When tokens are
    removed (:meth:`take`), the ones with the smallest timestamps go first.
    """

    __slots__ = ()

    # The hash is the same sum of well-mixed item hashes as ever, but made the
    # first time it is asked for (``hash``, ``==``, a state store's ``_h``): a
    # simulation step builds a timed multiset per written place and most are
    # never hashed.  The ``_h`` slot holds None (or is unset) until then.
    @classmethod
    def _make(cls, d: dict, h: int | None = None) -> "TimedMultiSet":  # type: ignore[override]
        """Wrap a dict of sorted timestamp tuples without copying or checking (engine use);
        its hash is computed when first needed unless *h* is given."""
        m = object.__new__(cls)
        m._d = d
        _set_h(m, h)
        m._n = None
        return m

    @property  # type: ignore[override]
    def _h(self) -> int:
        try:
            h = _get_h(self)
        except AttributeError:  # made by generated code, which leaves the slot unset
            h = None
        if h is None:
            h = _timed_items_hash(self._d)
            _set_h(self, h)
        return h

    @_h.setter
    def _h(self, h: int) -> None:
        _set_h(self, h)

    def __hash__(self) -> int:
        return self._h

    def __new__(cls, tokens: Iterable[tuple[Any, float]] | None = None) -> "TimedMultiSet":
        d: dict = {}
        if tokens is not None:
            for v, t in tokens:
                d.setdefault(v, []).append(t)
        return cls._make({v: tuple(sorted(ts)) for v, ts in d.items()})

    @property
    def size(self) -> int:
        if self._n is None:
            self._n = sum(len(ts) for ts in self._d.values())
        return self._n

    def count(self, value: Any) -> int:
        return len(self._d.get(value, ()))

    __getitem__ = count

    def __iter__(self) -> Iterator:
        for v, ts in self._d.items():
            for _ in ts:
                yield v

    def items(self) -> Iterable[tuple[Any, int]]:  # type: ignore[override]
        """``(value, multiplicity)`` pairs, ignoring time."""
        return ((v, len(ts)) for v, ts in self._d.items())

    def timed_items(self) -> Iterator[tuple[Any, float]]:
        """``(value, timestamp)`` for each token."""
        for v, ts in self._d.items():
            for t in ts:
                yield v, t

    def timestamps(self, value: Any) -> tuple:
        """The sorted timestamps of the tokens of *value*."""
        return self._d.get(value, ())

    def untimed(self) -> MultiSet:
        """The same tokens without timestamps."""
        return MultiSet._make({v: len(ts) for v, ts in self._d.items()})

    def counts(self) -> dict:
        return {v: len(ts) for v, ts in self._d.items()}

    def ready(self, value: Any, now: float) -> int:
        """How many tokens of *value* have a timestamp ``<= now``."""
        return sum(1 for t in self._d.get(value, ()) if t <= now)

    def take(self, demand: MultiSet) -> "TimedMultiSet":
        """Remove the tokens of *demand*, earliest timestamps first."""
        d = dict(self._d)
        for v, n in demand.items():
            ts = d.get(v, ())
            if len(ts) < n:
                raise MultiSetError(
                    f"cannot remove {n}`{show_value(v)} from {self!r}: it has only {len(ts)}"
                )
            rest = ts[n:]
            if rest:
                d[v] = rest
            else:
                del d[v]
        return TimedMultiSet._make(d)

    def put(self, tokens: Iterable[tuple[Any, float]]) -> "TimedMultiSet":
        """Add ``(value, timestamp)`` tokens."""
        d = dict(self._d)
        for v, t in tokens:
            ts = d.get(v)
            d[v] = (t,) if ts is None else tuple(sorted(ts + (t,)))
        return TimedMultiSet._make(d)

    def shifted(self, dt: float, floor: float | None = 0) -> "TimedMultiSet":
        """Timestamps moved by *dt*, those below *floor* raised to it.

        Returns *self* when nothing moves (e.g. tokens already at the floor),
        so time condensation keeps untouched places identical.

        >>> t = TimedMultiSet([("a", 0), ("b", 7)])
        >>> t.shifted(-5)
        1`"a"@0+++1`"b"@2
        >>> u = t.shifted(-5)
        >>> u.shifted(0) is u
        True
        >>> a = TimedMultiSet([("a", 0)])
        >>> a.shifted(-5) is a
        True
        """
        d = {}
        same = True
        for v, ts in self._d.items():
            if floor is None:
                new = tuple([t + dt for t in ts])
            else:
                new = tuple([floor if t + dt < floor else t + dt for t in ts])
            if same and new != ts:
                same = False
            d[v] = new
        return self if same else TimedMultiSet._make(d)

    def __add__(self, other: Any) -> "TimedMultiSet":
        if not isinstance(other, TimedMultiSet):
            return NotImplemented
        return self.put(other.timed_items())

    def __sub__(self, other: Any) -> "TimedMultiSet":
        if isinstance(other, TimedMultiSet):
            return self.take(other.untimed())
        if isinstance(other, MultiSet):
            return self.take(other)
        return NotImplemented

    def __mul__(self, k: int) -> "TimedMultiSet":  # type: ignore[override]
        if not isinstance(k, int) or k < 0:
            return NotImplemented
        return TimedMultiSet._make({v: tuple(sorted(ts * k)) for v, ts in self._d.items()} if k else {})

    __rmul__ = __mul__

    def __le__(self, other: Any) -> bool:
        if not isinstance(other, MultiSet):
            return NotImplemented
        return all(other.count(v) >= len(ts) for v, ts in self._d.items())

    def __reduce__(self) -> Any:
        return (TimedMultiSet, (list(self.timed_items()),))

    def text(self, show: Callable[[Any], str] | None = None, key: Callable[[Any], Any] | None = None) -> str:
        """CPN Tools' text: ``1`x@5+++2`y@3``."""
        if not self._d:
            return "empty"
        show = show or show_value
        key = key or _generic_key
        parts = []
        for v, ts in sorted(self._d.items(), key=lambda vt: key(vt[0])):
            groups: dict = {}
            for t in ts:
                groups[t] = groups.get(t, 0) + 1
            for t, n in groups.items():
                parts.append(f"{n}`{show(v)}@{_show_time(t)}")
        return "+++".join(parts)


def _show_time(t: float) -> str:
    if isinstance(t, float) and t.is_integer():
        return str(int(t))
    return str(t)


TimedMultiSet._hash_items = staticmethod(_timed_items_hash)  # type: ignore[attr-defined]
