"""Partitioned (parallel and distributed) state-space exploration.

The state space is split into *partitions* by a stable digest of each state's
canonical encoding: partition *i* owns the states whose digest is *i* modulo
the number of partitions.  Each partition is a :class:`PartitionWorker` that
rebuilds the net from a :class:`ModelSpec` (an importable name and literal
parameters -- never a pickled net or lambdas), so the same exploration runs
in this process (``backend="inline"``), in spawned processes
(``backend="processes"``) or on Ray actors (``backend="ray"``, see
:mod:`analysis.distributed`).

The exploration is level-synchronous breadth-first search: in each round
every partition expands its frontier (``net.successor_keys`` on its own
``StateStore``, or ``net.successors`` for timed nets) and routes the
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
import hashlib
import os
import pickle
import resource
import time as _time
import traceback
from array import array
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import cpn
from cpn import BindingElement, State
from cpn.errors import CPNError
from cpn.multiset import MultiSet

from .loading import ModelLoadError, load_model

__all__ = [
    "Backend",
    "InlineBackend",
    "ModelSpec",
    "ModelSpecError",
    "PartitionError",
    "PartitionHost",
    "PartitionWorker",
    "PartitionedResult",
    "Partitioner",
    "ProcessBackend",
    "canonical_bytes",
    "decode_batch",
    "encode_batch",
    "encode_keys",
    "partition_of",
    "partitioned_state_space",
    "state_digest",
    "value_retyper",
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
    analysis.parallel.ModelSpecError: ModelSpec params['n'] = <lambda> is a function; params must be plain Python literals (numbers, strings, tuples, lists, dicts) so that every worker rebuilds the same model from text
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
# Canonical encoding and partitioning
# ---------------------------------------------------------------------------

def _enc(v: Any) -> str:
    """Canonical text of a token value: equal values give equal text in every process."""
    if isinstance(v, int):  # bool, index values (int subclasses): equal to the int they are
        return f"i{int(v)}"
    if isinstance(v, str):  # enum values, str subclasses
        return "s" + repr(str(v))
    if isinstance(v, tuple):  # products, records, union variants (tuple subclasses)
        return "(" + ",".join([_enc(x) for x in v]) + ")"
    if v is None:
        return "N"
    if isinstance(v, float):
        return f"i{int(v)}" if v.is_integer() else "f" + v.hex()
    if isinstance(v, (frozenset, set)):
        return "{" + ",".join(sorted(_enc(x) for x in v)) + "}"
    if isinstance(v, MultiSet):
        return _enc_ms(v)
    if isinstance(v, list):
        return "[" + ",".join([_enc(x) for x in v]) + "]"
    t = type(v)
    return f"r{t.__module__}.{t.__qualname__}:{v!r}"


def _enc_ms(m: MultiSet) -> str:
    if hasattr(m, "timed_items"):
        return "T{" + "+".join(sorted(f"{_enc(v)}@{_enc(t)}" for v, t in m.timed_items())) + "}"
    return "{" + "+".join(sorted(f"{_enc(v)}`{c}" for v, c in m.items())) + "}"


def canonical_bytes(state: State) -> bytes:
    """A canonical byte encoding of a state, the same in every process.

    Tokens are encoded by value (an index value and the int it equals encode
    alike, a record and its tuple alike), sorted per place; places in
    net order; then the model time.

    >>> net = ModelSpec("models.classic.philosophers:coloured", {"n": 2}).build()
    >>> canonical_bytes(net.initial_state)
    b'{i1`1+i2`1}|{}|{}|{i1`1+i2`1}|i0'
    """
    return ("|".join([_enc_ms(m) for m in state.marking]) + "|" + _enc(state.time)).encode()


def state_digest(state: State) -> bytes:
    """A stable 8-byte blake2b digest of a state (see :class:`Partitioner`)."""
    return _DEFAULT.digest(state)


def partition_of(state: State, partitions: int) -> int:
    """The partition (``0 .. partitions-1``) that owns *state*."""
    return _DEFAULT.owner(state, partitions)


class Partitioner:
    """Stable digests of states, with a per-process cache of place digests.

    The digest of a state is blake2b over the digests of its places'
    multisets (each blake2b of the canonical encoding) and its time.  Equal
    multisets recur in many states, so each one's digest is cached (keyed by
    the multiset itself; the cache is cleared when it reaches *cache_size*).
    """

    __slots__ = ("_cache", "_cache_size")

    def __init__(self, cache_size: int = 1 << 20) -> None:
        self._cache: dict[MultiSet, bytes] = {}
        self._cache_size = cache_size

    def digest(self, state: State) -> bytes:
        cache = self._cache
        parts = []
        for m in state[0]:
            d = cache.get(m)
            if d is None:
                if len(cache) >= self._cache_size:
                    cache.clear()
                d = cache[m] = place_digest(m)
            parts.append(d)
        return digest_of_parts(parts, state[1])

    def owner(self, state: State, partitions: int) -> int:
        return int.from_bytes(self.digest(state), "little") % partitions


_DEFAULT = Partitioner()


def place_digest(m: MultiSet) -> bytes:
    """The stable 8-byte digest of one place's multiset (blake2b of its canonical encoding)."""
    return hashlib.blake2b(_enc_ms(m).encode(), digest_size=8).digest()


def digest_of_parts(parts: Sequence[bytes], time: Any) -> bytes:
    """A state's digest from its places' :func:`place_digest` and its model time."""
    if time != 0:
        parts = [*parts, _enc(time).encode()]
    return hashlib.blake2b(b"".join(parts), digest_size=8).digest()


def encode_keys(store: Any, keys: Sequence[tuple]) -> bytes:
    """:func:`encode_batch` of the states of *keys* in *store* (a
    :class:`analysis.store.StateStore`), read straight from its canonical
    multisets; the same bytes as ``encode_batch([store.canonical(k) for k in keys])``.
    """
    objs = store._objs
    table: dict[tuple[int, int], int] = {}
    entries: list[tuple[int, int, dict]] = []
    rows = []
    times = []
    timed_net = False
    for key in keys:
        row = []
        for p in range(len(key) - 1):
            j = key[p]
            i = table.get((p, j))
            if i is None:
                m = objs[p][j]
                i = table[(p, j)] = len(entries)
                entries.append((p, 1 if type(m) is not MultiSet else 0, m._d))
            row.append(i)
        rows.append(tuple(row))
        t = key[-1]
        times.append(t)
        if t != 0:
            timed_net = True
    return pickle.dumps((entries, rows, times if timed_net else None), protocol=pickle.HIGHEST_PROTOCOL)


# ---------------------------------------------------------------------------
# Moving batches of states between partitions
# ---------------------------------------------------------------------------

def encode_batch(states: Sequence[State]) -> bytes:
    """Pickle a batch of states compactly: each distinct multiset once, states as index tuples.

    >>> net = ModelSpec("models.classic.philosophers:coloured", {"n": 3}).build()
    >>> batch = [s for _, s in net.successors(net.initial_state)]
    >>> decode_batch(encode_batch(batch)) == batch
    True
    """
    table: dict[tuple[int, MultiSet], int] = {}
    entries: list[tuple[int, int, dict]] = []  # (place, timed?, value -> count or timestamps)
    rows = []
    times = []
    timed_net = False
    for s in states:
        row = []
        for p, m in enumerate(s[0]):
            i = table.get((p, m))
            if i is None:
                i = table[(p, m)] = len(entries)
                entries.append((p, 1 if type(m) is not MultiSet else 0, m._d))
            row.append(i)
        rows.append(tuple(row))
        times.append(s[1])
        if s[1] != 0:
            timed_net = True
    return pickle.dumps((entries, rows, times if timed_net else None), protocol=pickle.HIGHEST_PROTOCOL)


def decode_batch(data: bytes, intern: dict[MultiSet, MultiSet] | None = None,
                 retype: Sequence[Callable[[Any], Any] | None] | None = None) -> list[State]:
    """The states of :func:`encode_batch`; equal multisets are shared through *intern*.

    ``retype[p]`` maps a plain value of place *p* back to the colour set's own
    value object (see :func:`value_retyper`), which the engine handles faster.
    """
    from cpn.multiset import TimedMultiSet

    entries, rows, times = pickle.loads(data)
    make_u, make_t = MultiSet._make, TimedMultiSet._make
    ms = []
    for p, kind, d in entries:
        f = retype[p] if retype is not None else None
        if f is not None:
            d = {f(v): c for v, c in d.items()}
        m = make_t(d) if kind else make_u(d)
        if intern is not None:
            m = intern.setdefault(m, m)
        ms.append(m)
    if times is None:
        return [State(tuple([ms[i] for i in row]), 0) for row in rows]
    return [State(tuple([ms[i] for i in row]), t) for row, t in zip(rows, times)]


def value_retyper(cs: Any, limit: int = 1 << 16) -> Callable[[Any], Any] | None:
    """A function from plain values to *cs*'s own value objects, or ``None`` (identity).

    Index values pickle as plain ints and records as plain tuples (their
    classes are made at run time); this maps them back -- through aliases and
    subsets, inside products, records, lists and union variants -- so an
    inscription that reads a field (``r.x``) or prints a value (``ph(3)``)
    behaves the same in every partition.  Values it does not know are
    returned unchanged.

    >>> import cpn
    >>> PH = cpn.colours.index("PH", 1, 3, label="ph")
    >>> R = cpn.colours.record("R", p=cpn.colours.alias("P2", PH), n=cpn.colours.integer("N", 0, 9))
    >>> f = value_retyper(cpn.colours.list_of("L", R, 0, 2))
    >>> f(((2, 5),)), f(((2, 5),))[0].p
    (({p=ph(2),n=5},), ph(2))
    """
    kind = getattr(cs, "kind", None)
    if kind in ("alias", "subset"):
        return value_retyper(cs.base, limit)
    if kind == "index":
        if cs.hi - cs.lo >= limit:
            return None
        table = {v: v for v in cs.all()}
        return lambda v, get=table.get: get(v, v)
    if kind in ("product", "record"):
        comps = list(cs.components) if kind == "product" else list(cs.fields.values())
        fs = [value_retyper(c, limit) for c in comps]
        make = tuple if kind == "product" else cs._type
        if kind == "product" and all(f is None for f in fs):
            return None
        ids = [f if f is not None else (lambda x: x) for f in fs]

        def rebuild(v: Any, fs: list = ids, make: Any = make) -> Any:
            if not isinstance(v, tuple) or len(v) != len(fs):
                return v
            return make([f(x) for f, x in zip(fs, v)])

        return rebuild
    if kind == "list":
        f = value_retyper(cs.element, limit)
        if f is None:
            return None
        return lambda v, f=f: tuple([f(x) for x in v]) if isinstance(v, tuple) else v
    if kind == "union":
        from cpn.colours import Variant

        fs = {tag: value_retyper(c, limit) for tag, c in cs.variants.items() if c is not None}
        fs = {tag: f for tag, f in fs.items() if f is not None}
        if not fs:
            return None

        def variant(v: Any, fs: dict = fs) -> Any:
            f = fs.get(v[0]) if isinstance(v, tuple) and len(v) == 2 else None
            return v if f is None else Variant(v[0], f(v[1]))

        return variant
    return None


# ---------------------------------------------------------------------------
# One partition
# ---------------------------------------------------------------------------

class PartitionWorker:
    """The states owned by one partition, and the expansion of its frontier.

    Backends create one per partition (in a worker process or a Ray actor)
    and call its methods in rounds; the coordinator is
    :func:`partitioned_state_space`.  Local node ids count from 0 in the order
    the partition stored its states (level by level).
    """

    def __init__(self, spec: ModelSpec, index: int, partitions: int, keep: str = "states",
                 condense: bool = False) -> None:
        from .statespace import explores_by_keys, written_places
        from .store import StateStore

        self.net = spec.build()
        self.index = index
        self.partitions = partitions
        self.keep = keep
        self.condense = bool(condense and self.net.is_timed)
        # The partition's states live in a StateStore (node n = local id n - 1);
        # successors, out-boxes and pending states are store keys, so
        # deduplication hashes and compares tuples of ints.
        self.store = StateStore()
        self.store._grow(len(self.net.places))
        self._by_keys = explores_by_keys(self.net)
        self._cz: Any = None  # the time condenser, made at the first expansion
        self._writes = written_places(self.net, self.condense)
        self._digests: list[list[bytes]] = [[] for _ in self.net.places]  # place digest by place id
        self.level_start = [0]        # level L's local ids: level_start[L] .. level_start[L+1]-1
        self.expanded = 0             # local ids < expanded are expanded (committed)
        self.arcs = 0
        self.dead: list[int] = []
        self.graph: list[tuple[int, int, tuple, tuple]] = []  # (src local id, transition, values, target key)
        self._retype = [value_retyper(p.colour_set) for p in self.net.places]
        self._boxes: list[dict[tuple, None]] = [{} for _ in range(partitions)]
        self._pending: dict[tuple, None] = {}
        self._p_arcs = 0
        self._p_dead: list[int] = []
        self._p_graph: list[tuple[int, int, tuple, tuple]] = []
        self._p_upto = 0

    @property
    def states(self) -> list[State]:
        """The stored states, by local id."""
        return self.store.states[1:]  # type: ignore[return-value]

    def owner_of_key(self, key: tuple) -> int:
        """The partition owning the state of *key* (the same as ``Partitioner.owner`` of the state)."""
        objs, digests = self.store._objs, self._digests
        parts = []
        for p in range(len(key) - 1):
            dp = digests[p]
            j = key[p]
            while len(dp) <= j:  # ids are given out in order: digest the new ones
                dp.append(place_digest(objs[p][len(dp)]))
            parts.append(dp[j])
        return int.from_bytes(digest_of_parts(parts, key[-1]), "little") % self.partitions

    # -- rounds -------------------------------------------------------------
    def seed(self) -> int:
        """Store the initial state if this partition owns it; returns 1 or 0."""
        s0 = self.net.initial_state
        if self.condense:
            s0 = self.net.condense(s0)
        key = self.store.key(s0, add=True)
        mine = self.owner_of_key(key) == self.index  # type: ignore[arg-type]
        self._pending = {key: None} if mine else {}
        self.commit()  # every partition opens level 0, so levels line up
        return int(mine)

    def expand(self, seconds: float | None = None) -> tuple[int, int, bool]:
        """Expand the frontier (committed states not yet expanded) into the out-boxes.

        Returns ``(arcs, states expanded, finished)``; ``finished`` is false when
        *seconds* ran out first (the coordinator then aborts the round).
        Nothing is committed until :meth:`commit`.
        """
        from .statespace import _Condenser, _keyed

        deadline = None if seconds is None else _time.perf_counter() + seconds
        store = self.store
        states, keys = store.states, store.keys
        net = self.net
        by_keys = self._by_keys
        succ_keys, succ = net.successor_keys, net.successors
        cond = net.condense if self.condense else None
        if self._cz is None and self.condense:
            self._cz = _Condenser.make(net)
        cz = self._cz
        writes = self._writes
        owner = self.owner_of_key
        P = self.partitions
        boxes = self._boxes
        graph = self.keep == "graph"
        p_graph = self._p_graph
        p_dead = self._p_dead
        arcs = 0
        k = self.expanded
        end = len(states) - 1
        while k < end:
            st, pk = states[k + 1], keys[k + 1]
            if by_keys:
                out = succ_keys(st[0], pk, store)  # type: ignore[index]
            else:
                out = _keyed(succ(st), st[0], pk, writes, store, cond, cz)  # type: ignore[arg-type, index]
            if not out:
                p_dead.append(k)
            arcs += len(out)
            for be, key in out:
                boxes[owner(key) if P > 1 else 0][key] = None
                if graph:
                    p_graph.append((k, be[0].index, be[1], key))
            k += 1
            if deadline is not None and not (k & 63) and _time.perf_counter() >= deadline and k < end:
                self._p_arcs, self._p_upto = arcs, k
                return arcs, k - self.expanded, False
        self._p_arcs, self._p_upto = arcs, k
        return arcs, k - self.expanded, True

    def take_outboxes(self, encode: bool = True) -> tuple:
        """The batches of successor states for each partition (``None`` for this one: it stays here).

        Batches are :func:`encode_batch` bytes, or lists of states with ``encode=False``.
        """
        store = self.store
        out = tuple(None if j == self.index else
                    (encode_keys(store, list(b)) if encode else [store.canonical(key) for key in b])
                    for j, b in enumerate(self._boxes))
        for j, b in enumerate(self._boxes):
            if j != self.index:
                b.clear()
        return out

    def receive(self, *batches: bytes | Sequence[State] | None) -> int:
        """Deduplicate the states routed here (``None``: this partition's own box).

        Returns the number of new states (pending until :meth:`commit`).
        """
        store = self.store
        index = store._index
        key_of = store.key
        pending = self._pending
        own = self._boxes[self.index]
        for batch in batches:
            if batch is None:
                for key in own:
                    if key not in index:
                        pending[key] = None
                continue
            if isinstance(batch, bytes):
                batch = decode_batch(batch, None, self._retype)
            for s in batch:
                key = key_of(s, add=True)
                if key not in index:
                    pending[key] = None
        own.clear()
        return len(pending)

    def commit(self) -> int:
        """Accept the round: the expanded frontier, its arcs, and the new states."""
        self.expanded = max(self.expanded, self._p_upto)
        self.arcs += self._p_arcs
        self.dead.extend(self._p_dead)
        self.graph.extend(self._p_graph)
        add = self.store.add_key
        for key in self._pending:
            add(key)
        self.level_start.append(len(self.store))
        self._clear_pending()
        return len(self.store)

    def abort(self) -> int:
        """Undo the round: the frontier stays unexpanded and nothing new is stored."""
        self._clear_pending()
        for b in self._boxes:
            b.clear()
        return len(self.store)

    def _clear_pending(self) -> None:
        self._pending = {}
        self._p_arcs = 0
        self._p_dead = []
        self._p_graph = []
        self._p_upto = self.expanded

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
        """The stored states (and arcs with ``keep="graph"``), for the coordinator."""
        out: dict[str, Any] = {"states": self.states, "level_start": self.level_start,
                               "expanded": self.expanded, "dead": self.dead}
        if self.keep == "graph":
            canonical = self.store.canonical
            out["graph"] = [(k, ti, values, canonical(key)) for k, ti, values, key in self.graph]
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
        from .distributed import RayBackend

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
        from .statespace import StateSpace
        from .store import ArcStore, StateStore

        net = self.net
        store = StateStore()
        number: list[dict[int, int]] = [{} for _ in g]
        for pi, k in self._node_order:
            number[pi][k] = store.add_new(g[pi]["states"][k])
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
        :func:`analysis.distributed.distributed_state_space` for cluster options.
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
