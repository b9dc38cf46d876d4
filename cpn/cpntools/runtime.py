"""What translated CPN ML runs on: values, multiset and time operators, and
the part of the SML Basis and of CPN Tools' library that models use.

Representation of CPN ML values in Python:

===================  ===============================================
CPN ML               Python
===================  ===============================================
``()``               ``()``
``true``/``false``   ``True``/``False``
int, real, string    ``int``, ``float``, ``str`` (a ``char`` is a 1-``str``)
tuple, list          ``tuple`` (lists are tuples, as in :mod:`cpn.colours`)
record               the record colour set's value (a tuple with field names)
union value          :class:`cpn.colours.Variant`; enumeration constants are ``str``
index value          the index colour set's value (``ph(3)``)
multiset             :class:`cpn.MultiSet` (:class:`cpn.TimedMultiSet` after ``@+``)
function             a Python callable of **one** argument (a tuple for ``f (a,b)``)
``ref``/``globref``  :class:`Ref`
option               ``Variant("SOME", x)`` / ``Variant("NONE")``
===================  ===============================================

In CPN ML a multiset *is* a list (``'a ms = 'a list``), so functions of
``List`` accept multisets, and a list is accepted wherever a multiset is
expected (:func:`as_ms`, :func:`arc_value`).

Random distribution functions draw from the random source of the running
:class:`cpn.Simulator` (:func:`cpn.simulator.current_random`); with none
running -- in a state space -- they raise :class:`RandomDraw`, which the
engine reports naming the transition and the inscription.

>>> ms_add(ms_n(1, "a"), ("a", "b"))
2`"a"++1`"b"
>>> delay(ms_n(2, 5), 3)
2`5@3
>>> LIBRARY["List.map"](lambda x: x + 1)((1, 2))
(2, 3)
>>> LIBRARY["Int.toString"](-5)
'~5'
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from ..colours import ColourSet, Variant
from ..errors import MultiSetError
from ..multiset import EMPTY, MultiSet, TimedMultiSet

__all__ = [
    "MLRuntimeError",
    "RandomDraw",
    "Ref",
    "ms_n",
    "ms_add",
    "ms_sub",
    "tms_add",
    "delay",
    "as_ms",
    "arc_value",
    "CSOps",
    "LIBRARY",
    "set_now",
    "current_time",
]


class MLRuntimeError(Exception):
    """An ML exception raised by translated code (``Match``, ``Empty``,
    ``Subtract``, ...).  Not a :class:`cpn.CPNError` on purpose: the engine
    wraps it with the transition, the inscription and the binding."""

    def __init__(self, name: str, detail: str = "", value: Any = None) -> None:
        self.name = name
        self.value = value
        super().__init__(f"ML exception {name}" + (f": {detail}" if detail else ""))


class RandomDraw(Exception):
    """A random distribution function called with no simulation running."""


class Ref:
    """An ML reference cell (``ref``, ``globref``)."""

    __slots__ = ("value", "name")

    def __init__(self, value: Any, name: str = "") -> None:
        self.value = value
        self.name = name

    def __repr__(self) -> str:
        return f"ref {self.value!r}"


# ----------------------------------------------------------------------
# model time: set by the inscriptions that need it (they receive `now`)

_NOW = [0]


def set_now(now: Any) -> None:
    _NOW[0] = now


def current_time(_unit: Any = ()) -> Any:
    """CPN ML ``time()``: the model time of the occurrence being computed."""
    return _NOW[0]


# ----------------------------------------------------------------------
# multisets


def ms_n(k: Any, v: Any) -> MultiSet:
    """CPN ML ``k`v``."""
    if not isinstance(k, int) or isinstance(k, bool):
        raise MLRuntimeError("Type", f"the coefficient of ` must be an int, got {k!r}")
    if k < 0:
        raise MLRuntimeError("Subtract", f"negative coefficient {k}`{v!r}")
    if k == 0:
        return EMPTY
    return MultiSet._make({v: k})


def as_ms(x: Any) -> MultiSet:
    """A multiset from a multiset or an ML list (a tuple)."""
    if isinstance(x, MultiSet):
        return x
    if isinstance(x, tuple) and not isinstance(x, Variant) and type(x) is tuple:
        return MultiSet(list(x))
    return MultiSet._make({x: 1})


def _as_tms(x: Any) -> TimedMultiSet:
    if isinstance(x, TimedMultiSet):
        return x
    return TimedMultiSet((v, 0) for v in as_ms(x))


def ms_add(a: Any, b: Any) -> MultiSet:
    """CPN ML ``a ++ b``."""
    if isinstance(a, TimedMultiSet) or isinstance(b, TimedMultiSet):
        return tms_add(a, b)
    return as_ms(a) + as_ms(b)


def tms_add(a: Any, b: Any) -> TimedMultiSet:
    """CPN ML ``a +++ b`` (timed multisets; untimed tokens get delay 0)."""
    return _as_tms(a) + _as_tms(b)


def ms_sub(a: Any, b: Any) -> MultiSet:
    """CPN ML ``a -- b``; raises ML ``Subtract`` when *b* is not included in *a*."""
    try:
        if isinstance(a, TimedMultiSet):
            return a.take(as_ms(b) if not isinstance(b, TimedMultiSet) else b.untimed())
        return as_ms(a) - as_ms(b)
    except MultiSetError as e:
        raise MLRuntimeError("Subtract", str(e)) from None


def delay(x: Any, d: Any) -> TimedMultiSet:
    """CPN ML ``x @+ d``: the tokens of *x*, *d* time units after the occurrence."""
    if isinstance(d, bool) or not isinstance(d, (int, float)):
        raise MLRuntimeError("Type", f"a time delay must be a number, got {d!r}")
    if d < 0:
        raise MLRuntimeError("Time", f"negative time delay {d}")
    if isinstance(x, TimedMultiSet):
        return x.shifted(d, None)
    return TimedMultiSet((v, d) for v in as_ms(x))


def arc_value(v: Any, cs: ColourSet) -> Any:
    """The result of an arc expression or initial marking for a place of *cs*:
    a multiset, one token, or an ML list of tokens (a multiset in CPN ML)."""
    if isinstance(v, MultiSet):
        return v
    if v in cs:
        return v
    if type(v) is tuple and all(x in cs for x in v):
        return MultiSet(list(v))
    return v


# ----------------------------------------------------------------------
# colour set functions: CS.all(), CS.mkstr(v), CS.ran(), ...


def _rng() -> Any:
    from ..randomness import current_random

    r = current_random()
    if r is None:
        raise RandomDraw(
            "a random distribution function was called with no simulation running: a state space "
            "cannot explore random draws (CPN Tools' discrete, uniform, exponential, CS.ran(), ...); "
            "simulate the model instead (cpn simulate)"
        )
    return r


class CSOps:
    """The ML structure of a colour set: ``CS.all()``, ``CS.size()``,
    ``CS.mkstr``, ``CS.ran()``, ``CS.ord``, ``CS.col``, ``CS.legal``, ``CS.mult``."""

    FUNCTIONS = ("all", "size", "mkstr", "ran", "ord", "col", "legal", "mult", "lt")

    def __init__(self, cs: ColourSet) -> None:
        self.cs = cs

    def all(self, _u: Any = ()) -> MultiSet:
        return MultiSet(list(self.cs.all()))

    def size(self, _u: Any = ()) -> int:
        return self.cs.size

    def mkstr(self, v: Any) -> str:
        return self.cs.show(v)

    def ran(self, _u: Any = ()) -> Any:
        values = self.cs.all()
        return values[int(_rng().random() * len(values))]

    def ord(self, v: Any) -> int:
        return self.cs.ordinal(v)

    def col(self, i: int) -> Any:
        values = self.cs.all()
        if not 0 <= i < len(values):
            raise MLRuntimeError("Subscript", f"{self.cs.name}.col({i}): out of range 0..{len(values) - 1}")
        return values[i]

    def legal(self, v: Any) -> bool:
        return v in self.cs

    def lt(self, ab: tuple) -> bool:
        return self.cs.key(ab[0]) < self.cs.key(ab[1])

    def mult(self, mss: tuple) -> MultiSet:
        """The product of the multisets of the components (``PR.mult(a, b)``)."""
        out: dict = {}

        def go(i: int, prefix: tuple, count: int) -> None:
            if i == len(mss):
                out[prefix] = out.get(prefix, 0) + count
                return
            for v, n in as_ms(mss[i]).items():
                go(i + 1, prefix + (v,), count * n)

        go(0, (), 1)
        return MultiSet(out)


# ----------------------------------------------------------------------
# the library


def _curry2(f: Callable[[Any, Any], Any]) -> Callable:
    return lambda a: lambda b: f(a, b)


def _curry3(f: Callable[[Any, Any, Any], Any]) -> Callable:
    return lambda a: lambda b: lambda c: f(a, b, c)


def _seq(x: Any) -> tuple:
    """An ML list (or a multiset, which is a list in CPN ML) as a tuple."""
    if isinstance(x, tuple):
        return x
    if isinstance(x, MultiSet):
        return tuple(x)
    raise MLRuntimeError("Type", f"expected a list, got {x!r}")


def _hd(l: Any) -> Any:
    l = _seq(l)
    if not l:
        raise MLRuntimeError("Empty", "List.hd []")
    return l[0]


def _tl(l: Any) -> tuple:
    l = _seq(l)
    if not l:
        raise MLRuntimeError("Empty", "List.tl []")
    return l[1:]


def _last(l: Any) -> Any:
    l = _seq(l)
    if not l:
        raise MLRuntimeError("Empty", "List.last []")
    return l[-1]


def _nth(a: tuple) -> Any:
    l, i = _seq(a[0]), a[1]
    if not 0 <= i < len(l):
        raise MLRuntimeError("Subscript", f"List.nth: index {i} of a list of {len(l)}")
    return l[i]


def _take(a: tuple) -> tuple:
    l, i = _seq(a[0]), a[1]
    if not 0 <= i <= len(l):
        raise MLRuntimeError("Subscript", f"List.take: {i} of a list of {len(l)}")
    return l[:i]


def _drop(a: tuple) -> tuple:
    l, i = _seq(a[0]), a[1]
    if not 0 <= i <= len(l):
        raise MLRuntimeError("Subscript", f"List.drop: {i} of a list of {len(l)}")
    return l[i:]


def _foldl(f: Callable, z: Any, l: Any) -> Any:
    for x in _seq(l):
        z = f((x, z))
    return z


def _foldr(f: Callable, z: Any, l: Any) -> Any:
    for x in reversed(_seq(l)):
        z = f((x, z))
    return z


def _tabulate(a: tuple) -> tuple:
    n, f = a
    if n < 0:
        raise MLRuntimeError("Size", f"List.tabulate with {n}")
    return tuple(f(i) for i in range(n))


def _find(p: Callable, l: Any) -> Variant:
    for x in _seq(l):
        if p(x):
            return Variant("SOME", x)
    return Variant("NONE")


def _partition(p: Callable, l: Any) -> tuple:
    l = _seq(l)
    return tuple(x for x in l if p(x)), tuple(x for x in l if not p(x))


def _int_to_string(i: Any) -> str:
    return f"~{-i}" if i < 0 else str(i)


def _real_to_string(r: float) -> str:
    s = repr(float(r))
    if s.endswith(".0"):
        s = s[:-2] + ".0"
    return s.replace("-", "~")


def _int_from_string(s: str) -> Variant:
    t = s.strip().replace("~", "-")
    try:
        return Variant("SOME", int(t))
    except ValueError:
        return Variant("NONE")


def _sub(a: tuple) -> str:
    s, i = a
    if not 0 <= i < len(s):
        raise MLRuntimeError("Subscript", f"String.sub: index {i} of a string of {len(s)}")
    return s[i]


def _substring(a: tuple) -> str:
    s, i, n = a
    if i < 0 or n < 0 or i + n > len(s):
        raise MLRuntimeError("Subscript", f"String.substring({s!r}, {i}, {n})")
    return s[i:i + n]


def _size(x: Any) -> int:
    if isinstance(x, str):
        return len(x)
    if isinstance(x, MultiSet):
        return x.size
    return len(_seq(x))


def _valof(o: Any) -> Any:
    if isinstance(o, tuple) and len(o) == 2 and o[0] == "SOME":
        return o[1]
    raise MLRuntimeError("Option", "Option.valOf NONE")


def _ms_to_col(m: Any) -> Any:
    m = as_ms(m)
    if m.size != 1:
        raise MLRuntimeError("ms_to_col", f"ms_to_col of a multiset of {m.size} tokens")
    return next(iter(m))


def _cf(a: tuple) -> int:
    return as_ms(a[1]).count(a[0])


def _deref(r: Any) -> Any:
    if not isinstance(r, Ref):
        raise MLRuntimeError("Type", f"! applied to {r!r}, which is not a reference")
    return r.value


def _assign(r: Any, v: Any) -> tuple:
    if not isinstance(r, Ref):
        raise MLRuntimeError("Type", f":= applied to {r!r}, which is not a reference")
    r.value = v
    return ()


def _real_div(a: Any, b: Any) -> float:
    if b == 0:
        raise MLRuntimeError("Div", "division by zero")
    return a / b


def _int_div(a: int, b: int) -> int:
    if b == 0:
        raise MLRuntimeError("Div", "division by zero")
    return a // b


def _int_mod(a: int, b: int) -> int:
    if b == 0:
        raise MLRuntimeError("Div", "mod by zero")
    return a % b


def _floor(r: float) -> int:
    return math.floor(r)


def _round(r: float) -> int:
    # SML rounds to the nearest, ties to even (like Python's round)
    return round(r)


# random distribution functions (CPN Tools' definitions)


def _discrete(a: tuple) -> int:
    lo, hi = a
    if lo > hi:
        raise MLRuntimeError("discrete", f"discrete({lo},{hi}): empty range")
    return _rng().randint(lo, hi)


def _uniform(a: tuple) -> float:
    lo, hi = a
    return _rng().uniform(lo, hi)


def _exponential(rate: float) -> float:
    if rate <= 0:
        raise MLRuntimeError("exponential", f"exponential({rate}): the rate must be > 0")
    return _rng().expovariate(rate)


def _normal(a: tuple) -> float:
    mean, variance = a
    return _rng().gauss(mean, math.sqrt(variance))


def _bernoulli(p: float) -> int:
    return 1 if _rng().random() < p else 0


def _binomial(a: tuple) -> int:
    n, p = a
    r = _rng()
    return sum(1 for _ in range(n) if r.random() < p)


def _poisson(m: float) -> int:
    r = _rng()
    limit, k, prod = math.exp(-m), 0, r.random()
    while prod > limit:
        k += 1
        prod *= r.random()
    return k


def _erlang(a: tuple) -> float:
    n, rate = a
    r = _rng()
    return sum(r.expovariate(rate) for _ in range(n))


def _ms_random(m: Any) -> Any:
    items = tuple(as_ms(m))
    if not items:
        raise MLRuntimeError("Empty", "random of an empty multiset")
    return items[int(_rng().random() * len(items))]


#: Functions of the library by their CPN ML name.  Curried SML functions are
#: curried here too; the others take their arguments as one tuple.
LIBRARY: dict[str, Any] = {
    "not": lambda b: not b,
    "~": lambda x: -x,
    "abs": abs,
    "!": _deref,
    "ref": lambda v: Ref(v),
    "ignore": lambda _x: (),
    "hd": _hd, "List.hd": _hd,
    "tl": _tl, "List.tl": _tl,
    "null": lambda l: len(_seq(l)) == 0, "List.null": lambda l: len(_seq(l)) == 0,
    "length": lambda l: len(_seq(l)), "List.length": lambda l: len(_seq(l)),
    "rev": lambda l: _seq(l)[::-1], "List.rev": lambda l: _seq(l)[::-1],
    "List.last": _last,
    "List.nth": _nth, "List.take": _take, "List.drop": _drop,
    "List.concat": lambda ls: tuple(x for l in _seq(ls) for x in _seq(l)),
    "List.tabulate": _tabulate,
    "map": lambda f: lambda l: tuple(f(x) for x in _seq(l)),
    "List.map": lambda f: lambda l: tuple(f(x) for x in _seq(l)),
    "app": lambda f: lambda l: [f(x) for x in _seq(l)] and (),
    "List.app": lambda f: lambda l: [f(x) for x in _seq(l)] and (),
    "List.filter": lambda p: lambda l: tuple(x for x in _seq(l) if p(x)),
    "List.exists": lambda p: lambda l: any(p(x) for x in _seq(l)),
    "List.all": lambda p: lambda l: all(p(x) for x in _seq(l)),
    "List.find": _curry2(_find),
    "List.partition": _curry2(_partition),
    "foldl": _curry3(_foldl), "List.foldl": _curry3(_foldl),
    "foldr": _curry3(_foldr), "List.foldr": _curry3(_foldr),
    "Int.toString": _int_to_string,
    "Int.fromString": _int_from_string,
    "Int.max": lambda a: max(a), "Int.min": lambda a: min(a), "Int.abs": abs,
    "IntInf.toInt": lambda i: i, "IntInf.fromInt": lambda i: i, "IntInf.toString": _int_to_string,
    "Real.fromInt": float, "real": float, "Real.toString": _real_to_string,
    "Real.floor": _floor, "floor": _floor, "Real.ceil": math.ceil, "ceil": math.ceil,
    "Real.round": _round, "round": _round, "Real.trunc": math.trunc, "trunc": math.trunc,
    "Real.max": lambda a: max(a), "Real.min": lambda a: min(a), "Real.abs": abs,
    "Math.sqrt": math.sqrt, "Math.exp": math.exp, "Math.ln": math.log,
    "Math.pow": lambda a: math.pow(*a), "Math.pi": math.pi,
    "String.concat": lambda l: "".join(_seq(l)), "concat": lambda l: "".join(_seq(l)),
    "String.size": len, "size": _size,
    "String.sub": _sub, "String.substring": _substring,
    "String.str": lambda c: c, "str": lambda c: c,
    "String.implode": lambda l: "".join(_seq(l)), "implode": lambda l: "".join(_seq(l)),
    "String.explode": lambda s: tuple(s), "explode": lambda s: tuple(s),
    "String.isPrefix": lambda a: lambda b: b.startswith(a),
    "Char.ord": ord, "ord": ord, "Char.chr": chr, "chr": chr,
    "Bool.toString": lambda b: "true" if b else "false",
    "Option.valOf": _valof, "valOf": _valof,
    "Option.isSome": lambda o: o[0] == "SOME", "isSome": lambda o: o[0] == "SOME",
    "SOME": lambda x: Variant("SOME", x), "NONE": Variant("NONE"),
    "Fail": lambda msg: ("Fail", msg),  # raise Fail "..." (the .cpn writer's stand-ins)
    "ms_to_col": _ms_to_col,
    "cf": _cf,
    "random": _ms_random,
    "discrete": _discrete, "uniform": _uniform, "exponential": _exponential, "normal": _normal,
    "bernoulli": _bernoulli, "binomial": _binomial, "poisson": _poisson, "erlang": _erlang,
}

#: Library functions that draw random numbers.
RANDOM_FUNCTIONS = frozenset(
    ["discrete", "uniform", "exponential", "normal", "bernoulli", "binomial", "poisson", "erlang", "random"]
)

#: Structures (and functions) this reader refuses, with the feature they belong to.
UNSUPPORTED_STRUCTURES = {
    "TextIO": "file I/O (TextIO)",
    "BinIO": "file I/O (BinIO)",
    "OS": "operating-system access (OS)",
    "Output": "CPN Tools' simulation output files (Output)",
    "MSC": "message sequence charts (MSC)",
    "ConnManagementLayer": "Comms/CPN external communication",
    "CPN'Replications": "CPN Tools' batch replications (CPN'Replications)",
    "CPN'PerfReport": "CPN Tools' performance report options (CPN'PerfReport)",
    "CPN'Sim": "CPN Tools' simulator internals",
    "SSQueries": "CPN Tools' state-space query library (use analysis/ctl)",
    "OGSet": "CPN Tools' state-space query library (use analysis/ctl)",
}
UNSUPPORTED_FUNCTIONS = {
    "print": "printing from inscriptions (print)",
    "acceptConnection": "Comms/CPN external communication",
    "openConnection": "Comms/CPN external communication",
    "closeConnection": "Comms/CPN external communication",
    "send": "Comms/CPN external communication",
    "receive": "Comms/CPN external communication",
    "stringEncode": "Comms/CPN external communication",
    "stringDecode": "Comms/CPN external communication",
    "CPN'save_debug_info": "CPN Tools' simulator internals",
    "use": "loading ML files (use)",
}
