"""CTL formulas: the formula objects and a recursive-descent parser for their text.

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
analysis.logic.syntax.CTLSyntaxError: column 13: expected ')' to close '(' at column 4, found end of input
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

from __future__ import annotations

import ast
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from cpn.errors import CPNError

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


# --------------------------------------------------------------------------- errors
class CTLError(CPNError, ValueError):
    """Root of the errors of CTL parsing and checking."""


class CTLSyntaxError(CTLError):
    """A formula text that does not follow the grammar; carries the 1-based ``column``."""

    def __init__(self, message: str, text: str, column: int) -> None:
        self.message = message
        self.text = text
        self.column = column
        super().__init__(f"column {column}: {message}\n  {text}\n  {' ' * (column - 1)}^")


class CTLNameError(CTLError, KeyError):
    """A place, transition or predicate name that the net (or the environment) does not have."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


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


TRUE = Const(True)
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


dead = Dead()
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
    left: Formula
    right: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)

    def text(self) -> str:
        return f"({self.left.text()} and {self.right.text()})"


@dataclass(frozen=True, repr=False)
class Or(Formula):
    left: Formula
    right: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)

    def text(self) -> str:
        return f"({self.left.text()} or {self.right.text()})"


@dataclass(frozen=True, repr=False)
class Implies(Formula):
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
        if not re.fullmatch(r"[A-Za-z][A-Za-z_0-9]*", n) or n in _KEYWORDS:
            raise CTLError(f"{kind}: {n!r} cannot name a quantified variable (a non-keyword identifier)")
    if isinstance(body, str):
        body = _Parser(body, bound=set(names)).parse()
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
    sub: ArcFormula

    def text(self) -> str:
        return f"not {self.sub.text()}"


@dataclass(frozen=True, repr=False)
class ArcAnd(ArcFormula):
    left: ArcFormula
    right: ArcFormula

    def text(self) -> str:
        return f"({self.left.text()} and {self.right.text()})"


@dataclass(frozen=True, repr=False)
class ArcOr(ArcFormula):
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


# --------------------------------------------------------------------------- parser
_TOKEN = re.compile(
    r"""(?P<ws>\s+)
      |(?P<str>"(?:[^"\\]|\\.)*"|'(?:[^'\\]|\\.)*')
      |(?P<num>\d+(?:\.\d+)?(?:[eE][+-]?\d+)?)
      |(?P<id>[A-Za-z_][A-Za-z_0-9]*)
      |(?P<op>->|=>|<=|>=|!=|==|&&|\|\||[=<>()\[\]{},:&|!~+\-])
    """,
    re.VERBOSE,
)

_UNARY = {"AG": AG, "EF": EF, "AF": AF, "EG": EG, "INV": AG, "POS": EF, "EV": AF, "ALONG": EG}
_KEYWORDS = set(_UNARY) | {"AX", "EX", "A", "E", "U", "true", "false", "and", "or", "not", "dead", "initial",
                           "marked", "enabled", "tokens", "count", "occurs", "forall", "exists", "in"}


class _NotLiteral(Exception):
    def __init__(self, name: str | None) -> None:
        self.name = name


def _hashable(v: Any) -> Any:
    if isinstance(v, list):
        return tuple(_hashable(x) for x in v)
    return v


@dataclass
class _Tok:
    kind: str  # "str" "num" "id" "op" "end"
    text: str
    pos: int  # 0-based offset

    def show(self) -> str:
        return "end of input" if self.kind == "end" else repr(self.text)


def _tokenize(text: str) -> list[_Tok]:
    out: list[_Tok] = []
    i = 0
    while i < len(text):
        m = _TOKEN.match(text, i)
        if m is None:
            raise CTLSyntaxError(f"unexpected character {text[i]!r}", text, i + 1)
        kind = m.lastgroup or ""
        if kind != "ws":
            out.append(_Tok(kind, m.group(), i))
        i = m.end()
    out.append(_Tok("end", "", len(text)))
    return out


#: the deepest formula parsed: checking recurses over the formula, so a bound keeps it from
#: exhausting the stack (a chain ``a and b and ...`` of N operands is N deep)
MAX_DEPTH = 100


def _depth(root: Any) -> int:
    """The nesting depth of a parsed formula (formulas, arc formulas and integer expressions), iteratively."""
    best, stack = 0, [(root, 1)]
    while stack:
        node, d = stack.pop()
        best = max(best, d)
        parts: list[Any] = []
        for name in ("left", "right", "arg", "sub", "via", "formula", "operand", "inner", "children_"):
            v = getattr(node, name, None)
            if v is not None and not isinstance(v, (str, int, float, tuple)):
                parts.append(v)
        children = getattr(node, "children", None)
        if callable(children):
            try:
                parts.extend(children())
            except TypeError:
                pass
        seen = set()
        for p in parts:
            if id(p) not in seen and p is not node:
                seen.add(id(p))
                stack.append((p, d + 1))
    return best


class _Parser:
    def __init__(self, text: str, bound: set[str] | None = None) -> None:
        self.text = text
        self.toks = _tokenize(text)
        self.i = 0
        self.depth = 0
        self.bound: list[set[str]] = [set(bound)] if bound else []  # quantified variables in scope

    def is_bound(self, name: str) -> bool:
        return any(name in scope for scope in self.bound)

    # helpers
    @property
    def tok(self) -> _Tok:
        return self.toks[self.i]

    def error(self, msg: str, tok: _Tok | None = None) -> CTLSyntaxError:
        t = tok or self.tok
        return CTLSyntaxError(msg, self.text, t.pos + 1)

    def at(self, *texts: str) -> bool:
        t = self.tok
        return t.kind in ("op", "id") and t.text in texts

    def advance(self) -> _Tok:
        t = self.tok
        self.i += 1
        return t

    def expect(self, text: str, context: str = "") -> _Tok:
        if not self.at(text):
            raise self.error(f"expected {text!r}{context}, found {self.tok.show()}")
        return self.advance()

    # grammar
    def parse(self) -> Formula:
        if self.tok.kind == "end":
            raise self.error("empty formula")
        f = self.implication()
        if self.tok.kind != "end":
            raise self.error(f"unexpected {self.tok.show()} after a complete formula")
        if _depth(f) > MAX_DEPTH:
            raise CTLSyntaxError(f"the formula is nested deeper than {MAX_DEPTH} operators "
                                 f"(a long chain of and/or counts as deep); split it", self.text, 1)
        return f

    def nest(self, op: _Tok) -> None:
        """One more level of nesting; the parser recurses on it, so it is bounded."""
        self.depth = getattr(self, "depth", 0) + 1
        if self.depth > MAX_DEPTH:
            raise self.error(f"the formula is nested deeper than {MAX_DEPTH} levels here", op)

    def implication(self) -> Formula:
        self.nest(self.tok)
        try:
            return self._implication()
        finally:
            self.depth -= 1

    def _implication(self) -> Formula:
        left = self.disjunction()
        if self.at("->", "=>"):
            self.advance()
            right = self.implication()  # right associative
            return Implies(left, right)
        return left

    def disjunction(self) -> Formula:
        f = self.conjunction()
        while self.at("or", "|", "||"):
            self.advance()
            f = Or(f, self.conjunction())
        return f

    def conjunction(self) -> Formula:
        f = self.unary()
        while self.at("and", "&", "&&"):
            self.advance()
            f = And(f, self.unary())
        return f

    def operand(self, op: _Tok) -> Formula:
        if self.tok.kind == "end" or self.at(")", "]", "and", "or", "->", "=>", "U", ",", "&", "|", "&&", "||"):
            raise self.error(f"expected a formula after {op.text!r}, found {self.tok.show()}")
        return self.unary()

    def unary(self) -> Formula:
        self.nest(self.tok)
        try:
            return self._unary()
        finally:
            self.depth -= 1

    def _unary(self) -> Formula:
        t = self.tok
        if self.at("forall", "exists"):
            return self.quantifier()
        if self.at("not", "!", "~"):
            self.advance()
            return Not(self.operand(t))
        if t.kind == "id" and t.text in _UNARY:
            self.advance()
            return _UNARY[t.text](self.operand(t))
        if self.at("EX", "AX"):
            self.advance()
            via = None
            if self.at("["):
                open_ = self.advance()
                via = self.arc_disjunction()
                if not self.at("]"):
                    raise self.error(f"expected ']' to close '[' at column {open_.pos + 1}, found {self.tok.show()}")
                self.advance()
            sub = self.operand(t)
            return (EX if t.text == "EX" else AX)(sub, via=via)
        if self.at("A", "E"):
            self.advance()
            open_ = self.tok
            if not self.at("["):
                raise self.error(f"expected '[' after {t.text!r} (as in {t.text}[ p U q ]), found {self.tok.show()}")
            self.advance()
            left = self.implication()
            if not self.at("U"):
                raise self.error(f"expected 'U' in {t.text}[ ... U ... ], found {self.tok.show()}")
            self.advance()
            right = self.implication()
            if not self.at("]"):
                raise self.error(f"expected ']' to close '[' at column {open_.pos + 1}, found {self.tok.show()}")
            self.advance()
            return (EU if t.text == "E" else AU)(left, right)
        return self.primary()

    def quantifier(self) -> Formula:
        q = self.advance()
        names: list[str] = []
        destructure = False
        if self.at("("):
            open_ = self.advance()
            destructure = True
            while True:
                names.append(self.variable(q))
                if self.at(","):
                    self.advance()
                    continue
                if not self.at(")"):
                    raise self.error(f"expected ',' or ')' in the pattern of {q.text} at column {open_.pos + 1}, "
                                     f"found {self.tok.show()}")
                self.advance()
                break
        else:
            names.append(self.variable(q))
        if len(set(names)) != len(names):
            raise self.error(f"{q.text} binds a variable twice: ({', '.join(names)})", q)
        if not self.at("in"):
            raise self.error(f"expected 'in' after {q.text} {', '.join(names)} (as in {q.text} r in REQ: ...), "
                             f"found {self.tok.show()}")
        self.advance()
        d = self.tok
        domain: Any
        if d.kind == "id" and d.text not in _KEYWORDS:
            self.advance()
            domain = d.text
        elif self.at("{"):
            domain = self.value_set(q)
        else:
            raise self.error(f"expected a colour set name or a set of values {{v1, v2, ...}} after 'in', "
                             f"found {d.show()}")
        if not self.at(":"):
            raise self.error(f"expected ':' after the domain of {q.text} (as in {q.text} r in REQ: ...), "
                             f"found {self.tok.show()}")
        colon = self.advance()
        if self.tok.kind == "end" or self.at(")", "]"):
            raise self.error(f"expected a formula after {q.text} ... :, found {self.tok.show()}")
        self.bound.append(set(names))
        try:
            body = self.implication()
        finally:
            self.bound.pop()
        del colon
        return Quantified(q.text, tuple(names), domain, body, destructure)

    def variable(self, q: _Tok) -> str:
        t = self.tok
        if t.kind != "id" or t.text in _KEYWORDS or t.text == "_":
            raise self.error(f"expected a variable name after {q.text}, found {t.show()}")
        self.advance()
        return t.text

    def value_set(self, q: _Tok) -> tuple:
        open_ = self.advance()
        start = self.tok
        depth = 0
        while True:
            t = self.tok
            if t.kind == "end":
                raise self.error(f"expected '}}' to close '{{' at column {open_.pos + 1}, found end of input")
            if self.at("(", "[", "{"):
                depth += 1
            elif self.at(")", "]", "}"):
                if depth == 0:
                    break
                depth -= 1
            self.advance()
        if not self.at("}"):
            raise self.error(f"expected '}}' to close '{{' at column {open_.pos + 1}, found {self.tok.show()}")
        src = self.text[start.pos:self.tok.pos]
        try:
            values = ast.literal_eval("[" + src + "]")
        except (ValueError, SyntaxError):
            raise self.error(f"the domain of {q.text} must be Python literals separated by commas, "
                             f"got {{{src.strip()}}}", start) from None
        self.advance()
        return tuple(dict.fromkeys(_hashable(v) for v in values))

    def primary(self) -> Formula:
        t = self.tok
        if self.at("("):
            self.advance()
            f = self.implication()
            if not self.at(")"):
                raise self.error(f"expected ')' to close '(' at column {t.pos + 1}, found {self.tok.show()}")
            self.advance()
            return f
        if t.kind == "id":
            if t.text == "true":
                self.advance()
                return TRUE
            if t.text == "false":
                self.advance()
                return FALSE
            if t.text == "dead":
                self.advance()
                return dead
            if t.text == "initial":
                self.advance()
                return initial
            if t.text == "marked":
                self.advance()
                return Marked(self.name_args(t)[0])
            if t.text == "enabled":
                self.advance()
                return Enabled(self.name_args(t)[0])
            if t.text == "occurs":
                return EX(TRUE, via=self.occurs())
            if t.text in ("tokens", "count") or self.is_bound(t.text):
                return self.comparison()
            if t.text in _KEYWORDS:
                raise self.error(f"{t.text!r} cannot start a formula here")
            self.advance()
            return Named(t.text)
        if t.kind == "num" or self.at("-"):
            return self.comparison()
        if t.kind == "end":
            raise self.error("expected a formula, found end of input")
        raise self.error(f"expected a formula, found {t.show()}")

    def name_args(self, fn: _Tok, more: bool = False) -> tuple[str, list]:
        self.expect("(", f" after {fn.text!r}")
        s = self.tok
        if s.kind != "str":
            raise self.error(f"expected a quoted name as the first argument of {fn.text}(), found {s.show()}")
        self.advance()
        name = ast.literal_eval(s.text)
        if not name:
            raise self.error(f"{fn.text}() needs a non-empty name", s)
        rest: list = []
        if fn.text == "count" and not self.at(","):
            raise self.error(f'count() needs a place and a value, as in count("P", 1); found {self.tok.show()}')
        if more:
            while self.at(","):
                self.advance()
                rest.append(self.tok)
                if fn.text == "count":
                    rest[-1] = self.literal(fn)
                    break
                rest[-1] = self.keyword_arg(fn)
        if not self.at(")"):
            raise self.error(f"expected ')' to close {fn.text}( at column {fn.pos + 1}, found {self.tok.show()}")
        self.advance()
        return name, rest

    def literal(self, fn: _Tok) -> Any:
        """A Python literal running up to the ')' that closes the call."""
        start = self.tok
        depth = 0
        while True:
            t = self.tok
            if t.kind == "end":
                raise self.error(f"expected ')' to close {fn.text}( at column {fn.pos + 1}, found end of input")
            if self.at("(", "[", "{"):
                depth += 1
            elif self.at(")", "]", "}"):
                if depth == 0:
                    break
                depth -= 1
            self.advance()
        src = self.text[start.pos:self.tok.pos].strip()
        if not src:
            raise self.error(f"expected a value (a Python literal) in {fn.text}()", start)
        return self.value(src, start, wild=True)

    def value(self, src: str, start: _Tok, wild: bool) -> Any:
        """A Python literal in which quantified variables (and, if *wild*, ``_``) may stand for values."""
        try:
            node = ast.parse(src, mode="eval").body
        except SyntaxError:
            node = None
        if node is not None:
            try:
                return self._value(node, wild)
            except _NotLiteral as e:
                if e.name is not None:
                    bound = sorted(set().union(*self.bound)) if self.bound else []
                    where = f"quantified variables here: {', '.join(bound)}" if bound else "no variable is quantified here"
                    raise self.error(f"{e.name!r} in {src!r} is not a Python literal nor a quantified variable ({where}"
                                     f"{'; _ matches any value in count()' if wild else ''})", start) from None
        raise self.error(f"{src!r} is not a Python literal (numbers, strings, tuples, True/False/None"
                         f"{', quantified variables' if self.bound else ''})", start)

    def _value(self, node: ast.AST, wild: bool) -> Any:
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, (ast.Tuple, ast.List)):
            items = [self._value(e, wild) for e in node.elts]
            return tuple(items) if isinstance(node, ast.Tuple) else items
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)) \
                and isinstance(node.operand, ast.Constant) and isinstance(node.operand.value, (int, float)):
            v = node.operand.value
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.Name):
            if node.id == "_" and wild:
                return WILD
            if self.is_bound(node.id):
                return Ref(node.id)
            raise _NotLiteral(node.id)
        raise _NotLiteral(None)

    def keyword_arg(self, fn: _Tok) -> tuple[str, Any]:
        k = self.tok
        if k.kind != "id":
            raise self.error(f"expected name=value in {fn.text}(), found {k.show()}")
        self.advance()
        self.expect("=", f" after {k.text!r} in {fn.text}()")
        start = self.tok
        depth = 0
        while True:
            t = self.tok
            if t.kind == "end":
                raise self.error(f"expected ')' to close {fn.text}( at column {fn.pos + 1}, found end of input")
            if self.at("(", "[", "{"):
                depth += 1
            elif self.at(")", "]", "}"):
                if depth == 0:
                    break
                depth -= 1
            elif self.at(",") and depth == 0:
                break
            self.advance()
        src = self.text[start.pos:self.tok.pos].strip()
        if not src:
            raise self.error(f"expected a value after {k.text}= in {fn.text}()", start)
        return k.text, self.value(src, start, wild=False)

    def occurs(self) -> ArcFormula:
        fn = self.advance()
        name, rest = self.name_args(fn, more=True)
        return Occurs(name, tuple(sorted(rest)))

    def int_term(self) -> IntExpr:
        t = self.tok
        if t.kind == "num":
            self.advance()
            if not t.text.isdigit():
                raise self.error(f"expected an integer, found {t.text!r}", t)
            return Lit(int(t.text))
        if self.at("-"):
            self.advance()
            n = self.tok
            if n.kind != "num" or not n.text.isdigit():
                raise self.error(f"expected an integer after '-', found {n.show()}")
            self.advance()
            return Lit(-int(n.text))
        if t.kind == "id" and self.is_bound(t.text):
            self.advance()
            return VarInt(t.text)
        if self.at("tokens"):
            self.advance()
            return Tokens(self.name_args(t)[0])
        if self.at("count"):
            self.advance()
            name, rest = self.name_args(t, more=True)
            return Count(name, rest[0])
        raise self.error(f"expected an integer expression (an integer, tokens(...), count(...)"
                         f"{', a quantified variable' if self.bound else ''}), found {t.show()}")

    def int_expr(self) -> IntExpr:
        e = self.int_term()
        while self.at("+", "-"):
            op = self.advance().text
            e = Arith(op, e, self.int_term())
        return e

    def comparison(self) -> Formula:
        left = self.int_expr()
        if not self.at("=", "==", "!=", "<", "<=", ">", ">="):
            raise self.error(f"expected a comparison (= != < <= > >=) after {left.text()}, found {self.tok.show()}")
        op = self.advance().text
        right = self.int_expr()
        return Compare(op, left, right)

    # arc formulas
    def arc_disjunction(self) -> ArcFormula:
        f = self.arc_conjunction()
        while self.at("or", "|", "||"):
            self.advance()
            f = ArcOr(f, self.arc_conjunction())
        return f

    def arc_conjunction(self) -> ArcFormula:
        f = self.arc_unary()
        while self.at("and", "&", "&&"):
            self.advance()
            f = ArcAnd(f, self.arc_unary())
        return f

    def arc_unary(self) -> ArcFormula:
        self.nest(self.tok)
        try:
            return self._arc_unary()
        finally:
            self.depth -= 1

    def _arc_unary(self) -> ArcFormula:
        t = self.tok
        if self.at("not", "!", "~"):
            self.advance()
            return ArcNot(self.arc_unary())
        if self.at("("):
            self.advance()
            f = self.arc_disjunction()
            if not self.at(")"):
                raise self.error(f"expected ')' to close '(' at column {t.pos + 1}, found {self.tok.show()}")
            self.advance()
            return f
        if self.at("true"):
            self.advance()
            return ArcTrue()
        if self.at("occurs"):
            return self.occurs()
        raise self.error(f"expected an arc formula (occurs(...), true, not, and, or), found {t.show()}")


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
    analysis.logic.syntax.CTLSyntaxError: column 17: expected an integer expression (an integer, tokens(...), count(...)), found end of input
      AG tokens("P") <
                      ^
    """
    if not isinstance(text, str):
        raise CTLError(f"parse() needs a formula text (str), got {text!r} of type {type(text).__name__}")
    return _Parser(text).parse()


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
