"""Strongly connected components of a state space, and the SCC graph.

:func:`scc_graph` runs an iterative Tarjan (no recursion limit) over the
compact arc arrays of a :class:`~analysis.explore.statespace.StateSpace`.
Components are numbered from 1 in topological order of the SCC graph, so
component 1 contains node 1.  As in CPN Tools, the SCC graph has one arc per
state-space arc whose ends lie in different components (so
``num_arcs`` may exceed the number of distinct component pairs,
``num_distinct_arcs``); this is the count CPN Tools reports, e.g. 673 SCC
arcs for the simple protocol's 182 components.

A component is *terminal* when no arc leaves it, and *trivial* when it is a
single node with no arc from itself to itself (it lies on no cycle).

>>> import cpn
>>> from analysis.explore import state_space
>>> top = cpn.Module("Loop")
>>> a = top.place("A", cpn.UNIT, init=[()]); b = top.place("B", cpn.UNIT)
>>> c = top.place("C", cpn.UNIT)
>>> t1 = top.transition("T1"); t2 = top.transition("T2"); t3 = top.transition("T3")
>>> _ = top.arc(a, t1, None); _ = top.arc(t1, b, None)
>>> _ = top.arc(b, t2, None); _ = top.arc(t2, a, None)
>>> _ = top.arc(b, t3, None); _ = top.arc(t3, c, None)
>>> scc = scc_graph(state_space(cpn.Net(top)))
>>> scc.num_nodes, scc.num_arcs, scc.component(1), scc.members(1)
(2, 1, 1, [1, 2])
>>> scc.terminal, scc.trivial, scc.successors(1)
((2,), (2,), [2])
"""

from __future__ import annotations

import time as _time
from collections.abc import Sequence
from typing import Any

__all__ = ["scc_graph", "SCCGraph", "strongly_connected", "has_cycle"]


def strongly_connected(num_nodes: int, starts: Sequence[int], targets: Sequence[int]) -> tuple[Any, int]:
    """Iterative Tarjan over a CSR graph on nodes ``1 .. num_nodes``.

    Runs in machine code (:func:`analysis.explore.compiled.graph.tarjan`, the same
    steps) when numba is available, giving a numpy array; else in Python,
    giving a list.

    *starts* has length ``num_nodes + 2``; node *v*'s successors are
    ``targets[starts[v]:starts[v+1]]`` (a target 0 is ignored, a removed arc).
    Returns ``(comp, count)``: ``comp[v]`` for ``v >= 1`` is the component,
    numbered ``1 .. count`` in the order Tarjan completes them (a component
    is completed after every component it reaches: reverse topological order).
    """
    fast = _tarjan()
    if fast is not None:
        import numpy as np

        return fast(num_nodes, np.asarray(starts, dtype=np.int64), np.asarray(targets, dtype=np.int64))
    return _strongly_connected_py(num_nodes, starts, targets)


def _tarjan() -> Any:
    try:
        from .compiled.graph import tarjan
    except Exception:  # noqa: BLE001 -- numba missing or broken: the Python version
        return None
    return tarjan


def _strongly_connected_py(num_nodes: int, starts: Sequence[int], targets: Sequence[int]) -> tuple[list[int], int]:
    """:func:`strongly_connected` in Python."""
    index = [0] * (num_nodes + 1)
    low = [0] * (num_nodes + 1)
    comp = [0] * (num_nodes + 1)
    stack: list[int] = []
    counter = 0
    ncomp = 0
    for root in range(1, num_nodes + 1):
        if index[root]:
            continue
        counter += 1
        index[root] = low[root] = counter
        stack.append(root)
        work = [(root, starts[root])]
        while work:
            v, i = work[-1]
            end = starts[v + 1]
            lv = low[v]
            descended = False
            while i < end:
                w = targets[i]
                i += 1
                if not w:
                    continue
                if not index[w]:
                    low[v] = lv
                    work[-1] = (v, i)
                    counter += 1
                    index[w] = low[w] = counter
                    stack.append(w)
                    work.append((w, starts[w]))
                    descended = True
                    break
                if not comp[w]:  # w is on the stack
                    iw = index[w]
                    if iw < lv:
                        lv = iw
            if descended:
                continue
            low[v] = lv
            work.pop()
            if lv == index[v]:
                ncomp += 1
                while True:
                    w = stack.pop()
                    comp[w] = ncomp
                    if w == v:
                        break
            if work:
                u = work[-1][0]
                if lv < low[u]:
                    low[u] = lv
    return comp, ncomp


def csr(num_nodes: int, src: Any, dst: Any) -> tuple[Any, Any]:
    """``(starts, targets)`` (numpy arrays) for arcs given as two integer arrays (numpy or lists)."""
    import numpy as np

    src = np.asarray(src, dtype=np.int64)
    dst = np.asarray(dst, dtype=np.int64)
    if len(src) and not np.all(src[1:] >= src[:-1]):  # arcs of a state space come sorted by source
        order = np.argsort(src, kind="stable")
        src, dst = src[order], dst[order]
    starts = np.zeros(num_nodes + 2, dtype=np.int64)
    if len(src):
        np.cumsum(np.bincount(src, minlength=num_nodes + 1)[:num_nodes + 1], out=starts[1:])
    return starts, dst


def subgraph_components(num_nodes: int, src: Any, dst: Any) -> Any:
    """The strongly connected component of every node (a numpy array indexed by
    node, ``1 .. num_nodes``) of the graph with just these arcs (two integer
    arrays): an arc ``src[i] -> dst[i]`` lies on a cycle iff its two ends share
    a component.  Fairness asks this of the graph without one transition's arcs."""
    import numpy as np

    comp, _ = strongly_connected(num_nodes, *csr(num_nodes, src, dst))
    return np.asarray(comp, dtype=np.int64)


def has_cycle(num_nodes: int, src: Any, dst: Any) -> bool:
    """Whether the graph with these arcs (nodes ``1 .. num_nodes``) has a cycle
    (a self-loop counts)."""
    import numpy as np

    src = np.asarray(src, dtype=np.int64)
    dst = np.asarray(dst, dtype=np.int64)
    if not len(src):
        return False
    if np.any(src == dst):
        return True
    ca = subgraph_components(num_nodes, src, dst)
    return bool(np.any(ca[src] == ca[dst]))


class SCCGraph:
    """The SCC graph of a state space (see the module docstring)."""

    def __init__(self, ss: Any, comp: list[int], count: int, seconds: float) -> None:
        import numpy as np

        self.state_space = ss
        self.seconds = seconds
        self.num_nodes = count
        self._comp = np.asarray(comp, dtype=np.int64)
        self._comp.flags.writeable = False
        # members of component c: _order[_mstart[c]:_mstart[c+1]] (ascending node numbers)
        self._order = np.argsort(self._comp[1:], kind="stable") + 1
        self._mstart = np.searchsorted(self._comp[1:][self._order - 1], np.arange(count + 2))
        sizes = np.diff(self._mstart)
        src = ss.arc_sources()
        dst = ss.arc_targets()
        ca = self._comp
        cs, cd = ca[src], ca[dst]
        inner = cs == cd
        self._inner_arcs = inner  # per arc position: both ends in one component
        cross = ~inner
        pairs = np.unique(cs[cross] * (count + 1) + cd[cross]) if cross.any() else np.zeros(0, dtype=np.int64)
        self.num_distinct_arcs = int(len(pairs))  # distinct (component, component) pairs
        self.num_arcs = int(cross.sum())  # state-space arcs between components (CPN Tools)
        # successors of component c: _succ[_sstart[c]:_sstart[c+1]] (pairs are sorted)
        self._succ = pairs % (count + 1)
        self._sstart = np.searchsorted(pairs // (count + 1), np.arange(count + 2))
        has_loop = np.zeros(count + 1, dtype=bool)
        if inner.any():
            has_loop[cs[inner]] = True
        self._cyclic = has_loop  # component contains at least one arc: lies on a cycle
        out_degree = np.diff(self._sstart)
        self.terminal: tuple[int, ...] = tuple((np.flatnonzero(out_degree[1:count + 1] == 0) + 1).tolist())
        self.trivial: tuple[int, ...] = tuple(
            (np.flatnonzero((sizes[1:count + 1] == 1) & ~has_loop[1:count + 1]) + 1).tolist())

    def component(self, n: int) -> int:
        """The component of node *n*."""
        self.state_space.check_node(n)
        return int(self._comp[n])

    def members(self, c: int) -> list[int]:
        """The nodes of component *c*, ascending."""
        self._check(c)
        return self._order[self._mstart[c]:self._mstart[c + 1]].tolist()

    def successors(self, c: int) -> list[int]:
        """The components that arcs out of *c* lead to."""
        self._check(c)
        return self._succ[self._sstart[c]:self._sstart[c + 1]].tolist()

    def is_terminal(self, c: int) -> bool:
        self._check(c)
        return bool(self._sstart[c] == self._sstart[c + 1])

    def is_trivial(self, c: int) -> bool:
        self._check(c)
        return bool(self._mstart[c + 1] - self._mstart[c] == 1 and not self._cyclic[c])

    def components(self) -> range:
        return range(1, self.num_nodes + 1)

    def inner_arcs(self) -> Any:
        """Boolean numpy array per arc position: both ends in the same component."""
        return self._inner_arcs

    def _check(self, c: int) -> None:
        if not (isinstance(c, int) and 1 <= c <= self.num_nodes):
            import cpn

            raise cpn.UnknownElementError(f"no component {c!r}; components are 1..{self.num_nodes}")

    def __repr__(self) -> str:
        return f"<SCC graph: {self.num_nodes} components, {self.num_arcs} arcs, {len(self.terminal)} terminal>"


def scc_graph(ss: Any) -> SCCGraph:
    """The SCC graph of state space *ss* (built once: :meth:`StateSpace.derived`)."""
    if hasattr(ss, "derived"):
        return ss.derived("scc graph", _build_scc_graph)  # type: ignore[no-any-return]
    return _build_scc_graph(ss)


def _build_scc_graph(ss: Any) -> SCCGraph:
    import numpy as np

    t0 = _time.perf_counter()
    comp, count = strongly_connected(ss.num_nodes, ss.arc_starts(), ss.arc_targets())
    # Tarjan completes sinks first: renumber in topological order (node 1's component first)
    comp = np.asarray(comp, dtype=np.int64)
    comp = np.where(comp > 0, count + 1 - comp, 0)
    g = SCCGraph(ss, comp, count, 0.0)
    g.seconds = _time.perf_counter() - t0
    return g
