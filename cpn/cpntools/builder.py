"""Building the engine's modules from a read .cpn document.

* A page becomes a :class:`cpn.Module` named like the page (white space
  becomes ``_``, as in CPN Tools' reports); places and transitions are named
  the same way (``Packets\\nTo Send`` -> ``Packets_To_Send``), so instances
  read ``Protocol'Packets_To_Send 1``.
* Substitution transitions become :meth:`cpn.Module.substitute` calls with
  the ``portsock`` assignment, in the order of CPN Tools' instance tree, so
  page instances are numbered as CPN Tools numbers them.  Several prime
  pages with nodes are put under a synthetic top module; prime pages
  without nodes (query pages) are left out.
* Input-arc inscriptions that are patterns (variables, constants, tuples,
  records, union constructors, ``k`p``, ``p1 ++ p2``) become engine
  patterns, which bind variables by matching tokens; every other inscription
  becomes a translated Python function.  A top-level ``e @+ d`` on an output
  arc is the arc's delay; ``@+`` inside an expression makes a timed multiset.
* Guards (``[g1, g2]``), time inscriptions (``@+d``), code segments
  (``input``/``output``/``action``) and priorities are translated too.
"""

# Long by design: one builder from the parsed .cpn document to a cpn.Net, page by page: its steps share the maps from CPN Tools ids to model elements.

from __future__ import annotations

import os
from typing import Any

from .. import inscriptions as I
from ..colours import ColourSet
from ..errors import CPNError
from ..module import Module, Place, Transition
from ..multiset import MultiSet, TimedMultiSet
from . import syntax as S
from .declarations import declare_all
from .document import ArcElement, CpnDocument, Page, TransElement
from .errors import CPNToolsError, MLError, Unsupported
from .model import CPNToolsNet, CpnInfo, InscriptionRecord
from .runtime import arc_value
from .translate import Derived, MLEnv, _Unit

__all__ = ["build_net"]


def build_net(doc: CpnDocument, path: str, overrides: dict[str, Any]) -> CPNToolsNet:
    return _Builder(doc, path, overrides).build()


def _shape(e: Any) -> str:
    """'ms' when an expression surely yields a multiset, 'value' for one token, else 'unknown'."""
    if isinstance(e, S.Infix):
        if e.op in ("`", "++", "--", "+++", "@+", "@++"):
            return "ms"
        if e.op in ("+", "-", "*", "^", "=", "<>", "<", ">", "<=", ">=", "andalso", "orelse", "div", "mod", "/"):
            return "value"
        return "unknown"
    if isinstance(e, S.Id) and e.name == "empty":
        return "ms"
    if isinstance(e, S.If):
        a, b = _shape(e.then), _shape(e.other)
        return a if a == b else "unknown"
    if isinstance(e, (S.Tuple, S.Record, S.Const)):
        return "value"
    if isinstance(e, S.Typed):
        return _shape(e.expr)
    return "unknown"


class _Builder:
    def __init__(self, doc: CpnDocument, path: str, overrides: dict[str, Any]) -> None:
        self.doc = doc
        self.path = path
        self.file = os.path.basename(path)
        self.env = MLEnv(overrides, self.file)
        self.overrides = dict(overrides)
        self.modules: dict[str, Module] = {}
        self.module_names: set[str] = set()
        self.order: dict[str, list[str]] = {}
        self.inscriptions: dict[str, list[InscriptionRecord]] = {}
        self.random: list[str] = []
        self.used_place_overrides: set[str] = set()
        self.n_cs = 0
        self.derived: dict[str, tuple[dict, list]] = {}
        self.derived_arcs: dict[str, I.Var] = {}
        self.derived_by_label: dict[str, dict] = {}
        self.code_outputs: dict[str, list[str]] = {}
        self.module_name = ""
        self.tvars: dict = {}
        self.tguard: list = []
        self.arc_ml: dict = {}

    # ------------------------------------------------------------------
    def build(self) -> CPNToolsNet:
        declare_all(self.env, self.doc.declarations, self.file)
        for pid, tree in self.doc.instances:
            self._note_order(pid, tree)
        tops = [pid for pid in self.doc.prime_pages if not self.doc.pages[pid].empty]
        if not tops:
            raise CPNToolsError(f"{self.file}: no prime page has places or transitions")
        top_modules = [self._module(pid, []) for pid in tops]
        if len(top_modules) == 1:
            top = top_modules[0]
        else:
            name = "Net"
            while name in self.module_names:
                name += "_"
            top = Module(name)
            for m in top_modules:
                top.substitute(m.name, m, {})
        unused = [k for k in self.overrides if k not in self.env.used_overrides and k not in self.used_place_overrides]
        if unused:
            vals = sorted(n for n, g in self.env.names.items() if g.kind in ("val", "fun") and not callable(g.value))
            raise CPNToolsError(
                f"{self.file}: --param {', '.join(unused)}: no val, globref or place of that name; "
                f"vals and globrefs: {vals[:30]}; places: {sorted(self._place_names())[:30]}")
        try:
            net = CPNToolsNet(top, declarations=list(self.env.var_names.values()),
                              name=os.path.splitext(self.file)[0])
        except CPNToolsError:
            raise
        except CPNError as e:
            raise CPNToolsError(f"{self.file}: {e}") from None
        net.cpn = CpnInfo(
            path=self.path, version=self.doc.version,
            pages={pid: m.name for pid, m in self.modules.items()}, top_pages=tops,
            overrides=dict(self.overrides), warnings=list(self.env.warnings), monitors=list(self.doc.monitors),
            random=self.random, inscriptions=self.inscriptions, declarations=dict(self.env.sources), env=self.env,
            derived=self.derived_by_label, code_outputs=self.code_outputs, document=self.doc, arc_ml=self.arc_ml)
        for iid, (pid, k) in self.doc.page_instances.items():
            m = self.modules.get(pid)
            if m is None:
                continue
            page = self.doc.pages[pid]
            for pe in page.places:
                net.cpn.node_names[(pe.id, iid)] = ("place", f"{m.name}'{pe.name} {k}")
            for te in page.transitions:
                if not te.subpage:
                    net.cpn.node_names[(te.id, iid)] = ("transition", f"{m.name}'{te.name} {k}")
        return net

    def _place_names(self) -> set[str]:
        return {p.name for pg in self.doc.pages.values() for p in pg.places}

    def _note_order(self, pid: str, tree: list) -> None:
        page = self.doc.pages.get(pid)
        if page is None:
            return
        trans = {t.id: t for t in page.transitions}
        if pid not in self.order:
            self.order[pid] = [tid for tid, _ in tree if tid in trans]
        for tid, sub in tree:
            t = trans.get(tid)
            if t is not None and t.subpage:
                self._note_order(t.subpage, sub)

    # ------------------------------------------------------------------
    def _module(self, pid: str, stack: list[str]) -> Module:
        if pid in self.modules:
            return self.modules[pid]
        page = self.doc.pages.get(pid)
        if page is None:
            raise CPNToolsError(f"{self.file}: a substitution transition refers to page {pid!r}, which does not exist")
        if pid in stack:
            names = " -> ".join(self.doc.pages[p].name for p in stack + [pid])
            raise CPNToolsError(f"{self.file}: page {page.name} contains itself: {names}")
        name = page.name
        while name in self.module_names:
            name += "_"
        self.module_names.add(name)
        m = Module(name)
        self.module_name = name
        places: dict[str, Place] = {}
        for pe in page.places:
            places[pe.id] = self._place(m, page, pe)
        trans: dict[str, Transition] = {}
        substs: list[TransElement] = []
        by_trans: dict[str, list[ArcElement]] = {}
        for a in page.arcs:
            by_trans.setdefault(a.trans, []).append(a)
        for te in page.transitions:
            if te.subpage:
                substs.append(te)
            else:
                self.tvars = self._derived(page, te, by_trans.get(te.id, []), places)
                trans[te.id] = self._transition(m, page, te)
        for te in page.transitions:
            if te.subpage:
                continue
            self.tvars, self.tguard = self.derived[te.id]
            for a in by_trans.get(te.id, []):
                if a.place not in places:
                    raise CPNToolsError(f"{self.file}: page {page.name}: arc {a.id} refers to place {a.place!r}, "
                                        f"which is not on the page")
                self._arc(m, page, te, trans[te.id], places[a.place], a)
        order = self.order.get(pid, [])
        substs.sort(key=lambda t: order.index(t.id) if t.id in order else len(order))
        for te in substs:
            sub = self._module(te.subpage, stack + [pid])  # type: ignore[arg-type]
            self.module_name = name
            subpage = self.doc.pages[te.subpage]  # type: ignore[index]
            port_names = {p.id: p.name for p in subpage.places}
            assignment = {}
            for port, socket in te.portsock:
                if port not in port_names or socket not in places:
                    raise CPNToolsError(
                        f"{self.file}: page {page.name}, substitution transition {te.name}: the port/socket "
                        f"pair ({port}, {socket}) does not name a place of page {subpage.name} and a place of "
                        f"page {page.name}")
                assignment[port_names[port]] = places[socket]
            try:
                m.substitute(te.name, sub, assignment)
            except CPNError as e:
                raise CPNToolsError(f"{self.file}: page {page.name}, substitution transition {te.name}: {e}") from None
        self.modules[pid] = m
        return m

    # -- places ---------------------------------------------------------
    def _colour_set(self, name: str, where: str) -> ColourSet:
        g = self.env.names.get(name)
        if g is not None and g.kind == "colset":
            return g.cs  # type: ignore[return-value]
        if g is not None and g.kind == "poison" and g.error is not None:
            raise CPNToolsError(f"colour set {name} cannot be used: {g.error.message}", where,
                                g.error.text, g.error.pos)
        from .declarations import _STANDARD, _standard

        if name in _STANDARD:
            return _standard(name, _STANDARD[name])
        raise CPNToolsError(f"unknown colour set {name!r}", where, name, 0)

    def _place(self, m: Module, page: Page, pe: Any) -> Place:
        where = f"{self.file}: page {page.name}, place {pe.name}"
        cs = self._colour_set(pe.type, where + ", colour set")
        init: Any = None
        key = next((k for k in (f"{page.name}'{pe.name}", pe.name) if k in self.overrides
                    and k not in self.env.used_overrides), None)
        if key is not None:
            self.used_place_overrides.add(key)
            v = self.overrides[key]
            if isinstance(v, int) and not isinstance(v, bool) and cs.is_finite and cs.size == 1:
                init = MultiSet({cs.all()[0]: v})
            elif isinstance(v, str):
                init = self._marking(v, cs, where + f", initial marking (--param {key})")
            elif isinstance(v, MultiSet):
                init = v
            else:
                init = arc_value(tuple(v) if isinstance(v, list) else v, cs)
                if not isinstance(init, MultiSet):
                    init = MultiSet._make({init: 1})
        elif pe.init.strip():
            init = self._marking(pe.init, cs, where + ", initial marking")
        try:
            return m.place(pe.name, cs, init=init, port=pe.port, fusion=pe.fusion)
        except CPNError as e:
            raise CPNToolsError(f"{where}: {e}") from None

    def _marking(self, text: str, cs: ColourSet, where: str) -> MultiSet:
        v = self.env.evaluate(text, where)
        v = arc_value(v, cs)
        if isinstance(v, TimedMultiSet):
            if not cs.timed:
                raise CPNToolsError(f"a timed initial marking for the untimed colour set {cs.name}", where, text)
            return v
        if not isinstance(v, MultiSet):
            if v not in cs:
                raise CPNToolsError(f"the initial marking {v!r} is not a multiset of colour set {cs.describe()}",
                                    where, text)
            v = MultiSet._make({v: 1})
        for x in v.distinct():
            if x not in cs:
                raise CPNToolsError(f"the initial marking holds {x!r}, which is not in colour set {cs.describe()}",
                                    where, text)
        return v

    # -- transitions -------------------------------------------------------
    def _record(self, m: Module, tname: str, what: str, ml: str, python: str) -> None:
        self.inscriptions.setdefault(f"{m.name}'{tname}", []).append(InscriptionRecord(what, ml, python))

    def _parse(self, text: str, where: str) -> Any:
        try:
            return S.parse_expression(text)
        except CPNToolsError as e:
            raise e.located(where, text) from None

    def _transition(self, m: Module, page: Page, te: TransElement) -> Transition:
        where = f"{self.file}: page {page.name}, transition {te.name}"
        self.tvars, self.tguard = self.derived[te.id]
        variables = self.tvars
        if te.channel.strip():
            raise Unsupported("synchronous channels are not supported", where + ", channel", te.channel,
                              len(te.channel) - len(te.channel.lstrip()))
        guards = []
        if te.guard.strip():
            node = self._parse(te.guard, where + ", guard")
            items = node.items if isinstance(node, S.ListE) else [node]
            for item in items:
                tr = self.env.function(te.guard, where + ", guard", item, variables)
                self._no_time(tr, te.guard, where + ", guard", item, "a guard")
                guards.append(tr.fn)
                self._record(m, te.name, "guard", te.guard if len(items) == 1 else te.guard[item.pos:item.end],
                             tr.source)
        for text, tr in self.tguard:
            guards.append(tr.fn)
            self._record(m, te.name, "guard from the pattern of an input arc", text, tr.source)
        delay: Any = 0
        if te.time.strip():
            text = te.time
            body = text.strip()
            off = len(text) - len(text.lstrip())
            if not body.startswith("@+"):
                raise MLError("a time inscription must read '@+ delay'", where + ", time", text, off)
            skip = 3 if body.startswith("@++") else 2
            node = self._parse(" " * (off + skip) + body[skip:], where + ", time")
            delay = self._delay(node, text, where + ", time", m, te.name, "time inscription")
        code = None
        outputs: tuple = ()
        if te.code.strip():
            code, outputs = self._code(m, te, where + ", code segment")
        priority = 1000
        if te.priority.strip():
            priority = self.env.evaluate(te.priority, where + ", priority")
            if not isinstance(priority, int) or isinstance(priority, bool):
                raise MLError(f"a priority must be an int, got {priority!r}", where + ", priority", te.priority, 0)
        try:
            return m.transition(te.name, guard=guards or None, code=code, outputs=outputs, delay=delay,
                                priority=priority)
        except CPNError as e:
            raise CPNToolsError(f"{where}: {e}") from None

    def _no_time(self, tr: Any, text: str, where: str, node: Any, what: str) -> None:
        if tr.time:
            raise Unsupported(f"time() cannot be used in {what}: the engine decides enabling before the time of "
                              f"the occurrence is known", where, text, node.pos)
        if tr.random:
            raise Unsupported(f"random distribution functions cannot be used in {what} (it is evaluated "
                              f"whenever enabling is tested)", where, text, node.pos)

    def _delay(self, node: Any, text: str, where: str, m: Module, tname: str, what: str) -> Any:
        tr = self.env.function(text, where, node, self.tvars)
        if not tr.params and not tr.random:
            value = self.env.run(tr.fn, (), text, where, node)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise MLError(f"a time delay must be a number, got {value!r}", where, text, node.pos)
            self._record(m, tname, what, text, f"{value!r}")
            return value
        if tr.random:
            self.random.append(where)
        self._record(m, tname, what, text, tr.source)
        return tr.fn

    def _code(self, m: Module, te: TransElement, where: str) -> tuple[Any, tuple]:
        text = te.code
        try:
            inputs, outputs, action, pos = S.parse_code(text)
        except CPNToolsError as e:
            raise e.located(where, text) from None
        variables = self.tvars
        for n in inputs + outputs:
            if n not in variables:
                raise MLError(f"{n!r} is not a declared variable (var)", where, text, pos.get(n))
        if action is None:
            raise MLError("the code segment has no 'action'", where, text, 0)
        tr = self.env.function(text, where, action, {n: variables[n] for n in inputs})
        if tr.random:
            self.random.append(where)
        self._record(m, te.name, "code segment", text, tr.source)
        if outputs:
            self.code_outputs[f"{m.name}'{te.name}"] = list(outputs)
        return tr.fn, tuple(variables[n].name for n in outputs)

    # -- arcs ---------------------------------------------------------------
    def _arc(self, m: Module, page: Page, te: TransElement, t: Transition, place: Place, a: ArcElement) -> None:
        arrow = {"PtoT": f"{place.name} -> {te.name}", "TtoP": f"{te.name} -> {place.name}",
                 "BOTHDIR": f"{place.name} <-> {te.name}"}.get(a.orientation)
        where = f"{self.file}: page {page.name}, arc {arrow}"
        if a.orientation.lower() in ("inhibitor", "reset"):  # CPN Tools 4
            self._special_arc(m, page, te, t, place, a)
            return
        if arrow is None:
            raise Unsupported(f"arcs of kind {a.orientation!r} are not supported (PtoT, TtoP, BOTHDIR are)",
                              f"{self.file}: page {page.name}, arc {a.id}")
        text = a.annot
        cs = place.colour_set
        self.arc_id = a.id
        before = len(m.arcs)
        try:
            self._arc_inscriptions(m, te, t, place, a, text, cs, where)
        finally:
            if a.id in self.derived_arcs:
                for arc in m.arcs[before:]:
                    self.arc_ml[arc] = text

    def _special_arc(self, m: Module, page: Page, te: TransElement, t: Transition, place: Place,
                     a: ArcElement) -> None:
        kind = a.orientation.lower()
        where = f"{self.file}: page {page.name}, {kind} arc {place.name} - {te.name}"
        text = a.annot.strip()
        try:
            if kind == "reset":
                if text:
                    raise MLError("a reset arc takes no inscription", where, a.annot)
                m.reset(place, t)
                return
            weight = 1
            if text:
                weight = self.env.evaluate(text, where)
                if not isinstance(weight, int) or isinstance(weight, bool) or weight < 1:
                    raise MLError(f"the inscription of an inhibitor arc must be a positive int, got {weight!r}",
                                  where, a.annot)
            m.inhibitor(place, t, weight)
        except CPNToolsError:
            raise
        except CPNError as e:
            raise CPNToolsError(str(e), where, a.annot) from None

    def _arc_inscriptions(self, m: Module, te: TransElement, t: Transition, place: Place, a: ArcElement,
                          text: str, cs: ColourSet, where: str) -> None:
        try:
            if not text.strip():
                if cs.kind != "unit" and not (cs.is_finite and cs.size == 1):
                    raise MLError(f"the arc has no inscription, but place {place.name} has colour set "
                                  f"{cs.describe()} (only a unit place may omit it)", where)
                if a.orientation == "BOTHDIR":
                    m.arc(place, t, None, both=True)
                elif a.orientation == "PtoT":
                    m.arc(place, t, None)
                else:
                    m.arc(t, place, None)
                return
            node = self._parse(text, where)
            if a.orientation in ("PtoT", "BOTHDIR"):
                ins, idelay, plain = self._input(node, text, where, cs, m, te.name, place.name)
                if a.orientation == "PtoT":
                    m.arc(place, t, ins, delay=idelay)
                    return
                if plain and idelay is None:
                    m.arc(place, t, ins, both=True)
                    return
                m.arc(place, t, ins, delay=idelay)
            outs, odelay = self._output(node, text, where, cs, m, te.name, place.name)
            m.arc(t, place, outs, delay=odelay)
        except CPNToolsError:
            raise
        except CPNError as e:
            raise CPNToolsError(str(e), where, text) from None

    def _split_delay(self, node: Any) -> tuple[Any, Any]:
        if isinstance(node, S.Infix) and node.op in ("@+", "@++"):
            return node.left, node.right
        return node, None

    def _input(self, node: Any, text: str, where: str, cs: ColourSet, m: Module, tname: str, pname: str
               ) -> tuple[Any, Any, bool]:
        expr, dnode = self._split_delay(node)
        delay = None
        if dnode is not None:
            tr = self.env.function(text, where, dnode, self.tvars)
            if tr.params or tr.random:
                raise Unsupported("the time inscription of an input arc must be a constant", where, text, dnode.pos)
            delay = self.env.run(tr.fn, (), text, where, dnode)
        if self.arc_id in self.derived_arcs:
            hidden = self.derived_arcs[self.arc_id]
            self._record(m, tname, f"input arc from {pname} (binds {hidden.name}; the variables of the "
                         f"ML pattern are parts of it)", text, repr(hidden))
            return hidden, delay, True
        pat = self._pattern(expr, cs, output=False)
        if pat is not None:
            self._record(m, tname, f"input arc from {pname} (a pattern)", text, repr(pat))
            return pat, delay, self._pattern(expr, cs, output=True) is not None
        fn = self._expression(expr, text, where, cs)
        self._no_time(fn, text, where, expr, "an input arc")
        self._record(m, tname, f"input arc from {pname}", text, fn.source)
        return fn.fn, delay, False

    def _output(self, node: Any, text: str, where: str, cs: ColourSet, m: Module, tname: str, pname: str
                ) -> tuple[Any, Any]:
        expr, dnode = self._split_delay(node)
        delay = None
        if dnode is not None:
            delay = self._delay(dnode, text, where + " (delay)", m, tname, f"delay of the arc to {pname}")
        pat = self._pattern(expr, cs, output=True)
        if pat is not None:
            self._record(m, tname, f"output arc to {pname} (a pattern)", text, repr(pat))
            return pat, delay
        fn = self._expression(expr, text, where, cs)
        if fn.random:
            self.random.append(where)
        self._record(m, tname, f"output arc to {pname}", text, fn.source)
        return fn.fn, delay

    def _expression(self, expr: Any, text: str, where: str, cs: ColourSet) -> Any:
        wrap = ""
        if _shape(expr) == "unknown":
            self.n_cs += 1
            name = f"_pcs{self.n_cs}"
            self.env.ns[name] = cs
            wrap = "_arc_value({}, " + name + ")"
        return self.env.function(text, where, expr, self.tvars, wrap=wrap)

    # -- ML patterns the engine cannot match: x::xs ----------------------------------
    def _derived(self, page: Page, te: TransElement, arcs: list[ArcElement], places: dict) -> tuple[dict, list]:
        """The variables of *te* (the declared ones, and those bound by input-arc
        patterns such as ``x::xs``, derived from a hidden variable) and the guards
        those patterns add."""
        self.tvars = dict(self.env.var_names)
        self.tguard = []
        engine_vars: set[str] = set()
        pending = []
        for a in arcs:
            if a.orientation not in ("PtoT", "BOTHDIR") or not a.annot.strip() or a.place not in places:
                continue
            try:
                node = S.parse_expression(a.annot)
            except CPNToolsError:
                continue  # reported when the arc is read
            expr, _ = self._split_delay(node)
            cs = places[a.place].colour_set
            pat = self._pattern(expr, cs, output=False)
            if pat is not None:
                for _, term in I.term_list(pat):
                    if isinstance(term, I.Pattern):
                        engine_vars.update(term.variables())
                continue
            mp = _ml_pattern(expr, self.env, self.env.var_names)
            if mp is not None:
                pending.append((a, expr, mp, cs, places[a.place].name))
        derived: dict = {}
        guards: list = []
        for a, expr, mp, cs, pname in pending:
            base = "".join(ch if (ch.isalnum() or ch == "_") else {":": "\u02d0", "'": "\u02b9"}.get(ch, "")
                           for ch in a.annot)
            base = base.lstrip("_0123456789") or "token"
            name, i = base, 1
            while name in self.env.var_names or any(getattr(v, "var", v).name == name for v in derived.values()):
                i += 1
                name = f"{base}{i}"
            hidden = I.Var(name, cs)
            unit = _Unit(self.env, a.annot, "", None)
            scope: dict = {}
            conds, binds = unit.pattern(mp, "{0}", scope)
            checks = list(conds)
            for ml_name, py in scope.items():
                path = next(b.split(" = ", 1)[1] for b in binds if b.startswith(py + " = "))
                if ml_name in engine_vars or ml_name in derived:
                    other = self.env.var_names[ml_name].name if ml_name in engine_vars else None
                    if other is None:
                        prev = derived[ml_name]
                        checks.append(f"{prev.path.format(prev.var.name)} == {path}")
                    else:
                        checks.append(f"{other} == {path}")
                else:
                    derived[ml_name] = Derived(hidden, path)
            self.derived_arcs[a.id] = hidden
            if checks:
                guards.append((a.annot, checks, hidden))
        self.tvars.update(derived)
        self.tguard = []
        for text, checks, hidden in guards:
            cond = " and ".join(c.replace("{0}", hidden.name) for c in checks)
            params = [hidden.name] + [v.name for v in self.env.var_names.values()
                                      if v.name != hidden.name and _mentions(cond, v.name)]
            self.env._n += 1
            fname = f"_pguard{self.env._n}"
            src = f"def {fname}({', '.join(params)}):\n    return {cond}"
            fn = self.env._exec(src, f"page {page.name}, transition {te.name}, pattern {text}")[fname]
            fn.__cpn_implied__ = True  # implied by the ML pattern of the arc; not written back
            self.tguard.append((text, _Guard(fn, src)))
        self.derived[te.id] = (self.tvars, self.tguard)
        if derived:
            self.derived_by_label[f"{self.module_name}'{te.name}"] = derived
        return self.tvars

    # -- patterns -------------------------------------------------------------
    def _pattern(self, e: Any, cs: ColourSet | None, output: bool, top: bool = True) -> Any:
        """The engine pattern of an arc inscription, or None when it is an expression."""
        env = self.env
        if isinstance(e, S.Typed):
            return self._pattern(e.expr, cs, output, top)
        if isinstance(e, S.Id):
            if e.name in self.tvars:
                v = self.tvars[e.name]
                return None if isinstance(v, Derived) else v
            g = env.names.get(e.name)
            if g is None:
                if e.name in ("true", "false"):
                    return I.Const(e.name == "true")
                return None
            if g.kind in ("enum", "con0"):
                return I.Const(g.value)
            if g.kind == "val" and not callable(g.value):
                v = g.value
                if isinstance(v, MultiSet):
                    return v if top and not isinstance(v, TimedMultiSet) else None
                try:
                    hash(v)
                except TypeError:
                    return None
                if type(v) is tuple and cs is not None and v not in cs:
                    return None  # an ML list used as a multiset
                return I.Const(v)
            return None
        if isinstance(e, S.Const):
            return I.Const(e.value)
        if isinstance(e, S.Tuple):
            comps = _components(cs)
            if comps is None or len(comps) != len(e.items):
                return None
            items = [self._pattern(i, c, output, False) for i, c in zip(e.items, comps)]
            if any(i is None or isinstance(i, (I.Copies, I.Sum, MultiSet)) for i in items):
                return None
            return I.Tuple(*items)
        if isinstance(e, S.Record) and not output:
            base = _base(cs)
            fields = getattr(base, "fields", None)
            labels = [k for k, _ in e.fields]
            if fields is None or set(labels) != set(fields):
                return None
            vals = dict(e.fields)
            items = [self._pattern(vals[f], fields[f], output, False) for f in fields]
            if any(i is None or isinstance(i, (I.Copies, I.Sum, MultiSet)) for i in items):
                return None
            return I.Tuple(*items)
        if isinstance(e, S.App) and isinstance(e.fn, S.Id) and e.fn.name not in self.tvars:
            g = env.names.get(e.fn.name)
            if g is None:
                return None
            if g.kind == "index" and isinstance(e.arg, S.Const) and isinstance(e.arg.value, int):
                try:
                    return I.Const(g.cs(e.arg.value))  # type: ignore[misc]
                except CPNError:
                    return None
            if g.kind == "con" and not output:
                inner = self._pattern(e.arg, g.cs, output, False)
                if inner is None or isinstance(inner, (I.Copies, I.Sum, MultiSet)):
                    return None
                return I.Tuple(I.Const(g.tag), inner)
            return None
        if isinstance(e, S.Infix) and top:
            if e.op == "`" and isinstance(e.left, S.Const) and isinstance(e.left.value, int) and e.left.value >= 0:
                inner = self._pattern(e.right, cs, output, False)
                if inner is None or isinstance(inner, MultiSet):
                    return None
                return I.Copies(e.left.value, inner)
            if e.op == "++":
                a = self._pattern(e.left, cs, output, True)
                b = self._pattern(e.right, cs, output, True)
                if a is None or b is None or isinstance(a, MultiSet) or isinstance(b, MultiSet):
                    return None
                return I.Sum(a, b)
        return None


class _Guard:
    def __init__(self, fn: Any, source: str) -> None:
        self.fn = fn
        self.source = source


def _mentions(code: str, name: str) -> bool:
    import re

    return re.search(r"(?<![\w.])" + re.escape(name) + r"(?!\w)", code) is not None


def _ml_pattern(e: Any, env: MLEnv, variables: dict) -> Any:
    """The ML pattern an input-arc expression is, when it is one (variables,
    constants, tuples, lists, ``::``, records, constructors) and uses ``::`` or
    a list; else None."""
    found = [False]

    def go(x: Any) -> Any:
        if isinstance(x, S.Typed):
            return go(x.expr)
        if isinstance(x, S.Id):
            if x.name in variables:
                return S.PVar(x.name, pos=x.pos, end=x.end)
            g = env.names.get(x.name)
            if g is not None and g.kind in ("enum", "con0"):
                return S.PVar(x.name, pos=x.pos, end=x.end)
            raise ValueError
        if isinstance(x, S.Const):
            return S.PConst(x.value, x.kind, pos=x.pos, end=x.end)
        if isinstance(x, S.Tuple):
            return S.PTuple([go(i) for i in x.items], pos=x.pos, end=x.end)
        if isinstance(x, S.ListE):
            found[0] = True
            return S.PList([go(i) for i in x.items], pos=x.pos, end=x.end)
        if isinstance(x, S.Record):
            return S.PRecord([(k, go(v)) for k, v in x.fields], pos=x.pos, end=x.end)
        if isinstance(x, S.Infix) and x.op == "::":
            found[0] = True
            return S.PCons(go(x.left), go(x.right), pos=x.pos, end=x.end)
        if isinstance(x, S.App) and isinstance(x.fn, S.Id):
            g = env.names.get(x.fn.name)
            if g is not None and g.kind in ("con", "index"):
                return S.PCon(x.fn.name, go(x.arg), pos=x.pos, end=x.end)
        raise ValueError

    try:
        p = go(e)
    except ValueError:
        return None
    return p if found[0] else None


def _base(cs: ColourSet | None) -> ColourSet | None:
    while cs is not None and getattr(cs, "kind", "") in ("alias", "subset"):
        cs = cs.base  # type: ignore[attr-defined]
    return cs


def _components(cs: ColourSet | None) -> tuple | None:
    base = _base(cs)
    return getattr(base, "components", None)
