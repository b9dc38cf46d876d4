"""Reading symmetric nets (``symmetricnet``) as coloured nets -- not unfolded.

Sorts become colour sets:

=========================  =====================================================
PNML sort                  colour set
=========================  =====================================================
``dot``                    :data:`cpn.UNIT` (value ``()``)
``bool``                   :data:`cpn.BOOL`
``cyclicenumeration``,     ``colours.enum`` when every constant name is an
``finiteenumeration``      identifier (values are the names), else
                           ``colours.index`` over the names when they are
                           consecutive integers, else over ``1..n``
``finiteintrange a..b``    ``colours.integer(name, a, b)``
``productsort``            ``colours.product`` (values are tuples)
``usersort``               the named sort it refers to (the same colour set)
=========================  =====================================================

Terms are read into :mod:`cpn.pnml.terms` nodes, checked against the sort
they must have (place sort, tuple component, variable sort) and translated
into patterns or generated callables.  Every declared variable is passed to
:class:`cpn.Net` as a declaration, so that variables bound by no input arc
are enumerated over their sort.  Declarations may come before or after the
pages.

>>> from cpn.pnml import loads
>>> net = loads('''<pnml><net id="n" type="http://www.pnml.org/version-2009/grammar/symmetricnet">
... <page id="g">
...   <place id="p"><type><structure><usersort declaration="C"/></structure></type>
...     <hlinitialMarking><structure><all><usersort declaration="C"/></all></structure></hlinitialMarking></place>
...   <transition id="t"/>
...   <arc id="a1" source="p" target="t"><hlinscription><structure><variable refvariable="x"/></structure></hlinscription></arc>
...   <arc id="a2" source="t" target="p"><hlinscription><structure>
...     <successor><subterm><variable refvariable="x"/></subterm></successor></structure></hlinscription></arc>
... </page>
... <declaration><structure><declarations>
...   <namedsort id="C" name="C"><cyclicenumeration>
...     <feconstant id="c1" name="red"/><feconstant id="c2" name="green"/></cyclicenumeration></namedsort>
...   <variabledecl id="x" name="x"><usersort declaration="C"/></variabledecl>
... </declarations></structure></declaration></net></pnml>''')
>>> net.enabled(net.initial_state)
[(n't 1, <x=red>), (n't 1, <x=green>)]
"""

from __future__ import annotations

import contextlib
import keyword
import re
import xml.etree.ElementTree as ET
from typing import Any

from .. import colours
from ..colours import BOOL, UNIT, ColourSet
from ..errors import CPNError
from ..inscriptions import Var
from ..module import Module
from ..net import Net
from .document import MAX_DIGITS, Document, child, children, describe, integer, local, module_name, node_names
from .errors import PNMLError
from .terms import (
    Add,
    All,
    And,
    BoolConst,
    Cmp,
    COMPARISONS,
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
    arc_inscription,
    closed_value,
    guards,
    variables,
)

__all__ = ["SymmetricReader", "build_symmetric"]

_DIGITS = re.compile(rf"-?[0-9]{{1,{MAX_DIGITS}}}")

SORT_TAGS = ("usersort", "dot", "bool", "cyclicenumeration", "finiteenumeration", "finiteintrange", "productsort")
CONSTANT_TAGS = ("useroperator", "dotconstant", "finiteintrangeconstant", "numberconstant", "booleanconstant")
VALUE_TAGS = ("variable", "successor", "predecessor", "tuple") + CONSTANT_TAGS
MULTISET_TAGS = ("numberof", "add", "subtract", "all", "empty")
BOOLEAN_TAGS = ("and", "or", "not", "imply", "booleanconstant") + tuple(COMPARISONS)


def _identifier(name: str, taken: set[str]) -> str:
    s = re.sub(r"\W", "_", name)
    if not s or s[0].isdigit() or s[0] == "_":
        s = "v" + s
    if keyword.iskeyword(s) or s == "now":  # "now" is the engine's model-time parameter
        s += "_"
    base, i = s, 2
    while s in taken:
        s = f"{base}_{i}"
        i += 1
    taken.add(s)
    return s


def _kind(cs: ColourSet) -> str:
    return getattr(cs, "kind", "")


def _same_sort(a: ColourSet, b: ColourSet) -> bool:
    if a is b:
        return True
    if _kind(a) == "alias":
        return _same_sort(a.base, b)  # type: ignore[attr-defined]
    if _kind(b) == "alias":
        return _same_sort(a, b.base)  # type: ignore[attr-defined]
    return _kind(a) == _kind(b) == "unit"


class SymmetricReader:
    """Sorts, variables and constants of one symmetric-net document, and its terms."""

    def __init__(self, doc: Document) -> None:
        self.doc = doc
        self.sort_decls: dict[str, ET.Element] = {}
        self.sorts: dict[str, ColourSet] = {}
        self.constants: dict[str, ConstT] = {}
        self.variables: dict[str, Var] = {}
        self.unsupported: dict[str, ET.Element] = {}
        self._resolving: list[str] = []
        self._anon = 0
        self._read_declarations()

    # -- declarations ---------------------------------------------------
    def _read_declarations(self) -> None:
        var_decls: list[ET.Element] = []
        for decl in self.doc.declarations:
            structure = child(decl, "structure")
            if structure is None:
                continue
            for block in children(structure, "declarations"):
                for el in children(block):
                    tag = local(el.tag)
                    i = el.get("id")
                    if not i:
                        raise PNMLError(f"{describe(el)} in the declarations has no id attribute")
                    if i in self.sort_decls or i in self.unsupported or any(i == v.get("id") for v in var_decls):
                        raise PNMLError(f"duplicate declaration id {i!r} ({describe(el)})")
                    if tag == "namedsort":
                        self.sort_decls[i] = el
                    elif tag == "variabledecl":
                        var_decls.append(el)
                    else:  # namedoperator, partition, arbitrarysort, ...
                        self.unsupported[i] = el
        for i in self.sort_decls:
            self.named_sort(i, self.sort_decls[i])
        taken: set[str] = set()
        for el in var_decls:
            sorts = [c for c in children(el) if local(c.tag) in SORT_TAGS]
            if len(sorts) != 1:
                raise PNMLError(f"{describe(el)}: expected exactly one sort (e.g. <usersort declaration=.../>)")
            cs = self.sort(sorts[0], el.get("name") or el.get("id"), describe(el))  # type: ignore[arg-type]
            name = _identifier(el.get("name") or el.get("id"), taken)  # type: ignore[arg-type]
            self.variables[el.get("id")] = Var(name, cs)  # type: ignore[index]

    def named_sort(self, i: str, where: Any) -> ColourSet:
        if i in self.sorts:
            return self.sorts[i]
        el = self.sort_decls.get(i)
        if el is None:
            if i in self.unsupported:
                u = self.unsupported[i]
                raise PNMLError(
                    f"{describe(where) if isinstance(where, ET.Element) else where}: sort {i!r} is declared by "
                    f"{describe(u)}, which is not supported; expected a namedsort"
                )
            raise PNMLError(
                f"{describe(where) if isinstance(where, ET.Element) else where}: unknown sort {i!r}; "
                f"declared sorts: {sorted(self.sort_decls)}"
            )
        if i in self._resolving:
            raise PNMLError(f"{describe(el)}: sort declarations form a cycle {' -> '.join(self._resolving + [i])}")
        self._resolving.append(i)
        inner = [c for c in children(el) if local(c.tag) not in ("name",)]
        if len(inner) != 1:
            raise PNMLError(f"{describe(el)}: expected exactly one sort inside the namedsort")
        cs = self.sort(inner[0], el.get("name") or i, describe(el))
        self._resolving.pop()
        self.sorts[i] = cs
        return cs

    def sort(self, el: ET.Element, name: str, where: str) -> ColourSet:
        """The colour set of sort element *el* (named *name* when it is a new one)."""
        tag = local(el.tag)
        name = name.replace("'", "_") or "S"
        try:
            if tag == "usersort":
                ref = el.get("declaration")
                if not ref:
                    raise PNMLError(f"{where}: <usersort> has no declaration attribute")
                return self.named_sort(ref, where)
            if tag == "dot":
                return UNIT
            if tag == "bool":
                return BOOL
            if tag in ("cyclicenumeration", "finiteenumeration"):
                return self._enumeration(el, name, where)
            if tag == "finiteintrange":
                lo, hi = self._range(el, where)
                return colours.integer(name, lo, hi)
            if tag == "productsort":
                comps = [self.sort(c, f"{name}_{k}", where) for k, c in enumerate(children(el))]
                if not comps:
                    raise PNMLError(f"{where}: <productsort> has no component sorts")
                if len(comps) == 1:
                    return comps[0]
                return colours.product(name, *comps)
        except CPNError as e:
            if isinstance(e, PNMLError):
                raise
            raise PNMLError(f"{where}: {describe(el)}: {e}") from None
        raise PNMLError(
            f"{where}: unsupported sort {describe(el)}; expected one of {', '.join('<' + t + '>' for t in SORT_TAGS)}"
        )

    def _range(self, el: ET.Element, where: str) -> tuple[int, int]:
        if el.get("start") is None or el.get("end") is None:
            raise PNMLError(f"{where}: {describe(el)} needs integer start and end attributes")
        lo = integer(el.get("start"), f"{where}: {describe(el)}", "start")
        hi = integer(el.get("end"), f"{where}: {describe(el)}", "end")
        if lo > hi:
            raise PNMLError(f"{where}: {describe(el)} is empty (start > end)")
        return lo, hi

    def _enumeration(self, el: ET.Element, name: str, where: str) -> ColourSet:
        fes = children(el, "feconstant")
        if not fes:
            raise PNMLError(f"{where}: {describe(el)} has no <feconstant>")
        names = [fe.get("name") or fe.get("id") or "" for fe in fes]
        if all(n.isidentifier() for n in names) and len(set(names)) == len(names):
            cs = colours.enum(name, *names)
            values: list[Any] = list(names)
        else:
            ints = [int(n) for n in names] if all(_DIGITS.fullmatch(n) for n in names) else []
            lo = ints[0] if ints and ints == list(range(ints[0], ints[0] + len(ints))) else 1
            cs = colours.index(name, lo, lo + len(names) - 1)
            values = list(cs.all())
        for fe, v in zip(fes, values):
            i = fe.get("id")
            if not i:
                raise PNMLError(f"{where}: a <feconstant> of {describe(el)} has no id")
            if i in self.constants:
                raise PNMLError(f"{where}: duplicate feconstant id {i!r}")
            self.constants[i] = ConstT(v, cs)
        return cs

    # -- terms ----------------------------------------------------------
    def _subterms(self, el: ET.Element, where: str, n: int | None = None, at_least: int = 0) -> list[ET.Element]:
        out = []
        for st in children(el, "subterm"):
            inner = children(st)
            if len(inner) != 1:
                raise PNMLError(f"{where}: a <subterm> of {describe(el)} must hold exactly one term, has {len(inner)}")
            out.append(inner[0])
        others = [c for c in children(el) if local(c.tag) != "subterm" and local(c.tag) not in SORT_TAGS]
        if others:
            raise PNMLError(f"{where}: {describe(el)} has unexpected child {describe(others[0])}; expected <subterm>s")
        if n is not None and len(out) != n:
            raise PNMLError(f"{where}: wrong arity: {describe(el)} takes {n} subterm(s), got {len(out)}")
        if len(out) < at_least:
            raise PNMLError(f"{where}: wrong arity: {describe(el)} takes at least {at_least} subterm(s), got {len(out)}")
        return out

    def _check(self, got: ColourSet, expected: ColourSet | None, el: ET.Element, where: str) -> None:
        if expected is not None and not _same_sort(got, expected):
            raise PNMLError(f"{where}: {describe(el)} has sort {got.name}, expected sort {expected.name}")

    def multiset(self, el: ET.Element, cs: ColourSet, where: str) -> Term:
        """A multiset term of sort *cs*."""
        tag = local(el.tag)
        if tag == "numberof":
            k_el, arg = self._subterms(el, where, 2)
            if local(k_el.tag) != "numberconstant":
                raise PNMLError(f"{where}: the first subterm of {describe(el)} must be a <numberconstant>, got {describe(k_el)}")
            return NumberOf(self._number(k_el, where), self.multiset(arg, cs, where))
        if tag == "add":
            return Add(tuple(self.multiset(s, cs, where) for s in self._subterms(el, where, at_least=1)))
        if tag == "subtract":
            first, *rest = self._subterms(el, where, at_least=2)
            t = self.multiset(first, cs, where)
            for b in rest:  # n-ary subtract: ((a - b) - c) ...
                t = Sub(t, self.multiset(b, cs, where))
            return t
        if tag in ("all", "empty"):
            s = self._sort_child(el, where)
            self._check(s, cs, el, where)
            return All(s) if tag == "all" else Empty(s)
        if tag in VALUE_TAGS:
            return self.value(el, cs, where)
        raise PNMLError(
            f"{where}: unsupported term {describe(el)} where a multiset of sort {cs.name} was expected; "
            f"expected one of {', '.join('<' + t + '>' for t in MULTISET_TAGS + VALUE_TAGS)}"
        )

    def _sort_child(self, el: ET.Element, where: str) -> ColourSet:
        sorts = [c for c in children(el) if local(c.tag) in SORT_TAGS]
        if len(sorts) != 1:
            raise PNMLError(f"{where}: {describe(el)} needs one sort child (e.g. <usersort declaration=.../>)")
        return self.sort(sorts[0], f"anon{self._next()}", where)

    def _next(self) -> int:
        self._anon += 1
        return self._anon

    def _number(self, el: ET.Element, where: str) -> int:
        if el.get("value") is None:
            raise PNMLError(f"{where}: {describe(el)} needs an integer value attribute")
        n = integer(el.get("value"), f"{where}: {describe(el)}", "value")
        if n < 0:
            raise PNMLError(f"{where}: {describe(el)}: a multiplicity must be non-negative, got {n}")
        return n

    def value(self, el: ET.Element, cs: ColourSet | None, where: str) -> Term:
        """A term denoting one value of sort *cs* (or of its own sort when *cs* is None);
        a tuple may have ``all`` components (then it denotes their product)."""
        # Long by design: one case per term of the MCC symmetric-net term grammar.
        tag = local(el.tag)
        if tag == "variable":
            ref = el.get("refvariable")
            v = self.variables.get(ref)  # type: ignore[arg-type]
            if v is None:
                raise PNMLError(
                    f"{where}: {describe(el)} refers to undeclared variable {ref!r}; "
                    f"declared variables: {sorted(self.variables)}"
                )
            self._check(v.colour_set, cs, el, where)  # type: ignore[arg-type]
            return VarT(v)
        if tag == "useroperator":
            ref = el.get("declaration")
            c = self.constants.get(ref)  # type: ignore[arg-type]
            if c is None:
                if ref in self.unsupported:
                    raise PNMLError(
                        f"{where}: {describe(el)} refers to {describe(self.unsupported[ref])}, which is not "  # type: ignore[index]
                        "supported; expected a constant (feconstant)"
                    )
                raise PNMLError(f"{where}: {describe(el)} refers to unknown constant {ref!r}; expected an feconstant id")
            self._check(c.cs, cs, el, where)
            return c
        if tag == "dotconstant":
            self._check(UNIT, cs, el, where)
            return ConstT((), UNIT)
        if tag == "booleanconstant":
            self._check(BOOL, cs, el, where)
            val = el.get("value")
            if val not in ("true", "false"):
                raise PNMLError(f"{where}: {describe(el)}: value must be \"true\" or \"false\"")
            return ConstT(val == "true", BOOL)
        if tag in ("finiteintrangeconstant", "numberconstant"):
            if el.get("value") is None:
                raise PNMLError(f"{where}: {describe(el)} needs an integer value attribute")
            n = integer(el.get("value"), f"{where}: {describe(el)}", "value")
            if tag == "finiteintrangeconstant":
                rng = child(el, "finiteintrange")
                if rng is None:
                    raise PNMLError(f"{where}: {describe(el)} needs a <finiteintrange> child")
                lo, hi = self._range(rng, where)
                if not lo <= n <= hi:
                    raise PNMLError(f"{where}: {describe(el)}: {n} is outside its range {lo}..{hi}")
            if cs is None:
                cs = colours.integer(f"anon{self._next()}", n, n)
            if _kind(cs) != "int":
                raise PNMLError(f"{where}: {describe(el)} is an integer, expected sort {cs.name}")
            if n not in cs:
                raise PNMLError(f"{where}: {describe(el)}: {n} is not in sort {cs.describe()}")
            return ConstT(n, cs)
        if tag in ("successor", "predecessor"):
            (arg,) = self._subterms(el, where, 1)
            t = self.value(arg, cs, where)
            s = getattr(t, "cs", None)
            if s is None or not s.is_finite or isinstance(t, TupleT):
                raise PNMLError(f"{where}: {describe(el)} needs a term of a finite enumeration or range sort")
            return Succ(t, 1 if tag == "successor" else -1)
        if tag == "tuple":
            items = self._subterms(el, where, at_least=1)
            if cs is None:
                parts = tuple(self._component(i, None, where) for i in items)
                sorts = [getattr(p, "cs", None) for p in parts]
                if any(s is None for s in sorts):
                    raise PNMLError(f"{where}: cannot tell the sort of {describe(el)}; compare it with a typed term")
                cs = colours.product(f"anon{self._next()}", *sorts) if len(sorts) > 1 else sorts[0]
                return TupleT(parts, cs) if len(parts) > 1 else parts[0]
            comps = getattr(cs, "components", None)
            if comps is None:
                if len(items) == 1:
                    return self._component(items[0], cs, where)
                raise PNMLError(
                    f"{where}: wrong arity: {describe(el)} is a tuple of {len(items)}, but sort {cs.name} is no product"
                )
            if len(comps) != len(items):
                raise PNMLError(
                    f"{where}: wrong arity: {describe(el)} has {len(items)} components, "
                    f"sort {cs.name} has {len(comps)}"
                )
            return TupleT(tuple(self._component(i, c, where) for i, c in zip(items, comps)), cs)
        if tag in MULTISET_TAGS:
            raise PNMLError(f"{where}: {describe(el)} is a multiset where one value of sort "
                            f"{cs.name if cs is not None else '?'} was expected")
        raise PNMLError(
            f"{where}: unsupported term {describe(el)}; expected one of "
            f"{', '.join('<' + t + '>' for t in VALUE_TAGS)}"
        )

    def _component(self, el: ET.Element, cs: ColourSet | None, where: str) -> Term:
        if local(el.tag) == "all":
            s = self._sort_child(el, where)
            self._check(s, cs, el, where)
            return All(s)
        return self.value(el, cs, where)

    def condition(self, el: ET.Element, where: str) -> Term:
        """A boolean term."""
        tag = local(el.tag)
        if tag in ("and", "or"):
            items = tuple(self.condition(s, where) for s in self._subterms(el, where, at_least=1))
            return And(items) if tag == "and" else Or(items)
        if tag == "not":
            (a,) = self._subterms(el, where, 1)
            return Not(self.condition(a, where))
        if tag == "imply":
            a, b = self._subterms(el, where, 2)
            return Or((Not(self.condition(a, where)), self.condition(b, where)))
        if tag == "booleanconstant":
            return BoolConst(el.get("value") == "true")
        if tag in COMPARISONS:
            a, b = self._subterms(el, where, 2)
            flip = local(a.tag) in CONSTANT_TAGS and local(b.tag) not in CONSTANT_TAGS
            first = self.value(b if flip else a, None, where)
            s = getattr(first, "cs", None)
            second = self.value(a if flip else b, s, where)
            left, right = (second, first) if flip else (first, second)
            if tag not in ("equality", "inequality") and isinstance(first, TupleT):
                raise PNMLError(f"{where}: {describe(el)} cannot order tuples; expected values of an enumeration or range")
            return Cmp(tag, left, right)
        if tag == "variable":
            return self.value(el, BOOL, where)
        raise PNMLError(
            f"{where}: unsupported condition {describe(el)}; expected one of "
            f"{', '.join('<' + t + '>' for t in BOOLEAN_TAGS)}"
        )


def _structure_term(owner: ET.Element, tag: str) -> ET.Element | None:
    """The one term inside ``<tag><structure>TERM</structure></tag>`` of *owner*, or None."""
    label = child(owner, tag)
    if label is None:
        return None
    st = child(label, "structure")
    if st is None:
        return None
    inner = children(st)
    if len(inner) != 1:
        raise PNMLError(f"{describe(owner)}: the <structure> of <{tag}> must hold exactly one term, has {len(inner)}")
    return inner[0]


def build_symmetric_module(doc: Document) -> tuple[Module, SymmetricReader]:
    """The module of a symmetric-net document, and the reader holding its declarations."""
    r = SymmetricReader(doc)
    top = Module(module_name(doc))
    pnames = node_names(doc.places)
    tnames = node_names(doc.transitions)
    places = {}
    for node in doc.places:
        where = f"place {node.id!r}"
        st = _structure_term(node.element, "type")
        if st is None:
            raise PNMLError(
                f"{where}: {describe(node.element)} has no <type>; expected "
                "<type><structure><usersort declaration=\"...\"/></structure></type>"
            )
        cs = r.sort(st, f"{node.id}_sort", where)
        init = None
        term_el = _structure_term(node.element, "hlinitialMarking")
        if term_el is not None:
            t = r.multiset(term_el, cs, f"{where}, initial marking")
            vs = variables(t)
            if vs:
                raise PNMLError(
                    f"{where}: the initial marking uses variable {vs[0].name!r}; expected a closed term"
                )
            with _at(where):
                init = closed_value(t)
        with _at(where):
            places[node.id] = top.place(pnames[node.id], cs, init=init)
    transitions = {}
    for node in doc.transitions:
        where = f"transition {node.id!r}"
        cond = _structure_term(node.element, "condition")
        with _at(where):
            gs = guards(r.condition(cond, where)) if cond is not None else []
            transitions[node.id] = top.transition(tnames[node.id], guard=gs or None)
    for arc in doc.arcs:
        where = f"arc {arc.id!r}"
        pid = arc.source if arc.source in places else arc.target
        pl = places[pid]
        term_el = _structure_term(arc.element, "hlinscription")
        if term_el is None:
            if _kind(pl.colour_set) != "unit":
                raise PNMLError(
                    f"{where}: {describe(arc.element)} has no <hlinscription>; expected one "
                    f"for place {pid!r} of sort {pl.colour_set.name}"
                )
            ins: Any = None
        else:
            with _at(where):
                ins = arc_inscription(r.multiset(term_el, pl.colour_set, where))
        with _at(where):
            if arc.source in places:
                top.arc(pl, transitions[arc.target], ins)
            else:
                top.arc(transitions[arc.source], pl, ins)
    return top, r


@contextlib.contextmanager
def _at(where: str) -> Any:
    """The engine's errors about what is being built here become :class:`PNMLError` naming *where*."""
    try:
        yield
    except PNMLError:
        raise
    except CPNError as e:
        raise PNMLError(f"{where}: {e}") from None


def build_symmetric(doc: Document) -> Net:
    """The compiled (coloured, not unfolded) net of a symmetric-net document."""
    top, r = build_symmetric_module(doc)
    return Net(top, declarations=list(r.variables.values()), name=doc.net_id)


def _named_errors(build: Any) -> Any:
    """*build* with the engine's errors about an element (a colour set too large to list,
    a bad initial marking) turned into :class:`PNMLError` naming the PNML element."""
    def wrapped(doc: Document) -> Any:
        try:
            return build(doc)
        except PNMLError:
            raise
        except CPNError as e:
            raise PNMLError(f"{describe(doc.element)}: {e}") from None
    wrapped.__doc__ = build.__doc__
    wrapped.__name__ = build.__name__
    return wrapped


build_symmetric_module = _named_errors(build_symmetric_module)
