"""Writing nets as PNML: P/T nets (``ptnet``) and symmetric nets (``symmetricnet``).

A net can be written as a **P/T net** when every place has a unit colour set,
every arc inscription is a constant number of ``()`` tokens and no
transition has a guard.  It can be written as a **symmetric net** when every
colour set is one PNML can express (unit, bool, enumerations, index and
finite integer ranges, products of those) and every inscription and guard
is a pattern (variables, constants, tuples, ``k * pattern``, sums, constant
multisets) or a callable made by the PNML reader (which keeps its term).
Code segments, time, inhibitor and reset arcs, priorities and arbitrary
Python callables have no PNML form and raise :class:`PNMLError`.

``kind="auto"`` writes a P/T net when possible, else a symmetric net.

>>> import cpn
>>> PH = cpn.colours.index("PH", 1, 3)
>>> p = cpn.var("p", PH)
>>> top = cpn.Module("Ring")
>>> a = top.place("A", PH, init=PH.all())
>>> t = top.transition("T")
>>> _ = top.arc(a, t, p); _ = top.arc(t, a, p)
>>> text = dumps(cpn.Net(top))
>>> 'symmetricnet' in text and '<cyclicenumeration>' in text
True
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from typing import IO, Any

from ..colours import ColourSet
from ..inscriptions import P_NORMAL, Const, Copies, Sum, Tuple, Var, as_pattern, term_list
from ..module import Module
from ..multiset import MultiSet
from ..net import Net
from .errors import PNMLError
from .terms import (
    Add,
    All,
    And,
    BoolConst,
    Cmp,
    ConstT,
    Empty,
    Not,
    NumberOf,
    Or,
    Sub,
    Succ,
    Term,
    TupleT,
    VarT,
)

__all__ = ["dump", "dumps", "can_write_pt"]

NS = "http://www.pnml.org/version-2009/grammar/pnml"
TYPES = {
    "pt": "http://www.pnml.org/version-2009/grammar/ptnet",
    "symmetric": "http://www.pnml.org/version-2009/grammar/symmetricnet",
}


def _as_net(net: Net | Module) -> Net:
    if isinstance(net, Module):
        return Net(net)
    if not isinstance(net, Net):
        raise PNMLError(f"expected a cpn.Net or cpn.Module to write, got {type(net).__name__}")
    return net


def _kind(cs: ColourSet) -> str:
    return getattr(cs, "kind", "")


def _base(cs: ColourSet) -> ColourSet:
    while _kind(cs) == "alias":
        cs = cs.base  # type: ignore[attr-defined]
    return cs


def _ident(s: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_.-]", "_", s)
    return s if s and (s[0].isalpha() or s[0] == "_") else "n" + s


class _Ids:
    def __init__(self) -> None:
        self.taken: set[str] = set()

    def make(self, base: str) -> str:
        b = _ident(base)
        s, i = b, 2
        while s in self.taken:
            s = f"{b}_{i}"
            i += 1
        self.taken.add(s)
        return s


def _sub(parent: ET.Element, tag: str, **attrs: Any) -> ET.Element:
    return ET.SubElement(parent, tag, {k: str(v) for k, v in attrs.items()})


def _label(parent: ET.Element, tag: str, text: str) -> ET.Element:
    el = _sub(parent, tag)
    _sub(el, "text").text = text
    return el


def _short_names(net: Net, items: Any) -> list[str]:
    """``Top'A 1`` -> ``A`` for the top module's first instance, when that stays unique."""
    top = net._flat.top.name
    out = []
    for it in items:
        name = it.name
        prefix = f"{top}'"
        if name.startswith(prefix) and name.endswith(" 1"):
            name = name[len(prefix):-2]
        out.append(name)
    if len(set(out)) != len(out):
        return [it.name for it in items]
    return out


def _check_common(net: Net) -> None:
    if net.is_timed:
        raise PNMLError(f"net {net.name} is timed; PNML P/T and symmetric nets have no time")
    for ft in net._flat.transitions:
        tr = ft.decl
        where = f"transition {ft.name}"
        if tr.code is not None:
            raise PNMLError(f"{where} has a code segment, which PNML cannot express")
        if tr.priority != P_NORMAL:
            raise PNMLError(f"{where} has priority {tr.priority}; PNML has no priorities (expected P_NORMAL)")
        if tr.delay not in (0, None):
            raise PNMLError(f"{where} has a delay, which PNML cannot express")
        for arc in ft.arcs:
            if arc.kind in ("inhibitor", "reset"):
                raise PNMLError(
                    f"{where} has a {arc.kind} arc from place {net.places[arc.place].name}; "
                    "PNML P/T and symmetric nets have none"
                )
            if arc.delay is not None:
                raise PNMLError(f"{where}: the arc to place {net.places[arc.place].name} has a delay")


def _pt_weight(inscription: Any) -> int | None:
    """The weight of a constant-unit inscription, or None when it is something else."""
    try:
        terms = term_list(inscription)
    except Exception:
        return None
    n = 0
    for k, t in terms:
        if not (isinstance(t, Const) and t.value == () and isinstance(t.value, tuple)):
            return None
        n += k
    return n


def can_write_pt(net: Net | Module) -> bool:
    """Whether *net* can be written as a P/T net."""
    net = _as_net(net)
    if any(_kind(_base(p.colour_set)) != "unit" for p in net.places):
        return False
    for ft in net._flat.transitions:
        if ft.decl.guard:
            return False
        for arc in ft.arcs:
            if arc.kind in ("in", "out") and _pt_weight(arc.inscription) is None:
                return False
    return True


def _document(net: Net, kind: str) -> tuple[ET.Element, ET.Element, ET.Element]:
    root = ET.Element("pnml", {"xmlns": NS})
    netel = _sub(root, "net", id=_ident(net.name), type=TYPES[kind])
    _label(netel, "name", net.name)
    page = _sub(netel, "page", id="page")
    return root, netel, page


def _write_pt(net: Net) -> ET.Element:
    _check_common(net)
    for p in net.places:
        if _kind(_base(p.colour_set)) != "unit":
            raise PNMLError(
                f"place {p.name} has colour set {p.colour_set.name}; a P/T net needs unit places "
                "(write it with kind='symmetric')"
            )
    root, netel, page = _document(net, "pt")
    ids = _Ids()
    ids.taken.add("page")
    pids, tids = [], []
    for p, label in zip(net.places, _short_names(net, net.places)):
        i = ids.make(label)
        pids.append(i)
        el = _sub(page, "place", id=i)
        _label(el, "name", label)
        n = net.initial_state.marking[p.index].size
        if n:
            _label(el, "initialMarking", str(n))
    for t, label in zip(net.transitions, _short_names(net, net.transitions)):
        i = ids.make(label)
        tids.append(i)
        el = _sub(page, "transition", id=i)
        _label(el, "name", label)
    k = 0
    for ft in net._flat.transitions:
        if ft.decl.guard:
            raise PNMLError(f"transition {ft.name} has a guard; a P/T net has none (write it with kind='symmetric')")
        for arc in ft.arcs:
            w = _pt_weight(arc.inscription)
            if w is None:
                raise PNMLError(
                    f"transition {ft.name}: the arc inscription {arc.inscription!r} (place "
                    f"{net.places[arc.place].name}) is not a constant number of () tokens"
                )
            if w == 0:
                continue
            src, dst = (pids[arc.place], tids[ft.index]) if arc.kind == "in" else (tids[ft.index], pids[arc.place])
            k += 1
            el = _sub(page, "arc", id=ids.make(f"a{k}"), source=src, target=dst)
            _label(el, "inscription", str(w))
    return root


class _SymWriter:
    def __init__(self, net: Net) -> None:
        self.net = net
        self.ids = _Ids()
        self.ids.taken.add("page")
        self.sort_ids: dict[int, str] = {}
        self.sort_list: list[ColourSet] = []
        self.fe_ids: dict[tuple[int, Any], str] = {}
        self.vars: dict[str, tuple[str, Var]] = {}

    # -- sorts ----------------------------------------------------------
    def sort_id(self, cs: ColourSet, where: str) -> str:
        cs = _base(cs)
        if id(cs) in self.sort_ids:
            return self.sort_ids[id(cs)]
        k = _kind(cs)
        if k == "product":
            for c in cs.components:  # type: ignore[attr-defined]
                self.sort_id(c, where)
        elif k == "int":
            if cs.lo is None or cs.hi is None:  # type: ignore[attr-defined]
                raise PNMLError(f"{where}: colour set {cs.describe()} is unbounded; PNML needs a finite integer range")
        elif k not in ("unit", "bool", "enum", "index"):
            raise PNMLError(
                f"{where}: colour set {cs.describe()} ({k}) has no PNML sort; expected unit, bool, "
                "enumerated, index, integer range or product colour sets"
            )
        sid = self.ids.make(cs.name)
        self.sort_ids[id(cs)] = sid
        self.sort_list.append(cs)
        if k in ("enum", "index"):
            for v in cs.all():
                self.fe_ids[(id(cs), v)] = self.ids.make(f"{sid}_{int(v) if k == 'index' else v}")
        return sid

    def sort_el(self, parent: ET.Element, cs: ColourSet, where: str) -> None:
        _sub(parent, "usersort", declaration=self.sort_id(cs, where))

    def declarations(self, netel: ET.Element) -> None:
        decl = _sub(_sub(_sub(netel, "declaration"), "structure"), "declarations")
        for cs in self.sort_list:
            sid = self.sort_ids[id(cs)]
            ns = _sub(decl, "namedsort", id=sid, name=cs.name)
            k = _kind(cs)
            if k == "unit":
                _sub(ns, "dot")
            elif k == "bool":
                _sub(ns, "bool")
            elif k in ("enum", "index"):
                en = _sub(ns, "cyclicenumeration")
                for v in cs.all():
                    _sub(en, "feconstant", id=self.fe_ids[(id(cs), v)], name=str(int(v) if k == "index" else v))
            elif k == "int":
                _sub(ns, "finiteintrange", start=cs.lo, end=cs.hi)  # type: ignore[attr-defined]
            elif k == "product":
                ps = _sub(ns, "productsort")
                for c in cs.components:  # type: ignore[attr-defined]
                    self.sort_el(ps, c, sid)
        for vid, v in self.vars.values():
            vd = _sub(decl, "variabledecl", id=vid, name=v.name)
            self.sort_el(vd, v.colour_set, f"variable {v.name}")  # type: ignore[arg-type]

    # -- terms ----------------------------------------------------------
    def var_id(self, v: Var, where: str) -> str:
        if v.colour_set is None:
            raise PNMLError(f"{where}: variable {v.name!r} has no colour set; PNML needs a sort for each variable")
        if v.name not in self.vars:
            self.sort_id(v.colour_set, where)
            self.vars[v.name] = (self.ids.make(f"var_{v.name}"), v)
        return self.vars[v.name][0]

    def from_pattern(self, ins: Any, cs: ColourSet, where: str) -> Term:
        """A term for an engine inscription on a place of colour set *cs*."""
        if type(ins) is tuple:
            ins = as_pattern(ins)
        if isinstance(ins, Sum):
            return Add(tuple(self.from_pattern(t, cs, where) for t in ins.terms))
        if isinstance(ins, Copies):
            return NumberOf(ins.count, self.from_pattern(ins.pattern, cs, where))
        if isinstance(ins, MultiSet):
            return Add(tuple(NumberOf(n, ConstT(v, cs)) for v, n in ins.items()))
        if isinstance(ins, Var):
            return VarT(ins)
        if isinstance(ins, Const):
            return ConstT(ins.value, cs)
        if isinstance(ins, Tuple):
            comps = getattr(_base(cs), "components", None)
            if comps is None or len(comps) != len(ins.items):
                raise PNMLError(f"{where}: tuple pattern {ins!r} does not fit colour set {cs.describe()}")
            return TupleT(tuple(self.from_pattern(i, c, where) for i, c in zip(ins.items, comps)), cs)
        term = getattr(ins, "pnml_term", None)
        if term is not None:
            return term
        if callable(ins):
            raise PNMLError(
                f"{where}: the inscription {getattr(ins, '__qualname__', ins)!r} is a Python callable, which PNML "
                "cannot express; use patterns (variables, constants, tuples, k * pattern, sums)"
            )
        return ConstT(ins, cs)

    def term(self, parent: ET.Element, t: Term, cs: ColourSet | None, where: str) -> None:
        """Write term *t* (of sort *cs* where known) as a child of *parent*."""
        if isinstance(t, NumberOf):
            el = _sub(parent, "numberof")
            _sub(_sub(_sub(el, "subterm"), "numberconstant", value=t.count), "positive")
            self.term(_sub(el, "subterm"), t.arg, cs, where)
        elif isinstance(t, Add):
            items = [i for i in t.items if not (isinstance(i, Add) and not i.items)]
            if len(items) == 1:
                self.term(parent, items[0], cs, where)
                return
            el = _sub(parent, "add")
            for i in items:
                self.term(_sub(el, "subterm"), i, cs, where)
        elif isinstance(t, Sub):
            el = _sub(parent, "subtract")
            self.term(_sub(el, "subterm"), t.left, cs, where)
            self.term(_sub(el, "subterm"), t.right, cs, where)
        elif isinstance(t, (All, Empty)):
            el = _sub(parent, "all" if isinstance(t, All) else "empty")
            self.sort_el(el, t.cs, where)
        elif isinstance(t, VarT):
            _sub(parent, "variable", refvariable=self.var_id(t.var, where))
        elif isinstance(t, ConstT):
            self.constant(parent, t.value, t.cs if t.cs is not None else cs, where)
        elif isinstance(t, Succ):
            el = _sub(parent, "successor" if t.step > 0 else "predecessor")
            self.term(_sub(el, "subterm"), t.arg, cs, where)
        elif isinstance(t, TupleT):
            el = _sub(parent, "tuple")
            comps = getattr(_base(t.cs), "components", None) if t.cs is not None else None
            for k, i in enumerate(t.items):
                self.term(_sub(el, "subterm"), i, comps[k] if comps else None, where)
        elif isinstance(t, (And, Or)):
            el = _sub(parent, "and" if isinstance(t, And) else "or")
            for i in t.items:
                self.term(_sub(el, "subterm"), i, None, where)
        elif isinstance(t, Not):
            self.term(_sub(_sub(parent, "not"), "subterm"), t.arg, None, where)
        elif isinstance(t, Cmp):
            el = _sub(parent, t.op)
            self.term(_sub(el, "subterm"), t.left, None, where)
            self.term(_sub(el, "subterm"), t.right, None, where)
        elif isinstance(t, BoolConst):
            _sub(parent, "booleanconstant", value="true" if t.value else "false")
        else:  # pragma: no cover
            raise PNMLError(f"{where}: cannot write term {t!r}")

    def constant(self, parent: ET.Element, v: Any, cs: ColourSet | None, where: str) -> None:
        if cs is None:
            raise PNMLError(f"{where}: cannot tell the sort of constant {v!r}")
        b = _base(cs)
        k = _kind(b)
        if v not in b:
            raise PNMLError(f"{where}: constant {v!r} is not in colour set {cs.describe()}")
        self.sort_id(b, where)
        if k == "unit":
            _sub(parent, "dotconstant")
        elif k == "bool":
            _sub(parent, "booleanconstant", value="true" if v else "false")
        elif k in ("enum", "index"):
            _sub(parent, "useroperator", declaration=self.fe_ids[(id(b), v)])
        elif k == "int":
            el = _sub(parent, "finiteintrangeconstant", value=v)
            _sub(el, "finiteintrange", start=b.lo, end=b.hi)  # type: ignore[attr-defined]
        elif k == "product":
            el = _sub(parent, "tuple")
            for c, x in zip(b.components, v):  # type: ignore[attr-defined]
                self.constant(_sub(el, "subterm"), x, c, where)

    def structure(self, parent: ET.Element, tag: str, t: Term, cs: ColourSet | None, where: str) -> None:
        lab = _sub(parent, tag)
        _sub(lab, "text").text = ""
        self.term(_sub(lab, "structure"), t, cs, where)

    # -- the net --------------------------------------------------------
    def write(self) -> ET.Element:
        net = self.net
        _check_common(net)
        root, netel, page = _document(net, "symmetric")
        pids, tids = [], []
        for p, label in zip(net.places, _short_names(net, net.places)):
            where = f"place {p.name}"
            i = self.ids.make(label)
            pids.append(i)
            el = _sub(page, "place", id=i)
            _label(el, "name", label)
            ty = _sub(el, "type")
            _sub(ty, "text").text = p.colour_set.name
            self.sort_el(_sub(ty, "structure"), p.colour_set, where)
            m = net.initial_state.marking[p.index]
            if m:
                items = sorted(m.items(), key=lambda vn: p.colour_set.key(vn[0]))
                t = Add(tuple(NumberOf(n, ConstT(v, p.colour_set)) for v, n in items))
                self.structure(el, "hlinitialMarking", t, p.colour_set, f"{where}, initial marking")
        for ft, label in zip(net._flat.transitions, _short_names(net, net.transitions)):
            i = self.ids.make(label)
            tids.append(i)
            el = _sub(page, "transition", id=i)
            _label(el, "name", label)
            if ft.decl.guard:
                terms = []
                for g in ft.decl.guard:
                    t = getattr(g, "pnml_term", None)
                    if t is None:
                        raise PNMLError(
                            f"transition {ft.name}: the guard {getattr(g, '__qualname__', g)!r} is a Python callable, "
                            "which PNML cannot express"
                        )
                    terms.append(t)
                self.structure(el, "condition", terms[0] if len(terms) == 1 else And(tuple(terms)), None,
                               f"transition {ft.name}, guard")
        k = 0
        for ft in net._flat.transitions:
            for arc in ft.arcs:
                pl = net.places[arc.place]
                where = f"transition {ft.name}, arc {'from' if arc.kind == 'in' else 'to'} place {pl.name}"
                ins = arc.inscription if arc.inscription is not None else ()
                t = self.from_pattern(ins, pl.colour_set, where)
                if isinstance(t, Add) and not t.items:
                    continue
                src, dst = (pids[arc.place], tids[ft.index]) if arc.kind == "in" else (tids[ft.index], pids[arc.place])
                k += 1
                el = _sub(page, "arc", id=self.ids.make(f"a{k}"), source=src, target=dst)
                self.structure(el, "hlinscription", t, pl.colour_set, where)
        self.declarations(netel)
        return root


def dumps(net: Net | Module, kind: str = "auto") -> str:
    """The PNML text of *net*; *kind* is ``"auto"``, ``"pt"`` or ``"symmetric"``."""
    net = _as_net(net)
    if kind not in ("auto", "pt", "symmetric"):
        raise PNMLError(f"kind must be 'auto', 'pt' or 'symmetric', got {kind!r}")
    if kind == "auto":
        kind = "pt" if can_write_pt(net) else "symmetric"
    root = _write_pt(net) if kind == "pt" else _SymWriter(net).write()
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def dump(net: Net | Module, path: str | os.PathLike | IO[str], kind: str = "auto") -> None:
    """Write *net* as PNML to a path (atomically: :func:`cpn.files.write_atomic`) or an open text file."""
    text = dumps(net, kind)
    if hasattr(path, "write"):
        path.write(text)  # type: ignore[union-attr]
        return
    from ..files import write_atomic

    write_atomic(path, text)  # type: ignore[arg-type]
