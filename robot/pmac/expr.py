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
from typing import Callable

from robot.pmac.errors import PmacCommandError

__all__ = ["Expr", "parse_expression", "parse_value", "parse_number", "evaluate"]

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
    return float(m.group()), m.end()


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


def parse_expression(text: str, pos: int) -> tuple[Expr, int]:
    """Parse an expression starting at ``pos``; return it and the end index."""
    left, pos = _term(text, pos)
    while pos < len(text) and text[pos] in "+-":
        op = text[pos]
        right, pos = _term(text, pos + 1)
        left = ("bin", op, left, right)
    return left, pos


def _term(text: str, pos: int) -> tuple[Expr, int]:
    left, pos = _factor(text, pos)
    while pos < len(text) and text[pos] in "*/":
        op = text[pos]
        right, pos = _factor(text, pos + 1)
        left = ("bin", op, left, right)
    return left, pos


def _factor(text: str, pos: int) -> tuple[Expr, int]:
    if pos >= len(text):
        raise _fail(text, pos, "expression ends early")
    c = text[pos]
    if c in "+-":
        inner, pos = _factor(text, pos + 1)
        return (("neg", inner) if c == "-" else inner), pos
    if c == "(":
        inner, pos = parse_expression(text, pos + 1)
        if pos >= len(text) or text[pos] != ")":
            raise _fail(text, pos, "missing ')'")
        return inner, pos + 1
    for name in _FUNCS:
        if text.startswith(name + "(", pos):
            inner, end = parse_expression(text, pos + len(name) + 1)
            if end >= len(text) or text[end] != ")":
                raise _fail(text, end, "missing ')'")
            return ("fn", name, inner), end + 1
    m = _VAR.match(text, pos)
    if m:
        return ("var", m.group(1), int(m.group(2))), m.end()
    m = _NUMBER.match(text, pos)
    if m:
        s = m.group()
        value = float(int(s[1:], 16)) if s.startswith("$") else float(s)
        return ("num", value), m.end()
    raise _fail(text, pos, f"unexpected {c!r}")


def evaluate(tree: Expr, lookup: Lookup) -> float:
    """Evaluate a parsed expression; ``lookup(kind, n)`` reads a variable."""
    tag = tree[0]
    if tag == "num":
        return float(tree[1])
    if tag == "var":
        return float(lookup(tree[1], tree[2]))
    if tag == "neg":
        return -evaluate(tree[1], lookup)
    if tag == "fn":
        try:
            return float(_FUNCS[tree[1]](evaluate(tree[2], lookup)))
        except (ValueError, OverflowError) as exc:
            raise PmacCommandError(3, tree[1], f"math domain error: {exc}") from None
    a = evaluate(tree[2], lookup)
    b = evaluate(tree[3], lookup)
    op = tree[1]
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    if op == "*":
        return a * b
    if b == 0.0:
        raise PmacCommandError(3, "/", f"division by zero ({a!r} / 0)")
    return a / b

