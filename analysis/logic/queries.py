"""State-space queries as plain functions (CPN Tools' query functions).

CPN Tools name -> here: ``Reachable`` -> :func:`reachable`, ``SearchNodes``
-> :func:`search_nodes`, ``SearchArcs`` -> :func:`search_arcs`,
``UpperInteger`` / ``LowerInteger`` -> :func:`upper_integer_bound` /
:func:`lower_integer_bound`, ``UpperMultiSet`` / ``LowerMultiSet`` ->
:func:`upper_multiset_bound` / :func:`lower_multiset_bound`,
``ListHomeMarkings`` -> :func:`home_markings`, ``ListDeadMarkings`` ->
:func:`dead_markings`, ``ArcsInPath`` -> :func:`shortest_path`.

Places are named as :meth:`cpn.Net.place` accepts (``"Top'A 1"`` or a
unique bare ``"A"``).  A path is a list of binding elements that
:meth:`cpn.Net.fire` replays from the initial marking (condense each state
too when the space was built with ``condense=True``).

>>> import cpn
>>> from analysis.explore import state_space
>>> top = cpn.Module("Top")
>>> a = top.place("A", cpn.UNIT, init=[(), ()]); b = top.place("B", cpn.UNIT)
>>> t = top.transition("T"); _ = top.arc(a, t, None); _ = top.arc(t, b, None)
>>> ss = state_space(cpn.Net(top))
>>> upper_integer_bound(ss, "B"), lower_integer_bound(ss, "A")
(2, 0)
>>> reachable(ss, 1, 3), reachable(ss, 3, 1)
(True, False)
>>> search_nodes(ss, lambda s: s.marking[1].size == 1)
[2]
>>> shortest_path(ss, lambda s: not s.marking[0])
[(Top'T 1, <>), (Top'T 1, <>)]
>>> dead_markings(ss), home_markings(ss)
([3], [3])
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from cpn import BindingElement, MultiSet, State
from cpn.errors import CPNError

from ..explore.scc import scc_graph
from ..explore.statespace import StateSpace

__all__ = [
    "reachable",
    "search_nodes",
    "search_arcs",
    "upper_integer_bound",
    "lower_integer_bound",
    "upper_multiset_bound",
    "lower_multiset_bound",
    "home_markings",
    "is_home_marking",
    "dead_markings",
    "shortest_path",
    "nodes_in_path",
    "replay",
    "NoPathError",
]


class NoPathError(CPNError, LookupError):
    """No node of the state space satisfies the target of a path query."""


def reachable(ss: StateSpace, a: int, b: int) -> bool:
    """Whether node *b* is reachable from node *a* (by zero or more arcs)."""
    ss.check_node(a)
    ss.check_node(b)
    g = scc_graph(ss)
    if g._comp[a] == g._comp[b]:
        return True
    if g._comp[b] < g._comp[a]:  # components are numbered topologically
        return False
    starts = ss.arc_starts()
    dst = ss.arc_targets()
    seen = bytearray(ss.num_nodes + 1)
    seen[a] = 1
    todo = [a]
    while todo:
        v = todo.pop()
        for i in range(starts[v], starts[v + 1]):
            w = dst[i]
            if w == b:
                return True
            if not seen[w]:
                seen[w] = 1
                todo.append(w)
    return False


def search_nodes(ss: StateSpace, pred: Callable[[State], bool], limit: int | None = None,
                 nodes: Iterable[int] | None = None) -> list[int]:
    """The nodes (ascending, or in the order of *nodes*) whose state satisfies *pred*,
    at most *limit* of them."""
    out = []
    if nodes is None:
        for n, st in enumerate(ss.states(), 1):
            if pred(st):
                out.append(n)
                if limit is not None and len(out) >= limit:
                    break
        return out
    for n in nodes:
        if pred(ss.state(n)):
            out.append(n)
            if limit is not None and len(out) >= limit:
                break
    return out


def search_arcs(ss: StateSpace, pred: Callable[[BindingElement], bool], limit: int | None = None) -> list[int]:
    """The arcs whose binding element satisfies *pred*, at most *limit* of them.

    *pred* is called once per distinct binding element."""
    ok = [bool(pred(be)) for be in ss.elements]
    out = []
    for pos, b in enumerate(ss.arc_element_ids().tolist()):
        if ok[b]:
            out.append(pos + 1)
            if limit is not None and len(out) >= limit:
                break
    return out


def _column(ss: StateSpace, place: str | int) -> list[MultiSet]:
    ids, values = ss.place_column(ss.net.place_index(place))
    return [values[j] for j in ids.tolist()]


def upper_integer_bound(ss: StateSpace, place: str | int) -> int:
    """The most tokens on *place* in any reachable marking."""
    return max((m.size for m in _column(ss, place)), default=0)


def lower_integer_bound(ss: StateSpace, place: str | int) -> int:
    """The fewest tokens on *place* in any reachable marking."""
    return min((m.size for m in _column(ss, place)), default=0)


def multiset_bounds(markings: Iterable[MultiSet]) -> tuple[dict[Any, int], dict[Any, int]]:
    """``(upper, lower)`` as ``{value: count}``: the smallest multiset containing,
    and the largest contained in, each of *markings* (untimed counts)."""
    up: dict[Any, int] = {}
    low: dict[Any, int] | None = None
    for m in markings:
        items = dict(m.items())
        for v, c in items.items():
            if c > up.get(v, 0):
                up[v] = c
        if low is None:
            low = items
        elif low:
            low = {v: min(c, items.get(v, 0)) for v, c in low.items() if items.get(v, 0)}
    return up, low or {}


def upper_multiset_bound(ss: StateSpace, place: str | int) -> MultiSet:
    """The smallest multiset that contains the (untimed) marking of *place* in every node."""
    return MultiSet(multiset_bounds({id(m): m for m in _column(ss, place)}.values())[0])


def lower_multiset_bound(ss: StateSpace, place: str | int) -> MultiSet:
    """The largest multiset contained in the (untimed) marking of *place* in every node."""
    return MultiSet(multiset_bounds({id(m): m for m in _column(ss, place)}.values())[1])


def home_markings(ss: StateSpace) -> list[int]:
    """All home markings: the nodes of the terminal SCC if there is exactly one, else none."""
    g = scc_graph(ss)
    return g.members(g.terminal[0]) if len(g.terminal) == 1 else []


def is_home_marking(ss: StateSpace, n: int) -> bool:
    """Whether node *n* is reachable from every node."""
    ss.check_node(n)
    g = scc_graph(ss)
    return len(g.terminal) == 1 and g._comp[n] == g.terminal[0]


def dead_markings(ss: StateSpace) -> list[int]:
    """Nodes without enabled binding elements (see :meth:`StateSpace.dead_markings`)."""
    return ss.dead_markings()


def _target_node(ss: StateSpace, target: int | Callable[[State], bool]) -> int:
    if callable(target):
        found = search_nodes(ss, target, limit=1)  # nodes are in BFS order: the first is the nearest
        if not found:
            raise NoPathError("no node of the state space satisfies the predicate")
        return found[0]
    ss.check_node(target)
    return target


def shortest_path(ss: StateSpace, target: int | Callable[[State], bool]) -> list[BindingElement]:
    """A shortest occurrence sequence from the initial marking to node *target*,
    or to the first node (the nearest: nodes are numbered breadth-first) whose
    state satisfies the predicate *target*."""
    return ss.path_to(_target_node(ss, target))


def nodes_in_path(ss: StateSpace, target: int | Callable[[State], bool]) -> list[int]:
    """The nodes along :func:`shortest_path`, from 1 to the target."""
    return ss.nodes_in_path(_target_node(ss, target))


def replay(ss: StateSpace, path: Iterable[BindingElement]) -> State:
    """Fire *path* from the initial state with :meth:`cpn.Net.fire` (checked) and
    return the state reached (condensed if the space is)."""
    net = ss.net
    s = net.initial_state
    if ss.condensed:
        s = net.condense(s)
    for be in path:
        s = net.fire(s, be)
        if ss.condensed:
            s = net.condense(s)
    return s

