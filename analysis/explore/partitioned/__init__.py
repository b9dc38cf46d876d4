"""Exploration split over partitions: in this process, in worker processes or on a Ray cluster.

* :mod:`.spec` -- :class:`ModelSpec`, the importable name and literal
  parameters every worker rebuilds the net from;
* :mod:`.worker` -- :class:`PartitionWorker`, one partition on the Python
  explorer, and :func:`partition_of`, which assigns states to partitions;
* :mod:`.compiled_worker` -- :class:`CompiledPartitionWorker`, one partition
  on the compiled kernel (packed rows exchanged; the owner of a row is
  :func:`analysis.explore.compiled.partition.owner_of_counts`), used when the
  net unfolds (``explorer="auto"``; imported when used, as numba is);
* :mod:`.backends` -- where workers run (inline, spawned processes);
  :mod:`.ray_backend` -- on Ray actors;
* :mod:`.run` -- the coordinator, :func:`partitioned_state_space`, and the
  registry of backend names.
"""

from .backends import Backend, InlineBackend, PartitionHost, ProcessBackend
from .run import BACKENDS, KEEP_OPTIONS, PartitionedResult, distributed_state_space, partitioned_state_space
from .ray_backend import RayBackend, require_ray
from .spec import ModelSpec, ModelSpecError, PartitionError, as_spec
from .worker import EXPLORERS, PartitionWorker, canonical_bytes, make_worker, partition_of, state_digest

__all__ = [
    "partitioned_state_space", "distributed_state_space", "PartitionedResult", "ModelSpec", "ModelSpecError",
    "PartitionError", "as_spec", "PartitionWorker", "make_worker", "EXPLORERS",
    "partition_of", "state_digest", "canonical_bytes",
    "Backend", "InlineBackend", "ProcessBackend", "RayBackend", "require_ray", "PartitionHost", "BACKENDS", "KEEP_OPTIONS",
]
