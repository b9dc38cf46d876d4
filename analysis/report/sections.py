"""CPN Tools' standard state-space report, as data: one function per section.

* :func:`statistics` -- nodes, arcs, seconds, Full/Partial; SCC nodes and arcs.
* :func:`boundedness` -- best integer upper/lower bounds and best upper/lower
  multiset bounds per place instance, and two totals used for PNML /
  Model Checking Contest figures: ``max_tokens_in_place`` (the most copies of
  one colour on one place in any marking: a place of the unfolded net) and
  ``max_tokens_per_marking`` (the most tokens in one marking).
* :func:`home_properties` -- the home markings: all nodes of the terminal SCC
  when there is exactly one, else none.
* :func:`liveness` -- dead markings; dead transition instances (on no arc);
  live transition instances (on an arc inside *every* terminal SCC; a terminal
  SCC that is one dead node makes nothing live).
* :func:`fairness` -- per transition instance X, the strongest of
  ``"Impartial"`` (X occurs infinitely often in every infinite occurrence
  sequence), ``"Fair"`` (... in every infinite sequence in which X is enabled
  infinitely often), ``"Just"`` (... in every infinite sequence in which X is
  continuously enabled from some point), else ``"No Fairness"``.  Decided as
  CPN Tools does, on the SCCs of the graph with X's arcs removed: X is
  impartial iff that graph has no cycle; fair iff none of its cyclic SCCs
  contains a node where X is enabled; just iff the part of it where X is
  enabled everywhere has no cycle.  When the state space has no cycle there
  are no infinite occurrence sequences: every format then says so, as CPN
  Tools does ("No infinite occurrence sequences."), and lists no verdicts
  (``per_transition`` is empty; :meth:`FairnessProperties.verdict` still
  answers the vacuous ``"Impartial"``).

Transition and place instances appear by their CPN Tools names
(``Module'Name 1``), in name order.  Timestamps are ignored in bounds.

>>> import cpn
>>> from analysis.explore import state_space
>>> PH = cpn.colours.index("PH", 1, 3)
>>> p = cpn.var("p", PH)
>>> top = cpn.Module("Phil")
>>> think = top.place("Think", PH, init=PH.all()); eat = top.place("Eat", PH)
>>> take = top.transition("Take"); put = top.transition("Put")
>>> _ = top.arc(think, take, p); _ = top.arc(take, eat, p)
>>> _ = top.arc(eat, put, p); _ = top.arc(put, think, p)
>>> ss = state_space(cpn.Net(top))
>>> from analysis.report.standard import standard_report
>>> r = standard_report(ss)
>>> r.statistics.nodes, r.statistics.arcs, r.statistics.scc_nodes
(8, 24, 1)
>>> r.boundedness.integer["Phil'Eat 1"]
(3, 0)
>>> r.home.home_markings == tuple(range(1, 9)), r.liveness.live_transitions
(True, ("Phil'Put 1", "Phil'Take 1"))
>>> r.fairness.per_transition
{"Phil'Put 1": 'Impartial', "Phil'Take 1": 'Impartial'}
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cpn import MultiSet

from ..logic.queries import home_markings, multiset_bounds
from ..explore.scc import scc_graph, subgraph_components
from ..explore.statespace import StateSpace

__all__ = [
    "Statistics",
    "Boundedness",
    "HomeProperties",
    "LivenessProperties",
    "FairnessProperties",
    "statistics",
    "boundedness",
    "home_properties",
    "liveness",
    "fairness",
    "marking_text",
    "DEAD_MARKINGS_SHOWN",
    "IMPARTIAL",
    "FAIR",
    "JUST",
    "NO_FAIRNESS",
]

#: fairness verdict: the transition occurs infinitely often in every infinite occurrence sequence
IMPARTIAL = "Impartial"
#: fairness verdict: ... in every infinite sequence in which it is enabled infinitely often
FAIR = "Fair"
#: fairness verdict: ... in every infinite sequence in which it is continuously enabled from some point
JUST = "Just"
#: fairness verdict: none of the above
NO_FAIRNESS = "No Fairness"


@dataclass(frozen=True)
class Statistics:
    """The report's *Statistics* section: the sizes of the state space and of its SCC graph.

    Attributes
    ----------
    nodes, arcs : int
        Nodes and arcs of the state space.
    seconds : float
        Time taken to explore it.
    status : str
        ``"Full"`` or ``"Partial"`` (a stop option was hit: :attr:`stop_reason`).
    scc_nodes, scc_arcs : int
        Nodes and arcs of the SCC graph.
    scc_seconds : float
        Time taken to build the SCC graph.
    stop_reason : str or None
        Which stop option ended a partial exploration.
    backend : str
        Which backend explored the space (``"python"``, ``"compiled"``, ...).
    backend_note : str or None
        Why the compiled backend was not used, when it was not.
    """

    nodes: int
    arcs: int
    seconds: float
    status: str
    scc_nodes: int
    scc_arcs: int
    scc_seconds: float
    stop_reason: str | None = None
    backend: str = "python"
    backend_note: str | None = None


@dataclass(frozen=True)
class Boundedness:
    """The report's *Boundedness Properties*: integer and multiset bounds of every place instance.

    Attributes
    ----------
    integer : dict
        Place instance -> ``(upper, lower)`` number of tokens.
    upper_multiset, lower_multiset : dict
        Place instance -> the smallest multiset above (largest below) every marking of the place.
    max_tokens_in_place, max_tokens_per_marking : int or None
        The largest number of tokens on one place, and in one marking; ``None`` when no node
        was explored.
    upper_multiset_text, lower_multiset_text : dict
        The multiset bounds in CPN Tools' text, e.g. ``1`ph(1)++1`ph(2)``.
    """

    integer: dict[str, tuple[int, int]]
    upper_multiset: dict[str, MultiSet]
    lower_multiset: dict[str, MultiSet]
    max_tokens_in_place: int | None
    max_tokens_per_marking: int | None
    upper_multiset_text: dict[str, str] = field(default_factory=dict)
    lower_multiset_text: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class HomeProperties:
    """The report's *Home Properties*.

    Attributes
    ----------
    home_markings : tuple of int
        The nodes that are home markings (reachable from every node).
    all_nodes : bool
        Every node is a home marking (CPN Tools prints ``All``).
    """

    home_markings: tuple[int, ...]
    all_nodes: bool


@dataclass(frozen=True)
class LivenessProperties:
    """The report's *Liveness Properties*: dead markings, dead and live transition instances.

    Attributes
    ----------
    dead_markings : tuple of int
        The nodes without successors.
    dead_transitions : tuple of str
        Transition instances that occur on no arc.
    live_transitions : tuple of str
        Transition instances that can occur again from every node (they occur in every
        terminal SCC).
    num_transitions : int
        The number of transition instances of the net.
    dead_marking_texts : dict
        The markings of the first :data:`DEAD_MARKINGS_SHOWN` dead markings.
    """

    dead_markings: tuple[int, ...]
    dead_transitions: tuple[str, ...]
    live_transitions: tuple[str, ...]
    num_transitions: int
    #: the markings of the first :data:`DEAD_MARKINGS_SHOWN` dead markings:
    #: ``{node: ((place instance, multiset text), ...)}`` (non-empty places, and
    #: ``("time", t)`` last for a timed net)
    dead_marking_texts: dict[int, tuple[tuple[str, str], ...]] = field(default_factory=dict)


#: How many dead markings the report shows with their markings (all are listed by number).
DEAD_MARKINGS_SHOWN = 20


@dataclass(frozen=True)
class FairnessProperties:
    """The report's *Fairness Properties* (see the module docstring for the verdicts).

    Attributes
    ----------
    per_transition : dict
        Transition instance -> :data:`IMPARTIAL`, :data:`FAIR`, :data:`JUST` or
        :data:`NO_FAIRNESS`; empty when the state space has no cycle.
    infinite_sequences : bool
        ``False`` when the state space has no cycle (then :attr:`per_transition` is empty).
    """

    per_transition: dict[str, str]
    infinite_sequences: bool

    def verdict(self, transition: str) -> str:
        """The fairness of a transition instance; ``"Impartial"`` (vacuously) when there
        are no infinite occurrence sequences."""
        if not self.infinite_sequences:
            return IMPARTIAL
        return self.per_transition[transition]




def statistics(ss: StateSpace) -> Statistics:
    """The *Statistics* section of *ss*: its size, its SCC graph's size and how it was explored.

    Examples
    --------
    >>> import cpn
    >>> from analysis.explore import state_space
    >>> top = cpn.Module("M")
    >>> a = top.place("A", cpn.UNIT, init=[()]); b = top.place("B", cpn.UNIT)
    >>> t = top.transition("T"); _ = top.arc(a, t, None); _ = top.arc(t, b, None)
    >>> s = statistics(state_space(cpn.Net(top)))
    >>> s.nodes, s.arcs, s.status, s.scc_nodes
    (2, 1, 'Full', 2)
    """
    g = scc_graph(ss)
    return Statistics(ss.num_nodes, ss.num_arcs, ss.seconds, ss.status, g.num_nodes, g.num_arcs,
                      g.seconds, ss.stop_reason, getattr(ss, "backend", "python"), getattr(ss, "backend_note", None))


def boundedness(ss: StateSpace) -> Boundedness:
    """Best bounds over the explored nodes.

    A space with no node (``max_nodes=0``) has no bounds: the dictionaries are
    empty and the two totals ``None`` -- never a bound of 0 for a marked place.
    Token counts beyond 64 bits are exact (Python integers).
    """
    if getattr(ss, "reduction", None) is not None:  # refused, or answered by the reduction
        return _reduced(ss, "boundedness")
    net = ss.net
    integer: dict[str, tuple[int, int]] = {}
    upper: dict[str, MultiSet] = {}
    lower: dict[str, MultiSet] = {}
    if ss.num_nodes == 0:
        return Boundedness({}, {}, {}, None, None, {}, {})  # type: ignore[arg-type]
    fast = ss.count_bounds() if hasattr(ss, "count_bounds") else None
    if fast is not None:  # the compiled store's one pass over its packed rows
        ints, ups, lows, most = fast
        for p in net.places:
            integer[p.name] = ints[p.index]
            upper[p.name] = MultiSet(ups[p.index])
            lower[p.name] = MultiSet(lows[p.index])
        return _bounds(net, integer, upper, lower, max((max(u.values()) for u in ups.values() if u), default=0),
                       most)
    columns = []
    total = 0
    for p in net.places:
        ids, values = ss.place_column(p.index)
        sizes = [m.size for m in values]
        total += max(sizes, default=0)
        columns.append((p, ids, values, sizes))
    # int64 unless a marking may hold 2**63 tokens or more (then exact Python ints)
    dtype: Any = np.int64 if total < 2**63 else object
    per_marking = np.zeros(ss.num_nodes, dtype=dtype)
    max_in_place = 0
    for p, ids, values, sizes in columns:
        used = np.flatnonzero(np.bincount(ids, minlength=len(values))) if len(ids) else np.zeros(0, np.int64)
        distinct = [values[j] for j in used.tolist()]
        size_of = np.array(sizes, dtype=dtype)
        per_marking += size_of[ids] if len(values) else 0
        up, low = multiset_bounds(distinct)
        if distinct:
            s = [sizes[j] for j in used.tolist()]
            integer[p.name] = (int(max(s)), int(min(s)))
        else:
            integer[p.name] = (0, 0)
        upper[p.name] = MultiSet(up)
        lower[p.name] = MultiSet(low)
        if up:
            max_in_place = max(max_in_place, max(up.values()))
    return _bounds(net, integer, upper, lower, max_in_place, int(per_marking.max()) if len(per_marking) else 0)


def _bounds(net: Any, integer: dict, upper: dict, lower: dict, max_in_place: int, per_marking: int) -> Boundedness:
    order = sorted(integer)
    cs = {p.name: p.colour_set for p in net.places}
    return Boundedness(
        {k: integer[k] for k in order},
        {k: upper[k] for k in order},
        {k: lower[k] for k in order},
        max_in_place,
        per_marking,
        {k: _text(upper[k], cs[k]) for k in order},
        {k: _text(lower[k], cs[k]) for k in order},
    )










def _reduced(ss: Any, name: str) -> Any:
    """Section *name* of a reduced state space (:func:`analysis.reduce.report.section`): refused
    (:class:`analysis.reduce.ReductionRefused`) unless the reduction preserves it."""
    return ss.reduction.section(ss, name)


def _text(m: MultiSet, cs: Any) -> str:
    if not m:
        return "empty"
    return m.text(cs.show, cs.key)


def home_properties(ss: StateSpace) -> HomeProperties:
    """The *Home Properties* section of *ss*: its home markings (a reduced space answers through its reduction)."""
    if getattr(ss, "reduction", None) is not None:
        return _reduced(ss, "home")
    members = tuple(home_markings(ss))
    return HomeProperties(members, bool(members) and len(members) == ss.num_nodes)


_SEEN_CELLS = 1 << 24  # terminal components x transitions counted in a boolean table, beyond: by sorting


def liveness(ss: StateSpace) -> LivenessProperties:
    """The *Liveness Properties* section of *ss*: dead markings, dead and live transition instances.

    A transition instance is live when it occurs in every terminal SCC (so it can occur again
    from every reachable marking); a reduced space answers through its reduction.
    """
    if getattr(ss, "reduction", None) is not None:
        return _reduced(ss, "liveness")
    net = ss.net
    g = scc_graph(ss)
    tr = ss.arc_transitions()
    T = len(net.transitions)
    occurs = np.bincount(tr, minlength=T + 1) > 0 if len(tr) else np.zeros(T + 1, dtype=bool)
    dead_t = tuple(sorted(t.name for t in net.transitions if not occurs[t.index]))
    comp = np.asarray(g._comp, dtype=np.int64)
    term = np.zeros(g.num_nodes + 1, dtype=bool)
    term[list(g.terminal)] = True
    cs = comp[ss.arc_sources()]
    mask = g.inner_arcs() & term[cs]
    live_t: tuple[str, ...] = ()
    K = len(g.terminal)
    if K and mask.any():
        # per transition instance, in how many terminal components it occurs
        if K * (T + 1) <= _SEEN_CELLS:
            which = np.zeros(g.num_nodes + 1, dtype=np.int64)
            which[list(g.terminal)] = np.arange(K)
            seen = np.zeros((K, T + 1), dtype=bool)
            seen[which[cs[mask]], tr[mask]] = True
            per_t = seen.sum(axis=0)
        else:
            pairs = np.unique(cs[mask] * (T + 1) + tr[mask])
            per_t = np.bincount(pairs % (T + 1), minlength=T + 1)
        live_t = tuple(sorted(t.name for t in net.transitions if per_t[t.index] == K))
    dead = tuple(ss.dead_markings())
    return LivenessProperties(dead, dead_t, live_t, len(net.transitions),
                              {n: marking_text(ss, n) for n in dead[:DEAD_MARKINGS_SHOWN]})


def marking_text(ss: StateSpace, n: int) -> tuple[tuple[str, str], ...]:
    """The marking of node *n* as ``(place instance, CPN Tools multiset text)`` pairs, non-empty
    places only, in place order; ``("time", t)`` last for a timed net."""
    net = ss.net
    st = ss.state(n)
    out = [(p.name, _text(m, p.colour_set)) for p, m in zip(net.places, st.marking) if m]
    if getattr(net, "is_timed", False):
        out.append(("time", str(st.time)))
    return tuple(out)


def fairness(ss: StateSpace) -> FairnessProperties:
    """CPN Tools' fairness of every transition instance (in machine code when
    numba is available: :func:`analysis.explore.compiled.graph.fairness`)."""
    if getattr(ss, "reduction", None) is not None:
        return _reduced(ss, "fairness")
    try:
        from ..explore.compiled.graph import fairness as kernel
    except Exception:  # noqa: BLE001 -- numba missing or broken: the numpy version
        return _fairness_numpy(ss)
    net = ss.net
    g = scc_graph(ss)
    inner = np.ascontiguousarray(g.inner_arcs(), dtype=np.bool_)
    if not inner.any():  # no cycle, no infinite occurrence sequence: CPN Tools lists no verdicts
        return FairnessProperties({}, False)
    starts = np.asarray(ss.arc_starts(), dtype=np.int64)
    codes = kernel(ss.num_nodes, starts, ss.arc_targets(), ss.arc_transitions(), len(net.transitions), inner)
    kinds = (IMPARTIAL, FAIR, JUST, NO_FAIRNESS)
    out = {t.name: kinds[int(codes[t.index])] for t in sorted(net.transitions, key=lambda t: t.name)}
    return FairnessProperties(out, True)


def _fairness_numpy(ss: StateSpace) -> FairnessProperties:
    net = ss.net
    g = scc_graph(ss)
    n = ss.num_nodes
    inner = g.inner_arcs()
    src_all = ss.arc_sources()
    tr_all = ss.arc_transitions()
    # only arcs inside an SCC of the whole graph can lie on a cycle
    src = src_all[inner].astype(np.int64)
    dst = ss.arc_targets()[inner].astype(np.int64)
    tr = tr_all[inner]
    infinite = bool(len(src))
    out: dict[str, str] = {}
    if not infinite:  # no cycle, no infinite occurrence sequence: CPN Tools lists no verdicts
        return FairnessProperties(out, False)
    for t in sorted(net.transitions, key=lambda t: t.name):
        keep = tr != t.index
        s, d = src[keep], dst[keep]
        if not len(s):
            out[t.name] = IMPARTIAL
            continue
        ca = subgraph_components(n, s, d)
        cyc = ca[s] == ca[d]
        if not cyc.any():
            out[t.name] = IMPARTIAL
            continue
        enabled = np.zeros(n + 1, dtype=bool)
        enabled[src_all[tr_all == t.index]] = True
        cyclic_comp = np.zeros(len(ca) + 1, dtype=bool)
        cyclic_comp[ca[s[cyc]]] = True
        if not (cyclic_comp[ca[1:]] & enabled[1:]).any():
            out[t.name] = FAIR
            continue
        both = enabled[s] & enabled[d]
        s2, d2 = s[both], d[both]
        if not len(s2):
            out[t.name] = JUST
            continue
        c2 = subgraph_components(n, s2, d2)
        out[t.name] = NO_FAIRNESS if (c2[s2] == c2[d2]).any() else JUST
    return FairnessProperties(out, infinite)


