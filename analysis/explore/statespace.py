"""State-space exploration and the :class:`StateSpace` it produces.

:func:`state_space` explores breadth-first from ``net.initial_state`` with
the one explorer, :class:`analysis.explore.bfs.BreadthFirst`, which knows the
net only through the transition-system protocol (``successor_keys``, with
time condensation and the branching options) and the states only through
:class:`analysis.explore.store.StateStore`.  Nodes are markings (with model time for
timed nets), numbered from 1 in the order found; arcs are binding elements,
numbered from 1, so two binding elements leading to the same marking are two
arcs (CPN Tools' count).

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

import time as _time
from array import array
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import cpn
from cpn import BindingElement, MultiSet, State

from .bfs import BreadthFirst, check_limits
from .store import ArcStore, StateStore

__all__ = ["state_space", "StateSpace"]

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
    backend : str
        ``"python"`` or ``"compiled"``: which backend explored it.
    backend_note : str or None
        With ``backend="auto"``, why the compiled backend was not used.
    reduction : analysis.reduce.Reduction or None
        With ``reduce=``: the reduction and what it preserves.
    """

    backend = "python"
    reduction: Any = None
    backend_note: str | None = None
    backend_info: dict[str, Any] = {}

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
        return self._store.state_of(n)

    def states(self) -> Iterator[State]:
        """The states of nodes 1, 2, ... in order."""
        return iter(self._store.states())

    def place_column(self, place: int) -> tuple[Any, Sequence[MultiSet]]:
        """Place *place*'s marking in every node, compactly: ``(ids, values)``
        where ``values[ids[n - 1]]`` is the multiset on the place in node *n*
        (``ids`` a read-only numpy int32 array; ``values`` the distinct
        multisets, some perhaps in no node of a Partial space)."""
        key = ("col", place)
        if key not in self._np:
            self._np[key] = self._store.place_column(place)
        return self._np[key]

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
        return int(arcs.src[a - 1]), int(arcs.dst[a - 1]), arcs.elements[arcs.bid[a - 1]]

    def binding_element(self, a: int) -> BindingElement:
        self._check_arc(a)
        return self._arcs.elements[self._arcs.bid[a - 1]]

    def out_arcs(self, n: int) -> list[int]:
        """The arcs out of node *n* (empty for a node that was not expanded)."""
        self._check_node(n)
        if n > self.num_expanded:
            return []
        s = self._out_start
        return list(range(int(s[n]) + 1, int(s[n + 1]) + 1))

    def in_arcs(self, n: int) -> list[int]:
        """The arcs into node *n*."""
        self._check_node(n)
        starts, order = self._in_index()
        return [a + 1 for a in order[starts[n]:starts[n + 1]]]

    def successors(self, n: int) -> list[int]:
        """The distinct successor nodes of *n*, in arc order."""
        dst = self._arcs.dst
        return list(dict.fromkeys(int(dst[a - 1]) for a in self.out_arcs(n)))

    def predecessors(self, n: int) -> list[int]:
        """The distinct predecessor nodes of *n*, in arc order."""
        src = self._arcs.src
        return list(dict.fromkeys(int(src[a - 1]) for a in self.in_arcs(n)))

    def out_degree(self, n: int) -> int:
        self._check_node(n)
        if n > self.num_expanded:
            return 0
        return int(self._out_start[n + 1] - self._out_start[n])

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

            if isinstance(buf, np.ndarray):
                v = buf.astype(np.int32, copy=False) if len(buf) else np.zeros(0, dtype=np.int32)
            else:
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
        import numpy as np

        s = np.asarray(self._out_start, dtype=np.int64)
        k = self.num_expanded
        dead = (np.flatnonzero(s[2:k + 2] == s[1:k + 1]) + 1).tolist()
        cut = self.cut_nodes
        return [n for n in dead if n not in cut] if cut else dead

    def path_to(self, n: int) -> list[BindingElement]:
        """A shortest occurrence sequence from node 1 to node *n* (BFS parents)."""
        self._check_node(n)
        arcs = self._arcs
        out = []
        while n != 1:
            a = int(self._parent_arc[n]) - 1
            out.append(arcs.elements[arcs.bid[a]])
            n = int(arcs.src[a])
        out.reverse()
        return out

    def nodes_in_path(self, n: int) -> list[int]:
        """The nodes of :meth:`path_to` *n*, from 1 to *n*."""
        self._check_node(n)
        out = [n]
        while n != 1:
            n = int(self._arcs.src[int(self._parent_arc[n]) - 1])
            out.append(n)
        out.reverse()
        return out

    def __len__(self) -> int:
        return self.num_nodes

    def __repr__(self) -> str:
        why = f" ({self.stop_reason})" if self.stop_reason else ""
        return (f"<state space of {self.net.name}: {self.num_nodes} nodes, {self.num_arcs} arcs, "
                f"{self.status}{why}>")


BACKENDS = ("auto", "python", "compiled")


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
    backend: str = "auto",
    reduce: Any = None,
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
        ``None`` shows a tqdm bar only once the run takes more than 1.5 s,
        and only when stderr is a terminal; ``True`` always, ``False`` never.
    backend : ``"auto"``, ``"python"`` or ``"compiled"``
        ``"compiled"`` unfolds a net with finite colour sets to integer
        vectors and explores it in machine code (:mod:`analysis.explore.compiled`);
        ``"python"`` runs the generated per-net Python code and handles any
        net; ``"auto"`` (default) takes the compiled backend when it applies
        (``ss.backend`` says which ran, ``ss.backend_note`` why not the
        compiled one).  Both give the same nodes, numbered alike, and the
        same arcs.

    Returns
    -------
    StateSpace
    """
    check_limits(max_nodes, max_arcs, max_seconds, branching)
    if backend not in BACKENDS:
        raise cpn.errors.CPNError(f"backend must be one of {', '.join(map(repr, BACKENDS))}, got {backend!r}")
    if reduce is not None:
        from ..reduce import reduced_state_space

        return reduced_state_space(net, reduce, max_nodes=max_nodes, max_arcs=max_arcs, max_seconds=max_seconds,
                                   stop=stop, branching=branching, condense=condense, progress=progress,
                                   backend=backend)
    note = None
    if backend != "python":
        from . import compiled

        note = compiled.why_not(net, stop=stop, branching=branching, condense=condense)
        unfolding = None
        if note is None:
            from cpn.unfold import NotUnfoldable, unfold

            try:
                unfolding = unfold(net)
            except NotUnfoldable as e:
                note = str(e)
        if note is None:
            from .compiled.explore import CountOverflow

            try:
                return compiled.compiled_state_space(net, unfolding, max_nodes=max_nodes, max_arcs=max_arcs,
                                                     max_seconds=max_seconds, progress=progress)
            except CountOverflow as e:
                if backend == "compiled":
                    raise
                note = str(e)
        if backend == "compiled":
            raise cpn.errors.CPNError(f"backend='compiled' cannot explore net {getattr(net, 'name', net)!r}: {note}")
    t0 = _time.perf_counter()
    bfs = BreadthFirst(net, condense=condense, branching=branching)
    stop_reason = bfs.run(max_nodes=max_nodes, max_arcs=max_arcs, max_seconds=max_seconds, stop=stop,
                          progress=progress)
    status = "Full" if stop_reason is None else "Partial"
    out_start = bfs.out_start if len(bfs.store) else array("i", [0])
    parent_arc = bfs.parent_arc if len(bfs.store) else array("i", [0])
    ss = StateSpace(net, bfs.store, bfs.arcs, out_start, parent_arc, status, stop_reason,
                    _time.perf_counter() - t0, bfs.condense, frozenset(bfs.cut_nodes))
    ss.backend_note = note
    return ss
