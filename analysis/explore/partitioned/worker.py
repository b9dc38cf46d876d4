"""One partition of a partitioned exploration, and the function that assigns states to partitions.

A state belongs to partition ``digest(canonical encoding) mod partitions``
(:func:`partition_of`); a :class:`PartitionWorker` explores its own states with the one
breadth-first explorer and hands the successors it does not own to their owners.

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

import os
import resource
import time as _time
from collections.abc import Sequence
from typing import Any

from cpn import State
from cpn.encoding import encode_state

from ..bfs import BreadthFirst
from ..store import fingerprint
from .spec import ModelSpec

__all__ = ['PartitionWorker', 'make_worker', 'EXPLORERS', 'canonical_bytes', 'state_digest', 'partition_of']

#: what explores inside a partition: the one Python explorer or the compiled kernel
EXPLORERS = ("auto", "python", "compiled")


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


def make_worker(spec: ModelSpec, index: int, partitions: int, keep: str = "states", condense: bool = False,
                explorer: str = "python") -> Any:
    """The worker of one partition: :class:`PartitionWorker` (``explorer="python"``)
    or :class:`~.compiled_worker.CompiledPartitionWorker` (``"compiled"``; the
    coordinator has checked that the net unfolds)."""
    if explorer == "compiled":
        from .compiled_worker import CompiledPartitionWorker

        return CompiledPartitionWorker(spec, index, partitions, keep, condense)
    return PartitionWorker(spec, index, partitions, keep, condense)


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
    explorer = "python"

    def summary(self) -> dict[str, Any]:
        return {
            "explorer": "python",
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

