"""Arc inscriptions, guards, code segments and delays, written in Python.

An **arc inscription** is one of

* a pattern: a variable (:func:`var`), a constant, a tuple of patterns,
  ``k * pattern`` (``k`` copies) or a sum ``pattern + pattern``;
* an expression: a Python callable.  **A callable declares the variables it
  uses by its parameter names**; parameters with a default value are not
  variables (use them for constants: ``lambda p, n=N: ...``).  It returns a
  :class:`~cpn.multiset.MultiSet` or a single value, which means one token of
  that value.

On an input arc a pattern binds its variables by matching tokens; an
expression is evaluated once its variables are bound, and its tokens are then
required.  A **guard** is a callable (or a list of callables, a conjunction)
returning a truth value.  A **code segment** (CPN Tools' *action*) is a
callable of input variables whose result binds the declared output variables:
a dict, a tuple in the order of ``outputs``, or the single value when there
is one output.  A **delay** is a number or a callable.

The parameter name ``now`` is reserved: a callable of an output arc, a code
segment or a delay that names it receives the model time of the occurrence
(CPN ML's ``time()``).  Guards and input arcs cannot use it: the time of an
occurrence is known only when it occurs.

>>> from cpn.colours import index
>>> PH = index("PH", 1, 5)
>>> p = var("p", PH)
>>> term_list(2 * p + (p, 1))
[(2, Var('p', PH)), (1, Tuple(Var('p', PH), Const(1)))]
>>> parameters(lambda p, n=5: p + n)
('p',)
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

from .colours import ColourSet
from .errors import InscriptionError
from .multiset import MultiSet

__all__ = [
    "Var",
    "Const",
    "Tuple",
    "Copies",
    "Sum",
    "var",
    "term_list",
    "parameters",
    "Pattern",
    "P_HIGH",
    "P_NORMAL",
    "P_LOW",
]

#: The reserved parameter name through which inscriptions read the model time.
NOW = "now"

#: CPN Tools' ``P_HIGH`` priority; a smaller number is a higher priority.
P_HIGH = 100
#: CPN Tools' ``P_NORMAL`` priority, every transition's default.
P_NORMAL = 1000
#: CPN Tools' ``P_LOW`` priority.
P_LOW = 10000


class Pattern:
    """Base class of arc patterns.  Patterns add (``+``) and scale (``k *``)."""

    __slots__ = ()

    def variables(self) -> tuple[str, ...]:
        raise NotImplementedError  # pragma: no cover

    def __add__(self, other: Any) -> "Sum":
        return Sum(self, other)

    def __radd__(self, other: Any) -> "Sum":
        return Sum(other, self)

    def __rmul__(self, k: Any) -> "Copies":
        return Copies(k, self)

    __mul__ = __rmul__


class Var(Pattern):
    """A variable of a colour set; as a pattern it binds to a token."""

    __slots__ = ("name", "colour_set")

    def __init__(self, name: str, colour_set: ColourSet | None) -> None:
        if not isinstance(name, str) or not name.isidentifier() or name.startswith("_"):
            raise InscriptionError(
                f"variable name {name!r} must be a Python identifier not starting with '_'"
            )
        if name == "now":
            raise InscriptionError(
                "variable name 'now' is reserved: inscriptions name it to read the model time"
            )
        if colour_set is not None and not isinstance(colour_set, ColourSet):
            raise InscriptionError(
                f"variable {name!r}: expected a colour set, got {colour_set!r}"
            )
        self.name = name
        self.colour_set = colour_set

    def variables(self) -> tuple[str, ...]:
        return (self.name,)

    def __repr__(self) -> str:
        cs = self.colour_set.name if self.colour_set is not None else "?"
        return f"Var({self.name!r}, {cs})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Var) and other.name == self.name and other.colour_set is self.colour_set

    def __hash__(self) -> int:
        return hash(("Var", self.name))


def var(name: str, colour_set: ColourSet | None = None) -> Var:
    """Declare a variable: ``p = var("p", PH)``."""
    return Var(name, colour_set)


class Const(Pattern):
    """A constant token in a pattern."""

    __slots__ = ("value",)

    def __init__(self, value: Any) -> None:
        self.value = value

    def variables(self) -> tuple[str, ...]:
        return ()

    def __repr__(self) -> str:
        return f"Const({self.value!r})"


class Tuple(Pattern):
    """A tuple of patterns, matching tuples (and records, by position)."""

    __slots__ = ("items",)

    def __init__(self, *items: Any) -> None:
        self.items = tuple(as_pattern(i) for i in items)

    def variables(self) -> tuple[str, ...]:
        out: list[str] = []
        for i in self.items:
            for v in i.variables():
                if v not in out:
                    out.append(v)
        return tuple(out)

    def __repr__(self) -> str:
        return "Tuple(" + ", ".join(repr(i) for i in self.items) + ")"



def _multiset_variables(p: Pattern) -> tuple[str, ...]:
    """The variables of a multiset pattern (copies or a sum), in order of first use."""
    out: list[str] = []
    for _, t in term_list(p):
        for v in _term_vars(t):
            if v not in out:
                out.append(v)
    return tuple(out)

class Copies(Pattern):
    """``k`` copies of a pattern (CPN ML ``k`pattern``)."""

    __slots__ = ("count", "pattern")

    def __init__(self, count: Any, pattern: Any) -> None:
        if not isinstance(count, int) or isinstance(count, bool) or count < 0:
            raise InscriptionError(f"a pattern can be copied a non-negative int number of times, got {count!r}")
        self.count = count
        self.pattern = pattern

    def variables(self) -> tuple[str, ...]:
        return _multiset_variables(self)

    def __repr__(self) -> str:
        return f"Copies({self.count}, {self.pattern!r})"


class Sum(Pattern):
    """A sum of patterns (CPN ML ``++``)."""

    __slots__ = ("terms",)

    def __init__(self, *terms: Any) -> None:
        self.terms = terms

    def variables(self) -> tuple[str, ...]:
        return _multiset_variables(self)

    def __repr__(self) -> str:
        return "Sum(" + ", ".join(repr(t) for t in self.terms) + ")"


def as_pattern(x: Any) -> Pattern:
    """Turn an item of a tuple pattern into a pattern (constants become :class:`Const`)."""
    if isinstance(x, (Var, Const, Tuple)):
        return x
    if isinstance(x, (Copies, Sum)):
        raise InscriptionError(f"{x!r} cannot stand inside a tuple pattern")
    if callable(x):
        raise InscriptionError(
            f"a callable ({_callable_name(x)}) cannot stand inside a tuple pattern; "
            "make the whole arc inscription a callable instead"
        )
    if type(x) is tuple:
        if any(isinstance(i, Pattern) for i in _flatten(x)):
            return Tuple(*x)
    return Const(x)


def _flatten(x: Any) -> list:
    if type(x) is tuple:
        out = []
        for i in x:
            out.extend(_flatten(i))
        return out
    return [x]


def term_list(inscription: Any) -> list[tuple[int, Any]]:
    """Normalise an arc inscription into ``[(count, term), ...]``.

    A term is a :class:`Var`, :class:`Const`, :class:`Tuple` or a callable.
    A :class:`~cpn.multiset.MultiSet` constant becomes one constant term per
    distinct value.
    """
    if isinstance(inscription, Sum):
        out: list[tuple[int, Any]] = []
        for t in inscription.terms:
            out.extend(term_list(t))
        return out
    if isinstance(inscription, Copies):
        return [(inscription.count * k, t) for k, t in term_list(inscription.pattern)]
    if isinstance(inscription, MultiSet):
        if hasattr(inscription, "timed_items"):
            raise InscriptionError("a timed multiset cannot be an arc inscription; use delay=")
        return [(n, Const(v)) for v, n in inscription.items()]
    if isinstance(inscription, (Var, Const, Tuple)):
        return [(1, inscription)]
    if callable(inscription):
        return [(1, inscription)]
    return [(1, as_pattern(inscription))]


def _term_vars(term: Any) -> tuple[str, ...]:
    if isinstance(term, Pattern):
        return term.variables()
    return parameters(term)


def parameters(fn: Callable) -> tuple[str, ...]:
    """The variables a callable uses: its parameters without default values."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError) as e:
        raise InscriptionError(f"cannot read the parameters of {_callable_name(fn)}: {e}") from None
    out = []
    for p in sig.parameters.values():
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            raise InscriptionError(
                f"{_callable_name(fn)}: *args/**kwargs cannot name variables; list them as parameters"
            )
        if p.default is p.empty:
            out.append(p.name)
    return tuple(out)


def _callable_name(fn: Any) -> str:
    name = getattr(fn, "__qualname__", None) or repr(fn)
    return f"callable {name}"
