"""CTL formulas: immutable formula objects, their builders, and :func:`parse` for their text
(the parser itself is :mod:`analysis.logic.parser`).

Formulas are plain immutable data; :mod:`analysis.logic.ctl` evaluates them over a
state space.  Build them in Python::

    AG(~dead)                                   # AG not dead
    EF(tokens("Philosophers'Eat 1") == 2)
    AG(IMPLIES(marked("Req"), AF(marked("Ack"))))
    EU(TRUE, marked("Done"))                    # E[ true U marked("Done") ]
    EX(TRUE, via=occurs("Take"))                # EX[occurs("Take")] true

or parse the text grammar of ``docs/ctl.md``:

>>> f = parse('AG (marked("Req") -> AF marked("Ack"))')
>>> f
AG (marked("Req") -> AF marked("Ack"))
>>> parse(str(f)) == f
True
>>> parse('EF tokens("P") >= 2 and not dead')
EF (tokens("P") >= 2) and not dead
>>> parse("AG (not dead")
Traceback (most recent call last):
...
analysis.logic.errors.CTLSyntaxError: column 13: expected ')' to close '(' at column 4, found end of input
  AG (not dead
              ^

Quantifiers over finite colour sets (ASK-CTL style) write one property per
value once; each instance is checked, and a failure names the value:

>>> parse('forall (c, k) in {(1, 0), (1, 1)}: AG (count("Pending", (c, k)) >= 1 -> AF count("Done", (c, k, _)) >= 1)')
forall (c, k) in {(1, 0), (1, 1)}: AG (count("Pending", (c, k)) >= 1 -> AF (count("Done", (c, k, _)) >= 1))
>>> parse('exists r in REQ: EF count("P", r) = 2')
exists r in REQ: EF (count("P", r) = 2)

Names of places and transitions are resolved when the formula is checked
against a net (see :func:`analysis.logic.ctl.check`), so a formula can be written
once and checked on several nets.
"""

# Long by design: the formula language is one closed set of mutually referring classes (state formulas contain arc formulas and quantifiers; quantifiers substitute into formulas; builders coerce texts through the parser); split, it would be an import loop.

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .errors import CTLError, CTLNameError, CTLSyntaxError
from .parser import KEYWORDS, Parser

__all__ = [
    "CTLError",
    "CTLSyntaxError",
    "CTLNameError",
    "Formula",
    "ArcFormula",
    "IntExpr",
    "TRUE",
    "FALSE",
    "dead",
    "initial",
    "Const",
    "Dead",
    "Initial",
    "Marked",
    "Enabled",
    "Predicate",
    "Named",
    "Compare",
    "Lit",
    "Tokens",
    "Count",
    "Arith",
    "Not",
    "And",
    "Or",
    "Implies",
    "AG",
    "EF",
    "AF",
    "EG",
    "EX",
    "AX",
    "EU",
    "AU",
    "NOT",
    "AND",
    "OR",
    "IMPLIES",
    "Occurs",
    "ArcPredicate",
    "ArcTrue",
    "ArcNot",
    "ArcAnd",
    "ArcOr",
    "marked",
    "enabled",
    "tokens",
    "count",
    "pred",
    "occurs",
    "arc_pred",
    "as_formula",
    "parse",
    "Quantified",
    "Ref",
    "VarInt",
    "WILD",
    "forall",
    "exists",
    "substitute",
]



# --------------------------------------------------------------------------- formulas
def _q(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _fn_name(fn: Callable) -> str:
    return getattr(fn, "__name__", None) or type(fn).__name__


class Formula:
    """A CTL state formula.  ``&``, ``|`` and ``~`` build AND, OR and NOT."""

    __slots__ = ()

    def __and__(self, other: Any) -> "Formula":
        return And(self, as_formula(other))

    def __rand__(self, other: Any) -> "Formula":
        return And(as_formula(other), self)

    def __or__(self, other: Any) -> "Formula":
        return Or(self, as_formula(other))

    def __ror__(self, other: Any) -> "Formula":
        return Or(as_formula(other), self)

    def __invert__(self) -> "Formula":
        return Not(self)

    def children(self) -> tuple["Formula", ...]:
        return ()

    def __str__(self) -> str:
        return self.pretty()

    def __repr__(self) -> str:
        return self.pretty()

    def text(self) -> str:  # pragma: no cover - every subclass defines it
        """The formula in the text grammar (parses back to an equal formula)."""
        raise NotImplementedError

    def pretty(self) -> str:
        """:meth:`text` without the outermost parentheses."""
        t = self.text()
        if isinstance(self, (And, Or, Implies, Quantified)):
            return t[1:-1]
        return t


@dataclass(frozen=True, repr=False)
class Const(Formula):
    """``true`` or ``false``."""

    value: bool

    def text(self) -> str:
        return "true" if self.value else "false"


#: the formula that holds in every node (text ``true``)
TRUE = Const(True)
#: the formula that holds in no node (text ``false``)
FALSE = Const(False)


@dataclass(frozen=True, repr=False)
class Dead(Formula):
    """A dead marking: a node without successors."""

    def text(self) -> str:
        return "dead"


@dataclass(frozen=True, repr=False)
class Initial(Formula):
    """The initial node (node 1)."""

    def text(self) -> str:
        return "initial"


#: holds in dead markings, nodes with no enabled binding element (text ``dead``)
dead = Dead()
#: holds in the initial marking, node 1 (text ``initial``)
initial = Initial()


@dataclass(frozen=True, repr=False)
class Marked(Formula):
    """The place instance holds at least one token."""

    place: str

    def text(self) -> str:
        return f"marked({_q(self.place)})"


@dataclass(frozen=True, repr=False)
class Enabled(Formula):
    """Some binding element of the transition occurs on an arc leaving the node.

    This is "enabled" as the state space sees it: among the binding elements
    that may occur (highest priority, earliest time for timed nets).
    """

    transition: str

    def text(self) -> str:
        return f"enabled({_q(self.transition)})"


@dataclass(frozen=True, repr=False)
class Predicate(Formula):
    """A Python node predicate: ``fn(state)`` (one parameter) or ``fn(ss, node)`` (two)."""

    fn: Callable = field(compare=True)
    name: str = ""

    def text(self) -> str:
        return self.name or _fn_name(self.fn)


@dataclass(frozen=True, repr=False)
class Named(Formula):
    """An identifier in a formula text, resolved from the ``predicates`` given to ``check``."""

    name: str

    def text(self) -> str:
        return self.name


# integer expressions --------------------------------------------------------
class IntExpr:
    """An integer-valued node expression; comparisons build :class:`Compare` formulas."""

    __slots__ = ()

    def _cmp(self, op: str, other: Any) -> "Compare":
        return Compare(op, self, _as_int(other))

    def __eq__(self, other: Any) -> "Compare":  # type: ignore[override]
        return self._cmp("=", other)

    def __ne__(self, other: Any) -> "Compare":  # type: ignore[override]
        return self._cmp("!=", other)

    def __lt__(self, other: Any) -> "Compare":
        return self._cmp("<", other)

    def __le__(self, other: Any) -> "Compare":
        return self._cmp("<=", other)

    def __gt__(self, other: Any) -> "Compare":
        return self._cmp(">", other)

    def __ge__(self, other: Any) -> "Compare":
        return self._cmp(">=", other)

    def __add__(self, other: Any) -> "Arith":
        return Arith("+", self, _as_int(other))

    def __sub__(self, other: Any) -> "Arith":
        return Arith("-", self, _as_int(other))

    def __hash__(self) -> int:
        return hash((type(self).__name__, self.key()))

    def key(self) -> tuple:  # pragma: no cover
        raise NotImplementedError

    def same(self, other: Any) -> bool:
        """Structural equality (``==`` builds a formula instead)."""
        return type(self) is type(other) and self.key() == other.key()

    def __repr__(self) -> str:
        return self.text()

    def text(self) -> str:  # pragma: no cover
        raise NotImplementedError


class Lit(IntExpr):
    """An integer literal."""

    __slots__ = ("value",)

    def __init__(self, value: int) -> None:
        self.value = value

    def key(self) -> tuple:
        return (self.value,)

    def text(self) -> str:
        return str(self.value)


class Tokens(IntExpr):
    """The number of tokens on a place instance."""

    __slots__ = ("place",)

    def __init__(self, place: str) -> None:
        self.place = place

    def key(self) -> tuple:
        return (self.place,)

    def text(self) -> str:
        return f"tokens({_q(self.place)})"


class Count(IntExpr):
    """The number of tokens of one colour (value) on a place instance."""

    __slots__ = ("place", "value")

    def __init__(self, place: str, value: Any) -> None:
        self.place = place
        self.value = value

    def key(self) -> tuple:
        return (self.place, self.value)

    def text(self) -> str:
        return f"count({_q(self.place)}, {self.value!r})"


class Arith(IntExpr):
    """``left + right`` or ``left - right``."""

    __slots__ = ("op", "left", "right")

    def __init__(self, op: str, left: IntExpr, right: IntExpr) -> None:
        self.op = op
        self.left = left
        self.right = right

    def key(self) -> tuple:
        return (self.op, type(self.left).__name__, self.left.key(), type(self.right).__name__, self.right.key())

    def text(self) -> str:
        return f"{self.left.text()} {self.op} {self.right.text()}"


def _as_int(x: Any) -> IntExpr:
    if isinstance(x, IntExpr):
        return x
    if isinstance(x, int) and not isinstance(x, bool):
        return Lit(int(x))
    raise CTLError(f"expected an integer or an integer expression (tokens, count), got {x!r} of type {type(x).__name__}")


class _Wild:
    """``_`` in a ``count()`` value: matches any component (``count("P", (c, _))``)."""

    _instance: "_Wild | None" = None

    def __new__(cls) -> "_Wild":
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return "_"

    def __reduce__(self) -> Any:
        return (_Wild, ())


#: the wildcard ``_`` in a quantified pattern: matches any value in its position
WILD = _Wild()


@dataclass(frozen=True)
class Ref:
    """A quantified variable inside a value (``count("P", (c, k))``, ``occurs("T", x=c)``),
    replaced by its value in each instance of the quantifier."""

    name: str

    def __repr__(self) -> str:
        return self.name


class VarInt(IntExpr):
    """A quantified variable used as an integer (``tokens("Log") = c - 1``)."""

    __slots__ = ("name",)

    def __init__(self, name: str) -> None:
        self.name = name

    def key(self) -> tuple:
        return ("var", self.name)

    def text(self) -> str:
        return self.name


def has_placeholder(value: Any, kinds: tuple = (Ref, _Wild)) -> bool:
    """Whether *value* holds a :class:`Ref` or ``_`` (at any depth of tuples and lists)."""
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, kinds):
            return True
        if isinstance(v, (tuple, list)):
            stack.extend(v)
    return False


def matches(pattern: Any, value: Any) -> bool:
    """Whether a token *value* matches a ``count()`` *pattern* (``_`` matches anything)."""
    if pattern is WILD:
        return True
    if isinstance(pattern, (tuple, list)):
        return (isinstance(value, (tuple, list)) and len(value) == len(pattern)
                and all(matches(p, v) for p, v in zip(pattern, value)))
    return bool(pattern == value)


_OPS = ("=", "!=", "<", "<=", ">", ">=")


class Compare(Formula):
    """``left op right`` over integer expressions, ``op`` one of ``= != < <= > >=``."""

    __slots__ = ("op", "left", "right")

    def __init__(self, op: str, left: IntExpr, right: IntExpr) -> None:
        if op == "==":
            op = "="
        if op not in _OPS:
            raise CTLError(f"unknown comparison {op!r}; expected one of {_OPS}")
        self.op = op
        self.left = left
        self.right = right

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Compare) and self.op == other.op and self.left.same(other.left)
                and self.right.same(other.right))

    def __hash__(self) -> int:
        return hash(("Compare", self.op, self.left, self.right))

    def text(self) -> str:
        return f"{self.left.text()} {self.op} {self.right.text()}"


# boolean connectives --------------------------------------------------------
@dataclass(frozen=True, repr=False)
class Not(Formula):
    """``not sub``: holds where *sub* does not (``~f`` builds it)."""

    sub: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.sub,)

    def text(self) -> str:
        return f"not {_operand(self.sub)}"


def _operand(f: Formula) -> str:
    """The text of an operand of a unary operator (comparisons parenthesised for readability)."""
    t = f.text()
    return f"({t})" if isinstance(f, Compare) else t


@dataclass(frozen=True, repr=False)
class And(Formula):
    """``left and right`` (``f & g``, :func:`AND` build it)."""

    left: Formula
    right: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)

    def text(self) -> str:
        return f"({self.left.text()} and {self.right.text()})"


@dataclass(frozen=True, repr=False)
class Or(Formula):
    """``left or right`` (``f | g``, :func:`OR` build it)."""

    left: Formula
    right: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)

    def text(self) -> str:
        return f"({self.left.text()} or {self.right.text()})"


@dataclass(frozen=True, repr=False)
class Implies(Formula):
    """``left -> right``: holds where *left* fails or *right* holds (:func:`IMPLIES`)."""

    left: Formula
    right: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)

    def text(self) -> str:
        return f"({self.left.text()} -> {self.right.text()})"


# temporal operators -----------------------------------------------------------
class _Unary(Formula):
    __slots__ = ("sub",)
    op = ""

    def __init__(self, sub: Any) -> None:
        self.sub = as_formula(sub)

    def children(self) -> tuple[Formula, ...]:
        return (self.sub,)

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and other.sub == self.sub  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((self.op, self.sub))

    def text(self) -> str:
        return f"{self.op} {_operand(self.sub)}"


class AG(_Unary):
    """On all paths, always (ASK-CTL ``INV``)."""

    __slots__ = ()
    op = "AG"


class EF(_Unary):
    """On some path, eventually (ASK-CTL ``POS``)."""

    __slots__ = ()
    op = "EF"


class AF(_Unary):
    """On all maximal paths, eventually (ASK-CTL ``EV``)."""

    __slots__ = ()
    op = "AF"


class EG(_Unary):
    """On some maximal path, always (ASK-CTL ``ALONG``)."""

    __slots__ = ()
    op = "EG"


class _Next(Formula):
    __slots__ = ("sub", "via")
    op = ""

    def __init__(self, sub: Any = None, via: Any = None) -> None:
        self.sub = TRUE if sub is None else as_formula(sub)
        self.via = None if via is None else as_arc_formula(via)

    def children(self) -> tuple[Formula, ...]:
        return (self.sub,)

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and other.sub == self.sub and other.via == self.via  # type: ignore

    def __hash__(self) -> int:
        return hash((self.op, self.sub, self.via))

    def text(self) -> str:
        if self.op == "EX" and isinstance(self.via, Occurs) and self.sub == TRUE:
            return self.via.text()  # the atom occurs(...) means EX[occurs(...)] true
        via = f"[{self.via.text()}]" if self.via is not None else ""
        return f"{self.op}{via} {_operand(self.sub)}"


class EX(_Next):
    """Some arc (satisfying ``via`` if given) leads to a node satisfying the formula.

    False in a dead marking (ASK-CTL ``EXIST_NEXT`` / ``EXIST_MODAL``).
    """

    __slots__ = ()
    op = "EX"


class AX(_Next):
    """Every arc (satisfying ``via`` if given) leads to a node satisfying the formula.

    True in a dead marking (ASK-CTL ``FORALL_NEXT`` = ``NOT(EXIST_NEXT(NOT A))``).
    """

    __slots__ = ()
    op = "AX"


class _Until(Formula):
    __slots__ = ("left", "right")
    op = ""

    def __init__(self, left: Any, right: Any) -> None:
        self.left = as_formula(left)
        self.right = as_formula(right)

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and other.left == self.left and other.right == self.right  # type: ignore

    def __hash__(self) -> int:
        return hash((self.op, self.left, self.right))

    def text(self) -> str:
        return f"{self.op[0]}[ {self.left.pretty()} U {self.right.pretty()} ]"


class EU(_Until):
    """``E[left U right]``: some path reaches ``right`` through ``left`` nodes (ASK-CTL ``EXIST_UNTIL``)."""

    __slots__ = ()
    op = "EU"


class AU(_Until):
    """``A[left U right]``: every maximal path reaches ``right`` through ``left`` nodes (``FORALL_UNTIL``)."""

    __slots__ = ()
    op = "AU"


def NOT(f: Any) -> Formula:
    """Negation (also ``~f``)."""
    return Not(as_formula(f))


def AND(*fs: Any) -> Formula:
    """Conjunction of one or more formulas (also ``f & g``)."""
    if not fs:
        return TRUE
    out = as_formula(fs[0])
    for f in fs[1:]:
        out = And(out, as_formula(f))
    return out


def OR(*fs: Any) -> Formula:
    """Disjunction of one or more formulas (also ``f | g``)."""
    if not fs:
        return FALSE
    out = as_formula(fs[0])
    for f in fs[1:]:
        out = Or(out, as_formula(f))
    return out


def IMPLIES(a: Any, b: Any) -> Formula:
    """``a -> b``."""
    return Implies(as_formula(a), as_formula(b))


# quantifiers -------------------------------------------------------------------
@dataclass(frozen=True, repr=False)
class Quantified(Formula):
    """``forall x in D: f`` / ``exists x in D: f`` over a finite domain *D*.

    ``names`` are the bound variables: one (``forall r in D``) or a tuple
    pattern that destructures each value (``forall (c, k) in D``).  ``domain``
    is the name of a finite colour set (resolved against the ``domains`` given
    to :func:`analysis.logic.ctl.check`, then the net's colour sets) or a tuple of
    values.  The formula is the conjunction (``forall``) or disjunction
    (``exists``) of ``body`` with the variables replaced by each value; a
    failing ``forall`` (a holding ``exists``) is explained by the first value
    whose instance decides, and the result names it.
    """

    kind: str  # "forall" | "exists"
    names: tuple[str, ...]
    domain: Any  # str (a colour set name) or tuple of values
    body: Formula
    destructure: bool = False

    def children(self) -> tuple[Formula, ...]:
        return (self.body,)

    def binder(self) -> str:
        return "(" + ", ".join(self.names) + ")" if self.destructure else self.names[0]

    def domain_text(self) -> str:
        if isinstance(self.domain, str):
            return self.domain
        return "{" + ", ".join(repr(v) for v in self.domain) + "}"

    def text(self) -> str:
        return f"({self.kind} {self.binder()} in {self.domain_text()}: {self.body.pretty()})"

    def summary(self, values: int = 3) -> str:
        """The formula with a long set of values cut to its first few (for one-line listings)."""
        dom = self.domain
        if isinstance(dom, str) or len(dom) <= values:
            return self.pretty()
        shown = ", ".join(repr(v) for v in dom[:values])
        return f"{self.kind} {self.binder()} in {{{shown}, ... ({len(dom)} values)}}: {self.body.pretty()}"

    def bind(self, value: Any) -> dict[str, Any]:
        """The variables' values for one domain value (destructured for a tuple pattern)."""
        if not self.destructure:
            return {self.names[0]: value}
        if not isinstance(value, (tuple, list)) or len(value) != len(self.names):
            raise CTLError(
                f"{self.kind} {self.binder()} in {self.domain_text() if isinstance(self.domain, str) else 'the set'}: "
                f"the value {value!r} does not match the pattern {self.binder()} (expected a tuple of "
                f"{len(self.names)} components)"
            )
        return dict(zip(self.names, value))


def _binder_names(binder: Any) -> tuple[tuple[str, ...], bool]:
    if isinstance(binder, str):
        text = binder.strip()
        if text.startswith("(") and text.endswith(")"):
            names = tuple(n.strip() for n in text[1:-1].split(",") if n.strip())
            return names, True
        return (text,), False
    names = tuple(binder)
    return names, True


def _quantifier(kind: str, binder: Any, domain: Any, body: Any) -> Formula:
    names, destructure = _binder_names(binder)
    for n in names:
        if not re.fullmatch(r"[A-Za-z][A-Za-z_0-9]*", n) or n in KEYWORDS:
            raise CTLError(f"{kind}: {n!r} cannot name a quantified variable (a non-keyword identifier)")
    if isinstance(body, str):
        body = Parser(body, _language(), bound=set(names)).parse()
    body = as_formula(body)
    if not isinstance(domain, str):
        all_ = getattr(domain, "all", None)
        if callable(all_) and hasattr(domain, "is_finite"):  # a colour set object
            finite = domain.is_finite() if callable(domain.is_finite) else domain.is_finite
            if not finite:
                raise CTLError(f"{kind} {names}: colour set {getattr(domain, 'name', domain)!r} is not finite; "
                               f"quantify over a finite colour set or a set of values")
            domain = tuple(domain.all())
        else:
            domain = tuple(dict.fromkeys(domain))
    return Quantified(kind, names, domain, body, destructure)


def forall(binder: Any, domain: Any, body: Any) -> Formula:
    """``forall binder in domain: body``.

    *binder* is a variable name or a tuple pattern (``"(c, k)"`` or
    ``("c", "k")``); *domain* a colour set (finite), its name, or an iterable
    of values; *body* a formula text in which the variables may appear in
    ``count()`` values, ``occurs()`` bindings and integer expressions, or a
    formula built with :class:`Ref` / :class:`VarInt`.

    >>> forall("(c, k)", [(1, 0), (2, 0)], 'AG count("P", (c, k)) <= 1')
    forall (c, k) in {(1, 0), (2, 0)}: AG (count("P", (c, k)) <= 1)
    """
    return _quantifier("forall", binder, domain, body)


def exists(binder: Any, domain: Any, body: Any) -> Formula:
    """``exists binder in domain: body`` (see :func:`forall`)."""
    return _quantifier("exists", binder, domain, body)


def _sub_value(v: Any, env: dict[str, Any]) -> Any:
    if isinstance(v, Ref):
        return env.get(v.name, v)
    if isinstance(v, tuple) and type(v) is tuple:
        return tuple(_sub_value(x, env) for x in v)
    if isinstance(v, list):
        return [_sub_value(x, env) for x in v]
    return v


def _sub_int(e: IntExpr, env: dict[str, Any]) -> IntExpr:
    if isinstance(e, VarInt):
        if e.name not in env:
            return e
        v = env[e.name]
        if not isinstance(v, int) or isinstance(v, bool):
            raise CTLError(f"quantified variable {e.name} = {v!r} is used as an integer, but its value is "
                           f"of type {type(v).__name__}")
        return Lit(int(v))
    if isinstance(e, Count):
        return Count(e.place, _sub_value(e.value, env))
    if isinstance(e, Arith):
        left, right = _sub_int(e.left, env), _sub_int(e.right, env)
        if isinstance(left, Lit) and isinstance(right, Lit):  # c - 1 with c = 3: 2
            return Lit(left.value + right.value if e.op == "+" else left.value - right.value)
        return Arith(e.op, left, right)
    return e


def _sub_arc(a: Any, env: dict[str, Any]) -> Any:
    if isinstance(a, Occurs):
        return Occurs(a.transition, tuple((k, _sub_value(v, env)) for k, v in a.binding))
    if isinstance(a, ArcNot):
        return ArcNot(_sub_arc(a.sub, env))
    if isinstance(a, (ArcAnd, ArcOr)):
        return type(a)(_sub_arc(a.left, env), _sub_arc(a.right, env))
    return a


def substitute(f: Formula, env: dict[str, Any]) -> Formula:
    """*f* with the quantified variables of *env* replaced by their values."""
    if not env:
        return f
    if isinstance(f, Compare):
        return Compare(f.op, _sub_int(f.left, env), _sub_int(f.right, env))
    if isinstance(f, Not):
        return Not(substitute(f.sub, env))
    if isinstance(f, (And, Or, Implies)):
        return type(f)(substitute(f.left, env), substitute(f.right, env))
    if isinstance(f, _Unary):
        return type(f)(substitute(f.sub, env))
    if isinstance(f, _Next):
        return type(f)(substitute(f.sub, env), via=None if f.via is None else _sub_arc(f.via, env))
    if isinstance(f, _Until):
        return type(f)(substitute(f.left, env), substitute(f.right, env))
    if isinstance(f, Quantified):
        inner = {k: v for k, v in env.items() if k not in f.names}
        return Quantified(f.kind, f.names, f.domain, substitute(f.body, inner), f.destructure)
    return f


# arc formulas -------------------------------------------------------------------
class ArcFormula:
    """A predicate of an arc (binding element) of the state space.

    Used by ``EX(f, via=...)`` / ``AX(f, via=...)``; as a state formula an arc
    formula ``a`` means ``EX[a] true``: an arc satisfying ``a`` leaves the node.
    """

    __slots__ = ()

    def __and__(self, other: Any) -> "ArcFormula":
        return ArcAnd(self, as_arc_formula(other))

    def __or__(self, other: Any) -> "ArcFormula":
        return ArcOr(self, as_arc_formula(other))

    def __invert__(self) -> "ArcFormula":
        return ArcNot(self)

    def __repr__(self) -> str:
        return self.text()

    def __str__(self) -> str:
        return self.text()

    def text(self) -> str:  # pragma: no cover
        raise NotImplementedError


@dataclass(frozen=True, repr=False)
class ArcTrue(ArcFormula):
    """The arc formula that every arc satisfies (``EX[true]``)."""

    def text(self) -> str:
        return "true"


@dataclass(frozen=True, repr=False)
class Occurs(ArcFormula):
    """An arc of the transition, optionally with some variables bound to given values."""

    transition: str
    binding: tuple[tuple[str, Any], ...] = ()

    def text(self) -> str:
        extra = "".join(f", {k}={v!r}" for k, v in self.binding)
        return f"occurs({_q(self.transition)}{extra})"


@dataclass(frozen=True, repr=False)
class ArcPredicate(ArcFormula):
    """A Python arc predicate: ``fn(binding_element)`` (one parameter) or ``fn(ss, arc)`` (two)."""

    fn: Callable
    name: str = ""

    def text(self) -> str:
        return self.name or _fn_name(self.fn)


@dataclass(frozen=True, repr=False)
class ArcNot(ArcFormula):
    """An arc that does not satisfy *sub*."""

    sub: ArcFormula

    def text(self) -> str:
        return f"not {self.sub.text()}"


@dataclass(frozen=True, repr=False)
class ArcAnd(ArcFormula):
    """An arc that satisfies both *left* and *right*."""

    left: ArcFormula
    right: ArcFormula

    def text(self) -> str:
        return f"({self.left.text()} and {self.right.text()})"


@dataclass(frozen=True, repr=False)
class ArcOr(ArcFormula):
    """An arc that satisfies *left* or *right*."""

    left: ArcFormula
    right: ArcFormula

    def text(self) -> str:
        return f"({self.left.text()} or {self.right.text()})"


# constructors -------------------------------------------------------------------
def marked(place: str) -> Formula:
    """The place instance is not empty."""
    return Marked(_name(place, "place"))


def enabled(transition: str) -> Formula:
    """The transition instance may occur (an arc of it leaves the node)."""
    return Enabled(_name(transition, "transition"))


def tokens(place: str) -> IntExpr:
    """The number of tokens on a place instance: ``tokens("Top'P 1") <= 3``."""
    return Tokens(_name(place, "place"))


def count(place: str, value: Any) -> IntExpr:
    """The number of tokens of colour *value* on a place instance."""
    return Count(_name(place, "place"), value)


def pred(fn: Callable, name: str | None = None) -> Formula:
    """A node predicate from a callable of ``(state)`` or ``(ss, node)``."""
    if not callable(fn):
        raise CTLError(f"pred() needs a callable, got {fn!r} of type {type(fn).__name__}")
    return Predicate(fn, name or _fn_name(fn))


def occurs(transition: str, **binding: Any) -> ArcFormula:
    """An arc whose binding element is of *transition* (and binds the given variables so)."""
    return Occurs(_name(transition, "transition"), tuple(sorted(binding.items())))


def arc_pred(fn: Callable, name: str | None = None) -> ArcFormula:
    """An arc predicate from a callable of ``(binding_element)`` or ``(ss, arc)``."""
    if not callable(fn):
        raise CTLError(f"arc_pred() needs a callable, got {fn!r} of type {type(fn).__name__}")
    return ArcPredicate(fn, name or _fn_name(fn))


def _name(x: Any, what: str) -> str:
    if not isinstance(x, str) or not x:
        raise CTLError(f"a {what} name must be a non-empty string, got {x!r} of type {type(x).__name__}")
    return x


def as_formula(x: Any) -> Formula:
    """Coerce *x* into a state formula: formulas as they are, ``True``/``False``,
    arc formulas (meaning ``EX[x] true``), callables (node predicates) and
    strings (parsed)."""
    if isinstance(x, Formula):
        return x
    if isinstance(x, bool):
        return TRUE if x else FALSE
    if isinstance(x, ArcFormula):
        return EX(TRUE, via=x)
    if isinstance(x, str):
        return parse(x)
    if callable(x):
        return pred(x)
    raise CTLError(f"expected a CTL formula, a callable predicate or a formula text, got {x!r} of type {type(x).__name__}")


def as_arc_formula(x: Any) -> ArcFormula:
    if isinstance(x, ArcFormula):
        return x
    if x is True:
        return ArcTrue()
    if isinstance(x, str):
        return occurs(x)
    if callable(x) and not isinstance(x, Formula):
        return arc_pred(x)
    raise CTLError(f"expected an arc formula (occurs(...), arc_pred(...)), got {x!r} of type {type(x).__name__}")



def parse(text: str) -> Formula:
    """Parse a CTL formula text (grammar: ``docs/ctl.md``).

    Raises :class:`CTLSyntaxError` with the 1-based column of the problem.

    >>> parse('E[ marked("A") U marked("B") ]')
    E[ marked("A") U marked("B") ]
    >>> parse('EX[occurs("Take", p=1)] marked("Eat")')
    EX[occurs("Take", p=1)] marked("Eat")
    >>> parse('EX[occurs("Take", p=1)] true')   # the atom occurs(...) is just that
    occurs("Take", p=1)
    >>> parse('AG tokens("P") <')
    Traceback (most recent call last):
    ...
    analysis.logic.errors.CTLSyntaxError: column 17: expected an integer expression (an integer, tokens(...), count(...)), found end of input
      AG tokens("P") <
                      ^
    """
    if not isinstance(text, str):
        raise CTLError(f"parse() needs a formula text (str), got {text!r} of type {type(text).__name__}")
    return Parser(text, _language()).parse()


def free_names(f: Formula) -> set[str]:
    """The :class:`Named` predicate names used in *f*."""
    out: set[str] = set()
    stack = [f]
    while stack:
        g = stack.pop()
        if isinstance(g, Named):
            out.add(g.name)
        stack.extend(g.children())
    return out


def _language() -> Any:
    """This module: the formula classes the parser builds."""
    return sys.modules[__name__]
