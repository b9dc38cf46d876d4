"""Translating CPN ML into Python, once, at load time.

An :class:`MLEnv` holds the declarations of a model (colour sets, ``val``,
``fun``, ``globref``, ``var``) as Python objects in one namespace; every
inscription is translated into the source of a Python function over that
namespace and compiled once.  The source is kept, so the translation can be
read (:meth:`cpn.cpntools.CPNToolsNet.source`).

The translation follows SML's semantics: functions take one argument (a
tuple for ``f (a, b)``), curried functions return functions, ``if``,
``andalso`` and ``orelse`` are lazy, patterns are matched clause by clause
(``Match`` when none applies), and every binding of a local name gets its
own Python name so that closures see the value bound when they were made.

>>> env = MLEnv()
>>> env.declare_ml("fun fact 0 = 1 | fact n = n * fact (n - 1); val six = fact 3", "declaration")
>>> env.value("six")
6
>>> print(env.sources["fact"])
def fact(_a):
    if _a == 0:
        return 1
    n = _a
    return (n * fact((n - 1)))
"""

# Long by design: the translation of CPN ML expressions and patterns to Python, one case per construct of the language.

from __future__ import annotations

import keyword
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ..colours import ColourSet, Variant
from ..inscriptions import Var
from ..multiset import EMPTY, MultiSet
from . import runtime, syntax as S
from .errors import CPNToolsError, MLError, Unsupported

__all__ = ["MLEnv", "Global", "mangle", "Translation", "Derived"]

PRIME = "\u02b9"  # MODIFIER LETTER PRIME: CPN ML's evt' becomes the Python identifier evtʹ


def mangle(name: str) -> str:
    """A Python identifier for an ML identifier (``x'`` -> ``xʹ``, keywords get ``_``).

    >>> mangle("evt'"), mangle("from"), mangle("n")
    ('evtʹ', 'from_', 'n')
    """
    py = name.replace("'", PRIME).replace(".", "__")
    if keyword.iskeyword(py) or keyword.issoftkeyword(py) or py in ("now", "None", "True", "False"):
        py += "_"
    if py.startswith("_"):
        py = "u" + py
    return py


@dataclass
class Global:
    """What a global ML name denotes."""

    kind: str  # val fun con con0 enum index colset var ref poison
    py: str = ""  # the Python expression that refers to it
    value: Any = None
    time: bool = False  # (transitively) calls time()
    random: bool = False  # (transitively) draws random numbers
    cs: ColourSet | None = None
    error: CPNToolsError | None = None
    tag: str = ""


@dataclass(frozen=True)
class Derived:
    """A CPN variable bound by an ML pattern the engine's patterns cannot
    express (``x::xs`` on an input arc): the arc binds the hidden variable
    *var* to the whole token, and the variable is the Python expression
    *path* of it (``{0}[0]``)."""

    var: Var
    path: str


@dataclass
class Translation:
    """A translated inscription: the Python function, its source and what it uses."""

    fn: Callable
    source: str
    params: tuple[str, ...]
    time: bool
    random: bool


class _Unit:
    """One translation unit (a declaration or an inscription)."""

    def __init__(self, env: "MLEnv", text: str, where: str, variables: Mapping[str, Var] | None) -> None:
        self.env = env
        self.text = text
        self.where = where
        self.variables = variables  # None: not a net inscription (no CPN variables)
        self.used_vars: list[str] = []
        self.time = False
        self.random = False
        self.locals: set[str] = set()
        self.k = 0

    # -- helpers ------------------------------------------------------------
    def err(self, msg: str, node: Any, cls: type = MLError) -> CPNToolsError:
        return cls(msg, text=self.text, pos=getattr(node, "pos", None))

    def fresh(self, base: str) -> str:
        py = mangle(base)
        cand, i = py, 1
        while cand in self.locals or cand in self.env.ns or cand in self.env.names:
            i += 1
            cand = f"{py}_{i}"
        self.locals.add(cand)
        return cand

    def helper(self, prefix: str) -> str:
        self.k += 1
        return f"_{prefix}{self.k}"

    # -- identifiers -----------------------------------------------------------
    def ident(self, name: str, node: Any, scope: dict) -> str:
        if name in scope:
            return scope[name]
        if self.variables is not None and name in self.variables:
            v = self.variables[name]
            py = v.var.name if isinstance(v, Derived) else v.name
            if py not in self.used_vars:
                self.used_vars.append(py)
            return v.path.format(py) if isinstance(v, Derived) else py
        g = self.env.names.get(name)
        if g is not None:
            return self.use_global(name, g, node)
        special = {"true": "True", "false": "False", "nil": "()", "empty": "_EMPTY"}
        if name in special:
            return special[name]
        if name == "time":
            self.time = True
            return "_time"
        return self.library(name, node)

    def use_global(self, name: str, g: Global, node: Any) -> str:
        if g.kind == "poison":
            err = g.error
            raise MLError(
                f"{name!r} is declared, but its declaration cannot be used: {err.message if err else '?'}"
                + (f" ({err.where})" if err is not None and err.where else ""),
                text=self.text, pos=getattr(node, "pos", None),
            )
        if g.kind == "var":
            raise self.err(f"{name!r} is a CPN variable (var); it can be used only in net inscriptions", node)
        if g.kind == "colset":
            raise self.err(f"{name!r} is a colour set, not a value; did you mean {name}.all()?", node)
        self.time |= g.time
        self.random |= g.random
        return g.py

    def library(self, name: str, node: Any) -> str:
        if "." in name:
            struct, _, member = name.rpartition(".")
            g = self.env.names.get(struct)
            if g is not None and g.kind == "colset":
                if member not in runtime.CSOps.FUNCTIONS:
                    what = ("file I/O" if member.startswith(("input", "output")) else "a colour set function")
                    raise self.err(f"{name}: {what} '{member}' is not supported", node, Unsupported)
                if member == "ran":
                    self.random = True
                return f"{self.env.ops_name(struct)}.{member}"
            if g is not None and g.kind == "val" and callable(getattr(g.value, member, None)):
                return f"{g.py}.{member}"  # a monitor's statistics: Mon.count()
            for s, feature in runtime.UNSUPPORTED_STRUCTURES.items():
                if name.startswith(s + "."):
                    raise self.err(f"{name}: {feature} is not supported", node, Unsupported)
        if name in runtime.UNSUPPORTED_FUNCTIONS:
            raise self.err(f"{name}: {runtime.UNSUPPORTED_FUNCTIONS[name]} is not supported", node, Unsupported)
        if name in runtime.LIBRARY:
            if name in runtime.RANDOM_FUNCTIONS:
                self.random = True
            return self.env.lib_name(name)
        if self.variables is None and name in self.env.var_names:
            raise self.err(f"{name!r} is a CPN variable (var); it can be used only in net inscriptions", node)
        raise self.err(f"unknown identifier {name!r}", node)

    def constructor(self, name: str, scope: dict) -> Global | None:
        """The constructor (enum constant, union constructor, index) *name* denotes, if any."""
        if name in scope or (self.variables is not None and name in self.variables):
            return None
        g = self.env.names.get(name)
        if g is not None and g.kind in ("enum", "con", "con0", "index"):
            return g
        return None

    # -- expressions ---------------------------------------------------------
    def expr(self, e: Any, scope: dict, hoist: list) -> str:
        m = getattr(self, "x_" + type(e).__name__, None)
        if m is None:
            raise self.err(f"{type(e).__name__} is not supported here", e, Unsupported)
        return m(e, scope, hoist)

    def x_Const(self, e: S.Const, scope: dict, hoist: list) -> str:
        return repr(e.value)

    def x_Id(self, e: S.Id, scope: dict, hoist: list) -> str:
        fmt = self._BINOPS.get(e.name)
        if fmt is not None and e.name not in ("andalso", "orelse") and e.name not in scope \
                and e.name not in self.env.names:
            return "(lambda _p: " + fmt.format("_p[0]", "_p[1]") + ")"  # op +
        return self.ident(e.name, e, scope)

    def x_Tuple(self, e: S.Tuple, scope: dict, hoist: list) -> str:
        return "(" + "".join(self.expr(i, scope, hoist) + ", " for i in e.items) + ")"

    def x_ListE(self, e: S.ListE, scope: dict, hoist: list) -> str:
        return self.x_Tuple(e, scope, hoist)  # type: ignore[arg-type]

    def x_Record(self, e: S.Record, scope: dict, hoist: list) -> str:
        labels = [k for k, _ in e.fields]
        cs = self.env.record_for(labels, exact=True)
        if cs is None:
            raise self.err(f"the record {{{', '.join(labels)}}} matches no record colour set", e)
        vals = dict(e.fields)
        items = "".join(self.expr(vals[f], scope, hoist) + ", " for f in cs.fields)  # type: ignore[attr-defined]
        return f"{self.env.record_name(cs)}(({items}))"

    def x_Select(self, e: S.Select, scope: dict, hoist: list) -> str:
        return self.env.selector_name(e.label)

    def x_Typed(self, e: S.Typed, scope: dict, hoist: list) -> str:
        return self.expr(e.expr, scope, hoist)

    def x_If(self, e: S.If, scope: dict, hoist: list) -> str:
        c = self.expr(e.cond, scope, hoist)
        a = self.expr(e.then, scope, hoist)
        b = self.expr(e.other, scope, hoist)
        return f"({a} if {c} else {b})"

    def x_Seq(self, e: S.Seq, scope: dict, hoist: list) -> str:
        return "_seq(" + ", ".join(self.expr(i, scope, hoist) for i in e.items) + ")"

    def x_Raise(self, e: S.Raise, scope: dict, hoist: list) -> str:
        return f"_raise({self.expr(e.expr, scope, hoist)})"

    def x_App(self, e: S.App, scope: dict, hoist: list) -> str:
        f = e.fn
        if isinstance(f, S.Select):
            return f"{self.env.selector_name(f.label)}({self.expr(e.arg, scope, hoist)})"
        if isinstance(f, S.Id):
            g = self.constructor(f.name, scope)
            if g is not None:
                arg = self.expr(e.arg, scope, hoist)
                if g.kind == "con":
                    return f"_Variant({g.tag!r}, {arg})"
                if g.kind == "index":
                    return f"{g.py}({arg})"
                raise self.err(f"{f.name!r} is a constant; it takes no argument", f)
            if f.name not in scope and (self.variables is None or f.name not in self.variables) \
                    and f.name not in self.env.names:
                simple = {"not": "(not {})", "~": "(-{})"}
                if f.name in simple:
                    return simple[f.name].format(self.expr(e.arg, scope, hoist))
                if f.name == "time":
                    self.time = True
                    return "_time(())"
        fn = self.expr(f, scope, hoist)
        return f"{fn}({self.expr(e.arg, scope, hoist)})"

    _BINOPS = {
        "+": "({} + {})", "-": "({} - {})", "*": "({} * {})", "^": "({} + {})", "^^": "({} + {})",
        "@": "({} + {})", "=": "({} == {})", "<>": "({} != {})", "<": "({} < {})", ">": "({} > {})",
        "<=": "({} <= {})", ">=": "({} >= {})", "andalso": "({} and {})", "orelse": "({} or {})",
        "::": "(({},) + {})", "/": "_real_div({}, {})", "div": "_int_div({}, {})", "mod": "_int_mod({}, {})",
        "`": "_ms_n({}, {})", "++": "_ms_add({}, {})", "--": "_ms_sub({}, {})", "+++": "_tms_add({}, {})",
        "@+": "_delay({}, {})", "@++": "_delay({}, {})", ":=": "_assign({}, {})", "o": "_compose({}, {})",
        "before": "_before({}, {})",
    }

    def x_Infix(self, e: S.Infix, scope: dict, hoist: list) -> str:
        fmt = self._BINOPS.get(e.op)
        if fmt is None:
            raise MLError(f"operator {e.op!r} is not supported", text=self.text, pos=e.op_pos)
        a = self.expr(e.left, scope, hoist)
        b = self.expr(e.right, scope, hoist)
        return fmt.format(a, b)

    def x_Fn(self, e: S.Fn, scope: dict, hoist: list) -> str:
        if len(e.rules) == 1:
            p, body = e.rules[0]
            if isinstance(p, S.PVar) and self.constructor(p.name, scope) is None:
                inner: list = []
                sc = dict(scope)
                sc[p.name] = self.fresh(p.name)
                b = self.expr(body, sc, inner)
                if not inner:
                    return f"(lambda {sc[p.name]}: {b})"
        name = self.helper("fn")
        hoist.extend(self.rules_def(name, ["_a" + name], [([p], b) for p, b in e.rules], scope, "Match"))
        return name

    def x_Case(self, e: S.Case, scope: dict, hoist: list) -> str:
        subj = self.expr(e.subject, scope, hoist)
        name = self.helper("case")
        hoist.extend(self.rules_def(name, ["_s" + name], [([p], b) for p, b in e.rules], scope, "Match"))
        return f"{name}({subj})"

    def x_Let(self, e: S.Let, scope: dict, hoist: list) -> str:
        name = self.helper("let")
        body: list = []
        sc = dict(scope)
        for d in e.decs:
            self.local_dec(d, sc, body)
        r = self.expr(e.body, sc, body)
        body.append(f"return {r}")
        hoist.append(f"def {name}():")
        hoist.extend("    " + ln for ln in body)
        return f"{name}()"

    def x_Handle(self, e: S.Handle, scope: dict, hoist: list) -> str:
        name = self.helper("handle")
        body: list = []
        r = self.expr(e.expr, scope, body)
        lines = [f"def {name}():", "    try:"]
        lines += ["        " + ln for ln in body]
        lines += [f"        return {r}", "    except _CPNError:", "        raise", "    except Exception as _exn:"]
        handler: list = []
        for p, b in e.rules:
            if isinstance(p, S.PWild) or (isinstance(p, S.PVar) and self.constructor(p.name, scope) is None):
                sc = dict(scope)
                if isinstance(p, S.PVar):
                    sc[p.name] = self.fresh(p.name)
                    handler.append(f"{sc[p.name]} = _exn")
                inner: list = []
                rb = self.expr(b, sc, inner)
                handler += inner + [f"return {rb}"]
                break
            raise self.err("only '_' and variable patterns are supported in 'handle'", p, Unsupported)
        else:
            handler.append("raise")
        lines += ["        " + ln for ln in handler]
        hoist.extend(lines)
        return f"{name}()"

    # -- declarations inside let ------------------------------------------------
    def local_dec(self, d: Any, scope: dict, body: list) -> None:
        if isinstance(d, S.ValDec):
            v = self.expr(d.expr, scope, body)
            tmp = self.helper("v")
            body.append(f"{tmp} = {v}")
            sc = dict(scope)
            conds, binds = self.pattern(d.pat, tmp, sc)
            if conds:
                body.append(f"if not ({' and '.join(conds)}): raise _MLRuntimeError('Bind', {self.text[d.pos:d.end][:60]!r})")
            body.extend(binds)
            scope.update(sc)
        elif isinstance(d, S.FunDec):
            scope[d.name] = self.fresh(d.name)
            body.extend(self.fun_def(d, scope[d.name], scope))
        else:  # pragma: no cover - the parser only makes these two
            raise self.err("unsupported declaration", d, Unsupported)

    def fun_def(self, d: S.FunDec, pyname: str, scope: dict) -> list:
        arity = len(d.clauses[0].args)
        args = [("_a" if arity == 1 else f"_a{i + 1}") for i in range(arity)]
        rules = [(c.args, c.body) for c in d.clauses]
        if arity == 1:
            return self.rules_def(pyname, args, rules, scope, "Match", label=d.name)
        # curried: def f(_a1): def _f2(_a2): ... return _f2
        inner = self.rules_def(f"{pyname}_{arity}", args[arity - 1:], rules, scope, "Match", label=d.name,
                               all_subjects=args)
        for i in range(arity - 1, 0, -1):
            inner = [f"def {pyname if i == 1 else f'{pyname}_{i}'}({args[i - 1]}):"] + [
                "    " + ln for ln in inner] + [f"    return {pyname}_{i + 1}"]
        return inner

    def rules_def(self, name: str, params: list, rules: list, scope: dict, exn: str, label: str = "",
                  all_subjects: list | None = None) -> list:
        """``def name(params):`` trying each rule ``(patterns, body)`` in turn."""
        subjects = all_subjects or params
        lines = [f"def {name}({', '.join(params)}):"]
        for pats, body in rules:
            sc = dict(scope)
            conds: list = []
            binds: list = []
            for p, s in zip(pats, subjects):
                c, b = self.pattern(p, s, sc)
                conds += c
                binds += b
            inner: list = []
            r = self.expr(body, sc, inner)
            block = binds + inner + [f"return {r}"]
            if conds:
                lines.append(f"    if {' and '.join(conds)}:")
                lines.extend("        " + ln for ln in block)
            else:
                lines.extend("    " + ln for ln in block)
                return lines
        lines.append(f"    raise _MLRuntimeError({exn!r}, {('no clause of ' + label + ' matches') if label else 'no rule matches'!r})")
        return lines

    # -- patterns ------------------------------------------------------------------
    def pattern(self, p: Any, subj: str, scope: dict, cs_hint: ColourSet | None = None) -> tuple[list, list]:
        """(conditions, bindings) for matching *p* against the Python expression *subj*;
        new variables are added to *scope*."""
        # Long by design: one case per CPN ML pattern form.
        if isinstance(p, S.PWild):
            return [], []
        if isinstance(p, S.PConst):
            return [f"{subj} == {p.value!r}"], []
        if isinstance(p, S.PVar):
            g = self.constructor(p.name, scope)
            if g is not None:
                if g.kind == "enum":
                    return [f"{subj} == {g.value!r}"], []
                if g.kind == "con0":
                    return [f"{subj}[0] == {g.tag!r}"], []
                raise self.err(f"constructor {p.name!r} needs an argument in this pattern", p)
            if p.name in ("true", "false") and p.name not in self.env.names:
                return [f"{subj} is {p.name == 'true'}"], []
            if p.name == "nil" and p.name not in self.env.names:
                return [f"{subj} == ()"], []
            if p.name == "NONE" and p.name not in self.env.names:
                return [f"{subj}[0] == 'NONE'"], []
            py = self.fresh(p.name)
            scope[p.name] = py
            return [], [f"{py} = {subj}"]
        if isinstance(p, S.PTyped):
            hint = None
            if isinstance(p.type, S.TName):
                g = self.env.names.get(p.type.name)
                hint = g.cs if g is not None and g.kind == "colset" else None
            return self.pattern(p.pat, subj, scope, hint)
        if isinstance(p, S.PAs):
            py = self.fresh(p.name)
            scope[p.name] = py
            c, b = self.pattern(p.pat, subj, scope, cs_hint)
            return c, [f"{py} = {subj}"] + b
        if isinstance(p, S.PTuple):
            conds: list = []
            binds: list = []
            comps = _components(cs_hint)
            for i, item in enumerate(p.items):
                c, b = self.pattern(item, f"{subj}[{i}]", scope, comps[i] if comps and i < len(comps) else None)
                conds += c
                binds += b
            return conds, binds
        if isinstance(p, S.PList):
            conds = [f"_len({subj}) == {len(p.items)}"]
            binds = []
            for i, item in enumerate(p.items):
                c, b = self.pattern(item, f"{subj}[{i}]", scope)
                conds += c
                binds += b
            return conds, binds
        if isinstance(p, S.PCons):
            ch, bh = self.pattern(p.head, f"{subj}[0]", scope)
            ct, bt = self.pattern(p.tail, f"{subj}[1:]", scope)
            return [f"_len({subj}) > 0"] + ch + ct, bh + bt
        if isinstance(p, S.PRecord):
            labels = [k for k, _ in p.fields]
            cs = cs_hint if cs_hint is not None and hasattr(cs_hint, "fields") else self.env.record_for(
                labels, exact=not p.ellipsis)
            if cs is None:
                raise self.err(f"the record pattern {{{', '.join(labels)}{', ...' if p.ellipsis else ''}}} "
                               f"matches no record colour set (or several: annotate its type)", p)
            order = list(cs.fields)  # type: ignore[attr-defined]
            conds, binds = [], []
            for lab, item in p.fields:
                if lab not in order:
                    raise self.err(f"record colour set {cs.name} has no field {lab!r}", p)
                c, b = self.pattern(item, f"{subj}[{order.index(lab)}]", scope, cs.fields[lab])  # type: ignore[attr-defined]
                conds += c
                binds += b
            return conds, binds
        if isinstance(p, S.PCon):
            g = self.constructor(p.name, scope)
            if g is None and p.name == "SOME" and p.name not in self.env.names:
                c, b = self.pattern(p.arg, f"{subj}[1]", scope)
                return [f"{subj}[0] == 'SOME'"] + c, b
            if g is None:
                raise self.err(f"{p.name!r} is not a constructor (a union constructor or an index)", p)
            if g.kind == "con":
                c, b = self.pattern(p.arg, f"{subj}[1]", scope, g.cs)
                return [f"{subj}[0] == {g.tag!r}"] + c, b
            if g.kind == "index":
                c, b = self.pattern(p.arg, f"_int({subj})", scope)
                return c, b
            raise self.err(f"constructor {p.name!r} takes no argument", p)
        if isinstance(p, S.PTime):
            raise self.err("timestamp patterns (x@t) are not supported", p, Unsupported)
        raise self.err(f"unsupported pattern {type(p).__name__}", p, Unsupported)  # pragma: no cover


def _components(cs: ColourSet | None) -> tuple | None:
    while cs is not None and hasattr(cs, "base") and not hasattr(cs, "components"):
        cs = cs.base  # type: ignore[attr-defined]
    return getattr(cs, "components", None)


def _compose(f: Callable, g: Callable) -> Callable:
    return lambda x: f(g(x))


def _seq(*xs: Any) -> Any:
    return xs[-1]


def _raise(x: Any) -> Any:
    if isinstance(x, tuple) and len(x) == 2 and isinstance(x[0], str):
        raise runtime.MLRuntimeError(x[0], str(x[1]), x)
    raise runtime.MLRuntimeError(str(x), "", x)


class MLEnv:
    """The ML world of one model: declarations as Python objects, and the
    translator for its inscriptions."""

    def __init__(self, overrides: Mapping[str, Any] | None = None, filename: str = "<cpn ml>") -> None:
        from ..errors import CPNError

        self.filename = filename
        self.names: dict[str, Global] = {}
        self.var_names: dict[str, Var] = {}
        self.colour_sets: dict[str, ColourSet] = {}
        self.records: list[ColourSet] = []
        self.sources: dict[str, str] = {}
        self.overrides = dict(overrides or {})
        self.used_overrides: set[str] = set()
        self.warnings: list[str] = []
        self.ns: dict[str, Any] = {
            "__builtins__": {"len": len, "int": int, "isinstance": isinstance, "tuple": tuple, "Exception": Exception},
            "_EMPTY": EMPTY, "_MultiSet": MultiSet, "_Variant": Variant, "_len": len, "_int": int,
            "_ms_n": runtime.ms_n, "_ms_add": runtime.ms_add, "_ms_sub": runtime.ms_sub,
            "_tms_add": runtime.tms_add, "_delay": runtime.delay, "_assign": runtime._assign,
            "_real_div": runtime._real_div, "_int_div": runtime._int_div, "_int_mod": runtime._int_mod,
            "_compose": _compose, "_seq": _seq, "_raise": _raise, "_before": lambda a, b: a,
            "_time": runtime.current_time, "_set_now": runtime.set_now, "_arc_value": runtime.arc_value,
            "_MLRuntimeError": runtime.MLRuntimeError, "_CPNError": CPNError,
        }
        self._n = 0

    # -- names in the namespace ------------------------------------------------
    def lib_name(self, name: str) -> str:
        py = "_lib_" + name.replace(".", "_").replace("!", "deref").replace("~", "neg")
        if py not in self.ns:
            self.ns[py] = runtime.LIBRARY[name]
        return py

    def ops_name(self, csname: str) -> str:
        return "_ops_" + mangle(csname)

    def record_name(self, cs: ColourSet) -> str:
        py = "_rec_" + mangle(cs.name)
        self.ns[py] = cs._type  # type: ignore[attr-defined]
        return py

    def selector_name(self, label: str) -> str:
        py = "_sel_" + mangle(label)
        if py not in self.ns:
            records = self.records

            def select(r: Any, label: str = label) -> Any:
                if label.isdigit() and isinstance(r, tuple) and not hasattr(type(r), "_fields"):
                    try:  # #1 (a, b): a tuple's component
                        return r[int(label) - 1]
                    except IndexError:
                        raise runtime.MLRuntimeError("Type", f"#{label} applied to {r!r}") from None
                fields = getattr(type(r), "_fields", None)
                if fields is None:
                    for cs in records:
                        if label in cs.fields and len(cs.fields) == len(r):  # type: ignore[attr-defined]
                            fields = tuple(cs.fields)  # type: ignore[attr-defined]
                            break
                    else:
                        raise runtime.MLRuntimeError("Type", f"#{label} applied to {r!r}, which is no record")
                try:
                    return r[fields.index(label)]
                except ValueError:
                    raise runtime.MLRuntimeError("Type", f"record {r!r} has no field {label!r}") from None

            self.ns[py] = select
        return py

    def record_for(self, labels: list[str], exact: bool = True) -> ColourSet | None:
        want = set(labels)
        found = [cs for cs in self.records
                 if (set(cs.fields) == want if exact else want <= set(cs.fields))]  # type: ignore[attr-defined]
        # the latest declaration wins (SML shadowing); several differing ones are ambiguous
        if not found:
            return None
        if len({tuple(cs.fields) for cs in found}) > 1 and not exact:  # type: ignore[attr-defined]
            return None
        return found[-1]

    # -- defining globals --------------------------------------------------------
    def define(self, name: str, g: Global) -> None:
        self.names[name] = g

    def define_value(self, name: str, value: Any, time: bool = False, random: bool = False) -> None:
        py = mangle(name)
        self.ns[py] = value
        self.define(name, Global("fun" if callable(value) else "val", py, value, time, random))

    def define_colour_set(self, name: str, cs: ColourSet) -> None:
        self.colour_sets[name] = cs
        py = "_cs_" + mangle(name)
        self.ns[py] = cs
        self.ns[self.ops_name(name)] = runtime.CSOps(cs)
        self.define(name, Global("colset", py, cs, cs=cs))
        base = cs
        while getattr(base, "kind", "") == "alias":
            base = base.base  # type: ignore[attr-defined]
        kind = base.kind
        if kind == "enum" and base is cs:
            for v in base.values:  # type: ignore[attr-defined]
                self.define(v, Global("enum", repr(v), v, cs=cs))
        elif kind == "union" and base is cs:
            for tag, vcs in base.variants.items():  # type: ignore[attr-defined]
                if vcs is None:
                    pyv = "_con0_" + mangle(tag)
                    self.ns[pyv] = Variant(tag)
                    self.define(tag, Global("con0", pyv, Variant(tag), cs=cs, tag=tag))
                else:
                    pyc = "_con_" + mangle(tag)
                    self.ns[pyc] = lambda v, tag=tag: Variant(tag, v)
                    self.define(tag, Global("con", pyc, None, cs=vcs, tag=tag))
        elif kind == "index" and base is cs:
            self.define(base.label, Global("index", py, cs, cs=cs))  # type: ignore[attr-defined]
        elif kind == "record" and base is cs:
            self.records.append(cs)

    def define_var(self, name: str, cs: ColourSet) -> Var:
        v = Var(mangle(name), cs)
        self.var_names[name] = v
        self.define(name, Global("var", v.name, v, cs=cs))
        return v

    def poison(self, name: str, error: CPNToolsError) -> None:
        self.define(name, Global("poison", error=error))

    def value(self, name: str) -> Any:
        g = self.names[name]
        if g.kind == "poison":
            raise g.error  # type: ignore[misc]
        return g.value

    # -- compiling -------------------------------------------------------------------
    def _exec(self, source: str, label: str) -> dict:
        self._n += 1
        local: dict = {}
        code = compile(source, f"<{label if label.startswith(self.filename) else self.filename + ': ' + label}>", "exec")
        exec(code, self.ns, local)
        return local

    def declare_ml(self, text: str, where: str) -> None:
        """Translate and run the ``val``/``fun`` declarations of *text* (a
        ``<ml>`` block).  A declaration that fails is *poisoned*: an
        inscription that uses it gets its error; one that does not, loads."""
        try:
            decs = S.parse_declarations(text)
        except CPNToolsError as e:
            import re

            err = e.located(where, text)
            names = re.findall(r"(?:^|;|\n)\s*(?:val|fun)\s+(?:rec\s+)?([A-Za-z][\w']*)", text)
            if not names:
                raise err from None
            for n in names:  # as CPN Tools: an error only where the declaration is used
                self.poison(n, err)
            self.warnings.append(str(err))
            return
        i = 0
        while i < len(decs):
            d = decs[i]
            group = [d]
            if isinstance(d, S.FunDec) and len(d.group) > 1:
                group = [x for x in decs[i:i + len(d.group)]]
            i += len(group)
            try:
                if isinstance(d, S.FunDec):
                    self._declare_funs(group, text, where)
                else:
                    self._declare_val(d, text, where)
            except CPNToolsError as e:
                err = e.located(where, text)
                names = [g.name for g in group if isinstance(g, S.FunDec)] or _pattern_names(d.pat)
                for n in names:
                    self.poison(n, err)
                if not names:
                    self.warnings.append(f"{where}: declaration skipped: {err.message}")

    def _declare_funs(self, group: list, text: str, where: str) -> None:
        unit = _Unit(self, text, where, None)
        for d in group:
            self.define(d.name, Global("fun", mangle(d.name)))
        lines: list = []
        for d in group:
            lines += unit.fun_def(d, mangle(d.name), {})
        src = "\n".join(lines)
        try:
            local = self._exec(src, f"fun {group[0].name}")
        except SyntaxError as e:  # pragma: no cover - a translator bug
            raise MLError(f"internal error: the translation does not compile: {e}\n{src}", where, text) from None
        for d in group:
            py = mangle(d.name)
            self.ns[py] = local[py]
            self.names[d.name] = Global("fun", py, local[py], unit.time, unit.random)
            self.sources[d.name] = src

    def _declare_val(self, d: S.ValDec, text: str, where: str) -> None:
        name = d.name
        if name is not None and name in self.overrides:
            self.used_overrides.add(name)
            value = self.override_value(name, self.overrides[name], d, text, where)
            self.define_value(name, value)
            self.sources[name] = f"{mangle(name)} = {value!r}  # --param {name}"
            return
        unit = _Unit(self, text, where, None)
        body: list = []
        scope: dict = {}
        r = unit.expr(d.expr, {}, body)
        body.append(f"_r = {r}")
        conds, binds = unit.pattern(d.pat, "_r", scope)
        if conds:
            body.append(f"if not ({' and '.join(conds)}): raise _MLRuntimeError('Bind', 'val pattern')")
        body += binds
        body.append("return {" + ", ".join(f"{k!r}: {v}" for k, v in scope.items()) + "}")
        src = "def _val():\n" + "\n".join("    " + ln for ln in body)
        local = self._exec(src, f"val {name or '...'}")
        values = self.run(local["_val"], (), text, where, d)
        for k, v in values.items():
            self.define_value(k, v, unit.time and callable(v), unit.random and callable(v))
            self.sources[k] = src

    def override_value(self, name: str, value: Any, d: Any, text: str, where: str) -> Any:
        """A ``--param`` value for ``val name``: a Python value, or CPN ML text."""
        if isinstance(value, str):
            try:
                unit = _Unit(self, value, f"--param {name}", None)
                e = S.parse_expression(value)
                body: list = []
                r = unit.expr(e, {}, body)
                src = "def _val():\n" + "\n".join("    " + ln for ln in body + [f"return {r}"])
                return self.run(self._exec(src, f"--param {name}")["_val"], (), value, f"--param {name}", e)
            except CPNToolsError:
                return value  # a plain string value
        if isinstance(value, list):
            return tuple(value)
        return value

    def run(self, fn: Callable, args: tuple, text: str, where: str, node: Any) -> Any:
        """Call translated code at load time; ML failures become :class:`MLError`."""
        from ..errors import CPNError

        try:
            return fn(*args)
        except runtime.RandomDraw:
            import random

            from .. import randomness

            with randomness.random_source(random.Random(0)):
                return fn(*args)
        except CPNError as e:
            raise MLError(f"evaluating it failed: {e}", text=text, pos=getattr(node, "pos", None)) from None
        except (runtime.MLRuntimeError, ArithmeticError, TypeError, ValueError, IndexError, KeyError,
                RecursionError, AttributeError) as e:
            raise MLError(f"evaluating it failed: {type(e).__name__}: {e}", text=text,
                          pos=getattr(node, "pos", None)) from None

    def evaluate(self, text: str, where: str, node: Any | None = None) -> Any:
        """Evaluate a closed ML expression now (initial markings, priorities, colour set bounds)."""
        try:
            e = node if node is not None else S.parse_expression(text)
            unit = _Unit(self, text, where, None)
            body: list = []
            r = unit.expr(e, {}, body)
            src = "def _eval():\n" + "\n".join("    " + ln for ln in body + [f"return {r}"])
            return self.run(self._exec(src, where)["_eval"], (), text, where, e)
        except CPNToolsError as err:
            raise err.located(where, text) from None

    def function(self, text: str, where: str, node: Any, variables: Mapping[str, Var], wrap: str = "",
                 extra_params: tuple[str, ...] = ()) -> Translation:
        """The Python function of an inscription: its parameters are the CPN
        variables it uses (and ``now`` when it needs the model time)."""
        try:
            unit = _Unit(self, text, where, variables)
            for p in extra_params:
                unit.locals.add(p)
            body: list = []
            r = unit.expr(node, {}, body)
            if wrap:
                r = wrap.format(r)
            params = list(unit.used_vars) + [p for p in extra_params if p not in unit.used_vars]
            if unit.time:
                params.append("now")
                body.insert(0, "_set_now(now)")
            self._n += 1
            fname = f"_ins{self._n}"
            src = f"def {fname}({', '.join(params)}):\n" + "\n".join("    " + ln for ln in body + [f"return {r}"])
            fn = self._exec(src, where)[fname]
        except CPNToolsError as err:
            raise err.located(where, text) from None
        # the ML it was translated from, for the .cpn writer (cpn.cpntools.writer)
        fn.__cpn_ml__ = text[node.pos:node.end] if node.end > node.pos else text
        return Translation(fn, src, tuple(params), unit.time, unit.random)


def _pattern_names(p: Any) -> list[str]:
    out: list[str] = []

    def go(q: Any) -> None:
        if isinstance(q, S.PVar):
            out.append(q.name)
        elif isinstance(q, (S.PTuple, S.PList)):
            for i in q.items:
                go(i)
        elif isinstance(q, S.PTyped):
            go(q.pat)
        elif isinstance(q, S.PAs):
            out.append(q.name)
            go(q.pat)
        elif isinstance(q, S.PRecord):
            for _, i in q.fields:
                go(i)
        elif isinstance(q, S.PCon):
            go(q.arg)
        elif isinstance(q, S.PCons):
            go(q.head)
            go(q.tail)

    go(p)
    return out
