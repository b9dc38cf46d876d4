"""Symmetric-net terms: a small typed syntax tree and its translation to engine inscriptions.

The reader (:mod:`cpn.pnml.reader_symmetric`) turns PNML ``<structure>``
elements into these nodes; the writer (:mod:`cpn.pnml.writer`) turns them
back into PNML.  :func:`arc_inscription` translates a multiset term into an
engine arc inscription: each summand that is a variable, a constant or a
tuple of those becomes a *pattern* (so that input arcs bind variables by
matching tokens); other summands (``successor(x)``, ``all``, ``subtract``,
tuples with ``all`` components) become Python callables generated once, at
load time, whose parameters are the variables they use.  :func:`guards`
splits a condition at its top-level ``and`` into one callable per conjunct,
so that the engine checks each as soon as its variables are bound.  Every
generated callable carries its syntax tree in the attribute ``pnml_term``.

>>> from cpn import colours, var
>>> P = colours.index("P", 1, 3)
>>> x = VarT(var("x", P))
>>> ins = arc_inscription(Add((NumberOf(2, x), NumberOf(1, Succ(x, 1)))))
>>> ins.terms[0]
Copies(2, Var('x', P))
>>> succ = ins.terms[1].pattern
>>> succ(P(3)), succ.pnml_term == Succ(x, 1)
(p(1), True)
>>> closed_value(All(P))
1`p(1)++1`p(2)++1`p(3)
>>> [g(x=P(1), y=P(2)) for g in guards(Cmp("lessthan", x, VarT(var("y", P))))]
[True]
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..colours import ColourSet
from ..errors import ColourError
from ..inscriptions import Const, Copies, Sum, Tuple, Var
from ..multiset import MultiSet

__all__ = [
    "Term",
    "VarT",
    "ConstT",
    "Succ",
    "TupleT",
    "All",
    "Empty",
    "NumberOf",
    "Add",
    "Sub",
    "And",
    "Or",
    "Not",
    "Cmp",
    "BoolConst",
    "COMPARISONS",
    "arc_inscription",
    "guards",
    "closed_value",
    "variables",
    "is_multiset",
]

#: PNML comparison operators and their Python spelling.
COMPARISONS = {
    "equality": "==",
    "inequality": "!=",
    "lessthan": "<",
    "lessthanorequal": "<=",
    "greaterthan": ">",
    "greaterthanorequal": ">=",
}


class Term:
    """Base class of term nodes."""

    __slots__ = ()


@dataclass(frozen=True)
class VarT(Term):
    var: Var

    @property
    def cs(self) -> ColourSet:
        return self.var.colour_set  # type: ignore[return-value]


@dataclass(frozen=True)
class ConstT(Term):
    value: Any
    cs: ColourSet


@dataclass(frozen=True)
class Succ(Term):
    """``successor`` (step +1) or ``predecessor`` (step -1), cyclic."""

    arg: Term
    step: int

    @property
    def cs(self) -> ColourSet:
        return self.arg.cs  # type: ignore[attr-defined]


@dataclass(frozen=True)
class TupleT(Term):
    items: tuple
    cs: ColourSet | None = None


@dataclass(frozen=True)
class All(Term):
    cs: ColourSet


@dataclass(frozen=True)
class Empty(Term):
    cs: ColourSet


@dataclass(frozen=True)
class NumberOf(Term):
    count: int
    arg: Term


@dataclass(frozen=True)
class Add(Term):
    items: tuple


@dataclass(frozen=True)
class Sub(Term):
    left: Term
    right: Term


@dataclass(frozen=True)
class And(Term):
    items: tuple


@dataclass(frozen=True)
class Or(Term):
    items: tuple


@dataclass(frozen=True)
class Not(Term):
    arg: Term


@dataclass(frozen=True)
class Cmp(Term):
    op: str  # a key of COMPARISONS
    left: Term
    right: Term


@dataclass(frozen=True)
class BoolConst(Term):
    value: bool


def is_multiset(t: Term) -> bool:
    """Whether *t* denotes a multiset (rather than one value)."""
    if isinstance(t, (All, Empty, NumberOf, Add, Sub)):
        return True
    if isinstance(t, TupleT):
        return any(is_multiset(i) for i in t.items)
    return False


def variables(t: Term) -> tuple[Var, ...]:
    """The variables of a term, in order of first occurrence."""
    out: dict[str, Var] = {}

    def walk(n: Term) -> None:
        if isinstance(n, VarT):
            out.setdefault(n.var.name, n.var)
        elif isinstance(n, (Succ, NumberOf, Not)):
            walk(n.arg)
        elif isinstance(n, (TupleT, Add, And, Or)):
            for i in n.items:
                walk(i)
        elif isinstance(n, (Sub, Cmp)):
            walk(n.left)
            walk(n.right)

    walk(t)
    return tuple(out.values())


# ----------------------------------------------------------------------
# code generation


def _ms_pairs(pairs: Any, *multisets: MultiSet) -> MultiSet:
    d: dict = {}
    for k, v in pairs:
        d[v] = d.get(v, 0) + k
    for m in multisets:
        for v, n in m.items():
            d[v] = d.get(v, 0) + n
    return MultiSet._make({v: n for v, n in d.items() if n})


def _scale(k: int, m: MultiSet) -> MultiSet:
    return k * m


def _tuple_product(*components: Any) -> MultiSet:
    d: dict = {}
    for combo in itertools.product(*components):
        v = tuple(c[0] for c in combo)
        n = 1
        for c in combo:
            n *= c[1]
        d[v] = d.get(v, 0) + n
    return MultiSet._make(d)


def _subtract(a: MultiSet, b: MultiSet) -> MultiSet:
    return a - b


class _Gen:
    def __init__(self) -> None:
        self.ns: dict[str, Any] = {
            "_pairs": _ms_pairs,
            "_scale": _scale,
            "_tprod": _tuple_product,
            "_sub": _subtract,
        }
        self._n = itertools.count()
        self._tables: dict[tuple, str] = {}

    def const(self, value: Any, prefix: str = "_k") -> str:
        name = f"{prefix}{next(self._n)}"
        self.ns[name] = value
        return name

    def table(self, kind: str, cs: ColourSet, step: int = 0) -> str:
        key = (kind, id(cs), step)
        if key not in self._tables:
            if kind == "succ":
                values = cs.all()
                n = len(values)
                tab = {v: values[(i + step) % n] for i, v in enumerate(values)}
                self._tables[key] = self.const(tab, "_s")
            elif kind == "ord":
                self._tables[key] = self.const({v: i for i, v in enumerate(cs.all())}, "_o")
            elif kind == "all":
                self._tables[key] = self.const(tuple((v, 1) for v in cs.all()), "_a")
        return self._tables[key]

    # -- values ---------------------------------------------------------
    def value(self, t: Term) -> str:
        if isinstance(t, VarT):
            return t.var.name
        if isinstance(t, ConstT):
            if t.value == () or isinstance(t.value, bool):
                return repr(t.value)
            return self.const(t.value)
        if isinstance(t, Succ):
            cs = t.cs
            if getattr(cs, "kind", "") == "int" and cs.is_finite:
                # arithmetic, not a table: a range may have 10**9 values
                lo, n = cs.lo, cs.size  # type: ignore[attr-defined]
                return f"({lo} + ({self.value(t.arg)} - {lo} + {t.step}) % {n})"
            return f"{self.table('succ', cs, t.step)}[{self.value(t.arg)}]"
        if isinstance(t, TupleT):
            return "(" + "".join(self.value(i) + ", " for i in t.items) + ")"
        if isinstance(t, BoolConst):
            return repr(t.value)
        raise AssertionError(t)  # pragma: no cover

    # -- multisets --------------------------------------------------------
    def multiset(self, t: Term) -> str:
        pairs: list[str] = []
        others: list[str] = []
        for k, item in _summands(t):
            if not is_multiset(item):
                pairs.append(f"({k}, {self.value(item)})")
            else:
                e = self._ms_item(item)
                others.append(e if k == 1 else f"_scale({k}, {e})")
        if not others:
            return f"_pairs(({''.join(p + ', ' for p in pairs)}))"
        if not pairs and len(others) == 1:
            return others[0]
        return f"_pairs(({''.join(p + ', ' for p in pairs)}), {', '.join(others)})"

    def _ms_item(self, t: Term) -> str:
        if isinstance(t, All):
            return self.const(MultiSet(t.cs.all()))
        if isinstance(t, Empty):
            return self.const(MultiSet())
        if isinstance(t, Sub):
            return f"_sub({self.multiset(t.left)}, {self.multiset(t.right)})"
        if isinstance(t, TupleT):
            comps = []
            for i in t.items:
                if isinstance(i, All):
                    comps.append(self.table("all", i.cs))
                elif is_multiset(i):
                    comps.append(f"{self.multiset(i)}.items()")
                else:
                    comps.append(f"(({self.value(i)}, 1),)")
            return f"_tprod({', '.join(comps)})"
        raise AssertionError(t)  # pragma: no cover

    # -- booleans ---------------------------------------------------------
    def boolean(self, t: Term) -> str:
        if isinstance(t, BoolConst):
            return repr(t.value)
        if isinstance(t, And):
            return "(" + " and ".join(self.boolean(i) for i in t.items) + ")" if t.items else "True"
        if isinstance(t, Or):
            return "(" + " or ".join(self.boolean(i) for i in t.items) + ")" if t.items else "False"
        if isinstance(t, Not):
            return f"(not {self.boolean(t.arg)})"
        if isinstance(t, Cmp):
            op = COMPARISONS[t.op]
            a, b = self.value(t.left), self.value(t.right)
            if op not in ("==", "!="):
                cs = _sort_of(t.left) or _sort_of(t.right)
                if cs is not None and cs.kind not in ("int", "index"):
                    o = self.table("ord", cs)
                    a, b = f"{o}[{a}]", f"{o}[{b}]"
            return f"({a} {op} {b})"
        if isinstance(t, (VarT, ConstT)):
            return self.value(t)
        raise AssertionError(t)  # pragma: no cover

    def function(self, body: str, vs: tuple[Var, ...], term: Term) -> Callable:
        params = ", ".join(v.name for v in vs)
        fn = _compile(f"lambda {params}: {body}", self.ns)  # compiled once, at load time
        fn.pnml_term = term
        return fn


def _compile(source: str, ns: dict) -> Any:
    """``eval`` of generated code; a term too deep for Python's parser is a :class:`ColourError`
    (the reader limits nesting first: :data:`cpn.pnml.document.MAX_STRUCTURE_DEPTH`)."""
    try:
        return eval(source, ns)
    except (SyntaxError, RecursionError, MemoryError) as e:
        raise ColourError(f"a term too deeply nested to translate ({type(e).__name__}: {e})") from None


def _sort_of(t: Term) -> ColourSet | None:
    return getattr(t, "cs", None)


def _summands(t: Term, k: int = 1) -> list[tuple[int, Term]]:
    """``[(count, term)]`` of a sum of scaled terms, nested sums and scalings flattened."""
    if isinstance(t, Add):
        out: list[tuple[int, Term]] = []
        for i in t.items:
            out.extend(_summands(i, k))
        return out
    if isinstance(t, NumberOf):
        return _summands(t.arg, k * t.count)
    return [(k, t)]


def _pattern(t: Term) -> Any:
    """The engine pattern for a variable / constant / tuple of those, else None."""
    if isinstance(t, VarT):
        return t.var
    if isinstance(t, ConstT):
        return Const(t.value)
    if isinstance(t, TupleT):
        items = [_pattern(i) for i in t.items]
        if any(i is None for i in items):
            return None
        if all(isinstance(i, Const) for i in items):
            return Const(tuple(i.value for i in items))
        return Tuple(*items)
    return None


def closed_value(t: Term) -> MultiSet:
    """The multiset denoted by a term without variables."""
    g = _Gen()
    return _compile(g.multiset(t), g.ns)


def arc_inscription(t: Term) -> Any:
    """An engine arc inscription for multiset term *t* (see the module docstring)."""
    g = _Gen()
    parts: list[Any] = []
    constant: list[tuple[int, Term]] = []
    for k, item in _summands(t):
        if k == 0:
            continue
        vs = variables(item)
        if not vs:
            constant.append((k, item))
            continue
        pat = None if is_multiset(item) else _pattern(item)
        if pat is None:
            body = g.multiset(item) if is_multiset(item) else g.value(item)
            pat = g.function(body, vs, item)
        parts.append(Copies(k, pat))
    if constant:
        m = closed_value(Add(tuple(NumberOf(k, i) for k, i in constant)))
        if m or not parts:
            parts.append(m)
    if len(parts) == 1:
        return parts[0]
    return Sum(*parts)


def guards(t: Term) -> list[Callable]:
    """One callable per top-level conjunct of a condition; always-true conjuncts dropped."""
    conj = list(t.items) if isinstance(t, And) else [t]
    out = []
    g = _Gen()
    for c in conj:
        if isinstance(c, And):
            out.extend(guards(c))
            continue
        if isinstance(c, BoolConst) and c.value:
            continue
        out.append(g.function(g.boolean(c), variables(c), c))
    return out
