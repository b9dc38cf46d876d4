"""The global declarations of a .cpn file: colour sets, variables, values,
functions, references -- in the order CPN Tools evaluates them.

Colour sets are read from the structured XML CPN Tools writes for each
``<color>`` (its ``<layout>`` is the text the user typed):

===========================================  ==============================================
CPN ML                                       :mod:`cpn.colours`
===========================================  ==============================================
``unit``, ``bool``, ``int``, ``real``,        ``unit``, ``boolean``, ``integer``, ``real``,
``string``                                    ``string``
``int with a..b``                             ``integer(name, a, b)``
``with a | b | c``                            ``enum`` (values are the names)
``index x with a..b``                         ``index(name, a, b, label="x")``: ``x(i)``
``product A * B``                             ``product`` (tuples)
``record f:A * g:B``                          ``record`` (values print ``{f=..,g=..}``)
``union C:A + D``                             ``union`` (``Variant``; ``C(v)``, ``D``)
``list A [with a..b]``                        ``list_of`` (tuples)
``subset A by f`` / ``with [..]``             ``subset`` (predicate / values)
``A`` (another name)                          ``alias``
``... timed``                                 ``timed=True``
===========================================  ==============================================

A declaration that cannot be read (an unknown colour set, an unsupported
kind) is *poisoned*: the names it declares raise its error when a place or
inscription uses them, so a model whose broken declarations are unused (as
CPN Tools allows) still loads.
"""

from __future__ import annotations

from typing import Any

from .. import colours
from ..colours import ColourSet
from . import runtime
from .document import Declaration
from .errors import CPNToolsError, MLError, Unsupported
from .translate import MLEnv

__all__ = ["declare_all"]

_STANDARD = {"INT": "int", "BOOL": "bool", "STRING": "string", "UNIT": "unit", "REAL": "real", "TIME": "time"}


def declare_all(env: MLEnv, decls: list[Declaration], filename: str) -> list[str]:
    """Run the declarations in order; return the names of the synchronous channels declared."""
    channels: list[str] = []
    for d in decls:
        where = f"{filename}: declaration {_short(d)}"
        if d.kind == "ml":
            env.declare_ml(d.text, where)
        elif d.kind == "color":
            name = d.element.findtext("id") or ""
            try:
                env.define_colour_set(name, _colour_set(env, d, where))
            except CPNToolsError as e:
                env.poison(name, e.located(where, d.text))
        elif d.kind == "var":
            _declare_var(env, d, where)
        elif d.kind == "globref":
            name = d.element.findtext("id") or ""
            text = d.element.findtext("ml") or ""
            try:
                if name in env.overrides:
                    env.used_overrides.add(name)
                    value = env.override_value(name, env.overrides[name], None, text, where)
                else:
                    value = env.evaluate(text, where)
                env.define_value(name, runtime.Ref(value, name))
            except CPNToolsError as e:
                env.poison(name, e.located(where, text))
        elif d.kind == "channel":
            channels.extend(i.text or "" for i in d.element.findall("id"))
        elif d.kind == "use":
            env.warnings.append(f"{where}: 'use {d.text}' (loading an ML file) is ignored")
    return channels


def _short(d: Declaration) -> str:
    text = " ".join(d.text.split())
    if not text and d.kind == "color":
        text = f"colset {d.element.findtext('id')}"
    if not text and d.kind == "var":
        text = f"var {', '.join(i.text or '' for i in d.element.findall('id'))}"
    return repr(text[:70] + ("..." if len(text) > 70 else ""))


def _cs(env: MLEnv, name: str, where: str, text: str) -> ColourSet:
    g = env.names.get(name)
    if g is not None and g.kind == "colset":
        return g.cs  # type: ignore[return-value]
    if g is not None and g.kind == "poison":
        raise CPNToolsError(f"colour set {name} is declared, but its declaration cannot be used: "
                            f"{g.error.message if g.error else '?'}", where, text)
    if name in _STANDARD:
        return _standard(name, _STANDARD[name])
    raise CPNToolsError(f"unknown colour set {name!r}", where, text, text.find(name) if name in text else None)


def _standard(name: str, kind: str) -> ColourSet:
    return {"int": lambda: colours.integer(name), "bool": lambda: colours.boolean(name),
            "string": lambda: colours.string(name), "unit": lambda: colours.unit(name),
            "real": lambda: colours.real(name), "time": lambda: colours.integer(name, 0)}[kind]()


def _ml(env: MLEnv, el: Any, where: str) -> Any:
    text = el.text or "" if el is not None else ""
    return env.evaluate(text, where)


def _colour_set(env: MLEnv, d: Declaration, where: str) -> ColourSet:
    # Long by design: one branch per CPN ML colour-set constructor, in the order of the language reference.
    el = d.element
    name = el.findtext("id") or ""
    timed = el.find("timed") is not None
    text = d.text
    kinds = [c for c in el if c.tag not in ("id", "timed", "layout", "declare")]
    if not kinds:
        raise CPNToolsError(f"colour set {name} has no definition", where, text)
    k = kinds[0]
    tag = k.tag
    if tag == "unit":
        if k.find("with") is not None:
            raise Unsupported("'unit with NAME' colour sets are not supported", where, text)
        return colours.unit(name, timed=timed)
    if tag == "bool":
        if k.find("with") is not None:
            raise Unsupported("'bool with (no, yes)' colour sets are not supported", where, text)
        return colours.boolean(name, timed=timed)
    if tag in ("int", "intinf"):
        w = k.find("with")
        if w is not None:
            lo, hi = [_ml(env, m, where) for m in w.findall("ml")][:2]
            return colours.integer(name, lo, hi, timed=timed)
        return colours.integer(name, timed=timed)
    if tag == "real":
        if k.find("with") is not None:
            raise Unsupported("'real with a..b' colour sets are not supported", where, text)
        return colours.real(name, timed=timed)
    if tag == "time":
        return colours.integer(name, 0, timed=timed)
    if tag == "string":
        if len(k):
            raise Unsupported("restricted string colour sets ('string with ... and ...') are not supported",
                              where, text)
        return colours.string(name, timed=timed)
    if tag == "enum":
        return colours.enum(name, *[i.text or "" for i in k.findall("id")], timed=timed)
    if tag == "index":
        mls = k.findall("ml")
        if len(mls) != 2:
            raise CPNToolsError("an index colour set needs bounds 'with a..b'", where, text)
        lo, hi = _ml(env, mls[0], where), _ml(env, mls[1], where)
        label = k.findtext("id") or name.lower()
        return colours.index(name, lo, hi, label=label, timed=timed)
    if tag == "product":
        comps = [_cs(env, i.text or "", where, text) for i in k.findall("id")]
        return colours.product(name, *comps, timed=timed)
    if tag == "record":
        fields = {}
        for f in k.findall("recordfield"):
            ids = [i.text or "" for i in f.findall("id")]
            fields[ids[0]] = _cs(env, ids[1], where, text)
        return colours.record(name, timed=timed, **fields)
    if tag == "union":
        variants: dict[str, ColourSet | None] = {}
        for f in k.findall("unionfield"):
            tagname = f.findtext("id") or ""
            ty = f.find("type")
            variants[tagname] = _cs(env, ty.findtext("id") or "", where, text) if ty is not None else None
        return colours.union(name, timed=timed, **variants)
    if tag == "list":
        elem = _cs(env, k.findtext("id") or "", where, text)
        w = k.find("with")
        if w is not None:
            lo, hi = [_ml(env, m, where) for m in w.findall("ml")][:2]
            return colours.list_of(name, elem, lo, hi, timed=timed)
        return colours.list_of(name, elem, timed=timed)
    if tag == "subset":
        base = _cs(env, k.findtext("id") or "", where, text)
        by = k.find("by")
        if by is not None:
            fn = _ml(env, by.find("ml"), where)
            if not callable(fn):
                raise MLError("the 'by' of a subset colour set must be a function", where, text)

            def predicate(v: Any, fn: Any = fn) -> bool:
                return bool(fn(v))

            return colours.subset(name, base, predicate=predicate, timed=timed)
        w = k.find("with")
        if w is not None:
            values = _ml(env, w.find("ml"), where)
            return colours.subset(name, base, values=runtime.as_ms(values).distinct(), timed=timed)
        raise CPNToolsError("a subset colour set needs 'by f' or 'with [...]'", where, text)
    if tag == "alias":
        base = _cs(env, k.findtext("id") or "", where, text)
        return colours.alias(name, base, timed=timed or base.timed)
    raise Unsupported(f"colour sets of kind '{tag}' are not supported", where, text)


def _declare_var(env: MLEnv, d: Declaration, where: str) -> None:
    el = d.element
    ty = el.find("type")
    csname = ty.findtext("id") if ty is not None else None
    names = [i.text or "" for i in el.findall("id")]
    try:
        cs = _cs(env, csname or "", where, d.text)
    except CPNToolsError as e:
        for n in names:
            env.poison(n, e.located(where, d.text))
        return
    for n in names:
        env.define_var(n, cs)
