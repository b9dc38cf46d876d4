"""Partitioned (parallel and distributed) state-space exploration.

The state space is split into *partitions* by a stable digest of each state's
canonical encoding: partition *i* owns the states whose digest is *i* modulo
the number of partitions.  Each partition is a :class:`PartitionWorker` that
rebuilds the net from a :class:`ModelSpec` (an importable name and literal
parameters -- never a pickled net or lambdas), so the same exploration runs
in this process (``backend="inline"``), in spawned processes
(``backend="processes"``) or on Ray actors (``backend="ray"``, see
:mod:`analysis.explore.partitioned.ray_backend`).

The exploration is level-synchronous breadth-first search: in each round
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

Partitions of a state do not depend on the process (``PYTHONHASHSEED``) or
on whether the state has been pickled (colour-set values travel as the plain
ints and tuples they equal):

>>> import pickle
>>> net = ModelSpec("models.classic.philosophers:coloured", {"n": 3}).build()
>>> s = net.initial_state
>>> state_digest(s) == state_digest(pickle.loads(pickle.dumps(s)))
True
>>> partition_of(s, 4) in range(4)
True
"""

from __future__ import annotations

import ast
import os
import resource
import time as _time
import traceback
from array import array
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import cpn
from cpn import BindingElement, State
from cpn.encoding import encode_state
from cpn.errors import CPNError

from ...loading import ModelLoadError, load_model
from ..store import StateStore, fingerprint

__all__ = [
    "Backend",
    "InlineBackend",
    "ModelSpec",
    "ModelSpecError",
    "PartitionError",
    "PartitionHost",
    "PartitionWorker",
    "PartitionedResult",
    "ProcessBackend",
    "canonical_bytes",
    "partition_of",
    "partitioned_state_space",
    "state_digest",
]

KEEP_OPTIONS = ("counts", "states", "graph")


class ModelSpecError(ModelLoadError):
    """A :class:`ModelSpec` that cannot be sent to workers or does not build a net."""


class PartitionError(CPNError, RuntimeError):
    """A partition worker failed (its traceback is in the message)."""


# ---------------------------------------------------------------------------
# The model description
# ---------------------------------------------------------------------------

def _literal_problem(v: Any, where: str) -> str | None:
    """Why *v* is not a plain Python literal, or ``None`` if it is one."""
    if v is None or isinstance(v, (bool, int, float, complex, str, bytes)):
        if type(v) not in (type(None), bool, int, float, complex, str, bytes):
            return f"{where} = {v!r} is a {type(v).__name__}, a subclass of a literal type"
        return None
    if isinstance(v, (tuple, list, set, frozenset)):
        if type(v) not in (tuple, list, set, frozenset):
            return f"{where} = {v!r} is a {type(v).__name__}, not a plain {type(v).__mro__[1].__name__}"
        for i, x in enumerate(v):
            p = _literal_problem(x, f"{where}[{i}]")
            if p:
                return p
        return None
    if isinstance(v, dict) and type(v) is dict:
        for k, x in v.items():
            p = _literal_problem(k, f"{where} key {k!r}") or _literal_problem(x, f"{where}[{k!r}]")
            if p:
                return p
        return None
    return f"{where} = {v!r} is a {type(v).__name__}"


@dataclass(frozen=True, eq=True)
class ModelSpec:
    """An importable description of a model, from which every worker rebuilds the net.

    Parameters
    ----------
    target : str
        What :func:`analysis.loading.load_model` accepts: ``"package.module:attribute"``
        (a function returning a :class:`cpn.Net` or :class:`cpn.Module`, or a
        net/module object), a ``path.py:attribute`` or a ``.pnml`` path.  On a
        cluster the module must be importable (or the path present) on every node.
    params : mapping
        Keyword arguments for the function: plain Python literals only
        (numbers, strings, tuples, lists, dicts ...), so the description is the
        same text everywhere.

    >>> spec = ModelSpec("models.classic.philosophers:coloured", {"n": 4})
    >>> str(spec)
    'models.classic.philosophers:coloured(n=4)'
    >>> spec.build().name
    'philosophers_coloured_4'
    >>> ModelSpec("models.classic.philosophers:coloured", {"n": lambda: 4})
    Traceback (most recent call last):
    ...
    analysis.explore.partitioned.core.ModelSpecError: ModelSpec params['n'] = <lambda> is a function; params must be plain Python literals (numbers, strings, tuples, lists, dicts) so that every worker rebuilds the same model from text
    """

    target: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = self.target
        if not isinstance(t, str):
            what = type(t).__name__
            raise ModelSpecError(
                f"ModelSpec target must be a str naming the model, like "
                f"'models.classic.philosophers:coloured', got {what} {_short(t)}; a net or a "
                f"function is never pickled to workers -- name the importable function that builds it"
            )
        if not t.strip():
            raise ModelSpecError("ModelSpec target is empty; expected 'package.module:attribute'")
        if not isinstance(self.params, Mapping):
            raise ModelSpecError(
                f"ModelSpec params must be a mapping name -> literal, got {type(self.params).__name__} "
                f"{_short(self.params)}"
            )
        params = dict(self.params)
        for k, v in params.items():
            if not isinstance(k, str) or not k.isidentifier():
                raise ModelSpecError(f"ModelSpec params key {k!r} is not a parameter name")
            if callable(v):
                raise ModelSpecError(
                    f"ModelSpec params[{k!r}] = {getattr(v, '__name__', _short(v))} is a function; params "
                    f"must be plain Python literals (numbers, strings, tuples, lists, dicts) so that every "
                    f"worker rebuilds the same model from text"
                )
            problem = _literal_problem(v, f"params[{k!r}]")
            if problem:
                raise ModelSpecError(
                    f"ModelSpec {problem}; params must be plain Python literals (numbers, strings, "
                    f"tuples, lists, dicts) so that every worker rebuilds the same model from text"
                )
        object.__setattr__(self, "params", params)

    def __hash__(self) -> int:
        return hash((self.target, repr(sorted(self.params.items()))))

    def __str__(self) -> str:
        if not self.params:
            return self.target
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{self.target}({args})"

    @classmethod
    def parse(cls, text: str) -> ModelSpec:
        """``"pkg.mod:attr(n=3, limit=2)"`` (the :func:`str` form) -> a ModelSpec.

        >>> ModelSpec.parse("models.classic.limit_protocol:net(limit=2, packets=1)").params
        {'limit': 2, 'packets': 1}
        """
        text = text.strip()
        if not text.endswith(")") or "(" not in text:
            return cls(text)
        target, _, rest = text.partition("(")
        try:
            call = ast.parse(f"f({rest}", mode="eval").body
            assert isinstance(call, ast.Call) and not call.args
            params = {kw.arg: ast.literal_eval(kw.value) for kw in call.keywords}
        except (SyntaxError, ValueError, AssertionError):
            raise ModelSpecError(
                f"cannot read {text!r} as 'package.module:attribute(name=literal, ...)'"
            ) from None
        return cls(target.strip(), params)

    def build(self) -> cpn.Net:
        """Import and build the net (what each worker does)."""
        try:
            return load_model(self.target, dict(self.params))
        except ModelSpecError:
            raise
        except ModelLoadError as e:
            raise ModelSpecError(f"ModelSpec {self}: {e}") from None
        except CPNError:
            raise
        except Exception as e:  # an error raised by the model's own code
            raise ModelSpecError(f"ModelSpec {self}: building the model raised {type(e).__name__}: {e}") from e


def _short(v: Any) -> str:
    r = repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def as_spec(model: ModelSpec | str, params: Mapping[str, Any] | None = None) -> ModelSpec:
    """A :class:`ModelSpec` from a spec or a target string (with *params*)."""
    if isinstance(model, ModelSpec):
        if params:
            raise ModelSpecError(f"params given twice: in {model} and as {params!r}")
        return model
    if isinstance(model, (cpn.Net, cpn.Module)):
        raise ModelSpecError(
            f"a partitioned exploration needs a ModelSpec, not the {type(model).__name__} {model.name!r}: "
            f"workers rebuild the net from an importable name, e.g. "
            f"ModelSpec('models.classic.philosophers:coloured', {{'n': 10}})"
        )
    if isinstance(model, str):
        return ModelSpec(model, params or {})
    raise ModelSpecError(
        f"expected a ModelSpec or a 'package.module:attribute' string, got {type(model).__name__} {_short(model)}"
    )


# ---------------------------------------------------------------------------
# Partitioning: by the one canonical encoding (cpn.encoding)
# ---------------------------------------------------------------------------

def canonical_bytes(state: State) -> bytes:
    """The canonical byte encoding of a state, the same in every process
    (:func:`cpn.encoding.encode_state`: tokens by value, sorted per place,
    places in net order, then the model time).

    >>> net = ModelSpec("models.classic.philosophers:coloured", {"n": 2}).build()
    >>> canonical_bytes(net.initial_state).hex()
    '6d026902016904016d006d006d026902016904016900'
    """
    return encode_state(state)


def state_digest(state: State) -> bytes:
    """A stable 8-byte digest of a state: the first half of its
    :func:`analysis.explore.store.fingerprint`."""
    return fingerprint(state)[:8]


def partition_of(state: State, partitions: int) -> int:
    """The partition (``0 .. partitions-1``) that owns *state*
    (what :meth:`analysis.explore.store.StateStore.owner` gives its key)."""
    return int.from_bytes(state_digest(state), "little") % partitions


# ---------------------------------------------------------------------------
# One partition
# ---------------------------------------------------------------------------

class PartitionWorker:
    """The states owned by one partition, and the expansion of its frontier.

    Backends create one per partition (in a worker process or a Ray actor)
    and call its methods in rounds; the coordinator is
    :func:`partitioned_state_space`.  The exploration itself is the one
    explorer, :class:`analysis.explore.bfs.BreadthFirst`, in partition mode;
    batches between partitions are :meth:`analysis.explore.store.StateStore.encode_batch`
    bytes.  Local node ids count from 0 in the order the partition stored its
    states (level by level).
    """

    def __init__(self, spec: ModelSpec, index: int, partitions: int, keep: str = "states",
                 condense: bool = False) -> None:
        from ..bfs import BreadthFirst

        self.net = spec.build()
        self.index = index
        self.partitions = partitions
        self.keep = keep
        self.bfs = BreadthFirst(self.net, condense=condense)
        self.store = self.bfs.store
        self.condense = self.bfs.condense
        self.arcs = 0
        self.dead: list[int] = []
        self.graph: list[tuple[int, int, tuple, tuple]] = []  # (src local id, transition, values, target key)
        self._boxes: list[dict[tuple, None]] = [{} for _ in range(partitions)]
        self._owner = (lambda key, P=partitions, own=self.store.owner: own(key, P)) if partitions > 1 else None

    @property
    def states(self) -> list[State]:
        """The stored states, by local id."""
        return list(self.store.states())

    @property
    def level_start(self) -> list[int]:
        """Level L's local ids: ``level_start[L] .. level_start[L+1]-1``."""
        return self.bfs.level_start

    @property
    def expanded(self) -> int:
        """Local ids below this are expanded (committed)."""
        return self.bfs.expanded

    def owner_of_key(self, key: tuple) -> int:
        """The partition owning the state of *key* (the same as :func:`partition_of` of the state)."""
        return self.store.owner(key, self.partitions)

    # -- rounds -------------------------------------------------------------
    def seed(self) -> int:
        """Store the initial state if this partition owns it; returns 1 or 0."""
        return self.bfs.seed(self._owner, self.index)  # every partition opens level 0, so levels line up

    def expand(self, seconds: float | None = None) -> tuple[int, int, bool]:
        """Expand the frontier (committed states not yet expanded) into the
        store and the out-boxes.

        Returns ``(arcs, states expanded, finished)``; ``finished`` is false when
        *seconds* ran out first (the coordinator then aborts the round).
        Nothing is committed until :meth:`commit`.
        """
        deadline = None if seconds is None else _time.perf_counter() + seconds
        return self.bfs.expand_level(self._owner, self.index, self._boxes, self.keep == "graph", deadline)

    def take_outboxes(self, encode: bool = True) -> tuple:
        """The batches of successor states for each partition (``None`` for this one: its own are stored).

        Batches are :meth:`analysis.explore.store.StateStore.encode_batch` bytes, or
        lists of states with ``encode=False``.
        """
        store = self.store
        out = tuple(None if j == self.index else
                    (store.encode_batch(list(b)) if encode else [store.state(key) for key in b])
                    for j, b in enumerate(self._boxes))
        for b in self._boxes:
            b.clear()
        return out

    def receive(self, *batches: bytes | Sequence[State] | None) -> int:
        """Store the new states routed here (``None``: this partition's own box, already stored).

        Returns the number of new states of the round (pending until :meth:`commit`).
        """
        store = self.store
        for batch in batches:
            if batch is None:
                continue
            keys = store.decode_batch(batch) if isinstance(batch, bytes) else \
                [store.key(s, add=True) for s in batch]
            self.bfs.receive(keys)
        return self.bfs.receive(())

    def commit(self) -> int:
        """Accept the round: the expanded frontier, its arcs, and the new states."""
        r = self.bfs.commit()
        self.arcs += r["arcs"]
        self.dead.extend(k - 1 for k in r["dead"])
        self.graph.extend((k - 1, ti, values, key) for k, ti, values, key in r["graph"])
        return len(self.store)

    def abort(self) -> int:
        """Undo the round: the frontier stays unexpanded and nothing new is stored."""
        self.bfs.abort()
        for b in self._boxes:
            b.clear()
        return len(self.store)

    # -- results --------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        return {
            "nodes": len(self.store),
            "arcs": self.arcs,
            "expanded": self.expanded,
            "dead": len(self.dead),
            "peak_rss_kb": (ru := resource.getrusage(resource.RUSAGE_SELF)).ru_maxrss,
            "cpu_seconds": ru.ru_utime + ru.ru_stime,
            "pid": os.getpid(),
        }

    def gather(self) -> dict[str, Any]:
        """The stored states (and arcs with ``keep="graph"``), for the coordinator:
        one :meth:`analysis.explore.store.StateStore.encode_batch` of the partition's
        states (then of the arcs' targets), so they arrive with their colour
        sets' types whatever the transport (see :func:`_unpack_gathered`)."""
        store = self.store
        keys = list(store.keys())
        out: dict[str, Any] = {"count": len(keys), "level_start": self.level_start,
                               "expanded": self.expanded, "dead": self.dead}
        if self.keep == "graph":
            slot = {k: i for i, k in enumerate(keys)}
            graph = []
            for k, ti, values, key in self.graph:
                i = slot.get(key)
                if i is None:
                    i = slot[key] = len(keys)
                    keys.append(key)
                graph.append((k, ti, values, i))
            out["graph"] = graph
        out["batch"] = store.encode_batch(keys)
        return out

    def ping(self) -> int:
        return self.index


# ---------------------------------------------------------------------------
# Backends
# ---------------------------------------------------------------------------

class Backend:
    """Runs one :class:`PartitionWorker` per partition and calls them in rounds.

    Subclasses implement :meth:`start`, :meth:`call` and :meth:`close`;
    :meth:`exchange` relays the out-boxes through the coordinator unless a
    backend can move them between workers directly (Ray does).
    """

    name = "backend"
    partitions = 0

    def start(self, spec: ModelSpec, partitions: int, keep: str, condense: bool) -> None:
        raise NotImplementedError

    def call(self, method: str, args: Sequence[tuple] | None = None) -> list:
        """Call *method* on every partition at once (``args[i]`` for partition *i*); the results in order."""
        raise NotImplementedError

    def exchange(self) -> list[int]:
        """Route every out-box to its owner; the owners' counts of new states."""
        P = self.partitions
        boxes = self.call("take_outboxes")
        return self.call("receive", [tuple(boxes[i][j] for i in range(P)) for j in range(P)])

    def close(self) -> None:
        pass

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class InlineBackend(Backend):
    """All partitions in this process, called one after the other (tests, debugging)."""

    name = "inline"

    def start(self, spec: ModelSpec, partitions: int, keep: str, condense: bool) -> None:
        self.partitions = partitions
        self.workers = [PartitionWorker(spec, i, partitions, keep, condense) for i in range(partitions)]

    def call(self, method: str, args: Sequence[tuple] | None = None) -> list:
        return [getattr(w, method)(*(args[i] if args else ())) for i, w in enumerate(self.workers)]

    def exchange(self) -> list[int]:
        P = self.partitions
        boxes = self.call("take_outboxes", [(False,)] * P)  # same process: no need to encode
        return self.call("receive", [tuple(boxes[i][j] for i in range(P)) for j in range(P)])


class PartitionHost:
    """A long-lived holder of one :class:`PartitionWorker` (a process or an actor).

    Backends keep hosts between explorations and :meth:`setup` a new worker
    for each, so worker start-up (imports, connecting) is paid once.
    """

    def __init__(self) -> None:
        self.worker: PartitionWorker | None = None

    def setup(self, spec: ModelSpec, index: int, partitions: int, keep: str, condense: bool) -> int:
        self.worker = None
        self.worker = PartitionWorker(spec, index, partitions, keep, condense)
        return os.getpid()

    def clear(self) -> int:
        """Drop the worker (an idle host of a pool)."""
        self.worker = None
        return os.getpid()

    def run(self, method: str, *args: Any) -> Any:
        if self.worker is None:
            raise PartitionError("no partition worker here: call setup() first")
        return getattr(self.worker, method)(*args)


def _process_main(conn: Any) -> None:
    """The loop of one partition process: receive ``(kind, method, args)``, send ``(ok, result)``."""
    host = PartitionHost()
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError, KeyboardInterrupt):
            return
        if msg is None:
            return
        kind, method, args = msg
        try:
            if kind == "setup":
                result = host.setup(*args)
            elif kind == "clear":
                result = host.clear()
            else:
                result = host.run(method, *args)
            conn.send((True, result))
        except KeyboardInterrupt:
            return
        except BaseException as e:  # noqa: BLE001 -- reported to the coordinator as a PartitionError
            conn.send((False, _error_text(e)))


def _error_text(e: BaseException) -> str:
    return "".join(traceback.format_exception(type(e), e, e.__traceback__)).rstrip()


class ProcessBackend(Backend):
    """One spawned process per partition (multiprocessing, ``spawn`` start method).

    Each process rebuilds the net from the :class:`ModelSpec`; batches of
    states are pickled through pipes via the coordinator.  A ProcessBackend
    passed to :func:`partitioned_state_space` keeps its processes for the next
    exploration (use it as a context manager, or call :meth:`close`).
    Scripts that use it need the usual ``if __name__ == "__main__":`` guard.
    """

    name = "processes"

    def __init__(self, start_timeout: float = 300.0) -> None:
        self.start_timeout = start_timeout
        self.procs: list[Any] = []
        self.conns: list[Any] = []

    def start(self, spec: ModelSpec, partitions: int, keep: str, condense: bool) -> None:
        import multiprocessing as mp

        if not all(p.is_alive() for p in self.procs):
            self.close()
        ctx = mp.get_context("spawn")
        while len(self.procs) < partitions:  # the pool grows as needed; extra processes idle
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_process_main, args=(child,), name=f"cpn-partition-{len(self.procs)}",
                            daemon=True)
            p.start()
            child.close()
            self.procs.append(p)
            self.conns.append(parent)
        self.partitions = partitions
        for i, c in enumerate(self.conns):
            c.send(("setup", None, (spec, i, partitions, keep, condense)) if i < partitions
                   else ("clear", None, ()))
        for i, c in enumerate(self.conns):
            if not c.poll(self.start_timeout):
                self.close()
                raise PartitionError(f"partition {i}: worker process did not start within {self.start_timeout} s")
            self._result(i, c)

    def _result(self, i: int, conn: Any) -> Any:
        try:
            ok, value = conn.recv()
        except (EOFError, OSError):
            p = self.procs[i]
            p.join(1)
            raise PartitionError(f"partition {i}: worker process died (exit code {p.exitcode})") from None
        if not ok:
            raise PartitionError(f"partition {i} failed:\n{value}")
        return value

    def call(self, method: str, args: Sequence[tuple] | None = None) -> list:
        conns = self.conns[:self.partitions]
        for i, c in enumerate(conns):
            c.send(("run", method, args[i] if args else ()))
        return [self._result(i, c) for i, c in enumerate(conns)]

    def close(self) -> None:
        for c in self.conns:
            try:
                c.send(None)
            except OSError:
                pass
        for p in self.procs:
            p.join(5)
            if p.is_alive():
                p.terminate()
                p.join(5)
        for c in self.conns:
            c.close()
        self.procs, self.conns = [], []


def _make_backend(backend: str | Backend) -> Backend:
    if isinstance(backend, Backend):
        return backend
    if backend == "inline":
        return InlineBackend()
    if backend == "processes":
        return ProcessBackend()
    if backend == "ray":
        from .ray_backend import RayBackend

        return RayBackend()
    raise CPNError(f"backend must be 'inline', 'processes', 'ray' or a Backend instance, got {backend!r}")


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
        from ..statespace import StateSpace
        from ..store import ArcStore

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
                f"{self.status}{why}, {self.partitions} partitions on {self.backend}>")


def _unpack_gathered(gathered: list[dict[str, Any]], net: cpn.Net) -> list[dict[str, Any]]:
    """Decode what :meth:`PartitionWorker.gather` sent: states typed by the
    net's colour sets (index values, records ...), arcs with typed binding
    values and target states."""
    from cpn.encoding import retyper

    store = StateStore.for_net(net)
    fix = [[retyper(cs) if cs is not None else None for cs in t.colour_sets] for t in net.transitions]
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

    Returns
    -------
    PartitionedResult
    """
    spec = as_spec(model, params)
    if not isinstance(partitions, int) or isinstance(partitions, bool) or partitions < 1:
        raise CPNError(f"partitions must be a positive int, got {partitions!r}")
    for name, val in (("max_nodes", max_nodes), ("max_arcs", max_arcs)):
        if val is not None and (not isinstance(val, int) or isinstance(val, bool) or val < 0):
            raise CPNError(f"{name} must be a non-negative int or None, got {val!r}")
    if max_seconds is not None and not max_seconds >= 0:
        raise CPNError(f"max_seconds must be a non-negative number or None, got {max_seconds!r}")
    if keep not in KEEP_OPTIONS:
        raise CPNError(f"keep must be one of {KEEP_OPTIONS}, got {keep!r}")
    net = spec.build()  # fail here, with a clear message, before any worker starts
    condensed = bool(condense and net.is_timed)

    be = _make_backend(backend)
    owned = be is not backend  # a backend we made is closed at the end; the caller's is kept
    t_start = _time.perf_counter()
    ok = False
    try:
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
            gathered = _unpack_gathered(gathered, net)
        ok = True
    finally:
        if owned or not ok:  # after a failure the workers' state is unknown: start afresh next time
            be.close()
    return PartitionedResult(
        spec=spec, net=net, backend=be.name, partitions=partitions,
        status="Full" if stop_reason is None else "Partial", stop_reason=stop_reason,
        seconds=seconds, startup_seconds=startup, levels=levels, summaries=summaries,
        gathered=gathered, condensed=condensed,
    )
