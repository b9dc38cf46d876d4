"""The text of CTL formulas: a tokenizer and a recursive-descent parser (grammar: ``docs/ctl.md``).

The parser builds the formula objects of the module it is given
(:mod:`analysis.logic.formulas` passes itself), so it depends on no formula
class: :func:`analysis.logic.formulas.parse` is the way in.

>>> from analysis.logic import formulas
>>> Parser('AG not dead', formulas).parse()
AG not dead
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from typing import Any

from .errors import CTLSyntaxError

__all__ = ["Parser", "KEYWORDS", "MAX_DEPTH"]

_TOKEN = re.compile(
    r"""(?P<ws>\s+)
      |(?P<str>"(?:[^"\\]|\\.)*"|'(?:[^'\\]|\\.)*')
      |(?P<num>\d+(?:\.\d+)?(?:[eE][+-]?\d+)?)
      |(?P<id>[A-Za-z_][A-Za-z_0-9]*)
      |(?P<op>->|=>|<=|>=|!=|==|&&|\|\||[=<>()\[\]{},:&|!~+\-])
    """,
    re.VERBOSE,
)

#: the unary temporal operators, with their ASK-CTL synonyms: keyword -> formula class name
_UNARY = {"AG": "AG", "EF": "EF", "AF": "AF", "EG": "EG", "INV": "AG", "POS": "EF", "EV": "AF", "ALONG": "EG"}
KEYWORDS = set(_UNARY) | {"AX", "EX", "A", "E", "U", "true", "false", "and", "or", "not", "dead", "initial",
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


class Parser:
    def __init__(self, text: str, formulas: Any, bound: set[str] | None = None) -> None:
        self.F = formulas  # the formula language the parse builds (analysis.logic.formulas)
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
    def parse(self) -> Any:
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

    def implication(self) -> Any:
        self.nest(self.tok)
        try:
            return self._implication()
        finally:
            self.depth -= 1

    def _implication(self) -> Any:
        left = self.disjunction()
        if self.at("->", "=>"):
            self.advance()
            right = self.implication()  # right associative
            return self.F.Implies(left, right)
        return left

    def disjunction(self) -> Any:
        f = self.conjunction()
        while self.at("or", "|", "||"):
            self.advance()
            f = self.F.Or(f, self.conjunction())
        return f

    def conjunction(self) -> Any:
        f = self.unary()
        while self.at("and", "&", "&&"):
            self.advance()
            f = self.F.And(f, self.unary())
        return f

    def operand(self, op: _Tok) -> Any:
        if self.tok.kind == "end" or self.at(")", "]", "and", "or", "->", "=>", "U", ",", "&", "|", "&&", "||"):
            raise self.error(f"expected a formula after {op.text!r}, found {self.tok.show()}")
        return self.unary()

    def unary(self) -> Any:
        self.nest(self.tok)
        try:
            return self._unary()
        finally:
            self.depth -= 1

    def _unary(self) -> Any:
        t = self.tok
        if self.at("forall", "exists"):
            return self.quantifier()
        if self.at("not", "!", "~"):
            self.advance()
            return self.F.Not(self.operand(t))
        if t.kind == "id" and t.text in _UNARY:
            self.advance()
            return getattr(self.F, _UNARY[t.text])(self.operand(t))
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
            return (self.F.EX if t.text == "EX" else self.F.AX)(sub, via=via)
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
            return (self.F.EU if t.text == "E" else self.F.AU)(left, right)
        return self.primary()

    def quantifier(self) -> Any:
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
        if d.kind == "id" and d.text not in KEYWORDS:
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
        return self.F.Quantified(q.text, tuple(names), domain, body, destructure)

    def variable(self, q: _Tok) -> str:
        t = self.tok
        if t.kind != "id" or t.text in KEYWORDS or t.text == "_":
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

    def primary(self) -> Any:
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
                return self.F.TRUE
            if t.text == "false":
                self.advance()
                return self.F.FALSE
            if t.text == "dead":
                self.advance()
                return self.F.dead
            if t.text == "initial":
                self.advance()
                return self.F.initial
            if t.text == "marked":
                self.advance()
                return self.F.Marked(self.name_args(t)[0])
            if t.text == "enabled":
                self.advance()
                return self.F.Enabled(self.name_args(t)[0])
            if t.text == "occurs":
                return self.F.EX(self.F.TRUE, via=self.occurs())
            if t.text in ("tokens", "count") or self.is_bound(t.text):
                return self.comparison()
            if t.text in KEYWORDS:
                raise self.error(f"{t.text!r} cannot start a formula here")
            self.advance()
            return self.F.Named(t.text)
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
                return self.F.WILD
            if self.is_bound(node.id):
                return self.F.Ref(node.id)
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

    def occurs(self) -> Any:
        fn = self.advance()
        name, rest = self.name_args(fn, more=True)
        return self.F.Occurs(name, tuple(sorted(rest)))

    def int_term(self) -> Any:
        t = self.tok
        if t.kind == "num":
            self.advance()
            if not t.text.isdigit():
                raise self.error(f"expected an integer, found {t.text!r}", t)
            return self.F.Lit(int(t.text))
        if self.at("-"):
            self.advance()
            n = self.tok
            if n.kind != "num" or not n.text.isdigit():
                raise self.error(f"expected an integer after '-', found {n.show()}")
            self.advance()
            return self.F.Lit(-int(n.text))
        if t.kind == "id" and self.is_bound(t.text):
            self.advance()
            return self.F.VarInt(t.text)
        if self.at("tokens"):
            self.advance()
            return self.F.Tokens(self.name_args(t)[0])
        if self.at("count"):
            self.advance()
            name, rest = self.name_args(t, more=True)
            return self.F.Count(name, rest[0])
        raise self.error(f"expected an integer expression (an integer, tokens(...), count(...)"
                         f"{', a quantified variable' if self.bound else ''}), found {t.show()}")

    def int_expr(self) -> Any:
        e = self.int_term()
        while self.at("+", "-"):
            op = self.advance().text
            e = self.F.Arith(op, e, self.int_term())
        return e

    def comparison(self) -> Any:
        left = self.int_expr()
        if not self.at("=", "==", "!=", "<", "<=", ">", ">="):
            raise self.error(f"expected a comparison (= != < <= > >=) after {left.text()}, found {self.tok.show()}")
        op = self.advance().text
        right = self.int_expr()
        return self.F.Compare(op, left, right)

    # arc formulas
    def arc_disjunction(self) -> Any:
        f = self.arc_conjunction()
        while self.at("or", "|", "||"):
            self.advance()
            f = self.F.ArcOr(f, self.arc_conjunction())
        return f

    def arc_conjunction(self) -> Any:
        f = self.arc_unary()
        while self.at("and", "&", "&&"):
            self.advance()
            f = self.F.ArcAnd(f, self.arc_unary())
        return f

    def arc_unary(self) -> Any:
        self.nest(self.tok)
        try:
            return self._arc_unary()
        finally:
            self.depth -= 1

    def _arc_unary(self) -> Any:
        t = self.tok
        if self.at("not", "!", "~"):
            self.advance()
            return self.F.ArcNot(self.arc_unary())
        if self.at("("):
            self.advance()
            f = self.arc_disjunction()
            if not self.at(")"):
                raise self.error(f"expected ')' to close '(' at column {t.pos + 1}, found {self.tok.show()}")
            self.advance()
            return f
        if self.at("true"):
            self.advance()
            return self.F.ArcTrue()
        if self.at("occurs"):
            return self.occurs()
        raise self.error(f"expected an arc formula (occurs(...), true, not, and, or), found {t.show()}")
