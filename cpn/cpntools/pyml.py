"""Translating Python inscriptions into CPN ML, for the ``.cpn`` writer.

What has a faithful CPN ML form is translated:

* engine patterns (variables, constants, tuples -- records and union
  variants by the colour set --, ``k`` copies, sums) and constant multisets;
* callables made by the CPN ML reader: their ML text is kept
  (``__cpn_ml__``) and written back as it was read;
* Python callables whose source is available and whose body is an
  expression (or a ``def`` of assignments, ``if``/``return`` s) over
  arithmetic (``+ - * // % /``), comparisons, ``and``/``or``/``not``,
  ``x if c else y``, tuples, records (``R(x=..)``, ``r.x``), index values
  (``PH(3)``, ``int(p)``, ``PH.succ(p)``), union variants (``U.tag(v)``),
  multisets (``ms(...)``, ``empty``, ``+``/``-`` of multisets,
  ``MultiSet([... for ... in CS.all() if ...])``), ``min``/``max``/``abs``/
  ``len``, constants of the enclosing scope, calls of other such functions
  (inlined), and ``now`` (``time()``).

Types are followed through the expression (the variables' colour sets), so
that ``a + b`` becomes ``a ^ b`` for strings and ``a ++ b`` for multisets,
``"p"`` becomes the enumeration constant ``p`` where an enumeration is
expected, and ``x[0]`` becomes ``#1 x``.  Anything else raises
:class:`Untranslatable` with the reason; the writer then writes a clearly
marked stand-in and lists it.

>>> from cpn import colours, ms, empty
>>> INT = colours.INT
>>> tr = Translator({"n": ("n", INT), "k": ("k", INT), "Ok": ("Ok", colours.BOOL)})
>>> tr.expression(lambda n, k: k + 1 if n == k else k, INT)
'if n = k then k + 1 else k'
>>> tr.expression(lambda Ok, n: ms(n) if Ok else empty, INT)
'if Ok then 1`n else empty'
"""

# Long by design: the CPN ML basis library in Python (lists, strings, integers, reals, multisets, time): one table of built-ins.

from __future__ import annotations

import ast
import builtins
import inspect
import linecache
import textwrap
from collections.abc import Callable
from typing import Any

from ..colours import ColourSet, IndexValue, Record, Variant
from ..inscriptions import NOW, Const, Copies, Pattern, Sum, Tuple, Var, parameters
from ..multiset import EMPTY, MultiSet, TimedMultiSet, ms
from .mlnames import MLValueError, _neg, base_of, ml_multiset, ml_number, ml_string, ml_value

__all__ = ["Translator", "Untranslatable", "ml_of_pattern", "python_source"]


class Untranslatable(Exception):
    """A Python inscription without a faithful CPN ML translation."""


# -- types -------------------------------------------------------------------
# A type is a ColourSet, one of "int" "real" "string" "bool" "unit", ("ms", t),
# ("list", t), ("tuple", (t1, ...)), or None (unknown).

_PRIM = {"int": "int", "real": "real", "string": "string", "bool": "bool", "unit": "unit"}


def kind(t: Any) -> str | None:
    if t is None:
        return None
    if isinstance(t, str):
        return t
    if isinstance(t, tuple):
        return {"ms": "ms", "list": "list", "tuple": "product"}[t[0]]
    b = base_of(t)
    return b.kind


def components(t: Any) -> tuple | None:
    if isinstance(t, tuple) and t[0] == "tuple":
        return t[1]
    if isinstance(t, ColourSet):
        b = base_of(t)
        if b.kind == "product":
            return b.components  # type: ignore[attr-defined]
        if b.kind == "record":
            return tuple(b.fields.values())  # type: ignore[attr-defined]
    return None


def element(t: Any) -> Any:
    if isinstance(t, tuple) and t[0] in ("ms", "list"):
        return t[1]
    if isinstance(t, ColourSet) and base_of(t).kind == "list":
        return base_of(t).element  # type: ignore[attr-defined]
    return None


def _paren(s: str) -> str:
    """*s* parenthesised unless it is atomic."""
    if _atomic(s):
        return s
    return f"({s})"


def _atomic(s: str) -> bool:
    s = s.strip()
    if not s:
        return True
    if all(c.isalnum() or c in "_'." for c in s):
        return True
    if s[0] in "([{" and _closes_at_end(s):
        return True
    if s[0] == '"' and s.endswith('"') and s.count('"') - s.count('\\"') == 2:
        return True
    # f(x) / label(3): an identifier applied to a parenthesised argument
    i = 0
    while i < len(s) and (s[i].isalnum() or s[i] in "_'."):
        i += 1
    if 0 < i < len(s) and s[i] == "(" and _closes_at_end(s[i:]):
        return True
    return False


def _closes_at_end(s: str) -> bool:
    pairs = {"(": ")", "[": "]", "{": "}"}
    depth = 0
    in_str = False
    for i, c in enumerate(s):
        if in_str:
            if c == "\\":
                continue
            if c == '"':
                in_str = False
            continue
        if c == '"':
            in_str = True
        elif c in pairs:
            depth += 1
        elif c in pairs.values():
            depth -= 1
            if depth == 0 and i != len(s) - 1:
                return False
    return depth == 0


# -- patterns --------------------------------------------------------------------


def ml_of_pattern(pat: Any, cs: ColourSet | None, var_ml: Callable[[Var], str]) -> str:
    """An engine pattern (or constant, or constant multiset) as CPN ML, by the
    colour set of the place (records and union variants need it)."""
    if isinstance(pat, Var):
        return var_ml(pat)
    if isinstance(pat, Const):
        return ml_value(pat.value, cs)
    if isinstance(pat, Tuple):
        b = base_of(cs) if cs is not None else None
        items = pat.items
        if b is not None and b.kind == "record":
            fields = list(b.fields.items())  # type: ignore[attr-defined]
            return "{" + ",".join(f"{f}={_neg(ml_of_pattern(i, c, var_ml))}" for (f, c), i in zip(fields, items)) + "}"
        if b is not None and b.kind == "union" and len(items) == 2 and isinstance(items[0], Const):
            tag = items[0].value
            sub = b.variants.get(tag)  # type: ignore[attr-defined]
            if sub is None:
                return str(tag)
            inner = ml_of_pattern(items[1], sub, var_ml)
            return f"{tag}{inner}" if inner.startswith("(") and _closes_at_end(inner) else f"{tag}({inner})"
        if b is not None and b.kind == "list":
            return "[" + ",".join(ml_of_pattern(i, b.element, var_ml) for i in items) + "]"  # type: ignore[attr-defined]
        comps = b.components if b is not None and b.kind == "product" else (None,) * len(items)  # type: ignore[attr-defined]
        return "(" + ",".join(ml_of_pattern(i, c, var_ml) for i, c in zip(items, comps)) + ")"
    if isinstance(pat, Copies):
        inner = ml_of_pattern(pat.pattern, cs, var_ml)
        return f"{pat.count}`{_paren(inner)}" if not isinstance(pat.pattern, (Copies, Sum)) else \
            f"{pat.count}`({inner})"
    if isinstance(pat, Sum):
        return "++".join(_ms_term(t, cs, var_ml) for t in pat.terms)
    if isinstance(pat, MultiSet):
        return ml_multiset(pat, cs)
    if isinstance(pat, Pattern):
        raise Untranslatable(f"unknown pattern {pat!r}")
    return ml_value(pat, cs)


def _ms_term(t: Any, cs: ColourSet | None, var_ml: Callable[[Var], str]) -> str:
    s = ml_of_pattern(t, cs, var_ml)
    if isinstance(t, (Copies, Sum, MultiSet)):
        return s
    return f"1`{_paren(s)}"


# -- Python source ---------------------------------------------------------------


def python_source(fn: Any) -> str:
    """The source text of a callable, for messages ("?" when not available)."""
    try:
        node, _ = _function_ast(fn)
        return ast.unparse(node)
    except Untranslatable:
        return getattr(fn, "__qualname__", repr(fn))


_MODULE_ASTS: dict[str, ast.AST] = {}


def _function_ast(fn: Any) -> tuple[ast.AST, str]:
    """The AST node (``Lambda`` or ``FunctionDef``) of a Python function."""
    code = getattr(fn, "__code__", None)
    if code is None:
        raise Untranslatable(f"{fn!r} is not a Python function (no source code to translate)")
    filename = code.co_filename
    if fn.__name__ != "<lambda>":
        try:
            src = textwrap.dedent(inspect.getsource(fn))
            tree = ast.parse(src)
        except (OSError, TypeError, SyntaxError, IndentationError) as e:
            raise Untranslatable(f"the source of {fn.__qualname__} is not available ({e})") from None
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                return node, filename
        raise Untranslatable(f"the source of {fn.__qualname__} is not a def")
    tree = _MODULE_ASTS.get(filename)
    if tree is None:
        lines = linecache.getlines(filename)
        if not lines:
            raise Untranslatable(f"the source of a lambda in {filename} is not available")
        try:
            tree = ast.parse("".join(lines))
        except SyntaxError as e:
            raise Untranslatable(f"the source file {filename} does not parse: {e}") from None
        _MODULE_ASTS[filename] = tree
    first = code.co_firstlineno
    candidates = [n for n in ast.walk(tree) if isinstance(n, ast.Lambda) and n.lineno == first]
    argnames = list(code.co_varnames[: code.co_argcount])
    candidates = [n for n in candidates if [a.arg for a in n.args.args] == argnames]
    if len(candidates) > 1:
        positions = [(ln, col) for ln, _, col, _ in code.co_positions() if ln is not None and col is not None]
        scores = []
        for n in candidates:
            lo = (n.body.lineno, n.body.col_offset)
            hi = (n.body.end_lineno, n.body.end_col_offset)
            scores.append(sum(1 for p in positions if lo <= p <= hi))
        best = max(scores) if scores else 0
        candidates = [n for n, sc in zip(candidates, scores) if sc == best and best > 0]
    if len(candidates) != 1:
        raise Untranslatable(f"cannot find the source of the lambda at {filename}:{first}")
    return candidates[0], filename


# -- the translator -----------------------------------------------------------------------


class _Fn:
    """A Python function being translated: where its free names resolve."""

    def __init__(self, fn: Any) -> None:
        self.fn = fn
        self.globals = getattr(fn, "__globals__", {})
        code = fn.__code__
        self.closure = {}
        if fn.__closure__:
            for name, cell in zip(code.co_freevars, fn.__closure__):
                try:
                    self.closure[name] = cell.cell_contents
                except ValueError:
                    pass
        self.defaults = {}
        try:
            for p in inspect.signature(fn).parameters.values():
                if p.default is not p.empty:
                    self.defaults[p.name] = p.default
        except (TypeError, ValueError):
            pass

    def lookup(self, name: str) -> Any:
        for d in (self.defaults, self.closure, self.globals):
            if name in d:
                return d[name]
        if hasattr(builtins, name):
            return getattr(builtins, name)
        raise Untranslatable(f"name {name!r} is not defined")


_MISSING = object()


class Translator:
    """Translates Python callables over CPN variables into CPN ML.

    *variables* maps each Python variable name to its ML name and colour set;
    *time* is the ML of the model time (``now``); *is_constructor* tells
    whether an ML name is taken by a constructor (so local names avoid it).
    """

    def __init__(self, variables: dict[str, tuple[str, ColourSet | None]], time: str = "IntInf.toInt(time())",
                 taken: set[str] | None = None, colour_set_name: Callable[[ColourSet], str] | None = None) -> None:
        self.variables = variables
        self.time = time
        self.taken = set(taken or ())
        self.cs_name = colour_set_name or (lambda cs: cs.name)
        self.depth = 0
        self.k = 0

    # -- entry points -------------------------------------------------------------
    def expression(self, fn: Any, expect: Any = None) -> str:
        """The ML of *fn*'s result (an arc expression of colour set *expect*,
        a guard with ``"bool"``, a delay with ``"int"``)."""
        ml, t = self._call_body(fn, {p: self._param(p) for p in parameters(fn)}, expect)
        if expect == "bool" and kind(t) not in ("bool", None):
            raise Untranslatable(f"a guard must give a truth value, this gives {self._tname(t)}")
        return ml

    def code(self, fn: Any, outputs: list[tuple[str, ColourSet | None]]) -> str:
        """The ML action of a code segment whose outputs are *outputs*."""
        node, _ = _function_ast(fn)
        f = _Fn(fn)
        scope = {p: self._param(p) for p in parameters(fn)}
        expect: Any = ("tuple", tuple(c for _, c in outputs)) if len(outputs) > 1 else (
            outputs[0][1] if outputs else "unit")
        ml, t = self._body(node, f, scope, expect, outputs=[n for n, _ in outputs])
        return ml

    def _param(self, p: str) -> tuple[str, Any]:
        if p == NOW:
            return (self.time, "real" if "time()" == self.time else "int")
        if p not in self.variables:
            raise Untranslatable(f"{p!r} is not a variable of the transition")
        ml, cs = self.variables[p]
        return (ml, cs)

    # -- bodies ----------------------------------------------------------------------
    def _call_body(self, fn: Any, scope: dict, expect: Any) -> tuple[str, Any]:
        node, _ = _function_ast(fn)
        return self._body(node, _Fn(fn), scope, expect)

    def _body(self, node: Any, f: _Fn, scope: dict, expect: Any, outputs: list[str] | None = None
              ) -> tuple[str, Any]:
        self.depth += 1
        if self.depth > 12:
            self.depth -= 1
            raise Untranslatable("functions nested too deeply (recursion cannot be inlined)")
        try:
            if isinstance(node, ast.Lambda):
                return self._expr(node.body, f, dict(scope), expect, outputs)
            return self._stmts(list(node.body), f, dict(scope), expect, outputs)
        finally:
            self.depth -= 1

    def _stmts(self, body: list, f: _Fn, scope: dict, expect: Any, outputs: list[str] | None) -> tuple[str, Any]:
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                and isinstance(body[0].value.value, str):
            body = body[1:]  # the docstring
        if not body:
            raise Untranslatable("the function body has no return")
        st = body[0]
        if isinstance(st, ast.Return):
            if st.value is None:
                raise Untranslatable("'return' without a value")
            return self._expr(st.value, f, scope, expect, outputs)
        if isinstance(st, (ast.Assign, ast.AnnAssign)):
            targets = st.targets if isinstance(st, ast.Assign) else [st.target]
            if len(targets) != 1 or st.value is None:
                raise Untranslatable("chained assignments are not translated")
            tgt = targets[0]
            v_ml, v_t = self._expr(st.value, f, scope, None)
            sc = dict(scope)
            pat = self._bind_target(tgt, v_t, sc)
            rest_ml, rest_t = self._stmts(body[1:], f, sc, expect, outputs)
            return f"let val {pat} = {v_ml} in {rest_ml} end", rest_t
        if isinstance(st, ast.If):
            c_ml, c_t = self._expr(st.test, f, scope, "bool")
            self._need_bool(c_t, "the condition of 'if'")
            then_ml, then_t = self._stmts(list(st.body) + ([] if _returns(st.body) else body[1:]), f, scope,
                                          expect, outputs)
            other = list(st.orelse) + ([] if st.orelse and _returns(st.orelse) else body[1:])
            else_ml, else_t = self._stmts(other, f, scope, expect, outputs)
            return self._if(c_ml, (then_ml, then_t), (else_ml, else_t))
        if isinstance(st, ast.Pass):
            return self._stmts(body[1:], f, scope, expect, outputs)
        raise Untranslatable(f"the statement '{ast.unparse(st).splitlines()[0]}' is not translated "
                             f"(only assignments, if and return are)")

    def _bind_target(self, tgt: Any, t: Any, scope: dict) -> str:
        if isinstance(tgt, ast.Name):
            ml = self._local(tgt.id)
            scope[tgt.id] = (ml, t)
            return ml
        if isinstance(tgt, (ast.Tuple, ast.List)):
            comps = components(t) or (None,) * len(tgt.elts)
            if len(comps) != len(tgt.elts):
                raise Untranslatable("an unpacking of the wrong length")
            return "(" + ", ".join(self._bind_target(e, c, scope) for e, c in zip(tgt.elts, comps)) + ")"
        raise Untranslatable(f"assignment to {ast.unparse(tgt)} is not translated")

    def _local(self, name: str) -> str:
        from .mlnames import ML_RESERVED, Names

        base = Names().legal(name, "v")
        cand = base
        while cand in self.taken or cand in ML_RESERVED or cand in {ml for ml, _ in self.variables.values()}:
            self.k += 1
            cand = f"{base}_{self.k}"
        return cand

    # -- expressions --------------------------------------------------------------------
    def _expr(self, e: Any, f: _Fn, scope: dict, expect: Any, outputs: list[str] | None = None) -> tuple[str, Any]:
        m = getattr(self, "_x_" + type(e).__name__, None)
        if m is None:
            raise Untranslatable(f"the Python '{ast.unparse(e)}' ({type(e).__name__}) is not translated")
        if outputs is not None:
            return self._outputs(e, f, scope, expect, outputs)
        return m(e, f, scope, expect)

    def _outputs(self, e: Any, f: _Fn, scope: dict, expect: Any, outputs: list[str]) -> tuple[str, Any]:
        """The value a code segment returns, as the tuple of its outputs."""
        if isinstance(e, ast.Dict):
            keys = [k.value if isinstance(k, ast.Constant) else None for k in e.keys]
            if sorted(k for k in keys if k is not None) != sorted(outputs) or None in keys:
                raise Untranslatable(f"the code segment returns the keys {keys}, its outputs are {outputs}")
            comps = components(expect) if len(outputs) > 1 else (expect,)
            parts = []
            for i, o in enumerate(outputs):
                v = e.values[keys.index(o)]
                parts.append(self._expr(v, f, scope, comps[i] if comps else None)[0])
            return ("(" + ", ".join(parts) + ")" if len(parts) > 1 else parts[0]), expect
        if isinstance(e, ast.IfExp):
            c_ml, c_t = self._expr(e.test, f, scope, "bool")
            self._need_bool(c_t, "the condition")
            a = self._outputs(e.body, f, scope, expect, outputs)
            b = self._outputs(e.orelse, f, scope, expect, outputs)
            return f"if {c_ml} then {a[0]} else {b[0]}", expect
        return self._expr(e, f, scope, expect)

    def _tname(self, t: Any) -> str:
        if isinstance(t, ColourSet):
            return f"colour set {t.name}"
        return repr(t)

    def _need_bool(self, t: Any, what: str) -> None:
        if kind(t) not in ("bool", None):
            raise Untranslatable(f"{what} must be a truth value, not {self._tname(t)} (Python truthiness is "
                                 f"not translated)")

    def _x_Constant(self, e: ast.Constant, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        return self._value(e.value, expect)

    def _value(self, v: Any, expect: Any) -> tuple[str, Any]:
        """A Python value as ML, by the expected type."""
        if isinstance(v, MultiSet):
            if isinstance(v, TimedMultiSet):
                raise Untranslatable("a timed multiset constant in an expression is not translated")
            elem = expect if isinstance(expect, ColourSet) else element(expect)
            if elem is None and v:
                elem = _guess_cs(next(iter(v.distinct())))
            try:
                return ml_multiset(v, elem if isinstance(elem, ColourSet) else None), ("ms", elem)
            except MLValueError as err:
                raise Untranslatable(str(err)) from None
        cs = expect if isinstance(expect, ColourSet) else None
        if cs is None and isinstance(expect, tuple) and expect[0] == "ms" and isinstance(expect[1], ColourSet):
            cs = expect[1]
        if cs is not None:
            try:
                if v in cs:
                    return ml_value(v, cs), cs
            except Exception:  # noqa: BLE001
                pass
        if v is None:
            raise Untranslatable("None has no CPN ML value")
        if isinstance(v, bool):
            return ("true" if v else "false"), "bool"
        if isinstance(v, IndexValue):
            return f"{type(v)._label}({int(v)})", None
        if isinstance(v, int):
            return ml_number(v), "int"
        if isinstance(v, float):
            return ml_number(v), "real"
        if isinstance(v, str):
            try:
                return ml_string(v), "string"
            except MLValueError as err:
                raise Untranslatable(str(err)) from None
        if isinstance(v, (Record, Variant)) or (isinstance(v, tuple) and not isinstance(v, MultiSet)):
            comps = components(expect)
            if isinstance(v, (Record, Variant)):
                try:
                    return ml_value(v, None), getattr(type(v), "_cs", None)
                except MLValueError as err:
                    raise Untranslatable(str(err)) from None
            if v == ():
                return "()", "unit"
            items = [self._value(x, comps[i] if comps and i < len(comps) else None) for i, x in enumerate(v)]
            if kind(expect) == "list":
                return "[" + ",".join(i[0] for i in items) + "]", expect
            return "(" + ",".join(i[0] for i in items) + ")", ("tuple", tuple(i[1] for i in items))
        raise Untranslatable(f"the value {v!r} ({type(v).__name__}) has no CPN ML form here")

    def _x_Name(self, e: ast.Name, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        if e.id in scope:
            return scope[e.id]
        if e.id == "True":
            return "true", "bool"
        if e.id == "False":
            return "false", "bool"
        v = f.lookup(e.id)
        return self._object(v, e.id, expect)

    def _object(self, v: Any, name: str, expect: Any) -> tuple[str, Any]:
        if v is EMPTY or (isinstance(v, MultiSet) and not v and not isinstance(v, TimedMultiSet)):
            return "empty", ("ms", expect if isinstance(expect, ColourSet) else element(expect))
        if callable(v) and not isinstance(v, (ColourSet, MultiSet)):
            raise Untranslatable(f"the function {name} is used as a value")
        if isinstance(v, ColourSet):
            raise Untranslatable(f"the colour set {v.name} is used as a value")
        return self._value(v, expect)

    def _x_Attribute(self, e: ast.Attribute, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        obj = self._resolve(e.value, f, scope)
        if obj is not _MISSING:
            if isinstance(obj, ColourSet):
                b = base_of(obj)
                if b.kind == "union" and e.attr in b.variants and b.variants[e.attr] is None:  # type: ignore[attr-defined]
                    return e.attr, obj
                raise Untranslatable(f"{ast.unparse(e)} is not translated")
            return self._object(getattr(obj, e.attr), ast.unparse(e), expect)
        ml, t = self._expr(e.value, f, scope, None)
        b = base_of(t) if isinstance(t, ColourSet) else None
        if b is not None and b.kind == "record" and e.attr in b.fields:  # type: ignore[attr-defined]
            return f"#{e.attr} {_paren(ml)}", b.fields[e.attr]  # type: ignore[attr-defined]
        if b is not None and b.kind == "union" and e.attr in ("tag", "value"):
            raise Untranslatable("the tag/value of a union value is not translated (use a case in ML)")
        raise Untranslatable(f"the attribute {ast.unparse(e)} is not translated")

    def _resolve(self, e: Any, f: _Fn, scope: dict) -> Any:
        """The Python object a name or dotted name denotes (not a local or variable), or _MISSING."""
        if isinstance(e, ast.Name):
            if e.id in scope:
                return _MISSING
            try:
                return f.lookup(e.id)
            except Untranslatable:
                return _MISSING
        if isinstance(e, ast.Attribute):
            base = self._resolve(e.value, f, scope)
            if base is _MISSING or isinstance(base, ColourSet):
                return _MISSING
            return getattr(base, e.attr, _MISSING)
        return _MISSING

    def _x_Tuple(self, e: ast.Tuple, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        comps = components(expect)
        if kind(expect) == "list":
            el = element(expect)
            items = [self._expr(x, f, scope, el) for x in e.elts]
            return "[" + ", ".join(i[0] for i in items) + "]", expect
        if not e.elts:
            return "()", "unit"
        if comps is not None and len(comps) != len(e.elts):
            comps = None
        items = [self._expr(x, f, scope, comps[i] if comps else None) for i, x in enumerate(e.elts)]
        b = base_of(expect) if isinstance(expect, ColourSet) else None
        if b is not None and b.kind == "record":
            fields = list(b.fields)  # type: ignore[attr-defined]
            return "{" + ", ".join(f"{fl} = {i[0]}" for fl, i in zip(fields, items)) + "}", expect
        t = expect if comps is not None and isinstance(expect, ColourSet) else ("tuple", tuple(i[1] for i in items))
        return "(" + ", ".join(i[0] for i in items) + ")", t

    _x_List = _x_Tuple

    def _x_UnaryOp(self, e: ast.UnaryOp, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        if isinstance(e.op, ast.Not):
            ml, t = self._expr(e.operand, f, scope, "bool")
            self._need_bool(t, "the operand of 'not'")
            return f"not {_paren(ml)}", "bool"
        if isinstance(e.op, ast.USub):
            if isinstance(e.operand, ast.Constant) and isinstance(e.operand.value, (int, float)):
                return self._value(-e.operand.value, expect)
            ml, t = self._expr(e.operand, f, scope, expect)
            if kind(t) not in ("int", "real"):
                raise Untranslatable(f"unary minus of {self._tname(t)}")
            return f"~{_paren(ml)}", t
        if isinstance(e.op, ast.UAdd):
            return self._expr(e.operand, f, scope, expect)
        raise Untranslatable(f"the operator in {ast.unparse(e)} is not translated")

    def _x_BoolOp(self, e: ast.BoolOp, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        op = " andalso " if isinstance(e.op, ast.And) else " orelse "
        parts = []
        for v in e.values:
            ml, t = self._expr(v, f, scope, "bool")
            self._need_bool(t, f"an operand of '{'and' if op == ' andalso ' else 'or'}'")
            parts.append(_paren(ml))
        return op.join(parts), "bool"

    _CMP = {ast.Eq: "=", ast.NotEq: "<>", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">="}

    def _x_Compare(self, e: ast.Compare, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        parts = []
        left = e.left
        left_ml, left_t = self._operand(left, f, scope, None)
        for op, right in zip(e.ops, e.comparators):
            const = self._resolve(right, f, scope) if isinstance(op, (ast.In, ast.NotIn)) else _MISSING
            if isinstance(const, (tuple, list, set, frozenset)) and not isinstance(const, MultiSet):
                try:
                    members = sorted(const, key=repr)
                except TypeError:
                    members = list(const)
                if isinstance(left_t, ColourSet):  # values outside the colour set never equal the left side
                    members = [x for x in members if _member(x, left_t)]
                alts = [self._value(x, left_t) for x in members]
                s = " orelse ".join(f"{_paren(left_ml)} = {_paren(a[0])}" for a in alts) or "false"
                parts.append(f"not ({s})" if isinstance(op, ast.NotIn) else f"({s})")
                left_ml, left_t = None, None  # type: ignore[assignment]
                continue
            if isinstance(op, (ast.In, ast.NotIn)) and isinstance(right, (ast.Tuple, ast.List, ast.Set)):
                alts = [self._operand(x, f, scope, left_t) for x in right.elts]
                s = " orelse ".join(f"{_paren(left_ml)} = {_paren(a[0])}" for a in alts) or "false"
                parts.append(f"not ({s})" if isinstance(op, ast.NotIn) else f"({s})")
                left_ml, left_t = None, None  # type: ignore[assignment]
                continue
            sym = self._CMP.get(type(op))
            if sym is None:
                raise Untranslatable(f"the comparison {ast.unparse(e)} is not translated")
            if left_t is None and isinstance(left, ast.Constant):
                right_ml, right_t = self._operand(right, f, scope, None)
                left_ml, left_t = self._operand(left, f, scope, right_t)
            else:
                right_ml, right_t = self._operand(right, f, scope, left_t)
            kl, kr = kind(left_t), kind(right_t)
            if "real" in (kl, kr) and sym in ("=", "<>"):
                raise Untranslatable("equality of reals is not translated (real is not an SML equality type)")
            if sym not in ("=", "<>"):
                if kl in ("index",) or kr in ("index",):
                    left_ml = self._ord(left_ml, left_t)
                    right_ml = self._ord(right_ml, right_t)
                elif kl not in ("int", "real", "string", None) or kr not in ("int", "real", "string", None):
                    raise Untranslatable(f"the ordering {ast.unparse(e)} of {self._tname(left_t)} is not translated")
                if {kl, kr} == {"int", "real"}:
                    left_ml, right_ml = self._real(left_ml, kl), self._real(right_ml, kr)
            parts.append(f"{_paren(left_ml)} {sym} {_paren(right_ml)}")
            left, left_ml, left_t = right, right_ml, right_t
        return " andalso ".join(parts) if len(parts) == 1 else " andalso ".join(f"({p})" for p in parts), "bool"

    def _ord(self, ml: str, t: Any) -> str:
        if kind(t) == "index":
            b = base_of(t)
            return f"{self.cs_name(t)}.ord({ml}) + {ml_number(b.lo)}"  # type: ignore[attr-defined]
        return ml

    def _real(self, ml: str, k: str | None) -> str:
        return f"Real.fromInt({ml})" if k == "int" else ml

    def _operand(self, e: Any, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        return self._expr(e, f, scope, expect)

    def _x_BinOp(self, e: ast.BinOp, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        op = e.op
        sub_expect = expect if kind(expect) in ("ms", "int", "real", "string", "list") else None
        if isinstance(expect, ColourSet) and isinstance(op, (ast.Add, ast.Sub)) and kind(expect) not in (
                "int", "real", "string"):
            sub_expect = ("ms", expect)  # a multiset sum for a place of this colour set
        a_ml, a_t = self._expr(e.left, f, scope, sub_expect)
        b_ml, b_t = self._expr(e.right, f, scope, a_t if a_t is not None else sub_expect)
        ka, kb = kind(a_t), kind(b_t)
        if isinstance(op, ast.Add):
            if ka == "ms" or kb == "ms":
                return f"{self._as_ms(a_ml, a_t)} ++ {self._as_ms(b_ml, b_t)}", ("ms", _first(element(a_t), element(b_t)))
            if ka == kb == "string":
                return f"{_paren(a_ml)} ^ {_paren(b_ml)}", "string"
            if ka == kb == "list":
                return f"{_paren(a_ml)} @ {_paren(b_ml)}", a_t
        if isinstance(op, ast.Sub) and (ka == "ms" or kb == "ms"):
            return f"{self._as_ms(a_ml, a_t)} -- {self._as_ms(b_ml, b_t)}", ("ms", _first(element(a_t), element(b_t)))
        if isinstance(op, ast.Mult) and (ka == "ms" or kb == "ms"):
            raise Untranslatable("scalar multiplication of a multiset is not translated")
        nums = ("int", "real")
        if ka not in nums or kb not in nums:
            raise Untranslatable(f"{ast.unparse(e)}: the operator on {self._tname(a_t)} and {self._tname(b_t)} "
                                 f"is not translated")
        if isinstance(op, ast.Div):
            return f"{_paren(self._real(a_ml, ka))} / {_paren(self._real(b_ml, kb))}", "real"
        if isinstance(op, (ast.FloorDiv, ast.Mod)):
            if ka != "int" or kb != "int":
                raise Untranslatable(f"{ast.unparse(e)}: // and % are translated for ints only")
            return f"{_paren(a_ml)} {'div' if isinstance(op, ast.FloorDiv) else 'mod'} {_paren(b_ml)}", "int"
        sym = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*"}.get(type(op))
        if sym is None:
            raise Untranslatable(f"the operator in {ast.unparse(e)} is not translated")
        if ka != kb:
            a_ml, b_ml = self._real(a_ml, ka), self._real(b_ml, kb)
            t: Any = "real"
        else:
            t = "int" if ka == "int" else "real"
        return f"{_paren_arith(a_ml, sym, left=True)} {sym} {_paren_arith(b_ml, sym, left=False)}", t

    def _as_ms(self, ml: str, t: Any) -> str:
        if kind(t) == "ms":
            return ml if _atomic(ml) or "`" in ml and " " not in ml else f"({ml})"
        return f"1`{_paren(ml)}"

    def _x_IfExp(self, e: ast.IfExp, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        c_ml, c_t = self._expr(e.test, f, scope, "bool")
        self._need_bool(c_t, "the condition of 'x if c else y'")
        a = self._expr(e.body, f, scope, expect)
        b = self._expr(e.orelse, f, scope, a[1] if kind(a[1]) == "ms" and expect is None else expect)
        return self._if(c_ml, a, b)

    def _if(self, c: str, a: tuple[str, Any], b: tuple[str, Any]) -> tuple[str, Any]:
        (a_ml, a_t), (b_ml, b_t) = a, b
        if (kind(a_t) == "ms") != (kind(b_t) == "ms") and None not in (kind(a_t), kind(b_t)):
            a_ml, b_ml = self._as_ms(a_ml, a_t), self._as_ms(b_ml, b_t)
            a_t = ("ms", element(a_t) if kind(a_t) == "ms" else a_t)
        elif kind(a_t) == "ms" and kind(b_t) is None:
            b_ml = self._as_ms(b_ml, a_t) if not b_ml.startswith("empty") else b_ml
        return f"if {c} then {a_ml} else {b_ml}", a_t if a_t is not None else b_t

    def _x_Subscript(self, e: ast.Subscript, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        ml, t = self._expr(e.value, f, scope, None)
        idx = e.slice
        if isinstance(idx, ast.Constant) and isinstance(idx.value, int) and not isinstance(idx.value, bool):
            i = idx.value
            comps = components(t)
            if comps is not None:
                if i < 0:
                    i += len(comps)
                if not 0 <= i < len(comps):
                    raise Untranslatable(f"{ast.unparse(e)}: index out of range")
                b = base_of(t) if isinstance(t, ColourSet) else None
                if b is not None and b.kind == "record":
                    return f"#{list(b.fields)[i]} {_paren(ml)}", comps[i]  # type: ignore[attr-defined]
                return f"#{i + 1} {_paren(ml)}", comps[i]
            if kind(t) == "list" and i >= 0:
                return f"List.nth({ml}, {i})", element(t)
        if isinstance(idx, ast.Slice) and idx.step is None and kind(t) in ("list", "string"):
            lo = 0 if idx.lower is None else _const_int(idx.lower)
            hi = None if idx.upper is None else _const_int(idx.upper)
            if lo is not None and lo >= 0 and (idx.upper is None or (hi is not None and hi >= lo)):
                # Python clamps a slice to the sequence; List.drop / String.substring raise: clamp first
                x = self._local("s")
                if kind(t) == "string":
                    a = self._local("a")
                    end = "String.size " + x if hi is None else f"Int.min({hi}, String.size {x})"
                    return (f"let val {x} = {ml} val {a} = Int.min({lo}, String.size {x}) in "
                            f"String.substring({x}, {a}, Int.max(0, {end} - {a})) end"), t
                dropped = f"List.drop({x}, Int.min({lo}, length {x}))" if lo else x
                if hi is not None:
                    d = self._local("d")
                    return (f"let val {x} = {ml} val {d} = {dropped} in "
                            f"List.take({d}, Int.min({hi - lo}, length {d})) end"), t
                return f"let val {x} = {ml} in {dropped} end", t
        raise Untranslatable(f"the subscript {ast.unparse(e)} is not translated")

    def _x_JoinedStr(self, e: ast.JoinedStr, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        parts = []
        for v in e.values:
            if isinstance(v, ast.Constant):
                parts.append(ml_string(v.value))
                continue
            if not isinstance(v, ast.FormattedValue) or v.format_spec is not None or v.conversion not in (-1, 115):
                raise Untranslatable(f"the f-string {ast.unparse(e)} with a format is not translated")
            ml, t = self._expr(v.value, f, scope, None)
            k = kind(t)
            if k == "string":
                parts.append(_paren(ml))
            elif k == "int":
                x = ml if _atomic(ml) else self._local("i")
                text = f'(if {x} < 0 then "-" ^ Int.toString (~{x}) else Int.toString {x})'
                parts.append(text if x == ml else f"(let val {x} = {ml} in {text} end)")
            else:
                raise Untranslatable(f"the f-string {ast.unparse(e)} formats {self._tname(t)}, which is not "
                                     f"translated (only ints and strings are)")
        return (" ^ ".join(parts) or '""'), "string"

    def _x_ListComp(self, e: Any, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        if len(e.generators) != 1 or e.generators[0].is_async:
            raise Untranslatable("comprehensions with several 'for' are not translated")
        g = e.generators[0]
        it_ml, it_t = self._iterable(g.iter, f, scope)
        el = element(it_t)
        sc = dict(scope)
        pat = self._bind_target(g.target, el, sc)
        if g.ifs:
            conds = []
            for c in g.ifs:
                c_ml, c_t = self._expr(c, f, sc, "bool")
                self._need_bool(c_t, "the condition of a comprehension")
                conds.append(_paren(c_ml))
            it_ml = f"List.filter (fn {pat} => {' andalso '.join(conds)}) ({it_ml})"
        elt_expect = element(expect) if kind(expect) in ("ms", "list") else (
            expect if isinstance(expect, ColourSet) and kind(expect) != "list" else None)
        body_ml, body_t = self._expr(e.elt, f, sc, elt_expect)
        if body_ml == pat:
            return it_ml, ("list", body_t)
        return f"List.map (fn {pat} => {body_ml}) ({it_ml})", ("list", body_t)

    _x_GeneratorExp = _x_ListComp

    def _iterable(self, e: Any, f: _Fn, scope: dict) -> tuple[str, Any]:
        if isinstance(e, ast.Call):
            fn = self._resolve(e.func, f, scope)
            if fn is range:
                args = [self._expr(a, f, scope, "int") for a in e.args]
                if len(args) == 1:
                    return f"List.tabulate({args[0][0]}, fn i => i)", ("list", "int")
                if len(args) == 2:
                    return (f"List.tabulate({_paren(args[1][0])} - {_paren(args[0][0])}, "
                            f"fn i => i + {_paren(args[0][0])})"), ("list", "int")
        ml, t = self._expr(e, f, scope, None)
        if kind(t) in ("ms", "list"):
            return ml, t
        raise Untranslatable(f"iterating over {ast.unparse(e)} is not translated")

    # -- calls ---------------------------------------------------------------------------
    def _x_Call(self, e: ast.Call, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        # Long by design: one case per built-in CPN ML function family the translator supports.
        if any(isinstance(a, ast.Starred) for a in e.args) or any(k.arg is None for k in e.keywords):
            raise Untranslatable(f"the call {ast.unparse(e)} with *args/**kwargs is not translated")
        # method calls on colour sets: PH.succ(p), PH.all(), U.tag(v)
        if isinstance(e.func, ast.Attribute):
            owner = self._resolve(e.func.value, f, scope)
            if isinstance(owner, ColourSet):
                return self._cs_method(owner, e.func.attr, e, f, scope, expect)
        fn = self._resolve(e.func, f, scope)
        if fn is _MISSING:
            raise Untranslatable(f"the call {ast.unparse(e)} is not translated")
        if isinstance(fn, ColourSet):
            return self._cs_call(fn, e, f, scope)
        if fn is ms:
            el = element(expect) if kind(expect) == "ms" else (expect if isinstance(expect, ColourSet) else None)
            if not e.args:
                return "empty", ("ms", el)
            parts = [self._expr(a, f, scope, el) for a in e.args]
            t = el if el is not None else parts[0][1]
            counts: dict[str, int] = {}
            for p, _ in parts:
                counts[p] = counts.get(p, 0) + 1
            return "++".join(f"{n}`{_paren(p)}" for p, n in counts.items()), ("ms", t)
        if fn is MultiSet:
            if len(e.args) != 1 or e.keywords:
                raise Untranslatable("MultiSet(...) takes one list here")
            arg = e.args[0]
            el = element(expect) if kind(expect) == "ms" else (expect if isinstance(expect, ColourSet) else None)
            if isinstance(arg, ast.Dict):
                parts = []
                for k, v in zip(arg.keys, arg.values):
                    k_ml, _ = self._expr(k, f, scope, el)
                    n_ml, n_t = self._expr(v, f, scope, "int")
                    parts.append(f"{_paren(n_ml)}`{_paren(k_ml)}")
                return ("++".join(parts) or "empty"), ("ms", el)
            ml, t = self._expr(arg, f, scope, ("list", el))
            if kind(t) not in ("list", "ms"):
                raise Untranslatable("MultiSet(...) of something that is not a list")
            return ml, ("ms", element(t))
        if fn in (min, max) and len(e.args) == 2 and not e.keywords:
            a = self._expr(e.args[0], f, scope, None)
            b = self._expr(e.args[1], f, scope, a[1])
            ka, kb = kind(a[1]), kind(b[1])
            if ka == kb == "int":
                return f"Int.{fn.__name__}({a[0]}, {b[0]})", "int"
            if ka in ("int", "real") and kb in ("int", "real"):
                return f"Real.{fn.__name__}({self._real(a[0], ka)}, {self._real(b[0], kb)})", "real"
            raise Untranslatable(f"{fn.__name__} of {self._tname(a[1])} is not translated")
        if fn is abs and len(e.args) == 1:
            a = self._expr(e.args[0], f, scope, None)
            if kind(a[1]) not in ("int", "real"):
                raise Untranslatable("abs of a non-number")
            return f"abs({a[0]})", a[1]
        if fn is len and len(e.args) == 1:
            a = self._expr(e.args[0], f, scope, None)
            if kind(a[1]) == "string":
                return f"String.size({a[0]})", "int"
            if kind(a[1]) in ("list", "ms"):
                return f"length({a[0]})" if kind(a[1]) == "list" else f"size({a[0]})", "int"
            raise Untranslatable(f"len of {self._tname(a[1])} is not translated")
        if fn is int and len(e.args) == 1:
            a = self._expr(e.args[0], f, scope, None)
            k = kind(a[1])
            if k == "int":
                return a
            if k == "index":
                return self._ord(a[0], a[1]), "int"
            if k == "bool":
                return f"(if {a[0]} then 1 else 0)", "int"
            if k == "real":
                return f"Real.trunc({a[0]})", "int"
            raise Untranslatable(f"int() of {self._tname(a[1])} is not translated")
        if fn is float and len(e.args) == 1:
            a = self._expr(e.args[0], f, scope, None)
            if kind(a[1]) in ("int", "real"):
                return self._real(a[0], kind(a[1])), "real"
            raise Untranslatable(f"float() of {self._tname(a[1])} is not translated")
        if fn is bool and len(e.args) == 1:
            a = self._expr(e.args[0], f, scope, "bool")
            self._need_bool(a[1], "bool(...)")
            return a
        if inspect.isfunction(fn) and not e.keywords:
            return self._inline(fn, e, f, scope, expect)
        raise Untranslatable(f"the call {ast.unparse(e)} is not translated")

    def _inline(self, fn: Any, e: ast.Call, f: _Fn, scope: dict, expect: Any) -> tuple[str, Any]:
        """A call of another Python function: its body, with the arguments bound by 'let'."""
        params = list(inspect.signature(fn).parameters.values())
        if any(p.kind not in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in params):
            raise Untranslatable(f"{fn.__qualname__} has *args/keyword-only parameters")
        if len(e.args) > len(params):
            raise Untranslatable(f"{fn.__qualname__} takes {len(params)} arguments")
        inner: dict = {}
        binds = []
        for p, a in zip(params, e.args):
            a_ml, a_t = self._expr(a, f, scope, None)
            if _atomic(a_ml) and " " not in a_ml:
                inner[p.name] = (a_ml, a_t)
            else:
                local = self._local(p.name)
                binds.append(f"val {local} = {a_ml}")
                inner[p.name] = (local, a_t)
        for p in params[len(e.args):]:
            if p.default is p.empty:
                raise Untranslatable(f"{fn.__qualname__}: argument {p.name} missing")
        node, _ = _function_ast(fn)
        ml, t = self._body(node, _Fn(fn), inner, expect)
        if binds:
            return f"let {' '.join(binds)} in {ml} end", t
        return ml, t

    def _cs_call(self, cs: ColourSet, e: ast.Call, f: _Fn, scope: dict) -> tuple[str, Any]:
        b = base_of(cs)
        if b.kind == "index" and len(e.args) == 1 and not e.keywords:
            a = self._expr(e.args[0], f, scope, "int")
            if kind(a[1]) not in ("int", None):
                raise Untranslatable(f"{cs.name}(...) of {self._tname(a[1])}")
            return f"{b.label}({a[0]})", cs  # type: ignore[attr-defined]
        if b.kind == "record":
            fields = b.fields  # type: ignore[attr-defined]
            vals: dict[str, Any] = {}
            if e.args and not e.keywords and len(e.args) == len(fields):
                vals = dict(zip(fields, e.args))
            elif e.keywords and not e.args:
                vals = {k.arg: k.value for k in e.keywords}
            if set(vals) != set(fields):
                raise Untranslatable(f"{ast.unparse(e)}: give every field of record {cs.name}")
            parts = [f"{fl} = {self._expr(vals[fl], f, scope, c)[0]}" for fl, c in fields.items()]
            return "{" + ", ".join(parts) + "}", cs
        raise Untranslatable(f"calling colour set {cs.name} is not translated")

    def _cs_method(self, cs: ColourSet, attr: str, e: ast.Call, f: _Fn, scope: dict, expect: Any
                   ) -> tuple[str, Any]:
        b = base_of(cs)
        name = self.cs_name(cs)
        if attr == "all" and not e.args:
            return f"{name}.all()", ("ms", cs)
        if attr in ("succ", "next", "pred", "prev") and len(e.args) == 1:
            a = self._expr(e.args[0], f, scope, cs)
            if attr in ("succ", "next"):
                return f"{name}.col(({name}.ord({a[0]}) + 1) mod {name}.size())", cs
            return f"{name}.col(({name}.ord({a[0]}) + {name}.size() - 1) mod {name}.size())", cs
        if attr == "ordinal" and len(e.args) == 1:
            a = self._expr(e.args[0], f, scope, cs)
            return f"{name}.ord({a[0]})", "int"
        if b.kind == "union" and attr in b.variants and len(e.args) == 1:  # type: ignore[attr-defined]
            sub = b.variants[attr]  # type: ignore[attr-defined]
            a = self._expr(e.args[0], f, scope, sub)
            return (f"{attr}{a[0]}" if a[0].startswith("(") and _closes_at_end(a[0]) else f"{attr}({a[0]})"), cs
        raise Untranslatable(f"{cs.name}.{attr}(...) is not translated")


def _paren_arith(s: str, op: str, left: bool) -> str:
    """Parenthesise an operand of an arithmetic operator unless that is unneeded."""
    if _atomic(s) or (s.startswith("~") and _atomic(s[1:])):
        return s
    if op in ("+", "-") and left and not any(k in s for k in (" if ", "if ", " andalso ", " orelse ", "let ", " = ",
                                                               " < ", " > ", "::", "++", "^")):
        return s
    return f"({s})"


def _member(x: Any, cs: ColourSet) -> bool:
    try:
        return x in cs
    except Exception:  # noqa: BLE001
        return False


def _const_int(e: Any) -> int | None:
    if isinstance(e, ast.Constant) and isinstance(e.value, int) and not isinstance(e.value, bool):
        return e.value
    return None


def _first(a: Any, b: Any) -> Any:
    return a if a is not None else b


def _returns(body: list) -> bool:
    return bool(body) and isinstance(body[-1], (ast.Return, ast.Raise))


def _guess_cs(v: Any) -> ColourSet | None:
    if isinstance(v, Record):
        return type(v)._cs
    return None
