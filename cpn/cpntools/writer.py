"""Writing CPN Tools ``.cpn`` files (format 6, as CPN Tools 3 and 4 write them).

:func:`save` (``cpn.save_cpn``) writes a net built in Python -- or one read
from a ``.cpn`` file -- as the XML CPN Tools loads: one ``<page>`` per
module, with its places (colour set, initial marking, In/Out/I/O port,
fusion set), transitions (guard, ``@+`` time inscription, code segment,
priority), arcs (``PtoT``, ``TtoP``, ``BOTHDIR``, CPN Tools 4's ``Inhibitor``
and ``Reset``), substitution transitions with their ``portsock`` assignment
and the arcs CPN Tools draws to their socket places, the instance tree,
fusion sets, and the declarations (``colset``, ``var``, ``val``/``fun``).
Every element carries the graphics CPN Tools writes for it (``posattr``,
``fillattr``, ``lineattr``, ``textattr``, sizes), placed by Graphviz ``dot``
(or on a grid without it).

Python inscriptions become CPN ML (:mod:`cpn.cpntools.pyml`): patterns and
constants always, callables when their source translates faithfully, and
callables read from a ``.cpn`` file as the ML they were read from.  What
does not translate -- arbitrary Python such as the robot controller's
kinematics -- is written as a clearly marked stand-in: a declared function
``pystub_...`` that raises ``Fail "not translated from Python: ..."``, called
with the inscription's variables, with the Python source in a comment.  The
stand-ins are listed in :attr:`WriteResult.untranslated`; the file is never
silently different from the net.

>>> import cpn
>>> from cpn import colours, ms, var
>>> PH = colours.index("PH", 1, 3, label="ph")
>>> p = var("p", PH)
>>> top = cpn.Module("Ring")
>>> a = top.place("A", PH, init=PH.all())
>>> t = top.transition("Move", guard=lambda p: p != PH(3))
>>> _ = top.arc(a, t, p); _ = top.arc(t, a, lambda p: PH.succ(p))
>>> res = dumps(cpn.Net(top), layout="grid")
>>> res.untranslated
[]
>>> from cpn.cpntools import loads
>>> back = loads(res.text, name="ring")
>>> back.source("Move").splitlines()[2]
'#   ML | [p <> ph(3)]'
>>> [be.binding["p"] for be in back.enabled(back.initial_state)]
[ph(1), ph(2)]
"""

# Long by design: the .cpn writer: one XML element kind per function, in the order of CPN Tools' schema.

from __future__ import annotations

import copy
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

from .. import colours
from ..colours import ColourSet
from ..errors import CPNError
from ..inscriptions import NOW, Const, Copies, Pattern, Sum, Tuple, Var, as_pattern, parameters, term_list
from ..module import Arc, Module, Place, Substitution, Transition
from ..multiset import MultiSet, TimedMultiSet
from ..net import Net
from .errors import CPNToolsError
from .layout import Edge, Node, layout as compute_layout, text_width
from .mlnames import ML_RESERVED, MLValueError, Names, base_of, ml_multiset, ml_number, ml_string, ml_value
from .pyml import Translator, Untranslatable, _paren, ml_of_pattern, python_source

__all__ = ["save", "dumps", "WriteResult", "CPN_TOOLS_VERSION"]

#: the CPN Tools version the files claim (the format is CPN Tools 3/4's "6")
CPN_TOOLS_VERSION = "4.0.1"
_DOCTYPE = '<!DOCTYPE workspaceElements PUBLIC "-//CPN//DTD CPNXML 1.0//EN" "http://cpntools.org/DTD/6/cpn.dtd">'
_PORT = {"in": "In", "out": "Out", "io": "I/O"}


@dataclass
class WriteResult:
    """What :func:`save` / :func:`dumps` wrote."""

    text: str
    path: str | None = None
    #: inscriptions written as stand-ins: "Module'Transition, what: why (Python source)"
    untranslated: list[str] = field(default_factory=list)
    #: other things to know (renamed names, layout engine, ...)
    warnings: list[str] = field(default_factory=list)
    layout: str = ""

    def report(self) -> str:
        """A short text for people: the file, and what was not translated."""
        lines = [f"wrote {self.path or 'the .cpn text'} (layout: {self.layout})"]
        if self.untranslated:
            lines.append(f"{len(self.untranslated)} inscription(s) not translated into CPN ML; written as "
                         f"stand-ins that raise Fail when CPN Tools evaluates them:")
            lines += [f"  - {u}" for u in self.untranslated]
        else:
            lines.append("every inscription was translated into CPN ML")
        lines += [f"note: {w}" for w in self.warnings]
        return "\n".join(lines)


def dumps(net: Net | Module, layout: str = "auto") -> WriteResult:
    """The ``.cpn`` text of *net* (a :class:`cpn.Net`, or a :class:`cpn.Module`
    made into one).  ``layout``: ``"auto"`` (Graphviz when installed),
    ``"dot"`` or ``"grid"``."""
    if isinstance(net, Module):
        net = Net(net)
    if not isinstance(net, Net):
        raise CPNToolsError(f"save_cpn: expected a cpn.Net or cpn.Module, got {net!r} of type {type(net).__name__}")
    return _Writer(net, layout).write()


def save(net: Net | Module, path: str | os.PathLike, layout: str = "auto") -> WriteResult:
    """Write *net* as a CPN Tools file at *path*; returns what was written
    and the list of inscriptions that were not translated (see :func:`dumps`)."""
    res = dumps(net, layout)
    from ..files import write_atomic

    p = os.fspath(path)
    write_atomic(p, res.text.encode("iso-8859-1", "xmlcharrefreplace"))
    res.path = p
    return res


# ---------------------------------------------------------------------------
# XML helpers: the graphics attributes CPN Tools writes on every element


def _f(x: float) -> str:
    return f"{float(x):.6f}"


def _attrs(el: ET.Element, x: float, y: float, colour: str = "Black", thick: int = 1, filled: str = "false",
           pattern: str = "Solid", linetype: str = "Solid") -> None:
    ET.SubElement(el, "posattr", x=_f(x), y=_f(y))
    ET.SubElement(el, "fillattr", colour="White", pattern=pattern, filled=filled)
    ET.SubElement(el, "lineattr", colour=colour, thick=str(thick), type=linetype)
    ET.SubElement(el, "textattr", colour=colour, bold="false")


def _text(el: ET.Element, text: str) -> ET.Element:
    t = ET.SubElement(el, "text", tool="CPN Tools", version=CPN_TOOLS_VERSION)
    if text:
        t.text = text
    return t


class _Ids:
    """Fresh element ids (``ID1``, ``ID2``, ...), skipping the *reserved* ones
    (those of declarations copied from the file read)."""

    def __init__(self) -> None:
        self.n = 0
        self.reserved: set[str] = set()

    def __call__(self) -> str:
        self.n += 1
        while f"ID{self.n}" in self.reserved:
            self.n += 1
        return f"ID{self.n}"


def _comment_safe(s: str) -> str:
    """*s* made safe inside an SML comment (which nests on ``(*``), in Latin-1."""
    return _ascii(s.replace("(*", "( *").replace("*)", "* )"))


def _ascii(s: str) -> str:
    return s.encode("latin-1", "replace").decode("latin-1")


def _sig(cs: ColourSet) -> tuple:
    """A structural key: two colour set objects with the same key are one CPN ML colour set."""
    k = cs.kind
    base: tuple = (k, cs.name, cs.timed)
    if k == "int":
        return base + (cs.lo, cs.hi)  # type: ignore[attr-defined]
    if k == "enum":
        return base + (cs.values,)  # type: ignore[attr-defined]
    if k == "index":
        return base + (cs.lo, cs.hi, cs.label)  # type: ignore[attr-defined]
    if k == "product":
        return base + tuple(_sig(c) for c in cs.components)  # type: ignore[attr-defined]
    if k == "record":
        return base + tuple((f, _sig(c)) for f, c in cs.fields.items())  # type: ignore[attr-defined]
    if k == "union":
        return base + tuple((t, None if c is None else _sig(c)) for t, c in cs.variants.items())  # type: ignore[attr-defined]
    if k == "list":
        return base + (_sig(cs.element), cs.min_len, cs.max_len)  # type: ignore[attr-defined]
    if k == "subset":
        return base + (_sig(cs.base), cs.members, id(cs.predicate))  # type: ignore[attr-defined]
    if k == "alias":
        return base + (_sig(cs.base),)  # type: ignore[attr-defined]
    return base


# ---------------------------------------------------------------------------


class _Writer:
    def __init__(self, net: Net, layout: str) -> None:
        self.net = net
        self.layout_engine = layout
        self.info = getattr(net, "cpn", None)
        self.env = getattr(self.info, "env", None)
        self.ids = _Ids()
        self.names = Names()
        self.untranslated: list[str] = []
        self.warnings: list[str] = []
        self.engines: set[str] = set()
        # declarations
        self.cs_names: dict[int, str] = {}  # id(colour set) -> ML name
        self.cs_by_sig: dict[tuple, str] = {}
        self.colour_decls: list[ET.Element] = []
        self.var_decls: list[ET.Element] = []
        self.fun_decls: list[ET.Element] = []
        self.var_names: dict[tuple, str] = {}  # (python name, sig) -> ML name
        self.n_stub = 0
        self.realtime = False
        self.pending_subst: list = []
        self._special: list[str] = []  # inhibitor and reset arcs
        self.doc_var_ml: dict[str, str] = {}  # python name -> ML name (read from a file)
        self.hidden: set[str] = set()  # python names of hidden variables (x::xs patterns)
        self._doc_decls()
        self._scan_time()

    # -- declarations read from a .cpn file ------------------------------------
    def _doc_decls(self) -> None:
        self.doc_globbox: ET.Element | None = None
        if self.env is None or self.info is None or self.info.document is None:
            return
        env = self.env
        for name, g in env.names.items():
            self.names.take(name)
        for name, cs in env.colour_sets.items():
            self.cs_names[id(cs)] = name
        for ml, v in env.var_names.items():
            self.doc_var_ml[v.name] = ml
        for d in (self.info.derived or {}).values():
            for dv in d.values():
                self.hidden.add(dv.var.name)
        for d in self.info.document.declarations:
            for el in d.element.iter():
                if el.get("id"):
                    self.ids.reserved.add(el.get("id", ""))
        gb = ET.Element("globbox")
        overridden = {k for k in env.used_overrides}
        by_block: dict[str, ET.Element] = {}
        for d in self.info.document.declarations:
            el = copy.deepcopy(d.element)
            if d.kind == "ml" and overridden:
                el = self._override_ml(el, d.text, overridden)
            elif d.kind == "globref" and (el.findtext("id") or "") in overridden:
                el = self._override_globref(el)
            parent = gb
            if d.block:
                if d.block not in by_block:
                    by_block[d.block] = ET.SubElement(gb, "block", id=self.ids())
                    ET.SubElement(by_block[d.block], "id").text = d.block
                parent = by_block[d.block]
            parent.append(el)
        self.doc_globbox = gb

    def _override_ml(self, el: ET.Element, text: str, overridden: set[str]) -> ET.Element:
        from . import syntax as S

        try:
            decs = S.parse_declarations(text)
        except CPNToolsError:
            return el
        out = text
        for d in reversed(decs):
            name = getattr(d, "name", None)
            if isinstance(d, S.ValDec) and name in overridden:
                value = self.env.value(name)
                try:
                    ml = self._ml_of_override(value)
                except (MLValueError, Untranslatable) as e:
                    self.warnings.append(f"val {name}: the --param value {value!r} has no CPN ML form ({e}); "
                                         f"the file keeps the declaration it was read with")
                    continue
                out = out[:d.pos] + f"val {name} = {ml}" + out[d.end:]
        new = ET.Element("ml", id=el.get("id", ""))
        new.text = out
        ET.SubElement(new, "layout").text = out
        return new

    def _override_globref(self, el: ET.Element) -> ET.Element:
        name = el.findtext("id") or ""
        ref = self.env.value(name)
        try:
            ml = self._ml_of_override(ref.value)
        except (MLValueError, Untranslatable):
            return el
        new = ET.Element("globref", id=el.get("id", ""))
        ET.SubElement(new, "id").text = name
        ET.SubElement(new, "ml").text = ml
        ET.SubElement(new, "layout").text = f"globref {name} = {ml};"
        return new

    def _ml_of_override(self, value: Any) -> str:
        if isinstance(value, MultiSet):
            return ml_multiset(value, None)
        if isinstance(value, tuple) and value and not hasattr(value, "_fields") and type(value) is tuple:
            # an ML list or tuple? the reader keeps lists as tuples: a list when homogeneous
            return "[" + ",".join(ml_value(v, None) for v in value) + "]" if len({type(v) for v in value}) == 1 \
                else ml_value(value, None)
        return ml_value(value, None)

    def _scan_time(self) -> None:
        def real(x: Any) -> bool:
            return isinstance(x, float) and not float(x).is_integer()

        for m in self._modules():
            for t in m.transitions:
                if real(t.delay):
                    self.realtime = True
            for a in m.arcs:
                if real(a.delay):
                    self.realtime = True
            for p in m.places:
                if isinstance(p.init, TimedMultiSet) and any(real(ts) for _, ts in p.init.timed_items()):
                    self.realtime = True
        self.time_ml = "time()" if self.realtime else "IntInf.toInt(time())"

    def _time_literal(self, x: Any) -> str:
        if self.realtime:
            return ml_number(float(x))
        return ml_number(int(x)) if float(x).is_integer() else ml_number(x)

    # -- the module tree ---------------------------------------------------------
    def _modules(self) -> list[Module]:
        seen: list[Module] = []

        def visit(m: Module) -> None:
            if any(m is s for s in seen):
                return
            seen.append(m)
            for s in m.substitutions:
                visit(s.submodule)

        for top in self._prime():
            visit(top)
        return seen

    def _prime(self) -> list[Module]:
        top = self.net.top
        if (self.info is not None and len(getattr(self.info, "top_pages", [])) > 1 and not top.places
                and not top.transitions and all(not s.assignment for s in top.substitutions)):
            return [s.submodule for s in top.substitutions]  # the reader's synthetic top of several prime pages
        return [top]

    # -- colour sets ------------------------------------------------------------
    def cs_name(self, cs: ColourSet) -> str:
        """The ML name of *cs*, declaring it (and what it is made of) on first use."""
        known = self.cs_names.get(id(cs))
        if known is not None:
            return known
        sig = _sig(cs)
        if sig in self.cs_by_sig:
            self.cs_names[id(cs)] = self.cs_by_sig[sig]
            return self.cs_by_sig[sig]
        name = self.names.claim(cs.name, "CS")
        if name != cs.name:
            self.warnings.append(f"colour set {cs.name} ({cs.describe()}) is written as {name} "
                                 f"(the name is taken or not a CPN ML identifier)")
        self.cs_names[id(cs)] = name
        self.cs_by_sig[sig] = name
        el, text = self._colour_element(cs, name)
        if el is not None:
            ET.SubElement(el, "layout").text = text
            self.colour_decls.append(el)
        return name

    def _colour_element(self, cs: ColourSet, name: str) -> tuple[ET.Element | None, str]:
        # Long by design: one case per colour-set kind written to .cpn XML.
        k = cs.kind
        el = ET.Element("color", id=self.ids())
        ET.SubElement(el, "id").text = name
        if cs.timed:
            ET.SubElement(el, "timed")
        timed = " timed" if cs.timed else ""
        if k in ("unit", "bool", "string", "real"):
            ET.SubElement(el, k)
            return el, f"colset {name} = {k}{timed};"
        if k == "int":
            lo, hi = cs.lo, cs.hi  # type: ignore[attr-defined]
            if lo is None and hi is None:
                ET.SubElement(el, "int")
                return el, f"colset {name} = int{timed};"
            if lo is not None and hi is not None:
                w = ET.SubElement(ET.SubElement(el, "int"), "with")
                ET.SubElement(w, "ml").text = ml_number(lo)
                ET.SubElement(w, "ml").text = ml_number(hi)
                return el, f"colset {name} = int with {ml_number(lo)}..{ml_number(hi)}{timed};"
            # a half-bounded range: a subset of int by a declared predicate
            base = self.cs_name(colours.INT)
            fname = self.names.claim(f"{name}_member")
            cond = f"i >= {ml_number(lo)}" if lo is not None else f"i <= {ml_number(hi)}"
            self._fun_decl(f"fun {fname} (i: {base}) = {cond};", before_colours=True)
            sub = ET.SubElement(el, "subset")
            ET.SubElement(sub, "id").text = base
            ET.SubElement(ET.SubElement(sub, "by"), "ml").text = fname
            return el, f"colset {name} = subset {base} by {fname}{timed};"
        if k == "enum":
            e = ET.SubElement(el, "enum")
            for v in cs.values:  # type: ignore[attr-defined]
                self._constructor(v, cs)
                ET.SubElement(e, "id").text = v
            return el, f"colset {name} = with {' | '.join(cs.values)}{timed};"  # type: ignore[attr-defined]
        if k == "index":
            self._constructor(cs.label, cs)  # type: ignore[attr-defined]
            ix = ET.SubElement(el, "index")
            ET.SubElement(ix, "ml").text = ml_number(cs.lo)  # type: ignore[attr-defined]
            ET.SubElement(ix, "ml").text = ml_number(cs.hi)  # type: ignore[attr-defined]
            ET.SubElement(ix, "id").text = cs.label  # type: ignore[attr-defined]
            return el, (f"colset {name} = index {cs.label} with {ml_number(cs.lo)}..{ml_number(cs.hi)}"  # type: ignore[attr-defined]
                        f"{timed};")
        if k == "product":
            comps = [self.cs_name(c) for c in cs.components]  # type: ignore[attr-defined]
            el = self._rebuild(el, name, cs)  # components may have been declared in between: a fresh id order
            pr = ET.SubElement(el, "product")
            for c in comps:
                ET.SubElement(pr, "id").text = c
            return el, f"colset {name} = product {' * '.join(comps)}{timed};"
        if k == "record":
            fields = [(f, self.cs_name(c)) for f, c in cs.fields.items()]  # type: ignore[attr-defined]
            el = self._rebuild(el, name, cs)
            rec = ET.SubElement(el, "record")
            for f, c in fields:
                rf = ET.SubElement(rec, "recordfield")
                ET.SubElement(rf, "id").text = f
                ET.SubElement(rf, "id").text = c
            return el, f"colset {name} = record {' * '.join(f'{f}:{c}' for f, c in fields)}{timed};"
        if k == "union":
            variants = [(t, None if c is None else self.cs_name(c)) for t, c in cs.variants.items()]  # type: ignore[attr-defined]
            el = self._rebuild(el, name, cs)
            un = ET.SubElement(el, "union")
            for t, c in variants:
                self._constructor(t, cs)
                uf = ET.SubElement(un, "unionfield")
                ET.SubElement(uf, "id").text = t
                if c is not None:
                    ET.SubElement(ET.SubElement(uf, "type"), "id").text = c
            return el, f"colset {name} = union {' + '.join(t if c is None else f'{t}:{c}' for t, c in variants)}{timed};"
        if k == "list":
            elem = self.cs_name(cs.element)  # type: ignore[attr-defined]
            el = self._rebuild(el, name, cs)
            li = ET.SubElement(el, "list")
            bounds = ""
            if cs.min_len != 0 or cs.max_len is not None:  # type: ignore[attr-defined]
                hi = cs.max_len if cs.max_len is not None else 1073741823  # type: ignore[attr-defined]
                w = ET.SubElement(li, "with")
                ET.SubElement(w, "ml").text = str(cs.min_len)  # type: ignore[attr-defined]
                ET.SubElement(w, "ml").text = str(hi)
                bounds = f" with {cs.min_len}..{hi}"  # type: ignore[attr-defined]
            ET.SubElement(li, "id").text = elem
            return el, f"colset {name} = list {elem}{bounds}{timed};"
        if k == "alias":
            b = self.cs_name(cs.base)  # type: ignore[attr-defined]
            el = self._rebuild(el, name, cs)
            ET.SubElement(ET.SubElement(el, "alias"), "id").text = b
            return el, f"colset {name} = {b}{timed};"
        if k == "subset":
            b = self.cs_name(cs.base)  # type: ignore[attr-defined]
            members = cs.members  # type: ignore[attr-defined]
            pred_ml = None
            if members is None:
                try:
                    tr = self._translator({"x": ("x", cs.base)})  # type: ignore[attr-defined]
                    params = parameters(cs.predicate)  # type: ignore[attr-defined]
                    if len(params) != 1:
                        raise Untranslatable("the predicate takes more than one argument")
                    tr.variables = {params[0]: (self.names.legal(params[0]), cs.base)}  # type: ignore[attr-defined]
                    body = tr.expression(cs.predicate, "bool")  # type: ignore[attr-defined]
                    fname = self.names.claim(f"{name}_member")
                    self._fun_decl(f"fun {fname} ({self.names.legal(params[0])}: {b}) = {body};",
                                   before_colours=True)
                    pred_ml = fname
                except (Untranslatable, CPNError) as e:
                    if not cs.base.is_finite:  # type: ignore[attr-defined]
                        self.untranslated.append(f"colour set {cs.name}: the predicate of the subset is not "
                                                 f"translated ({e}); written as all of {b}")
                        el = self._rebuild(el, name, cs)
                        ET.SubElement(ET.SubElement(el, "alias"), "id").text = b
                        return el, f"colset {name} = {b}{timed}; (* subset predicate not translated from Python *)"
                    members = cs.all()
            el = self._rebuild(el, name, cs)
            sub = ET.SubElement(el, "subset")
            ET.SubElement(sub, "id").text = b
            if pred_ml is not None:
                ET.SubElement(ET.SubElement(sub, "by"), "ml").text = pred_ml
                return el, f"colset {name} = subset {b} by {pred_ml}{timed};"
            lst = "[" + ", ".join(ml_value(v, cs.base) for v in members) + "]"  # type: ignore[attr-defined]
            ET.SubElement(ET.SubElement(sub, "with"), "ml").text = lst
            return el, f"colset {name} = subset {b} with {lst}{timed};"
        raise CPNToolsError(f"colour set {cs.name} of kind {k} cannot be written to a .cpn file")

    def _rebuild(self, el: ET.Element, name: str, cs: ColourSet) -> ET.Element:
        new = ET.Element("color", id=el.get("id", ""))
        ET.SubElement(new, "id").text = name
        if cs.timed:
            ET.SubElement(new, "timed")
        return new

    def _constructor(self, name: str, cs: ColourSet) -> None:
        if name in ML_RESERVED or not re.match(r"[A-Za-z][A-Za-z0-9_']*\Z", name):
            raise CPNToolsError(f"colour set {cs.name}: the value {name!r} is not a CPN ML identifier, so it "
                                f"cannot be written to a .cpn file; rename it")
        if name in self.names.taken:
            self.warnings.append(f"colour set {cs.name}: the constant {name} is declared twice (also by another "
                                 f"colour set or name); CPN Tools uses the last declaration")
        self.names.take(name)

    def _fun_decl(self, text: str, before_colours: bool = False) -> None:
        el = ET.Element("ml", id=self.ids())
        el.text = text
        ET.SubElement(el, "layout").text = text
        (self.colour_decls if before_colours else self.fun_decls).append(el)

    # -- variables ---------------------------------------------------------------
    def var_name(self, py: str, cs: ColourSet | None, where: str) -> str:
        if py in self.doc_var_ml and (cs is None or self._doc_var_cs(py) is cs):
            return self.doc_var_ml[py]
        key = (py, _sig(cs) if cs is not None else None)
        if key in self.var_names:
            return self.var_names[key]
        if cs is not None:
            self.cs_name(cs)
        ml = self.names.claim(py, "v")
        self.var_names[key] = ml
        if cs is None:
            self.warnings.append(f"{where}: the colour set of variable {py} is not known; it is not declared")
            return ml
        csn = self.cs_name(cs)
        el = ET.Element("var", id=self.ids())
        ET.SubElement(ET.SubElement(el, "type"), "id").text = csn
        ET.SubElement(el, "id").text = ml
        ET.SubElement(el, "layout").text = f"var {ml} : {csn};"
        self.var_decls.append(el)
        return ml

    def _doc_var_cs(self, py: str) -> Any:
        ml = self.doc_var_ml[py]
        v = self.env.var_names.get(ml)
        return v.colour_set if v is not None else None

    # -- per transition ------------------------------------------------------------
    def _transition_variables(self, m: Module, tr: Transition) -> dict[str, tuple[str, ColourSet | None]]:
        """Python name -> (ML name, colour set) for the variables of *tr*."""
        flat = self.net._flat
        ft = next((x for x in flat.transitions if x.decl is tr), None)
        where = f"transition {m.name}'{tr.name}"
        out: dict[str, tuple[str, Any]] = {}
        if ft is None:
            return out
        ti = self.net.transitions[ft.index]
        css = dict(zip(ti.variables, getattr(ti, "colour_sets", ()) or ()))
        pattern_cs = self._pattern_colour_sets(m, tr)
        scope = {v.name: v for v in m.declared.values()}
        scope.update({v.name: v for v in tr.variables})
        names = list(ti.variables) + [o for o in tr.outputs if o not in ti.variables]
        for py in names:
            if py in self.hidden:
                continue
            cs = css.get(py)
            if cs is None:
                cs = pattern_cs.get(py)
            if cs is None and py in scope:
                cs = scope[py].colour_set
            if cs is None and py in self.doc_var_ml:
                cs = self._doc_var_cs(py)
            out[py] = (self.var_name(py, cs, where), cs)
        return out

    def _pattern_colour_sets(self, m: Module, tr: Transition) -> dict[str, ColourSet]:
        found: dict[str, ColourSet] = {}

        def walk(pat: Any, cs: ColourSet | None) -> None:
            if isinstance(pat, Var):
                c = pat.colour_set if pat.colour_set is not None else cs
                if c is not None:
                    found.setdefault(pat.name, c)
            elif isinstance(pat, Tuple):
                b = base_of(cs) if cs is not None else None
                if b is not None and b.kind == "union" and len(pat.items) == 2 and isinstance(pat.items[0], Const):
                    walk(pat.items[1], b.variants.get(pat.items[0].value))  # type: ignore[attr-defined]
                    return
                comps: Any = None
                if b is not None and b.kind == "product":
                    comps = b.components  # type: ignore[attr-defined]
                elif b is not None and b.kind == "record":
                    comps = tuple(b.fields.values())  # type: ignore[attr-defined]
                for i, item in enumerate(pat.items):
                    walk(item, comps[i] if comps and i < len(comps) else None)

        for a in m.arcs:
            if a.transition is tr:
                for _, term in term_list(a.inscription):
                    walk(term, a.place.colour_set)
        return found

    def _translator(self, variables: dict) -> Translator:
        return Translator(variables, time=self.time_ml, taken=set(self.names.taken), colour_set_name=self.cs_name)

    def _stub(self, fn: Any, where: str, reason: str, variables: dict) -> str:
        """A stand-in for an untranslatable callable: a declared function that raises Fail."""
        self.n_stub += 1
        params = [p for p in parameters(fn)]
        args = []
        for p in params:
            if p == NOW:
                args.append(self.time_ml)
            elif p in variables:
                args.append(variables[p][0])
            else:
                args.append("()")
        name = self.names.claim(f"pystub{self.n_stub}")
        src = " ".join(python_source(fn).split())
        if len(src) > 160:
            src = src[:157] + "..."
        self.untranslated.append(f"{where}: {reason} [{src}] -> stand-in {name}")
        msg = f"{name}: not translated from Python ({where})"
        argpat = "(" + ", ".join("_" for _ in params) + ")" if params else "()"
        self._fun_decl(f"(* Python, not translated into CPN ML ({_comment_safe(reason)}):\n   {_comment_safe(src)} *)\n"
                       f"fun {name} {argpat} = raise Fail {ml_string(_ascii(msg))};")
        return f"{name}({', '.join(args)})" if params else f"{name}()"

    def _callable_ml(self, fn: Any, variables: dict, expect: Any, where: str) -> str:
        ml = getattr(fn, "__cpn_ml__", None)
        if ml is not None:
            return ml.strip()
        try:
            return self._translator(variables).expression(fn, expect)
        except Untranslatable as e:
            return self._stub(fn, where, str(e), variables)
        except (RecursionError, CPNError, MLValueError) as e:
            return self._stub(fn, where, f"{type(e).__name__}: {e}", variables)

    # -- inscriptions ------------------------------------------------------------------
    def _arc_ml(self, arc: Arc, variables: dict, where: str) -> tuple[str, str]:
        """(ML text, shape) of an arc inscription; shape is "value", "ms" or "unknown"."""
        if self.info is not None and arc in self.info.arc_ml:
            return self.info.arc_ml[arc].strip(), "unknown"
        ins = arc.inscription
        if not isinstance(ins, (Pattern, MultiSet)) and not callable(ins) and ins != ():
            ins = as_pattern(ins)
        cs = arc.place.colour_set

        def var_ml(v: Var) -> str:
            if v.name in variables:
                return variables[v.name][0]
            return self.var_name(v.name, v.colour_set if v.colour_set is not None else cs, where)

        if callable(ins) and not isinstance(ins, (Var, Const, Tuple, Copies, Sum, MultiSet)):
            ml = self._callable_ml(ins, variables, cs, where)
            return ml, "unknown"
        try:
            text = ml_of_pattern(ins, cs, var_ml) if ins != () else "()"
        except (Untranslatable, MLValueError) as e:
            raise CPNToolsError(f"{where}: the inscription {ins!r} cannot be written: {e}") from None
        shape = "ms" if isinstance(ins, (Copies, Sum, MultiSet)) else "value"
        return text, shape

    def _with_delay(self, ml: str, delay: Any, variables: dict, where: str) -> str:
        if delay is None:
            return ml
        if callable(delay):
            d = self._callable_ml(delay, variables, "int", where + " (delay)")
        else:
            d = self._time_literal(delay)
        return f"{_paren(ml)}@+{_paren(d)}"

    def _guard_ml(self, tr: Transition, variables: dict, where: str) -> str:
        parts = []
        for g in tr.guard:
            if getattr(g, "__cpn_implied__", False):
                continue
            parts.append(self._callable_ml(g, variables, "bool", where + ", guard"))
        return "[" + ", ".join(parts) + "]" if parts else ""

    def _code_ml(self, tr: Transition, variables: dict, where: str) -> str:
        fn = tr.code
        if fn is None:
            return ""
        inputs = [variables[p][0] for p in parameters(fn) if p != NOW and p in variables]
        outs = [(variables[o][0], variables[o][1]) if o in variables else (o, None) for o in tr.outputs]
        ml = getattr(fn, "__cpn_ml__", None)
        if ml is None:
            try:
                ml = self._translator(variables).code(fn, [(o, c) for o, c in outs])
            except Untranslatable as e:
                ml = self._stub(fn, where + ", code segment", str(e), variables)
            except (RecursionError, CPNError, MLValueError) as e:
                ml = self._stub(fn, where + ", code segment", f"{type(e).__name__}: {e}", variables)
        lines = []
        if inputs:
            lines.append(f"input ({', '.join(inputs)});")
        if outs:
            lines.append(f"output ({', '.join(o for o, _ in outs)});")
        lines.append("action")
        lines.append(f"{ml.strip()};")
        return "\n".join(lines)

    def _time_ml(self, tr: Transition, variables: dict, where: str) -> str:
        d = tr.delay
        if callable(d):
            return "@+" + _paren(self._callable_ml(d, variables, "int", where + ", time inscription"))
        if d:
            return "@+" + self._time_literal(d)
        return ""

    # -- writing ------------------------------------------------------------------------
    def write(self) -> WriteResult:
        root = ET.Element("workspaceElements")
        ET.SubElement(root, "generator", tool="CPN Tools", version=CPN_TOOLS_VERSION, format="6")
        cpnet = ET.SubElement(root, "cpnet")
        globbox = ET.SubElement(cpnet, "globbox")
        modules = self._modules()
        for m in modules:  # colour sets first: their constants must not be taken by variables
            for p in m.places:
                self.cs_name(p.colour_set)
        self.page_ids = {id(m): self.ids() for m in modules}
        self.node_ids: dict[int, str] = {}  # id(place / transition / substitution) -> element id
        pages = [self._page(m) for m in modules]
        self._globbox(globbox)
        for p in pages:
            cpnet.append(p)
        fusion = self._fusion(modules)
        for f in fusion:
            cpnet.append(f)
        instances, top_ids = self._instances()
        cpnet.append(instances)
        self._options(cpnet)
        self._binders(cpnet, top_ids)
        ET.SubElement(cpnet, "monitorblock", name="Monitors")
        self._reassign_copied_ids(root)
        ET.indent(root, space="  ")
        body = ET.tostring(root, encoding="unicode")
        text = f'<?xml version="1.0" encoding="iso-8859-1"?>\n{_DOCTYPE}\n\n{body}\n'
        engine = ", ".join(sorted(self.engines)) or "none"
        if self._special:
            self.warnings.append(f"{len(self._special)} inhibitor/reset arc(s), which only CPN Tools 4 has, are "
                                 f"written with orientation 'Inhibitor' / 'Reset' (Access/CPN's reading; no CPN "
                                 f"Tools file this writer was checked against has one): {', '.join(self._special)}")
        if self.info is not None and self.info.monitors:
            self.warnings.append(f"the {len(self.info.monitors)} monitor(s) of the file read are not written")
        return WriteResult(text, None, self.untranslated, self.warnings, engine)

    def _reassign_copied_ids(self, root: ET.Element) -> None:
        """Every element id is unique (copied declarations without one get one)."""
        seen: set[str] = set()
        for el in root.iter():
            i = el.get("id")
            if i is None:
                continue
            if not i:
                i = self.ids()
                el.set("id", i)
            if i in seen:  # pragma: no cover - the id generator skips the copied ids
                raise CPNToolsError(f"internal error: element id {i} written twice")
            seen.add(i)

    def _globbox(self, gb: ET.Element) -> None:
        if self.doc_globbox is not None:
            for el in list(self.doc_globbox):
                gb.append(el)
        generated = self.colour_decls + self.var_decls + self.fun_decls
        if generated:
            target = gb
            if self.doc_globbox is not None:
                target = ET.SubElement(gb, "block", id=self.ids())
                ET.SubElement(target, "id").text = "Written from Python"
            for el in generated:
                target.append(el)

    # -- pages ------------------------------------------------------------------------
    def _page(self, m: Module) -> ET.Element:
        page = ET.Element("page", id=self.page_ids[id(m)])
        ET.SubElement(page, "pageattr", name=m.name)
        texts: dict[int, dict] = {}
        # inscriptions first: the layout makes room for them
        tvars: dict[int, dict] = {}
        for tr in m.transitions:
            where = f"{m.name}'{tr.name}"
            variables = self._transition_variables(m, tr)
            tvars[id(tr)] = variables
            texts[id(tr)] = {"cond": self._guard_ml(tr, variables, where), "time": self._time_ml(tr, variables, where),
                             "code": self._code_ml(tr, variables, where),
                             "priority": str(tr.priority) if tr.priority != 1000 else ""}
        arcs = self._arcs(m, tvars)
        for p in m.places:
            self.cs_name(p.colour_set)
        nodes: list[Node] = []
        for p in m.places:
            w = max(60.0, text_width(p.name) + 20)
            nodes.append(Node(f"p{id(p)}", "place", p.name, w, 40.0))
        for tr in m.transitions:
            nodes.append(Node(f"t{id(tr)}", "trans", tr.name, max(60.0, text_width(tr.name) + 16), 40.0))
        for s in m.substitutions:
            nodes.append(Node(f"t{id(s)}", "trans", s.name, max(80.0, text_width(s.name) + 16), 50.0))
        edges = []
        for a in arcs:
            tail, head = (f"p{id(a['place'])}", f"t{id(a['trans'])}")
            if a["orientation"] == "TtoP":
                tail, head = head, tail
            edges.append(Edge(tail, head, a["text"]))
        lay = compute_layout(nodes, edges, engine=self.layout_engine)
        self.engines.add(lay.engine)
        size = {n.id: (n.w, n.h) for n in nodes}
        for p in m.places:
            page.append(self._place(p, lay.nodes[f"p{id(p)}"], size[f"p{id(p)}"]))
        for tr in m.transitions:
            page.append(self._trans(tr, lay.nodes[f"t{id(tr)}"], size[f"t{id(tr)}"], texts[id(tr)]))
        for s in m.substitutions:
            page.append(self._subst(s, lay.nodes[f"t{id(s)}"], size[f"t{id(s)}"]))
        for a, lp in zip(arcs, lay.edges):
            page.append(self._arc(a, lp, lay.nodes))
        return page

    def _place(self, p: Place, pos: tuple[float, float], size: tuple[float, float]) -> ET.Element:
        x, y = pos
        w, h = size
        pid = self.ids()
        self.node_ids[id(p)] = pid
        el = ET.Element("place", id=pid)
        _attrs(el, x, y, thick=1)
        ET.SubElement(el, "text").text = p.name
        ET.SubElement(el, "ellipse", w=_f(w), h=_f(h))
        ET.SubElement(el, "token", x="-10.000000", y="0.000000")
        ET.SubElement(el, "marking", x="0.000000", y="0.000000", hidden="false")
        csname = self.cs_name(p.colour_set)
        t = ET.SubElement(el, "type", id=self.ids())
        _attrs(t, x + w / 2 + text_width(csname) / 2, y - h / 2 - 8, thick=0)
        _text(t, csname)
        init = ""
        if p.init:
            try:
                init = ml_multiset(p.init, p.colour_set, self._time_literal)
            except MLValueError as e:
                raise CPNToolsError(f"place {p.module.name}'{p.name}: the initial marking cannot be written: {e}") \
                    from None
        im = ET.SubElement(el, "initmark", id=self.ids())
        iw = min(text_width(init), 400.0)
        _attrs(im, x + w / 2 + iw / 2, y + h / 2 + 8, thick=0)
        _text(im, init)
        if p.port:
            port = ET.SubElement(el, "port", id=self.ids(), type=_PORT[p.port])
            _attrs(port, x - w / 2 + 8, y - h / 2 + 2, thick=0)
        if p.fusion:
            fu = ET.SubElement(el, "fusioninfo", id=self.ids(), name=p.fusion)
            _attrs(fu, x - w / 2 - text_width(p.fusion) / 2, y - h / 2, thick=0)
        return el

    def _trans_head(self, name: str, pos: tuple[float, float], size: tuple[float, float], thick: int,
                    obj: Any) -> ET.Element:
        x, y = pos
        w, h = size
        tid = self.ids()
        self.node_ids[id(obj)] = tid
        el = ET.Element("trans", id=tid, explicit="false")
        _attrs(el, x, y, thick=thick)
        ET.SubElement(el, "text").text = name
        ET.SubElement(el, "box", w=_f(w), h=_f(h))
        return el

    def _trans_labels(self, el: ET.Element, pos: tuple[float, float], size: tuple[float, float],
                      texts: dict) -> None:
        x, y = pos
        w, h = size
        ET.SubElement(el, "binding", x="7.200000", y="-3.000000")
        places = {
            "cond": (x - w / 2 - text_width(texts.get("cond", "")) / 2, y + h / 2 + 10),
            "time": (x + w / 2 + text_width(texts.get("time", "")) / 2, y + h / 2 + 10),
            "code": (x + w / 2 + text_width(texts.get("code", "")) / 2 + 4,
                     y - h / 2 - 8 * max(1, len(texts.get("code", "").splitlines()))),
            "channel": (x - w / 2 - 20, y),
            "priority": (x - w / 2 - text_width(texts.get("priority", "")) / 2, y - h / 2 - 10),
        }
        for tag in ("cond", "time", "code", "channel", "priority"):
            lab = ET.SubElement(el, tag, id=self.ids())
            _attrs(lab, *places[tag], thick=0)
            _text(lab, texts.get(tag, ""))

    def _trans(self, tr: Transition, pos: tuple[float, float], size: tuple[float, float], texts: dict) -> ET.Element:
        el = self._trans_head(tr.name, pos, size, 1, tr)
        self._trans_labels(el, pos, size, texts)
        return el

    def _subst(self, s: Substitution, pos: tuple[float, float], size: tuple[float, float]) -> ET.Element:
        el = self._trans_head(s.name, pos, size, 3, s)
        self.pending_subst.append((s, el))
        x, y = pos
        w, h = size
        sub = ET.SubElement(el, "subst", subpage=self.page_ids[id(s.submodule)], portsock="")
        info = ET.SubElement(sub, "subpageinfo", id=self.ids(), name=s.submodule.name)
        _attrs(info, x - w / 2 + text_width(s.submodule.name) / 2, y - h / 2 - 8, thick=0)
        self._trans_labels(el, pos, size, {})
        return el

    # -- arcs -----------------------------------------------------------------------
    def _arcs(self, m: Module, tvars: dict) -> list[dict]:
        """The arcs of the page: double arcs merged into BOTHDIR, parallel arcs summed,
        and the arcs from socket places to substitution transitions."""
        out: list[dict] = []
        groups: dict[tuple, dict[str, list]] = {}
        order: list[tuple] = []
        for a in m.arcs:
            key = (id(a.place), id(a.transition))
            if key not in groups:
                groups[key] = {"in": [], "out": [], "inhibitor": [], "reset": []}
                order.append(key)
            groups[key][a.kind].append(a)
        for key in order:
            g = groups[key]
            arcs_ = g["in"] + g["out"] + g["inhibitor"] + g["reset"]
            place, tr = arcs_[0].place, arcs_[0].transition
            variables = tvars.get(id(tr), {})
            where = f"{m.name}'{tr.name}, arc {place.name}"
            ins = [(a, *self._arc_ml(a, variables, where)) for a in g["in"]]
            outs = [(a, *self._arc_ml(a, variables, where)) for a in g["out"]]
            ins = self._merge(ins, where)
            outs = self._merge(outs, where)
            while ins and outs:
                # a double arc: the same inscription in and out, no time inscriptions
                pair = next(((i, o) for i in ins for o in outs
                             if i[1] == o[1] and i[0].delay is None and o[0].delay is None), None)
                if pair is None:
                    break
                ins.remove(pair[0])
                outs.remove(pair[1])
                out.append({"place": place, "trans": tr, "orientation": "BOTHDIR", "text": pair[0][1]})
            for a, ml, _ in ins:
                out.append({"place": place, "trans": tr, "orientation": "PtoT",
                            "text": self._with_delay(ml, a.delay, variables, where)})
            for a, ml, _ in outs:
                out.append({"place": place, "trans": tr, "orientation": "TtoP",
                            "text": self._with_delay(ml, a.delay, variables, where)})
            for a in g["inhibitor"]:
                self._special.append(f"{where} (inhibitor)")
                out.append({"place": place, "trans": tr, "orientation": "Inhibitor",
                            "text": "" if a.weight == 1 else str(a.weight)})
            for a in g["reset"]:
                self._special.append(f"{where} (reset)")
                out.append({"place": place, "trans": tr, "orientation": "Reset", "text": ""})
        for s in m.substitutions:
            for port in s.submodule.ports:
                socket = s.assignment.get(port.name)
                if socket is None:
                    continue
                orient = {"in": "PtoT", "out": "TtoP", "io": "BOTHDIR"}[port.port or "io"]
                if not any(d["place"] is socket and d["trans"] is s for d in out):
                    out.append({"place": socket, "trans": s, "orientation": orient, "text": ""})
        return out

    def _merge(self, arcs: list, where: str) -> list:
        """Parallel arcs in one direction with the same time inscription: one arc, the sum."""
        if len(arcs) < 2:
            return arcs
        by_delay: dict[Any, list] = {}
        for item in arcs:
            d = item[0].delay
            k = ("fn", id(d)) if callable(d) else ("v", d)
            by_delay.setdefault(k, []).append(item)
        out = []
        for items in by_delay.values():
            if len(items) == 1:
                out += items
                continue
            if any(shape == "unknown" for _, _, shape in items):
                self.warnings.append(f"{where}: {len(items)} parallel arcs kept apart (their sum is not known to "
                                     f"be a multiset expression)")
                out += items
                continue
            terms = [ml if shape == "ms" else f"1`{_paren(ml)}" for _, ml, shape in items]
            out.append((items[0][0], "++".join(terms), "ms"))
        return out

    def _arc(self, a: dict, label_pos: Any, nodes: dict) -> ET.Element:
        place, tr = a["place"], a["trans"]
        el = ET.Element("arc", id=self.ids(), orientation=a["orientation"], order="1")
        _attrs(el, 0.0, 0.0, thick=1)
        ET.SubElement(el, "arrowattr", headsize="1.200000", currentcyckle="2")
        ET.SubElement(el, "transend", idref=self.node_ids[id(tr)])
        ET.SubElement(el, "placeend", idref=self.node_ids[id(place)])
        if label_pos is None:
            (px, py), (tx, ty) = nodes[f"p{id(place)}"], nodes[f"t{id(tr)}"]
            label_pos = ((px + tx) / 2 + 10, (py + ty) / 2 + 10)
        an = ET.SubElement(el, "annot", id=self.ids())
        _attrs(an, label_pos[0], label_pos[1], thick=0)
        _text(an, a["text"])
        return el

    # -- the rest of the net ------------------------------------------------------------
    def _fusion(self, modules: list[Module]) -> list[ET.Element]:
        sets: dict[str, list[str]] = {}
        for m in modules:
            for p in m.places:
                if p.fusion:
                    sets.setdefault(p.fusion, []).append(self.node_ids[id(p)])
        out = []
        for name, members in sets.items():
            f = ET.Element("fusion", id=self.ids(), name=name)
            for i in members:
                ET.SubElement(f, "fusion_elm", idref=i)
            out.append(f)
        return out

    def _instances(self) -> tuple[ET.Element, list[str]]:
        for s, el in self.pending_subst:
            pairs = []
            for port in s.submodule.ports:
                socket = s.assignment.get(port.name)
                if socket is not None:
                    pairs.append(f"({self.node_ids[id(port)]},{self.node_ids[id(socket)]})")
            el.find("subst").set("portsock", "".join(pairs))  # type: ignore[union-attr]
        inst = ET.Element("instances")
        tops = []

        def visit(parent: ET.Element, m: Module) -> None:
            for s in m.substitutions:
                child = ET.SubElement(parent, "instance", id=self.ids(), trans=self.node_ids[id(s)])
                visit(child, s.submodule)

        for top in self._prime():
            el = ET.SubElement(inst, "instance", id=self.ids(), page=self.page_ids[id(top)])
            tops.append(el.get("id", ""))
            visit(el, top)
        return inst, tops

    def _options(self, cpnet: ET.Element) -> None:
        opts = ET.SubElement(cpnet, "options")
        o = ET.SubElement(opts, "option", name="realtimestamp")
        ET.SubElement(ET.SubElement(o, "value"), "boolean").text = "true" if self.realtime else "false"
        o = ET.SubElement(opts, "option", name="outputdirectory")
        ET.SubElement(ET.SubElement(o, "value"), "text").text = "<same as model>"

    def _binders(self, cpnet: ET.Element, top_ids: list[str]) -> None:
        binders = ET.SubElement(cpnet, "binders")
        b = ET.SubElement(binders, "cpnbinder", id=self.ids(), x="200", y="50", width="700", height="600")
        sheets = ET.SubElement(b, "sheets")
        for i in top_ids:
            sh = ET.SubElement(sheets, "cpnsheet", id=self.ids(), panx="0.000000", pany="0.000000",
                               zoom="1.000000", instance=i)
            ET.SubElement(ET.SubElement(sh, "zorder"), "position", value="0")
        z = ET.SubElement(b, "zorder")
        for k in range(len(top_ids)):
            ET.SubElement(z, "position", value=str(k))

