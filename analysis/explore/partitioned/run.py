"""Partitioned (parallel and distributed) state-space exploration.

The state space is split into *partitions* by a stable digest of each state's
canonical encoding: partition *i* owns the states whose digest is *i* modulo
the number of partitions.  Each partition is a :class:`PartitionWorker` that
rebuilds the net from a :class:`ModelSpec` (an importable name and literal
parameters -- never a pickled net or lambdas), so the same exploration runs
in this process (``backend="inline"``), in spawned processes
(``backend="processes"``) or on Ray actors (``backend="ray"``, see
:mod:`analysis.explore.partitioned.ray_backend`).

The exploration is level-synchronous breadth-first search.  When the net
unfolds (the rule of ``state_space(backend="auto")``; ``explorer=`` forces
either way), each partition runs the compiled backend's kernel
(:class:`.compiled_worker.CompiledPartitionWorker`): successors it does not own
go to an outbox as packed rows, sent in one ``uint64`` array per owner and
level, the owner being a fixed hash of the counts
(:mod:`analysis.explore.compiled.partition`).  Otherwise, in each round
every partition expands its frontier with the one explorer
(:class:`analysis.explore.bfs.BreadthFirst`, over ``net.successor_keys`` and its
own :class:`analysis.explore.store.StateStore`) and routes the
successor states to their owners in one batch per owner; the owners
deduplicate and keep the new states as the next frontier.  Nodes and arcs are
counted as by :func:`analysis.state_space` (arcs are binding elements), so
the figures are the same whatever the number of partitions.

>>> r = partitioned_state_space("models.classic.philosophers:coloured", {"n": 5},
...                             partitions=3, backend="inline")
>>> r.status, r.nodes, r.arcs, len(r.dead_states), sum(r.partition_nodes)
('Full', 82, 265, 1, 82)
>>> ss = partitioned_state_space(ModelSpec("models.classic.philosophers:coloured", {"n": 5}),
...                              partitions=2, backend="inline", keep="graph").state_space()
>>> ss.num_nodes, ss.num_arcs, len(ss.dead_markings())
(82, 265, 1)
>>> partitioned_state_space("models.classic.philosophers:coloured", {"n": 5},
...                         backend="inline", max_nodes=20).status
'Partial'
"""

from __future__ import annotations

import time as _time
from array import array
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

import cpn
from cpn import BindingElement, State
from cpn.errors import CPNError

from ..bfs import check_limits
from ..statespace import StateSpace
from ..store import ArcStore, StateStore
from .backends import Backend, InlineBackend, ProcessBackend
from .spec import ModelSpec, as_spec
from .worker import EXPLORERS

__all__ = ["partitioned_state_space", "distributed_state_space", "PartitionedResult", "BACKENDS", "KEEP_OPTIONS"]

#: the values of ``keep=``: what the coordinator gathers (only the counts, the states too, or the whole graph)
KEEP_OPTIONS = ("counts", "states", "graph")


# Partitioning: by the one canonical encoding (cpn.encoding)
# ---------------------------------------------------------------------------







# ---------------------------------------------------------------------------
# One partition
# ---------------------------------------------------------------------------



# ---------------------------------------------------------------------------
# Backends
# ---------------------------------------------------------------------------













def _ray_backend() -> type:
    from .ray_backend import RayBackend  # Ray is imported only when a Ray backend starts

    return RayBackend


#: the partition backends by name: the one registry (``backend=`` of
#: :func:`partitioned_state_space` takes a name or a :class:`Backend` instance)
BACKENDS: dict[str, Callable[[], type]] = {
    "inline": lambda: InlineBackend,
    "processes": lambda: ProcessBackend,
    "ray": _ray_backend,
}


def _make_backend(backend: str | Backend) -> Backend:
    if isinstance(backend, Backend):
        return backend
    if backend in BACKENDS:
        return BACKENDS[backend]()()
    names = ", ".join(map(repr, BACKENDS))
    raise CPNError(f"backend must be {names} or a Backend instance, got {backend!r}")


# ---------------------------------------------------------------------------
# The coordinator
# ---------------------------------------------------------------------------

class PartitionedResult:
    """The outcome of :func:`partitioned_state_space`.

    Attributes
    ----------
    spec : ModelSpec
    backend : str
    status : str
        ``"Full"`` or ``"Partial"``.
    stop_reason : str or None
        ``None``, ``"max_nodes"``, ``"max_arcs"`` or ``"max_seconds"``.
    nodes, arcs : int
        Stored states; arcs (binding elements) out of expanded states.
    expanded : int
        States whose successors were all explored (every state of a Full result).
    dead : int
        Number of dead markings among the expanded states.
    levels : int
        Breadth-first levels expanded.
    seconds : float
        Wall time of the exploration proper (workers already running).
    startup_seconds : float
        Wall time to start the workers and rebuild the net on each.
    partition_nodes, partition_arcs : tuple of int
        Per-partition stored states and arcs out of them.
    peak_rss_kb : tuple of int
        Peak resident memory of each worker process (KiB).
    cpu_seconds : tuple of float
        CPU time of each worker process so far (start-up included).
    explorer : str
        What explored in the partitions: ``"compiled"`` (the kernel, packed
        rows exchanged) or ``"python"``.
    explorer_note : str or None
        Why not the compiled kernel, when ``explorer="auto"`` fell back to Python.
    exchange_bytes, exchange_rows : int
        Bytes and rows (states) sent between partitions (the compiled
        kernel's packed rows; 0 on the Python path, which does not count them).
    states : list of State or None
        All stored states (``keep="states"`` or ``"graph"``), level by level.
    dead_states : list of State or None
        The dead markings.
    """

    def __init__(self, **kw: Any) -> None:
        self.spec: ModelSpec = kw["spec"]
        self.net: cpn.Net = kw["net"]
        self.backend: str = kw["backend"]
        self.partitions: int = kw["partitions"]
        self.status: str = kw["status"]
        self.stop_reason: str | None = kw["stop_reason"]
        self.seconds: float = kw["seconds"]
        self.startup_seconds: float = kw["startup_seconds"]
        self.levels: int = kw["levels"]
        summaries = kw["summaries"]
        self.partition_nodes = tuple(s["nodes"] for s in summaries)
        self.partition_arcs = tuple(s["arcs"] for s in summaries)
        self.peak_rss_kb = tuple(s["peak_rss_kb"] for s in summaries)
        self.cpu_seconds = tuple(s["cpu_seconds"] for s in summaries)
        self.nodes = sum(self.partition_nodes)
        self.arcs = sum(self.partition_arcs)
        self.expanded = sum(s["expanded"] for s in summaries)
        self.dead = sum(s["dead"] for s in summaries)
        self.condensed: bool = kw["condensed"]
        self.explorer: str = kw.get("explorer", "python")
        self.explorer_note: str | None = kw.get("explorer_note")
        self.exchange_bytes = sum(s.get("sent_bytes", 0) for s in summaries)
        self.exchange_rows = sum(s.get("sent_rows", 0) for s in summaries)
        self._gathered: list[dict[str, Any]] | None = kw["gathered"]
        self.states: list[State] | None = None
        self.dead_states: list[State] | None = None
        self._ss: Any = None
        if self._gathered is not None:
            self._order()

    def _order(self) -> None:
        """Global node order: level by level, partition by partition within a level."""
        g = self._gathered
        assert g is not None
        levels = max(len(p["level_start"]) for p in g) - 1
        order: list[tuple[int, int]] = []  # (partition, local id) per global node - 1
        for L in range(levels):
            for pi, p in enumerate(g):
                ls = p["level_start"]
                if L + 1 < len(ls):
                    order.extend((pi, k) for k in range(ls[L], ls[L + 1]))
        self._node_order = order
        self.states = [g[pi]["states"][k] for pi, k in order]
        self.dead_states = [p["states"][k] for pi, p in enumerate(g) for k in p["dead"]]

    def state_space(self) -> Any:
        """The gathered graph as an :class:`analysis.StateSpace` (needs ``keep="graph"``).

        Nodes are numbered level by level (node 1 is the initial state), so
        node numbers differ from :func:`analysis.state_space`'s, but the
        graph is the same (isomorphic) and every analysis function accepts it.
        """
        if self._ss is not None:
            return self._ss
        g = self._gathered
        if g is None or any("graph" not in p for p in g):
            raise CPNError("state_space() needs the arcs: explore with keep='graph'")
        net = self.net
        store = StateStore.for_net(net)
        number: list[dict[int, int]] = [{} for _ in g]
        for pi, k in self._node_order:
            number[pi][k] = store.find_or_add(g[pi]["states"][k])[0]
        # arcs sorted by global source node (each partition's graph is in local-id order)
        by_src: dict[int, list[tuple[int, int, tuple, State]]] = {}
        for pi, p in enumerate(g):
            num = number[pi]
            for k, ti, values, dst in p["graph"]:
                by_src.setdefault(num[k], []).append((ti, values, dst))
        arcs = ArcStore()
        find = store.find
        transitions = net.transitions
        expanded = self.expanded
        out_start = array("i", [0, 0])
        parent_arc = array("i", [0] * (len(store) + 1))
        for n in range(1, expanded + 1):
            for ti, values, dst in by_src.get(n, ()):
                d = find(dst)
                if d is None:  # pragma: no cover - committed arcs point to committed states
                    raise CPNError(f"an arc of node {n} leads to a state no partition stored")
                a = arcs.add(n, d, BindingElement(transitions[ti], tuple(values)))
                if d != 1 and parent_arc[d] == 0:
                    parent_arc[d] = a
            out_start.append(len(arcs))
        self._ss = StateSpace(net, store, arcs, out_start, parent_arc, self.status, self.stop_reason,
                              self.seconds, self.condensed)
        return self._ss

    def __repr__(self) -> str:
        why = f" ({self.stop_reason})" if self.stop_reason else ""
        return (f"<partitioned state space of {self.spec}: {self.nodes} nodes, {self.arcs} arcs, "
                f"{self.status}{why}, {self.partitions} partitions on {self.backend}, {self.explorer} explorer>")


def _unpack_rows(gathered: list[dict[str, Any]], net: cpn.Net, unfolding: Any,
                 fix: list) -> list[dict[str, Any]]:
    """Decode what :meth:`CompiledPartitionWorker.gather` sent: packed rows
    (with their layout's widths) to states through this process's unfolding."""
    from ..compiled import packing
    from ..compiled.layout import Layout

    out = []
    for p in gathered:
        lay = Layout(p["widths"])
        rows = p["rows"]
        S = len(lay.widths)
        counts = np.zeros((len(rows), S), dtype=np.int64)
        packing.unpack_rows(rows, 0, len(rows), lay.word, lay.shift, lay.mask, lay.code, 0, S, counts)
        if "extra" in p:
            counts = np.concatenate([counts, p["extra"]])
        markings = unfolding.markings
        states = [State(markings(c), 0) for c in counts]
        q = {k: v for k, v in p.items() if k not in ("rows", "extra", "widths")}
        q["states"] = states[:p["count"]]
        if "graph" in p:
            q["graph"] = [(k, ti, tuple(v if f is None else f(v) for f, v in zip(fix[ti], values)), states[i])
                          for k, ti, values, i in p["graph"]]
        out.append(q)
    return out


def _unpack_gathered(gathered: list[dict[str, Any]], net: cpn.Net, unfolding: Any = None) -> list[dict[str, Any]]:
    """Decode what :meth:`PartitionWorker.gather` sent: states typed by the
    net's colour sets (index values, records ...), arcs with typed binding
    values and target states."""
    from cpn.encoding import retyper

    fix = [[retyper(cs) if cs is not None else None for cs in t.colour_sets] for t in net.transitions]
    if gathered and "rows" in gathered[0]:
        return _unpack_rows(gathered, net, unfolding, fix)
    store = StateStore.for_net(net)
    out = []
    for p in gathered:
        keys = store.decode_batch(p["batch"])
        q = dict(p)
        del q["batch"]
        q["states"] = [store.state(k) for k in keys[:p["count"]]]
        if "graph" in p:
            q["graph"] = [(k, ti, tuple(v if f is None else f(v) for f, v in zip(fix[ti], values)),
                           store.state(keys[i])) for k, ti, values, i in p["graph"]]
        out.append(q)
    return out


def partitioned_state_space(
    model: ModelSpec | str,
    params: Mapping[str, Any] | None = None,
    *,
    partitions: int = 2,
    backend: str | Backend = "processes",
    max_nodes: int | None = None,
    max_arcs: int | None = None,
    max_seconds: float | None = None,
    keep: str = "states",
    condense: bool = False,
    on_level: Callable[[dict[str, Any]], None] | None = None,
    explorer: str = "auto",
) -> PartitionedResult:
    """Explore a model's state space in hash partitions (level-synchronous BFS).

    Parameters
    ----------
    model : ModelSpec or str
        The model, by importable name; a ``str`` is a :class:`ModelSpec`
        target and *params* its parameters.
    partitions : int
        Number of partitions (one worker each).
    backend : ``"inline"``, ``"processes"``, ``"ray"`` or a :class:`Backend`
        ``"ray"`` uses a running Ray (or starts a local one); see
        :func:`analysis.explore.partitioned.ray_backend.distributed_state_space` for cluster options.
    max_nodes, max_arcs : int, optional
        Stop before storing more nodes / arcs: the breadth-first level that
        would exceed the limit is undone, so the result is *Partial* with every
        earlier level fully expanded.
    max_seconds : float, optional
        Stop once this much time has passed (the running level is undone).
    keep : ``"counts"``, ``"states"`` or ``"graph"``
        What to bring back: only the figures; also the reachable states and
        dead markings (:attr:`PartitionedResult.states`); also every arc, for
        :meth:`PartitionedResult.state_space`.
    condense : bool
        Timed nets: time condensation, as in :func:`analysis.state_space`.
    on_level : callable, optional
        Called after each level with a dict of running figures.
    explorer : ``"auto"``, ``"compiled"`` or ``"python"``
        What explores in each partition.  ``"compiled"``: the compiled
        backend's kernel on the net's unfolding (the rule of
        ``analysis.state_space(backend="auto")``: untimed nets with finite
        colour sets), exchanging packed rows between partitions; ``"python"``:
        the one breadth-first explorer; ``"auto"`` (default) the first when
        the net unfolds.  :attr:`PartitionedResult.explorer` says which ran,
        :attr:`~PartitionedResult.explorer_note` why not the kernel.

    Returns
    -------
    PartitionedResult
    """
    # Long by design: half of it is the docstring; the rest is the coordinator's level loop with its stop options.
    spec = as_spec(model, params)
    if not isinstance(partitions, int) or isinstance(partitions, bool) or partitions < 1:
        raise CPNError(f"partitions must be a positive int, got {partitions!r}")
    check_limits(max_nodes, max_arcs, max_seconds)
    if keep not in KEEP_OPTIONS:
        raise CPNError(f"keep must be one of {KEEP_OPTIONS}, got {keep!r}")
    net = spec.build()  # fail here, with a clear message, before any worker starts
    condensed = bool(condense and net.is_timed)
    chosen, note, unfolding = _choose_explorer(net, explorer, condense)

    be = _make_backend(backend)
    owned = be is not backend  # a backend we made is closed at the end; the caller's is kept
    t_start = _time.perf_counter()
    ok = False
    try:
        if chosen == "compiled":
            be.start(spec, partitions, keep, condensed, "compiled")
        else:  # the Python path as before (a caller's Backend may not know the explorer argument)
            be.start(spec, partitions, keep, condensed)
        t0 = _time.perf_counter()
        startup = t0 - t_start
        deadline = None if max_seconds is None else t0 + max_seconds
        stop_reason: str | None = None
        levels = 0
        if max_nodes == 0:
            stop_reason = "max_nodes"
        else:
            nodes = sum(be.call("seed"))
            arcs = 0
            while True:
                left = None if deadline is None else max(0.0, deadline - _time.perf_counter())
                if left is not None and left <= 0:
                    stop_reason = "max_seconds"
                    break
                res = be.call("expand", [(left,)] * partitions)
                level_arcs = sum(r[0] for r in res)
                if not all(r[2] for r in res):
                    be.call("abort")
                    stop_reason = "max_seconds"
                    break
                if max_arcs is not None and arcs + level_arcs > max_arcs:
                    be.call("abort")
                    stop_reason = "max_arcs"
                    break
                new = sum(be.exchange())
                if max_nodes is not None and nodes + new > max_nodes:
                    be.call("abort")
                    stop_reason = "max_nodes"
                    break
                be.call("commit")
                levels += 1
                nodes += new
                arcs += level_arcs
                if on_level is not None:
                    on_level({"level": levels, "nodes": nodes, "arcs": arcs, "new": new,
                              "seconds": _time.perf_counter() - t0})
                if new == 0:
                    break
        seconds = _time.perf_counter() - t0
        summaries = be.call("summary")
        gathered = be.call("gather") if keep != "counts" else None
        if gathered is not None:
            gathered = _unpack_gathered(gathered, net, unfolding)
        ok = True
    finally:
        if owned or not ok:  # after a failure the workers' state is unknown: start afresh next time
            be.close()
        elif hasattr(be, "finish"):  # the caller's backend, kept: its workers idle until the next run
            be.finish()
    return PartitionedResult(
        spec=spec, net=net, backend=be.name, partitions=partitions,
        status="Full" if stop_reason is None else "Partial", stop_reason=stop_reason,
        seconds=seconds, startup_seconds=startup, levels=levels, summaries=summaries,
        gathered=gathered, condensed=condensed, explorer=chosen, explorer_note=note,
    )


def _choose_explorer(net: cpn.Net, explorer: str, condense: bool) -> tuple[str, str | None, Any]:
    """``(explorer, why not compiled, unfolding)`` by the rule of ``state_space(backend="auto")``."""
    if explorer not in EXPLORERS:
        raise CPNError(f"explorer must be one of {', '.join(map(repr, EXPLORERS))}, got {explorer!r}")
    if explorer == "python":
        return "python", None, None
    from .. import compiled

    note = compiled.why_not(net, condense=condense)
    unfolding = None
    if note is None:
        from cpn.unfold import NotUnfoldable, unfold

        try:
            unfolding = unfold(net)
        except NotUnfoldable as e:
            note = str(e)
    if note is None:
        return "compiled", None, unfolding
    if explorer == "compiled":
        raise CPNError(f"explorer='compiled' cannot explore net {getattr(net, 'name', net)!r}: {note}")
    return "python", note, None


def distributed_state_space(
    model: ModelSpec | str,
    params: Mapping[str, Any] | None = None,
    *,
    partitions: int | None = None,
    address: str | None = None,
    backend: Any = None,
    init_kwargs: Mapping[str, Any] | None = None,
    actor_options: Mapping[str, Any] | None = None,
    **options: Any,
) -> PartitionedResult:
    """Explore on Ray: :func:`~analysis.explore.partitioned.partitioned_state_space` with a :class:`RayBackend`.

    *partitions* defaults to the number of CPUs of the Ray cluster.  Pass
    *backend* (a :class:`RayBackend`) to reuse actors between calls; it is
    then left open for you to :meth:`~RayBackend.close`.  Other keyword
    arguments (``max_nodes``, ``max_seconds``, ``keep`` ...) go to
    :func:`~analysis.explore.partitioned.partitioned_state_space`.
    """
    spec = as_spec(model, params)
    own = backend is None
    be = backend if backend is not None else _ray_backend()(address, init_kwargs=init_kwargs,
                                                        actor_options=actor_options)
    try:
        if partitions is None:
            partitions = be.cluster_cpus()
        return partitioned_state_space(spec, partitions=partitions, backend=be, **options)
    finally:
        if own:
            be.close()
