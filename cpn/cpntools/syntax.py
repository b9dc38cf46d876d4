"""The abstract syntax of CPN ML and its parser.

The subset is the core of Standard ML that CPN models use: constants,
identifiers (long ones such as ``List.map`` too), tuples, lists, records and
record selectors (``#field``), application, infix operators with SML's
fixities plus CPN Tools' multiset and time operators, ``if``, ``case``,
``fn``, ``let``, sequences, type annotations, ``raise``/``handle``, and the
declarations ``val`` and ``fun`` (clauses, curried arguments, ``and``).

>>> parse_expression("if n=k then 1`(n,d) ++ 1`e else empty")
If(Infix('=', Id('n'), Id('k')), Infix('++', Infix('`', Const(1), Tuple(Id('n'), Id('d'))), Infix('`', Const(1), Id('e'))), Id('empty'))
>>> [d.name for d in parse_declarations("fun f 0 = 1 | f n = n * f (n-1); val x = f 3")]
['f', 'x']
"""

# Long by design: the CPN ML grammar as one recursive-descent parser: the productions call one another.

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .errors import MLError, Unsupported
from .lexer import Token, tokenize

__all__ = [
    "parse_expression",
    "parse_declarations",
    "parse_pattern",
    "parse_type",
    "INFIX",
    "Node",
]

#: Fixities: SML's Basis, then CPN Tools' multiset and time operators.
#: (precedence, right associative)
INFIX: dict[str, tuple[int, bool]] = {
    "*": (7, False), "/": (7, False), "div": (7, False), "mod": (7, False),
    "+": (6, False), "-": (6, False), "^": (6, False),
    "::": (5, True), "@": (5, True), "^^": (5, True),
    "=": (4, False), "<>": (4, False), "<": (4, False), ">": (4, False), "<=": (4, False), ">=": (4, False),
    ":=": (3, False), "o": (3, False), "`": (3, False),
    "++": (2, False), "--": (2, False), "+++": (2, False),
    "@+": (1, False), "@++": (1, False),
    "before": (0, False),
}


# ----------------------------------------------------------------------
# nodes


@dataclass(eq=False)
class Node:
    pos: int = field(default=0, repr=False, kw_only=True)
    end: int = field(default=0, repr=False, kw_only=True)


def _r(name: str, *parts: Any) -> str:
    return f"{name}(" + ", ".join(repr(p) for p in parts) + ")"


@dataclass(eq=False)
class Const(Node):
    value: Any
    kind: str = "int"  # int real string char unit

    def __repr__(self) -> str:
        return _r("Const", self.value)


@dataclass(eq=False)
class Id(Node):
    name: str

    def __repr__(self) -> str:
        return _r("Id", self.name)


@dataclass(eq=False)
class Tuple(Node):
    items: list

    def __repr__(self) -> str:
        return _r("Tuple", *self.items)


@dataclass(eq=False)
class ListE(Node):
    items: list

    def __repr__(self) -> str:
        return _r("List", *self.items)


@dataclass(eq=False)
class Record(Node):
    fields: list  # [(label, expr)]

    def __repr__(self) -> str:
        return "Record(" + ", ".join(f"{k}={v!r}" for k, v in self.fields) + ")"


@dataclass(eq=False)
class Select(Node):
    label: str

    def __repr__(self) -> str:
        return _r("Select", self.label)


@dataclass(eq=False)
class App(Node):
    fn: Any
    arg: Any

    def __repr__(self) -> str:
        return _r("App", self.fn, self.arg)


@dataclass(eq=False)
class Infix(Node):
    op: str
    left: Any
    right: Any
    op_pos: int = field(default=0, repr=False)

    def __repr__(self) -> str:
        return _r("Infix", self.op, self.left, self.right)


@dataclass(eq=False)
class If(Node):
    cond: Any
    then: Any
    other: Any

    def __repr__(self) -> str:
        return _r("If", self.cond, self.then, self.other)


@dataclass(eq=False)
class Case(Node):
    subject: Any
    rules: list  # [(pattern, expr)]


@dataclass(eq=False)
class Fn(Node):
    rules: list


@dataclass(eq=False)
class Let(Node):
    decs: list
    body: Any


@dataclass(eq=False)
class Seq(Node):
    items: list


@dataclass(eq=False)
class Typed(Node):
    expr: Any
    type: Any


@dataclass(eq=False)
class Raise(Node):
    expr: Any


@dataclass(eq=False)
class Handle(Node):
    expr: Any
    rules: list


# patterns
@dataclass(eq=False)
class PWild(Node):
    pass


@dataclass(eq=False)
class PVar(Node):  # an identifier: a variable, or a constant constructor (decided when translating)
    name: str


@dataclass(eq=False)
class PConst(Node):
    value: Any
    kind: str = "int"


@dataclass(eq=False)
class PTuple(Node):
    items: list


@dataclass(eq=False)
class PList(Node):
    items: list


@dataclass(eq=False)
class PRecord(Node):
    fields: list  # [(label, pattern)]
    ellipsis: bool = False


@dataclass(eq=False)
class PCon(Node):
    name: str
    arg: Any


@dataclass(eq=False)
class PCons(Node):
    head: Any
    tail: Any


@dataclass(eq=False)
class PAs(Node):
    name: str
    pat: Any


@dataclass(eq=False)
class PTyped(Node):
    pat: Any
    type: Any


@dataclass(eq=False)
class PTime(Node):
    pat: Any
    time: Any


# types (kept loosely: only names matter to the translator)
@dataclass(eq=False)
class TName(Node):
    name: str
    args: list = field(default_factory=list)


@dataclass(eq=False)
class TTuple(Node):
    items: list


@dataclass(eq=False)
class TFun(Node):
    arg: Any
    result: Any


@dataclass(eq=False)
class TRecord(Node):
    fields: list


# declarations
@dataclass(eq=False)
class ValDec(Node):
    pat: Any
    expr: Any
    rec: bool = False

    @property
    def name(self) -> str | None:
        p = self.pat
        while isinstance(p, PTyped):
            p = p.pat
        return p.name if isinstance(p, PVar) else None


@dataclass(eq=False)
class FunClause(Node):
    args: list
    body: Any
    result: Any = None


@dataclass(eq=False)
class FunDec(Node):
    name: str
    clauses: list
    group: list = field(default_factory=list, repr=False)  # names of an `and` group


# ----------------------------------------------------------------------
# the parser


_EXP_STARTERS = {"if", "case", "fn", "raise"}
_ATOM_KINDS = {"int", "real", "string", "char", "id", "select", "(", "[", "{", "let", "op", "_"}


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.toks = tokenize(text)
        self.i = 0

    # -- tokens -----------------------------------------------------------
    @property
    def tok(self) -> Token:
        return self.toks[self.i]

    def peek(self, k: int = 1) -> Token:
        return self.toks[min(self.i + k, len(self.toks) - 1)]

    def next(self) -> Token:
        t = self.toks[self.i]
        if t.kind != "eof":
            self.i += 1
        return t

    def at(self, *kinds: str) -> bool:
        return self.tok.kind in kinds

    def error(self, msg: str, tok: Token | None = None) -> MLError:
        tok = tok or self.tok
        return MLError(msg, text=self.text, pos=tok.pos)

    def expect(self, kind: str, what: str | None = None) -> Token:
        if self.tok.kind != kind:
            found = "the end of the text" if self.tok.kind == "eof" else repr(self.tok.text)
            raise self.error(f"expected {what or repr(kind)}, found {found}")
        return self.next()

    def is_infix(self, t: Token) -> bool:
        return t.kind in ("sym", "id", "=") and t.text in INFIX

    # -- expressions ------------------------------------------------------
    def exp(self) -> Any:
        t = self.tok
        if t.kind == "if":
            self.next()
            c = self.exp()
            self.expect("then")
            a = self.exp()
            self.expect("else")
            b = self.exp()
            return If(c, a, b, pos=t.pos, end=b.end)
        if t.kind == "case":
            self.next()
            s = self.exp()
            self.expect("of")
            rules = self.match()
            return Case(s, rules, pos=t.pos, end=rules[-1][1].end)
        if t.kind == "fn":
            self.next()
            rules = self.match()
            return Fn(rules, pos=t.pos, end=rules[-1][1].end)
        if t.kind == "raise":
            self.next()
            e = self.exp()
            return Raise(e, pos=t.pos, end=e.end)
        e = self.orelse()
        while self.at("handle"):
            self.next()
            rules = self.match()
            e = Handle(e, rules, pos=e.pos, end=rules[-1][1].end)
        return e

    def match(self) -> list:
        rules = []
        while True:
            p = self.pat()
            self.expect("=>", "'=>'")
            e = self.exp()
            rules.append((p, e))
            if not self.at("|"):
                return rules
            self.next()

    def orelse(self) -> Any:
        left = self.andalso()
        if self.at("orelse"):
            t = self.next()
            right = self.exp() if self.tok.kind in _EXP_STARTERS else self.orelse()
            return Infix("orelse", left, right, t.pos, pos=left.pos, end=right.end)
        return left

    def andalso(self) -> Any:
        left = self.typed()
        if self.at("andalso"):
            t = self.next()
            right = self.exp() if self.tok.kind in _EXP_STARTERS else self.andalso()
            return Infix("andalso", left, right, t.pos, pos=left.pos, end=right.end)
        return left

    def typed(self) -> Any:
        e = self.infix(0)
        while self.at(":"):
            self.next()
            ty = self.type_()
            e = Typed(e, ty, pos=e.pos, end=ty.end)
        return e

    def infix(self, min_prec: int) -> Any:
        left = self.app()
        while self.is_infix(self.tok):
            op = self.tok
            prec, right_assoc = INFIX[op.text]
            if prec < min_prec:
                break
            self.next()
            if self.tok.kind in _EXP_STARTERS:
                right = self.exp()
            else:
                right = self.infix(prec if right_assoc else prec + 1)
            left = Infix(op.text, left, right, op.pos, pos=left.pos, end=right.end)
        return left

    def app(self) -> Any:
        if self.tok.kind in _EXP_STARTERS:
            return self.exp()
        if not self.starts_atom(self.tok):
            found = "the end of the text" if self.tok.kind == "eof" else repr(self.tok.text)
            raise self.error(f"expected an expression, found {found}")
        e = self.atom()
        while self.starts_atom(self.tok) or self.tok.kind in _EXP_STARTERS:
            if self.tok.kind in _EXP_STARTERS:
                a = self.exp()
            else:
                a = self.atom()
            e = App(e, a, pos=e.pos, end=a.end)
        return e

    def starts_atom(self, t: Token) -> bool:
        if t.kind == "sym":
            return t.text not in INFIX  # a nonfix symbolic identifier: ! ~
        if t.kind not in _ATOM_KINDS:
            return False
        if t.kind == "id" and t.text in INFIX:
            return False
        if t.kind == "_":
            return False
        return True

    def atom(self) -> Any:
        t = self.next()
        k = t.kind
        if k in ("int", "real", "string", "char"):
            return Const(t.value, k, pos=t.pos, end=t.end)
        if k in ("id", "sym"):
            return Id(t.text, pos=t.pos, end=t.end)
        if k == "op":
            o = self.next()
            if o.kind not in ("sym", "id", "="):
                raise self.error("expected an operator after 'op'", o)
            return Id(o.text, pos=t.pos, end=o.end)
        if k == "select":
            return Select(t.value, pos=t.pos, end=t.end)
        if k == "(":
            if self.at(")"):
                e = self.next()
                return Const((), "unit", pos=t.pos, end=e.end)
            first = self.exp()
            if self.at(","):
                items = [first]
                while self.at(","):
                    self.next()
                    items.append(self.exp())
                e = self.expect(")", "')'")
                return Tuple(items, pos=t.pos, end=e.end)
            if self.at(";"):
                items = [first]
                while self.at(";"):
                    self.next()
                    items.append(self.exp())
                e = self.expect(")", "')'")
                return Seq(items, pos=t.pos, end=e.end)
            e = self.expect(")", "')'")
            first.pos, first.end = t.pos, e.end
            return first
        if k == "[":
            items = []
            if not self.at("]"):
                items.append(self.exp())
                while self.at(","):
                    self.next()
                    items.append(self.exp())
            e = self.expect("]", "']'")
            return ListE(items, pos=t.pos, end=e.end)
        if k == "{":
            fields = []
            if not self.at("}"):
                while True:
                    lab = self.expect("id", "a record label")
                    self.expect("=", "'='")
                    fields.append((lab.text, self.exp()))
                    if not self.at(","):
                        break
                    self.next()
            e = self.expect("}", "'}'")
            return Record(fields, pos=t.pos, end=e.end)
        if k == "let":
            decs = self.decs(("in",))
            self.expect("in")
            items = [self.exp()]
            while self.at(";"):
                self.next()
                items.append(self.exp())
            e = self.expect("end", "'end'")
            body = items[0] if len(items) == 1 else Seq(items, pos=items[0].pos, end=items[-1].end)
            return Let(decs, body, pos=t.pos, end=e.end)
        raise self.error(f"unexpected {t.text!r}", t)

    # -- patterns -----------------------------------------------------------
    def pat(self) -> Any:
        t = self.tok
        if t.kind == "id" and self.peek().kind == "as":
            self.next()
            self.next()
            p = self.pat()
            return PAs(t.text, p, pos=t.pos, end=p.end)
        if t.kind == "id" and self.peek().kind == ":" and self.peek(2).kind != "eof":
            # x : ty as p
            save = self.i
            self.next()
            self.next()
            ty = self.type_()
            if self.at("as"):
                self.next()
                p = self.pat()
                return PAs(t.text, PTyped(p, ty, pos=p.pos, end=p.end), pos=t.pos, end=p.end)
            self.i = save
        p = self.cons_pat()
        while self.at(":"):
            self.next()
            ty = self.type_()
            p = PTyped(p, ty, pos=p.pos, end=ty.end)
        return p

    def cons_pat(self) -> Any:
        p = self.app_pat()
        if self.tok.kind == "sym" and self.tok.text == "::":
            self.next()
            tail = self.cons_pat()
            return PCons(p, tail, pos=p.pos, end=tail.end)
        if self.tok.kind == "sym" and self.tok.text == "@":
            self.next()
            tp = self.app_pat()
            return PTime(p, tp, pos=p.pos, end=tp.end)
        return p

    def app_pat(self) -> Any:
        t = self.tok
        if t.kind == "id" and t.text not in INFIX and self.starts_atpat(self.peek()):
            self.next()
            arg = self.atpat()
            return PCon(t.text, arg, pos=t.pos, end=arg.end)
        if t.kind == "op":
            self.next()
            o = self.next()
            return PVar(o.text, pos=t.pos, end=o.end)
        return self.atpat()

    def starts_atpat(self, t: Token) -> bool:
        return t.kind in ("_", "int", "real", "string", "char", "(", "[", "{") or (
            t.kind == "id" and t.text not in INFIX
        )

    def atpat(self) -> Any:
        t = self.next()
        k = t.kind
        if k == "_":
            return PWild(pos=t.pos, end=t.end)
        if k in ("int", "real", "string", "char"):
            return PConst(t.value, k, pos=t.pos, end=t.end)
        if k == "id":
            return PVar(t.text, pos=t.pos, end=t.end)
        if k == "(":
            if self.at(")"):
                e = self.next()
                return PConst((), "unit", pos=t.pos, end=e.end)
            first = self.pat()
            if self.at(","):
                items = [first]
                while self.at(","):
                    self.next()
                    items.append(self.pat())
                e = self.expect(")", "')'")
                return PTuple(items, pos=t.pos, end=e.end)
            self.expect(")", "')'")
            return first
        if k == "[":
            items = []
            if not self.at("]"):
                items.append(self.pat())
                while self.at(","):
                    self.next()
                    items.append(self.pat())
            e = self.expect("]", "']'")
            return PList(items, pos=t.pos, end=e.end)
        if k == "{":
            fields = []
            ellipsis = False
            if not self.at("}"):
                while True:
                    if self.at("..."):
                        self.next()
                        ellipsis = True
                        break
                    lab = self.expect("id", "a record label")
                    if self.at("="):
                        self.next()
                        fields.append((lab.text, self.pat()))
                    else:  # {data, ...}: the label is also the variable
                        p: Any = PVar(lab.text, pos=lab.pos, end=lab.end)
                        if self.at(":"):
                            self.next()
                            ty = self.type_()
                            p = PTyped(p, ty, pos=lab.pos, end=ty.end)
                        fields.append((lab.text, p))
                    if not self.at(","):
                        break
                    self.next()
            e = self.expect("}", "'}'")
            return PRecord(fields, ellipsis, pos=t.pos, end=e.end)
        found = "the end of the text" if k == "eof" else repr(t.text)
        raise self.error(f"expected a pattern, found {found}", t)

    # -- types ------------------------------------------------------------
    def type_(self) -> Any:
        a = self.tuple_type()
        if self.at("->"):
            self.next()
            b = self.type_()
            return TFun(a, b, pos=a.pos, end=b.end)
        return a

    def tuple_type(self) -> Any:
        items = [self.app_type()]
        while self.tok.kind == "sym" and self.tok.text == "*":
            self.next()
            items.append(self.app_type())
        if len(items) == 1:
            return items[0]
        return TTuple(items, pos=items[0].pos, end=items[-1].end)

    def app_type(self) -> Any:
        t = self.tok
        if t.kind == "(":
            self.next()
            inner = [self.type_()]
            while self.at(","):
                self.next()
                inner.append(self.type_())
            self.expect(")", "')'")
            base = inner[0] if len(inner) == 1 else TTuple(inner, pos=t.pos, end=self.toks[self.i - 1].end)
        elif t.kind == "{":
            self.next()
            fields = []
            while not self.at("}"):
                lab = self.expect("id", "a record label")
                self.expect(":", "':'")
                fields.append((lab.text, self.type_()))
                if self.at(","):
                    self.next()
            e = self.expect("}", "'}'")
            base = TRecord(fields, pos=t.pos, end=e.end)
        elif t.kind == "id":
            self.next()
            base = TName(t.text, pos=t.pos, end=t.end)
        else:
            raise self.error("expected a type")
        while self.at("id") and not self.tok.text in INFIX:
            n = self.next()
            base = TName(n.text, [base], pos=base.pos, end=n.end)
        return base

    # -- declarations -----------------------------------------------------
    def decs(self, stop: tuple[str, ...] = ()) -> list:
        out: list = []
        while not self.at("eof", *stop):
            if self.at(";"):
                self.next()
                continue
            out.extend(self.dec())
        return out

    def dec(self) -> list:
        t = self.tok
        if t.kind == "val":
            self.next()
            rec = False
            if self.at("rec"):
                self.next()
                rec = True
            out = []
            while True:
                p = self.pat()
                self.expect("=", "'='")
                e = self.exp()
                out.append(ValDec(p, e, rec, pos=t.pos, end=e.end))
                if not self.at("and"):
                    return out
                self.next()
        if t.kind == "fun":
            self.next()
            group: list[FunDec] = []
            while True:
                group.append(self.fun_binding())
                if not self.at("and"):
                    break
                self.next()
            names = [f.name for f in group]
            for f in group:
                f.group = names
            return group
        if t.kind in ("local", "exception", "datatype", "abstype", "type", "open", "infix", "infixr", "nonfix"):
            raise Unsupported(f"the declaration '{t.kind}' is not supported by the CPN ML translator",
                              text=self.text, pos=t.pos)
        if t.kind == "id" and t.text in ("structure", "signature", "functor"):
            raise Unsupported(f"'{t.text}' declarations are not supported by the CPN ML translator",
                              text=self.text, pos=t.pos)
        found = "the end of the text" if t.kind == "eof" else repr(t.text)
        raise self.error(f"expected a declaration (val, fun), found {found}")

    def fun_binding(self) -> FunDec:
        clauses: list[FunClause] = []
        name: str | None = None
        start = self.tok.pos
        while True:
            if self.at("op"):
                self.next()
            nt = self.expect("id", "a function name")
            if name is None:
                name = nt.text
            elif nt.text != name:
                raise self.error(f"clauses of function {name!r} must all be named {name!r}", nt)
            args = []
            while self.starts_atpat(self.tok):
                args.append(self.atpat())
            if not args:
                raise self.error(f"function {name!r} needs an argument pattern")
            result = None
            if self.at(":"):
                self.next()
                result = self.type_()
            self.expect("=", "'='")
            body = self.exp()
            clauses.append(FunClause(args, body, result, pos=nt.pos, end=body.end))
            if not self.at("|"):
                break
            self.next()
        arity = len(clauses[0].args)
        for c in clauses:
            if len(c.args) != arity:
                raise MLError(f"the clauses of function {name!r} take different numbers of arguments",
                              text=self.text, pos=c.pos)
        return FunDec(name, clauses, pos=start, end=clauses[-1].end)  # type: ignore[arg-type]

    def done(self) -> None:
        if not self.at("eof"):
            raise self.error(f"unexpected {self.tok.text!r} after the end of the expression")


def parse_expression(text: str) -> Any:
    """The expression of *text* (raises :class:`MLError` with the offset)."""
    p = _Parser(text)
    e = p.exp()
    p.done()
    return e


def parse_pattern(text: str) -> Any:
    p = _Parser(text)
    pat = p.pat()
    p.done()
    return pat


def parse_type(text: str) -> Any:
    p = _Parser(text)
    ty = p.type_()
    p.done()
    return ty


def parse_declarations(text: str) -> list:
    """The ``val`` / ``fun`` declarations of *text*, in order."""
    p = _Parser(text)
    return p.decs()


def parse_code(text: str) -> tuple[list, list, Any, dict]:
    """A code segment ``input (a,b); output (c); action e`` -> (inputs, outputs, action, positions)."""
    p = _Parser(text)
    inputs: list = []
    outputs: list = []
    action = None
    pos: dict = {}
    while not p.at("eof"):
        t = p.tok
        if t.kind == "id" and t.text in ("input", "output"):
            p.next()
            names: list = []
            if p.at("("):
                p.next()
                while not p.at(")"):
                    n = p.expect("id", "a variable name")
                    names.append(n.text)
                    pos[n.text] = n.pos
                    if p.at(","):
                        p.next()
                p.expect(")", "')'")
            elif p.at("id"):
                n = p.next()
                names.append(n.text)
                pos[n.text] = n.pos
            (inputs if t.text == "input" else outputs).extend(names)
            if p.at(";"):
                p.next()
            continue
        if t.kind == "id" and t.text == "action":
            p.next()
            items = [p.exp()]
            while p.at(";"):
                p.next()
                if p.at("eof"):
                    break
                items.append(p.exp())
            action = items[0] if len(items) == 1 else Seq(items, pos=items[0].pos, end=items[-1].end)
            pos["action"] = t.pos
            continue
        raise p.error(f"expected 'input', 'output' or 'action' in a code segment, found {t.text!r}")
    return inputs, outputs, action, pos
