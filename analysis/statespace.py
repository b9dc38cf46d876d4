"""State-space exploration and the :class:`StateSpace` it produces.

:func:`state_space` explores breadth-first from ``net.initial_state`` using
only the net's transition-system interface: ``net.successor_keys`` for
untimed nets (successors in the store's terms: the generated code interns the
place multisets that change, so known successors cost no objects),
``net.successors`` for timed nets, with a branching option, or when the net
overrides ``successors`` (a subclass or wrapper that reduces or filters them),
and ``net.condense`` for time condensation.  Nodes
are markings (with model time for timed nets), numbered from 1 in the order
found; arcs are binding elements, numbered from 1, so two binding elements
leading to the same marking are two arcs (CPN Tools' count).

Stop options (``max_nodes``, ``max_arcs``, ``max_seconds``, ``stop``) and
Ctrl-C give a *Partial* space, never an exception.  A Partial space keeps one
invariant: nodes ``1 .. ss.num_expanded`` are fully expanded (all their arcs
are stored) and the later nodes have no out arcs stored at all.  A node whose
expansion was cut by a limit is rolled back (its arcs and the nodes only it
found are dropped), so ``max_nodes`` / ``max_arcs`` are never exceeded.

>>> import cpn
>>> PH = cpn.colours.index("PH", 1, 3)
>>> p = cpn.var("p", PH)
>>> top = cpn.Module("Phil")
>>> think = top.place("Think", PH, init=PH.all())
>>> eat = top.place("Eat", PH)
>>> sticks = top.place("Sticks", PH, init=PH.all())
>>> take = top.transition("Take"); put = top.transition("Put")
>>> _ = top.arc(think, take, p); _ = top.arc(take, eat, p)
>>> _ = top.arc(sticks, take, lambda p: cpn.ms(p, PH.succ(p)))
>>> _ = top.arc(eat, put, p); _ = top.arc(put, think, p)
>>> _ = top.arc(put, sticks, lambda p: cpn.ms(p, PH.succ(p)))
>>> ss = state_space(cpn.Net(top))
>>> ss.status, ss.num_nodes, ss.num_arcs
('Full', 4, 6)
>>> ss.out_arcs(1), ss.successors(1)
([1, 2, 3], [2, 3, 4])
>>> ss.arc(1)
(1, 2, (Phil'Take 1, <p=ph(1)>))
>>> ss.path_to(3)
[(Phil'Take 1, <p=ph(2)>)]
>>> state_space(ss.net, max_nodes=2).status
'Partial'
"""

from __future__ import annotations

import gc
import time as _time
from array import array
from collections.abc import Callable, Sequence
from typing import Any

import cpn
from cpn import BindingElement, State

from .store import ArcStore, StateStore

__all__ = ["state_space", "StateSpace"]

_PROGRESS_AFTER = 1.5  # seconds before an automatic progress bar appears


class StateSpace:
    """A state space: nodes, arcs, and how the exploration ended.

    Read-only after :func:`state_space` returns.  Nodes are ``1 .. num_nodes``,
    arcs ``1 .. num_arcs``.

    Attributes
    ----------
    net : cpn.Net
    status : str
        ``"Full"`` or ``"Partial"``.
    stop_reason : str or None
        ``None`` for a full space, else ``"max_nodes"``, ``"max_arcs"``,
        ``"max_seconds"``, ``"predicate"``, ``"interrupted"`` or
        ``"branching"`` (branching options dropped some binding elements).
    seconds : float
        Wall-clock time of the exploration.
    num_nodes, num_arcs : int
    num_expanded : int
        Nodes ``1 .. num_expanded`` are fully expanded.
    condensed : bool
        Whether time condensation was applied to every state.
    """

    def __init__(self, net: cpn.Net, store: StateStore, arcs: ArcStore, out_start: array,
                 parent_arc: array, status: str, stop_reason: str | None, seconds: float,
                 condensed: bool, cut_nodes: frozenset[int] = frozenset()) -> None:
        self.net = net
        self.cut_nodes = frozenset(cut_nodes)  # expanded, but a branching option dropped some arcs
        self._store = store
        self._arcs = arcs
        self._out_start = out_start  # node k's out arcs are positions out_start[k] .. out_start[k+1]-1
        self._parent_arc = parent_arc  # arc (from 1) that discovered node k; 0 for node 1
        self.status = status
        self.stop_reason = stop_reason
        self.seconds = seconds
        self.condensed = condensed
        self.num_nodes = len(store)
        self.num_arcs = len(arcs)
        self.num_expanded = len(out_start) - 2
        self._in: tuple[list[int], list[int]] | None = None
        self._starts: list[int] | None = None
        self._np: dict[str, Any] = {}

    # -- nodes ----------------------------------------------------------------
    def nodes(self) -> range:
        return range(1, self.num_nodes + 1)

    def arcs(self) -> range:
        return range(1, self.num_arcs + 1)

    def _check_node(self, n: int) -> None:
        if not (isinstance(n, int) and 1 <= n <= self.num_nodes):
            raise cpn.UnknownElementError(
                f"no node {n!r} in this state space; nodes are 1..{self.num_nodes}"
            )

    def _check_arc(self, a: int) -> None:
        if not (isinstance(a, int) and 1 <= a <= self.num_arcs):
            raise cpn.UnknownElementError(f"no arc {a!r} in this state space; arcs are 1..{self.num_arcs}")

    def state(self, n: int) -> State:
        """The state (marking and model time) of node *n*."""
        self._check_node(n)
        return self._store.states[n]  # type: ignore[return-value]

    def node_of(self, state: State) -> int | None:
        """The node of *state*, or ``None`` if it was not found.

        For a condensed space, *state* is condensed before the look-up.
        """
        if self.condensed:
            state = self.net.condense(state)
        return self._store.find(state)

    def is_expanded(self, n: int) -> bool:
        """Whether all arcs out of node *n* are in the space (not so for nodes
        never expanded in a Partial space, nor for nodes whose binding elements
        a branching option dropped)."""
        self._check_node(n)
        return n <= self.num_expanded and n not in self.cut_nodes

    # -- arcs -----------------------------------------------------------------
    def arc(self, a: int) -> tuple[int, int, BindingElement]:
        """``(source node, target node, binding element)`` of arc *a*."""
        self._check_arc(a)
        arcs = self._arcs
        return arcs.src[a - 1], arcs.dst[a - 1], arcs.elements[arcs.bid[a - 1]]

    def binding_element(self, a: int) -> BindingElement:
        self._check_arc(a)
        return self._arcs.elements[self._arcs.bid[a - 1]]

    def out_arcs(self, n: int) -> list[int]:
        """The arcs out of node *n* (empty for a node that was not expanded)."""
        self._check_node(n)
        if n > self.num_expanded:
            return []
        s = self._out_start
        return list(range(s[n] + 1, s[n + 1] + 1))

    def in_arcs(self, n: int) -> list[int]:
        """The arcs into node *n*."""
        self._check_node(n)
        starts, order = self._in_index()
        return [a + 1 for a in order[starts[n]:starts[n + 1]]]

    def successors(self, n: int) -> list[int]:
        """The distinct successor nodes of *n*, in arc order."""
        dst = self._arcs.dst
        return list(dict.fromkeys(dst[a - 1] for a in self.out_arcs(n)))

    def predecessors(self, n: int) -> list[int]:
        """The distinct predecessor nodes of *n*, in arc order."""
        src = self._arcs.src
        return list(dict.fromkeys(src[a - 1] for a in self.in_arcs(n)))

    def out_degree(self, n: int) -> int:
        self._check_node(n)
        if n > self.num_expanded:
            return 0
        return self._out_start[n + 1] - self._out_start[n]

    # -- whole-graph views (for algorithms) ------------------------------------
    def arc_starts(self) -> list[int]:
        """CSR offsets, length ``num_nodes + 2``: node *n*'s out arcs are the
        0-based arc positions ``starts[n] .. starts[n+1]-1`` (arc number = position + 1)."""
        if self._starts is None:
            s = self._out_start.tolist()
            last = s[-1]
            s.extend([last] * (self.num_nodes + 2 - len(s)))
            self._starts = s
        return self._starts

    def arc_sources(self) -> Any:
        """Read-only numpy int32 array: source node of the arc at each 0-based position."""
        return self._view("src", self._arcs.src)

    def arc_targets(self) -> Any:
        """Read-only numpy int32 array: target node of the arc at each 0-based position."""
        return self._view("dst", self._arcs.dst)

    def arc_element_ids(self) -> Any:
        """Read-only numpy int32 array: index into :attr:`elements` per arc position."""
        return self._view("bid", self._arcs.bid)

    def arc_transitions(self) -> Any:
        """Read-only numpy int32 array: transition-instance index per arc position."""
        if "tr" not in self._np:
            import numpy as np

            per_elem = np.array([be.transition.index for be in self._arcs.elements], dtype=np.int32)
            t = per_elem[self.arc_element_ids()] if len(per_elem) else np.zeros(0, dtype=np.int32)
            t.flags.writeable = False
            self._np["tr"] = t
        return self._np["tr"]

    @property
    def elements(self) -> Sequence[BindingElement]:
        """The distinct binding elements on arcs (each stored once)."""
        return tuple(self._arcs.elements)

    def _view(self, key: str, buf: array) -> Any:
        if key not in self._np:
            import numpy as np

            v = np.frombuffer(buf, dtype=np.int32) if len(buf) else np.zeros(0, dtype=np.int32)
            v.flags.writeable = False
            self._np[key] = v
        return self._np[key]

    def _in_index(self) -> tuple[list[int], list[int]]:
        if self._in is None:
            import numpy as np

            dst = self.arc_targets()
            order = np.argsort(dst, kind="stable")
            starts = np.searchsorted(dst[order], np.arange(self.num_nodes + 2))
            self._in = (starts.tolist(), order.tolist())
        return self._in

    # -- simple properties -------------------------------------------------------
    def dead_markings(self) -> list[int]:
        """Nodes with no out arcs.  In a Partial space only fully expanded nodes
        count (a node that was never expanded is not known to be dead)."""
        s = self._out_start
        cut = self.cut_nodes
        return [n for n in range(1, self.num_expanded + 1) if s[n] == s[n + 1] and n not in cut]

    def path_to(self, n: int) -> list[BindingElement]:
        """A shortest occurrence sequence from node 1 to node *n* (BFS parents)."""
        self._check_node(n)
        arcs = self._arcs
        out = []
        while n != 1:
            a = self._parent_arc[n] - 1
            out.append(arcs.elements[arcs.bid[a]])
            n = arcs.src[a]
        out.reverse()
        return out

    def nodes_in_path(self, n: int) -> list[int]:
        """The nodes of :meth:`path_to` *n*, from 1 to *n*."""
        self._check_node(n)
        out = [n]
        while n != 1:
            n = self._arcs.src[self._parent_arc[n] - 1]
            out.append(n)
        out.reverse()
        return out

    def __len__(self) -> int:
        return self.num_nodes

    def __repr__(self) -> str:
        why = f" ({self.stop_reason})" if self.stop_reason else ""
        return (f"<state space of {self.net.name}: {self.num_nodes} nodes, {self.num_arcs} arcs, "
                f"{self.status}{why}>")


def state_space(
    net: cpn.Net,
    *,
    max_nodes: int | None = None,
    max_arcs: int | None = None,
    max_seconds: float | None = None,
    stop: Callable[[State], bool] | None = None,
    branching: int | Callable[[BindingElement], bool] | None = None,
    condense: bool = False,
    progress: bool | None = None,
) -> StateSpace:
    """Explore the state space of *net* breadth-first.

    Parameters
    ----------
    net : cpn.Net
    max_nodes, max_arcs : int, optional
        Stop before storing more nodes / arcs than this (CPN Tools' stop options).
    max_seconds : float, optional
        Stop after this much wall-clock time.
    stop : callable, optional
        ``stop(state) -> bool``; exploration stops once a node satisfying it is
        found (the node is kept; the node being expanded is finished).
    branching : int or callable, optional
        An ``int`` *k*: at most *k* binding elements of each transition
        instance per node (the first found).  A callable: only binding
        elements for which it returns true.  Dropping any makes the space
        Partial (``stop_reason == "branching"`` unless another stop came first).
    condense : bool
        Timed nets: apply ``net.condense`` to every state (time-equivalence).
    progress : bool, optional
        ``None`` shows a tqdm bar only once the run takes more than 1.5 s.

    Returns
    -------
    StateSpace
    """
    for name, val in (("max_nodes", max_nodes), ("max_arcs", max_arcs)):
        if val is not None and (not isinstance(val, int) or isinstance(val, bool) or val < 0):
            raise cpn.errors.CPNError(f"{name} must be a non-negative int or None, got {val!r}")
    if max_seconds is not None and not max_seconds >= 0:
        raise cpn.errors.CPNError(f"max_seconds must be a non-negative number or None, got {max_seconds!r}")
    if branching is not None and not callable(branching) and (
            not isinstance(branching, int) or isinstance(branching, bool) or branching < 1):
        raise cpn.errors.CPNError(f"branching must be a positive int or a predicate, got {branching!r}")

    t0 = _time.perf_counter()
    store = StateStore()
    arcs = ArcStore()
    out_start = array("i", [0, 0])
    parent_arc = array("i", [0, 0])
    condense = bool(condense and net.is_timed)
    cond = net.condense
    s0 = net.initial_state
    if condense:
        s0 = cond(s0)
    stop_reason: str | None = None
    cut_by_branching = False
    cut_nodes: set[int] = set()

    if max_nodes == 0:
        return StateSpace(net, store, arcs, array("i", [0]), array("i", [0]), "Partial", "max_nodes",
                          _time.perf_counter() - t0, condense)
    store.add_new(s0)
    if stop is not None and stop(store.states[1]):  # type: ignore[arg-type]
        return StateSpace(net, store, arcs, out_start, parent_arc, "Partial", "predicate",
                          _time.perf_counter() - t0, condense)

    states = store.states
    keys = store.keys
    index = store._index
    tables, objs = store._tables, store._objs
    add_key = store.add_key
    elements = arcs.elements
    ids = arcs._ids
    src_app, dst_app, bid_app = arcs.src.append, arcs.dst.append, arcs.bid.append
    par_app = parent_arc.append
    succ = net.successors
    writes = written_places(net, condense)
    # untimed nets: the generated code interns the changed places itself and
    # yields state keys (no multiset or state object for a known successor)
    fast = branching is None and explores_by_keys(net)
    cz = _Condenser.make(net) if condense else None
    succ_keys = net.successor_keys
    limit_nodes = max_nodes if max_nodes is not None else -1
    limit_arcs = max_arcs if max_arcs is not None else -1
    deadline = t0 + max_seconds if max_seconds is not None else None
    bar = None
    show_after = None if progress is False else (t0 if progress else t0 + _PROGRESS_AFTER)
    next_tick = 0
    k = 1
    nodes_before = 1
    # States are acyclic data; the cyclic collector would only rescan the
    # growing store again and again (about a third of the run time).
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        while k < len(states):
            nodes_before = len(states) - 1
            parent = states[k]
            pm = parent[0]  # type: ignore[index]
            pk = keys[k]
            if fast:
                out = succ_keys(pm, pk, store)
            else:
                out = succ(parent)  # type: ignore[arg-type]
                if branching is not None:
                    kept = _branch(out, branching)
                    if len(kept) != len(out):
                        cut_by_branching = True
                        cut_nodes.add(k)
                    out = kept
                out = _keyed(out, pm, pk, writes, store, cond if condense else None, cz)
            found = False
            for be, key in out:
                n = index.get(key)
                if n is None:
                    if len(states) - 1 == limit_nodes:
                        stop_reason = "max_nodes"
                        break
                    m = list(pm)
                    for i in writes[be[0].index]:
                        m[i] = objs[i][key[i]]
                    st = State(tuple(m), key[-1])
                    n = add_key(key, st)
                    par_app(len(arcs.src) + 1)
                    if stop is not None and stop(st):
                        found = True
                b = ids.get(be)
                if b is None:
                    be = BindingElement(*be)
                    b = ids[be] = len(elements)
                    elements.append(be)
                src_app(k)
                dst_app(n)
                bid_app(b)
            if stop_reason is None and limit_arcs >= 0 and len(arcs.src) > limit_arcs:
                stop_reason = "max_arcs"
            if stop_reason is not None:
                _rollback(store, arcs, parent_arc, out_start, nodes_before)
                break
            out_start.append(len(arcs.src))
            k += 1
            if found:
                stop_reason = "predicate"
                break
            if show_after is not None or deadline is not None:
                now = _time.perf_counter()
                if deadline is not None and now >= deadline and k < len(states):
                    stop_reason = "max_seconds"
                    break
                if show_after is not None and now >= show_after:
                    if bar is None:
                        bar = _make_bar(net, k - 1)
                        show_after = now if bar is not None else None
                    if bar is not None and k >= next_tick:
                        bar.n = k - 1
                        bar.set_postfix_str(f"{len(states) - 1} found, {len(arcs.src)} arcs", refresh=True)
                        next_tick = k + 256
    except KeyboardInterrupt:
        stop_reason = "interrupted"
        if len(out_start) - 1 == k:  # node k was not finished
            _rollback(store, arcs, parent_arc, out_start, nodes_before)
        else:
            arcs.truncate(out_start[-1])
    finally:
        if gc_was_enabled:
            gc.enable()
        if bar is not None:
            bar.n = len(out_start) - 2
            bar.close()
    if stop_reason is None and cut_by_branching:
        stop_reason = "branching"
    status = "Full" if stop_reason is None else "Partial"
    return StateSpace(net, store, arcs, out_start, parent_arc, status, stop_reason,
                      _time.perf_counter() - t0, condense, frozenset(cut_nodes))


def _rollback(store: StateStore, arcs: ArcStore, parent_arc: array, out_start: array, nodes: int) -> None:
    """Undo a partly done expansion: back to *nodes* nodes and the arcs of finished nodes."""
    arcs.truncate(out_start[-1])
    store.truncate(nodes)
    del parent_arc[nodes + 1:]


def written_places(net: cpn.Net, condense: bool) -> list[tuple[int, ...]]:
    """Per transition instance, the places whose multiset an occurrence may
    replace: its writes, or every place when condensation rebuilds the timed ones."""
    every = tuple(range(len(net.places)))
    return [every if condense else tuple(sorted(t.writes)) for t in net.transitions]


def explores_by_keys(net: Any) -> bool:
    """Whether explorers may use ``net.successor_keys`` instead of ``net.successors``.

    Untimed :class:`cpn.Net` objects only; a net whose ``successors`` is
    overridden (a reduction, a wrapper) is explored through it, since the
    generated code would bypass the override.
    """
    return (isinstance(net, cpn.Net) and not net.is_timed
            and type(net).successors is cpn.Net.successors and "successors" not in vars(net))


class _Condenser:
    """Time condensation of successors in store terms: what ``net.condense``
    does (time 0, timestamps of timed places shifted by the successor's time,
    floored at 0), with the shift of a place the occurrence did not touch
    memoised per (place, canonical multiset id, time) -- few distinct
    triples, most of the shifts."""

    __slots__ = ("timed", "memo")

    _LIMIT = 1 << 18

    def __init__(self, net: cpn.Net) -> None:
        self.timed = tuple(p.colour_set.timed for p in net.places)
        self.memo: dict[tuple, int] = {}

    @staticmethod
    def make(net: Any) -> "_Condenser | None":
        """A condenser for *net*, or ``None`` when its ``condense`` is overridden (then it is called)."""
        if isinstance(net, cpn.Net) and type(net).condense is cpn.Net.condense and "condense" not in vars(net):
            return _Condenser(net)
        return None


def _keyed(out: list, pm: tuple, pk: tuple, writes: list, store: StateStore,
           cond: Callable[[State], State] | None, cz: _Condenser | None = None) -> list:
    """``(binding element, state)`` pairs as ``(binding element, key)`` pairs,
    the changed multisets interned in *store*; condensed by *cz* (or by
    calling *cond*) if given."""
    place_id = store.place_id
    res = []
    if cz is not None:
        timed, memo = cz.timed, cz.memo
        for be, s in out:
            mk, t = s
            key = list(pk)
            for i in writes[be.transition.index]:
                x = mk[i]
                if timed[i]:
                    if x is pm[i]:  # untouched: the parent's canonical multiset
                        mkey = (i, pk[i], t)
                        j = memo.get(mkey)
                        if j is None:
                            if len(memo) >= cz._LIMIT:
                                memo.clear()
                            j = memo[mkey] = place_id(i, x.shifted(-t, 0))
                        key[i] = j
                    else:
                        key[i] = place_id(i, x.shifted(-t, 0))
                elif x is not pm[i]:
                    key[i] = place_id(i, x)
            key[-1] = 0
            res.append((be, tuple(key)))
        return res
    for be, s in out:
        if cond is not None:
            s = cond(s)
        mk = s[0]
        key = list(pk)
        for i in writes[be.transition.index]:
            x = mk[i]
            if x is not pm[i]:
                key[i] = place_id(i, x)
        key[-1] = s[1]
        res.append((be, tuple(key)))
    return res


def _branch(out: list, branching: int | Callable[[BindingElement], bool]) -> list:
    if callable(branching):
        return [(be, s) for be, s in out if branching(be)]
    seen: dict[Any, int] = {}
    kept = []
    for be, s in out:
        c = seen.get(be.transition, 0)
        if c < branching:
            seen[be.transition] = c + 1
            kept.append((be, s))
    return kept


def _make_bar(net: cpn.Net, done: int = 0) -> Any:
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover
        return None
    # start at the nodes already expanded so the first rate shown is not inflated
    return tqdm(desc=f"state space of {net.name}", unit=" nodes", leave=False, mininterval=0.5, initial=done)
