"""PMAC arithmetic expressions: parse once, evaluate against the variables.

Commands arrive upper-cased with blanks removed (the card ignores blanks), so
``P1 = P2 * 2 + 1`` is seen as ``P1=P2*2+1``.  The grammar is the card's
usual one: ``+ - * /``, unary minus, parentheses, constants (decimal or
``$`` hex), variables ``In Pn Qn Mn`` and the functions ``SIN COS TAN ASIN
ACOS ATAN SQRT ABS INT EXP LN`` (angles in degrees, as with I15=0).  An
expression ends at the first character that cannot continue it, which is how
``P1=5P2=6`` splits into two assignments.

>>> tree, end = parse_expression("2*(P1+1)#1J+", 0)
>>> end
8
>>> evaluate(tree, lambda kind, n: 4.0)
10.0
>>> evaluate(parse_expression("SQRT(16)+COS(0)", 0)[0], lambda k, n: 0.0)
5.0
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

from robot.pmac.errors import PmacCommandError

__all__ = ["Expr", "parse_expression", "parse_value", "parse_number", "parse_index", "evaluate", "finite",
           "MAX_DEPTH", "MAX_TREE_DEPTH", "MAX_DIGITS"]

#: the deepest nesting of parentheses, unary signs and functions in one expression
MAX_DEPTH = 64

#: the deepest parsed expression (a chain ``1+1+...`` is a deep tree): evaluation recurses over it
MAX_TREE_DEPTH = 256

#: the most characters in one numeric constant (a double holds about 17 significant digits)
MAX_DIGITS = 40

#: A parsed expression: nested tuples ``('num', v)``, ``('var', kind, n)``,
#: ``('neg', e)``, ``('bin', op, left, right)`` or ``('fn', name, arg)``.
Expr = tuple

_NUMBER = re.compile(r"\d+\.?\d*|\.\d+|\$[0-9A-F]+")
_SIGNED = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)")
_VAR = re.compile(r"([IPQM])(\d+)")
_FUNCS: dict[str, Callable[[float], float]] = {
    "ASIN": lambda x: math.degrees(math.asin(x)),
    "ACOS": lambda x: math.degrees(math.acos(x)),
    "ATAN": lambda x: math.degrees(math.atan(x)),
    "SQRT": math.sqrt,
    "SIN": lambda x: math.sin(math.radians(x)),
    "COS": lambda x: math.cos(math.radians(x)),
    "TAN": lambda x: math.tan(math.radians(x)),
    "ABS": abs,
    "INT": lambda x: float(math.floor(x)),
    "EXP": math.exp,
    "LN": math.log,
}

Lookup = Callable[[str, int], float]


def _fail(text: str, pos: int, what: str) -> PmacCommandError:
    return PmacCommandError(3, text, f"{what} at column {pos + 1}")


def finite(value: float, text: str, what: str = "value") -> float:
    """*value* if it is a finite number, else ERR003 naming *text* (the card's numbers are finite)."""
    if not math.isfinite(value):
        raise PmacCommandError(3, text, f"{what} {value!r} is out of range (not a finite number)")
    return value


def _constant(s: str, text: str, pos: int) -> float:
    """The value of a numeric constant *s* found in *text* at *pos*."""
    if len(s) > MAX_DIGITS:
        raise _fail(text, pos, f"a constant of {len(s)} characters (at most {MAX_DIGITS})")
    if s.startswith("$"):
        return float(int(s[1:], 16))  # at most 39 hex digits: < 2**156, a finite double
    return finite(float(s), text, f"constant {s[:20]}")


def parse_index(digits: str, text: str, what: str = "number") -> int:
    """A motor, coordinate-system, program or variable number written with *digits*
    (at most 9 of them: every such number on the card is far smaller).

    >>> parse_index("12", "#12")
    12
    >>> parse_index("9" * 5000, "P9...9")
    Traceback (most recent call last):
    ...
    robot.pmac.errors.PmacCommandError: ERR003 data error or unrecognized command: 'P9...9' (number has 5000 digits, at most 9)
    """
    if len(digits) > 9:
        raise PmacCommandError(3, text if len(text) <= 40 else text[:37] + "...", f"{what} has {len(digits)} digits, at most 9")
    return int(digits)


def parse_number(text: str, pos: int) -> tuple[float, int] | None:
    """Read an optionally signed decimal constant at ``pos``.

    >>> parse_number("J=-12.5#2", 2)
    (-12.5, 7)
    >>> parse_number("J=X", 2) is None
    True
    """
    m = _SIGNED.match(text, pos)
    if m is None:
        return None
    return _constant(m.group(), text, pos), m.end()


def parse_value(text: str, pos: int) -> tuple[Expr, int]:
    """Read the value of a program word: a signed constant or ``(expr)``.

    >>> parse_value("X(P1*2)Y3", 1)
    (('bin', '*', ('var', 'P', 1), ('num', 2.0)), 7)
    """
    if pos < len(text) and text[pos] == "(":
        tree, pos = parse_expression(text, pos + 1)
        if pos >= len(text) or text[pos] != ")":
            raise _fail(text, pos, "missing ')'")
        return tree, pos + 1
    num = parse_number(text, pos)
    if num is None:
        raise _fail(text, pos, "expected a number or (expression)")
    return ("num", num[0]), num[1]


def parse_expression(text: str, pos: int, depth: int = 0) -> tuple[Expr, int]:
    """Parse an expression starting at ``pos``; return it and the end index.

    Nesting deeper than :data:`MAX_DEPTH`, a tree deeper than
    :data:`MAX_TREE_DEPTH` (a long chain ``1+1+...`` is a deep tree) and a
    constant that is not a finite number are ERR003.
    """
    if depth > MAX_DEPTH:
        raise _fail(text, pos, f"expression nested deeper than {MAX_DEPTH}")
    start = pos
    left, pos = _term(text, pos, depth)
    while pos < len(text) and text[pos] in "+-":
        op = text[pos]
        right, pos = _term(text, pos + 1, depth)
        left = ("bin", op, left, right)
    if depth == 0 and _tree_depth(left) > MAX_TREE_DEPTH:
        raise _fail(text, start, f"expression too long or nested (deeper than {MAX_TREE_DEPTH} operations)")
    return left, pos


def _tree_depth(tree: Expr) -> int:
    """The depth of a parsed expression (iteratively)."""
    best, stack = 0, [(tree, 1)]
    while stack:
        t, d = stack.pop()
        best = max(best, d)
        if t[0] == "neg":
            stack.append((t[1], d + 1))
        elif t[0] == "fn":
            stack.append((t[2], d + 1))
        elif t[0] == "bin":
            stack.append((t[2], d + 1))
            stack.append((t[3], d + 1))
    return best


def _term(text: str, pos: int, depth: int) -> tuple[Expr, int]:
    left, pos = _factor(text, pos, depth)
    while pos < len(text) and text[pos] in "*/":
        op = text[pos]
        right, pos = _factor(text, pos + 1, depth)
        left = ("bin", op, left, right)
    return left, pos


def _factor(text: str, pos: int, depth: int) -> tuple[Expr, int]:
    if pos >= len(text):
        raise _fail(text, pos, "expression ends early")
    if depth > MAX_DEPTH:
        raise _fail(text, pos, f"expression nested deeper than {MAX_DEPTH}")
    c = text[pos]
    if c in "+-":
        inner, pos = _factor(text, pos + 1, depth + 1)
        return (("neg", inner) if c == "-" else inner), pos
    if c == "(":
        inner, pos = parse_expression(text, pos + 1, depth + 1)
        if pos >= len(text) or text[pos] != ")":
            raise _fail(text, pos, "missing ')'")
        return inner, pos + 1
    for name in _FUNCS:
        if text.startswith(name + "(", pos):
            inner, end = parse_expression(text, pos + len(name) + 1, depth + 1)
            if end >= len(text) or text[end] != ")":
                raise _fail(text, end, "missing ')'")
            return ("fn", name, inner), end + 1
    m = _VAR.match(text, pos)
    if m:
        return ("var", m.group(1), parse_index(m.group(2), text, "variable number")), m.end()
    m = _NUMBER.match(text, pos)
    if m:
        return ("num", _constant(m.group(), text, pos)), m.end()
    raise _fail(text, pos, f"unexpected {c!r}")


def evaluate(tree: Expr, lookup: Lookup) -> float:
    """Evaluate a parsed expression; ``lookup(kind, n)`` reads a variable.

    A result that is not a finite number (``P1*P1`` overflowing) is ERR003:
    the card never stores infinity or NaN.

    >>> evaluate(parse_expression("P1*P1", 0)[0], lambda k, n: 1e200)
    Traceback (most recent call last):
    ...
    robot.pmac.errors.PmacCommandError: ERR003 data error or unrecognized command: '*' (result inf is out of range (not a finite number))
    """
    return finite(_evaluate(tree, lookup), tree[1] if tree[0] in ("bin", "fn") else "expression", "result")


def _evaluate(tree: Expr, lookup: Lookup) -> float:
    tag = tree[0]
    if tag == "num":
        return float(tree[1])
    if tag == "var":
        return float(lookup(tree[1], tree[2]))
    if tag == "neg":
        return -_evaluate(tree[1], lookup)
    if tag == "fn":
        try:
            return finite(float(_FUNCS[tree[1]](_evaluate(tree[2], lookup))), tree[1], "result")
        except (ValueError, OverflowError) as exc:
            raise PmacCommandError(3, tree[1], f"math domain error: {exc}") from None
    a = _evaluate(tree[2], lookup)
    b = _evaluate(tree[3], lookup)
    op = tree[1]
    if op == "+":
        r = a + b
    elif op == "-":
        r = a - b
    elif op == "*":
        r = a * b
    else:
        if b == 0.0:
            raise PmacCommandError(3, "/", f"division by zero ({a!r} / 0)")
        try:
            r = a / b
        except OverflowError:
            r = math.inf
    return finite(r, op, "result")

