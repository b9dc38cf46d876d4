"""The simulator's dependency index: what to re-check after a step, built once per net.

:func:`dependency_index` computes, from the arcs of a compiled
:class:`cpn.Net`, what :class:`cpn.simulator.Simulator` needs to keep the
enabled binding elements of the current marking up to date without
recomputing them all after every step (LTSmin's read/write dependency
matrix, :attr:`cpn.state.TransitionInstance.reads` / ``writes``):

* ``affected[j]`` -- the transition instances whose enabling an occurrence of
  *j* can change: those that read (input or inhibitor arc) a place *j*
  writes.  Guards read only variables, never places, so nothing else can
  change.  Only these are re-enumerated after *j* occurs.
* ``plans[j]`` -- how the bindings of *j* are enumerated.  A free variable
  (bound by no input arc) that neither the guard nor an input-arc
  expression uses -- CPN ML's ``discrete``/``ran()`` modelled as a free
  variable, e.g. the 10 x 51 outcomes of the timed protocol's transmissions
  -- cannot change whether or when a binding is enabled.  The enabled
  bindings are then *prefix x product*: the bindings of the input arcs and
  guard (enumerated by a second compiled transition without output arcs,
  code segment or delay, :func:`cpn.compiler.compile_transition` itself),
  each followed by every combination of those free variables, in the order
  the full enumeration yields them.  The simulator counts them (``len(prefixes)
  * mult``) and picks the *k*-th (``prefixes[k // mult] + combos[k % mult]``)
  without listing them: the same binding element for the same random number
  as the full list.

The index is cached per net (weakly: it goes with the net).

>>> from models.classic import timed_protocol
>>> tp = timed_protocol.net()
>>> ix = dependency_index(tp)
>>> t = tp.transition("Transmit Packet").index
>>> ix.plans[t].mult, ix.plans[t].extra
(510, ('r', 'd'))
>>> [tp.transitions[k].label for k in ix.affected[t]]
["Top'Transmit Packet", "Top'Receive Packet"]
"""

from __future__ import annotations

import dataclasses
import itertools
import weakref
from collections.abc import Callable
from typing import Any

from .compiler import compile_transition
from .errors import CPNError
from .flatten import FlatTransition
from .inscriptions import Pattern, Var, parameters, term_list

__all__ = ["DependencyIndex", "EnumPlan", "dependency_index"]

#: the most combinations of free variables a plan lists (beyond, the full enumeration is used)
MAX_COMBOS = 1 << 16

_CACHE: "weakref.WeakKeyDictionary[Any, DependencyIndex]" = weakref.WeakKeyDictionary()


@dataclasses.dataclass(frozen=True, eq=False)
class EnumPlan:
    """How the simulator enumerates one transition instance's enabled bindings.

    ``enum(M)`` yields the prefixes (timed: ``(prefix, ready time)``); each
    stands for ``mult`` bindings ``prefix + combos[i]``, ``i < mult``
    (``mult == 1``, ``combos == ((),)``: ``enum`` is the transition's own).
    ``extra`` names the free variables of the combinations.
    """

    enum: Callable[[tuple], Any]
    mult: int
    combos: tuple
    extra: tuple[str, ...]


@dataclasses.dataclass(frozen=True, eq=False)
class DependencyIndex:
    """The dependency index of a net (see the module docstring)."""

    affected: tuple[tuple[int, ...], ...]
    readers: tuple[tuple[int, ...], ...]
    plans: tuple[EnumPlan, ...]
    priority: tuple[int, ...]
    groups: tuple[tuple[int, ...], ...]


def dependency_index(net: Any) -> DependencyIndex:
    """The :class:`DependencyIndex` of *net* (computed once per net)."""
    try:
        ix = _CACHE.get(net)
    except TypeError:  # an unhashable net subclass: no cache
        return _build(net)
    if ix is None:
        ix = _build(net)
        _CACHE[net] = ix
    return ix


def _build(net: Any) -> DependencyIndex:
    trs = net.transitions
    readers: list[list[int]] = [[] for _ in net.places]
    for t in trs:
        for p in t.reads:
            readers[p].append(t.index)
    affected = []
    for t in trs:
        hit: set[int] = set()
        for p in t.writes:
            hit.update(readers[p])
        affected.append(tuple(sorted(hit)))
    plans = tuple(_plan(net, j) for j in range(len(trs)))
    return DependencyIndex(
        affected=tuple(affected),
        readers=tuple(tuple(r) for r in readers),
        plans=plans,
        priority=tuple(t.priority for t in trs),
        groups=tuple(g for _, g in net._groups),
    )


def _full(net: Any, j: int) -> EnumPlan:
    return EnumPlan(net._compiled[j].enum, 1, ((),), ())


def _plan(net: Any, j: int) -> EnumPlan:
    """The factorised plan of transition *j*, or its own enumeration when there is
    nothing to factor out (or the factorisation cannot be shown to agree)."""
    ti = net.transitions[j]
    flat = getattr(net, "_flat", None)
    if flat is None or not ti.variables:
        return _full(net, j)
    ft = flat.transitions[j]
    decl = ft.decl
    in_terms = [term for arc in ft.arcs if arc.kind == "in" for k, term in term_list(arc.inscription) if k]
    bound = {v for term in in_terms if isinstance(term, Pattern) for v in term.variables()}
    enabling: set[str] = set()
    for gd in decl.guard:
        enabling.update(parameters(gd))
    for term in in_terms:
        if not isinstance(term, Pattern):
            enabling.update(parameters(term))
    variables = ti.variables
    cut = len(variables)
    while cut > 0 and variables[cut - 1] not in bound and variables[cut - 1] not in enabling:
        cut -= 1
    extra = variables[cut:]
    if not extra:
        return _full(net, j)
    css = ti.colour_sets[cut:]
    if any(cs is None or not cs.is_finite for cs in css):
        return _full(net, j)
    size = 1
    for cs in css:
        size *= cs.size
    if size > MAX_COMBOS or size < 1:
        return _full(net, j)
    combos = tuple(itertools.product(*(tuple(cs.all()) for cs in css)))
    # the prefix enumeration: the same transition without what only occurrences use
    shadow_decl = dataclasses.replace(decl, code=None, outputs=(), delay=0)
    shadow = FlatTransition(ft.index, ft.name, shadow_decl, ft.module, ft.instance,
                            [a for a in ft.arcs if a.kind in ("in", "inhibitor")])
    scope = {v: Var(v, cs) for v, cs in zip(variables, ti.colour_sets) if cs is not None}
    try:
        comp = compile_transition(flat, shadow, scope, net._check_colours, net.is_timed)
        if comp.variables != variables[:cut]:
            return _full(net, j)
        plan = EnumPlan(comp.enum, len(combos), combos, tuple(extra))
        # a check on the initial marking: the factorised list is the full one
        m0 = net.initial_state.marking
        if list(expand(plan, m0, net.is_timed)) != list(net._compiled[j].enum(m0)):
            return _full(net, j)
    except CPNError:
        return _full(net, j)
    return plan


def expand(plan: EnumPlan, marking: tuple, timed: bool) -> Any:
    """Every binding of *plan* in *marking*, as the transition's own ``enum`` yields them."""
    if timed:
        for prefix, rt in plan.enum(marking):
            for c in plan.combos:
                yield prefix + c, rt
    else:
        for prefix in plan.enum(marking):
            for c in plan.combos:
                yield prefix + c
