"""The Ray backend for partitioned state-space exploration.

One Ray actor per partition holds a :class:`analysis.explore.partitioned.PartitionWorker`,
which rebuilds the net from the :class:`~analysis.explore.partitioned.ModelSpec` on its
node.  The algorithm is the one of :func:`analysis.explore.partitioned.partitioned_state_space`
(level-synchronous BFS, hash partitions by a stable state digest); only the
transport differs: each round's out-boxes are Ray objects handed from the
expanding actor to the owning actor through the object store, never through
the driver.

Ray is imported only when a :class:`RayBackend` starts, so :mod:`analysis`
works without it (``pip install 'cpn[distributed]'`` installs it).

>>> backend = RayBackend(address="ray://head:10001", init_kwargs={"runtime_env": {"pip": []}})
>>> backend.name, backend.address
('ray', 'ray://head:10001')
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

from .backends import Backend, PartitionHost
from .spec import ModelSpec, PartitionError

__all__ = ["RayBackend", "require_ray"]

_HOST_CLASS: Any = None


def require_ray() -> Any:
    """Import and return :mod:`ray`, or explain how to install it."""
    try:
        import ray
    except ImportError:
        raise PartitionError(
            "the 'ray' backend needs Ray: pip install 'ray>=2.9' (or the 'distributed' extra of cpn)"
        ) from None
    return ray


def _host_class() -> Any:
    global _HOST_CLASS
    if _HOST_CLASS is None:
        ray = require_ray()
        _HOST_CLASS = ray.remote(PartitionHost)
    return _HOST_CLASS


class RayBackend(Backend):
    """Ray actors, one per partition.

    Parameters
    ----------
    address : str, optional
        Passed to ``ray.init(address=...)`` when Ray is not yet initialised:
        ``"auto"`` or ``"ray://head:10001"`` for a running cluster; ``None``
        starts a local Ray (with usage statistics off unless
        ``RAY_USAGE_STATS_ENABLED`` is set).  If Ray is already initialised
        (``ray.init(...)`` called by you), that connection is used as is.
    init_kwargs : mapping, optional
        More ``ray.init`` arguments (``num_cpus``, ``runtime_env`` ...).
    actor_options : mapping, optional
        ``.options(...)`` for the partition actors; the default spreads them
        over the cluster's nodes (``scheduling_strategy="SPREAD"``).  Give
        ``{"num_cpus": 1}`` to reserve a core per partition.

    A RayBackend reused for several explorations keeps its actors (a pool
    that grows to the largest number of partitions asked for); :meth:`close`
    kills them (and shuts down a local Ray that it started itself).
    """

    name = "ray"

    def __init__(self, address: str | None = None, *, init_kwargs: Mapping[str, Any] | None = None,
                 actor_options: Mapping[str, Any] | None = None) -> None:
        self.address = address
        self.init_kwargs = dict(init_kwargs or {})
        self.actor_options = {"scheduling_strategy": "SPREAD", **dict(actor_options or {})}
        self.pool: list[Any] = []    # every actor started so far
        self.actors: list[Any] = []  # the first `partitions` of them, in use
        self._started_ray = False

    def connect(self) -> Any:
        """Initialise Ray if needed; returns the :mod:`ray` module."""
        ray = require_ray()
        if not ray.is_initialized():
            kw = {"include_dashboard": False, "log_to_driver": True, **self.init_kwargs}
            if self.address is None:
                os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
            ray.init(address=self.address, **kw)
            self._started_ray = True
        return ray

    def cluster_cpus(self) -> int:
        """The number of CPUs Ray reports for the cluster (at least 1)."""
        ray = self.connect()
        return max(1, int(ray.cluster_resources().get("CPU", 1)))

    def start(self, spec: ModelSpec, partitions: int, keep: str, condense: bool, explorer: str = "python") -> None:
        self.connect()
        if len(self.pool) < partitions:  # the pool grows as needed; extra actors idle
            host = _host_class().options(**self.actor_options)
            self.pool.extend(host.remote() for _ in range(partitions - len(self.pool)))
        self.partitions = partitions
        self.actors = self.pool[:partitions]
        self._get([a.setup.remote(spec, i, partitions, keep, condense, explorer) if i < partitions else a.clear.remote()
                   for i, a in enumerate(self.pool)])

    def _get(self, refs: list) -> list:
        ray = require_ray()
        try:
            return ray.get(refs)
        except ray.exceptions.RayError as e:
            raise PartitionError(f"a Ray partition actor failed: {e}") from None

    def call(self, method: str, args: Sequence[tuple] | None = None) -> list:
        return self._get([a.run.remote(method, *(args[i] if args else ())) for i, a in enumerate(self.actors)])

    def exchange(self) -> list[int]:
        P = self.partitions
        if P == 1:
            return self.call("receive", [(None,)])
        # each actor returns its P out-boxes as P separate objects; owner j gets box j of every actor
        boxes = [a.run.options(num_returns=P).remote("take_outboxes") for a in self.actors]
        return self._get([a.run.remote("receive", *[boxes[i][j] for i in range(P)])
                          for j, a in enumerate(self.actors)])

    def _kill_actors(self) -> None:
        if not self.pool:
            return
        ray = require_ray()
        for a in self.pool:
            try:
                ray.kill(a)
            except Exception:  # noqa: BLE001, S110 -- an actor that is already gone
                pass
        self.pool, self.actors = [], []

    def close(self) -> None:
        self._kill_actors()
        if self._started_ray:
            import ray

            ray.shutdown()
            self._started_ray = False
