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
  -- cannot change whether or when a binding is enabled.  The binding plan
  (:meth:`cpn.Net.binding_plan`) enumerates such variables last, in loops
  with no check after them (its ``occurrence_enumerations``), so the enabled
  bindings are *prefix x product*: the prefixes its generated ``prefix``
  function yields (:attr:`cpn.emit.Mode.PREFIX`: the same loops, cut before
  those), each followed by every combination of those free variables, in
  the order the full enumeration yields them.  The simulator counts them
  (``len(prefixes) * mult``) and picks the *k*-th (``prefixes[k // mult] +
  combos[k % mult]``) without listing them: the same binding element for the
  same random number as the full list.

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
    """The factorised plan of transition *j* (read from its binding plan), or its own
    enumeration when there is nothing to factor out or too many combinations."""
    comp = net._compiled[j]
    if comp.constant is not None or not comp.variables:
        return _full(net, j)
    free = comp.plan.occurrence_enumerations
    if not free:
        return _full(net, j)
    size = 1
    for e in free:
        size *= e.colour_set.size
    if size > MAX_COMBOS or size < 1:
        return _full(net, j)
    combos = tuple(itertools.product(*(tuple(e.colour_set.all()) for e in free)))
    return EnumPlan(comp.prefix, len(combos), combos, tuple(e.variable for e in free))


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
