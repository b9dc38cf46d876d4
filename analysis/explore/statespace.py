"""The :class:`StateSpace`: the one door to an explored graph's nodes, arcs and indexes.

Nodes are markings (with model time for timed nets), numbered from 1 in the
order found; arcs are binding elements, numbered from 1, so two binding
elements leading to the same marking are two arcs (CPN Tools' count).  The
markings are kept in a :class:`analysis.explore.store.StateStore` (the only
code that knows its layout) and the arcs in compact arrays; the in/out
indexes that the SCC graph, CTL and the report sections need are built once,
on first use, and cached here (:meth:`StateSpace.out_index`,
:meth:`StateSpace.in_index`).  :func:`analysis.explore.dispatch.state_space`
builds one.
"""

from __future__ import annotations

from array import array
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import cpn
from cpn import BindingElement, MultiSet, State

from .store import ArcStore, StateStore

__all__ = ["StateSpace"]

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
        self._derived: dict[str, Any] = {}
        self._starts: list[int] | None = None
        self._np: dict[str, Any] = {}

    # -- nodes ----------------------------------------------------------------
    def nodes(self) -> range:
        return range(1, self.num_nodes + 1)

    def arcs(self) -> range:
        return range(1, self.num_arcs + 1)

    def check_node(self, n: int) -> None:
        """Raise :class:`cpn.UnknownElementError` unless *n* is a node number of this space."""
        if not (isinstance(n, int) and 1 <= n <= self.num_nodes):
            raise cpn.UnknownElementError(
                f"no node {n!r} in this state space; nodes are 1..{self.num_nodes}"
            )

    def check_arc(self, a: int) -> None:
        """Raise :class:`cpn.UnknownElementError` unless *a* is an arc number of this space."""
        if not (isinstance(a, int) and 1 <= a <= self.num_arcs):
            raise cpn.UnknownElementError(f"no arc {a!r} in this state space; arcs are 1..{self.num_arcs}")

    def key(self, n: int) -> Any:
        """A hashable key of node *n*'s marking, from the store: two nodes have equal
        keys iff they have equal markings (within one state space)."""
        self.check_node(n)
        return self._store.key_of(n)

    def state(self, n: int) -> State:
        """The state (marking and model time) of node *n*."""
        self.check_node(n)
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

    def count_bounds(self) -> tuple | None:
        """The store's one-pass bounds (:meth:`analysis.explore.compiled.store.CompiledStore.count_bounds`:
        per place index its integer bounds and multiset bounds as ``{colour: count}``,
        and the most tokens in one marking), or ``None`` when the store has no such
        pass; :func:`analysis.report.sections.boundedness` then reads the place columns."""
        bounds = getattr(self._store, "count_bounds", None)
        return None if bounds is None else self.derived("count bounds", lambda ss: bounds())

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
        self.check_node(n)
        return n <= self.num_expanded and n not in self.cut_nodes

    # -- arcs -----------------------------------------------------------------
    def arc(self, a: int) -> tuple[int, int, BindingElement]:
        """``(source node, target node, binding element)`` of arc *a*."""
        self.check_arc(a)
        arcs = self._arcs
        return int(arcs.src[a - 1]), int(arcs.dst[a - 1]), arcs.elements[arcs.bid[a - 1]]

    def binding_element(self, a: int) -> BindingElement:
        self.check_arc(a)
        return self._arcs.elements[self._arcs.bid[a - 1]]

    def out_arcs(self, n: int) -> list[int]:
        """The arcs out of node *n* (empty for a node that was not expanded)."""
        self.check_node(n)
        if n > self.num_expanded:
            return []
        s = self._out_start
        return list(range(int(s[n]) + 1, int(s[n + 1]) + 1))

    def in_arcs(self, n: int) -> list[int]:
        """The arcs into node *n*."""
        self.check_node(n)
        starts, order = self.in_index()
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
        self.check_node(n)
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

    def in_index(self) -> tuple[list[int], list[int]]:
        """The arcs by target node, built once: ``(starts, order)``, where node
        *n*'s in arcs are the 0-based arc positions ``order[starts[n]:starts[n+1]]``
        (arc number = position + 1), in arc order.  The out index needs no
        building: :meth:`arc_starts` (arcs are stored by source node)."""
        if self._in is None:
            import numpy as np

            dst = self.arc_targets()
            order = np.argsort(dst, kind="stable")
            starts = np.searchsorted(dst[order], np.arange(self.num_nodes + 2))
            self._in = (starts.tolist(), order.tolist())
        return self._in

    def derived(self, key: str, build: Callable[[StateSpace], Any]) -> Any:
        """Data derived from this state space (its SCC graph, CTL's arrays ...),
        built by ``build(self)`` on first use and kept: the one cache of a state
        space, so that each index is built once whoever asks for it."""
        try:
            return self._derived[key]
        except KeyError:
            value = self._derived[key] = build(self)
            return value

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
        self.check_node(n)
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
        self.check_node(n)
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
