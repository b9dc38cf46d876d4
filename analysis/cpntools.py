"""CPN Tools' state-space query functions under their own names.

A CPN Tools user looks for ``ListDeadMarkings()`` or ``PredAllNodes``; here
they are thin functions over a :class:`~analysis.explore.statespace.StateSpace`, each
taking the state space first (CPN Tools has one implicit state space).  The
table is ``docs/queries.md``; the snake_case functions they call are the
library's own API (:mod:`analysis.logic.queries`, :mod:`analysis.report`).

As in CPN Tools, nodes and arcs are numbered from 1 and predicates take a
**node** (``PredAllNodes``) or an **arc** (``PredAllArcs``) number: use
:func:`Mark` for the marking of a place instance in a node and
:func:`ArcToBE` for the binding element of an arc.  Place and transition
instances are named as ``cpn.Net.place`` accepts (``"Top'Place 1"``, or a
unique bare ``"Place"``).

>>> import cpn
>>> from analysis.explore import state_space
>>> top = cpn.Module("Top")
>>> a = top.place("A", cpn.UNIT, init=[(), ()]); b = top.place("B", cpn.UNIT)
>>> t = top.transition("T"); _ = top.arc(a, t, None); _ = top.arc(t, b, None)
>>> ss = state_space(cpn.Net(top))
>>> NoOfNodes(ss), NoOfArcs(ss), ListDeadMarkings(ss), ListHomeMarkings(ss)
(3, 2, [3], [3])
>>> PredAllNodes(ss, lambda n: len(Mark(ss, "B", n)) >= 1)
[2, 3]
>>> OutNodes(ss, 1), InArcs(ss, 3), ArcToBE(ss, 1)
([2], [2], (Top'T 1, <>))
>>> NodesInPath(ss, 1, 3), ArcsInPath(ss, 2, 3), NodesInPath(ss, 3, 1)
([1, 2, 3], [2], [])
>>> Reachable(ss, 1, 3), SccReachable(ss, 3, 1), ListDeadTIs(ss), UpperInteger(ss, "B")
(True, False, [], 2)
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

from cpn import BindingElement, MultiSet

from .logic import queries
from .report.sections import IMPARTIAL, FAIR, JUST, fairness, liveness
from .explore.scc import scc_graph
from .explore.statespace import StateSpace

__all__ = [
    "InitNode", "NoOfNodes", "NoOfArcs",
    "InNodes", "OutNodes", "InArcs", "OutArcs", "SourceNode", "DestNode", "ArcToBE", "Mark",
    "PredAllNodes", "PredNodes", "PredAllArcs", "PredArcs", "EvalAllNodes", "EvalAllArcs",
    "Reachable", "SccReachable", "AllReachable", "NodesInPath", "ArcsInPath",
    "ListDeadMarkings", "DeadMarking", "ListHomeMarkings", "HomeMarking", "HomeSpace",
    "ListDeadTIs", "ListLiveTIs", "TIsDead",
    "ListImpartialTIs", "ListFairTIs", "ListJustTIs",
    "UpperInteger", "LowerInteger", "UpperMultiSet", "LowerMultiSet",
    "SccNoOfNodes", "SccNoOfArcs", "SccListTerminal", "SccTerminal", "NodeToScc", "SccToNodes",
]

#: The initial marking is node 1.
InitNode = 1


# --------------------------------------------------------------------------- nodes and arcs
def NoOfNodes(ss: StateSpace) -> int:
    """The number of nodes."""
    return ss.num_nodes


def NoOfArcs(ss: StateSpace) -> int:
    """The number of arcs."""
    return ss.num_arcs


def InNodes(ss: StateSpace, n: int) -> list[int]:
    """The distinct direct predecessors of node *n*."""
    return ss.predecessors(n)


def OutNodes(ss: StateSpace, n: int) -> list[int]:
    """The distinct direct successors of node *n*."""
    return ss.successors(n)


def InArcs(ss: StateSpace, n: int) -> list[int]:
    """The arcs into node *n*."""
    return ss.in_arcs(n)


def OutArcs(ss: StateSpace, n: int) -> list[int]:
    """The arcs out of node *n*."""
    return ss.out_arcs(n)


def SourceNode(ss: StateSpace, a: int) -> int:
    """The node arc *a* leaves."""
    return ss.arc(a)[0]


def DestNode(ss: StateSpace, a: int) -> int:
    """The node arc *a* leads to."""
    return ss.arc(a)[1]


def ArcToBE(ss: StateSpace, a: int) -> BindingElement:
    """The binding element of arc *a*."""
    return ss.binding_element(a)


def Mark(ss: StateSpace, place: str | int, n: int) -> MultiSet:
    """The marking of a place instance in node *n* (CPN Tools: ``Mark.Page'Place 1 n``)."""
    i = place if isinstance(place, int) else ss.net.place_index(place)
    return ss.state(n).marking[i]


# --------------------------------------------------------------------------- searching
def PredAllNodes(ss: StateSpace, pred: Callable[[int], Any]) -> list[int]:
    """The nodes *n* for which ``pred(n)`` holds, ascending."""
    return [n for n in range(1, ss.num_nodes + 1) if pred(n)]


def PredNodes(ss: StateSpace, area: list[int] | None, pred: Callable[[int], Any], limit: int = 0) -> list[int]:
    """The nodes of *area* (``None``: all nodes) for which ``pred(n)`` holds, at most *limit* (0: no limit)."""
    out = []
    for n in (range(1, ss.num_nodes + 1) if area is None else area):
        if pred(n):
            out.append(n)
            if limit and len(out) >= limit:
                break
    return out


def PredAllArcs(ss: StateSpace, pred: Callable[[int], Any]) -> list[int]:
    """The arcs *a* for which ``pred(a)`` holds, ascending."""
    return [a for a in range(1, ss.num_arcs + 1) if pred(a)]


def PredArcs(ss: StateSpace, area: list[int] | None, pred: Callable[[int], Any], limit: int = 0) -> list[int]:
    """The arcs of *area* (``None``: all arcs) for which ``pred(a)`` holds, at most *limit* (0: no limit)."""
    out = []
    for a in (range(1, ss.num_arcs + 1) if area is None else area):
        if pred(a):
            out.append(a)
            if limit and len(out) >= limit:
                break
    return out


def EvalAllNodes(ss: StateSpace, fn: Callable[[int], Any]) -> list[Any]:
    """``fn(n)`` for every node, in node order."""
    return [fn(n) for n in range(1, ss.num_nodes + 1)]


def EvalAllArcs(ss: StateSpace, fn: Callable[[int], Any]) -> list[Any]:
    """``fn(a)`` for every arc, in arc order."""
    return [fn(a) for a in range(1, ss.num_arcs + 1)]


# --------------------------------------------------------------------------- reachability and paths
def Reachable(ss: StateSpace, n1: int, n2: int) -> bool:
    """Whether node *n2* is reachable from node *n1* (by zero or more arcs)."""
    return queries.reachable(ss, n1, n2)


def SccReachable(ss: StateSpace, n1: int, n2: int) -> bool:
    """:func:`Reachable`, decided on the SCC graph (the same answer; CPN Tools' faster variant)."""
    return queries.reachable(ss, n1, n2)


def AllReachable(ss: StateSpace) -> bool:
    """Whether every node is reachable from every node (the state space is one SCC)."""
    return scc_graph(ss).num_nodes == 1


def _bfs_arcs(ss: StateSpace, n1: int, n2: int) -> list[int] | None:
    ss.check_node(n1)
    ss.check_node(n2)
    if n1 == n2:
        return []
    parent: dict[int, int] = {n1: 0}
    todo = deque([n1])
    while todo:
        v = todo.popleft()
        for a in ss.out_arcs(v):
            w = ss.arc(a)[1]
            if w in parent:
                continue
            parent[w] = a
            if w == n2:
                arcs = []
                while w != n1:
                    a = parent[w]
                    arcs.append(a)
                    w = ss.arc(a)[0]
                return arcs[::-1]
            todo.append(w)
    return None


def ArcsInPath(ss: StateSpace, n1: int, n2: int) -> list[int]:
    """The arcs of a shortest path from *n1* to *n2* (empty when there is none)."""
    return _bfs_arcs(ss, n1, n2) or []


def NodesInPath(ss: StateSpace, n1: int, n2: int) -> list[int]:
    """The nodes of a shortest path from *n1* to *n2*, both included (empty when there is none)."""
    arcs = _bfs_arcs(ss, n1, n2)
    if arcs is None:
        return []
    return [n1] + [ss.arc(a)[1] for a in arcs]


# --------------------------------------------------------------------------- the standard report's lists
def ListDeadMarkings(ss: StateSpace) -> list[int]:
    """The dead markings (nodes without enabled binding elements)."""
    return queries.dead_markings(ss)


def DeadMarking(ss: StateSpace, n: int) -> bool:
    """Whether node *n* is a dead marking."""
    ss.check_node(n)
    return ss.is_expanded(n) and ss.out_degree(n) == 0 and n not in ss.cut_nodes


def ListHomeMarkings(ss: StateSpace) -> list[int]:
    """The home markings (the nodes of the terminal SCC when there is exactly one)."""
    return queries.home_markings(ss)


def HomeMarking(ss: StateSpace, n: int) -> bool:
    """Whether node *n* is a home marking (reachable from every node)."""
    return queries.is_home_marking(ss, n)


def HomeSpace(ss: StateSpace, nodes: list[int]) -> bool:
    """Whether *nodes* is a home space: from every node some node of the list is reachable
    (equivalently: the list meets every terminal SCC)."""
    g = scc_graph(ss)
    hit = {g.component(n) for n in nodes}
    return all(c in hit for c in g.terminal)


def ListDeadTIs(ss: StateSpace) -> list[str]:
    """The dead transition instances (on no arc)."""
    return list(liveness(ss).dead_transitions)


def ListLiveTIs(ss: StateSpace) -> list[str]:
    """The live transition instances (on an arc of every terminal SCC)."""
    return list(liveness(ss).live_transitions)


def TIsDead(ss: StateSpace, tis: list[str], n: int) -> bool:
    """Whether none of the transition instances *tis* can occur from node *n* on
    (no arc of them is reachable from *n*)."""
    wanted = {ss.net.transition(t).index for t in tis}
    seen = {n}
    todo = [n]
    while todo:
        v = todo.pop()
        for a in ss.out_arcs(v):
            src, dst, be = ss.arc(a)
            if be.transition.index in wanted:
                return False
            if dst not in seen:
                seen.add(dst)
                todo.append(dst)
    return True


def _fair(ss: StateSpace, levels: tuple[str, ...]) -> list[str]:
    f = fairness(ss)
    return sorted(t.name for t in ss.net.transitions if f.verdict(t.name) in levels)


def ListImpartialTIs(ss: StateSpace) -> list[str]:
    """The impartial transition instances (all of them when there are no infinite occurrence sequences)."""
    return _fair(ss, (IMPARTIAL,))


def ListFairTIs(ss: StateSpace) -> list[str]:
    """The fair transition instances (impartial ones included, as in CPN Tools)."""
    return _fair(ss, (IMPARTIAL, FAIR))


def ListJustTIs(ss: StateSpace) -> list[str]:
    """The just transition instances (fair and impartial ones included)."""
    return _fair(ss, (IMPARTIAL, FAIR, JUST))


# --------------------------------------------------------------------------- bounds
def UpperInteger(ss: StateSpace, place: str | int) -> int:
    """The most tokens on the place instance in any node."""
    return queries.upper_integer_bound(ss, place)


def LowerInteger(ss: StateSpace, place: str | int) -> int:
    """The fewest tokens on the place instance in any node."""
    return queries.lower_integer_bound(ss, place)


def UpperMultiSet(ss: StateSpace, place: str | int) -> MultiSet:
    """The smallest multiset containing the place instance's marking in every node."""
    return queries.upper_multiset_bound(ss, place)


def LowerMultiSet(ss: StateSpace, place: str | int) -> MultiSet:
    """The largest multiset contained in the place instance's marking in every node."""
    return queries.lower_multiset_bound(ss, place)


# --------------------------------------------------------------------------- the SCC graph
def SccNoOfNodes(ss: StateSpace) -> int:
    """The number of strongly connected components."""
    return scc_graph(ss).num_nodes


def SccNoOfArcs(ss: StateSpace) -> int:
    """The number of state-space arcs between different components (CPN Tools' count)."""
    return scc_graph(ss).num_arcs


def SccListTerminal(ss: StateSpace) -> list[int]:
    """The terminal components."""
    return list(scc_graph(ss).terminal)


def SccTerminal(ss: StateSpace, c: int) -> bool:
    """Whether component *c* is terminal."""
    return scc_graph(ss).is_terminal(c)


def NodeToScc(ss: StateSpace, n: int) -> int:
    """The component of node *n* (components are numbered topologically, node 1's first)."""
    return scc_graph(ss).component(n)


def SccToNodes(ss: StateSpace, c: int) -> list[int]:
    """The nodes of component *c*."""
    return scc_graph(ss).members(c)
