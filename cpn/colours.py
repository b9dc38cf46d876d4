"""Colour sets: the types of tokens.

Every colour set has a name, answers membership (``v in cs``), orders its
values (:meth:`ColourSet.key`), prints them as CPN Tools does
(:meth:`ColourSet.show`) and, when finite, lists them (:meth:`ColourSet.all`)
and steps through them cyclically (:meth:`ColourSet.succ`,
:meth:`ColourSet.pred`).  Any colour set can be *timed*: tokens of a place of a
timed colour set carry a timestamp.

Values are plain, immutable Python values so that hashing and equality run at C
speed: ``()`` for unit, ``bool``, ``int``, ``float``, ``str`` (strings and
enumeration constants), tuples (products and lists), and small ``int`` /
``tuple`` subclasses for index values (``ph(3)``), records and union variants.

>>> PH = index("PH", 1, 5, label="ph")
>>> PH(3), PH.size, PH.succ(PH(5))
(ph(3), 5, ph(1))
>>> COLOUR = enum("COLOUR", "red", "green")
>>> "red" in COLOUR, "blue" in COLOUR
(True, False)
>>> PAIR = product("PAIR", PH, COLOUR)
>>> PAIR.size
10
>>> PAIR.show((PH(2), "green"))
'(ph(2),green)'
>>> R = record("R", x=integer(), tag=string())
>>> R(x=1, tag="a")
{x=1,tag="a"}
>>> integer("SMALL", 0, 3).all()
(0, 1, 2, 3)
"""

# Long by design: the colour-set kinds of CPN ML (unit, bool, int, real, string, enum, index, product, record, union, list, subset, alias) share one ColourSet protocol; each is a short class, and one module keeps their common rules (order, membership, show) in view.

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Any

from .errors import ColourError

__all__ = [
    "ColourSet",
    "IndexValue",
    "Variant",
    "unit",
    "boolean",
    "integer",
    "real",
    "string",
    "enum",
    "index",
    "product",
    "record",
    "union",
    "list_of",
    "subset",
    "alias",
    "UNIT",
    "BOOL",
    "INT",
    "REAL",
    "STRING",
    "TIME",
    "show_value",
]

#: Largest finite colour set that may be enumerated for a free variable.
ENUMERATION_LIMIT = 10_000

#: Largest colour set whose values :meth:`ColourSet.all` lists (a range of 10**9
#: integers is a fine colour set, but not a tuple in memory); ``size`` needs no listing.
MATERIALISE_LIMIT = 1_000_000


class ColourSet:
    """Base class of colour sets; use the factory functions to make one.

    Subclasses implement :meth:`_contains`, and for finite sets
    :meth:`_values`.  Colour sets are immutable and compare by identity.
    """

    __slots__ = ("name", "timed", "symmetric", "_all", "_pos")

    kind = "colour set"

    def __init__(self, name: str, timed: bool = False) -> None:
        if not isinstance(name, str) or not name:
            raise ColourError(f"a colour set needs a non-empty name, got {name!r}")
        self.name = name
        self.timed = bool(timed)
        #: declared symmetric (``index(..., symmetric=True)``): a candidate for symmetry reduction
        self.symmetric = False
        self._all: tuple | None = None
        self._pos: dict | None = None

    # -- membership -----------------------------------------------------
    def _contains(self, value: Any) -> bool:
        raise NotImplementedError  # pragma: no cover - abstract

    def __contains__(self, value: Any) -> bool:
        try:
            return bool(self._contains(value))
        except TypeError:
            return False

    def check(self, value: Any, where: str = "") -> Any:
        """Return *value* if it belongs to the set, else raise :class:`ColourError`.

        >>> index("PH", 1, 3).check(7, "place 'Top'P 1'")
        Traceback (most recent call last):
        ...
        cpn.errors.ColourError: place 'Top'P 1': 7 is not in colour set PH (index ph(1)..ph(3))
        """
        if value not in self:
            prefix = f"{where}: " if where else ""
            raise ColourError(f"{prefix}{value!r} is not in colour set {self.describe()}")
        return value

    # -- finiteness -----------------------------------------------------
    @property
    def is_finite(self) -> bool:
        """Whether the set has finitely many values that :meth:`all` can list."""
        return False

    def _values(self) -> Iterable:
        raise ColourError(f"colour set {self.name} is infinite: it has no all()")

    def all(self) -> tuple:
        """All values, in the set's order (finite sets of at most
        :data:`MATERIALISE_LIMIT` values; a larger one raises :class:`ColourError`).

        >>> integer("BIG", 1, 10**9).all()
        Traceback (most recent call last):
        ...
        cpn.errors.ColourError: colour set BIG (int 1..1000000000) has 1000000000 values; listing them all is limited to 1000000
        """
        if self._all is None:
            if not self.is_finite:
                raise ColourError(f"colour set {self.describe()} is infinite: it has no all()")
            n = self._count()
            if n is not None and n > MATERIALISE_LIMIT:
                raise ColourError(
                    f"colour set {self.describe()} has {n} values; listing them all is limited to {MATERIALISE_LIMIT}"
                )
            self._all = tuple(self._values())
        return self._all

    def _count(self) -> int | None:
        """The number of values when it is known without listing them, else None."""
        return None

    @property
    def size(self) -> int:
        """Number of values (finite sets only; counted without listing them where possible).

        >>> integer("BIG", 1, 10**9).size
        1000000000
        """
        if not self.is_finite:
            raise ColourError(f"colour set {self.describe()} is infinite: it has no size")
        n = self._count()
        return len(self.all()) if n is None else n

    def __len__(self) -> int:
        return self.size

    def __bool__(self) -> bool:
        # a colour set is a value, never "empty": `if cs:` must not count an infinite set
        return True

    def __iter__(self) -> Iterator:
        return iter(self.all())

    def ordinal(self, value: Any) -> int:
        """Position of *value* in :meth:`all` (0-based)."""
        if self._pos is None:
            self._pos = {v: i for i, v in enumerate(self.all())}
        try:
            return self._pos[value]
        except KeyError:
            raise ColourError(f"{value!r} is not in colour set {self.describe()}") from None

    def succ(self, value: Any) -> Any:
        """The next value, cyclically (finite sets only)."""
        values = self.all()
        return values[(self.ordinal(value) + 1) % len(values)]

    def pred(self, value: Any) -> Any:
        """The previous value, cyclically (finite sets only)."""
        values = self.all()
        return values[(self.ordinal(value) - 1) % len(values)]

    next = succ
    prev = pred

    # -- order and printing --------------------------------------------
    def key(self, value: Any) -> Any:
        """A sort key giving the set's total order."""
        return _generic_key(value)

    def show(self, value: Any) -> str:
        """The value as CPN Tools prints it."""
        return show_value(value)

    def describe(self) -> str:
        return self.name

    def with_time(self, timed: bool = True) -> "ColourSet":
        """A copy of this colour set whose tokens carry timestamps."""
        clone = object.__new__(type(self))
        for cls in type(self).__mro__:
            for slot in getattr(cls, "__slots__", ()):
                if hasattr(self, slot):
                    object.__setattr__(clone, slot, getattr(self, slot))
        clone.timed = bool(timed)
        return clone

    def __repr__(self) -> str:
        t = " timed" if self.timed else ""
        return f"<colour set {self.describe()}{t}>"


# ----------------------------------------------------------------------
# printing and ordering of plain values


def show_value(value: Any) -> str:
    """Print a value as CPN Tools would.

    >>> show_value(("a", 1, True, ()))
    '("a",1,true,())'
    """
    if value is True:
        return "true"
    if value is False:
        return "false"
    if isinstance(value, (IndexValue, Variant, Record)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace('"', '\\"') + '"'
    if isinstance(value, tuple):
        if value == ():
            return "()"
        return "(" + ",".join(show_value(v) for v in value) + ")"
    if isinstance(value, list):
        return "[" + ",".join(show_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return repr(value)


_RANKS = {bool: 0, int: 1, float: 1, str: 2, tuple: 3}


def _generic_key(value: Any) -> Any:
    if isinstance(value, bool):
        return (0, int(value))
    if isinstance(value, (int, float)):
        return (1, value)
    if isinstance(value, str):
        return (2, value)
    if isinstance(value, tuple):
        return (3, tuple(_generic_key(v) for v in value))
    return (9, type(value).__name__, repr(value))


# ----------------------------------------------------------------------
# simple colour sets


class _Unit(ColourSet):
    __slots__ = ()
    kind = "unit"

    def _contains(self, value: Any) -> bool:
        return value == () and isinstance(value, tuple)

    @property
    def is_finite(self) -> bool:
        return True

    def _values(self) -> Iterable:
        return ((),)

    def show(self, value: Any) -> str:
        return "()"


class _Bool(ColourSet):
    __slots__ = ()
    kind = "bool"

    def _contains(self, value: Any) -> bool:
        return isinstance(value, bool)

    @property
    def is_finite(self) -> bool:
        return True

    def _values(self) -> Iterable:
        return (False, True)


class _Int(ColourSet):
    __slots__ = ("lo", "hi")
    kind = "int"

    def __init__(self, name: str, lo: int | None, hi: int | None, timed: bool) -> None:
        super().__init__(name, timed)
        if lo is not None and hi is not None and lo > hi:
            raise ColourError(f"colour set {name}: empty range {lo}..{hi}")
        self.lo, self.hi = lo, hi

    def _contains(self, value: Any) -> bool:
        if not isinstance(value, int) or isinstance(value, bool):
            return False
        return (self.lo is None or value >= self.lo) and (self.hi is None or value <= self.hi)

    @property
    def is_finite(self) -> bool:
        return self.lo is not None and self.hi is not None

    def _values(self) -> Iterable:
        return range(self.lo, self.hi + 1)

    def _count(self) -> int | None:
        return self.hi - self.lo + 1 if self.is_finite else None

    def ordinal(self, value: Any) -> int:
        if value not in self:
            raise ColourError(f"{value!r} is not in colour set {self.describe()}")
        return value - self.lo

    def key(self, value: Any) -> Any:
        return value

    def describe(self) -> str:
        if self.lo is None and self.hi is None:
            return self.name
        lo = "" if self.lo is None else self.lo
        hi = "" if self.hi is None else self.hi
        return f"{self.name} (int {lo}..{hi})"


class _Real(ColourSet):
    __slots__ = ()
    kind = "real"

    def _contains(self, value: Any) -> bool:
        return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)

    def key(self, value: Any) -> Any:
        return value


class _String(ColourSet):
    __slots__ = ()
    kind = "string"

    def _contains(self, value: Any) -> bool:
        return isinstance(value, str)

    def key(self, value: Any) -> Any:
        return value


class _Enum(ColourSet):
    __slots__ = ("values",)
    kind = "enum"

    def __init__(self, name: str, values: tuple[str, ...], timed: bool) -> None:
        super().__init__(name, timed)
        if not values:
            raise ColourError(f"enumerated colour set {name} needs at least one value")
        for v in values:
            if not isinstance(v, str) or not v.isidentifier():
                raise ColourError(
                    f"enumerated colour set {name}: value {v!r} is not an identifier string"
                )
        if len(set(values)) != len(values):
            raise ColourError(f"enumerated colour set {name}: duplicate values in {values!r}")
        self.values = tuple(values)

    def _contains(self, value: Any) -> bool:
        return isinstance(value, str) and value in self.all()

    @property
    def is_finite(self) -> bool:
        return True

    def _values(self) -> Iterable:
        return self.values

    def key(self, value: Any) -> Any:
        return self.ordinal(value)

    def show(self, value: Any) -> str:
        return str(value)

    def describe(self) -> str:
        return f"{self.name} (with {' | '.join(self.values)})"


class IndexValue(int):
    """A value of an index colour set, printed as ``label(n)``.

    It is an ``int`` so that hashing and equality run at C speed; arithmetic
    on it gives a plain ``int``.
    """

    __slots__ = ()
    _label = "idx"

    def __repr__(self) -> str:
        return f"{self._label}({int(self)})"

    __str__ = __repr__

    def __reduce__(self) -> Any:
        # The class is made per colour set at run time; it pickles as the plain
        # int it equals (same hash), so states can travel between processes.
        return (int, (int(self),))


class _Index(ColourSet):
    __slots__ = ("lo", "hi", "label", "_type", "_succ", "_pred")
    kind = "index"

    def __init__(self, name: str, lo: int, hi: int, label: str, timed: bool) -> None:
        super().__init__(name, timed)
        if not (isinstance(lo, int) and isinstance(hi, int)) or lo > hi:
            raise ColourError(f"index colour set {name}: bad range {lo!r}..{hi!r}")
        self.lo, self.hi, self.label = lo, hi, label
        self._type = type(f"{name}Value", (IndexValue,), {"__slots__": (), "_label": label})
        values = [self._type(i) for i in range(lo, hi + 1)] if hi - lo < 1_000_000 else None
        # successor / predecessor tables: one dict lookup in inscriptions' hot paths
        self._succ = None if values is None else {v: values[(i + 1) % len(values)] for i, v in enumerate(values)}
        self._pred = None if values is None else {v: values[i - 1] for i, v in enumerate(values)}

    def __call__(self, n: int) -> IndexValue:
        if not isinstance(n, int) or isinstance(n, bool) or not self.lo <= n <= self.hi:
            raise ColourError(
                f"index colour set {self.describe()}: {n!r} is out of range {self.lo}..{self.hi}"
            )
        return self._type(n)

    def _contains(self, value: Any) -> bool:
        return isinstance(value, int) and not isinstance(value, bool) and self.lo <= value <= self.hi

    @property
    def is_finite(self) -> bool:
        return True

    def _values(self) -> Iterable:
        return (self._type(i) for i in range(self.lo, self.hi + 1))

    def _count(self) -> int | None:
        return self.hi - self.lo + 1

    def ordinal(self, value: Any) -> int:
        if value not in self:
            raise ColourError(f"{value!r} is not in colour set {self.describe()}")
        return int(value) - self.lo

    def succ(self, value: Any) -> IndexValue:
        try:
            return self._succ[value]  # type: ignore[index]
        except (KeyError, TypeError):
            return self._type(self.lo + (self.ordinal(value) + 1) % (self.hi - self.lo + 1))

    def pred(self, value: Any) -> IndexValue:
        try:
            return self._pred[value]  # type: ignore[index]
        except (KeyError, TypeError):
            return self._type(self.lo + (self.ordinal(value) - 1) % (self.hi - self.lo + 1))

    next = succ
    prev = pred

    def key(self, value: Any) -> Any:
        return int(value)

    def show(self, value: Any) -> str:
        return f"{self.label}({int(value)})"

    def describe(self) -> str:
        return f"{self.name} (index {self.label}({self.lo})..{self.label}({self.hi}))"


# ----------------------------------------------------------------------
# structured colour sets


def _product_count(components: tuple[ColourSet, ...]) -> int | None:
    n = 1
    for c in components:
        if not c.is_finite:
            return None
        n *= c.size
    return n


class _Product(ColourSet):
    __slots__ = ("components",)
    kind = "product"

    def __init__(self, name: str, components: tuple[ColourSet, ...], timed: bool) -> None:
        super().__init__(name, timed)
        if len(components) < 2:
            raise ColourError(f"product colour set {name} needs at least two components")
        for c in components:
            _require_cs(c, f"product colour set {name}")
        self.components = tuple(components)

    def _contains(self, value: Any) -> bool:
        return (
            isinstance(value, tuple)
            and len(value) == len(self.components)
            and all(v in c for v, c in zip(value, self.components))
        )

    @property
    def is_finite(self) -> bool:
        return all(c.is_finite for c in self.components)

    def _values(self) -> Iterable:
        return itertools.product(*(c.all() for c in self.components))

    def _count(self) -> int | None:
        return _product_count(self.components)

    def key(self, value: Any) -> Any:
        return tuple(c.key(v) for c, v in zip(self.components, value))

    def show(self, value: Any) -> str:
        return "(" + ",".join(c.show(v) for c, v in zip(self.components, value)) + ")"

    def describe(self) -> str:
        return f"{self.name} (product {' * '.join(c.name for c in self.components)})"


class Record(tuple):
    """Base of record values: a tuple with named fields, printed ``{x=1,y=2}``."""

    __slots__ = ()
    _fields: tuple[str, ...] = ()
    _cs: "ColourSet | None" = None

    def __getattr__(self, name: str) -> Any:
        try:
            return self[type(self)._fields.index(name)]
        except ValueError:
            raise AttributeError(
                f"record {type(self).__name__} has no field {name!r}; fields: {type(self)._fields}"
            ) from None

    def __repr__(self) -> str:
        cs = type(self)._cs
        shows = (
            [c.show(v) for c, v in zip(cs.fields.values(), self)]  # type: ignore[union-attr]
            if cs is not None
            else [show_value(v) for v in self]
        )
        return "{" + ",".join(f"{f}={s}" for f, s in zip(type(self)._fields, shows)) + "}"

    def replace(self, **changes: Any) -> "Record":
        """A copy with some fields changed (the functional update)."""
        values = list(self)
        for k, v in changes.items():
            values[type(self)._fields.index(k)] = v
        return type(self)(values)

    def asdict(self) -> dict[str, Any]:
        return dict(zip(type(self)._fields, self))

    def __reduce__(self) -> Any:
        # pickles as the plain tuple it equals (the record class is made at run time)
        return (tuple, (tuple(self),))


class _Record(ColourSet):
    __slots__ = ("fields", "_type")
    kind = "record"

    def __init__(self, name: str, fields: Mapping[str, ColourSet], timed: bool) -> None:
        super().__init__(name, timed)
        if not fields:
            raise ColourError(f"record colour set {name} needs at least one field")
        for f, c in fields.items():
            _require_cs(c, f"record colour set {name}, field {f!r}")
        self.fields = dict(fields)
        self._type = type(name, (Record,), {"__slots__": (), "_fields": tuple(fields), "_cs": self})

    def __call__(self, *args: Any, **kwargs: Any) -> Record:
        names = tuple(self.fields)
        if args and kwargs:
            raise ColourError(f"record {self.name}: give fields by position or by name, not both")
        if kwargs:
            missing = [f for f in names if f not in kwargs]
            extra = [k for k in kwargs if k not in self.fields]
            if missing or extra:
                raise ColourError(
                    f"record {self.name}: missing fields {missing} / unknown fields {extra}; "
                    f"expected {list(names)}"
                )
            args = tuple(kwargs[f] for f in names)
        if len(args) != len(names):
            raise ColourError(f"record {self.name} has {len(names)} fields {list(names)}, got {len(args)}")
        return self._type(args)

    def _contains(self, value: Any) -> bool:
        return (
            isinstance(value, tuple)
            and len(value) == len(self.fields)
            and all(v in c for v, c in zip(value, self.fields.values()))
        )

    @property
    def is_finite(self) -> bool:
        return all(c.is_finite for c in self.fields.values())

    def _values(self) -> Iterable:
        return (self._type(t) for t in itertools.product(*(c.all() for c in self.fields.values())))

    def _count(self) -> int | None:
        return _product_count(tuple(self.fields.values()))

    def key(self, value: Any) -> Any:
        return tuple(c.key(v) for c, v in zip(self.fields.values(), value))

    def show(self, value: Any) -> str:
        return "{" + ",".join(
            f"{f}={c.show(v)}" for (f, c), v in zip(self.fields.items(), value)
        ) + "}"

    def describe(self) -> str:
        return f"{self.name} (record {', '.join(f'{f}:{c.name}' for f, c in self.fields.items())})"


class Variant(tuple):
    """A value of a union colour set: ``(tag, value)``, printed ``tag(value)`` or ``tag``."""

    __slots__ = ()

    def __new__(cls, tag: str, value: Any = None) -> "Variant":
        return tuple.__new__(cls, (tag, value))

    @property
    def tag(self) -> str:
        return self[0]

    @property
    def value(self) -> Any:
        return self[1]

    def __repr__(self) -> str:
        return self[0] if self[1] is None else f"{self[0]}({show_value(self[1])})"

    def __getnewargs__(self) -> tuple:
        return (self[0], self[1])


class _Union(ColourSet):
    __slots__ = ("variants",)
    kind = "union"

    def __init__(self, name: str, variants: Mapping[str, ColourSet | None], timed: bool) -> None:
        super().__init__(name, timed)
        if not variants:
            raise ColourError(f"union colour set {name} needs at least one variant")
        for tag, c in variants.items():
            if c is not None:
                _require_cs(c, f"union colour set {name}, variant {tag!r}")
        self.variants = dict(variants)

    def __getattr__(self, tag: str) -> Any:
        variants = object.__getattribute__(self, "variants")
        if tag in variants:
            cs = variants[tag]
            if cs is None:
                return Variant(tag)
            return lambda v: Variant(tag, cs.check(v, f"union {self.name}, variant {tag}"))
        raise AttributeError(tag)

    def _contains(self, value: Any) -> bool:
        if not isinstance(value, tuple) or len(value) != 2 or value[0] not in self.variants:
            return False
        cs = self.variants[value[0]]
        return value[1] is None if cs is None else value[1] in cs

    @property
    def is_finite(self) -> bool:
        return all(c is None or c.is_finite for c in self.variants.values())

    def _values(self) -> Iterable:
        for tag, cs in self.variants.items():
            if cs is None:
                yield Variant(tag)
            else:
                for v in cs.all():
                    yield Variant(tag, v)

    def key(self, value: Any) -> Any:
        tags = list(self.variants)
        cs = self.variants[value[0]]
        return (tags.index(value[0]), None if cs is None else cs.key(value[1]))

    def show(self, value: Any) -> str:
        cs = self.variants[value[0]]
        return value[0] if cs is None else f"{value[0]}({cs.show(value[1])})"

    def describe(self) -> str:
        parts = [t if c is None else f"{t} of {c.name}" for t, c in self.variants.items()]
        return f"{self.name} (union {' + '.join(parts)})"


class _List(ColourSet):
    __slots__ = ("element", "min_len", "max_len")
    kind = "list"

    def __init__(
        self, name: str, element: ColourSet, min_len: int, max_len: int | None, timed: bool
    ) -> None:
        super().__init__(name, timed)
        _require_cs(element, f"list colour set {name}")
        if min_len < 0 or (max_len is not None and max_len < min_len):
            raise ColourError(f"list colour set {name}: bad length bounds {min_len}..{max_len}")
        self.element, self.min_len, self.max_len = element, min_len, max_len

    def _contains(self, value: Any) -> bool:
        if not isinstance(value, tuple):
            return False
        if len(value) < self.min_len or (self.max_len is not None and len(value) > self.max_len):
            return False
        return all(v in self.element for v in value)

    @property
    def is_finite(self) -> bool:
        return self.max_len is not None and self.element.is_finite

    def _values(self) -> Iterable:
        elems = self.element.all()
        for n in range(self.min_len, self.max_len + 1):  # type: ignore[operator]
            yield from itertools.product(elems, repeat=n)

    def key(self, value: Any) -> Any:
        return tuple(self.element.key(v) for v in value)

    def show(self, value: Any) -> str:
        return "[" + ",".join(self.element.show(v) for v in value) + "]"

    def describe(self) -> str:
        bounds = "" if (self.min_len == 0 and self.max_len is None) else f" with {self.min_len}..{self.max_len}"
        return f"{self.name} (list {self.element.name}{bounds}; values are tuples)"


class _Subset(ColourSet):
    __slots__ = ("base", "predicate", "members")
    kind = "subset"

    def __init__(
        self,
        name: str,
        base: ColourSet,
        predicate: Callable[[Any], bool] | None,
        members: tuple | None,
        timed: bool,
    ) -> None:
        super().__init__(name, timed)
        _require_cs(base, f"subset colour set {name}")
        if (predicate is None) == (members is None):
            raise ColourError(f"subset colour set {name}: give either a predicate or a list of values")
        if members is not None:
            for m in members:
                base.check(m, f"subset colour set {name}")
            members = tuple(sorted(set(members), key=base.key))
        self.base, self.predicate, self.members = base, predicate, members

    def _contains(self, value: Any) -> bool:
        if value not in self.base:
            return False
        if self.members is not None:
            return value in self.members
        return bool(self.predicate(value))  # type: ignore[misc]

    @property
    def is_finite(self) -> bool:
        return self.members is not None or self.base.is_finite

    def _values(self) -> Iterable:
        if self.members is not None:
            return self.members
        return (v for v in self.base.all() if self.predicate(v))  # type: ignore[misc]

    def key(self, value: Any) -> Any:
        return self.base.key(value)

    def show(self, value: Any) -> str:
        return self.base.show(value)

    def describe(self) -> str:
        return f"{self.name} (subset of {self.base.name})"


class _Alias(ColourSet):
    __slots__ = ("base",)
    kind = "alias"

    def __init__(self, name: str, base: ColourSet, timed: bool) -> None:
        super().__init__(name, timed)
        _require_cs(base, f"alias colour set {name}")
        self.base = base

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self.base(*args, **kwargs)  # type: ignore[operator]

    def _contains(self, value: Any) -> bool:
        return value in self.base

    @property
    def is_finite(self) -> bool:
        return self.base.is_finite

    def _values(self) -> Iterable:
        return self.base.all()

    def _count(self) -> int | None:
        return self.base.size if self.base.is_finite else None

    def ordinal(self, value: Any) -> int:
        return self.base.ordinal(value)

    def succ(self, value: Any) -> Any:
        return self.base.succ(value)

    def pred(self, value: Any) -> Any:
        return self.base.pred(value)

    next = succ
    prev = pred

    def key(self, value: Any) -> Any:
        return self.base.key(value)

    def show(self, value: Any) -> str:
        return self.base.show(value)

    def describe(self) -> str:
        return f"{self.name} (= {self.base.describe()})"


def _require_cs(c: Any, where: str) -> None:
    if not isinstance(c, ColourSet):
        raise ColourError(f"{where}: expected a colour set, got {c!r} of type {type(c).__name__}")


# ----------------------------------------------------------------------
# factories


def unit(name: str = "UNIT", timed: bool = False) -> ColourSet:
    """The one-value colour set; its value is ``()`` (CPN Tools' ``()``, PNML's dot)."""
    return _Unit(name, timed)


def boolean(name: str = "BOOL", timed: bool = False) -> ColourSet:
    """``False`` and ``True``, printed ``false`` and ``true``."""
    return _Bool(name, timed)


def integer(name: str = "INT", lo: int | None = None, hi: int | None = None, timed: bool = False) -> ColourSet:
    """Integers, optionally restricted to ``lo..hi`` (then finite)."""
    return _Int(name, lo, hi, timed)


def real(name: str = "REAL", timed: bool = False) -> ColourSet:
    """Finite floating-point numbers (ints accepted)."""
    return _Real(name, timed)


def string(name: str = "STRING", timed: bool = False) -> ColourSet:
    """Python strings."""
    return _String(name, timed)


def enum(name: str, *values: str, timed: bool = False, symmetric: bool = False) -> ColourSet:
    """An enumerated colour set of identifier constants (values are ``str``).

    *symmetric* declares that the net treats the values alike (up to a
    permutation, or a rotation): symmetry reduction
    (``state_space(net, reduce="symmetry")``) then permutes them, after
    checking that the net really is symmetric in them.
    """
    cs = _Enum(name, tuple(values), timed)
    cs.symmetric = bool(symmetric)
    return cs


def index(name: str, lo: int, hi: int, label: str | None = None, timed: bool = False,
          symmetric: bool = False) -> ColourSet:
    """``label(lo) .. label(hi)``; call the set to make a value: ``PH(3)``.

    The label defaults to the lower-cased name.  *symmetric*: as for :func:`enum`.
    """
    cs = _Index(name, lo, hi, label or name.lower(), timed)
    cs.symmetric = bool(symmetric)
    return cs


def product(name: str, *components: ColourSet, timed: bool = False) -> ColourSet:
    """Tuples whose i-th component is in the i-th colour set."""
    return _Product(name, tuple(components), timed)


def record(name: str, timed: bool = False, **fields: ColourSet) -> ColourSet:
    """Records with named fields; call the set to make a value: ``R(x=1, y=2)``."""
    return _Record(name, fields, timed)


def union(name: str, timed: bool = False, **variants: ColourSet | None) -> ColourSet:
    """Tagged variants; ``U.tag(value)`` or ``U.tag`` (for a variant with no data)."""
    return _Union(name, variants, timed)


def list_of(
    name: str, element: ColourSet, min_len: int = 0, max_len: int | None = None, timed: bool = False
) -> ColourSet:
    """Lists of elements as tuples, optionally with length bounds (then finite)."""
    return _List(name, element, min_len, max_len, timed)


def subset(
    name: str,
    base: ColourSet,
    predicate: Callable[[Any], bool] | None = None,
    values: Iterable | None = None,
    timed: bool = False,
) -> ColourSet:
    """The values of *base* satisfying *predicate*, or the listed *values*."""
    return _Subset(name, base, predicate, None if values is None else tuple(values), timed)


def alias(name: str, base: ColourSet, timed: bool | None = None) -> ColourSet:
    """Another name for *base* (timed like *base* unless said otherwise)."""
    return _Alias(name, base, base.timed if timed is None else timed)


#: CPN ML's ``UNIT``: the one value ``()`` (a P/T net's places; an arc inscription ``None`` is ``1`()``)
UNIT = unit()
#: CPN ML's ``BOOL``: ``False``, ``True``
BOOL = boolean()
#: CPN ML's ``INT``: every Python ``int`` (unbounded, so not finite: use :func:`integer` with bounds)
INT = integer()
#: CPN ML's ``REAL``: Python ``float`` values (not finite)
REAL = real()
#: CPN ML's ``STRING``: Python ``str`` values (not finite)
STRING = string()
#: CPN ML's ``TIME``: model times, the integers from 0
TIME = integer("TIME", 0)


def values_within(a: ColourSet, b: ColourSet) -> bool:
    """Whether every value of colour set *a* is, by the two definitions, a value of *b*
    (``False`` when that cannot be told without testing values).  Time does not matter:
    ``INT`` and ``INT timed`` hold the same values.  The code generator uses it to leave
    out membership tests of produced tokens whose values are known to lie in *a*.

    >>> values_within(integer("A", 1, 3), integer("B", timed=True)), values_within(integer("B"), integer("A", 1, 3))
    (True, False)
    >>> values_within(product("P", integer("I"), string("S")), product("Q", integer("J", timed=True), string("T")))
    True
    """
    while isinstance(a, _Alias):
        a = a.base
    while isinstance(b, _Alias):
        b = b.base
    if a is b:
        return True
    if type(a) is not type(b):
        return False
    if type(a) in (_Unit, _Bool, _Real, _String):
        return True
    if type(a) is _Int:
        return ((b.lo is None or (a.lo is not None and a.lo >= b.lo))  # type: ignore[attr-defined]
                and (b.hi is None or (a.hi is not None and a.hi <= b.hi)))  # type: ignore[attr-defined]
    if type(a) is _Product:
        ca, cb = a.components, b.components  # type: ignore[attr-defined]
        return len(ca) == len(cb) and all(values_within(x, y) for x, y in zip(ca, cb))
    return False


def product_components(cs: ColourSet) -> tuple[ColourSet, ...] | None:
    """The components of product colour set *cs* (through aliases), or None when it is no product."""
    while isinstance(cs, _Alias):
        cs = cs.base
    return cs.components if isinstance(cs, _Product) else None


def membership_code(cs: ColourSet, v: str, fallback: str) -> str | None:
    """Python source of a test equivalent to ``v in cs`` (*v* a local name) for the simple
    colour sets -- ints (with their bounds), indexes, strings, booleans, and products of
    those -- or None.  *fallback* is the source of the general test (``v in <the colour set>``),
    used for a value of a product colour set that is not a plain tuple (a tuple
    subclass may iterate differently).  The generated code inlines it.

    >>> membership_code(integer("N", 1, None), "x", "")
    '(isinstance(x, int) and x.__class__ is not bool and x >= 1)'
    """
    while isinstance(cs, _Alias):
        cs = cs.base
    t = type(cs)
    if t is _String:
        return f"isinstance({v}, str)"
    if t is _Bool:
        return f"isinstance({v}, bool)"
    if t is _Index:
        return f"(isinstance({v}, int) and {v}.__class__ is not bool and {cs.lo!r} <= {v} <= {cs.hi!r})"  # type: ignore[attr-defined]
    if t is _Int:
        parts = [f"isinstance({v}, int)", f"{v}.__class__ is not bool"]
        if cs.lo is not None:  # type: ignore[attr-defined]
            parts.append(f"{v} >= {cs.lo!r}")  # type: ignore[attr-defined]
        if cs.hi is not None:  # type: ignore[attr-defined]
            parts.append(f"{v} <= {cs.hi!r}")  # type: ignore[attr-defined]
        return "(" + " and ".join(parts) + ")"
    if t is _Product:
        comps = []
        for i, c in enumerate(cs.components):  # type: ignore[attr-defined]
            if isinstance(c, _Product):
                return None
            code = membership_code(c, f"{v}[{i}]", "")
            if code is None:
                return None
            comps.append(code)
        n = len(comps)
        return (f"(({v}.__class__ is tuple and len({v}) == {n} and {' and '.join(comps)}) "
                f"if {v}.__class__ is tuple else {fallback})")
    return None
